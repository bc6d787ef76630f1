//! The rotor design problem for the SQP optimiser: minimise the weighted sum of squares
//! of the N_b/rev hub loads (each normalised by its value at the starting design),
//! optionally summed over several flight conditions, over the design variables, with
//! rotating frequencies kept in bands, modes' damping kept up (in the conditions each
//! constraint names), the blade mass capped and the autorotational inertia kept up. Values from the trimmed analyses, gradients from the exact
//! sensitivities (or central differences, for comparison).
//!
//! [`RotorProblem`] is the [`NlpProblem`]; [`run`] is the whole `optimize` driver
//! (checkpoint after every iteration, resume, history, plots, summary), in an output
//! directory it locks and writes whole.

mod constraints;
mod driver;
mod error;
mod out_dir;
mod report;
pub mod studies;
mod warm_start;

pub(crate) use warm_start::{WarmFlight, WarmStarts};

pub use constraints::Damping;
pub(crate) use constraints::applies_in;
pub(crate) use constraints::{Constraint, Reference, StabilityCase};
pub use driver::problem_digest_from;
pub use driver::{
    Checkpoint, OptimizationError, OptimizationOutcome, RunOptions, problem_digest, run, run_from,
};
pub use report::{ConditionSummary, ConstraintValue, LoadChange, Summary};

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::analysis::Analysis;
use crate::output::{HarmonicPart, LoadComponent, Output};
use crate::problem::{DesignVariable, Flight, Optimization, Problem, Property, StabilityFlight};
use crate::response::NewtonSettings;
/// How the optimiser's gradients are computed: exact (the damping constraints' always
/// by the direct method, which their transition-matrix derivatives need) or central
/// differences of the trimmed analysis (the mass and inertia constraint rows stay
/// closed-form whatever the method: they need no analysis).
pub use crate::sensitivity::GradientMethod;
use crate::sensitivity::{self, Gradient, Sensitivities};
use crate::sqp::{
    CheapValues, EvaluationError, Jacobians, LeastSquares, NlpProblem, SqpSettings, Values,
};
use crate::stability;
use crate::structure::{BladeStructure, DofKind};

/// Blade mass Σ(m l + m_ns), in m0·R.
pub fn blade_mass(problem: &Problem) -> f64 {
    crate::structure::blade_mass(problem)
}

/// Autorotational (flap) inertia about the hub, Σ(∫m x² dx + m_ns x_ns²), in m0·R³.
pub(crate) fn autorotational_inertia(problem: &Problem) -> f64 {
    let mut x = 0.0;
    let mut total = 0.0;
    for e in &problem.blade.elements {
        let (a, b) = (x, x + e.length);
        total += e.mass * (b * b * b - a * a * a) / 3.0;
        let station = a + e.nsm_station * e.length;
        total += e.nsm * station * station;
        x = b;
    }
    total
}

/// The derivatives of [`blade_mass`] and of [`autorotational_inertia`] with respect to
/// `property` of `element`, exactly. Written out for every property, not for the design
/// variables alone, so that a property made a design variable has its constraint rows
/// already: the flap inertia about the hub sees the masses and their radial stations
/// only, and a stiffness, a radius of gyration or an offset moves no mass (a c.g. shift
/// moves the mass, it does not add any).
pub(crate) fn mass_and_inertia_derivatives(
    problem: &Problem,
    property: Property,
    element: usize,
) -> (f64, f64) {
    match property {
        Property::Mass => {
            let a: f64 = problem.blade.elements[..element]
                .iter()
                .map(|e| e.length)
                .sum();
            let length = problem.blade.elements[element].length;
            let b = a + length;
            (length, (b * b * b - a * a * a) / 3.0)
        }
        Property::Nsm => {
            let r = nsm_station(problem, element);
            (1.0, r * r)
        }
        Property::EiFlap
        | Property::EiLag
        | Property::Gj
        | Property::Ea
        | Property::KA
        | Property::KM1
        | Property::KM2
        | Property::CgOffset
        | Property::TensionOffset
        | Property::NsmOffset => (0.0, 0.0),
    }
}

/// Radial position of an element's non-structural mass.
fn nsm_station(problem: &Problem, element: usize) -> f64 {
    let start: f64 = problem.blade.elements[..element]
        .iter()
        .map(|e| e.length)
        .sum();
    let e = &problem.blade.elements[element];
    start + e.nsm_station * e.length
}

