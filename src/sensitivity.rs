//! Exact design sensitivities of the trimmed forward-flight solution: direct (one
//! back-substitution per design variable, Eq. 27) and adjoint (one transposed solve per
//! output) on the one converged, factorised Jacobian of the coupled trim and response,
//! and central finite differences as the check.
//!
//! For a design variable D the converged state z (nodal modal coordinates and trim)
//! satisfies R(z, D) = 0, so dz/dD = −J⁻¹ ∂R/∂D, and an output O(z, D) has
//! dO/dD = ∂O/∂D + (∂O/∂z) dz/dD. The partials ∂R/∂D and ∂O/∂D come from evaluating the
//! residual and the outputs with the model's data (modes and their exact derivatives,
//! the stretched equilibrium, the element's section) in dual numbers: nothing is
//! perturbed and re-solved.
//!
//! Outputs: the trim, the tip response at ψ = 0 (or at any azimuths), the kept modes'
//! frequencies, the mean hub loads, the N_b/rev hub-load amplitudes (Eq. 31) and their
//! cosine and sine parts (`fz_4p_cos`, `fz_4p_sin`, …: the optimiser's Gauss–Newton
//! Hessian needs their Jacobian), and one blade's rotating-frame root-load harmonics
//! (signed mean, then amplitudes at 1 to 6/rev).

use std::collections::BTreeMap;

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::analysis::{Analysis, COMPONENTS};
use crate::flight::{TRIM_NAMES, TRIM_VARIABLES};
use crate::modes::ModesError;
use crate::problem::{DesignVariable, Problem};
use crate::response::hub_loads;
use crate::response::{DesignTangent, Factorised, NewtonSettings, ResponseError};
use crate::structure::DofKind;

/// How design derivatives are computed: the one type of every command, each of which
/// offers the subset it supports (`rotoropt sensitivity` all three, `rotoropt optimize`
/// the direct method and central differences).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GradientMethod {
    /// Exact, one solve with the converged Jacobian per design variable. Serialised as
    /// `analytic`, the name under which the optimiser's checkpoints (and the digests
    /// that guard their resumption) have always recorded it.
    #[serde(rename = "analytic")]
    Direct,
    /// Exact, one transposed solve per output.
    Adjoint,
    /// Central differences of the trimmed analysis, each variable moved by ±
    /// `relative_step` times its scale: 2n + 1 analyses per gradient.
    FiniteDifference {
        /// Step relative to each variable's scale.
        relative_step: f64,
    },
}

/// One output's value and gradient over the design variables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gradient {
    /// The output's value at the design.
    pub value: f64,
    /// d(output)/d(design variable), with respect to the property values as written in
    /// the problem file.
    pub gradient: Vec<f64>,
}

/// Derivatives of every output with respect to every design variable.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Sensitivities {
    /// Names of the design variables, e.g. `ei_lag[3]`.
    pub design_variables: Vec<String>,
    /// Outputs by name.
    pub outputs: BTreeMap<String, Gradient>,
    /// Where the analysis differentiated lies outside the model's validity
    /// ([`crate::analysis::validity`]): its derivatives are exact, of a model that does not
    /// describe that flight. Filled by [`analytic_at`] and the finite differences; empty
    /// from [`analytic_from`], whose caller holds the analysis.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<crate::analysis::ValidityWarning>,
}

/// Why sensitivities could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum SensitivityError {
    /// The analysis failed.
    #[error(transparent)]
    Response(#[from] ResponseError),
    /// A mode-shape derivative is not defined.
    #[error(transparent)]
    Modes(#[from] ModesError),
    /// The problem names no design variables.
    #[error("the problem names no design variables (add a design_variables section)")]
    NoDesignVariables,
    /// The converged Jacobian is singular.
    #[error(
        "the converged Jacobian is singular: derivatives of the trimmed response are not defined"
    )]
    Singular,
    /// An exact method was asked for with central differences.
    #[error(
        "central differences are not an exact method: they come from sensitivity::finite_difference"
    )]
    NotExact,
}

/// The tip-response outputs and where they are: flap w, lag v and torsion φ.
const TIP_OUTPUTS: [(&str, DofKind); 3] = [
    ("flap", DofKind::Flap),
    ("lag", DofKind::Lag),
    ("torsion", DofKind::Torsion),
];

