//! The convergence study of the N_b/rev hub loads with the discretisation: the time
//! elements, the Lagrange order of each and the modes kept, each varied alone about the
//! problem's own discretisation, against a reference finer in all three.
//!
//! [`cases`] lists the study's grid (so that a caller can estimate its cost with
//! [`estimate`] before anything runs), [`run`] trims every case and returns a
//! [`ConvergenceStudy`], a plain report that `rotoropt convergence` prints as a markdown
//! table and serialises with `--json`.

use serde::Serialize;

use crate::analysis::Analysis;
use crate::limits;
use crate::problem::{ModeCounts, Problem, ProblemError};
use crate::response::{NewtonSettings, ResponseError};

/// One discretisation of the study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConvergenceCase {
    /// What the case varies: "time elements", "Lagrange order", "modes" or "reference".
    pub varied: String,
    /// Finite elements in time a revolution.
    pub time_elements: usize,
    /// Lagrange order of each time element.
    pub time_order: usize,
    /// Modes kept of each kind.
    pub modes: ModeCounts,
}

impl ConvergenceCase {
    /// `base` with this case's discretisation.
    pub fn problem(&self, base: &Problem) -> Problem {
        let mut p = base.clone();
        p.discretisation.time_elements = self.time_elements;
        p.discretisation.time_order = self.time_order;
        p.discretisation.modes = self.modes.clone();
        p
    }

    /// The case as the progress of a study names it, e.g. `modes: 8 × 5`.
    pub fn label(&self) -> String {
        format!(
            "{}: {} × {}",
            self.varied, self.time_elements, self.time_order
        )
    }
}

/// The study's grid about `base`'s discretisation: 3 to 12 time elements, orders 2 to 6,
/// six mode sets from one of flap, lag and torsion to (4, 4, 3, 2), and last the
/// reference, 12 elements of order 6 with (4, 4, 3, 2) modes.
pub fn cases(base: &Problem) -> Vec<ConvergenceCase> {
    let d = &base.discretisation;
    let modes = |flap, lag, torsion, axial| ModeCounts {
        flap,
        lag,
        torsion,
        axial,
    };
    let case = |varied: &str, time_elements, time_order, modes: ModeCounts| ConvergenceCase {
        varied: varied.to_string(),
        time_elements,
        time_order,
        modes,
    };
    let mut cases = Vec::new();
    for elements in [3, 4, 6, 8, 12] {
        cases.push(case(
            "time elements",
            elements,
            d.time_order,
            d.modes.clone(),
        ));
    }
    for order in [2, 3, 5, 6] {
        cases.push(case(
            "Lagrange order",
            d.time_elements,
            order,
            d.modes.clone(),
        ));
    }
    for m in [
        modes(1, 1, 1, 0),
        modes(2, 2, 1, 0),
        modes(2, 2, 2, 0),
        modes(2, 2, 2, 1),
        modes(3, 3, 2, 2),
        modes(4, 4, 3, 2),
    ] {
        cases.push(case("modes", d.time_elements, d.time_order, m));
    }
    cases.push(case("reference", 12, 6, modes(4, 4, 3, 2)));
    cases
}

/// The work and memory of the study: the baseline's analysis, then every case's.
pub fn estimate(base: &Problem, cases: &[ConvergenceCase]) -> limits::Estimate {
    cases
        .iter()
        .map(|c| limits::analysis(&c.problem(base)))
        .fold(limits::analysis(base), limits::Estimate::then)
}

/// One row of the study: a discretisation and its N_b/rev hub loads.
#[derive(Debug, Clone, Serialize)]
pub struct ConvergenceRow {
    /// The discretisation.
    #[serde(flatten)]
    pub case: ConvergenceCase,
    /// The fixed-frame N_b/rev hub loads fx, fy, fz, mx, my, mz (forces /m0Ω²R², moments
    /// /m0Ω²R³); `None` if the trim did not converge (a discretisation too coarse to
    /// converge is a finding of the study, not an error).
    pub hub_loads_4p: Option<[f64; 6]>,
    /// The largest relative change of the six loads from the reference's, `|v/v_ref − 1|`.
    pub largest_change_from_reference: Option<f64>,
    /// Wall time of the case's analysis, seconds (`None` for the baseline, which is not
    /// timed).
    pub analysis_seconds: Option<f64>,
}

/// The study: the problem's own discretisation, then every case of [`cases`] in order,
/// the reference last.
#[derive(Debug, Clone, Serialize)]
pub struct ConvergenceStudy {
    /// The problem file.
    pub file: String,
    /// Blades N_b: the loads are the N_b/rev harmonics.
    pub blades: usize,
    /// The problem's own discretisation.
    pub baseline: ConvergenceRow,
    /// Every case, the reference last.
    pub cases: Vec<ConvergenceRow>,
}

/// What stops the study.
#[derive(Debug, thiserror::Error)]
pub enum ConvergenceError {
    /// A case's discretisation is not a valid problem.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// The problem's own discretisation or the reference did not converge: there is
    /// nothing to compare with.
    #[error("{file}: {source}")]
    Response {
        /// The problem file.
        file: String,
        /// Why.
        source: ResponseError,
    },
}

/// Runs the study on `base` (read from `file`). `progress(done, next)` is called before
/// each analysis with the number of analyses done (the baseline first, then the cases)
/// and the name of the one starting, and once more at the end with an empty name.
pub fn run(
    base: &Problem,
    file: &str,
    progress: &mut dyn FnMut(usize, &str),
) -> Result<ConvergenceStudy, ConvergenceError> {
    let d = &base.discretisation;
    let own = ConvergenceCase {
        varied: "baseline (paper)".to_string(),
        time_elements: d.time_elements,
        time_order: d.time_order,
        modes: d.modes.clone(),
    };
    let loads = |case: &ConvergenceCase| -> Result<Option<[f64; 6]>, ConvergenceError> {
        let p = case.problem(base);
        p.validate(file)?;
        Ok(Analysis::run(&p, &NewtonSettings::default())
            .ok()
            .map(|a| a.report().hub_loads_4p.to_array()))
    };
    let not_converged = || ConvergenceError::Response {
        file: file.to_string(),
        source: ResponseError::NotConverged {
            history: Vec::new(),
            resonance: None,
        },
    };
    progress(0, "baseline");
    let baseline = loads(&own)?.ok_or_else(not_converged)?;
    let mut timed = Vec::new();
    for (k, case) in cases(base).into_iter().enumerate() {
        progress(k + 1, &case.label());
        let started = std::time::Instant::now();
        let v = loads(&case)?;
        timed.push((case, v, started.elapsed().as_secs_f64()));
    }
    progress(timed.len() + 1, "");
    let reference = timed
        .last()
        .expect("the reference case is in the list")
        .1
        .ok_or_else(not_converged)?;
    let change = |v: &[f64; 6]| {
        (0..6)
            .map(|i| (v[i] / reference[i] - 1.0).abs())
            .fold(0.0, f64::max)
    };
    let row = |case, loads: Option<[f64; 6]>, seconds| ConvergenceRow {
        case,
        largest_change_from_reference: loads.as_ref().map(change),
        hub_loads_4p: loads,
        analysis_seconds: seconds,
    };
    Ok(ConvergenceStudy {
        file: file.to_string(),
        blades: base.rotor.blades,
        baseline: row(own, Some(baseline), None),
        cases: timed
            .into_iter()
            .map(|(case, loads, seconds)| row(case, loads, Some(seconds)))
            .collect(),
    })
}
