//! Several starts, and their optima compared (`rotoropt optimize FILE --starts N`).
//!
//! Start 0 is the file's design; starts 1 to N − 1 are a maximin Latin hypercube in the
//! variables scaled to their ranges ([`super::space_filling`], seed
//! `super::space_filling::SEED`). Each start is a whole run in `DIR/start-K`, all with
//! the file's design as their baseline. The converged optima are grouped into distinct
//! designs (every scaled variable within [`SAME_DESIGN`] of the group's best), and the
//! distinct optima are ordered by objective, then by start; runs that ended without
//! converging are reported beside them, each on its own, and runs that failed with their
//! error: none is dropped.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::analysis::{Analysis, COMPONENTS};
use crate::plots::{self, LineChart, Series};
use crate::problem::{Problem, Property};
use crate::response::NewtonSettings;
use crate::shard::{SHARD_FILE, Shard, ShardFile, StudyKind};
use crate::sqp::SqpStatus;
use crate::structure::DofKind;

use super::super::report::spanwise;
use super::super::{GradientMethod, autorotational_inertia, blade_mass};
use super::space_filling::{self, CANDIDATES, SEED};
use super::table::{Cell, Table};
use super::{
    Ended, StudyError, StudyOptions, StudyProgress, check_optimisable, design_of, prepare, run_one,
    scaled,
};

/// Two optima are the same design when every variable, scaled to its range, is within
/// this of the other's: 2% of each range (the shipped problem's ranges are ±30% of the
/// baseline stiffnesses and 0.05 m0 of non-structural mass, so 0.6% of a stiffness or
/// 0.001 m0).
pub const SAME_DESIGN: f64 = 0.02;

const COMPARISON: &str = "comparison.json";
const COMPARISON_CSV: &str = "comparison.csv";
const COMPARISON_MD: &str = "comparison.md";
const STARTS: &str = "starts.json";
const STARTS_CSV: &str = "starts.csv";

/// The plot of one kind of design variable along the span, one line per optimum.
fn optima_plot(kind: Property) -> String {
    format!("optima_{}.svg", kind.name())
}

/// The study's own files (the runs' are in their subdirectories).
fn study_files(problem: &Problem) -> Vec<String> {
    let mut files: Vec<String> = [
        COMPARISON,
        COMPARISON_CSV,
        COMPARISON_MD,
        STARTS,
        STARTS_CSV,
    ]
    .map(String::from)
    .to_vec();
    for kind in Property::DESIGN_VARIABLES {
        if problem.design_variables.iter().any(|v| v.kind == kind) {
            files.push(optima_plot(kind));
        }
    }
    files
}

/// The subdirectory of start `k`.
pub(crate) fn start_dir(k: usize) -> String {
    format!("start-{k}")
}

/// The start points of `starts` runs: the file's design (`None`), then `starts − 1`
/// points of a maximin Latin hypercube in the scaled variables, as design values.
pub(crate) fn start_points(problem: &Problem, starts: usize) -> Vec<Option<Vec<f64>>> {
    let variables = problem.design_variables();
    let file_x = super::values_of(problem, problem);
    let fixed = scaled(problem, &file_x);
    let cube = space_filling::maximin_latin_hypercube(starts.saturating_sub(1), &fixed, SEED);
    std::iter::once(None)
        .chain(cube.into_iter().map(|u| {
            Some(
                variables
                    .iter()
                    .zip(u)
                    .map(|(v, u)| v.lower + u * (v.upper - v.lower))
                    .collect(),
            )
        }))
        .take(starts)
        .collect()
}

/// One run's end point, as the grouping sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct EndPoint {
    /// The start's number.
    pub start: usize,
    /// The objective there.
    pub objective: f64,
    /// The design, scaled to the ranges.
    pub scaled: Vec<f64>,
}

/// The largest difference of two scaled designs in any variable.
pub(crate) fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
}

/// `points` grouped into distinct designs, as indices into `points`: taken in order of
/// objective, then start, each joins the first group whose best (first) point is
/// within `tolerance` of it in every scaled variable, or begins a new group. The groups
/// are so in order of their best objective, then start, and each group's points too.
pub fn group(points: &[EndPoint], tolerance: f64) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| {
        points[a]
            .objective
            .total_cmp(&points[b].objective)
            .then(points[a].start.cmp(&points[b].start))
    });
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for i in order {
        match groups
            .iter_mut()
            .find(|g| distance(&points[g[0]].scaled, &points[i].scaled) <= tolerance)
        {
            Some(g) => g.push(i),
            None => groups.push(vec![i]),
        }
    }
    groups
}