/// The name of a tip-response output at an azimuth in degrees, e.g. `tip_flap_90deg`.
fn tip_name(component: &str, azimuth_deg: f64) -> String {
    format!("tip_{component}_{azimuth_deg}deg")
}

/// The outputs of an analysis by name, in a fixed order, with the tip response at ψ = 0.
pub fn output_values(analysis: &Analysis) -> BTreeMap<String, f64> {
    output_values_at(analysis, &[0.0])
}

/// [`output_values`] with the tip response at each of `azimuths_deg` (degrees).
pub fn output_values_at(analysis: &Analysis, azimuths_deg: &[f64]) -> BTreeMap<String, f64> {
    let mut out = BTreeMap::new();
    let trim = analysis.solution.trim.to_array();
    for (k, name) in TRIM_NAMES.iter().enumerate() {
        let (key, value) = trim_output(name, trim[k]);
        out.insert(key, value);
    }
    for &azimuth in azimuths_deg {
        let tip = analysis
            .model
            .tip_response(&analysis.solution.nodal, azimuth.to_radians());
        for (k, (component, _)) in TIP_OUTPUTS.iter().enumerate() {
            out.insert(tip_name(component, azimuth), tip[k]);
        }
    }
    for &i in &analysis.model.modes.kept {
        let mode = &analysis.model.modes.all[i];
        out.insert(
            frequency_name(mode.kind, mode.kind_index),
            mode.frequency_per_rev,
        );
    }
    let mean = analysis
        .hub_loads
        .fixed_at(0)
        .expect("the mean is computed")
        .cos;
    for (k, c) in COMPONENTS.iter().enumerate() {
        out.insert(format!("{c}_mean"), mean[k]);
    }
    let nb = analysis.model.flight.blades;
    let harmonic = analysis
        .hub_loads
        .fixed_at(nb)
        .expect("the N_b/rev harmonic is computed");
    let vibratory = harmonic.amplitude();
    for (k, c) in COMPONENTS.iter().enumerate() {
        out.insert(format!("{c}_{nb}p"), vibratory[k]);
        out.insert(format!("{c}_{nb}p_cos"), harmonic.cos[k]);
        out.insert(format!("{c}_{nb}p_sin"), harmonic.sin[k]);
    }
    for h in &analysis.hub_loads.rotating {
        let v = if h.n == 0 { h.cos } else { h.amplitude() };
        for (k, c) in COMPONENTS.iter().enumerate() {
            out.insert(format!("root_{c}_{}p", h.n), v[k]);
        }
    }
    out
}

fn trim_output(name: &str, value: f64) -> (String, f64) {
    if name == "inflow" {
        (name.to_string(), value)
    } else {
        (format!("{name}_deg"), value.to_degrees())
    }
}

fn frequency_name(kind: DofKind, index: usize) -> String {
    format!("frequency_{}_{}", format!("{kind:?}").to_lowercase(), index)
}

/// An output as a linear function of the state plus a design partial: value, ∂O/∂z and,
/// per design variable, ∂O/∂D.
struct Linearised {
    value: f64,
    d_state: DVector<f64>,
    d_design: Vec<f64>,
}

/// What the direct method needs along each design variable, in the problem's order.
pub struct DirectSolves {
    /// The converged Jacobian, factorised.
    pub lu: Factorised,
    /// The model's data with each variable's exact derivative.
    pub tangents: Vec<DesignTangent>,
    /// ∂R/∂D, the residual's partial derivative at fixed state.
    pub partials: Vec<DVector<f64>>,
    /// dz/dD = −J⁻¹∂R/∂D, the total derivative of the converged state (nodal values node
    /// by node, then the trim): the controls and attitude move with the design.
    pub states: Vec<DVector<f64>>,
}

/// The design tangents, residual partials and state derivatives (Eq. 27) of an analysis
/// along the design variables.
pub fn direct_solves(
    analysis: &Analysis,
    variables: &[DesignVariable],
) -> Result<DirectSolves, SensitivityError> {
    let model = &analysis.model;
    let solution = &analysis.solution;
    let lu = Factorised::new(&solution.jacobian).ok_or(SensitivityError::Singular)?;
    let tangents: Vec<DesignTangent> = model.design_tangents(variables)?;
    let bases = model.weak_form_linearisation(solution);
    let partials = model.residual_partials_kept(&tangents, solution, &bases);
    let minus: Vec<DVector<f64>> = partials.iter().map(|b| -b).collect();
    let states = lu.solve_many(&minus).ok_or(SensitivityError::Singular)?;
    Ok(DirectSolves {
        lu,
        tangents,
        partials,
        states,
    })
}