/// Names of the constraints, in the order of [`RotorProblem`]'s inequality vector.
pub fn constraint_names(problem: &Problem) -> Vec<String> {
    problem
        .optimization
        .as_ref()
        .map(|o| {
            constraints::list(o, &flights(problem))
                .iter()
                .map(Constraint::name)
                .collect()
        })
        .unwrap_or_default()
}

/// Variables within this fraction of their range from a bound are reported at it: the
/// QP's interior-point iterates stop short of an active bound by round-off (the shipped
/// run left `nsm[0]` at 6.6e-16 on a range of 0.05, 1.3e-14 of it), and a design reads
/// as a design only with those at their bounds.
pub const AT_BOUND: f64 = 1e-9;

/// Which bound a variable is at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Bound {
    /// Its lower bound.
    Lower,
    /// Its upper bound.
    Upper,
}

/// A design variable at one of its bounds at the optimum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActiveBound {
    /// The variable, e.g. `nsm[0]`.
    pub variable: String,
    /// Which bound.
    pub bound: Bound,
    /// Its value there.
    pub value: f64,
}

/// A design variable that has no effect at the optimum: reported at its start value,
/// not where round-off left it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InactiveVariable {
    /// The variable, e.g. `nsm_offset[0]`.
    pub variable: String,
    /// Why it has no effect.
    pub reason: String,
    /// The value reported (the start's).
    pub value: f64,
}

/// The optimiser's last iterate as a design ([`RotorProblem::design_at_optimum`]).
#[derive(Debug, Clone, PartialEq)]
pub struct OptimumDesign {
    /// The variables' values: the iterate's, but at a bound where within [`AT_BOUND`]
    /// of it, and at the start's where without effect.
    pub x: Vec<f64>,
    /// The variables at a bound.
    pub active_bounds: Vec<ActiveBound>,
    /// The variables without effect.
    pub inactive: Vec<InactiveVariable>,
}

/// One flight condition of the objective, with its weight and its starting loads.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    /// The flight (the problem's own with μ and C_W/σ replaced).
    pub flight: Flight,
    /// Weight in the sum over conditions.
    pub weight: f64,
    /// The N_b/rev hub loads at the starting design in this condition, which normalise
    /// the objective.
    pub normalisers: [f64; 6],
}

/// One flight condition's N_b/rev hub loads at a design, and the design's objective in
/// that condition alone (`RotorProblem::evaluated_conditions`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConditionLoads {
    /// μ.
    pub advance_ratio: f64,
    /// C_W/σ.
    pub weight_coefficient_over_solidity: f64,
    /// The condition's weight in the objective, as given.
    pub weight: f64,
    /// The six N_b/rev hub loads.
    pub hub_loads_4p: crate::analysis::Loads,
    /// Σ_k w_k (F_k/F_k,start)² in this condition (component weights normalised): 1 at
    /// the start; the objective is the conditions' weighted mean of it.
    pub objective: f64,
}

/// The rotor problem as an [`NlpProblem`] over the design variables' property values.
pub struct RotorProblem {
    start: Problem,
    variables: Vec<DesignVariable>,
    optimization: Optimization,
    constraints: Vec<Constraint>,
    conditions: Vec<Condition>,
    reference: Reference,
    newton: NewtonSettings,
    gradients: GradientMethod,
    /// Trimmed analyses run (a finite-difference gradient counts its 2n + 1, an exact
    /// one 1 unless the design's evaluation left its analyses), for the history.
    pub analyses: usize,
    /// The trimmed analyses of the design evaluated last: the optimiser asks for the
    /// gradients where it has just evaluated, and the exact derivatives need nothing
    /// from the analysis but the analysis.
    evaluated: Option<Evaluated>,
    /// The objective's residuals and their Jacobian at the design whose gradients were
    /// computed last ([`NlpProblem::least_squares`]).
    least_squares: Option<(Vec<f64>, LeastSquares)>,
    /// The converged solutions of the designs evaluated so far, each analysis's start.
    pub warm_starts: WarmStarts,
    /// Newton iterations of the trimmed analyses run so far, for the history.
    pub newton_iterations: usize,
    /// Free-vibration analyses run for the cheap constraint values
    /// ([`NlpProblem::cheap_constraints`]), beside the trimmed ones.
    pub free_vibrations: usize,
    /// Why the last evaluation that failed failed: the reason the driver records for a
    /// refused trial step ([`Refusal`]).
    pub last_failure: Option<String>,
    /// The kept modes (names) of the design evaluated last, in the first condition.
    trial_basis: Option<Vec<String>>,
    /// The kept modes of the design whose gradients were computed last: the iterate.
    iterate_basis: Option<Vec<String>>,
}

