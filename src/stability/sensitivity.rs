//! Exact design derivatives of each mode's damping: the whole chain differentiated.
//!
//! The design changes the modes, the stretched equilibrium and the section (the design
//! tangent), and through them the periodic response and trim (their total derivatives
//! dz/dD from the direct solve, [`crate::sensitivity::direct_solves`]), hence A(ψ)
//! (`crate::response::ForwardFlight::linearised_derivative`, exact, no Hessian). In forward flight the
//! Runge–Kutta recursion for the transition matrix Φ is differentiated stage by stage, so
//! dΦ is the exact derivative of the discrete Φ; in hover A's own derivative is used.
//! An eigenvalue z with right and left eigenvectors x and y (yᴴΦ = zyᴴ, from the
//! transposed problem) moves by dz = yᴴ dΦ x / yᴴx; then σ = ln|z|/2π, ω = arg z/2π
//! (hover: σ + iω = λ) and the damping ratio ζ = −σ/√(σ² + ω²).
//!
//! Cost: per design variable and per azimuth sample, one dual and 2m hyper-dual
//! evaluations of the equations of motion, against one Hessian and 2m dual evaluations
//! for the sample itself.

use std::collections::BTreeMap;

use faer::{Mat, c64};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::{Exponent, InHover, Samples, eigen, exponents, propagate, step_length};
use crate::analysis::Analysis;
use crate::output::Output;
use crate::problem::{DesignVariable, Problem};
use crate::response::NewtonSettings;
use crate::sensitivity::{self, DirectSolves, Gradient, SensitivityError};
use crate::structure::DofKind;

/// One mode's stability and its gradients over the design variables.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ModeSensitivity {
    /// The kind of the mode that dominates the eigenvector.
    pub kind: DofKind,
    /// Its index among modes of that kind.
    pub index: usize,
    /// Frequency, /rev.
    pub frequency_per_rev: Gradient,
    /// Real part σ of the exponent, /rev.
    pub real_part: Gradient,
    /// Damping ratio −σ/√(σ² + ω²).
    pub damping_ratio: Gradient,
    /// As [`super::ModeStability::locked`].
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub locked: bool,
    /// As [`super::ModeStability::coalesced_with`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coalesced_with: Option<String>,
    /// Whether the exponent is below what the transition matrix resolves
    /// ([`super::ModeStability::unresolved`]): its value is a bound and its gradients are
    /// zero (a bound that holds for every nearby design).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub unresolved: bool,
}

/// Damping derivatives of every mode (`rotoropt stability --sensitivities --json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StabilitySensitivities {
    /// "hover eigenanalysis" or "Floquet".
    pub method: String,
    /// Names of the design variables, e.g. `ei_lag[3]`.
    pub design_variables: Vec<String>,
    /// One entry per characteristic exponent, as in [`super::Stability::modes`].
    pub modes: Vec<ModeSensitivity>,
}

/// Why damping derivatives could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum StabilitySensitivityError {
    /// The trimmed analysis or its state derivatives failed.
    #[error(transparent)]
    Sensitivity(#[from] SensitivityError),
    /// The eigenproblem failed.
    #[error("the eigenvalues of the {0} matrix could not be computed")]
    Eigen(&'static str),
    /// An eigenvalue is repeated (its left and right eigenvectors are orthogonal), so its
    /// derivative is not defined.
    #[error(
        "the {kind} {index} exponent is a repeated eigenvalue (z = {re} + {im}i): its derivative is not defined"
    )]
    Repeated {
        /// The mode's kind.
        kind: DofKind,
        /// Its index.
        index: usize,
        /// The eigenvalue's real part.
        re: f64,
        /// Its imaginary part.
        im: f64,
    },
}

