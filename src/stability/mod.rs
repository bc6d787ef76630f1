//! Aeroelastic stability of the trimmed blade: the equations of motion linearised about
//! the periodic solution (controls and inflow held), in the modal space.
//!
//! Hover: the coefficients are constant and the eigenvalues of A give the modes' decay
//! rates and frequencies. Forward flight: Floquet theory — the transition matrix over one
//! revolution by classical fourth-order Runge–Kutta on Φ′ = A(ψ)Φ (global error of order
//! h⁴; with 720 steps a revolution the kept flap, lag and torsion modes are resolved to
//! better than 1e-6 of their exponents), its eigenvalues z turned into characteristic
//! exponents ln z/(2π) = σ + iω, the frequency taken on the branch nearest the mode's
//! rotating natural frequency. Each eigenvalue is matched to the kept mode with the
//! largest share of its eigenvector's strain energy.
//!
//! [`sensitivity`] differentiates all of it exactly with respect to the design.

mod multiblade;
pub mod sensitivity;

use faer::{Mat, c64};
use nalgebra::DMatrix;

pub use crate::analysis::{ModeStability, Stability};

use crate::analysis::Analysis;
use crate::response::{ForwardFlight, Linearisation};
use crate::structure::DofKind;

/// Re-exported from [`crate::modes`], where modes get their names.
pub use crate::modes::mode_name;

/// Runge–Kutta steps a revolution for the transition matrix.
pub const FLOQUET_STEPS: usize = 720;

/// Which theory gives the stability at zero advance ratio, where the equations have
/// constant coefficients and both apply (forward flight is always Floquet theory).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InHover {
    /// One eigenanalysis of the constant-coefficient state matrix A: exact, and needs
    /// no Runge–Kutta steps; what every command uses.
    #[default]
    Eigenanalysis,
    /// Floquet theory all the same, the transition matrix over the revolution's steps:
    /// the check that the two agree.
    Floquet,
}

impl InHover {
    /// Whether the flight of `model` is analysed by its constant-coefficient
    /// eigenanalysis (hover, unless Floquet theory is asked for).
    /// With the Peters–He inflow states the coefficients are periodic in hover too (the
    /// states' azimuthal factors at each blade), so hover is Floquet theory there.
    pub fn eigenanalysis(self, model: &ForwardFlight) -> bool {
        model.flight.advance_ratio == 0.0
            && self == InHover::Eigenanalysis
            && !model.has_inflow_states()
    }
}

/// The linearised equations sampled where the method needs them: at ψ = 0 in hover, at
/// every half Runge–Kutta step of the revolution (ψ = jh/2, j = 0…2N) in forward flight.
pub(crate) struct Samples {
    pub hover: bool,
    pub steps: usize,
    pub(crate) at: Vec<Linearisation>,
}

impl Samples {
    pub(crate) fn new(analysis: &Analysis, steps: usize, in_hover: InHover) -> Self {
        let model = &analysis.model;
        let s = &analysis.solution;
        let hover = in_hover.eigenanalysis(model);
        let azimuths: Vec<f64> = if hover {
            vec![0.0]
        } else {
            let h = step_length(steps);
            (0..=2 * steps).map(|j| j as f64 * 0.5 * h).collect()
        };
        Samples {
            hover,
            steps,
            at: azimuths
                .into_iter()
                .map(|psi| model.linearisation(&s.nodal, &s.trim, psi))
                .collect(),
        }
    }

    /// The matrix whose eigenvalues are the answer: A in hover, the transition matrix
    /// over one revolution in forward flight.
    pub(crate) fn matrix(&self) -> DMatrix<f64> {
        if self.hover {
            self.at[0].a.clone()
        } else {
            let a: Vec<&DMatrix<f64>> = self.at.iter().map(|l| &l.a).collect();
            propagate(a.len(), |j| a[j], None, step_length(self.steps)).0
        }
    }
}

/// The largest ω h, the kept modes' highest frequency times the step, at which the
/// transition matrix is still worth having. Classical Runge–Kutta is stable on the
/// imaginary axis only for ω h < 2√2 ≈ 2.83: beyond it an undamped structural mode (the
/// axial modes at 22 and 67 /rev) grows by the integrator alone and the report would call
/// a stable blade unstable; 2.5 keeps a margin for the air's damping and the periodic
/// coefficients' variation.
pub(crate) const MAX_STEP_FREQUENCY: f64 = 2.5;