/// Exact sensitivities by the direct or adjoint method, with the tip response at ψ = 0.
pub fn analytic(
    problem: &Problem,
    method: GradientMethod,
    settings: &NewtonSettings,
) -> Result<Sensitivities, SensitivityError> {
    analytic_at(problem, method, settings, &[0.0])
}

/// [`analytic`] with the tip response at each of `azimuths_deg` (degrees).
pub fn analytic_at(
    problem: &Problem,
    method: GradientMethod,
    settings: &NewtonSettings,
    azimuths_deg: &[f64],
) -> Result<Sensitivities, SensitivityError> {
    let variables = problem.design_variables();
    if variables.is_empty() {
        return Err(SensitivityError::NoDesignVariables);
    }
    let analysis = Analysis::run(problem, settings)?;
    let mut report = analytic_from(&analysis, &variables, method, azimuths_deg)?;
    report.warnings = crate::analysis::validity(&analysis);
    Ok(report)
}

/// [`analytic_at`] from a trimmed analysis already run (of the problem whose design
/// variables `variables` are): the derivatives alone, for a caller that has the
/// analysis anyway (the optimiser evaluates a design before it asks for its gradients).
pub fn analytic_from(
    analysis: &Analysis,
    variables: &[DesignVariable],
    method: GradientMethod,
    azimuths_deg: &[f64],
) -> Result<Sensitivities, SensitivityError> {
    if variables.is_empty() {
        return Err(SensitivityError::NoDesignVariables);
    }
    let model = &analysis.model;
    let solution = &analysis.solution;
    let m = model.modes_kept();
    let n_resp = model.mesh.nodes() * m;
    let n = n_resp + TRIM_VARIABLES;
    let DirectSolves {
        lu,
        tangents,
        partials,
        states,
    } = direct_solves(analysis, variables)?;

    let mut outputs: Vec<(String, Linearised)> = Vec::new();
    let zero_design = vec![0.0; variables.len()];
    let trim = solution.trim.to_array();
    for (k, name) in TRIM_NAMES.iter().enumerate() {
        let (key, value) = trim_output(name, trim[k]);
        let scale = if *name == "inflow" {
            1.0
        } else {
            1f64.to_degrees()
        };
        let mut d_state = DVector::zeros(n);
        d_state[n_resp + k] = scale;
        outputs.push((
            key,
            Linearised {
                value,
                d_state,
                d_design: zero_design.clone(),
            },
        ));
    }
    // Tip response at ψ: Φ_tip p(ψ) + q₀,tip, both Φ and q₀ depending on the design.
    for &azimuth in azimuths_deg {
        let psi = azimuth.to_radians();
        let (e, xi) = model.mesh.locate(psi);
        let shape = model.mesh.shape(e, xi, 0.0);
        let (p, _) = model.state_at(&solution.nodal, psi);
        let tip = model.tip_response(&solution.nodal, psi);
        for (k, (component, kind)) in TIP_OUTPUTS.into_iter().enumerate() {
            let dof = model.modal_structure.tip_dof(kind);
            let mut d_state = DVector::zeros(n);
            for (a, &node) in shape.nodes.iter().enumerate() {
                for j in 0..m {
                    d_state[node * m + j] += shape.value[a] * model.basis[(dof, j)];
                }
            }
            let d_design = tangents
                .iter()
                .map(|t| {
                    (0..m).map(|j| t.basis[(dof, j)].eps * p[j]).sum::<f64>()
                        + t.equilibrium[dof].eps
                })
                .collect();
            outputs.push((
                tip_name(component, azimuth),
                Linearised {
                    value: tip[k],
                    d_state,
                    d_design,
                },
            ));
        }
    }
    for (slot, &i) in model.modes.kept.iter().enumerate() {
        let mode = &model.modes.all[i];
        outputs.push((
            frequency_name(mode.kind, mode.kind_index),
            Linearised {
                value: mode.frequency_per_rev,
                d_state: DVector::zeros(n),
                d_design: tangents.iter().map(|t| t.frequencies[slot]).collect(),
            },
        ));
    }
    let (mean, d_mean) = hub_loads::mean_hub_loads(model, &analysis.blade_loads);
    let mean_linearisation =
        model.mean_linearisation(&solution.nodal, &solution.trim, &analysis.blade_loads);
    let design_mean: Vec<[f64; 6]> = tangents
        .iter()
        .map(|t| {
            model.mean_loads_partial(
                t,
                &mean_linearisation,
                &solution.nodal,
                &solution.trim,
                &analysis.blade_loads,
            )
        })
        .collect();
    for (k, c) in COMPONENTS.iter().enumerate() {
        outputs.push((
            format!("{c}_mean"),
            Linearised {
                value: mean[k],
                d_state: d_mean.row(k).transpose(),
                d_design: design_mean.iter().map(|d| d[k]).collect(),
            },
        ));
    }

    // The vibratory hub loads go through the accelerations of the equations of motion,
    // whose state derivative needs third derivatives of the Lagrangian; they are
    // differentiated along each design variable's total direction (design tangent and
    // state derivative together) in one dual evaluation, which needs dz/dD: the direct
    // solves serve both methods for these outputs.
    let nb = model.flight.blades;
    let vibratory_harmonic = analysis
        .hub_loads
        .fixed_at(nb)
        .expect("the N_b/rev harmonic is computed");
    let (cos, sin) = (vibratory_harmonic.cos, vibratory_harmonic.sin);
    let linearisation = model.motion_linearisation(
        &solution.nodal,
        &solution.trim,
        &analysis.accelerations,
        &analysis.blade_loads,
    );
    let vibratory_derivatives = model.load_harmonics_kept(
        &tangents,
        &states,
        &solution.nodal,
        &solution.trim,
        &analysis.accelerations,
        &linearisation,
    );
    let mut vibratory: Vec<(String, Gradient)> = Vec::new();
    for (k, c) in COMPONENTS.iter().enumerate() {
        let amplitude = cos[k].hypot(sin[k]);
        // Eq. 31: d|F| = (F_c dF_c + F_s dF_s)/|F|.
        let gradient = vibratory_derivatives
            .iter()
            .map(|d| (cos[k] * d.fixed[0].0[k] + sin[k] * d.fixed[0].1[k]) / amplitude)
            .collect();
        vibratory.push((
            format!("{c}_{nb}p"),
            Gradient {
                value: amplitude,
                gradient,
            },
        ));
        // The parts themselves: the objective is their weighted sum of squares, and its
        // Gauss–Newton Hessian is built from their Jacobian.
        for (part, value, index) in [("cos", cos[k], 0), ("sin", sin[k], 1)] {
            let gradient = vibratory_derivatives
                .iter()
                .map(|d| {
                    let (dc, ds) = &d.fixed[0];
                    if index == 0 { dc[k] } else { ds[k] }
                })
                .collect();
            vibratory.push((format!("{c}_{nb}p_{part}"), Gradient { value, gradient }));
        }
    }
    // One blade's root-load harmonics in the rotating frame: the signed mean at 0/rev,
    // amplitudes above.
    for (n, h) in analysis.hub_loads.rotating.iter().enumerate() {
        let (cos, sin) = (h.cos, h.sin);
        for (k, c) in COMPONENTS.iter().enumerate() {
            let (value, gradient) = if n == 0 {
                (
                    cos[k],
                    vibratory_derivatives
                        .iter()
                        .map(|d| d.rotating[0].0[k])
                        .collect(),
                )
            } else {
                let amplitude = cos[k].hypot(sin[k]);
                (
                    amplitude,
                    vibratory_derivatives
                        .iter()
                        .map(|d| {
                            (cos[k] * d.rotating[n].0[k] + sin[k] * d.rotating[n].1[k]) / amplitude
                        })
                        .collect(),
                )
            };
            vibratory.push((format!("root_{c}_{n}p"), Gradient { value, gradient }));
        }
    }

    let mut gradients: Vec<(String, Gradient)> = match method {
        GradientMethod::FiniteDifference { .. } => return Err(SensitivityError::NotExact),
        GradientMethod::Direct => outputs
            .into_iter()
            .map(|(name, o)| {
                let gradient = (0..variables.len())
                    .map(|j| o.d_design[j] + o.d_state.dot(&states[j]))
                    .collect();
                (
                    name,
                    Gradient {
                        value: o.value,
                        gradient,
                    },
                )
            })
            .collect(),
        GradientMethod::Adjoint => outputs
            .into_iter()
            .map(|(name, o)| {
                let adjoint = lu
                    .solve_transpose(&o.d_state)
                    .ok_or(SensitivityError::Singular)?;
                let gradient = (0..variables.len())
                    .map(|j| o.d_design[j] - adjoint.dot(&partials[j]))
                    .collect();
                Ok((
                    name,
                    Gradient {
                        value: o.value,
                        gradient,
                    },
                ))
            })
            .collect::<Result<_, SensitivityError>>()?,
    };
    gradients.extend(vibratory);
    Ok(Sensitivities {
        design_variables: variables.iter().map(|v| v.name()).collect(),
        outputs: gradients.into_iter().collect(),
        // The caller judges the analysis it gave (the optimiser evaluates a design before
        // it asks for its gradients, and needs no second look at it).
        warnings: Vec::new(),
    })
}

