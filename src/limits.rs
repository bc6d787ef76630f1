//! What a run will cost, estimated from the problem before anything is allocated, and
//! the limits a run must stay within unless the user says otherwise.
//!
//! A problem file can ask for more than any machine has: 100 000 time elements make a
//! dense coupled Jacobian of 80 TB, 2000 beam elements a structure of several GB whose
//! eigensolution takes hours. Without a check such a run aborts on a failed allocation,
//! naming nothing, or runs for hours. Each command therefore estimates its memory and its
//! work from the problem's sizes, and refuses (exit 2) a run beyond [`Limits`], naming the
//! field that drives the cost.
//!
//! The estimates are a cost model fitted to measured runs of the baseline and its
//! refinements on a 2-core Xeon (`rotoropt analyze` at 5 to 120 beam elements, 6 to 24
//! time elements, orders 4 and 8, 8 to 26 modes; `modes` at 40 to 120 elements; `stability`
//! at 720 steps). Each term is the work of one stage:
//!
//! * the structure and its modes: dense eigensolution of the 9N-dof assembly, measured to
//!   grow as N^3.5 (3.2 s at 120 elements); memory, a dozen dense 9N × 9N matrices;
//! * one trimmed analysis: the weak form and force summation at every spatial point of
//!   every time point, N(E)(k + 2) of them, each costing more with the modes kept (2.7 ms
//!   per point-set at 8 modes), in about eight Newton iterations, plus the dense LU of the
//!   coupled system of n = m E k + 6 unknowns in each; memory, the Jacobian and its factors
//!   (4 n² numbers) and the linearisations kept at every point;
//! * Floquet stability: every Runge–Kutta step linearises the blade, about 10 ms a step at
//!   the baseline, growing with the elements and the square of the modes;
//! * derivatives, sweeps and optimisations: counted in analyses and stability analyses.
//!
//! The model is meant to be right within a factor of about three: enough to tell a run of
//! seconds from one of hours, which is all a limit needs.

use std::fmt;

use crate::problem::{Problem, StabilityFlight};

/// The memory and work a run may take before it is refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Estimated work, seconds on one core.
    pub seconds: f64,
    /// Estimated peak memory, bytes.
    pub bytes: f64,
}

impl Default for Limits {
    /// One hour of work and 4 GB of memory: beyond either, a run is almost always a slip
    /// in the problem file, and an intended one says so (`--max-minutes`,
    /// `--max-memory-gb`, `--allow-large`).
    fn default() -> Self {
        Limits {
            seconds: 3600.0,
            bytes: 4e9,
        }
    }
}

impl Limits {
    /// No limit at all (`--allow-large`).
    pub const NONE: Limits = Limits {
        seconds: f64::INFINITY,
        bytes: f64::INFINITY,
    };
}

/// An input that drives the cost, as the refusal names it.
#[derive(Debug, Clone, PartialEq)]
pub struct Driver {
    /// The field's JSON path, or the command-line option.
    pub field: String,
    /// Its value as the user wrote it.
    pub value: String,
    /// How many times its typical size it is: the driver with the largest is named.
    pub ratio: f64,
}

impl Driver {
    /// A driver `field = value`, `ratio` times its typical size.
    pub fn new(field: impl Into<String>, value: impl fmt::Display, ratio: f64) -> Self {
        Driver {
            field: field.into(),
            value: value.to_string(),
            ratio,
        }
    }
}

/// A run's estimated cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Work, seconds on one core.
    pub seconds: f64,
    /// Peak memory, bytes.
    pub bytes: f64,
    /// The inputs the cost grows with.
    pub drivers: Vec<Driver>,
}

impl Estimate {
    /// The input most beyond its typical size.
    pub(crate) fn main_driver(&self) -> Option<&Driver> {
        self.drivers
            .iter()
            .max_by(|a, b| a.ratio.total_cmp(&b.ratio))
    }

    /// This estimate `times` over (a sweep's cases, an optimisation's iterations), the
    /// count named as a driver.
    pub fn repeated(mut self, times: f64, driver: Driver) -> Estimate {
        self.seconds *= times;
        self.drivers.push(driver);
        self
    }

