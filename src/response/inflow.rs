//! The Peters–He inflow states in the coupled system ([`crate::aero::dynamic_inflow`]
//! gives the model's mathematics).
//!
//! **Unknowns.** Each state (r, j) of the set is a Fourier series in the fixed-frame
//! harmonics 0, N_b, …, k_max N_b of ψ (blade 0's azimuth, which is also the time), and
//! its coefficients are global unknowns after the trim: unknown n_resp + 6 + s(2k_max + 1)
//! plus slot, state-major as the module writes them. The induced inflow a blade sees at
//! radius x and azimuth ψ is
//!
//!   λ_i(x, ψ) = Σ_s φ_s(x) a_s(ψ),  a_s(ψ) = {cos, sin}(r_s ψ) Σ_slot α[s, slot] b_slot(ψ),
//!
//! b the harmonic basis (1, cos kN_bψ, sin kN_bψ): the amplitudes a_s(ψ) of the radial
//! shapes are all a time point needs, and ∂a_s/∂α[s, slot] = {cos, sin}(r_s ψ) b_slot(ψ)
//! is the same at every spatial point ([`DynamicInflow::time_factors`]).
//!
//! **Rows.** The harmonic-balance residual E = α − L V⁻¹(½τ̂ − K α̇) of every state and
//! slot, with τ̂ projected from blade 0's normal airloads: the force summation's z force
//! (shaft axes, up) per unit span, the same force whose mean the trim's thrust is, summed
//! over the span against φ_s (the kernel is separable in r̄ and ψ) and over the weak
//! form's time points against the kernel's time factors. The flow of the mass-flow
//! parameters is the trim's: μ the in-plane wind in shaft axes and λ = λ₀ − air_z as the
//! sections see them, λ_m = λ₀. The trim keeps its momentum equation for λ₀; in steady
//! flight λ_m of the model, τ̂₀₁/(√3 V_T), is C_T/(2V_T), that equation, exactly.

use std::f64::consts::PI;

use num_dual::DualNum;

use crate::aero::dynamic_inflow::{self, Flow, Harmonics, StateSet};
use crate::flight::{self, TRIM_VARIABLES};
use crate::problem::PetersHeSettings;

/// The wind through the disk at the trim: the free stream in shaft axes, its in-plane
/// speed μ and the total inflow λ = λ₀ − air_z (positive down), as the sections and the
/// Peters–He mass flow see them.
pub(crate) fn disk_flow<S: DualNum<Primitive = f64> + Copy>(
    trim: &[S; TRIM_VARIABLES],
    mu: f64,
) -> ([S; 3], S, S) {
    let air = flight::wind_to_shaft(trim[3], trim[4], [S::from(mu), S::zero(), S::zero()]);
    // In hover the in-plane speed is identically zero; its square root would have no
    // derivative there.
    let mu_in = if mu == 0.0 {
        S::zero()
    } else {
        (air[0] * air[0] + air[1] * air[1]).sqrt()
    };
    let lambda = trim[5] - air[2];
    (air, mu_in, lambda)
}

/// The Peters–He model of a rotor and the states' coefficients it is evaluated at.
#[derive(Debug, Clone)]
pub(crate) struct DynamicInflow {
    pub(crate) set: StateSet,
    pub(crate) harmonics: Harmonics,
    /// The power-series coefficients of each state's radial shape φ_s.
    shapes: Vec<Vec<f64>>,
    /// π over the rotor's force unit ρπ: a force per unit span in m0Ω²R into the
    /// model's ρΩ²R³.
    load_scale: f64,
    /// The states' harmonic coefficients the model's locals are evaluated at
    /// (state-major, [`Self::unknowns`] of them).
    pub(crate) coefficients: Vec<f64>,
}

