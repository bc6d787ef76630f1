//! Stability with the Peters–He inflow states: the N_b blades and the states in one
//! periodic system.
//!
//! The states are global and in the fixed frame: a perturbation of one blade changes the
//! forcing of every state, and so the inflow every blade sees. So the single blade of the
//! other models does not hold them; the state here is y = (y_0, …, y_{N_b−1}, δα), blade
//! q's perturbation y_q = (δp, δṗ[, δz]) at its azimuth ψ_q = ψ + 2πq/N_b and the states'
//! values δα(ψ), and
//!
//!   ẏ_q = A(ψ_q) y_q + B(ψ_q) δα,
//!   K δα̇ = ½ Σ_q w(ψ_q) ∘ [C(ψ_q) y_q + D(ψ_q) δα] − V L⁻¹ δα,
//!
//! with A the single blade's linearisation, B, C and D its coupling with the states at
//! its azimuth ([`crate::response::InflowCoupling`]: the blade's response to a unit state,
//! the span sums' response to the blade and to the states), w_s(ψ) = scale ·
//! c_m {cos, sin}(r_s ψ) the blade's share of each state's forcing, and K, V L⁻¹ the
//! states' apparent masses and perturbation mass flow
//! ([`crate::response::DynamicInflow::perturbation_matrices`]). With identical blades the
//! coefficients have the period 2π/N_b, a fraction of the revolution over which the
//! transition matrix is taken as for one blade (the same Runge–Kutta steps): blade q's
//! samples are blade 0's shifted by a quarter (N_b = 4) of the revolution's half steps,
//! so the single blade's linearisation is taken once per half step, as without the
//! states. In hover the states' azimuthal factors make the coefficients periodic too:
//! hover is analysed by Floquet theory here, not by one eigenanalysis.
//!
//! Every blade mode appears N_b times (its collective, cyclic and reactionless
//! multiblade copies, which the states tell apart: the collective couples with the r = 0
//! states, cyclic ones with r = 1, …); each eigenvalue is labelled by the kept mode that
//! dominates the blades' strain energy, and each mode is reported by its least damped
//! copy, the one a damping constraint must bound. The states' own exponents (as many as
//! there are states, those whose eigenvectors hold most of their weight in them) and the
//! unsteady-lift states' are left out, as with one blade.

use std::borrow::Cow;

use faer::{Mat, c64};
use nalgebra::DMatrix;

use super::{ModeStability, exponents_besides, propagate, step_length};
use crate::analysis::Analysis;
use crate::response::{ForwardFlight, InflowCoupling};

/// The coupled system's linearisation sampled at every half Runge–Kutta step of the
/// revolution.
pub(crate) struct Coupled {
    blades: usize,
    /// Half steps a revolution (2N).
    half_steps: usize,
    steps: usize,
    /// The single blade's state size n_b (rows of A).
    per_blade: usize,
    states: usize,
    samples: BladeSamples,
    /// w(ψ_j) of every state at each half step.
    forcing: Vec<Vec<f64>>,
    /// {cos, sin}(r_s ψ_j) of every state at each half step.
    azimuthal: Vec<Vec<f64>>,
    /// The apparent masses K.
    mass: Vec<f64>,
    /// V L⁻¹.
    mass_flow: DMatrix<f64>,
}

/// One blade's linearisation and coupling at the half steps.
enum BladeSamples {
    /// A(ψ_j) and the coupling at each half step j = 0…2N − 1.
    Forward(Vec<(DMatrix<f64>, InflowCoupling)>),
    /// In hover A and the coupling in the states' amplitudes a_s = {cos, sin}(r_s ψ) α_s
    /// are the same at every azimuth (the flow is axisymmetric): one sample, at an
    /// azimuth where no state's factor vanishes, its coupling divided by the factors
    /// there; each half step's is that times its own factors.
    Hover(DMatrix<f64>, InflowCoupling),
}

