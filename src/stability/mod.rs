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

pub mod sensitivity;

use faer::{Mat, c64};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::analysis::Analysis;
use crate::response::{ForwardFlight, Linearisation};
use crate::structure::DofKind;

/// The stability of one mode.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ModeStability {
    /// The kind of the mode that dominates the eigenvector.
    pub kind: DofKind,
    /// Its index among modes of that kind (1 is the lowest).
    pub index: usize,
    /// Frequency, /rev.
    pub frequency_per_rev: f64,
    /// Real part σ of the exponent, /rev (negative is stable).
    pub real_part: f64,
    /// Damping ratio −σ/√(σ² + ω²).
    pub damping_ratio: f64,
}

/// The stability report (`rotoropt stability --json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Stability {
    /// "hover eigenanalysis" or "Floquet".
    pub method: String,
    /// Whether every mode decays.
    pub stable: bool,
    /// One entry per characteristic exponent (one of each conjugate pair), in ascending
    /// frequency, labelled by the kept mode that dominates it.
    pub modes: Vec<ModeStability>,
}

/// Runge–Kutta steps a revolution for the transition matrix.
pub const FLOQUET_STEPS: usize = 720;

/// The linearised equations sampled where the method needs them: at ψ = 0 in hover, at
/// every half Runge–Kutta step of the revolution (ψ = jh/2, j = 0…2N) in forward flight.
pub(crate) struct Samples {
    pub hover: bool,
    pub steps: usize,
    pub at: Vec<Linearisation>,
}

impl Samples {
    pub fn new(analysis: &Analysis, steps: usize, force_floquet: bool) -> Self {
        let model = &analysis.model;
        let s = &analysis.solution;
        let hover = model.flight.advance_ratio == 0.0 && !force_floquet;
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
    pub fn matrix(&self) -> DMatrix<f64> {
        if self.hover {
            self.at[0].a.clone()
        } else {
            let a: Vec<&DMatrix<f64>> = self.at.iter().map(|l| &l.a).collect();
            propagate(&a, None, step_length(self.steps)).0
        }
    }
}

/// The largest ω h, the kept modes' highest frequency times the step, at which the
/// transition matrix is still worth having. Classical Runge–Kutta is stable on the
/// imaginary axis only for ω h < 2√2 ≈ 2.83: beyond it an undamped structural mode (the
/// axial modes at 22 and 67 /rev) grows by the integrator alone and the report would call
/// a stable blade unstable; 2.5 keeps a margin for the air's damping and the periodic
/// coefficients' variation.
pub const MAX_STEP_FREQUENCY: f64 = 2.5;

/// The fewest Runge–Kutta steps a revolution that resolve every kept mode of `model`
/// ([`MAX_STEP_FREQUENCY`]); 168 for the baseline, whose highest mode is axial 2 at
/// 66.6 /rev.
pub fn minimum_steps(model: &ForwardFlight) -> usize {
    let highest = model
        .modes
        .kept
        .iter()
        .map(|&i| model.modes.all[i].frequency_per_rev)
        .fold(0.0, f64::max);
    ((std::f64::consts::TAU * highest / MAX_STEP_FREQUENCY).ceil() as usize).max(16)
}

/// Refuses a Floquet analysis of `model` with too few Runge–Kutta steps to resolve its
/// kept modes (hover, an eigenanalysis, needs no steps).
pub fn check_steps(model: &ForwardFlight, steps: usize, force_floquet: bool) -> Result<(), String> {
    if model.flight.advance_ratio == 0.0 && !force_floquet {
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
        .map(|m| {
            (
                format!("{:?} {}", m.kind, m.kind_index).to_lowercase(),
                m.frequency_per_rev,
            )
        })
        .unwrap_or_default();
    Err(format!(
        "{steps} Runge–Kutta steps a revolution cannot resolve the kept mode {name} at \
         {frequency:.1}/rev (the integrator is stable only for ω h < {MAX_STEP_FREQUENCY}, and \
         beyond it a stable blade would be reported unstable): use at least {needed} steps, or \
         keep fewer high modes"
    ))
}

fn step_length(steps: usize) -> f64 {
    2.0 * std::f64::consts::PI / steps as f64
}

/// Classical Runge–Kutta for Φ′ = A(ψ)Φ, Φ(0) = I, over the revolution, with A sampled at
/// the half steps; given the samples' derivatives `da`, also the exact derivative of the
/// discrete recursion (each stage differentiated by the product rule).
pub(crate) fn propagate(
    a: &[&DMatrix<f64>],
    da: Option<&[DMatrix<f64>]>,
    h: f64,
) -> (DMatrix<f64>, Option<DMatrix<f64>>) {
    let n = a[0].nrows();
    let mut phi = DMatrix::<f64>::identity(n, n);
    let mut dphi = da.map(|_| DMatrix::<f64>::zeros(n, n));
    for k in 0..(a.len() - 1) / 2 {
        let (a0, a1, a2) = (a[2 * k], a[2 * k + 1], a[2 * k + 2]);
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
/// forward flight), one per conjugate pair (and per real exponent), labelled by the kept
/// mode that dominates each eigenvector.
pub(crate) fn exponents(
    model: &ForwardFlight,
    values: &[c64],
    vectors: &Mat<c64>,
    hover: bool,
) -> Vec<Exponent> {
    let m = model.modes_kept();
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut out = Vec::new();
    for (k, z) in values.iter().enumerate() {
        let (sigma, omega) = if hover {
            (z.re, z.im)
        } else {
            (z.norm().ln() / two_pi, z.im.atan2(z.re) / two_pi)
        };
        if omega < 0.0 {
            continue;
        }
        // Weigh each modal coordinate by its mode's ω² (with mass-normalised modes, its
        // share of the strain energy): a torsion-dominated motion drags the soft flap
        // coordinates along with large amplitudes but little energy.
        let total: f64 = (0..m)
            .map(|i| vectors[(i, k)].norm())
            .sum::<f64>()
            .max(1e-300);
        let slot = (0..m)
            .map(|j| {
                let f = model.modes.all[model.modes.kept[j]].frequency_per_rev;
                let w = vectors[(j, k)].norm() / total;
                (j, w * w * f * f)
            })
            .fold((0, 0.0), |acc, (j, v)| if v > acc.1 { (j, v) } else { acc })
            .0;
        let mode = &model.modes.all[model.modes.kept[slot]];
        // Floquet frequencies are known modulo 1/rev: take the branch nearest the mode's
        // own frequency (in hover the eigenvalue's is exact).
        let (frequency, frequency_sign) = if hover {
            (omega, 1.0)
        } else {
            let f = mode.frequency_per_rev;
            let branch = |w: f64| w + (f - w).round();
            let (a, b) = (branch(omega), branch(-omega));
            if (a.abs() - f).abs() <= (b.abs() - f).abs() {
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

/// Stability of a trimmed analysis; Floquet unless the advance ratio is zero (or
/// `force_floquet`).
pub fn stability(analysis: &Analysis, steps: usize, force_floquet: bool) -> Stability {
    let samples = Samples::new(analysis, steps, force_floquet);
    let modes = match eigen(&samples.matrix()) {
        Some((values, vectors)) => exponents(&analysis.model, &values, &vectors, samples.hover)
            .into_iter()
            .map(|e| e.mode)
            .collect(),
        None => Vec::new(),
    };
    report(samples.hover, modes)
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
