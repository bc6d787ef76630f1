//! The optimum against the mass cap (`rotoropt optimize FILE --mass-caps 1.0,1.05,…`):
//! one run per cap, `optimization.max_mass_ratio` replaced by it, in `DIR/mass-cap-X`,
//! in the order given, each started from the optimum of the last cap before it that
//! converged (the first from the file's design). A run so started that does not
//! converge is run again from the file's design, in `DIR/mass-cap-X-from-file`: an
//! optimum can sit where a mode's name is about to change, and a run started there can
//! find every step that adds mass refused, where the file's design is well inside the
//! identities. The baseline stays the file's design throughout: the objective is
//! normalised by its loads and the cap is a ratio to its mass, whatever design a run
//! starts from.

use serde::{Deserialize, Serialize};

use crate::plots::{self, LineChart, MarkerShape, Markers, Series};
use crate::problem::Problem;
use crate::sqp::SqpStatus;

use super::super::{autorotational_inertia, blade_mass};
use super::table::Table;
use super::{
    Ended, StudyError, StudyOptions, StudyProgress, check_optimisable, design_of, prepare, run_one,
};

const TRADE_OFF: &str = "trade_off.json";
const TRADE_OFF_CSV: &str = "trade_off.csv";
const TRADE_OFF_PLOT: &str = "trade_off.svg";

/// The subdirectory of a cap: `mass-cap-1.05` (Rust's shortest form of the number).
pub(crate) fn cap_dir(cap: f64) -> String {
    format!("mass-cap-{cap}")
}

/// The subdirectory of a cap's second run, from the file's design.
fn retry_dir(cap: f64) -> String {
    format!("{}-from-file", cap_dir(cap))
}

/// One cap's run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TradeOffPoint {
    /// The cap: blade mass at most this times the file's design's.
    pub mass_cap: f64,
    /// Its subdirectory.
    pub dir: String,
    /// Where its SQP started: `the file's design`, or the subdirectory of the cap whose
    /// optimum it started from.
    pub started_from: String,
    /// How its SQP stopped (none where the run failed).
    pub status: Option<SqpStatus>,
    /// The objective at its last iterate (1 at the file's design).
    pub objective: Option<f64>,
    /// Blade mass there over the file's design's.
    pub mass_ratio: Option<f64>,
    /// Autorotational inertia there over the file's design's.
    pub inertia_ratio: Option<f64>,
    /// The constraints with a positive multiplier there.
    pub active_constraints: Vec<String>,
    /// SQP iterations.
    pub iterations: Option<usize>,
    /// Trimmed analyses.
    pub analyses: Option<usize>,
    /// Why the run failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Where the run started from the previous optimum did not converge and this point is
    /// the run from the file's design instead: how that first run ended, and where.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_attempt: Option<String>,
}

/// `trade_off.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TradeOff {
    /// The problem file.
    pub problem: String,
    /// One point per cap, in the order run.
    pub points: Vec<TradeOffPoint>,
}

impl TradeOff {
    /// The table of `trade_off.csv`, one row per cap.
    fn table(&self) -> Table {
        Table {
            header: [
                "mass_cap",
                "status",
                "objective",
                "mass_ratio",
                "inertia_ratio",
                "active_constraints",
                "iterations",
                "analyses",
                "started_from",
                "error",
                "first_attempt",
            ]
            .map(String::from)
            .to_vec(),
            rows: self
                .points
                .iter()
                .map(|p| {
                    vec![
                        p.mass_cap.into(),
                        p.status
                            .map_or_else(|| "failed".to_string(), |s| format!("{s:?}"))
                            .into(),
                        p.objective.into(),
                        p.mass_ratio.into(),
                        p.inertia_ratio.into(),
                        p.active_constraints.join("; ").into(),
                        p.iterations.into(),
                        p.analyses.into(),
                        p.started_from.as_str().into(),
                        p.error.clone().into(),
                        p.first_attempt.clone().into(),
                    ]
                })
                .collect(),
        }
    }

    /// The table rounded, as Markdown, for the terminal.
    pub fn markdown(&self) -> String {
        self.table().markdown()
    }

    /// Whether every cap's run converged.
    pub fn all_converged(&self) -> bool {
        self.points
            .iter()
            .all(|p| p.status.is_some_and(|s| s.is_converged()))
    }
}