/// One start's record in `starts.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct StartPoint {
    /// Its number.
    pub start: usize,
    /// Its subdirectory.
    pub dir: String,
    /// Where it starts: the design variables' values.
    pub x: Vec<f64>,
}

/// `starts.json`: how the starts were chosen, and where they are.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Starts {
    /// The rule, in words.
    pub method: String,
    /// The generator's seed.
    pub seed: u64,
    /// Latin hypercubes drawn, of which the maximin one is kept.
    pub candidates: usize,
    /// Every start.
    pub starts: Vec<StartPoint>,
}

/// The 4P loads of one flight condition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConditionLoads {
    /// μ.
    pub advance_ratio: f64,
    /// C_W/σ.
    pub weight_coefficient_over_solidity: f64,
    /// The six N_b/rev hub-load amplitudes (`fx`, …, `mz`), fixed frame.
    pub hub_loads: BTreeMap<String, f64>,
}

/// One design of the comparison: the baseline, a distinct optimum, or where a run that
/// did not converge ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DesignColumn {
    /// `baseline`, `optimum 1`, …, or `start 5 (MaxIterations)`.
    pub label: String,
    /// The starts that ended at this design, best first (none for the baseline).
    pub starts: Vec<usize>,
    /// Their objectives, in the same order.
    pub objectives: Vec<f64>,
    /// How the best of them stopped (none for the baseline).
    pub status: Option<SqpStatus>,
    /// The objective (1 at the baseline, by its normalisation).
    pub objective: f64,
    /// The largest difference in a scaled variable from optimum 1 (none without one).
    pub distance_from_best: Option<f64>,
    /// The largest difference in a scaled variable of a start's design in the group from
    /// the group's best.
    pub spread: f64,
    /// The 4P hub loads in each flight condition of the objective.
    pub hub_loads: Vec<ConditionLoads>,
    /// Blade mass over the baseline's.
    pub mass_ratio: f64,
    /// Autorotational inertia over the baseline's.
    pub inertia_ratio: f64,
    /// Rotating frequencies of the kept modes, /rev, in the problem's own flight.
    pub frequencies_per_rev: BTreeMap<String, f64>,
    /// Damping ratio of each mode in hover (μ = 0), but the axial ones.
    pub hover_damping: BTreeMap<String, f64>,
    /// The constraints with a positive multiplier.
    pub active_constraints: Vec<String>,
    /// The variables at a bound.
    pub active_bounds: Vec<String>,
    /// SQP iterations of the best start.
    pub iterations: Option<usize>,
    /// Trimmed analyses of the best start.
    pub analyses: Option<usize>,
    /// The design variables' values (by name).
    pub design: BTreeMap<String, f64>,
}

/// One start's run, as it ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StartRun {
    /// Its number.
    pub start: usize,
    /// Its subdirectory.
    pub dir: String,
    /// How its SQP stopped (none where the run failed).
    pub status: Option<SqpStatus>,
    /// Its final objective.
    pub objective: Option<f64>,
    /// SQP iterations.
    pub iterations: Option<usize>,
    /// Trimmed analyses.
    pub analyses: Option<usize>,
    /// Which distinct optimum it reached (1 is the best), if it converged.
    pub optimum: Option<usize>,
    /// Why the run failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// `comparison.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// The problem file.
    pub problem: String,
    /// The rule grouping optima into designs, in words.
    pub same_design: String,
    /// The tolerance of that rule.
    pub same_design_tolerance: f64,
    /// Every start's run.
    pub runs: Vec<StartRun>,
    /// The file's design.
    pub baseline: DesignColumn,
    /// The distinct optima, best first.
    pub optima: Vec<DesignColumn>,
    /// Where each run that stopped without converging ended, best first.
    pub not_converged: Vec<DesignColumn>,
}

impl Comparison {
    /// The runs that converged.
    pub fn converged(&self) -> usize {
        self.runs
            .iter()
            .filter(|r| r.status.is_some_and(|s| s.is_converged()))
            .count()
    }

    /// Every column: the baseline, the optima, the other end points.
    fn columns(&self) -> impl Iterator<Item = &DesignColumn> {
        std::iter::once(&self.baseline)
            .chain(&self.optima)
            .chain(&self.not_converged)
    }