impl Coupled {
    pub(crate) fn new(analysis: &Analysis, steps: usize) -> Self {
        let model = &analysis.model;
        let s = &analysis.solution;
        let inflow = model
            .dynamic_inflow
            .as_ref()
            .expect("the coupled system is that of the Peters–He states");
        let h = step_length(steps);
        let half_steps = 2 * steps;
        let azimuths: Vec<f64> = (0..half_steps).map(|j| j as f64 * 0.5 * h).collect();
        let sample = |psi: f64| {
            let at = model.linearisation(&s.nodal, &s.trim, psi);
            let coupling = model
                .inflow_coupling(&s.nodal, &s.trim, &at)
                .expect("Peters–He inflow couples");
            (at.a, coupling)
        };
        let samples = if model.flight.advance_ratio == 0.0 {
            // r ψ in (0, π/2) for every r ≤ M: no cosine or sine vanishes.
            let psi = std::f64::consts::PI / (2.0 * (inflow.set.max_harmonic + 1) as f64);
            let (a, mut c) = sample(psi);
            for (k, factor) in inflow.azimuthal_factors(psi).into_iter().enumerate() {
                c.to_blade.column_mut(k).unscale_mut(factor);
                c.from_states.column_mut(k).unscale_mut(factor);
            }
            BladeSamples::Hover(a, c)
        } else {
            BladeSamples::Forward(azimuths.iter().map(|&psi| sample(psi)).collect())
        };
        let per_blade = match &samples {
            BladeSamples::Forward(at) => at[0].0.nrows(),
            BladeSamples::Hover(a, _) => a.nrows(),
        };
        let states = inflow.states();
        let (mass, mass_flow) =
            inflow.perturbation_matrices(&s.trim.to_array(), model.flight.advance_ratio);
        Coupled {
            blades: model.flight.blades,
            half_steps,
            steps,
            per_blade,
            states,
            samples,
            forcing: azimuths
                .iter()
                .map(|&psi| inflow.blade_forcing_factors(psi))
                .collect(),
            azimuthal: azimuths
                .iter()
                .map(|&psi| inflow.azimuthal_factors(psi))
                .collect(),
            mass,
            mass_flow,
        }
    }

    /// The size of the coupled state.
    fn size(&self) -> usize {
        self.blades * self.per_blade + self.states
    }

    /// The coupled state matrix at half step j (j = 0…2N).
    fn matrix_at(&self, j: usize) -> DMatrix<f64> {
        let (nb, ns) = (self.per_blade, self.states);
        let first = self.blades * nb;
        let mut a = DMatrix::zeros(self.size(), self.size());
        for q in 0..self.blades {
            let k = (j + q * self.half_steps / self.blades) % self.half_steps;
            let w = &self.forcing[k];
            let (blade, to_blade, from_blade, from_states) = match &self.samples {
                BladeSamples::Forward(at) => {
                    let (a, c) = &at[k];
                    let (to, from) = (Cow::Borrowed(&c.to_blade), Cow::Borrowed(&c.from_states));
                    (a, to, &c.from_blade, from)
                }
                BladeSamples::Hover(a, c) => {
                    let factors = &self.azimuthal[k];
                    let scaled = |m: &DMatrix<f64>| {
                        Cow::Owned(DMatrix::from_fn(m.nrows(), m.ncols(), |r, col| {
                            m[(r, col)] * factors[col]
                        }))
                    };
                    (
                        a,
                        scaled(&c.to_blade),
                        &c.from_blade,
                        scaled(&c.from_states),
                    )
                }
            };
            a.view_mut((q * nb, q * nb), (nb, nb)).copy_from(blade);
            a.view_mut((q * nb, first), (nb, ns)).copy_from(&*to_blade);
            for r in 0..ns {
                let g = 0.5 * w[r] / self.mass[r];
                for col in 0..nb {
                    a[(first + r, q * nb + col)] += g * from_blade[(r, col)];
                }
                for col in 0..ns {
                    a[(first + r, first + col)] += g * from_states[(r, col)];
                }
            }
        }
        for r in 0..ns {
            for col in 0..ns {
                a[(first + r, first + col)] -= self.mass_flow[(r, col)] / self.mass[r];
            }
        }
        a
    }

    /// The transition matrix over the revolution.
    fn transition(&self) -> DMatrix<f64> {
        propagate(
            self.half_steps + 1,
            |j| self.matrix_at(j),
            None,
            step_length(self.steps),
        )
        .0
    }
}

/// Why a Floquet analysis with the inflow states needs its half steps a revolution to be a
/// multiple of the blades: each blade's samples are blade 0's shifted by 2π/N_b.
pub(crate) fn check_steps(model: &ForwardFlight, steps: usize) -> Result<(), String> {
    let blades = model.flight.blades;
    if model.has_inflow_states() && !(2 * steps).is_multiple_of(blades) {
        return Err(format!(
            "with the Peters–He inflow the {blades} blades are analysed together, each at the \
             azimuth of blade 0 shifted by 2π/{blades}, on the same Runge–Kutta half steps: the \
             steps a revolution ({steps}) must make a multiple of {blades} half steps"
        ));
    }
    Ok(())
}

