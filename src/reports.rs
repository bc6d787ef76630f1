//! The reports of `rotoropt analyze`, `sensitivity` and `stability` (what each prints
//! with `--json`), assembled here rather than in the binary so that every user of the
//! library, the command line and the Python package among them, gets the same report
//! from the same code.
//!
//! Above the analysis, the sensitivities and the stability: each report is built from
//! them, none of them from a report.

use crate::analysis::{Analysis, AnalysisReport};
use crate::hub_load_breakdown::hub_load_breakdown;
use crate::problem::{LoadedProblem, Problem, ProblemError};
use crate::response::{NewtonSettings, ResponseError};
use crate::sensitivity::{self, GradientMethod, Sensitivities, SensitivityError};
use crate::stability::sensitivity::{StabilitySensitivityError, damping_sensitivities};
use crate::stability::{self, InHover, Stability};

/// Why a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// An option cannot be used (the message names it and says what is allowed).
    #[error("{0}")]
    Option(String),
    /// The Floquet steps do not resolve the kept modes of the trimmed model (the message
    /// says what they must resolve).
    #[error("{0}")]
    Steps(String),
    /// The model has what the analysis asked for does not carry (the message names the
    /// field and says why).
    #[error("{0}")]
    Model(String),
    /// The trim and response did not converge.
    #[error(transparent)]
    Response(#[from] ResponseError),
    /// The sensitivities could not be computed.
    #[error(transparent)]
    Sensitivity(#[from] SensitivityError),
    /// The damping derivatives could not be computed.
    #[error(transparent)]
    Damping(#[from] StabilitySensitivityError),
}

/// Runge–Kutta steps a revolution below this resolve nothing.
pub const MIN_STEPS: usize = 16;

/// Refuses Runge–Kutta steps a revolution below [`MIN_STEPS`].
pub fn check_steps(steps: usize) -> Result<(), ReportError> {
    if steps < MIN_STEPS {
        return Err(ReportError::Option(format!(
            "--steps {steps}: use at least {MIN_STEPS} steps a revolution"
        )));
    }
    Ok(())
}

/// Refuses Newton settings that cannot converge: a tolerance that is not a positive
/// number, or no iteration.
pub fn check_newton(settings: &NewtonSettings) -> Result<(), ReportError> {
    if !(settings.tolerance > 0.0 && settings.tolerance.is_finite()) {
        return Err(ReportError::Option(format!(
            "--tolerance {}: must be a positive number",
            settings.tolerance
        )));
    }
    if settings.max_iterations == 0 {
        return Err(ReportError::Option(
            "--max-iterations 0: Newton needs at least one iteration".to_string(),
        ));
    }
    Ok(())
}

/// Refuses (as a [`ProblemError`] naming `design_variables`) a problem without design
/// variables, which the sensitivities differentiate with respect to.
pub fn require_design_variables(problem: &Problem, file: &str) -> Result<(), ProblemError> {
    if !problem.design_variables.is_empty() {
        return Ok(());
    }
    Err(ProblemError::Invalid {
        file: file.to_string(),
        path: "design_variables".to_string(),
        value: "absent".to_string(),
        allowed: "sensitivity differentiates with respect to the design variables: give \
                  at least one"
            .to_string(),
    })
}

/// How `analyze` runs (by default as `rotoropt analyze` does: the default Newton
/// settings, no stability).
#[derive(Debug, Clone, Default)]
pub struct AnalyzeOptions {
    /// The trim and response Newton iteration.
    pub newton: NewtonSettings,
    /// Runge–Kutta steps a revolution of the stability after the trim; none, no
    /// stability.
    pub stability_steps: Option<usize>,
}

/// The report of `rotoropt analyze --json` of a trimmed analysis of `loaded`: the
/// analysis's own report with the N_b/rev loads in SI for an SI file, the stability
/// with `stability_steps` (refused if they do not resolve the kept modes) and what
/// drives each hub load.
pub fn analysis_report(
    analysis: &Analysis,
    loaded: &LoadedProblem,
    stability_steps: Option<usize>,
) -> Result<AnalysisReport, ReportError> {
    if let Some(steps) = stability_steps {
        stability::check_steps(&analysis.model, steps, InHover::Eigenanalysis)
            .map_err(ReportError::Steps)?;
    }
    let mut report = analysis.report();
    report.hub_loads_4p_si = loaded.reference.map(|r| report.hub_loads_4p.to_si(&r));
    report.stability =
        stability_steps.map(|steps| stability::stability(analysis, steps, InHover::Eigenanalysis));
    report.hub_load_breakdown = Some(hub_load_breakdown(analysis));
    Ok(report)
}

/// `rotoropt analyze --json` of `loaded`: its options checked, the trimmed analysis and
/// [`analysis_report`].
pub fn analyze(
    loaded: &LoadedProblem,
    options: &AnalyzeOptions,
) -> Result<AnalysisReport, ReportError> {
    check_newton(&options.newton)?;
    if let Some(steps) = options.stability_steps {
        check_steps(steps)?;
    }
    let analysis = Analysis::run(&loaded.problem, &options.newton)?;
    analysis_report(&analysis, loaded, options.stability_steps)
}

/// The exact method `--method auto` picks for `variables` design variables: direct, or
/// adjoint beyond 40 (both share the partials; the solves are the difference).
pub fn auto_method(variables: usize) -> GradientMethod {
    if variables > 40 {
        GradientMethod::Adjoint
    } else {
        GradientMethod::Direct
    }
}

/// How the exact sensitivities are computed.
#[derive(Debug, Clone)]
pub struct SensitivityOptions {
    /// Direct or adjoint (central differences are not exact: refused).
    pub method: GradientMethod,
    /// Runge–Kutta steps a revolution of the damping derivatives; none, no damping.
    pub stability_steps: Option<usize>,
    /// Azimuths of the tip-response outputs, degrees.
    pub azimuths_deg: Vec<f64>,
    /// The analysis's and the derivatives' passes over the time points in parallel on
    /// the current rayon pool ([`NewtonSettings::time_points_in_parallel`]).
    pub time_points_in_parallel: bool,
}

impl SensitivityOptions {
    /// The options of `rotoropt sensitivity` by default for `problem`: the method
    /// `auto` picks, no damping, the tip at ψ = 0.
    pub fn for_problem(problem: &Problem) -> Self {
        SensitivityOptions {
            method: auto_method(problem.design_variables().len()),
            stability_steps: None,
            azimuths_deg: vec![0.0],
            time_points_in_parallel: false,
        }
    }
}

/// `rotoropt sensitivity --json` with an exact method: every output's derivatives, the
/// damping's with `stability_steps`, the trim converged as tightly as derivatives need
/// ([`NewtonSettings::for_derivatives`]).
pub fn sensitivities(
    problem: &Problem,
    options: &SensitivityOptions,
) -> Result<Sensitivities, ReportError> {
    if let Some(bad) = options.azimuths_deg.iter().find(|a| !a.is_finite()) {
        return Err(ReportError::Option(format!(
            "--azimuth {bad}: the azimuth must be a finite number of degrees"
        )));
    }
    if let Some(steps) = options.stability_steps {
        check_steps(steps)?;
        let model = crate::response::ForwardFlight::new(problem)?;
        stability::check_derivatives_model(&model).map_err(ReportError::Model)?;
        stability::check_steps(&model, steps, InHover::Eigenanalysis)
            .map_err(ReportError::Steps)?;
    }
    let settings = NewtonSettings {
        time_points_in_parallel: options.time_points_in_parallel,
        ..NewtonSettings::for_derivatives()
    };
    let mut report =
        sensitivity::analytic_at(problem, options.method, &settings, &options.azimuths_deg)?;
    if let Some(steps) = options.stability_steps {
        let modes = damping_sensitivities(problem, &settings, steps)?;
        report.outputs.extend(modes.outputs());
    }
    Ok(report)
}

/// The report of `rotoropt stability --json` of a trimmed analysis, with `steps`
/// Runge–Kutta steps a revolution (refused if they do not resolve the kept modes).
pub fn stability_report(analysis: &Analysis, steps: usize) -> Result<Stability, ReportError> {
    stability::check_steps(&analysis.model, steps, InHover::Eigenanalysis)
        .map_err(ReportError::Steps)?;
    Ok(stability::stability(
        analysis,
        steps,
        InHover::Eigenanalysis,
    ))
}