/// A trial design the optimiser could not use, and why: its trim or response did not
/// converge, a constrained mode had no clear identity there
/// (`constraints::identity_refusal`), or the merit function refused it where it keeps
/// another modal basis than the iterate (`RotorProblem::basis_change`). A run that
/// ends at its iteration limit with its trust radius collapsed says by these what
/// stopped it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Refusal {
    /// The SQP iteration whose trial design it was.
    pub iteration: usize,
    /// The reason.
    pub reason: String,
}

/// The trimmed analyses of one design: one per flight condition, and one per stability
/// case that has its own.
struct Evaluated {
    x: Vec<f64>,
    conditions: Vec<Analysis>,
    stability: BTreeMap<StabilityCase, Analysis>,
}

/// The names of the kept modes of `analysis`, in ascending frequency.
fn kept_modes(analysis: &Analysis) -> Vec<String> {
    let modes = &analysis.model.modes;
    modes
        .kept
        .iter()
        .map(|&i| stability::mode_name(modes.all[i].kind, modes.all[i].kind_index))
        .collect()
}

/// The flights of the objective's conditions, without their weights: the problem's own
/// flight unless the optimization section lists several.
pub fn flights(problem: &Problem) -> Vec<Flight> {
    condition_flights(problem)
        .into_iter()
        .map(|(flight, _)| flight)
        .collect()
}

/// The flights of the objective with their weights: the problem's own flight unless
/// the optimization section lists several.
fn condition_flights(problem: &Problem) -> Vec<(Flight, f64)> {
    let listed = problem
        .optimization
        .as_ref()
        .map(|o| o.flight_conditions.as_slice())
        .unwrap_or_default();
    if listed.is_empty() {
        return vec![(problem.flight.clone(), 1.0)];
    }
    listed
        .iter()
        .map(|c| {
            let flight = Flight {
                advance_ratio: c.advance_ratio,
                weight_coefficient_over_solidity: c.weight_coefficient_over_solidity,
                ..problem.flight.clone()
            };
            (flight, c.weight)
        })
        .collect()
}

/// Σ_k w_k (F_k/F_k,start)² in condition `c`, for component weights `w` summing to 1.
fn condition_objective(w: &[f64; 6], c: &Condition, loads: &[f64; 6]) -> f64 {
    (0..6)
        .map(|k| w[k] * (loads[k] / c.normalisers[k]).powi(2))
        .sum()
}

/// Why a problem cannot be set up for the optimiser ([`RotorProblem::new`]).
#[derive(Debug, Clone, thiserror::Error)]
pub enum SetupError {
    /// The problem cannot be optimised as given: an input error.
    #[error("{0}")]
    Input(String),
    /// The starting design does not trim in one of the flight conditions: the run
    /// failed, though the input is well formed.
    #[error(
        "the starting design does not trim at μ = {advance_ratio}, C_W/σ = {weight_coefficient}: {message}"
    )]
    StartNotTrimmed {
        /// The condition's advance ratio.
        advance_ratio: f64,
        /// Its C_W/σ.
        weight_coefficient: f64,
        /// The analysis's error.
        message: String,
    },
}