impl DynamicInflow {
    /// The model of `settings` on a rotor of `blades` blades whose force unit ρπR²(ΩR)²
    /// is `force_unit` (in m0Ω²R²), its states not yet given: NaN, so that loads taken
    /// from a model whose solved states were never set are NaN, not those of a silently
    /// zero induced inflow.
    pub(crate) fn new(settings: &PetersHeSettings, blades: usize, force_unit: f64) -> Self {
        let set = StateSet::new(settings.azimuthal_harmonics, settings.radial_power);
        let harmonics = Harmonics {
            blades,
            count: settings.fixed_frame_harmonics,
        };
        let shapes = set
            .states()
            .iter()
            .map(|s| dynamic_inflow::shape_coefficients(s.harmonic, s.index))
            .collect();
        let unknowns = set.len() * harmonics.len();
        DynamicInflow {
            set,
            harmonics,
            shapes,
            load_scale: PI / force_unit,
            coefficients: vec![f64::NAN; unknowns],
        }
    }

    /// The number of states.
    pub(crate) fn states(&self) -> usize {
        self.set.len()
    }

    /// The number of unknowns (states × harmonic slots).
    pub(crate) fn unknowns(&self) -> usize {
        self.coefficients.len()
    }

    /// The coefficients whose inflow is uniform, λ_i = `lambda0`: the (0,1) state's mean
    /// λ₀/φ_1^0 (φ_1^0 = √3), the rest zero. Newton starts there, at the trim's λ₀.
    pub(crate) fn uniform(&self, lambda0: f64) -> Vec<f64> {
        let mut c = vec![0.0; self.unknowns()];
        let first = self.set.position(0, 1, false).expect("every set has (0,1)");
        c[first * self.harmonics.len()] = lambda0 / 3f64.sqrt();
        c
    }

    /// φ_s(x) of every state.
    pub(crate) fn shapes_at(&self, x: f64) -> Vec<f64> {
        self.shapes
            .iter()
            .map(|c| c.iter().rev().fold(0.0, |acc, &c| acc * x + c))
            .collect()
    }

    /// ∂a_s/∂α[s, slot] = {cos, sin}(r_s ψ) b_slot(ψ), state-major.
    pub(crate) fn time_factors(&self, psi: f64) -> Vec<f64> {
        let h = self.harmonics.len();
        let mut out = vec![0.0; self.unknowns()];
        for (s, state) in self.set.states().iter().enumerate() {
            let angle = state.harmonic as f64 * psi;
            let trig = if state.sine { angle.sin() } else { angle.cos() };
            for slot in 0..h {
                out[s * h + slot] = trig * self.harmonics.basis(slot, psi);
            }
        }
        out
    }

    /// The shapes' amplitudes a_s(ψ) at `coefficient(k)` for the k-th coefficient, in ψ's
    /// number type (a dual ψ carries their rates along the motion).
    fn amplitudes_with<P, C>(&self, coefficient: impl Fn(usize) -> C, psi: P) -> Vec<P>
    where
        P: DualNum<Primitive = f64> + Copy + std::ops::Mul<C, Output = P>,
    {
        let h = self.harmonics.len();
        self.set
            .states()
            .iter()
            .enumerate()
            .map(|(s, state)| {
                let angle = psi * state.harmonic as f64;
                let trig = if state.sine { angle.sin() } else { angle.cos() };
                let series = (0..h).fold(P::zero(), |acc, slot| {
                    let basis = if slot == 0 {
                        P::one()
                    } else {
                        let w = psi * self.harmonics.frequency(slot);
                        if slot % 2 == 1 { w.cos() } else { w.sin() }
                    };
                    acc + basis * coefficient(s * h + slot)
                });
                trig * series
            })
            .collect()
    }

    /// The induced inflow λ_i(x, ψ) at the model's coefficients (positive down).
    pub(crate) fn induced<P: DualNum<Primitive = f64> + Copy>(&self, x: f64, psi: P) -> P {
        self.induced_from(self.amplitudes_with(|k| self.coefficients[k], psi), x)
    }

    /// The induced inflow at `coefficients` in ψ's number type instead of the model's:
    /// with dual coefficients, its derivative along a change of the states (the design
    /// derivatives' total direction).
    pub(crate) fn induced_with<P: DualNum<Primitive = f64> + Copy>(
        &self,
        coefficients: &[P],
        x: f64,
        psi: P,
    ) -> P {
        self.induced_from(self.amplitudes_with(|k| coefficients[k], psi), x)
    }