    /// The whole table: one row per quantity, one column per design.
    fn table(&self) -> Table {
        let columns: Vec<&DesignColumn> = self.columns().collect();
        let mut header = vec!["quantity".to_string()];
        header.extend(columns.iter().map(|c| c.label.clone()));
        let mut rows = Vec::new();
        let mut row = |name: String, cell: &dyn Fn(&DesignColumn) -> Cell| {
            let mut cells = vec![Cell::Text(name)];
            cells.extend(columns.iter().map(|c| cell(c)));
            rows.push(cells);
        };
        let list = |v: &[usize]| v.iter().map(usize::to_string).collect::<Vec<_>>().join(" ");
        row("starts".into(), &|c| list(&c.starts).into());
        row("status".into(), &|c| {
            c.status.map(|s| format!("{s:?}")).into()
        });
        row("objective".into(), &|c| c.objective.into());
        row("largest Δu from optimum 1".into(), &|c| {
            c.distance_from_best.into()
        });
        row("largest Δu within the group".into(), &|c| c.spread.into());
        let several = self.baseline.hub_loads.len() > 1;
        for (i, condition) in self.baseline.hub_loads.iter().enumerate() {
            for name in COMPONENTS {
                let label = if several {
                    format!("{name} 4P (μ {})", condition.advance_ratio)
                } else {
                    format!("{name} 4P")
                };
                row(label, &|c| {
                    c.hub_loads
                        .get(i)
                        .and_then(|l| l.hub_loads.get(name).copied())
                        .into()
                });
            }
        }
        row("mass / baseline".into(), &|c| c.mass_ratio.into());
        row("inertia / baseline".into(), &|c| c.inertia_ratio.into());
        let keys = |of: &dyn Fn(&DesignColumn) -> &BTreeMap<String, f64>| {
            let mut k: Vec<String> = columns.iter().flat_map(|c| of(c).keys().cloned()).collect();
            k.sort();
            k.dedup();
            k
        };
        for mode in keys(&|c| &c.frequencies_per_rev) {
            row(format!("{mode} frequency (/rev)"), &|c| {
                c.frequencies_per_rev.get(&mode).copied().into()
            });
        }
        for mode in keys(&|c| &c.hover_damping) {
            row(format!("{mode} damping (hover)"), &|c| {
                c.hover_damping.get(&mode).copied().into()
            });
        }
        row("active constraints".into(), &|c| {
            c.active_constraints.join("; ").into()
        });
        row("variables at a bound".into(), &|c| {
            c.active_bounds.len().into()
        });
        row("iterations".into(), &|c| c.iterations.into());
        row("trimmed analyses".into(), &|c| c.analyses.into());
        Table { header, rows }
    }

    /// The runs, one row each.
    fn runs_table(&self) -> Table {
        Table {
            header: [
                "start",
                "dir",
                "status",
                "objective",
                "optimum",
                "iterations",
                "analyses",
                "error",
            ]
            .map(String::from)
            .to_vec(),
            rows: self
                .runs
                .iter()
                .map(|r| {
                    vec![
                        r.start.into(),
                        r.dir.as_str().into(),
                        r.status
                            .map_or_else(|| "failed".to_string(), |s| format!("{s:?}"))
                            .into(),
                        r.objective.into(),
                        r.optimum.into(),
                        r.iterations.into(),
                        r.analyses.into(),
                        r.error.clone().into(),
                    ]
                })
                .collect(),
        }
    }

    /// A short table for the terminal: each design's starts, status, objective, distance
    /// from optimum 1, mass ratio and active constraints.
    pub fn short_table(&self) -> String {
        let keep = [
            "starts",
            "status",
            "objective",
            "largest Δu from optimum 1",
            "mass / baseline",
            "active constraints",
        ];
        let mut table = self.table();
        table
            .rows
            .retain(|r| matches!(&r[0], Cell::Text(t) if keep.contains(&t.as_str())));
        table.markdown()
    }
}

/// Mass, inertia, frequencies and hover damping of a design.
struct Measures {
    mass_ratio: f64,
    inertia_ratio: f64,
    frequencies_per_rev: BTreeMap<String, f64>,
    hover_damping: BTreeMap<String, f64>,
}