/// Sensitivities by central differences: each design variable moved by ± `relative_step`
/// times its scale and the whole trimmed analysis repeated; the tip response at ψ = 0.
pub fn finite_difference(
    problem: &Problem,
    relative_step: f64,
    settings: &NewtonSettings,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Sensitivities, SensitivityError> {
    finite_difference_at(problem, relative_step, settings, progress, &[0.0])
}

/// [`finite_difference`] with the tip response at each of `azimuths_deg` (degrees).
pub fn finite_difference_at(
    problem: &Problem,
    relative_step: f64,
    settings: &NewtonSettings,
    progress: &mut dyn FnMut(usize, usize),
    azimuths_deg: &[f64],
) -> Result<Sensitivities, SensitivityError> {
    let outputs = |analysis: &Analysis| output_values_at(analysis, azimuths_deg);
    finite_difference_of(problem, relative_step, settings, &outputs, progress)
}

/// Central differences of any outputs of the trimmed analysis (`outputs` names them):
/// each design variable moved by ± `relative_step` times its scale.
pub fn finite_difference_of(
    problem: &Problem,
    relative_step: f64,
    settings: &NewtonSettings,
    outputs: &dyn Fn(&Analysis) -> BTreeMap<String, f64>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Sensitivities, SensitivityError> {
    let variables = problem.design_variables();
    if variables.is_empty() {
        return Err(SensitivityError::NoDesignVariables);
    }
    let analysis = Analysis::run(problem, settings)?;
    let warnings = crate::analysis::validity(&analysis);
    let base = outputs(&analysis);
    drop(analysis);
    let mut columns = Vec::with_capacity(variables.len());
    for (done, v) in variables.iter().enumerate() {
        progress(done, variables.len());
        let h = relative_step * v.scale;
        let at = |delta: f64| -> Result<BTreeMap<String, f64>, SensitivityError> {
            let mut p = problem.derived();
            let moved = v.get(&p) + delta;
            v.set(&mut p, moved);
            Ok(outputs(&Analysis::run(&p, settings)?))
        };
        let (plus, minus) = (at(h)?, at(-h)?);
        columns.push(
            base.keys()
                .map(|k| (plus[k] - minus[k]) / (2.0 * h))
                .collect::<Vec<f64>>(),
        );
    }
    let outputs = base
        .iter()
        .enumerate()
        .map(|(i, (name, &value))| {
            (
                name.clone(),
                Gradient {
                    value,
                    gradient: columns.iter().map(|c| c[i]).collect(),
                },
            )
        })
        .collect();
    Ok(Sensitivities {
        design_variables: variables.iter().map(|v| v.name()).collect(),
        outputs,
        warnings,
    })
}

/// How far two reports' gradients of one output are apart, in units of each variable's
/// scale (so that variables of different units compare).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disagreement {
    /// The largest difference of a scaled component.
    pub worst: f64,
    /// The largest scaled component of the first report's gradient.
    pub largest: f64,
    /// The output's value in the first report.
    pub value: f64,
}

impl Disagreement {
    /// `worst` relative to `largest` (absolute where the gradient is zero).
    pub fn relative(&self) -> f64 {
        if self.largest > 0.0 {
            self.worst / self.largest
        } else {
            self.worst
        }
    }
}

/// The relative round-off of an output's value as the finite differences see it:
/// measured on the baseline, the frequencies differ between neighbouring designs by up
/// to 4e-13 of themselves beyond their true change (the axial modes at 22 and 67/rev
/// make the eigenproblem stiff), the trimmed loads less at Newton tolerance 1e-12.
pub const OUTPUT_ROUND_OFF: f64 = 1e-12;

/// What a central difference of step `relative_step` (times each variable's scale) can
/// resolve of a scaled gradient component of an output of size `value`: its round-off
/// over the step, |value|·[`OUTPUT_ROUND_OFF`]/(2·step). A gradient smaller than this
/// (the axial frequencies against a bending stiffness, exactly zero) cannot be checked
/// by finite differences, only bounded.
pub fn difference_noise(value: f64, relative_step: f64) -> f64 {
    value.abs() * OUTPUT_ROUND_OFF / (2.0 * relative_step)
}

/// For each output in both reports, how far their gradients are apart
/// ([`Disagreement`]).
pub fn disagreements(
    a: &Sensitivities,
    b: &Sensitivities,
    scales: &[f64],
) -> BTreeMap<String, Disagreement> {
    a.outputs
        .iter()
        .filter_map(|(name, ga)| {
            let gb = b.outputs.get(name)?;
            let scaled = |g: &Gradient| -> Vec<f64> {
                g.gradient.iter().zip(scales).map(|(x, s)| x * s).collect()
            };
            let (sa, sb) = (scaled(ga), scaled(gb));
            let largest = sa.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            let worst = sa
                .iter()
                .zip(&sb)
                .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
            Some((
                name.clone(),
                Disagreement {
                    worst,
                    largest,
                    value: ga.value,
                },
            ))
        })
        .collect()
}

/// The worst disagreement of each output's gradient between two reports, relative to
/// the largest component of the first, with each component scaled by its variable's
/// scale ([`disagreements`], [`Disagreement::relative`]).
pub fn disagreement(a: &Sensitivities, b: &Sensitivities, scales: &[f64]) -> BTreeMap<String, f64> {
    disagreements(a, b, scales)
        .into_iter()
        .map(|(name, d)| (name, d.relative()))
        .collect()
}

/// How one output's analytic gradient fares against central differences.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Within the tolerance, relative to the largest scaled component.
    Agrees,
    /// Beyond it, but the largest difference is within the tolerance plus what central
    /// differences can resolve ([`difference_noise`]): the gradient is bounded, not
    /// checked.
    WithinRoundOff,
    /// Beyond both: the derivative is wrong (or the step too coarse).
    Fails,
}