/// Checks the caps: at least one, each positive and finite, no two the same.
pub fn check_caps(caps: &[f64]) -> Result<(), StudyError> {
    if caps.is_empty() {
        return Err(StudyError::Input(
            "--mass-caps: give at least one cap, e.g. --mass-caps 1.0,1.05,1.1".to_string(),
        ));
    }
    for (k, &cap) in caps.iter().enumerate() {
        if !cap.is_finite() || cap <= 0.0 {
            return Err(StudyError::Input(format!(
                "--mass-caps: cap {} is {cap}: each cap is a ratio to the file's design's mass, a positive finite number",
                k + 1
            )));
        }
        if caps[..k].iter().any(|&c| cap_dir(c) == cap_dir(cap)) {
            return Err(StudyError::Input(format!(
                "--mass-caps: {cap} is given twice; give each cap once"
            )));
        }
    }
    Ok(())
}

/// `problem` with its mass cap replaced by `cap`, validated (the cap must be within
/// what `optimization.max_mass_ratio` allows).
pub(crate) fn capped(problem: &Problem, file: &str, cap: f64) -> Result<Problem, StudyError> {
    let mut p = problem.clone();
    if let Some(o) = p.optimization.as_mut() {
        o.max_mass_ratio = Some(cap);
    }
    p.validate(file)
        .map_err(|e| StudyError::Input(format!("--mass-caps {cap}: {e}")))?;
    Ok(p)
}

/// Runs one optimisation of `problem` (read from `file`) per cap in `caps`, in order,
/// each from the previous converged optimum, in `options.out/mass-cap-X`, and writes the
/// trade-off there: `trade_off.json`/`.csv` and `trade_off.svg` (the objective against
/// the cap).
pub fn run_mass_caps(
    problem: &Problem,
    file: &str,
    options: &StudyOptions,
    caps: &[f64],
    progress: &dyn StudyProgress,
) -> Result<TradeOff, StudyError> {
    check_optimisable(problem, file)?;
    check_caps(caps)?;
    let problems = caps
        .iter()
        .map(|&cap| capped(problem, file, cap))
        .collect::<Result<Vec<_>, _>>()?;
    let names: Vec<String> = caps.iter().map(|&c| cap_dir(c)).collect();
    let retries: Vec<String> = caps.iter().map(|&c| retry_dir(c)).collect();
    let files = [TRADE_OFF, TRADE_OFF_CSV, TRADE_OFF_PLOT].map(String::from);
    let all: Vec<String> = names.iter().chain(&retries).cloned().collect();
    let out = prepare(options, &files, &all)?;
    let (mass, inertia) = (blade_mass(problem), autorotational_inertia(problem));
    let point = |cap: f64, dir: &str, started_from: String, ended: &Ended| match ended {
        Ended::Finished { summary, x } => {
            let design = design_of(problem, x);
            TradeOffPoint {
                mass_cap: cap,
                dir: dir.to_string(),
                started_from,
                status: Some(summary.status),
                objective: Some(summary.objective),
                mass_ratio: Some(blade_mass(&design) / mass),
                inertia_ratio: Some(autorotational_inertia(&design) / inertia),
                active_constraints: summary.active_constraints.clone(),
                iterations: Some(summary.iterations),
                analyses: Some(summary.analyses),
                error: None,
                first_attempt: None,
            }
        }
        Ended::Failed(message) => TradeOffPoint {
            mass_cap: cap,
            dir: dir.to_string(),
            started_from,
            status: None,
            objective: None,
            mass_ratio: None,
            inertia_ratio: None,
            active_constraints: Vec::new(),
            iterations: None,
            analyses: None,
            error: Some(message.clone()),
            first_attempt: None,
        },
    };
    let file_design = || "the file's design".to_string();
    let mut points = Vec::new();
    let mut warm: Option<(String, Vec<f64>)> = None;
    for (k, (&cap, p)) in caps.iter().zip(&problems).enumerate() {
        let x0 = warm.as_ref().map(|(_, x)| x.as_slice());
        let mut ended = run_one(p, file, options, &names[k], x0, progress)?;
        let started_from = warm
            .as_ref()
            .map_or_else(file_design, |(from, _)| from.clone());
        let mut this = point(cap, &names[k], started_from, &ended);
        if warm.is_some() && !ended.converged() {
            let how = match (&this.status, &this.error) {
                (Some(status), _) => format!(
                    "{status:?} after {} iterations at objective {}",
                    this.iterations.unwrap_or(0),
                    this.objective
                        .map_or("?".to_string(), |o| format!("{o:.6}"))
                ),
                (None, error) => format!("failed: {}", error.as_deref().unwrap_or("")),
            };
            let first = format!(
                "from the optimum of {}, in {}: {how}",
                this.started_from, this.dir
            );
            ended = run_one(p, file, options, &retries[k], None, progress)?;
            this = point(cap, &retries[k], file_design(), &ended);
            this.first_attempt = Some(first);
        }
        points.push(this);
        if let Ended::Finished { x, .. } = &ended
            && ended.converged()
        {
            warm = Some((points[k].dir.clone(), x.clone()));
        }
    }
    let trade_off = TradeOff {
        problem: file.to_string(),
        points,
    };
    out.write(
        TRADE_OFF,
        &serde_json::to_string_pretty(&trade_off).expect("trade-offs serialise"),
    )?;
    out.write(TRADE_OFF_CSV, &trade_off.table().csv())?;
    draw(&trade_off, &out.path().join(TRADE_OFF_PLOT))?;
    Ok(trade_off)
}