/// The [`Measures`] of `design` against `baseline`: the frequencies from a trimmed
/// analysis in the design's own flight (default Newton settings, as `analyze`), the
/// damping from its trim in hover and the constant-coefficient eigenproblem there (the
/// hover damping constraints' analysis).
fn measure(design: &Problem, baseline: &Problem, label: &str) -> Result<Measures, StudyError> {
    let fail = |source| StudyError::Analysis {
        what: label.to_string(),
        source,
    };
    let newton = NewtonSettings::default();
    let report = Analysis::run(design, &newton).map_err(fail)?.report();
    let mut hover = design.clone();
    hover.flight.advance_ratio = 0.0;
    let hover = Analysis::run(&hover, &newton).map_err(fail)?;
    let mut hover_damping = BTreeMap::new();
    for m in crate::stability::stability(&hover, 1, crate::stability::InHover::Eigenanalysis).modes
    {
        if m.kind != DofKind::Axial {
            hover_damping
                .entry(crate::modes::mode_name(m.kind, m.index))
                .or_insert(m.damping_ratio);
        }
    }
    Ok(Measures {
        mass_ratio: blade_mass(design) / blade_mass(baseline),
        inertia_ratio: autorotational_inertia(design) / autorotational_inertia(baseline),
        frequencies_per_rev: report
            .modes
            .iter()
            .map(|m| (m.name(), m.frequency_per_rev))
            .collect(),
        hover_damping,
    })
}

/// What a column is made from: its label, its design and the runs that ended there
/// (best first; none for the baseline).
struct ColumnSource<'a> {
    label: String,
    x: Vec<f64>,
    members: Vec<(usize, &'a Ended)>,
}

/// The 4P loads of each condition of a run's summary: the optimum's or the baseline's,
/// as `side` picks.
fn condition_loads(
    summary: &super::Summary,
    side: impl Fn(&super::super::LoadChange) -> f64,
) -> Vec<ConditionLoads> {
    summary
        .conditions
        .iter()
        .map(|c| ConditionLoads {
            advance_ratio: c.advance_ratio,
            weight_coefficient_over_solidity: c.weight_coefficient_over_solidity,
            hub_loads: c
                .hub_loads
                .iter()
                .map(|l| (l.component.clone(), side(l)))
                .collect(),
        })
        .collect()
}

fn column(
    problem: &Problem,
    source: &ColumnSource,
    best: Option<&[f64]>,
) -> Result<DesignColumn, StudyError> {
    let design = design_of(problem, &source.x);
    let m = measure(&design, problem, &source.label)?;
    let u = scaled(problem, &source.x);
    let summaries: Vec<(usize, &super::Summary, &Vec<f64>)> = source
        .members
        .iter()
        .filter_map(|(k, e)| match e {
            Ended::Finished { summary, x } => Some((*k, summary.as_ref(), x)),
            Ended::Failed(_) => None,
        })
        .collect();
    let lead = summaries.first().map(|s| s.1);
    let hub_loads = lead.map_or_else(Vec::new, |s| condition_loads(s, |l| l.optimum));
    Ok(DesignColumn {
        label: source.label.clone(),
        starts: summaries.iter().map(|s| s.0).collect(),
        objectives: summaries.iter().map(|s| s.1.objective).collect(),
        status: lead.map(|s| s.status),
        objective: lead.map_or(1.0, |s| s.objective),
        distance_from_best: best.map(|b| distance(b, &u)),
        spread: summaries
            .iter()
            .map(|s| distance(&scaled(problem, s.2), &u))
            .fold(0.0, f64::max),
        hub_loads,
        mass_ratio: m.mass_ratio,
        inertia_ratio: m.inertia_ratio,
        frequencies_per_rev: m.frequencies_per_rev,
        hover_damping: m.hover_damping,
        active_constraints: lead.map_or_else(Vec::new, |s| s.active_constraints.clone()),
        active_bounds: lead.map_or_else(Vec::new, |s| {
            s.active_bounds.iter().map(|b| b.variable.clone()).collect()
        }),
        iterations: lead.map(|s| s.iterations),
        analyses: lead.map(|s| s.analyses),
        design: problem
            .design_variables()
            .iter()
            .zip(&source.x)
            .map(|(v, &x)| (v.name(), x))
            .collect(),
    })
}