    /// This and `other` one after the other: the work adds, the memory is the larger.
    pub fn then(mut self, other: Estimate) -> Estimate {
        self.seconds += other.seconds;
        self.bytes = self.bytes.max(other.bytes);
        self.drivers.extend(other.drivers);
        self
    }

    /// Refuses the run if it exceeds `limits`.
    pub fn check(&self, limits: &Limits, file: &str, run: &str) -> Result<(), LimitError> {
        let over_time = self.seconds > limits.seconds;
        let over_memory = self.bytes > limits.bytes;
        if !(over_time || over_memory) {
            return Ok(());
        }
        let driver = self
            .main_driver()
            .cloned()
            .unwrap_or_else(|| Driver::new("the problem", "as given", 1.0));
        let mut reasons = Vec::new();
        if over_memory {
            reasons.push(format!(
                "about {} of memory (the limit is {}: --max-memory-gb)",
                bytes_text(self.bytes),
                bytes_text(limits.bytes)
            ));
        }
        if over_time {
            reasons.push(format!(
                "about {} of work (the limit is {}: --max-minutes)",
                seconds_text(self.seconds),
                seconds_text(limits.seconds)
            ));
        }
        Err(LimitError {
            file: file.to_string(),
            field: driver.field,
            value: driver.value,
            message: format!(
                "{run} would need {}; make the problem smaller, or raise the limit (or pass \
                 --allow-large) if you mean it",
                reasons.join(" and ")
            ),
        })
    }
}

/// A run refused by [`Estimate::check`].
#[derive(Debug, Clone, thiserror::Error)]
#[error("{file}: {field} = {value}: {message}")]
pub struct LimitError {
    /// The problem file.
    pub file: String,
    /// The field (or option) that drives the cost.
    pub field: String,
    /// Its value.
    pub value: String,
    /// The estimate against the limit, and what to do.
    pub message: String,
}

fn bytes_text(bytes: f64) -> String {
    if bytes >= 1e12 {
        format!("{:.0} TB", bytes / 1e12)
    } else if bytes >= 1e9 {
        format!("{:.1} GB", bytes / 1e9)
    } else {
        format!("{:.0} MB", bytes / 1e6)
    }
}

fn seconds_text(seconds: f64) -> String {
    if seconds >= 2.0 * 86400.0 {
        format!("{:.0} days", seconds / 86400.0)
    } else if seconds >= 2.0 * 3600.0 {
        format!("{:.0} h", seconds / 3600.0)
    } else if seconds >= 120.0 {
        format!("{:.0} min", seconds / 60.0)
    } else {
        format!("{seconds:.1} s")
    }
}

/// The sizes a problem's cost grows with, and their drivers.
struct Sizes {
    elements: f64,
    modes: f64,
    time_elements: f64,
    order: f64,
    drivers: Vec<Driver>,
}

impl Sizes {
    /// `refine` splits every beam element into that many (`modes --refine`).
    fn of(problem: &Problem, refine: usize) -> Sizes {
        let d = &problem.discretisation;
        let elements = (problem.blade.elements.len() * refine.max(1)) as f64;
        let modes = d.modes.total() as f64;
        let mut drivers = vec![
            Driver::new(
                "blade.elements",
                format!("{} elements", problem.blade.elements.len()),
                problem.blade.elements.len() as f64 / 5.0,
            ),
            Driver::new(
                "discretisation.modes",
                format!("{} modes", d.modes.total()),
                modes / 8.0,
            ),
            Driver::new(
                "discretisation.time_elements",
                d.time_elements,
                d.time_elements as f64 / 6.0,
            ),
            Driver::new(
                "discretisation.time_order",
                d.time_order,
                d.time_order as f64 / 4.0,
            ),
        ];
        if refine > 1 {
            drivers.push(Driver::new("--refine", refine, refine as f64));
        }
        Sizes {
            elements,
            modes,
            time_elements: d.time_elements as f64,
            order: d.time_order as f64,
            drivers,
        }
    }