/// The fewest Runge–Kutta steps a revolution that resolve every kept mode of `model`
/// ([`MAX_STEP_FREQUENCY`]); 168 for the baseline, whose highest mode is axial 2 at
/// 66.6 /rev.
pub(crate) fn minimum_steps(model: &ForwardFlight) -> usize {
    let highest = model
        .modes
        .kept
        .iter()
        .map(|&i| model.modes.all[i].frequency_per_rev)
        .fold(0.0, f64::max)
        // The unsteady-lift states' real exponents (classical Runge–Kutta is stable on
        // the negative real axis to 2.78, beyond the same bound).
        .max(model.lag_rate_bound());
    ((std::f64::consts::TAU * highest / MAX_STEP_FREQUENCY).ceil() as usize).max(16)
}

/// Why the damping derivatives refuse Peters–He inflow: the stability analysis carries
/// the N_b blades and the inflow states together ([`multiblade`]), and the derivative of
/// that coupled system along a design variable is not yet written.
pub const INFLOW_STATES_NOT_IN_STABILITY: &str = "flight.inflow = \"peters_he\": the \
    damping derivatives do not yet carry the Peters–He inflow states (the stability \
    analysis does, with every blade; its derivative along the design is not written): use \
    \"uniform\", \"drees\" or \"pitt_peters\" for damping derivatives and damping \
    constraints";

/// Refuses a model whose damping derivatives this code does not compute: one with
/// Peters–He inflow states ([`INFLOW_STATES_NOT_IN_STABILITY`]).
pub fn check_derivatives_model(model: &ForwardFlight) -> Result<(), String> {
    if model.has_inflow_states() {
        return Err(INFLOW_STATES_NOT_IN_STABILITY.to_string());
    }
    Ok(())
}

/// Refuses a Floquet analysis of `model` with too few Runge–Kutta steps to resolve its
/// kept modes and its unsteady-lift states' relaxation (hover, an eigenanalysis, needs no
/// steps), or, with the Peters–He inflow states, with half steps a revolution that are
/// not a multiple of the blades.
pub fn check_steps(model: &ForwardFlight, steps: usize, in_hover: InHover) -> Result<(), String> {
    multiblade::check_steps(model, steps)?;
    if in_hover.eigenanalysis(model) {
        return Ok(());
    }
    let needed = minimum_steps(model);
    if steps >= needed {
        return Ok(());
    }
    let (name, frequency) = model
        .modes
        .kept
        .iter()
        .map(|&i| &model.modes.all[i])
        .max_by(|a, b| a.frequency_per_rev.total_cmp(&b.frequency_per_rev))
        .map(|m| (mode_name(m.kind, m.kind_index), m.frequency_per_rev))
        .unwrap_or_default();
    let fastest = if model.lag_rate_bound() > frequency {
        format!(
            "the unsteady-lift states, which relax at up to {:.1}/rev",
            model.lag_rate_bound()
        )
    } else {
        format!("the kept mode {name} at {frequency:.1}/rev")
    };
    Err(format!(
        "{steps} Runge–Kutta steps a revolution cannot resolve {fastest} (the integrator \
         is stable only for ω h < {MAX_STEP_FREQUENCY}, and beyond it a stable blade would be \
         reported unstable): use at least {needed} steps, or keep fewer high modes"
    ))
}

fn step_length(steps: usize) -> f64 {
    2.0 * std::f64::consts::PI / steps as f64
}