/// One output of a [`GradientCheck`].
#[derive(Debug, Clone, Serialize)]
pub struct CheckedOutput {
    /// The output's name.
    pub output: String,
    /// How far the two gradients are apart.
    pub worst: f64,
    /// The largest scaled component of the analytic gradient.
    pub largest: f64,
    /// `worst` relative to `largest` ([`Disagreement::relative`]).
    pub relative: f64,
    /// What central differences of this step resolve of a scaled component.
    pub noise: f64,
    /// The outcome.
    pub verdict: Verdict,
}

/// Analytic gradients checked against central differences, output by output.
#[derive(Debug, Clone, Serialize)]
pub struct GradientCheck {
    /// The relative step of the differences.
    pub step: f64,
    /// The tolerance, relative to each output's largest scaled component.
    pub tolerance: f64,
    /// Every output both reports have, by name.
    pub outputs: Vec<CheckedOutput>,
}

impl GradientCheck {
    /// The outputs whose verdict is `verdict`.
    pub fn with(&self, verdict: Verdict) -> impl Iterator<Item = &CheckedOutput> {
        self.outputs.iter().filter(move |o| o.verdict == verdict)
    }
}

/// Checks `analytic` against `differences` (central, of relative step `step`), with each
/// variable's component scaled by `scales`: an output agrees when its largest difference
/// is within `tolerance` of its largest component, and is within round-off when beyond
/// that but within `tolerance × largest` plus [`difference_noise`].
pub fn check(
    analytic: &Sensitivities,
    differences: &Sensitivities,
    scales: &[f64],
    step: f64,
    tolerance: f64,
) -> GradientCheck {
    let outputs = disagreements(analytic, differences, scales)
        .into_iter()
        .map(|(output, d)| {
            let noise = difference_noise(d.value, step);
            let relative = d.relative();
            let verdict = if relative <= tolerance {
                Verdict::Agrees
            } else if d.worst <= tolerance * d.largest + noise {
                Verdict::WithinRoundOff
            } else {
                Verdict::Fails
            };
            CheckedOutput {
                output,
                worst: d.worst,
                largest: d.largest,
                relative,
                noise,
                verdict,
            }
        })
        .collect();
    GradientCheck {
        step,
        tolerance,
        outputs,
    }
}
