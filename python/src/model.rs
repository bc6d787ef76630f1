//! A problem as a function of its design variables, for `rotoropt.openmdao`: the N_b/rev
//! hub loads and the kept modes' frequencies (of the forward-flight trim), the damping
//! ratios (of the hover eigenanalysis), and where the problem has an optimization
//! section, the objective and constraints `rotoropt optimize` works on; with their
//! exact derivatives. The analyses of the design evaluated last are kept, so that the
//! derivatives at that design (OpenMDAO asks for them right after the values) cost
//! the solves alone.

use std::collections::BTreeMap;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use rotoropt::output::{HarmonicPart, Output};
use rotoropt::problem::{DesignVariable, Problem};
use rotoropt::sensitivity::{self, GradientMethod};
use rotoropt::stability::{self, InHover};
use rotoropt::{Analysis, NewtonSettings, NlpProblem, RotorProblem};

use crate::{analysis_error, load, to_json};

/// The trimmed analyses of one design and the objective and constraints there.
struct Evaluated {
    x: Vec<f64>,
    forward: Analysis,
    hover: Analysis,
    /// The objective and the constraints (empty without an optimization section).
    objective: Option<(f64, Vec<f64>)>,
}

/// The problem's outputs as functions of its design variables (the component's model).
#[pyclass(module = "rotoropt._rotoropt")]
pub(crate) struct Model {
    problem: Problem,
    variables: Vec<DesignVariable>,
    rotor: Option<RotorProblem>,
    blades: usize,
    evaluated: Option<Evaluated>,
}

/// The outputs the component gives, of the forward flight's: the N_b/rev hub-load
/// amplitudes and the kept modes' frequencies.
fn forward_output(output: &Output, blades: usize) -> bool {
    match *output {
        Output::HubLoad { harmonic, part, .. } => {
            harmonic == blades && part == HarmonicPart::Amplitude
        }
        Output::Frequency { .. } => true,
        _ => false,
    }
}

/// The trim converged as tightly as central differences of it need.
fn settings() -> NewtonSettings {
    NewtonSettings::for_derivatives()
}

impl Model {
    /// The design `x` of the problem, in flight, and in hover (μ = 0).
    fn problems(&self, x: &[f64]) -> (Problem, Problem) {
        let mut forward = self.problem.derived();
        for (v, &value) in self.variables.iter().zip(x) {
            v.set(&mut forward, value);
        }
        let mut hover = forward.clone();
        hover.flight.advance_ratio = 0.0;
        (forward, hover)
    }

    /// The analyses at `x`, run unless they are those of the design evaluated last.
    fn evaluate_at(&mut self, x: &[f64]) -> Result<&Evaluated, String> {
        if self.evaluated.as_ref().is_none_or(|e| e.x != x) {
            self.evaluated = None;
            let (forward, hover) = self.problems(x);
            let forward = Analysis::run(&forward, &settings()).map_err(|e| e.to_string())?;
            let hover = Analysis::run(&hover, &settings())
                .map_err(|e| format!("the design in hover: {e}"))?;
            let objective = match &mut self.rotor {
                Some(rotor) => {
                    let v = rotor.evaluate(x).map_err(|e| e.message)?;
                    Some((v.objective, v.inequality))
                }
                None => None,
            };
            self.evaluated = Some(Evaluated {
                x: x.to_vec(),
                forward,
                hover,
                objective,
            });
        }
        Ok(self.evaluated.as_ref().expect("evaluated above"))
    }

    /// The outputs' values at `x`, by name (`fz_4p`, `frequency_lag_1`,
    /// `damping_ratio_lag_1`, and `objective` and `constraints`).
    fn values_at(&mut self, x: &[f64]) -> Result<serde_json::Value, String> {
        let blades = self.blades;
        let e = self.evaluate_at(x)?;
        let mut outputs: BTreeMap<String, f64> = sensitivity::output_values(&e.forward)
            .into_iter()
            .filter(|(o, _)| forward_output(o, blades))
            .map(|(o, v)| (o.to_string(), v))
            .collect();
        let hover =
            stability::stability(&e.hover, stability::FLOQUET_STEPS, InHover::Eigenanalysis);
        outputs.extend(
            stability::sensitivity::output_values(&hover)
                .into_iter()
                .filter(|(o, _)| matches!(o, Output::DampingRatio { .. }))
                .map(|(o, v)| (o.to_string(), v)),
        );
        Ok(serde_json::json!({
            "outputs": outputs,
            "objective": e.objective.as_ref().map(|o| o.0),
            "constraints": e.objective.as_ref().map(|o| &o.1),
        }))
    }