/// The comparison of the runs' ends: the optima grouped and ordered, the runs that did
/// not converge beside them, the failures listed; the designs measured on `pool`.
fn compare(
    problem: &Problem,
    file: &str,
    ends: &[Ended],
    pool: &rayon::ThreadPool,
) -> Result<Comparison, StudyError> {
    let converged: Vec<usize> = (0..ends.len()).filter(|&k| ends[k].converged()).collect();
    let end_point = |k: usize| match &ends[k] {
        Ended::Finished { summary, x } => Some(EndPoint {
            start: k,
            objective: summary.objective,
            scaled: scaled(problem, x),
        }),
        Ended::Failed(_) => None,
    };
    let points: Vec<EndPoint> = converged.iter().filter_map(|&k| end_point(k)).collect();
    let groups = group(&points, SAME_DESIGN);
    let x_of = |k: usize| match &ends[k] {
        Ended::Finished { x, .. } => x.clone(),
        Ended::Failed(_) => unreachable!("only finished runs have designs"),
    };
    let mut optimum_of = vec![None; ends.len()];
    let mut sources = vec![ColumnSource {
        label: "baseline".to_string(),
        x: super::values_of(problem, problem),
        members: Vec::new(),
    }];
    for (rank, g) in groups.iter().enumerate() {
        for &i in g {
            optimum_of[points[i].start] = Some(rank + 1);
        }
        sources.push(ColumnSource {
            label: format!("optimum {}", rank + 1),
            x: x_of(points[g[0]].start),
            members: g
                .iter()
                .map(|&i| (points[i].start, &ends[points[i].start]))
                .collect(),
        });
    }
    let mut others: Vec<EndPoint> = (0..ends.len())
        .filter(|&k| !ends[k].converged())
        .filter_map(end_point)
        .collect();
    others.sort_by(|a, b| {
        a.objective
            .total_cmp(&b.objective)
            .then(a.start.cmp(&b.start))
    });
    for p in &others {
        let Ended::Finished { summary, .. } = &ends[p.start] else {
            unreachable!("end points are of finished runs")
        };
        sources.push(ColumnSource {
            label: format!("start {} ({:?})", p.start, summary.status),
            x: x_of(p.start),
            members: vec![(p.start, &ends[p.start])],
        });
    }
    let best = groups.first().map(|g| points[g[0]].scaled.clone());
    let mut columns = pool
        .install(|| {
            sources
                .par_iter()
                .map(|s| column(problem, s, best.as_deref()))
                .collect::<Result<Vec<_>, _>>()
        })?
        .into_iter();
    let mut baseline = columns.next().expect("the baseline is the first column");
    // The baseline's loads are in every run's summary (each normalises at the file's
    // design).
    if let Some(Ended::Finished { summary, .. }) =
        ends.iter().find(|e| matches!(e, Ended::Finished { .. }))
    {
        baseline.hub_loads = condition_loads(summary, |l| l.baseline);
    }
    let optima: Vec<DesignColumn> = columns.by_ref().take(groups.len()).collect();
    let not_converged: Vec<DesignColumn> = columns.collect();
    let runs = ends
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let (summary, error) = match e {
                Ended::Finished { summary, .. } => (Some(summary.as_ref()), None),
                Ended::Failed(message) => (None, Some(message.clone())),
            };
            StartRun {
                start: k,
                dir: start_dir(k),
                status: summary.map(|s| s.status),
                objective: summary.map(|s| s.objective),
                iterations: summary.map(|s| s.iterations),
                analyses: summary.map(|s| s.analyses),
                optimum: optimum_of[k],
                error,
            }
        })
        .collect();
    Ok(Comparison {
        problem: file.to_string(),
        same_design: format!(
            "converged optima are one design when every design variable, scaled to its range, is within {SAME_DESIGN} of the best of them (taken in order of objective, then start)"
        ),
        same_design_tolerance: SAME_DESIGN,
        runs,
        baseline,
        optima,
        not_converged,
    })
}