/// Damping derivatives of a trimmed analysis along the design variables whose direct
/// solves are given (`names` labels them), with `steps` Runge–Kutta steps a revolution;
/// at zero advance ratio as `in_hover` says.
pub fn stability_sensitivities(
    analysis: &Analysis,
    solves: &DirectSolves,
    names: &[String],
    steps: usize,
    in_hover: InHover,
) -> Result<StabilitySensitivities, StabilitySensitivityError> {
    let model = &analysis.model;
    let solution = &analysis.solution;
    let samples = Samples::new(analysis, steps, in_hover);
    let what = if samples.hover { "state" } else { "transition" };
    let matrix = samples.matrix();
    let (values, right) = eigen(&matrix).ok_or(StabilitySensitivityError::Eigen(what))?;
    let labelled = exponents(model, &values, &right, samples.hover);
    let (left_values, left) =
        eigen(&matrix.transpose()).ok_or(StabilitySensitivityError::Eigen(what))?;
    // Each exponent's left eigenvector: the transposed problem's eigenvector with the
    // same eigenvalue (wᵀΦ = zwᵀ, so y = w̄ and yᴴ = wᵀ).
    let left_of = |k: usize| {
        let z = values[k];
        (0..left_values.len())
            .min_by(|&a, &b| {
                (left_values[a] - z)
                    .norm()
                    .total_cmp(&(left_values[b] - z).norm())
            })
            .expect("the matrix is not empty")
    };
    let n = matrix.nrows();
    let column = |u: &Mat<c64>, k: usize| -> Vec<c64> { (0..n).map(|i| u[(i, k)]).collect() };
    let pairs: Vec<(Vec<c64>, Vec<c64>, c64)> = labelled
        .iter()
        .map(|e| {
            let x = column(&right, e.eigen);
            let w = column(&left, left_of(e.eigen));
            let wx: c64 = (0..n).map(|i| w[i] * x[i]).sum();
            let scale =
                (0..n).map(|i| w[i].norm()).sum::<f64>() * (0..n).map(|i| x[i].norm()).sum::<f64>();
            // An unresolved exponent's eigenvector is noise; it gets no derivative.
            if wx.norm() <= 1e-10 * scale && !e.mode.unresolved {
                return Err(StabilitySensitivityError::Repeated {
                    kind: e.mode.kind,
                    index: e.mode.index,
                    re: values[e.eigen].re,
                    im: values[e.eigen].im,
                });
            }
            Ok((w, x, wx))
        })
        .collect::<Result<_, _>>()?;

    let two_pi = 2.0 * std::f64::consts::PI;
    let mut gradients = vec![[Vec::new(), Vec::new(), Vec::new()]; labelled.len()];
    for (tangent, d_state) in solves.tangents.iter().zip(&solves.states) {
        let da: Vec<DMatrix<f64>> = samples
            .at
            .iter()
            .map(|at| {
                model.linearised_derivative(tangent, &solution.nodal, &solution.trim, d_state, at)
            })
            .collect();
        let d_matrix = if samples.hover {
            da[0].clone()
        } else {
            let a: Vec<&DMatrix<f64>> = samples.at.iter().map(|l| &l.a).collect();
            propagate(&a, Some(&da), step_length(steps))
                .1
                .expect("derivatives were given")
        };
        for ((e, (w, x, wx)), out) in labelled.iter().zip(&pairs).zip(&mut gradients) {
            if e.mode.unresolved {
                for part in out.iter_mut() {
                    part.push(0.0);
                }
                continue;
            }
            let mut dz = c64::new(0.0, 0.0);
            for i in 0..n {
                let mut row = c64::new(0.0, 0.0);
                for j in 0..n {
                    row += x[j] * d_matrix[(i, j)];
                }
                dz += w[i] * row;
            }
            dz /= *wx;
            let (d_sigma, d_omega) = if samples.hover {
                (dz.re, dz.im)
            } else {
                let rel = dz / values[e.eigen];
                (rel.re / two_pi, rel.im / two_pi)
            };
            let d_frequency = e.frequency_sign * d_omega;
            let (sigma, f) = (e.mode.real_part, e.mode.frequency_per_rev);
            let r = sigma.hypot(f);
            // ζ = −σ/r: dζ = −(f² dσ − σ f df)/r³.
            let d_zeta = -(f * f * d_sigma - sigma * f * d_frequency) / (r * r * r);
            out[0].push(d_frequency);
            out[1].push(d_sigma);
            out[2].push(d_zeta);
        }
    }
    let modes = labelled
        .iter()
        .zip(gradients)
        .map(
            |(e, [df, ds, dz]): (&Exponent, [Vec<f64>; 3])| ModeSensitivity {
                kind: e.mode.kind,
                index: e.mode.index,
                frequency_per_rev: Gradient {
                    value: e.mode.frequency_per_rev,
                    gradient: df,
                },
                real_part: Gradient {
                    value: e.mode.real_part,
                    gradient: ds,
                },
                damping_ratio: Gradient {
                    value: e.mode.damping_ratio,
                    gradient: dz,
                },
                locked: e.mode.locked,
                coalesced_with: e.mode.coalesced_with.clone(),
                unresolved: e.mode.unresolved,
            },
        )
        .collect();
    Ok(StabilitySensitivities {
        method: super::report(samples.hover, Vec::new()).method,
        design_variables: names.to_vec(),
        modes,
    })
}

