//! `rotoropt._rotoropt`: the extension module under the Python package `rotoropt`.
//!
//! Every function takes the problem as its JSON text and the name its errors give it
//! (the file's path, or `<dict>`), and returns what the command line prints with
//! `--json` as JSON text, which the Python side parses: serde_json writes each f64 as
//! its shortest exact decimal and Python reads it back exactly, so the dictionaries
//! equal the command line's to the bit. The analyses run with the GIL released.

mod model;
mod studies;

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use rotoropt::problem::{LoadedProblem, Problem};
use rotoropt::reports::{self, AnalyzeOptions, ReportError, SensitivityOptions};
use rotoropt::response::NewtonSettings;

create_exception!(
    _rotoropt,
    ProblemError,
    PyValueError,
    "A problem file, or a dict in its format, that rotoropt refuses; the message names the file, the JSON path of the field, the value and what is allowed."
);
create_exception!(
    _rotoropt,
    AnalysisError,
    PyRuntimeError,
    "An analysis that failed: the trim or response did not converge (the message gives the residual history), the derivatives are not defined, or a run could not go on."
);

/// A problem refused, as the Python exception.
pub(crate) fn problem_error(e: rotoropt::ProblemError) -> PyErr {
    ProblemError::new_err(e.to_string())
}

/// Any other failure, as the Python exception.
pub(crate) fn analysis_error(e: impl std::fmt::Display) -> PyErr {
    AnalysisError::new_err(e.to_string())
}

/// A report's error: a bad option is a ValueError, a failed analysis an AnalysisError.
pub(crate) fn report_error(e: ReportError) -> PyErr {
    match e {
        ReportError::Option(m) | ReportError::Steps(m) => PyValueError::new_err(m),
        e => analysis_error(e),
    }
}

/// Serialises a report for the Python side to parse.
pub(crate) fn to_json(value: &impl serde::Serialize) -> String {
    serde_json::to_string(value).expect("reports serialise")
}

/// The problem of JSON text `text` named `name`, refused (as the commands refuse it)
/// where the forward-flight response cannot take it.
pub(crate) fn load(text: &str, name: &str) -> PyResult<LoadedProblem> {
    let loaded = Problem::load_json(text, name).map_err(problem_error)?;
    loaded
        .problem
        .require_forward_flight_model(name)
        .map_err(problem_error)?;
    Ok(loaded)
}

/// The text of the problem file at `path`, refused as `rotoropt` refuses it.
#[pyfunction]
fn read_problem(path: std::path::PathBuf) -> PyResult<String> {
    Problem::read_text(&path).map_err(problem_error)
}

/// The problem as parsed and validated, as a non-dimensional problem file's JSON.
#[pyfunction]
fn parse_problem(text: &str, name: &str) -> PyResult<String> {
    Ok(load(text, name)?.problem.to_json())
}

/// `rotoropt analyze --json`.
#[pyfunction]
#[pyo3(signature = (text, name, max_iterations, tolerance, stability_steps=None))]
fn analyze(
    py: Python<'_>,
    text: &str,
    name: &str,
    max_iterations: usize,
    tolerance: f64,
    stability_steps: Option<usize>,
) -> PyResult<String> {
    let loaded = load(text, name)?;
    let options = AnalyzeOptions {
        newton: NewtonSettings {
            max_iterations,
            tolerance,
            ..NewtonSettings::default()
        },
        stability_steps,
    };
    let report = py
        .detach(|| reports::analyze(&loaded, &options))
        .map_err(report_error)?;
    Ok(to_json(&report))
}

/// The default `--max-iterations` and `--tolerance` of `rotoropt analyze`.
#[pyfunction]
fn newton_defaults() -> (usize, f64) {
    let d = NewtonSettings::default();
    (d.max_iterations, d.tolerance)
}

/// `rotoropt sensitivity --json` with an exact method (`auto`, `direct`, `adjoint`).
#[pyfunction]
#[pyo3(signature = (text, name, method, azimuths_deg, stability_steps=None))]
fn sensitivity(
    py: Python<'_>,
    text: &str,
    name: &str,
    method: &str,
    azimuths_deg: Vec<f64>,
    stability_steps: Option<usize>,
) -> PyResult<String> {
    use rotoropt::GradientMethod;
    let problem = load(text, name)?.problem;
    reports::require_design_variables(&problem, name).map_err(problem_error)?;
    let method = match method {
        "auto" => reports::auto_method(problem.design_variables().len()),
        "direct" => GradientMethod::Direct,
        "adjoint" => GradientMethod::Adjoint,
        other => {
            return Err(PyValueError::new_err(format!(
                "method {other:?}: give \"auto\", \"direct\" or \"adjoint\" (central \
                 differences are the command line's check: rotoropt sensitivity --method fd)"
            )));
        }
    };
    let options = SensitivityOptions {
        method,
        stability_steps,
        azimuths_deg,
        time_points_in_parallel: false,
    };
    let report = py
        .detach(|| reports::sensitivities(&problem, &options))
        .map_err(report_error)?;
    Ok(to_json(&report))
}

/// `rotoropt stability --json`, and the analysis's validity warnings (which the command
/// prints on stderr).
#[pyfunction]
fn stability(py: Python<'_>, text: &str, name: &str, steps: usize) -> PyResult<(String, String)> {
    let problem = load(text, name)?.problem;
    reports::check_steps(steps).map_err(report_error)?;
    let (report, warnings) = py
        .detach(|| {
            let analysis = rotoropt::Analysis::run(&problem, &NewtonSettings::default())?;
            let report = reports::stability_report(&analysis, steps)?;
            Ok((report, rotoropt::analysis::validity(&analysis)))
        })
        .map_err(report_error)?;
    Ok((to_json(&report), to_json(&warnings)))
}

/// The default Runge–Kutta steps a revolution of the Floquet analyses.
#[pyfunction]
fn floquet_steps() -> usize {
    rotoropt::stability::FLOQUET_STEPS
}

/// The extension module.
#[pymodule]
fn _rotoropt(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ProblemError", m.py().get_type::<ProblemError>())?;
    m.add("AnalysisError", m.py().get_type::<AnalysisError>())?;
    m.add_function(wrap_pyfunction!(read_problem, m)?)?;
    m.add_function(wrap_pyfunction!(parse_problem, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(newton_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(sensitivity, m)?)?;
    m.add_function(wrap_pyfunction!(stability, m)?)?;
    m.add_function(wrap_pyfunction!(floquet_steps, m)?)?;
    studies::register(m)?;
    m.add_class::<model::Model>()?;
    Ok(())
}