impl RotorProblem {
    /// The problem of a problem file with `design_variables` and `optimization`
    /// sections, normalised at its starting design (one analysis per flight condition),
    /// with exact gradients.
    pub fn new(problem: &Problem) -> Result<Self, SetupError> {
        let optimization = problem
            .optimization
            .clone()
            .ok_or_else(|| SetupError::Input("the problem has no optimization section".into()))?;
        let variables = problem.design_variables();
        if variables.is_empty() {
            return Err(SetupError::Input(
                "the problem has no design variables".to_string(),
            ));
        }
        let newton = NewtonSettings::for_derivatives();
        let start_x: Vec<f64> = variables.iter().map(|v| v.get(problem)).collect();
        let mut warm_starts = WarmStarts::default();
        let mut newton_iterations = 0;
        let mut conditions = Vec::new();
        let flights = flights(problem);
        for (flight, weight) in condition_flights(problem) {
            let mut p = problem.clone();
            p.flight = flight.clone();
            let analysis = Analysis::run(&p, &newton).map_err(|e| SetupError::StartNotTrimmed {
                advance_ratio: flight.advance_ratio,
                weight_coefficient: flight.weight_coefficient_over_solidity,
                message: e.to_string(),
            })?;
            // A forward-flight damping constraint's Runge–Kutta steps must resolve the
            // kept modes of each condition it is evaluated in.
            for (i, d) in optimization.damping.iter().enumerate() {
                let floquet = d.flight == StabilityFlight::ForwardFlight;
                if floquet && applies_in(d, &flights).contains(&conditions.len()) {
                    stability::check_steps(
                        &analysis.model,
                        d.floquet_steps,
                        stability::InHover::Eigenanalysis,
                    )
                    .map_err(|message| {
                        SetupError::Input(format!(
                            "optimization.damping[{i}].floquet_steps = {}: {message}",
                            d.floquet_steps
                        ))
                    })?;
                }
            }
            newton_iterations += analysis.solution.history.len() - 1;
            warm_starts.record(
                WarmFlight::Condition(conditions.len()),
                &start_x,
                &analysis.solution,
            );
            conditions.push(Condition {
                flight,
                weight,
                normalisers: analysis.vibratory_hub_loads(),
            });
        }
        Ok(RotorProblem {
            start: problem.clone(),
            variables,
            constraints: constraints::list(&optimization, &flights),
            optimization,
            analyses: conditions.len(),
            conditions,
            reference: Reference {
                mass: blade_mass(problem),
                inertia: autorotational_inertia(problem),
            },
            newton,
            gradients: GradientMethod::Direct,
            evaluated: None,
            least_squares: None,
            warm_starts,
            newton_iterations,
            free_vibrations: 0,
            last_failure: None,
            trial_basis: None,
            iterate_basis: None,
        })
    }

    /// A trimmed analysis of `problem`, design `x` in `flight`, started from the nearest
    /// design's solution there, and kept as a start for the next.
    fn analyse(
        &mut self,
        problem: &Problem,
        x: &[f64],
        flight: WarmFlight,
    ) -> Result<Analysis, EvaluationError> {
        let scale: Vec<f64> = self.variables.iter().map(|v| v.scale).collect();
        let start = self.warm_starts.nearest(flight, x, &scale);
        self.analyses += 1;
        // A design where the trim or the response does not converge is a rejected step.
        let analysis = Analysis::run_from(problem, &self.newton, start.as_ref())
            .map_err(|e| EvaluationError::new(e.to_string()))?;
        self.newton_iterations += analysis.solution.history.len() - 1;
        self.warm_starts.record(flight, x, &analysis.solution);
        Ok(analysis)
    }

    /// Where the design evaluated last keeps other modes in its basis than the iterate
    /// does (a mode kept beside a kept one whose name is a guess, [`crate::modes::select`]),
    /// what the two keep: the objective jumps where the kept basis changes, and a step
    /// across that is refused by the merit function whatever its length. Only a
    /// diagnosis for the record ([`Refusal`]); the iteration does not read it.
    pub(crate) fn basis_change(&self) -> Option<String> {
        let (trial, iterate) = (self.trial_basis.as_ref()?, self.iterate_basis.as_ref()?);
        (trial != iterate).then(|| {
            format!(
                "the trial design keeps the modes {} where the iterate keeps {}: the \
                 objective is discontinuous where the kept basis changes (a kept mode whose \
                 name is a guess keeps its partner); more kept modes \
                 (discretisation.modes) move the change out of the way",
                trial.join(", "),
                iterate.join(", ")
            )
        })
    }

    /// The same problem with gradients computed by `method`.
    pub fn with_gradients(mut self, method: GradientMethod) -> Self {
        self.gradients = method;
        self
    }

    /// How the gradients are computed.
    pub fn gradient_method(&self) -> GradientMethod {
        self.gradients
    }

    /// The flight conditions of the objective.
    pub fn conditions(&self) -> &[Condition] {
        &self.conditions
    }

    /// The constraints, in the order of the inequality vector.
    pub fn constraints(&self) -> &[Constraint] {
        &self.constraints
    }

    /// The design variables.
    pub fn variables(&self) -> &[DesignVariable] {
        &self.variables
    }

    /// The starting design (the problem file as read).
    pub fn start(&self) -> &Problem {
        &self.start
    }