/// The exponents of the coupled system, one per kept mode (its least damped multiblade
/// copy), labelled as for one blade.
pub(crate) fn modes(analysis: &Analysis, steps: usize) -> Vec<ModeStability> {
    let model = &analysis.model;
    let coupled = Coupled::new(analysis, steps);
    let Some((values, vectors)) = super::eigen(&coupled.transition()) else {
        return Vec::new();
    };
    let blade = blade_magnitudes(&coupled, &vectors);
    let own = own_exponents(model, &coupled, &values, &vectors, &blade);
    let mut least_damped: Vec<ModeStability> = Vec::new();
    for e in exponents_besides(model, &values, &blade, false, &own) {
        let mut m = e.mode;
        m.multiblade = Some(multiblade_copy(model, &coupled, &vectors, e.eigen).to_string());
        match least_damped
            .iter_mut()
            .find(|o| o.kind == m.kind && o.index == m.index)
        {
            Some(o) if o.real_part < m.real_part => *o = m,
            Some(_) => {}
            None => least_damped.push(m),
        }
    }
    least_damped.sort_by(|a, b| a.frequency_per_rev.total_cmp(&b.frequency_per_rev));
    least_damped
}

/// Which multiblade copy eigenvector `k` is: the blades' discrete Fourier component
/// n = 0…N_b − 1 of its modal coordinates and rates (Σ_q y_q e^{−2πinq/N_b}, weighted as
/// the labels are, ω² on the coordinates) that holds most of their energy; n = 0 is the
/// collective, n = 1 and N_b − 1 the cyclic pair, the rest reactionless.
fn multiblade_copy(
    model: &ForwardFlight,
    coupled: &Coupled,
    vectors: &Mat<c64>,
    k: usize,
) -> &'static str {
    let (m, nb, blades) = (model.modes_kept(), coupled.per_blade, coupled.blades);
    let frequency = |j: usize| model.modes.all[model.modes.kept[j]].frequency_per_rev;
    let energy = |n: usize| -> f64 {
        (0..2 * m)
            .map(|i| {
                let component: c64 = (0..blades)
                    .map(|q| {
                        let angle = -2.0 * std::f64::consts::PI * (n * q) as f64 / blades as f64;
                        vectors[(q * nb + i, k)] * c64::new(angle.cos(), angle.sin())
                    })
                    .sum();
                let weight = if i < m { frequency(i).powi(2) } else { 1.0 };
                weight * component.norm_sqr()
            })
            .sum()
    };
    let n = (0..blades)
        .max_by(|&a, &b| energy(a).total_cmp(&energy(b)))
        .unwrap_or(0);
    match n {
        0 => "collective",
        n if n == 1 || n == blades - 1 => "cyclic",
        _ => "reactionless",
    }
}

/// Each eigenvector's modal coordinates, rates and lag states as one blade's: the
/// root-sum-square over the blades of each coordinate (what the labelling reads, the
/// blade modes' shares of strain energy, summed over the blades).
fn blade_magnitudes(coupled: &Coupled, vectors: &Mat<c64>) -> Mat<c64> {
    let nb = coupled.per_blade;
    Mat::from_fn(nb, vectors.ncols(), |i, k| {
        let sum: f64 = (0..coupled.blades)
            .map(|q| vectors[(q * nb + i, k)].norm_sqr())
            .sum();
        c64::new(sum.sqrt(), 0.0)
    })
}