/// Writes `starts.json`, or on resume checks that the one there is of these starts.
fn record_starts(
    out: &super::OutDir,
    problem: &Problem,
    points: &[Option<Vec<f64>>],
    resume: bool,
) -> Result<(), StudyError> {
    let file_x = super::values_of(problem, problem);
    let starts = Starts {
        method: format!(
            "start 0 is the file's design; starts 1 to {} are a Latin hypercube in the design variables scaled to their ranges (each range cut into {} equal strata, one start in each, placed uniformly within it), the one of {CANDIDATES} drawn from SplitMix64 seeded with {SEED} whose closest pair of starts, the file's design among them, is farthest apart",
            points.len().saturating_sub(1),
            points.len().saturating_sub(1)
        ),
        seed: SEED,
        candidates: CANDIDATES,
        starts: points
            .iter()
            .enumerate()
            .map(|(k, x)| StartPoint {
                start: k,
                dir: start_dir(k),
                x: x.clone().unwrap_or_else(|| file_x.clone()),
            })
            .collect(),
    };
    let path = out.path().join(STARTS);
    if resume && path.is_file() {
        let earlier: Option<Starts> = std::fs::read_to_string(&path)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        if earlier.as_ref() != Some(&starts) {
            let was = earlier.map_or_else(
                || "an unreadable record".to_string(),
                |e| format!("--starts {}", e.starts.len()),
            );
            return Err(StudyError::Input(format!(
                "{}: the study there was started with {was} (or another problem), not --starts {} of this problem; resume it as it was started, or start afresh with --force",
                path.display(),
                points.len()
            )));
        }
    }
    out.write(
        STARTS,
        &serde_json::to_string_pretty(&starts).expect("starts serialise"),
    )?;
    Ok(())
}

/// Runs `starts` optimisations of `problem` (read from `file`) from space-filling starts,
/// at most as many at a time as the machine has cores (each run on one thread), each in
/// `options.out/start-K`, and writes their comparison there: `comparison.json`,
/// `comparison.csv`/`.md` (one column per design), `starts.json`/`.csv` and one SVG per
/// kind of design variable (`optima_<kind>.svg`: the property along the span, one line
/// per distinct optimum, the baseline dashed).
pub fn run_starts(
    problem: &Problem,
    file: &str,
    options: &StudyOptions,
    starts: usize,
    progress: &dyn StudyProgress,
) -> Result<Comparison, StudyError> {
    let (out, ends, pool) = run_slice(problem, file, options, starts, 0..starts, progress)?;
    write_comparison(problem, file, &out, &ends, &pool)
}

/// What a shard of the several-starts study records besides its runs' ends: enough for
/// the merge to write the comparison without the problem file.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct StartsArguments {
    /// The problem file, as named.
    file: String,
    /// The problem as parsed.
    problem: Problem,
    /// The study's starts in all.
    starts: usize,
    /// How the gradients are computed.
    gradients: GradientMethod,
}

/// The digest of the several-starts study: the problem, the number of starts and the
/// gradients (a start's own digest adds its start point).
fn starts_digest(problem: &Problem, starts: usize, gradients: GradientMethod) -> String {
    crate::shard::study_digest(problem, StudyKind::Starts, &(starts, gradients))
}

/// The K-th of N shards of [`run_starts`]: the runs of its slice of the starts, each in
/// `options.out/start-K` as one process would run it, and `options.out/shard.json`
/// recording how each ended; [`merge_starts`] joins the shards into the comparison.
/// Returns the starts it ran.
pub fn run_starts_shard(
    problem: &Problem,
    file: &str,
    options: &StudyOptions,
    starts: usize,
    shard: Shard,
    progress: &dyn StudyProgress,
) -> Result<std::ops::Range<usize>, StudyError> {
    let range = shard.cases(starts);
    let (out, ends, _) = run_slice(problem, file, options, starts, range.clone(), progress)?;
    let arguments = StartsArguments {
        file: file.to_string(),
        problem: problem.clone(),
        starts,
        gradients: options.gradients,
    };
    let record = ShardFile::new(
        StudyKind::Starts,
        starts_digest(problem, starts, options.gradients),
        shard,
        starts,
        serde_json::to_value(&arguments).expect("problems serialise"),
        ends,
    );
    out.write(
        SHARD_FILE,
        &serde_json::to_string_pretty(&record).expect("shards serialise"),
    )?;
    Ok(range)
}