    /// The starting design's variable values.
    pub fn start_values(&self) -> Vec<f64> {
        self.variables.iter().map(|v| v.get(&self.start)).collect()
    }

    /// The problem file at design `x` (in the problem's own flight).
    pub fn problem_at(&self, x: &[f64]) -> Problem {
        let mut p = self.start.derived();
        for (v, &value) in self.variables.iter().zip(x) {
            v.set(&mut p, value);
        }
        p
    }

    /// The iterate `x` as a design: each variable within [`AT_BOUND`] of its range from
    /// a bound put at it, and the offset of a non-structural mass that is not there
    /// (its element's mass zero at the design) put back at its start value, since it
    /// moves nothing (the shipped run left `nsm_offset[0]` at 4.3e-15 where element 0
    /// carries no mass). Neither changes an output beyond round-off.
    pub fn design_at_optimum(&self, x: &[f64]) -> OptimumDesign {
        let mut x = x.to_vec();
        let mut active_bounds = Vec::new();
        for (v, value) in self.variables.iter().zip(x.iter_mut()) {
            let near = AT_BOUND * (v.upper - v.lower);
            let bound = if *value - v.lower <= near {
                Some((Bound::Lower, v.lower))
            } else if v.upper - *value <= near {
                Some((Bound::Upper, v.upper))
            } else {
                None
            };
            if let Some((bound, at)) = bound {
                *value = at;
                active_bounds.push(ActiveBound {
                    variable: v.name(),
                    bound,
                    value: at,
                });
            }
        }
        let design = self.problem_at(&x);
        let start = self.start_values();
        let mut inactive = Vec::new();
        for (i, v) in self.variables.iter().enumerate() {
            if v.kind == crate::problem::Property::NsmOffset
                && design.blade.elements[v.element].nsm == 0.0
            {
                x[i] = start[i];
                active_bounds.retain(|b| b.variable != v.name());
                inactive.push(InactiveVariable {
                    variable: v.name(),
                    reason: format!(
                        "element {} carries no non-structural mass at the optimum, so its \
                         offset moves nothing",
                        v.element
                    ),
                    value: start[i],
                });
            }
        }
        OptimumDesign {
            x,
            active_bounds,
            inactive,
        }
    }

    /// The design `x` flown in condition `c`.
    fn problem_in(&self, x: &[f64], c: &Condition) -> Problem {
        let mut p = self.problem_at(x);
        p.flight = c.flight.clone();
        p
    }

    /// The SQP settings from the problem's optimization section.
    pub fn settings(&self) -> SqpSettings {
        SqpSettings {
            max_iterations: self.optimization.max_iterations,
            stationarity_tolerance: self.optimization.tolerance,
            feasibility_tolerance: 1e-7,
            complementarity_tolerance: 1e-7,
            initial_trust_radius: self.optimization.move_limit,
            hessian: self.optimization.hessian,
            ..SqpSettings::default()
        }
    }

    /// The weights of the hub-load components over their sum, and of the conditions
    /// over theirs, so that the objective is 1 at the start.
    fn weights(&self) -> ([f64; 6], Vec<f64>) {
        let w = self.optimization.objective.to_array();
        let total: f64 = w.iter().sum();
        let conditions: f64 = self.conditions.iter().map(|c| c.weight).sum();
        (
            w.map(|x| x / total),
            self.conditions
                .iter()
                .map(|c| c.weight / conditions)
                .collect(),
        )
    }

    /// The objective Σ_c W_c Σ_k w_k (F_kc/F_kc,start)², weights normalised (1 at the
    /// start). Squares, not the amplitudes themselves: an amplitude √(c² + s²) has a
    /// kink where it vanishes, which the optimiser does approach (the 4P vertical shear
    /// can be all but cancelled), and its square c² + s² is smooth there.
    pub fn objective(&self, loads: &[[f64; 6]]) -> f64 {
        let (w, wc) = self.weights();
        self.conditions
            .iter()
            .zip(loads)
            .zip(&wc)
            .map(|((c, l), wc)| wc * condition_objective(&w, c, l))
            .sum()
    }