    fn induced_from<P: DualNum<Primitive = f64> + Copy>(&self, amplitudes: Vec<P>, x: f64) -> P {
        amplitudes
            .into_iter()
            .zip(self.shapes_at(x))
            .fold(P::zero(), |acc, (a, phi)| acc + a * phi)
    }

    /// The weights of one time point's span sums F_s = ∫ f_z φ_s dx in τ̂: τ̂[s, slot] =
    /// Σ_t w_t/(2π) · scale · N_b c_m {cos, sin}(r_s ψ) {1, 2cos, 2sin}(kN_bψ) · F_s(t),
    /// for a time point of azimuth `psi` and weight `weight`.
    pub(crate) fn forcing_weights(&self, psi: f64, weight: f64) -> Vec<f64> {
        let c = weight / (2.0 * PI) * self.load_scale;
        dynamic_inflow::forcing_time_factors(&self.set, &self.harmonics, psi)
            .into_iter()
            .map(|g| g * c)
            .collect()
    }

    /// τ̂ from the span sums F_s(t) of every time point (`sums[t][s]`) at the azimuths
    /// and weights `times`.
    pub(crate) fn forcing<T: DualNum<Primitive = f64> + Copy>(
        &self,
        times: &[(f64, f64)],
        sums: &[Vec<T>],
    ) -> Vec<T> {
        let h = self.harmonics.len();
        let mut tau = vec![T::zero(); self.unknowns()];
        for (&(psi, weight), f) in times.iter().zip(sums) {
            let g = self.forcing_weights(psi, weight);
            for (k, t) in tau.iter_mut().enumerate() {
                *t += f[k / h] * g[k];
            }
        }
        tau
    }

    /// The mass-flow parameters at the trim: μ and λ as the sections see them
    /// ([`disk_flow`]), λ_m = λ₀.
    pub(crate) fn flow<S: DualNum<Primitive = f64> + Copy>(
        trim: &[S; TRIM_VARIABLES],
        mu: f64,
    ) -> Flow<S> {
        let (_, mu_in, lambda) = disk_flow(trim, mu);
        Flow {
            mu: mu_in,
            lambda,
            lambda_m: trim[5],
        }
    }

    /// {cos, sin}(r_s ψ) of every state: a blade at azimuth ψ sees the amplitude
    /// a_s = that times the state's value α_s(t), and its span sums force the state in
    /// proportion to it.
    pub(crate) fn azimuthal_factors(&self, psi: f64) -> Vec<f64> {
        self.set
            .states()
            .iter()
            .map(|state| {
                let angle = state.harmonic as f64 * psi;
                if state.sine { angle.sin() } else { angle.cos() }
            })
            .collect()
    }

    /// What one blade at azimuth ψ puts into each state's forcing τ_s(t) per unit span
    /// sum F_s = ∫ f_z φ_s dx: scale · c_m {cos, sin}(r_s ψ), c_0 = 1/(2π), c_m = 1/π
    /// ([`dynamic_inflow::forcing_kernel`]), so that τ_s(t) = Σ_q (this at ψ_q) F_s^(q).
    pub(crate) fn blade_forcing_factors(&self, psi: f64) -> Vec<f64> {
        self.set
            .states()
            .iter()
            .zip(self.azimuthal_factors(psi))
            .map(|(state, trig)| {
                self.load_scale * dynamic_inflow::forcing_coefficient(state) * trig
            })
            .collect()
    }

    /// The states' perturbation equations K δα̇ + V L⁻¹ δα = ½ δτ about the trim's flow:
    /// the apparent masses K (the diagonal) and V L⁻¹. Every row takes the
    /// mass-flow parameter V = (μ² + λ(λ + λ_m))/V_T, the (0,1) state's too: that state's
    /// steady equation is V_T λ_m = … with V_T = √(μ² + (λ_free + λ_m)²), and
    /// ∂(V_T λ_m)/∂λ_m = V, Peters & He's perturbation mass flow (in hover V = 2λ, the
    /// 4λ δλ = δC_T of momentum theory).
    pub(crate) fn perturbation_matrices(
        &self,
        trim: &[f64; TRIM_VARIABLES],
        mu: f64,
    ) -> (Vec<f64>, nalgebra::DMatrix<f64>) {
        let n = self.states();
        let flow = Self::flow(trim, mu);
        let l = nalgebra::DMatrix::from_row_slice(
            n,
            n,
            &dynamic_inflow::influence_matrix(&self.set, flow.skew()),
        );
        let inverse = l
            .try_inverse()
            .expect("the influence-coefficient matrix is invertible");
        let (_, v) = flow.mass_flow();
        (dynamic_inflow::apparent_mass(&self.set), inverse * v)
    }