/// The comparison of every start from the shards of one several-starts study (read and
/// checked by [`crate::shard::read_shards`]), written into `options.out` as
/// [`run_starts`] writes it, with each start's directory copied there from its shard.
pub fn merge_starts(
    shards: &[(PathBuf, ShardFile<serde_json::Value>)],
    options: &StudyOptions,
) -> Result<Comparison, StudyError> {
    let (first_dir, first) = &shards[0];
    let unreadable = |dir: &Path, e: serde_json::Error| StudyError::Read {
        path: dir.join(SHARD_FILE).display().to_string(),
        message: format!("not a shard of a several-starts study: {e}"),
    };
    let arguments: StartsArguments =
        serde_json::from_value(first.arguments.clone()).map_err(|e| unreadable(first_dir, e))?;
    let (problem, file, starts) = (
        &arguments.problem,
        arguments.file.as_str(),
        arguments.starts,
    );
    let names: Vec<String> = (0..starts).map(start_dir).collect();
    let out = prepare(options, &study_files(problem), &names)?;
    let mut ends = Vec::with_capacity(starts);
    for (dir, shard) in shards {
        for (k, end) in (shard.first..shard.end).zip(&shard.results) {
            let end: Ended = serde_json::from_value(end.clone()).map_err(|e| unreadable(dir, e))?;
            copy_run(&dir.join(&names[k]), &out.path().join(&names[k]))?;
            ends.push(end);
        }
    }
    record_starts(&out, problem, &start_points(problem, starts), false)?;
    let pool = study_pool(starts)?;
    write_comparison(problem, file, &out, &ends, &pool)
}

/// Copies the files of a run's directory (not its lock: no run holds the copy).
fn copy_run(from: &Path, to: &Path) -> Result<(), StudyError> {
    let fail = |path: &Path, e: std::io::Error| StudyError::Read {
        path: path.display().to_string(),
        message: format!("cannot copy the run: {e}"),
    };
    std::fs::create_dir_all(to).map_err(|e| fail(to, e))?;
    for entry in std::fs::read_dir(from).map_err(|e| fail(from, e))? {
        let entry = entry.map_err(|e| fail(from, e))?;
        let name = entry.file_name();
        if name == ".lock" || !entry.path().is_file() {
            continue;
        }
        std::fs::copy(entry.path(), to.join(&name)).map_err(|e| fail(&entry.path(), e))?;
    }
    Ok(())
}

/// At most as many threads as the machine has cores, and no more than the runs.
fn study_pool(runs: usize) -> Result<rayon::ThreadPool, StudyError> {
    let threads = std::thread::available_parallelism()
        .map_or(1, usize::from)
        .min(runs.max(1));
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| StudyError::Input(format!("cannot start {threads} threads: {e}")))
}

/// The runs of the starts `range` of a study of `starts`, in `options.out`.
fn run_slice(
    problem: &Problem,
    file: &str,
    options: &StudyOptions,
    starts: usize,
    range: std::ops::Range<usize>,
    progress: &dyn StudyProgress,
) -> Result<(super::OutDir, Vec<Ended>, rayon::ThreadPool), StudyError> {
    check_optimisable(problem, file)?;
    if starts == 0 {
        return Err(StudyError::Input(
            "--starts 0: give at least one start (start 0 is the file's design)".to_string(),
        ));
    }
    let names: Vec<String> = (0..starts).map(start_dir).collect();
    let out = prepare(options, &study_files(problem), &names[range.clone()])?;
    let points = start_points(problem, starts);
    record_starts(&out, problem, &points, options.resume)?;
    let pool = study_pool(range.len())?;
    let ends = pool.install(|| {
        range
            .into_par_iter()
            .map(|k| {
                run_one(
                    problem,
                    file,
                    options,
                    &names[k],
                    points[k].as_deref(),
                    progress,
                )
            })
            .collect::<Vec<_>>()
    });
    let ends = ends.into_iter().collect::<Result<Vec<Ended>, _>>()?;
    Ok((out, ends, pool))
}

/// Writes the comparison of every start's end into `out`.
fn write_comparison(
    problem: &Problem,
    file: &str,
    out: &super::OutDir,
    ends: &[Ended],
    pool: &rayon::ThreadPool,
) -> Result<Comparison, StudyError> {
    let starts = ends.len();
    let comparison = compare(problem, file, ends, pool)?;
    out.write(
        COMPARISON,
        &serde_json::to_string_pretty(&comparison).expect("comparisons serialise"),
    )?;
    let table = comparison.table();
    let runs = comparison.runs_table();
    out.write(COMPARISON_CSV, &table.csv())?;
    out.write(STARTS_CSV, &runs.csv())?;
    out.write(
        COMPARISON_MD,
        &format!(
            "# {starts} starts of {file}\n\nOne column per distinct optimum ({}), then where each run that did not converge ended.\n\n{}\n## The runs\n\n{}",
            comparison.same_design,
            table.markdown(),
            runs.markdown()
        ),
    )?;
    draw_optima(problem, &comparison, out.path())?;
    Ok(comparison)
}