    /// The design evaluated last ([`NlpProblem::evaluate`]), condition by condition:
    /// its hub loads and its objective in each; none before an evaluation or after a
    /// failed one.
    pub(crate) fn evaluated_conditions(&self) -> Option<Vec<ConditionLoads>> {
        let evaluated = self.evaluated.as_ref()?;
        let (w, _) = self.weights();
        let conditions = self.conditions.iter().zip(&evaluated.conditions);
        Some(
            conditions
                .map(|(c, analysis)| {
                    let loads = analysis.vibratory_hub_loads();
                    ConditionLoads {
                        advance_ratio: c.flight.advance_ratio,
                        weight_coefficient_over_solidity: c.flight.weight_coefficient_over_solidity,
                        weight: c.weight,
                        hub_loads_4p: crate::analysis::Loads::from_array(loads),
                        objective: condition_objective(&w, c, &loads),
                    }
                })
                .collect(),
        )
    }

    /// The damping ratios of the stability cases the constraints need, at the design
    /// `x`, each in its condition (whose trimmed analyses, one per condition, may be
    /// given); with their gradients if `gradients` (exact, or central differences with
    /// the finite-difference method). The analyses of the cases with their own flight
    /// are taken from `kept` where there, and left there when run for the values.
    fn damping(
        &mut self,
        x: &[f64],
        analyses: Option<&[Analysis]>,
        gradients: bool,
        kept: &mut BTreeMap<StabilityCase, Analysis>,
    ) -> Result<Damping, EvaluationError> {
        let fail = |e: &dyn std::fmt::Display| EvaluationError::new(e.to_string());
        let mut damping = Damping::new();
        for case in constraints::stability_cases(&self.constraints) {
            let problem = self.problem_in(x, &self.conditions[case.condition]);
            let p = constraints::stability_problem(&problem, case);
            let analysis = analyses.map(|a| &a[case.condition]);
            let steps = case.steps.max(1);
            let outputs = if gradients {
                match self.gradients {
                    GradientMethod::Direct | GradientMethod::Adjoint => {
                        let own = match (case.flight, analysis) {
                            (StabilityFlight::ForwardFlight, Some(a)) => Some(a),
                            _ => kept.get(&case),
                        };
                        let labels: Vec<(DofKind, usize)> = self
                            .constraints
                            .iter()
                            .filter(|c| c.case() == Some(case))
                            .filter_map(Constraint::mode)
                            .map(|(mode, index)| (DofKind::from(mode), index))
                            .collect();
                        let run;
                        let analysis = match own {
                            Some(a) => a,
                            None => {
                                self.analyses += 1;
                                run = Analysis::run(&p, &self.newton).map_err(|e| fail(&e))?;
                                &run
                            }
                        };
                        stability::sensitivity::damping_outputs_from(
                            analysis,
                            &self.variables,
                            steps,
                            &labels,
                        )
                        .map_err(|e| fail(&e))?
                    }
                    GradientMethod::FiniteDifference { relative_step } => {
                        self.analyses += 2 * self.variables.len() + 1;
                        let values = |a: &Analysis| {
                            stability::sensitivity::output_values(&stability::stability(
                                a,
                                steps,
                                stability::InHover::Eigenanalysis,
                            ))
                        };
                        sensitivity::finite_difference_of(
                            &p,
                            relative_step,
                            &self.newton,
                            &values,
                            &mut |_, _| {},
                        )
                        .map_err(|e| fail(&e))?
                        .outputs
                    }
                }
            } else {
                let own = match (case.flight, analysis) {
                    (StabilityFlight::ForwardFlight, Some(a)) => a,
                    _ => {
                        let flight = WarmFlight::stability(case.flight, case.condition);
                        let computed = self.analyse(&p, x, flight)?;
                        kept.entry(case).insert_entry(computed).into_mut()
                    }
                };
                stability::sensitivity::output_values(&stability::stability(
                    own,
                    steps,
                    stability::InHover::Eigenanalysis,
                ))
                .into_iter()
                .map(|(k, value)| {
                    (
                        k,
                        Gradient {
                            value,
                            gradient: Vec::new(),
                        },
                    )
                })
                .collect()
            };
            damping.insert(case, outputs);
        }
        Ok(damping)
    }

    /// Sensitivities of the design in one condition, by the chosen method; the exact ones
    /// from the condition's analysis where given.
    fn sensitivities(
        &mut self,
        problem: &Problem,
        analysis: Option<&Analysis>,
    ) -> Result<Sensitivities, EvaluationError> {
        let fail = |e: sensitivity::SensitivityError| EvaluationError::new(e.to_string());
        match self.gradients {
            method @ (GradientMethod::Direct | GradientMethod::Adjoint) => match analysis {
                Some(a) => sensitivity::analytic_from(a, &self.variables, method, &[0.0]),
                None => {
                    self.analyses += 1;
                    sensitivity::analytic(problem, method, &self.newton)
                }
            }
            .map_err(fail),
            GradientMethod::FiniteDifference { relative_step } => {
                self.analyses += 2 * self.variables.len() + 1;
                sensitivity::finite_difference(problem, relative_step, &self.newton, &mut |_, _| {})
                    .map_err(fail)
            }
        }
    }
}