/// The eigenvalues that are the states' own: the inflow states' (as many as there are
/// states, those of the largest share of their eigenvector's weight in the states), then
/// the unsteady-lift states' (real ones, N_b times the lag states, of the largest share
/// in them). Weights as for one blade, summed over the blades (`blade`, the
/// [`blade_magnitudes`] of `vectors`), and the inflow states' Σ|δα|².
fn own_exponents(
    model: &ForwardFlight,
    coupled: &Coupled,
    values: &[c64],
    vectors: &Mat<c64>,
    blade: &Mat<c64>,
) -> Vec<bool> {
    let first = coupled.blades * coupled.per_blade;
    let lag_weights = model.lag_weights();
    let parts = |k: usize| -> (f64, f64, f64) {
        let (modal, lag) = super::modal_and_lag_weights(model, &lag_weights, blade, k);
        let inflow: f64 = (0..coupled.states)
            .map(|s| vectors[(first + s, k)].norm_sqr())
            .sum();
        (modal, lag, inflow)
    };
    let weights: Vec<(f64, f64, f64)> = (0..values.len()).map(parts).collect();
    let mut own = vec![false; values.len()];
    let share = |x: f64, (a, b, c): (f64, f64, f64)| x / (a + b + c).max(1e-300);
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| {
        share(weights[b].2, weights[b]).total_cmp(&share(weights[a].2, weights[a]))
    });
    for &k in order.iter().take(coupled.states) {
        own[k] = true;
    }
    if !lag_weights.is_empty() {
        let mut order: Vec<usize> = (0..values.len())
            .filter(|&k| !own[k] && values[k].im == 0.0)
            .collect();
        order.sort_by(|&a, &b| {
            share(weights[b].1, weights[b]).total_cmp(&share(weights[a].1, weights[a]))
        });
        for &k in order.iter().take(coupled.blades * lag_weights.len()) {
            own[k] = true;
        }
    }
    own
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use nalgebra::Matrix3;

    use super::*;
    use crate::problem::{Hinge, HubType, InflowModel, ModeCounts, PetersHeSettings, Problem};
    use crate::response::NewtonSettings;
    use crate::stability::{InHover, Samples};

    const CHORD: f64 = 0.001;

    /// tests/articulated.rs's rigid flapping blade (hinged at the hub centre with no
    /// spring, uniform mass, no drag, c/R = 0.001, C_W/σ = 1e-4) in hover with the
    /// Peters–He inflow of one state.
    fn rigid_flapping_blade_with_one_state() -> Problem {
        let mut p = Problem::from_json(
            include_str!("../../problems/lim-chopra-baseline.json"),
            "problems/lim-chopra-baseline.json",
        )
        .unwrap();
        p.design_variables.clear();
        p.optimization = None;
        p.rotor.hub = HubType::Articulated;
        p.rotor.hinge = Some(Hinge {
            flap_spring: Some(0.0),
            lag_spring: None,
        });
        p.rotor.chord = CHORD;
        p.rotor.solidity = p.rotor.blades as f64 * CHORD / PI;
        p.airfoil.drag = 0.0;
        for e in &mut p.blade.elements {
            e.ei_flap *= 1000.0;
            e.ei_lag *= 1000.0;
            e.gj *= 1000.0;
            e.ea = 1e5;
            e.k_m1 = 1e-4;
            e.k_m2 = 2e-4;
        }
        p.flight.advance_ratio = 0.0;
        p.flight.weight_coefficient_over_solidity = 1e-4;
        p.flight.flat_plate_area = 0.0;
        p.flight.inflow = InflowModel::PetersHe;
        p.flight.peters_he = Some(PetersHeSettings {
            azimuthal_harmonics: 0,
            radial_power: 0,
            fixed_frame_harmonics: 0,
        });
        p.discretisation.modes = ModeCounts {
            flap: 1,
            lag: 0,
            torsion: 0,
            axial: 0,
        };
        p.validate("rigid flapping blade").unwrap();
        p
    }

    /// Hover, one state, four blades: only the collective flap couples with the uniform
    /// state. Closed form (the rigid blade of tests/articulated.rs, whose exponents the
    /// model meets to 2e-5): (1 + ε)β̈ + (γ/8)β̇ + (1 − γc/12)β = −(γ/6)δλ, the
    /// blade-element thrust of the collective coordinate β₀ with the three-quarter
    /// chord's downwash −(c/2)β₀ that makes the flap equation's γc/12,
    /// δC_T = (σa/2)(−δλ/2 − β̇₀/3 + (c/4)β₀), and the one state's equation with the
    /// module's constants (φ = √3, L = 3/4, K = 2/π, τ = √3 C_T/2, δλ = √3 δα):
    /// (2/π)δλ̇ + (4/3)V δλ = (3/4)δC_T, V = 2λ₀ the perturbation mass flow in hover.
    /// Checked:
    ///
    /// - three of the four blade copies of the flap exponents (the cyclic and
    ///   reactionless ones, which the uniform state does not see) are the single blade's
    ///   Floquet multipliers to 1e-9;
    /// - the fourth, the collective, is moved from them by what the closed form moves its
    ///   own uncoupled exponent: 7.68e-4/rev in frequency and 3.01e-6/rev in real part
    ///   (less damped), the shift to 1e-4 of itself and its real part to 1e-3 (measured
    ///   6e-6 and 1e-5; without the downwash's thrust the real part is off by 22%, with it
    ///   of the wrong sign by 36%: the check sees an O(c/R) term of the coupling);
    /// - the state's own exponent, −3.42e-3/rev, is the closed form's to 1e-4 (measured
    ///   3e-6); with the steady mass flow V_T = λ₀ in its place it would be −2.89e-3.
    #[test]
    fn one_state_in_hover_moves_only_the_collective_flap_as_the_closed_form() {
        let p = rigid_flapping_blade_with_one_state();
        let analysis = Analysis::run(&p, &NewtonSettings::for_derivatives()).unwrap();
        let steps = 360;
        let coupled = Coupled::new(&analysis, steps);
        assert_eq!(
            (coupled.blades, coupled.per_blade, coupled.states),
            (4, 2, 1)
        );
        let (values, _) = super::super::eigen(&coupled.transition()).unwrap();
        let single = Samples::new(&analysis, steps, InHover::Floquet).matrix();
        let (single_values, _) = super::super::eigen(&single).unwrap();
        let z_single = single_values
            .iter()
            .copied()
            .find(|z| z.im > 0.0)
            .expect("the flap exponents are a complex pair");

        let gamma = p.rotor.lock_number;
        let a = p.airfoil.lift_slope;
        let sigma_a = p.rotor.solidity * a;
        let eps = gamma * PI * CHORD / (12.0 * a);
        let stiffness = 1.0 - gamma * CHORD / 12.0;
        let lambda0 = analysis.solution.trim.inflow;
        let closed = |coupled: bool| {
            let c = if coupled { 1.0 } else { 0.0 };
            Matrix3::new(
                0.0,
                1.0,
                0.0,
                -stiffness / (1.0 + eps),
                -gamma / 8.0 / (1.0 + eps),
                -c * gamma / 6.0 / (1.0 + eps),
                c * PI / 2.0 * 0.75 * sigma_a / 2.0 * CHORD / 4.0,
                -c * PI / 2.0 * 0.75 * sigma_a / 2.0 / 3.0,
                -PI / 2.0 * (4.0 / 3.0 * 2.0 * lambda0 + 0.75 * sigma_a / 2.0 / 2.0),
            )
            .complex_eigenvalues()
        };
        let flap_of = |e: nalgebra::Vector3<nalgebra::Complex<f64>>| {
            e.iter().copied().find(|z| z.im > 0.0).unwrap()
        };
        let (with, without) = (closed(true), closed(false));
        // The multiplier of positive imaginary part is e^{2πs} of the exponent s or of
        // its conjugate, as 2πω falls modulo 2π (ω just below 1/rev: the conjugate's).
        let branch = |s: nalgebra::Complex<f64>| {
            let z = (s * 2.0 * PI).exp();
            if z.im > 0.0 { s } else { s.conj() }
        };
        let shift = branch(flap_of(with)) - branch(flap_of(without));
        let inflow_exponent = with
            .iter()
            .find(|z| z.im == 0.0)
            .expect("one real exponent")
            .re;

        let near: Vec<c64> = values
            .iter()
            .copied()
            .filter(|z| z.im > 0.0 && (*z - z_single).norm() < 0.1 * z_single.norm())
            .collect();
        assert_eq!(near.len(), 4, "{values:?}");
        let same = near
            .iter()
            .filter(|z| (**z - z_single).norm() < 1e-9 * z_single.norm())
            .count();
        assert_eq!(same, 3, "{near:?} against {z_single:?}");
        let collective = near
            .iter()
            .copied()
            .max_by(|a, b| (*a - z_single).norm().total_cmp(&(*b - z_single).norm()))
            .unwrap();
        let ratio = collective / z_single;
        let moved = c64::new(ratio.norm().ln(), ratio.im.atan2(ratio.re)) / (2.0 * PI);
        let own: Vec<f64> = values
            .iter()
            .filter(|z| z.im == 0.0 && z.re > 0.0)
            .map(|z| z.re.ln() / (2.0 * PI))
            .collect();
        eprintln!(
            "collective flap moved by {moved:?} /rev; closed form {shift:?}; \
             the state's own exponent {own:?}, closed form {inflow_exponent:.6e}"
        );
        assert!(shift.norm() > 1e-4, "{shift:?}: the coupling is not seen");
        let (dre, dim) = (moved.re - shift.re, moved.im - shift.im);
        assert!(
            dre.hypot(dim) < 1e-4 * shift.norm(),
            "moved {moved:?}, closed form {shift:?}"
        );
        assert!(
            shift.re > 0.0 && dre.abs() < 1e-3 * shift.re,
            "{moved:?}, {shift:?}"
        );
        assert!(
            own.iter().any(|s| (s / inflow_exponent - 1.0).abs() < 1e-4),
            "{own:?} against {inflow_exponent}"
        );
    }
}