/// Classical Runge–Kutta for Φ′ = A(ψ)Φ, Φ(0) = I, over the revolution, with A sampled at
/// the half steps; given the samples' derivatives `da`, also the exact derivative of the
/// discrete recursion (each stage differentiated by the product rule).
pub(crate) fn propagate<M: std::borrow::Borrow<DMatrix<f64>>>(
    samples: usize,
    a: impl Fn(usize) -> M,
    da: Option<&[DMatrix<f64>]>,
    h: f64,
) -> (DMatrix<f64>, Option<DMatrix<f64>>) {
    let n = a(0).borrow().nrows();
    let mut phi = DMatrix::<f64>::identity(n, n);
    let mut dphi = da.map(|_| DMatrix::<f64>::zeros(n, n));
    for k in 0..(samples - 1) / 2 {
        let (a0, a1, a2) = (a(2 * k), a(2 * k + 1), a(2 * k + 2));
        let (a0, a1, a2) = (a0.borrow(), a1.borrow(), a2.borrow());
        let y2 = &phi + (a0 * &phi) * (0.5 * h);
        let k1 = a0 * &phi;
        let k2 = a1 * &y2;
        let y3 = &phi + &k2 * (0.5 * h);
        let k3 = a1 * &y3;
        let y4 = &phi + &k3 * h;
        let k4 = a2 * &y4;
        if let (Some(dphi), Some(da)) = (dphi.as_mut(), da) {
            let (d0, d1, d2) = (&da[2 * k], &da[2 * k + 1], &da[2 * k + 2]);
            let dk1 = d0 * &phi + a0 * &*dphi;
            let dk2 = d1 * &y2 + a1 * (&*dphi + &dk1 * (0.5 * h));
            let dk3 = d1 * &y3 + a1 * (&*dphi + &dk2 * (0.5 * h));
            let dk4 = d2 * &y4 + a2 * (&*dphi + &dk3 * h);
            *dphi += (dk1 + dk2 * 2.0 + dk3 * 2.0 + dk4) * (h / 6.0);
        }
        phi += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    (phi, dphi)
}

/// One labelled characteristic exponent and where it came from.
pub(crate) struct Exponent {
    /// Which eigenvalue of the matrix.
    pub eigen: usize,
    /// Its report.
    pub mode: ModeStability,
    /// ±1: the reported frequency moves as this times Im(ln z)/2π (Floquet) or Im λ
    /// (hover), by the branch it was taken on.
    pub frequency_sign: f64,
}

/// Eigenvalues and right eigenvectors (columns) of a real matrix.
pub(crate) fn eigen(a: &DMatrix<f64>) -> Option<(Vec<c64>, Mat<c64>)> {
    let n = a.nrows();
    let mat = Mat::from_fn(n, n, |i, j| a[(i, j)]);
    let e = mat.eigen().ok()?;
    let values = (0..n).map(|k| e.S().column_vector()[k]).collect();
    Some((values, e.U().to_owned()))
}

/// The exponents of the eigenvalues of `matrix` (A in hover, the transition matrix in
/// forward flight), one per conjugate pair (and per real exponent), each labelled by a
/// kept mode: the labels are assigned together, maximising the total share of the
/// eigenvectors' strain energy the labelled modes hold ([`crate::assignment`]), so every
/// kept mode labels exactly one exponent. A mode whose exponents have split into two real
/// ones (its frequency locked to a multiple of ½/rev) labels both, marked locked; two
/// exponents at one frequency whose eigenvectors each hold much of the other's mode are
/// marked as coalesced with each other.
pub(crate) fn exponents(
    model: &ForwardFlight,
    values: &[c64],
    vectors: &Mat<c64>,
    hover: bool,
) -> Vec<Exponent> {
    let own = lag_state_exponents(model, values, vectors);
    exponents_besides(model, values, vectors, hover, &own)
}

/// [`exponents`] with the eigenvalues that are not the blade's own (`own[k]`: the
/// unsteady-lift states', the inflow states') left out by the caller.
pub(crate) fn exponents_besides(
    model: &ForwardFlight,
    values: &[c64],
    vectors: &Mat<c64>,
    hover: bool,
    own: &[bool],
) -> Vec<Exponent> {
    let m = model.modes_kept();
    let kept: Vec<&crate::modes::Mode> = model
        .modes
        .kept
        .iter()
        .map(|&i| &model.modes.all[i])
        .collect();
    let two_pi = 2.0 * std::f64::consts::PI;
    // Multipliers below the transition matrix's round-off give no exponent, only a bound.
    let floor = if hover {
        0.0
    } else {
        UNRESOLVED_MULTIPLIER * values.iter().map(|z| z.norm()).fold(0.0, f64::max)
    };
    // (eigenvalue, σ, ω) of one of each conjugate pair; a real eigenvalue is its own
    // conjugate, whatever the sign of its zero imaginary part; the states' own exponents
    // left out.
    let candidates: Vec<(usize, f64, f64)> = values
        .iter()
        .enumerate()
        .filter(|&(k, _)| !own[k])
        .filter_map(|(k, z)| {
            let (sigma, omega) = if hover {
                (z.re, z.im)
            } else {
                (z.norm().ln() / two_pi, z.im.atan2(z.re) / two_pi)
            };
            let omega = if z.im == 0.0 { omega.abs() } else { omega };
            (omega >= 0.0).then_some((k, sigma, omega))
        })
        .collect();
    // Weigh each modal coordinate by its mode's ω² (with mass-normalised modes, its share
    // of the strain energy): a torsion-dominated motion drags the soft flap coordinates
    // along with large amplitudes but little energy.
    let shares: Vec<Vec<f64>> = candidates
        .iter()
        .map(|&(k, _, _)| {
            let energy: Vec<f64> = (0..m)
                .map(|j| {
                    let f = kept[j].frequency_per_rev;
                    vectors[(j, k)].norm_sqr() * f * f
                })
                .collect();
            let total = energy.iter().sum::<f64>().max(1e-300);
            energy.iter().map(|e| e / total).collect()
        })
        .collect();
    let by_mode: Vec<Vec<f64>> = (0..m)
        .map(|j| shares.iter().map(|s| s[j]).collect())
        .collect();
    let mut label: Vec<Option<usize>> = vec![None; candidates.len()];
    for (j, e) in crate::assignment::maximise(&by_mode)
        .into_iter()
        .enumerate()
    {
        if let Some(e) = e {
            label[e] = Some(j);
        }
    }
    let real = |e: usize| values[candidates[e].0].im == 0.0;
    let mut locked = vec![false; candidates.len()];
    for e in 0..candidates.len() {
        if label[e].is_some() {
            continue;
        }
        // With unsteady lift the round-off cluster also holds the fast states' own
        // exponents (multipliers near e^{-50}), whose eigenvectors are noise that no share
        // can tell from a blade mode's: left over and unresolved, they are not reported.
        if own.contains(&true) && values[candidates[e].0].norm() < floor {
            continue;
        }
        // Left over: the second real exponent of a locked mode, whose partner is the
        // labelled real exponent holding most of the same modes. (Usually both sit at one
        // multiple of ½/rev; a mode the integrator damps to round-off, axial 2 at 180 steps,
        // leaves two real exponents of either sign.)
        let partner = (0..candidates.len())
            .filter(|&a| label[a].is_some() && !locked[a])
            .filter(|&a| real(a) && real(e))
            .max_by(|&a, &b| {
                let overlap =
                    |x: usize| -> f64 { (0..m).map(|j| shares[x][j].min(shares[e][j])).sum() };
                overlap(a).total_cmp(&overlap(b))
            });
        match partner {
            Some(a) => {
                label[e] = label[a];
                locked[a] = true;
                locked[e] = true;
            }
            // More exponents than modes for another reason: the largest share.
            None => {
                label[e] = (0..m).max_by(|&a, &b| shares[e][a].total_cmp(&shares[e][b]));
            }
        }
    }
    let partner = coalesced_pairs(&candidates, &label, &locked, &shares, &kept, hover);
    let mut out = Vec::new();
    for (e, &(k, sigma, omega)) in candidates.iter().enumerate() {
        let Some(slot) = label[e] else { continue };
        let mode = kept[slot];
        // Floquet frequencies are known modulo 1/rev: take the branch nearest the mode's
        // own frequency, or for a coalesced pair the two modes' mean, where both exponents
        // sit (in hover the eigenvalue's is exact).
        let target = match partner[e] {
            Some(p) => {
                0.5 * (mode.frequency_per_rev + kept[label[p].unwrap_or(slot)].frequency_per_rev)
            }
            None => mode.frequency_per_rev,
        };
        let unresolved = values[k].norm() < floor;
        let (sigma, omega) = if unresolved {
            (floor.ln() / two_pi, target)
        } else {
            (sigma, omega)
        };
        let (frequency, frequency_sign) = if hover {
            (omega, 1.0)
        } else {
            let branch = |w: f64| w + (target - w).round();
            let (a, b) = (branch(omega), branch(-omega));
            if (a.abs() - target).abs() <= (b.abs() - target).abs() {
                (a.abs(), a.signum())
            } else {
                (b.abs(), -b.signum())
            }
        };
        out.push(Exponent {
            eigen: k,
            mode: ModeStability {
                kind: mode.kind,
                index: mode.kind_index,
                frequency_per_rev: frequency,
                real_part: sigma,
                damping_ratio: -sigma / sigma.hypot(frequency),
                locked: locked[e],
                coalesced_with: partner[e]
                    .and_then(|p| label[p])
                    .map(|j| mode_name(kept[j].kind, kept[j].kind_index)),
                unresolved,
                multiblade: None,
            },
            frequency_sign,
        });
    }
    out.sort_by(|a, b| {
        a.mode
            .frequency_per_rev
            .total_cmp(&b.mode.frequency_per_rev)
    });
    out
}

/// The smallest multiplier, as a fraction of the largest, whose Floquet exponent is
/// reported: the transition matrix is a product of the revolution's Runge–Kutta steps, so
/// its eigenvalues carry round-off of about 10⁻¹⁵ of the largest, and below 10⁻¹² of it an
/// exponent's real part would be off by more than 10⁻⁴/rev (at 10⁻¹⁵, by up to 20%, as the
/// 67/rev axial mode's is at 180 steps). Such a mode decays faster than the steps resolve.
pub const UNRESOLVED_MULTIPLIER: f64 = 1e-12;

/// Which of the eigenvalues `values` (eigenvectors `vectors`, columns) are the
/// unsteady-lift states' own: real ones (each state is a first-order relaxation, and the
/// blade's coupling moves its exponent along the real axis: a blade mode is a complex
/// pair, or a real pair when locked), as many as there are states, those with the largest
/// share in the states ([`lag_share`]). A complex pair is never taken: a torsion mode
/// drives the states hard enough to hold half its weight in them, and where the Floquet
/// steps damp a stiff axial mode to round-off its eigenvectors are noise that a plain
/// ranking by share would leave to the blade while taking a real blade mode for a state.
/// None with quasi-steady lift.
pub(crate) fn lag_state_exponents(
    model: &ForwardFlight,
    values: &[c64],
    vectors: &Mat<c64>,
) -> Vec<bool> {
    let mut own = vec![false; values.len()];
    let lag_weights = model.lag_weights();
    if lag_weights.is_empty() {
        return own;
    }
    let share: Vec<f64> = (0..values.len())
        .map(|k| lag_share(model, &lag_weights, vectors, k))
        .collect();
    let mut order: Vec<usize> = (0..values.len()).filter(|&k| values[k].im == 0.0).collect();
    order.sort_by(|&a, &b| share[b].total_cmp(&share[a]));
    for &k in order.iter().take(lag_weights.len()) {
        own[k] = true;
    }
    own
}

/// The share of eigenvector `k`'s weight in the unsteady-lift states: their spanwise
/// ∫|z|² against it and the modal coordinates' Σ ω²|p|² + |ṗ|². A blade mode drives the
/// states by its downwash (a torsion mode strongly), a state's own exponent moves the
/// blade little, so the states' own exponents are the eigenvectors of the largest share,
/// as many as there are states.
fn lag_share(model: &ForwardFlight, lag_weights: &[f64], vectors: &Mat<c64>, k: usize) -> f64 {
    let (modal, lag) = modal_and_lag_weights(model, lag_weights, vectors, k);
    lag / (modal + lag).max(1e-300)
}

/// Eigenvector `k`'s weight in the modal coordinates, Σ ω²|p|² + |ṗ|², and in the
/// unsteady-lift states, their spanwise ∫|z|² (rows as one blade's state).
pub(crate) fn modal_and_lag_weights(
    model: &ForwardFlight,
    lag_weights: &[f64],
    vectors: &Mat<c64>,
    k: usize,
) -> (f64, f64) {
    let m = model.modes_kept();
    let modal: f64 = (0..m)
        .map(|j| {
            let f = model.modes.all[model.modes.kept[j]].frequency_per_rev;
            vectors[(j, k)].norm_sqr() * f * f + vectors[(m + j, k)].norm_sqr()
        })
        .sum();
    let lag: f64 = lag_weights
        .iter()
        .enumerate()
        .map(|(i, w)| w * vectors[(2 * m + i, k)].norm_sqr())
        .sum();
    (modal, lag)
}

/// The share of its own mode's energy the other exponent of a pair must hold, both ways,
/// for the two to count as coalesced.
const COALESCED_SHARE: f64 = 0.1;

/// How close (a fraction of the modes' mean frequency) two exponents' frequencies must be
/// for them to count as coalesced. The torsion/second-lag flutter pairs of an aft c.g.
/// (35 and 40% chord, hover and μ = 0.3) sit within 0.7%; strongly coupled modes still
/// apart, such as lag 2 and torsion 1 4% apart on the shipped optimisation's path, each
/// keep their own damping.
const COALESCED_GAP: f64 = 0.02;

/// For each candidate exponent, the one it has coalesced with: two labelled exponents,
/// neither locked, at one frequency (modulo 1/rev in forward flight, of either sign), each
/// holding at least [`COALESCED_SHARE`] of the other's mode. Pairs are taken by the
/// smaller of the two mutual shares, largest first, so an exponent joins one pair at most.
fn coalesced_pairs(
    candidates: &[(usize, f64, f64)],
    label: &[Option<usize>],
    locked: &[bool],
    shares: &[Vec<f64>],
    kept: &[&crate::modes::Mode],
    hover: bool,
) -> Vec<Option<usize>> {
    let gap = |a: f64, b: f64| -> f64 {
        if hover {
            (a - b).abs()
        } else {
            let wrapped = |d: f64| (d - d.round()).abs();
            wrapped(a - b).min(wrapped(a + b))
        }
    };
    let mut pairs = Vec::new();
    for a in 0..candidates.len() {
        for b in a + 1..candidates.len() {
            let (Some(ja), Some(jb)) = (label[a], label[b]) else {
                continue;
            };
            if locked[a] || locked[b] || ja == jb {
                continue;
            }
            let mutual = shares[a][jb].min(shares[b][ja]);
            let mean = 0.5 * (kept[ja].frequency_per_rev + kept[jb].frequency_per_rev);
            if mutual >= COALESCED_SHARE
                && gap(candidates[a].2, candidates[b].2) <= COALESCED_GAP * mean
            {
                pairs.push((mutual, a, b));
            }
        }
    }
    pairs.sort_by(|x, y| y.0.total_cmp(&x.0));
    let mut partner = vec![None; candidates.len()];
    for (_, a, b) in pairs {
        if partner[a].is_none() && partner[b].is_none() {
            partner[a] = Some(b);
            partner[b] = Some(a);
        }
    }
    partner
}

/// The method of a stability analysis with the Peters–He inflow states.
pub const COUPLED_METHOD: &str = "Floquet, every blade with the Peters–He inflow states \
    (each mode's least damped multiblade copy)";

/// Stability of a trimmed analysis; Floquet theory unless the advance ratio is zero
/// (there as `in_hover` says).
///
/// With unsteady lift the state holds the lag states too (y = (δp, δṗ, δz)); their own
/// exponents, real and decaying, are not reported. With the Peters–He inflow the N_b
/// blades and the inflow states are one periodic system ([`multiblade`]), by Floquet
/// theory in hover as well.
pub fn stability(analysis: &Analysis, steps: usize, in_hover: InHover) -> Stability {
    if analysis.model.has_inflow_states() {
        let modes = multiblade::modes(analysis, steps);
        return Stability {
            method: COUPLED_METHOD.to_string(),
            stable: !modes.is_empty() && modes.iter().all(|m| m.real_part < 0.0),
            modes,
        };
    }
    let samples = Samples::new(analysis, steps, in_hover);
    let modes = match eigen(&samples.matrix()) {
        Some((values, vectors)) => exponents(&analysis.model, &values, &vectors, samples.hover)
            .into_iter()
            .map(|e| e.mode)
            .collect(),
        None => Vec::new(),
    };
    report(samples.hover, modes)
}

impl Stability {
    /// What the table alone does not say: which modes are locked, which have coalesced
    /// and which of a coalesced pair grows.
    pub fn notes(&self) -> Vec<String> {
        let mut notes = Vec::new();
        for (k, m) in self.modes.iter().enumerate() {
            let name = mode_name(m.kind, m.index);
            let first = !self.modes[..k]
                .iter()
                .any(|o| o.kind == m.kind && o.index == m.index);
            // An unresolved mode's exponents (one, or two real ones as if locked) are noise
            // but for the bound they lie below.
            if m.unresolved {
                if first {
                    notes.push(format!(
                        "{name} decays faster than the revolution's steps resolve (its multiplier is below 1e-12 of the largest): its real part is only known to be below {:.3}/rev",
                        m.real_part
                    ));
                }
                continue;
            }
            if m.locked && first {
                notes.push(format!(
                    "{name} is locked at {:.4}/rev (a multiple of ½/rev): its two real exponents both carry its label",
                    m.frequency_per_rev
                ));
            }
            let Some(partner) = &m.coalesced_with else {
                continue;
            };
            let Some(other) = self.modes[k + 1..]
                .iter()
                .find(|o| &mode_name(o.kind, o.index) == partner)
            else {
                continue;
            };
            let (faster, slower) = if m.real_part >= other.real_part {
                (m, other)
            } else {
                (other, m)
            };
            let growth = if slower.real_part >= 0.0 {
                format!("both grow, {} faster", mode_name(faster.kind, faster.index))
            } else if faster.real_part >= 0.0 {
                format!("{} grows", mode_name(faster.kind, faster.index))
            } else {
                format!(
                    "both decay, {} the slower",
                    mode_name(faster.kind, faster.index)
                )
            };
            notes.push(format!(
                "{name} and {partner} have coalesced at {:.4}/rev: {growth}; a damping constraint on either sees {}",
                0.5 * (m.frequency_per_rev + other.frequency_per_rev),
                mode_name(faster.kind, faster.index)
            ));
        }
        notes
    }
}

/// For each label (kind, index) among `modes`, the position of the exponent a damping
/// constraint on it sees: its own, or where the mode is locked (two exponents) or has
/// coalesced with another (its exponent and its partner's), the least damped of them.
/// `label`, `partner` and `damping` read an entry's label, its coalesced partner's name
/// and its damping ratio.
pub(crate) fn governing<T>(
    modes: &[T],
    label: impl Fn(&T) -> (DofKind, usize),
    partner: impl Fn(&T) -> Option<String>,
    damping: impl Fn(&T) -> f64,
) -> std::collections::BTreeMap<(DofKind, usize), usize> {
    let mut out = std::collections::BTreeMap::new();
    for m in modes {
        let own = label(m);
        if out.contains_key(&own) {
            continue;
        }
        let chosen = seen_by(modes, &label, &partner, own)
            .into_iter()
            .min_by(|&a, &b| damping(&modes[a]).total_cmp(&damping(&modes[b])))
            .expect("the mode itself is seen");
        out.insert(own, chosen);
    }
    out
}

/// The positions of the exponents among `modes` that a damping constraint on the label
/// `own` chooses from ([`governing`]): those labelled `own` and their coalesced partners.
pub(crate) fn seen_by<T>(
    modes: &[T],
    label: impl Fn(&T) -> (DofKind, usize),
    partner: impl Fn(&T) -> Option<String>,
    own: (DofKind, usize),
) -> Vec<usize> {
    let partners: Vec<String> = modes
        .iter()
        .filter(|o| label(o) == own)
        .filter_map(&partner)
        .collect();
    (0..modes.len())
        .filter(|&o| {
            let (kind, index) = label(&modes[o]);
            (kind, index) == own || partners.contains(&mode_name(kind, index))
        })
        .collect()
}

fn report(hover: bool, modes: Vec<ModeStability>) -> Stability {
    Stability {
        method: if hover {
            "hover eigenanalysis"
        } else {
            "Floquet"
        }
        .to_string(),
        stable: !modes.is_empty() && modes.iter().all(|m| m.real_part < 0.0),
        modes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::unsteady::POLES;
    use crate::problem::{Problem, UnsteadyLift};
    use crate::response::NewtonSettings;

    /// In hover the lag states' own exponents are Jones' poles in the rotor's time,
    /// −b_i|w|/b at each aerodynamic point, |w| = √(x² + λ²) the hovering section's wind
    /// (rotation and uniform inflow) and b the semichord: Jones' indicial lift
    /// 1 − A₁e^{−b₁s} − A₂e^{−b₂s} in semichords travelled s = |w|ψ/b. On the baseline:
    ///
    /// - the linearisation's lag block is that diagonal (each state relaxes alone, at its
    ///   own point's speed, with no other state in its equation), its entries within
    ///   3e-3 of the closed form, which leaves out the blade's steady deflection (the
    ///   coning tips the inflow out of the root sections' plane, −1.6e-3 there) and the
    ///   three-quarter-chord point's own wind in |w|: 1.9e-3 at most, observed;
    /// - the eigenvalues identified as the states' own are real and negative and, sorted,
    ///   each within 3% of the sorted closed-form poles: the blade couples each state to
    ///   itself through its point's airloads and the blade's response at the state's
    ///   rate, most where that rate is near a heavily damped blade mode's
    ///   (1.8% observed at 1.5/rev, beside flap 1 at |s| ≈ 1.1/rev; 0.9% at the fast
    ///   poles near 10/rev, beyond torsion 1);
    /// - the identification is unambiguous: every eigenvector taken as a state's own holds
    ///   more of its weight in the states than every one left to the blade modes.
    #[test]
    fn hover_lag_state_exponents_are_jones_poles() {
        let mut problem = Problem::from_json(
            include_str!("../../problems/lim-chopra-baseline.json"),
            "problems/lim-chopra-baseline.json",
        )
        .unwrap();
        problem.flight.advance_ratio = 0.0;
        problem.airfoil.unsteady_lift = UnsteadyLift::Jones;
        let analysis = Analysis::run(&problem, &NewtonSettings::default()).unwrap();
        let model = &analysis.model;
        let a = Samples::new(&analysis, 1, InHover::Eigenanalysis).matrix();
        let (states, count) = (2 * model.modes_kept(), model.lag_states());
        assert_eq!(a.nrows(), states + count);
        let inflow = analysis.solution.trim.inflow;
        let semichord = 0.5 * problem.rotor.chord;
        let poles: Vec<f64> = model
            .lag_radii()
            .iter()
            .enumerate()
            .map(|(c, x)| -POLES[c % 2] * x.hypot(inflow) / semichord)
            .collect();
        assert_eq!(poles.len(), count);
        let mut worst_diagonal = 0.0_f64;
        for c in 0..count {
            for r in 0..count {
                let entry = a[(states + r, states + c)];
                if r == c {
                    worst_diagonal = worst_diagonal.max((entry / poles[c] - 1.0).abs());
                } else {
                    assert_eq!(entry, 0.0, "state {r} sees state {c}");
                }
            }
        }
        let (values, vectors) = eigen(&a).unwrap();
        let own = lag_state_exponents(model, &values, &vectors);
        let mut got: Vec<f64> = Vec::new();
        for (k, z) in values.iter().enumerate().filter(|&(k, _)| own[k]) {
            assert!(z.re < 0.0 && z.im.abs() <= 1e-9 * z.re.abs(), "{k}: {z}");
            got.push(z.re);
        }
        let mut want = poles.clone();
        got.sort_by(f64::total_cmp);
        want.sort_by(f64::total_cmp);
        let worst_pole = got
            .iter()
            .zip(&want)
            .map(|(g, w)| (g / w - 1.0).abs())
            .fold(0.0, f64::max);
        let weights = model.lag_weights();
        let share = |k: usize| lag_share(model, &weights, &vectors, k);
        let least_own = (0..values.len())
            .filter(|&k| own[k])
            .map(share)
            .fold(f64::INFINITY, f64::min);
        let most_blade = (0..values.len())
            .filter(|&k| !own[k])
            .map(share)
            .fold(0.0, f64::max);
        eprintln!(
            "lag block against the closed form {worst_diagonal:e}, own exponents {worst_pole:e}; \
             shares: own at least {least_own:.4}, blade at most {most_blade:.4}"
        );
        assert!(worst_diagonal < 3e-3, "{worst_diagonal:e}");
        assert!(worst_pole < 0.03, "{got:?}\n{want:?}");
        assert!(least_own > most_blade, "{least_own} vs {most_blade}");
    }
}