impl NlpProblem for RotorProblem {
    fn dimension(&self) -> usize {
        self.variables.len()
    }

    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (
            self.variables.iter().map(|v| v.lower).collect(),
            self.variables.iter().map(|v| v.upper).collect(),
        )
    }

    fn num_equality(&self) -> usize {
        0
    }

    fn num_inequality(&self) -> usize {
        self.constraints.len()
    }

    fn variable_scale(&self) -> Option<Vec<f64>> {
        Some(self.variables.iter().map(|v| v.scale).collect())
    }

    fn evaluate(&mut self, x: &[f64]) -> Result<Values, EvaluationError> {
        let values = self.evaluate_design(x);
        self.last_failure = values.as_ref().err().map(|e| e.message.clone());
        values
    }

    fn gradients(&mut self, x: &[f64]) -> Result<Jacobians, EvaluationError> {
        // The SQP asks for gradients only at the design it has just evaluated and is
        // accepting (unless those gradients fail): the design evaluated last is the new
        // iterate, for the diagnosis of basis_change.
        self.iterate_basis.clone_from(&self.trial_basis);
        let (w, wc) = self.weights();
        let nb = self.start.rotor.blades;
        let mut objective = vec![0.0; self.variables.len()];
        let mut first = None;
        let mut residuals = LeastSquares {
            residuals: Vec::new(),
            jacobian: Vec::new(),
        };
        self.least_squares = None;
        let mut evaluated = self.evaluated.take().filter(|e| e.x == x);
        let mut no_stability = BTreeMap::new();
        for (i, weight) in wc.iter().enumerate() {
            let problem = self.problem_in(x, &self.conditions[i]);
            let analysis = evaluated.as_ref().map(|e| &e.conditions[i]);
            let s = self.sensitivities(&problem, analysis)?;
            let c = &self.conditions[i];
            for component in LoadComponent::ALL {
                let k = component.index();
                // The objective's term W_c w_k (F_c² + F_s²)/N² as two squared residuals
                // √(W_c w_k)/N × (F_c, F_s); its gradient is 2Σ r ∇r.
                let factor = (weight * w[k]).sqrt() / c.normalisers[k];
                for part in [HarmonicPart::Cos, HarmonicPart::Sin] {
                    let output = &s.outputs[&Output::HubLoad {
                        component,
                        harmonic: nb,
                        part,
                    }];
                    let r = factor * output.value;
                    let row: Vec<f64> = output.gradient.iter().map(|g| factor * g).collect();
                    for (o, g) in objective.iter_mut().zip(&row) {
                        *o += 2.0 * r * g;
                    }
                    residuals.residuals.push(r);
                    residuals.jacobian.push(row);
                }
            }
            if i == 0 {
                first = Some((problem, s));
            }
        }
        let (analyses, kept) = match &mut evaluated {
            Some(e) => (Some(e.conditions.as_slice()), &mut e.stability),
            None => (None, &mut no_stability),
        };
        let damping = self.damping(x, analyses, true, kept)?;
        // The frequency rows from the first condition's sensitivities, as the values.
        let (problem, s) = first.expect("there is at least one condition");
        let inequality = self
            .constraints
            .iter()
            .map(|g| g.gradient(&problem, &self.variables, &s, &damping, &self.reference))
            .collect::<Result<_, _>>()?;
        self.evaluated = evaluated;
        self.least_squares = Some((x.to_vec(), residuals));
        Ok(Jacobians {
            objective,
            equality: Vec::new(),
            inequality,
        })
    }

    fn least_squares(&mut self, x: &[f64]) -> Option<LeastSquares> {
        self.least_squares
            .as_ref()
            .filter(|(at, _)| at == x)
            .map(|(_, ls)| ls.clone())
    }

    /// The frequency bands, mass and inertia: the modes at the reference pitch, as the
    /// forward-flight model computes them, cost a free-vibration analysis, a small part
    /// of a trimmed one, and mass and inertia are closed form.
    fn cheap_constraints(&mut self, x: &[f64]) -> Option<CheapValues> {
        let problem = self.problem_in(x, &self.conditions[0]);
        let pitch = crate::flight::reference_pitch(&problem);
        let structure = BladeStructure::from_problem(&problem, pitch);
        let start = BladeStructure::start_of(&problem, pitch);
        let modes = crate::modes::rotating_modes(
            &structure,
            start.as_ref(),
            1.0,
            &problem.discretisation.modes,
        )
        .ok()?;
        self.free_vibrations += 1;
        Some(CheapValues {
            equality: Vec::new(),
            inequality: self
                .constraints
                .iter()
                .map(|g| g.design_value(&problem, &modes, &self.reference))
                .collect(),
        })
    }
}