/// Damping derivatives of a problem along its design variables: the trimmed analysis,
/// its direct solves and [`stability_sensitivities`].
pub fn damping_sensitivities(
    problem: &Problem,
    settings: &NewtonSettings,
    steps: usize,
) -> Result<StabilitySensitivities, StabilitySensitivityError> {
    let variables = problem.design_variables();
    if variables.is_empty() {
        return Err(SensitivityError::NoDesignVariables.into());
    }
    let analysis = Analysis::run(problem, settings).map_err(SensitivityError::from)?;
    damping_sensitivities_from(&analysis, &variables, steps)
}

/// [`damping_sensitivities`] from a trimmed analysis already run (of the problem whose
/// design variables `variables` are).
pub(crate) fn damping_sensitivities_from(
    analysis: &Analysis,
    variables: &[DesignVariable],
    steps: usize,
) -> Result<StabilitySensitivities, StabilitySensitivityError> {
    if variables.is_empty() {
        return Err(SensitivityError::NoDesignVariables.into());
    }
    let solves = sensitivity::direct_solves(analysis, variables)?;
    let names: Vec<String> = variables.iter().map(|v| v.name()).collect();
    stability_sensitivities(analysis, &solves, &names, steps, InHover::Eigenanalysis)
}

impl StabilitySensitivities {
    /// The real parts and damping ratios as named outputs (`real_part_lag_1`,
    /// `damping_ratio_lag_1`, …): each label's from the exponent a damping constraint on
    /// it sees (`super::governing`: for a locked or coalesced mode, the least damped).
    pub fn outputs(&self) -> BTreeMap<Output, Gradient> {
        let governing = super::governing(
            &self.modes,
            |m| (m.kind, m.index),
            |m| m.coalesced_with.clone(),
            |m| m.damping_ratio.value,
        );
        let mut out = BTreeMap::new();
        for (&(kind, index), &k) in &governing {
            let m = &self.modes[k];
            out.insert(Output::RealPart { kind, index }, m.real_part.clone());
            out.insert(
                Output::DampingRatio { kind, index },
                m.damping_ratio.clone(),
            );
        }
        out
    }
}

/// The same outputs' values from a stability report (for central differences).
pub fn output_values(stability: &super::Stability) -> BTreeMap<Output, f64> {
    let governing = super::governing(
        &stability.modes,
        |m| (m.kind, m.index),
        |m| m.coalesced_with.clone(),
        |m| m.damping_ratio,
    );
    let mut out = BTreeMap::new();
    for (&(kind, index), &k) in &governing {
        let m = &stability.modes[k];
        out.insert(Output::RealPart { kind, index }, m.real_part);
        out.insert(Output::DampingRatio { kind, index }, m.damping_ratio);
    }
    out
}