/// The objective against the cap: the converged optima joined in order of the cap, the
/// runs that stopped without converging as rings at their last objective.
fn draw(trade_off: &TradeOff, path: &std::path::Path) -> Result<(), StudyError> {
    let mut converged: Vec<(f64, f64)> = Vec::new();
    let mut other: Vec<(f64, f64)> = Vec::new();
    for p in &trade_off.points {
        if let Some(objective) = p.objective {
            if p.status.is_some_and(|s| s.is_converged()) {
                converged.push((p.mass_cap, objective));
            } else {
                other.push((p.mass_cap, objective));
            }
        }
    }
    converged.sort_by(|a, b| a.0.total_cmp(&b.0));
    let x_range = plots::padded_range(trade_off.points.iter().map(|p| p.mass_cap));
    let y_range = plots::padded_range(converged.iter().chain(&other).map(|p| p.1).chain([0.0]));
    plots::line_chart_with_markers(
        path,
        &LineChart {
            title: "Optimum objective against the mass cap (1 at the baseline)",
            x_label: "mass cap (blade mass over the baseline's)",
            y_label: "objective",
            x_range,
            y_range,
            series: vec![Series {
                label: "converged optimum".to_string(),
                points: converged.clone(),
                reference: false,
            }],
        },
        &[
            Markers {
                label: None,
                points: converged,
                shape: MarkerShape::Dot,
                colour: Some(0),
            },
            Markers {
                label: (!other.is_empty()).then(|| "not converged (last iterate)".to_string()),
                points: other,
                shape: MarkerShape::Ring,
                colour: None,
            },
        ],
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn caps_must_be_positive_finite_and_distinct() {
        assert!(check_caps(&[1.0, 1.05, 1.1]).is_ok());
        for (caps, says) in [
            (vec![], "at least one cap"),
            (vec![1.0, 0.0], "cap 2 is 0"),
            (vec![-1.0], "cap 1 is -1"),
            (vec![f64::INFINITY], "cap 1 is inf"),
            (vec![f64::NAN], "cap 1 is NaN"),
            (vec![1.1, 1.10], "1.1 is given twice"),
        ] {
            let error = check_caps(&caps).unwrap_err().to_string();
            assert!(error.contains(says), "{caps:?}: {error}");
        }
        assert_eq!(cap_dir(1.0), "mass-cap-1");
        assert_eq!(cap_dir(1.05), "mass-cap-1.05");
    }

    #[test]
    fn a_cap_replaces_the_mass_ratio_even_where_there_was_none() {
        let mut problem = Problem::from_json(
            include_str!("../../../problems/lim-chopra-optimization.json"),
            "p.json",
        )
        .unwrap();
        problem.optimization.as_mut().unwrap().max_mass_ratio = None;
        let p = capped(&problem, "p.json", 1.15).unwrap();
        assert_eq!(p.optimization.unwrap().max_mass_ratio, Some(1.15));
        let error = capped(&problem, "p.json", 5000.0).unwrap_err().to_string();
        assert!(
            error.contains("--mass-caps 5000") && error.contains("max_mass_ratio"),
            "{error}"
        );
    }
}