/// One chart per kind of design variable: the property along the span of the baseline
/// (dashed) and of each distinct optimum.
fn draw_optima(
    problem: &Problem,
    comparison: &Comparison,
    out: &std::path::Path,
) -> Result<(), StudyError> {
    let x_of = |c: &DesignColumn| -> Vec<f64> {
        problem
            .design_variables()
            .iter()
            .map(|v| c.design[&v.name()])
            .collect()
    };
    let span: f64 = problem.blade.elements.iter().map(|e| e.length).sum();
    for kind in Property::DESIGN_VARIABLES {
        if !problem.design_variables.iter().any(|v| v.kind == kind) {
            continue;
        }
        let mut series = vec![Series {
            label: "baseline".to_string(),
            points: spanwise(problem, kind),
            reference: true,
        }];
        for c in &comparison.optima {
            let starts: Vec<String> = c.starts.iter().map(usize::to_string).collect();
            series.push(Series {
                label: format!(
                    "{}: {:.6} (start {})",
                    c.label,
                    c.objective,
                    starts.join(", ")
                ),
                points: spanwise(&design_of(problem, &x_of(c)), kind),
                reference: false,
            });
        }
        let y_range = plots::padded_range(
            series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1))
                .chain([0.0]),
        );
        plots::line_chart(
            &out.join(optima_plot(kind)),
            &LineChart {
                title: &format!(
                    "{} along the span: baseline and each distinct optimum",
                    kind.name()
                ),
                x_label: "r/R",
                y_label: kind.name(),
                x_range: (0.0, span),
                y_range,
                series,
            },
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(start: usize, objective: f64, scaled: &[f64]) -> EndPoint {
        EndPoint {
            start,
            objective,
            scaled: scaled.to_vec(),
        }
    }

    #[test]
    fn optima_within_the_tolerance_of_a_better_one_are_its_design() {
        let points = vec![
            point(0, 0.40, &[0.50, 0.50]),
            point(1, 0.30, &[0.10, 0.90]),
            // Within 0.02 of start 1 in both variables: the same design.
            point(2, 0.30001, &[0.115, 0.885]),
            // 0.021 from start 1 in one variable: another design.
            point(3, 0.31, &[0.121, 0.90]),
            // Within 0.02 of start 0 but worse: joins it.
            point(4, 0.45, &[0.51, 0.49]),
            // The same objective as start 1, a later start, elsewhere.
            point(5, 0.30, &[0.9, 0.1]),
        ];
        let groups = group(&points, SAME_DESIGN);
        assert_eq!(groups, vec![vec![1, 2], vec![5], vec![3], vec![0, 4]]);
    }

    #[test]
    fn a_point_joins_the_first_group_it_is_near_even_if_near_two() {
        // Start 2 is within 0.02 of both groups' best: it joins the better group.
        let points = vec![
            point(0, 0.1, &[0.0]),
            point(1, 0.2, &[0.03]),
            point(2, 0.3, &[0.015]),
        ];
        assert_eq!(group(&points, SAME_DESIGN), vec![vec![0, 2], vec![1]]);
    }

    #[test]
    fn start_points_begin_at_the_file_design_and_fill_the_bounds() {
        let problem = Problem::from_json(
            include_str!("../../../problems/lim-chopra-optimization.json"),
            "problems/lim-chopra-optimization.json",
        )
        .unwrap();
        let variables = problem.design_variables();
        let points = start_points(&problem, 5);
        assert_eq!(points.len(), 5);
        assert!(points[0].is_none());
        for x in points[1..].iter().map(|p| p.as_ref().unwrap()) {
            assert_eq!(x.len(), variables.len());
            for (v, value) in variables.iter().zip(x) {
                assert!(
                    v.lower <= *value && *value <= v.upper,
                    "{}: {value}",
                    v.name()
                );
            }
        }
        // Every variable's range is cut into four strata, one start in each.
        for (j, v) in variables.iter().enumerate() {
            let mut strata: Vec<usize> = points[1..]
                .iter()
                .map(|p| ((p.as_ref().unwrap()[j] - v.lower) / (v.upper - v.lower) * 4.0) as usize)
                .collect();
            strata.sort_unstable();
            assert_eq!(strata, vec![0, 1, 2, 3], "{}", v.name());
        }
        assert_eq!(start_points(&problem, 1), vec![None]);
    }
}