    /// The outputs' gradients over the design variables at `x`, by name as
    /// [`Self::values_at`], `constraints` a row per constraint.
    fn partials_at(&mut self, x: &[f64]) -> Result<serde_json::Value, String> {
        let blades = self.blades;
        let variables = self.variables.clone();
        let names: Vec<String> = variables.iter().map(|v| v.name()).collect();
        self.evaluate_at(x)?;
        let e = self.evaluated.as_ref().expect("evaluated above");
        let forward =
            sensitivity::analytic_from(&e.forward, &variables, GradientMethod::Direct, &[0.0])
                .map_err(|e| e.to_string())?;
        let mut gradients: BTreeMap<String, Vec<f64>> = forward
            .outputs
            .into_iter()
            .filter(|(o, _)| forward_output(o, blades))
            .map(|(o, g)| (o.to_string(), g.gradient))
            .collect();
        let solves = sensitivity::direct_solves(&e.hover, &variables).map_err(|e| e.to_string())?;
        let hover = stability::sensitivity::stability_sensitivities(
            &e.hover,
            &solves,
            &names,
            stability::FLOQUET_STEPS,
            InHover::Eigenanalysis,
        )
        .map_err(|e| format!("the design in hover: {e}"))?;
        gradients.extend(
            hover
                .outputs()
                .into_iter()
                .filter(|(o, _)| matches!(o, Output::DampingRatio { .. }))
                .map(|(o, g)| (o.to_string(), g.gradient)),
        );
        let jacobians = match &mut self.rotor {
            Some(rotor) => Some(rotor.gradients(x).map_err(|e| e.message)?),
            None => None,
        };
        Ok(serde_json::json!({
            "outputs": gradients,
            "objective": jacobians.as_ref().map(|j| &j.objective),
            "constraints": jacobians.as_ref().map(|j| &j.inequality),
        }))
    }

    /// `x` checked to hold one finite value per design variable.
    fn check(&self, x: &[f64]) -> PyResult<()> {
        if x.len() != self.variables.len() || x.iter().any(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "{} values given, not all finite or not one per design variable ({})",
                x.len(),
                self.variables.len()
            )));
        }
        Ok(())
    }
}

#[pymethods]
impl Model {
    /// The model of the problem of JSON text `text` (named `name` in errors), normalised
    /// as `rotoropt optimize` normalises it where it has an optimization section.
    #[new]
    fn new(py: Python<'_>, text: &str, name: &str) -> PyResult<Model> {
        let problem = load(text, name)?.problem;
        rotoropt::reports::require_design_variables(&problem, name)
            .map_err(crate::problem_error)?;
        let rotor = match &problem.optimization {
            Some(_) => Some(
                py.detach(|| RotorProblem::new(&problem))
                    .map_err(|e| analysis_error(format!("{name}: {e}")))?,
            ),
            None => None,
        };
        Ok(Model {
            variables: problem.design_variables(),
            blades: problem.rotor.blades,
            problem,
            rotor,
            evaluated: None,
        })
    }

    /// The design variables (name, value in the file, lower, upper, scale), in order.
    fn design_variables(&self) -> Vec<(String, f64, f64, f64, f64)> {
        self.variables
            .iter()
            .map(|v| (v.name(), v.get(&self.problem), v.lower, v.upper, v.scale))
            .collect()
    }

    /// The constraints' names, in the order of the `constraints` output (`g <= 0`).
    fn constraint_names(&self) -> Vec<String> {
        rotoropt::optimization::constraint_names(&self.problem)
    }

    /// The outputs' values at the design `x`, as JSON.
    fn values(&mut self, py: Python<'_>, x: Vec<f64>) -> PyResult<String> {
        self.check(&x)?;
        let v = py.detach(|| self.values_at(&x)).map_err(analysis_error)?;
        Ok(to_json(&v))
    }

    /// The outputs' gradients at the design `x`, as JSON.
    fn partials(&mut self, py: Python<'_>, x: Vec<f64>) -> PyResult<String> {
        self.check(&x)?;
        let v = py.detach(|| self.partials_at(&x)).map_err(analysis_error)?;
        Ok(to_json(&v))
    }
}