    fn structure(&self) -> (f64, f64) {
        let dofs = 9.0 * self.elements + 6.0;
        let seconds = 0.02 + 1.7e-7 * self.elements.powf(3.5);
        let bytes = 12.0 * 8.0 * dofs * dofs;
        (seconds, bytes)
    }
}

/// The coupled rotating modes of a problem (`rotoropt modes`), with every beam element
/// split into `refine`.
pub fn modes(problem: &Problem, refine: usize) -> Estimate {
    let sizes = Sizes::of(problem, refine);
    let (seconds, bytes) = sizes.structure();
    let drivers = sizes
        .drivers
        .into_iter()
        .filter(|d| d.field == "blade.elements" || d.field == "--refine")
        .collect();
    Estimate {
        seconds,
        bytes: 20e6 + bytes,
        drivers,
    }
}

/// One trimmed analysis (`rotoropt analyze`).
pub fn analysis(problem: &Problem) -> Estimate {
    let sizes = Sizes::of(problem, 1);
    let (structure_seconds, structure_bytes) = sizes.structure();
    let point_sets = sizes.elements * sizes.time_elements * (sizes.order + 2.0);
    let unknowns = sizes.modes * sizes.time_elements * sizes.order + 6.0;
    const NEWTON_ITERATIONS: f64 = 8.0;
    let per_point_set = 2.7e-3 * (1.0 + sizes.modes / 50.0) / (1.0 + 8.0 / 50.0);
    let factorisations = NEWTON_ITERATIONS * unknowns.powi(3) / 3.0 / 2e9;
    let seconds = structure_seconds + point_sets * per_point_set + factorisations;
    let bytes = 20e6
        + structure_bytes
        + 4.0 * 8.0 * unknowns * unknowns
        + 75e3 * point_sets * (sizes.modes / 8.0).max(1.0);
    Estimate {
        seconds,
        bytes,
        drivers: sizes.drivers,
    }
}

/// Floquet stability with `steps` Runge–Kutta steps a revolution about a trimmed
/// analysis (hover needs one eigenanalysis, at no cost worth counting); `steps_field`
/// names where the steps were given.
pub fn stability(problem: &Problem, steps: usize, steps_field: &str, hover: bool) -> Estimate {
    let base = analysis(problem);
    if hover {
        return base;
    }
    let sizes = Sizes::of(problem, 1);
    let per_step = 0.01 * (sizes.elements / 5.0) * (sizes.modes / 8.0).powi(2).max(0.25);
    let floquet = Estimate {
        seconds: steps as f64 * per_step,
        bytes: 8.0 * steps as f64 * (2.0 * sizes.modes).powi(2),
        drivers: vec![Driver::new(steps_field, steps, steps as f64 / 180.0)],
    };
    base.then(floquet)
}

/// Whether the problem's own flight is hover (stability by one eigenanalysis).
pub fn is_hover(problem: &Problem) -> bool {
    problem.flight.advance_ratio == 0.0
}

/// Exact sensitivities of `variables` design variables (`rotoropt sensitivity`), or
/// central differences (`finite_differences`), with Floquet damping derivatives at
/// `stability_steps` when asked for.
pub fn sensitivity(
    problem: &Problem,
    finite_differences: bool,
    stability_steps: Option<usize>,
) -> Estimate {
    let variables = problem.design_variables().len() as f64;
    let one = analysis(problem);
    let runs = if finite_differences {
        2.0 * variables + 1.0
    } else {
        // The derivatives cost about 0.1 of an analysis plus 0.003 a variable (results/VALIDATION.md's
        // cost-growth table).
        1.1 + 0.003 * variables
    };
    let variables_driver = Driver::new(
        "design_variables",
        format!("{variables} variables"),
        variables / 30.0,
    );
    let mut estimate = one.repeated(runs, variables_driver.clone());
    if let Some(steps) = stability_steps {
        // About 2.5 stability analyses a variable through the transition matrix.
        let damping = stability(problem, steps, "--steps", is_hover(problem))
            .repeated(1.0 + 2.5 * variables, variables_driver);
        estimate = estimate.then(damping);
    }
    estimate
}