impl RotorProblem {
    /// The objective and constraints at design `x` ([`NlpProblem::evaluate`]).
    fn evaluate_design(&mut self, x: &[f64]) -> Result<Values, EvaluationError> {
        let mut loads = Vec::with_capacity(self.conditions.len());
        self.evaluated = None;
        let mut analyses = Vec::with_capacity(self.conditions.len());
        let mut stability = BTreeMap::new();
        for i in 0..self.conditions.len() {
            let problem = self.problem_in(x, &self.conditions[i]);
            let analysis = self.analyse(&problem, x, WarmFlight::Condition(i))?;
            loads.push(analysis.vibratory_hub_loads());
            analyses.push(analysis);
        }
        let damping = self.damping(x, Some(&analyses), false, &mut stability)?;
        if let Some(refusal) = analyses
            .iter()
            .chain(stability.values())
            .find_map(|a| constraints::identity_refusal(&self.constraints, a))
        {
            return Err(EvaluationError::new(refusal));
        }
        // The frequencies are the first condition's (they depend on the flight only
        // through the reference pitch of the modes); each damping ratio is its case's.
        let problem = self.problem_in(x, &self.conditions[0]);
        let inequality = self
            .constraints
            .iter()
            .map(|g| g.value(&problem, &analyses[0], &damping, &self.reference))
            .collect::<Result<_, _>>()?;
        self.trial_basis = Some(kept_modes(&analyses[0]));
        self.evaluated = Some(Evaluated {
            x: x.to_vec(),
            conditions: analyses,
            stability,
        });
        Ok(Values {
            objective: self.objective(&loads),
            equality: Vec::new(),
            inequality,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`mass_and_inertia_derivatives`] against central differences of
    /// [`blade_mass`] and [`autorotational_inertia`], for every property (design
    /// variable or not) at the root, mid-span and tip elements. Both are linear in each
    /// property, so the differences are exact but for rounding: with steps of 1e-3 of
    /// the property's size the rounding is about 1e-16/1e-3 of the totals (≈ 1), hence
    /// 1e-10 absolute; a missing term (an element's l, ∫x² dx or x_ns², at least
    /// 2.6e-3 in the baseline's elements) fails it.
    #[test]
    fn mass_and_inertia_derivatives_match_central_differences_for_every_property() {
        let p = Problem::from_json(
            include_str!("../../problems/lim-chopra-baseline.json"),
            "problems/lim-chopra-baseline.json",
        )
        .unwrap();
        let n = p.blade.elements.len();
        for property in Property::ALL {
            for element in [0, n / 2, n - 1] {
                let value = property.value(&p.blade.elements[element]);
                let h = 1e-3 * value.abs().max(1e-3);
                let at = |delta: f64| {
                    let mut q = p.clone();
                    *property.value_mut(&mut q.blade.elements[element]) = value + delta;
                    q
                };
                let (plus, minus) = (at(h), at(-h));
                let (d_mass, d_inertia) = mass_and_inertia_derivatives(&p, property, element);
                let cases = [
                    (
                        "mass",
                        (blade_mass(&plus) - blade_mass(&minus)) / (2.0 * h),
                        d_mass,
                    ),
                    (
                        "inertia",
                        (autorotational_inertia(&plus) - autorotational_inertia(&minus))
                            / (2.0 * h),
                        d_inertia,
                    ),
                ];
                for (what, fd, exact) in cases {
                    assert!(
                        (fd - exact).abs() < 1e-10,
                        "d {what}/d {}[{element}]: {exact} exact, {fd} by differences",
                        property.name()
                    );
                }
            }
        }
    }
}