    /// The harmonic-balance residual at coefficients `alpha`, forcing `tau` and `flow`.
    pub(crate) fn residual<S: DualNum<Primitive = f64> + Copy>(
        &self,
        alpha: &[S],
        tau: &[S],
        flow: &Flow<S>,
    ) -> Vec<S> {
        dynamic_inflow::harmonic_residual(&self.set, &self.harmonics, alpha, tau, flow)
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{DMatrix, DVector};

    use super::*;
    use crate::problem::{InflowModel, Problem};
    use crate::response::{ForwardFlight, NewtonSettings, Solution};

    /// The baseline at advance ratio `mu` with Peters–He inflow of M = P = `n` and `k`
    /// fixed-frame harmonics, solved to 1e-12.
    fn solved(mu: f64, n: usize, k: usize) -> (ForwardFlight, Solution) {
        solved_with(mu, n, n, k)
    }

    /// [`solved`] with M = `m` and P = `p` apart.
    fn solved_with(mu: f64, m: usize, p: usize, k: usize) -> (ForwardFlight, Solution) {
        let mut problem = Problem::from_json(
            include_str!("../../problems/lim-chopra-baseline.json"),
            "problems/lim-chopra-baseline.json",
        )
        .unwrap();
        problem.flight.advance_ratio = mu;
        problem.flight.inflow = InflowModel::PetersHe;
        problem.flight.peters_he = Some(PetersHeSettings {
            azimuthal_harmonics: m,
            radial_power: p,
            fixed_frame_harmonics: k,
        });
        problem.validate("baseline").unwrap();
        let model = ForwardFlight::new(&problem).unwrap();
        let solution = model.solve(&NewtonSettings::for_derivatives()).unwrap();
        let model = model.with_inflow_states(&solution.inflow);
        (model, solution)
    }

    /// The model's momentum inflow at a solution, λ_m = (2/√3)(L⁻¹α₀)_{(0,1)} from the
    /// states' means α₀ (AeroDyn 14's form), and the trim's mean inflow λ₀, which its
    /// momentum equation makes C_T/(2√(μ² + λ²)) of the force summation's thrust.
    fn momentum_inflows(model: &ForwardFlight, solution: &Solution) -> (f64, f64) {
        let d = model.dynamic_inflow.as_ref().unwrap();
        let (n, h) = (d.states(), d.harmonics.len());
        let flow = DynamicInflow::flow(&solution.trim.to_array(), model.flight.advance_ratio);
        let l =
            DMatrix::from_row_slice(n, n, &dynamic_inflow::influence_matrix(&d.set, flow.skew()));
        let means = DVector::from_fn(n, |s, _| solution.inflow[s * h]);
        let y = l.lu().solve(&means).unwrap();
        let first = d.set.position(0, 1, false).unwrap();
        (2.0 / 3f64.sqrt() * y[first], solution.trim.inflow)
    }

    /// One state (M = P = 0): the steady part of its equation makes the state's mean
    /// inflow √3 α₀ exactly 9/8 of the momentum inflow C_T/(2V_T), the Galerkin value
    /// the math module works out by hand (the P̄_1^0 pressure's weighted mean), while
    /// the trim's λ₀ is momentum theory's: their ratio is 9/8 to the solver's tolerance
    /// (residuals below 1e-12 of quantities of order 1e-2, so 1e-9 relative), in hover
    /// and at μ = 0.3 with the 4P and 8P harmonics. The thrust in τ̂ and in the trim's
    /// momentum equation is the same force summed on the same time points: this checks
    /// the projection's normalisation (N_b, the 1/2π, ρ) against the trim's.
    #[test]
    fn one_state_mean_inflow_is_nine_eighths_of_momentum_theory() {
        for (mu, k) in [(0.0, 0), (0.3, 2)] {
            let (model, solution) = solved(mu, 0, k);
            let h = 2 * k + 1;
            assert_eq!(solution.inflow.len(), h);
            let ratio = 3f64.sqrt() * solution.inflow[0] / solution.trim.inflow;
            assert!((ratio - 9.0 / 8.0).abs() < 1e-9, "μ = {mu}: {ratio}");
            let (lambda_m, lambda0) = momentum_inflows(&model, &solution);
            assert!((lambda_m / lambda0 - 1.0).abs() < 1e-9, "μ = {mu}");
        }
    }

    /// Ten states (M = P = 3): the model's momentum inflow λ_m = (2/√3)(L⁻¹α)_{(0,1)} of
    /// the solved states equals momentum theory's C_T/(2V_T), the trim's λ₀, to the
    /// solver's tolerance (1e-9 relative, as above), in hover and at μ = 0.3, whatever
    /// the other states carry: AeroDyn's λ_m and the trim's momentum equation are one.
    /// In hover the loads are axisymmetric: only the r = 0 states' means are nonzero, the
    /// rest below 1e-6 of the (0,1) mean (8e-8 measured). Not round-off: τ̂'s time integrals run on the
    /// weak form's Gauss points (six a 60° element), and an integrand cos 2ψ cos 4ψ =
    /// ½(cos 2ψ + cos 6ψ) has a 6/rev part that six uniform elements alias (each
    /// element's Gauss error, below 1e-6 of its integral for cos 6ψ, adds up in phase),
    /// so the (2,3) state's 4P slot is not exactly zero.
    #[test]
    fn ten_states_momentum_inflow_is_momentum_theory() {
        for mu in [0.0, 0.3] {
            let (model, solution) = solved(mu, 3, 2);
            let (lambda_m, lambda0) = momentum_inflows(&model, &solution);
            assert!(
                (lambda_m / lambda0 - 1.0).abs() < 1e-9,
                "μ = {mu}: λ_m {lambda_m}, λ₀ {lambda0}"
            );
            if mu == 0.0 {
                let d = model.dynamic_inflow.as_ref().unwrap();
                let h = d.harmonics.len();
                let scale = solution.inflow[0].abs();
                let mut largest = 0.0f64;
                for (s, state) in d.set.states().iter().enumerate() {
                    for slot in 0..h {
                        if state.harmonic != 0 || slot != 0 {
                            largest = largest.max(solution.inflow[s * h + slot].abs() / scale);
                        }
                    }
                }
                eprintln!("hover: largest non-axisymmetric coefficient {largest:e} of the mean");
                assert!(largest < 1e-6, "{largest:e}");
            }
        }
    }

    /// The limit one state gives exactly: with M = P = 0 and no fixed-frame harmonics
    /// the state's inflow √3 α₀ is uniform and steady, so the Peters–He solution is the
    /// `uniform` model's with its λ₀ set to √3 α₀ (9/8 of momentum theory, the other test):
    /// at (nodal, trim with λ₀ = √3 α₀) the uniform model's own residual, a code path
    /// that never sees the states, vanishes in its response rows and its five force and
    /// moment trim rows (not in its momentum row, whose λ₀ is 8/9 of that). Tolerance
    /// 1e-10: the solution's residuals are below 1e-12.
    #[test]
    fn one_steady_state_is_the_uniform_model_at_nine_eighths() {
        let (model, solution) = solved(0.3, 0, 0);
        let mut p = model.problem.clone();
        p.flight.inflow = InflowModel::Uniform;
        p.flight.peters_he = None;
        let uniform = ForwardFlight::new(&p).unwrap();
        let mut trim = solution.trim;
        trim.inflow = 3f64.sqrt() * solution.inflow[0];
        let r = uniform.residual(&solution.nodal, &trim);
        let n_resp = uniform.mesh.nodes() * uniform.width();
        let response = r.rows(0, n_resp).amax();
        let forces = r.rows(n_resp, 5).amax();
        assert!(
            response < 1e-10 && forces < 1e-10,
            "{response:e} {forces:e}"
        );
        // The momentum row is not: 2λ₀V − C_T over C_W with λ₀ at 9/8 is about 1/8.
        assert!((r[n_resp + 5] - 0.125).abs() < 0.02, "{}", r[n_resp + 5]);
    }

    /// Three states (M = P = 1, steady) at μ = 0.3: Pitt & Peters' structure. The
    /// longitudinal gradient κ_x = λ_c/λ₀ (λ₀ = √3 α_1^0, λ_c r̄ = φ_2^1 α_2^{1c},
    /// φ_2^1 = √(15/2) r̄) is positive, more inflow over the tail (ψ = 0) than over the
    /// nose, as every wake model has it; at zero hub moments the three-state matrix
    /// gives κ_x = L_c0/L_00 = (2π/3) X (the math module's doc; Pitt & Peters' own
    /// constants give (15π/32) X). The trimmed baseline's pitch moment is small beside
    /// its thrust (κ_x is 1.0006 of (2π/3) X, measured), so the test asks 1%: a sign
    /// slip in the cosine states, the forcing's azimuth or the skew would put it
    /// negative or near (15π/32) X (30% lower). The lateral gradient, driven by the roll moment alone, is
    /// printed with it.
    #[test]
    fn three_states_have_the_pitt_peters_gradient() {
        let (model, solution) = solved(0.3, 1, 0);
        let d = model.dynamic_inflow.as_ref().unwrap();
        let h = d.harmonics.len();
        let at = |r, j, sine| solution.inflow[d.set.position(r, j, sine).unwrap() * h];
        let lambda0 = 3f64.sqrt() * at(0, 1, false);
        let kx = 7.5f64.sqrt() * at(1, 2, false) / lambda0;
        let ky = 7.5f64.sqrt() * at(1, 2, true) / lambda0;
        let flow = DynamicInflow::flow(&solution.trim.to_array(), model.flight.advance_ratio);
        let x = flow.skew();
        let galerkin = 2.0 * PI / 3.0 * x;
        eprintln!(
            "X = {x:.5}: κ_x = {kx:.5} (2π/3 X = {galerkin:.5}, 15π/32 X = {:.5}), κ_y = {ky:.5}",
            15.0 * PI / 32.0 * x
        );
        assert!(kx > 0.0 && (kx / galerkin - 1.0).abs() < 0.01, "κ_x = {kx}");
    }

    /// Hover with the axisymmetric states alone (M = 0, P = 0, 2, …, 16): the disk mean
    /// of the induced inflow, ∫ λ_i 2r̄ dr̄, converges to momentum theory's λ₀ (the
    /// trim's, C_T/(2λ)) from the one state's 9/8 as radial states are added, as the math
    /// module documents for a uniform loading under linear theory (9/8, 1.050, 1.0122,
    /// 1.0046 at P = 0, 2, 8, 16). Measured on the blade's own loading with Peters–He's
    /// mass flow (V = 2λ for the states beyond (0,1)): 1.1250, 1.0582, 1.0256, 1.0167,
    /// 1.0108, 1.0060, 1.0041 at P = 0, 2, 4, 6, 8, 12, 16. The test asks 9/8 at P = 0
    /// (round-off, 1e-9), a strictly falling mean that stays above momentum theory, and
    /// within 0.5% of it at P = 16 (the documented rate gives 0.46%).
    #[test]
    fn hover_mean_inflow_converges_to_momentum_theory_with_radial_states() {
        let mut last = f64::INFINITY;
        for p in [0, 2, 4, 6, 8, 12, 16] {
            let (model, solution) = solved_with(0.0, 0, p, 0);
            let d = model.dynamic_inflow.as_ref().unwrap();
            // The midpoint rule on 2000 cells: exact to 1e-7 for these polynomials.
            let n = 2000;
            let mean: f64 = (0..n)
                .map(|i| {
                    let r = (i as f64 + 0.5) / n as f64;
                    d.induced(r, 0.0) * 2.0 * r / n as f64
                })
                .sum();
            let ratio = mean / solution.trim.inflow;
            if p == 0 {
                assert!((ratio - 9.0 / 8.0).abs() < 1e-9, "{ratio}");
            }
            assert!(ratio < last && ratio > 1.0, "P = {p}: {ratio} after {last}");
            last = ratio;
        }
        assert!(last < 1.005, "{last}");
    }
}