/// An optimisation's worst case: every iteration up to `optimization.max_iterations`,
/// each one evaluation and one gradient in every flight condition and of every damping
/// constraint in each condition it applies in; and the analyses outside the iterations,
/// of the start in each condition (which normalise the objective) and of the start and
/// the optimum in each for the summary.
pub fn optimization(problem: &Problem, finite_differences: bool) -> Estimate {
    let Some(o) = &problem.optimization else {
        return analysis(problem);
    };
    let flights = crate::optimization::flights(problem);
    let conditions = flights.len() as f64;
    let conditions_driver = || {
        Driver::new(
            "optimization.flight_conditions",
            format!("{conditions} conditions"),
            conditions / 3.0,
        )
    };
    let outside = analysis(problem).repeated(3.0 * conditions, conditions_driver());
    let per_iteration =
        sensitivity(problem, finite_differences, None).repeated(conditions, conditions_driver());
    let variables = problem.design_variables().len() as f64;
    let per_iteration = o
        .damping
        .iter()
        .enumerate()
        .fold(per_iteration, |total, (i, d)| {
            let hover = d.flight == StabilityFlight::Hover || is_hover(problem);
            let field = format!("optimization.damping[{i}].floquet_steps");
            // A hover constraint is one trim and an eigenproblem with its derivatives
            // (about an analysis and a fifth); a Floquet one about 2.5 stability analyses
            // a variable.
            let places = crate::optimization::applies_in(d, &flights).len() as f64;
            let runs = places * if hover { 1.2 } else { 1.0 + 2.5 * variables };
            total.then(stability(problem, d.floquet_steps, &field, hover).repeated(
                runs,
                Driver::new(
                    "design_variables",
                    format!("{variables} variables"),
                    variables / 30.0,
                ),
            ))
        });
    let iterations = o.max_iterations as f64;
    outside.then(per_iteration.repeated(
        iterations,
        Driver::new(
            "optimization.max_iterations",
            o.max_iterations,
            iterations / 30.0,
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn baseline() -> Problem {
        Problem::from_file("problems/lim-chopra-baseline.json".as_ref()).unwrap()
    }

    /// The shipped problems run well within the default limits, and the absurd sizes of
    /// the issue that found this are refused, each naming the field that drives it.
    #[test]
    fn shipped_problems_pass_and_absurd_sizes_are_refused_by_their_field() {
        let limits = Limits::default();
        let p = baseline();
        for estimate in [
            analysis(&p),
            modes(&p, 1),
            stability(&p, 720, "--steps", false),
            sensitivity(&p, true, Some(180)),
        ] {
            estimate.check(&limits, "baseline", "the run").unwrap();
            assert!(estimate.seconds < 600.0, "{estimate:?}");
        }
        let shipped = Problem::from_file("problems/lim-chopra-optimization.json".as_ref()).unwrap();
        optimization(&shipped, false)
            .check(&limits, "shipped", "the run")
            .unwrap();

        let refused = |estimate: Estimate, field: &str| {
            let error = estimate.check(&limits, "f.json", "the run").unwrap_err();
            assert_eq!(error.field, field, "{error}");
            assert!(
                error
                    .to_string()
                    .starts_with(&format!("f.json: {field} = ")),
                "{error}"
            );
        };
        let mut q = p.clone();
        q.discretisation.time_elements = 1000;
        refused(analysis(&q), "discretisation.time_elements");
        q.discretisation.time_elements = 100_000;
        let error = analysis(&q)
            .check(&limits, "f.json", "the run")
            .unwrap_err();
        assert!(error.message.contains("TB of memory"), "{error}");

        let mut q = p.clone();
        let element = q.blade.elements[0].clone();
        q.blade.elements = vec![element; 2000];
        refused(analysis(&q), "blade.elements");
        refused(modes(&p, 64 * 8), "--refine");
        refused(stability(&p, 100_000_000, "--steps", false), "--steps");
        // Hover needs no Runge–Kutta steps, however many are asked for.
        stability(&p, 100_000_000, "--steps", true)
            .check(&limits, "f.json", "the run")
            .unwrap();
        let mut q = shipped.clone();
        q.optimization.as_mut().unwrap().max_iterations = 1_000_000_000;
        refused(optimization(&q, false), "optimization.max_iterations");
    }
}
