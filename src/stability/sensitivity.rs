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
//! Cost: per design variable and per azimuth sample, one dual and n hyper-dual
//! evaluations of the equations of motion, against one Hessian and n dual evaluations
//! for the sample itself (n the state's size: 2m, and with unsteady lift the lag states
//! besides).

use std::collections::BTreeMap;

use faer::{Mat, c64};
use nalgebra::{DMatrix, DVector};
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
    /// The model is one whose damping derivatives are not computed
    /// ([`super::INFLOW_STATES_NOT_IN_STABILITY`]).
    #[error("{0}")]
    Model(String),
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
    sensitivities_of(analysis, solves, names, steps, in_hover, None)
}

/// [`stability_sensitivities`] of every exponent, or where `labels` are given, of only
/// the exponents that damping constraints on those labels choose from
/// ([`super::seen_by`]): in hover each exponent left out saves two of the n + 1
/// evaluations of the equations of motion per design variable.
fn sensitivities_of(
    analysis: &Analysis,
    solves: &DirectSolves,
    names: &[String],
    steps: usize,
    in_hover: InHover,
    labels: Option<&[(DofKind, usize)]>,
) -> Result<StabilitySensitivities, StabilitySensitivityError> {
    let model = &analysis.model;
    super::check_derivatives_model(model).map_err(StabilitySensitivityError::Model)?;
    let solution = &analysis.solution;
    let samples = Samples::new(analysis, steps, in_hover);
    let what = if samples.hover { "state" } else { "transition" };
    let matrix = samples.matrix();
    let (values, right) = eigen(&matrix).ok_or(StabilitySensitivityError::Eigen(what))?;
    let mut labelled = exponents(model, &values, &right, samples.hover);
    if let Some(labels) = labels {
        let asked: std::collections::BTreeSet<usize> = labels
            .iter()
            .flat_map(|&own| {
                super::seen_by(
                    &labelled,
                    |e| (e.mode.kind, e.mode.index),
                    |e| e.mode.coalesced_with.clone(),
                    own,
                )
            })
            .collect();
        labelled = labelled
            .into_iter()
            .enumerate()
            .filter(|(k, _)| asked.contains(k))
            .map(|(_, e)| e)
            .collect();
    }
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
    // In hover only the products δA x of the exponents' eigenvectors are needed: two
    // evaluations for each exponent (x's real and imaginary parts), never more than the
    // n columns of the whole δA.
    let directions: Vec<DVector<f64>> = if samples.hover {
        pairs
            .iter()
            .flat_map(|(_, x, _)| {
                [
                    DVector::from_fn(n, |i, _| x[i].re),
                    DVector::from_fn(n, |i, _| x[i].im),
                ]
            })
            .collect()
    } else {
        Vec::new()
    };
    for (tangent, d_state) in solves.tangents.iter().zip(&solves.states) {
        // yᴴ dΦ x = δz yᴴx (hover: Φ = A), for each exponent in turn.
        let products: Vec<c64> = if samples.hover {
            let along = model.linearised_derivative_along(
                tangent,
                &solution.nodal,
                &solution.trim,
                d_state,
                &samples.at[0],
                &directions,
            );
            along
                .chunks(2)
                .zip(&pairs)
                .map(|(products, (w, _, _))| {
                    (0..n)
                        .map(|i| w[i] * c64::new(products[0][i], products[1][i]))
                        .sum::<c64>()
                })
                .collect()
        } else {
            let da: Vec<DMatrix<f64>> = samples
                .at
                .iter()
                .map(|at| {
                    model.linearised_derivative(
                        tangent,
                        &solution.nodal,
                        &solution.trim,
                        d_state,
                        at,
                    )
                })
                .collect();
            let a: Vec<&DMatrix<f64>> = samples.at.iter().map(|l| &l.a).collect();
            let d_matrix = propagate(a.len(), |j| a[j], Some(&da), step_length(steps))
                .1
                .expect("derivatives were given");
            pairs
                .iter()
                .map(|(w, x, _)| {
                    let mut product = c64::new(0.0, 0.0);
                    for i in 0..n {
                        let mut row = c64::new(0.0, 0.0);
                        for j in 0..n {
                            row += x[j] * d_matrix[(i, j)];
                        }
                        product += w[i] * row;
                    }
                    product
                })
                .collect()
        };
        for (((e, (_, _, wx)), out), &product) in labelled
            .iter()
            .zip(&pairs)
            .zip(&mut gradients)
            .zip(&products)
        {
            if e.mode.unresolved {
                for part in out.iter_mut() {
                    part.push(0.0);
                }
                continue;
            }
            let dz = product / *wx;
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
    let solves = sensitivity::direct_solves(&analysis, &variables)?;
    let names: Vec<String> = variables.iter().map(|v| v.name()).collect();
    stability_sensitivities(&analysis, &solves, &names, steps, InHover::Eigenanalysis)
}

/// The real parts and damping ratios, with their gradients, that damping constraints on
/// the modes `labels` see ([`StabilitySensitivities::outputs`] of those labels alone), of a
/// trimmed analysis already run (of the problem whose design variables `variables` are):
/// only the exponents those constraints choose from are differentiated.
pub(crate) fn damping_outputs_from(
    analysis: &Analysis,
    variables: &[DesignVariable],
    steps: usize,
    labels: &[(DofKind, usize)],
) -> Result<BTreeMap<Output, Gradient>, StabilitySensitivityError> {
    if variables.is_empty() {
        return Err(SensitivityError::NoDesignVariables.into());
    }
    let solves = sensitivity::direct_solves(analysis, variables)?;
    let names: Vec<String> = variables.iter().map(|v| v.name()).collect();
    let chosen = sensitivities_of(
        analysis,
        &solves,
        &names,
        steps,
        InHover::Eigenanalysis,
        Some(labels),
    )?;
    // The partners among the exponents differentiated are labelled too, but what a
    // constraint on them would choose from may have been left out.
    let mut outputs = chosen.outputs();
    outputs.retain(|output, _| match *output {
        Output::RealPart { kind, index } | Output::DampingRatio { kind, index } => {
            labels.contains(&(kind, index))
        }
        _ => false,
    });
    Ok(outputs)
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

#[cfg(test)]
mod tests {
    use nalgebra::{DMatrix, DVector};

    use super::*;
    use crate::problem::{DesignVariableSpec, Property};

    /// The baseline at advance ratio `advance_ratio` with two design variables.
    fn with_two_variables(advance_ratio: f64) -> Problem {
        let mut problem = Problem::from_json(
            include_str!("../../problems/lim-chopra-baseline.json"),
            "problems/lim-chopra-baseline.json",
        )
        .unwrap();
        problem.flight.advance_ratio = advance_ratio;
        let spec = |kind, element, lower, upper| DesignVariableSpec {
            kind,
            elements: Some(vec![element]),
            lower,
            upper,
            scale: None,
        };
        problem.design_variables = vec![
            spec(Property::CgOffset, 4, -0.011, 0.011),
            spec(Property::Gj, 3, 0.004305, 0.007995),
        ];
        problem
    }

    /// The hover baseline with two design variables.
    fn hover_analysis() -> (Analysis, Vec<DesignVariable>) {
        let problem = with_two_variables(0.0);
        let analysis = Analysis::run(&problem, &NewtonSettings::default()).unwrap();
        (analysis, problem.design_variables())
    }

    /// δA v by one evaluation along v is δA's columns combined: the same products, in
    /// another order (held to 1e-12 of |δA| |v|; observed at round-off).
    #[test]
    fn the_derivative_along_a_direction_is_the_matrix_times_it() {
        let (analysis, variables) = hover_analysis();
        let solves = sensitivity::direct_solves(&analysis, &variables).unwrap();
        let samples = Samples::new(&analysis, 1, InHover::Eigenanalysis);
        let (model, solution) = (&analysis.model, &analysis.solution);
        let n = 2 * model.modes_kept();
        let v = DVector::from_fn(n, |i, _| ((i * 7 + 3) % 11) as f64 / 5.0 - 1.0);
        for (tangent, d_state) in solves.tangents.iter().zip(&solves.states) {
            let at = &samples.at[0];
            let whole =
                model.linearised_derivative(tangent, &solution.nodal, &solution.trim, d_state, at);
            let along = model.linearised_derivative_along(
                tangent,
                &solution.nodal,
                &solution.trim,
                d_state,
                at,
                std::slice::from_ref(&v),
            );
            let expected = &whole * &v;
            let scale = whole.amax() * v.amax() * n as f64;
            let gap = (&along[0] - &expected).amax();
            assert!(
                scale > 0.0 && gap <= 1e-12 * scale,
                "gap {gap:e} of {scale:e}"
            );
        }
    }

    /// Differentiating only the exponents that constraints on two labels choose from
    /// gives those labels' outputs exactly as differentiating every exponent does, and no
    /// other label's.
    #[test]
    fn the_asked_modes_outputs_are_the_whole_computations() {
        let (analysis, variables) = hover_analysis();
        let labels = [(DofKind::Lag, 1), (DofKind::Torsion, 1)];
        let asked = damping_outputs_from(&analysis, &variables, 1, &labels).unwrap();
        let solves = sensitivity::direct_solves(&analysis, &variables).unwrap();
        let names: Vec<String> = variables.iter().map(|v| v.name()).collect();
        let every = stability_sensitivities(&analysis, &solves, &names, 1, InHover::Eigenanalysis)
            .unwrap()
            .outputs();
        assert_eq!(asked.len(), 4, "{:?}", asked.keys().collect::<Vec<_>>());
        for (output, gradient) in &asked {
            assert_eq!(gradient.gradient.len(), variables.len());
            assert_eq!(gradient, &every[output], "{output:?}");
        }
    }

    /// With unsteady lift, the exact δA(ψ) along a design variable against central
    /// differences of A(ψ) with the trimmed response re-solved at each step, at μ = 0.3
    /// and ψ = 1.3, for a c.g. offset (which moves the inertia and couples flap and
    /// torsion) and a stiffness (GJ, which moves the modes), block by block: the velocity
    /// rows (zero: identity above), the accelerations' rows in the modal and the lag
    /// columns, and the lag states' rows in both. A step of 1e-3 of the variable's scale
    /// balances the truncation error (of order 1e-6 of the derivative, the step squared
    /// times A's third derivative) against the round-off of the re-solved response
    /// (Newton to 1e-13, divided by the step: ~1e-10 of A). Each block is held to 1e-5
    /// of its largest entry, which a lag state's column or row seen at the wrong
    /// point, or the lag states' design derivative left out, fails by far.
    #[test]
    fn derivative_with_lag_states_matches_central_differences() {
        let mut problem = with_two_variables(0.3);
        problem.airfoil.unsteady_lift = crate::problem::UnsteadyLift::Jones;
        assert_linearisation_derivative_matches_central_differences(&problem);
    }

    /// The same with the Peters–He inflow (M = P = 3, the 4P and 8P harmonics): the blade's
    /// A at ψ = 1.3 sees the states' coefficients, which move with the design (their part
    /// of the direct solve's state derivative). Held to the same 1e-5 of each block
    /// (measured 9e-8 and 1.2e-7 of the accelerations' block); with the states' change
    /// left out the c.g. offset's is off by 3.2e-5 and fails. (The first step of the
    /// damping derivatives with the states: the blades' A; the coupling's derivative is
    /// not written.)
    #[test]
    fn derivative_with_inflow_states_matches_central_differences() {
        let mut problem = with_two_variables(0.3);
        problem.flight.inflow = crate::problem::InflowModel::PetersHe;
        assert_linearisation_derivative_matches_central_differences(&problem);
    }

    fn assert_linearisation_derivative_matches_central_differences(problem: &Problem) {
        let problem = problem.clone();
        let settings = NewtonSettings {
            max_iterations: 40,
            tolerance: 1e-13,
            ..NewtonSettings::default()
        };
        let psi = 1.3;
        let analysis = Analysis::run(&problem, &settings).unwrap();
        let (model, solution) = (&analysis.model, &analysis.solution);
        let variables = problem.design_variables();
        let solves = sensitivity::direct_solves(&analysis, &variables).unwrap();
        let at = model.linearisation(&solution.nodal, &solution.trim, psi);
        let (m, n) = (model.modes_kept(), at.a.nrows());
        for (j, v) in variables.iter().enumerate() {
            let exact = model.linearised_derivative(
                &solves.tangents[j],
                &solution.nodal,
                &solution.trim,
                &solves.states[j],
                &at,
            );
            let h = 1e-3 * v.scale;
            let a_at = |delta: f64| {
                let mut q = problem.clone();
                let value = v.get(&q) + delta;
                v.set(&mut q, value);
                let moved = Analysis::run(&q, &settings).unwrap();
                moved
                    .model
                    .linearised(&moved.solution.nodal, &moved.solution.trim, psi)
            };
            let fd = (a_at(h) - a_at(-h)) / (2.0 * h);
            let (rows, columns) = ([0..m, m..2 * m, 2 * m..n], [0..2 * m, 2 * m..n]);
            for r in rows.iter().filter(|r| !r.is_empty()) {
                for c in columns.iter().filter(|c| !c.is_empty()) {
                    let block = |x: &DMatrix<f64>| {
                        x.view((r.start, c.start), (r.len(), c.len())).into_owned()
                    };
                    let (ours, theirs) = (block(&exact), block(&fd));
                    let scale = ours.amax();
                    let worst = (&ours - &theirs).amax();
                    eprintln!(
                        "{} rows {r:?} columns {c:?}: worst {worst:.3e} of {scale:.3e}",
                        v.name()
                    );
                    if r.start == 0 {
                        assert!(scale == 0.0 && worst <= 1e-9, "{worst:e}");
                    } else {
                        assert!(
                            scale > 0.0 && worst <= 1e-5 * scale,
                            "{} rows {r:?} columns {c:?}: worst {worst:e} of {scale:e}",
                            v.name()
                        );
                    }
                }
            }
        }
    }
}
