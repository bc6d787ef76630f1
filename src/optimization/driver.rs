//! The `optimize` driver as a library function: start or resume the SQP on a rotor
//! problem, checkpoint after every iteration, and write the optimum, the history, the
//! plots and the summary to the output directory.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::problem::Problem;
use crate::sqp::{IterationRecord, Sqp, SqpState, SqpStatus, StepOutcome};

pub use super::error::OptimizationError;
use super::out_dir::{CHECKPOINT, OutDir, Start};
use super::report::{self, Summary};
use super::{GradientMethod, RotorProblem};

/// Where and how [`run`] runs.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Directory for the checkpoint, the history, the optimum, the plots and the summary
    /// (created if missing).
    pub out: PathBuf,
    /// Continue the run checkpointed in `out` instead of starting afresh (it must be
    /// of the same problem and gradients: see [`Checkpoint::problem_digest`]).
    pub resume: bool,
    /// Start afresh even if `out` holds an earlier run, removing that run's files
    /// (only the files a run writes). Without it (and without `resume`) a directory
    /// holding a `checkpoint.json` or an `optimum.json` is refused. Not with `resume`.
    pub force: bool,
    /// How the gradients are computed.
    pub gradients: GradientMethod,
    /// Each analysis's and gradient's passes over the time points in parallel, on the
    /// current rayon pool ([`crate::response::NewtonSettings::time_points_in_parallel`]):
    /// the same iterates, optimum and files to the last bit. Not part of the problem's
    /// digest, so a run may be resumed with or without it.
    pub time_points_in_parallel: bool,
}

/// What is checkpointed after every iteration: enough to continue exactly.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The SQP's whole iteration state.
    pub state: SqpState,
    /// Every iteration so far.
    pub history: Vec<IterationRecord>,
    /// Trimmed analyses run so far (over all resumed sessions).
    #[serde(default)]
    pub analyses: usize,
    /// Wall time so far, seconds (over all resumed sessions).
    #[serde(default)]
    pub seconds: f64,
    /// How the gradients were computed (a resumed run must use the same).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gradients: Option<GradientMethod>,
    /// [`problem_digest`] of the problem and gradients the run optimises: a resume
    /// with any other is refused, since its iterates would continue a history of
    /// another problem. A checkpoint without one (written before the digest was
    /// recorded) is refused too rather than trusted: it cannot be checked, a mixed
    /// history would end in an optimum of neither problem reported as a success, and
    /// starting afresh costs one run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub problem_digest: Option<String>,
    /// Newton iterations of the trimmed analyses so far (over all resumed sessions).
    #[serde(default)]
    pub newton_iterations: usize,
    /// Free-vibration analyses for the cheap constraint values so far (over all
    /// resumed sessions; `RotorProblem::free_vibrations`).
    #[serde(default)]
    pub free_vibrations: usize,
    /// Every converged solution the analyses start from (`super::WarmStarts`): what a
    /// resumed run needs to start each analysis where the uninterrupted one would.
    #[serde(default)]
    pub warm_starts: super::WarmStarts,
    /// Every trial design refused so far, with its reason.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub refusals: Vec<super::Refusal>,
}

/// A digest of what a run optimises: the problem as parsed (its canonical JSON, so the
/// file's layout does not matter; without `$schema` and `description`, which change no
/// number) and the gradient method. FNV-1a, 64 bits, written here rather than taken
/// from a crate: it guards against resuming with the wrong file, not against forgery,
/// and two different problems share a digest with odds of 1 in 2⁶⁴.
pub fn problem_digest(problem: &Problem, gradients: GradientMethod) -> String {
    problem_digest_from(problem, gradients, None)
}

/// [`problem_digest`] of a run started from the design `x0` rather than the file's
/// (see [`run_from`]): the start's values go in as their exact bits, so that a resume
/// from any other start is refused. Without a start it is [`problem_digest`].
pub fn problem_digest_from(
    problem: &Problem,
    gradients: GradientMethod,
    x0: Option<&[f64]>,
) -> String {
    let mut text = crate::shard::canonical_json(problem)
        + "\n"
        + &serde_json::to_string(&gradients).expect("gradient methods serialise");
    if let Some(x0) = x0 {
        text += "\nstart";
        for v in x0 {
            text += &format!(" {:016x}", v.to_bits());
        }
    }
    format!("fnv1a64:{:016x}", crate::shard::fnv1a_64(text.as_bytes()))
}

/// The result of [`run`].
#[derive(Debug, Clone)]
pub struct OptimizationOutcome {
    /// How the SQP stopped; anything but [`SqpStatus::Converged`] means the KKT
    /// conditions were not met (the last design is still written).
    pub status: SqpStatus,
    /// The design at the last iterate.
    pub optimum: Problem,
    /// Every iteration.
    pub history: Vec<IterationRecord>,
    /// Loads, counts and times, as written to `summary.json`.
    pub summary: Summary,
}

/// Optimises `problem` (read from `file`, named in messages) under `options`, calling
/// `progress` after every iteration with its record. The state is checkpointed to
/// `out/checkpoint.json` after every iteration, so that `resume` continues an
/// interrupted run to the same iterates, bit for bit. At the end, writes `optimum.json`
/// (a runnable problem file at the last iterate), `history.json`/`.csv`,
/// `summary.json` and the SVG plots.
///
/// The run holds `out/.lock` (pid, host, start time) from start to end, so that a
/// second run into `out` is refused while it runs; a lock left by a run that no longer
/// runs is taken over with a warning on stderr. Every file is written to a temporary
/// beside it and renamed into place, so a run killed at any instant leaves a complete
/// checkpoint. Everything about `out` and the checkpoint is checked before the first
/// analysis.
///
/// ```no_run
/// use rotoropt::optimization::{GradientMethod, RunOptions, run};
/// use rotoropt::problem::Problem;
///
/// let file = "problems/lim-chopra-optimization.json";
/// let problem = Problem::from_file(file.as_ref()).unwrap();
/// let options = RunOptions {
///     out: "results/lim-chopra-optimization".into(),
///     resume: false,
///     force: false,
///     gradients: GradientMethod::Direct,
///     time_points_in_parallel: false,
/// };
/// let outcome = run(&problem, file, &options, &mut |record| {
///     eprintln!("{} {:.4}", record.iteration, record.objective);
/// })
/// .unwrap();
/// println!("{:?}: {:?}", outcome.status, outcome.summary.conditions[0].hub_loads);
/// ```
pub fn run(
    problem: &Problem,
    file: &str,
    options: &RunOptions,
    progress: &mut dyn FnMut(&IterationRecord),
) -> Result<OptimizationOutcome, OptimizationError> {
    run_from(problem, file, options, None, progress)
}

/// [`run`] with the SQP started from the design `x0` (the design variables' values, in
/// the order of [`Problem::design_variables`]; projected onto the bounds) instead of
/// the file's design, which stays the baseline: the objective is still normalised by
/// the file's design's loads and the mass and inertia constraints are still ratios to
/// its mass and inertia, so that runs from different starts report comparable
/// objectives. The start is part of the run's digest ([`problem_digest_from`]): a
/// resume from another start is refused. `None` is [`run`].
pub fn run_from(
    problem: &Problem,
    file: &str,
    options: &RunOptions,
    x0: Option<&[f64]>,
    progress: &mut dyn FnMut(&IterationRecord),
) -> Result<OptimizationOutcome, OptimizationError> {
    if let Some(x0) = x0 {
        let n = problem.design_variables().len();
        if x0.len() != n || x0.iter().any(|v| !v.is_finite()) {
            return Err(OptimizationError::Setup {
                file: file.to_string(),
                message: format!(
                    "a start of {} values, not all finite or not one per design variable ({n})",
                    x0.len()
                ),
            });
        }
    }
    let clock = Instant::now();
    let start = match (options.resume, options.force) {
        (false, false) => Start::Fresh,
        (true, false) => Start::Resume,
        (false, true) => Start::Overwrite,
        (true, true) => {
            return Err(OptimizationError::OutDir {
                path: options.out.display().to_string(),
                message: "resume and force together: resuming continues the run here, forcing discards it; ask for one".to_string(),
            });
        }
    };
    let written = report::file_names(problem.design_variables.iter().map(|v| v.kind));
    let every_output = report::file_names(crate::problem::Property::DESIGN_VARIABLES);
    let out = OutDir::prepare(&options.out, start, &written, &every_output)?;
    let digest = problem_digest_from(problem, options.gradients, x0);
    let setup = |error: super::SetupError| match error {
        super::SetupError::Input(message) => OptimizationError::Setup {
            file: file.to_string(),
            message,
        },
        source => OptimizationError::Start {
            file: file.to_string(),
            source,
        },
    };
    let sqp_error = |source| OptimizationError::Sqp {
        file: file.to_string(),
        source,
    };
    // A checkpoint to resume is checked before the (costly) normalising analyses.
    let checkpoint_path = out.path().join(CHECKPOINT);
    let resumed = if options.resume {
        let c = read_checkpoint(&checkpoint_path)?;
        let refuse = |message: String| OptimizationError::Checkpoint {
            path: checkpoint_path.display().to_string(),
            message,
        };
        // The gradients first: of the two ways a resume can differ, the one with its
        // own advice.
        if let Some(g) = c.gradients
            && g != options.gradients
        {
            return Err(refuse(format!(
                "the run was started with gradients {g:?}, not {:?}; resume it with the same --gradients",
                options.gradients
            )));
        }
        match &c.problem_digest {
            None => {
                return Err(refuse(format!(
                    "this checkpoint records no problem digest (an earlier rotoropt wrote it), so it cannot be checked to be a run of {file}; start afresh with --force"
                )));
            }
            Some(d) if *d != digest => {
                return Err(refuse(format!(
                    "this checkpoint is of another problem (digest {d}; {file} with these gradients is {digest}): the problem changed since the run started; resume with the problem file the run was started with, or start afresh with --force"
                )));
            }
            Some(_) => {}
        }
        Some(c)
    } else {
        None
    };
    let mut rotor = RotorProblem::new(problem)
        .map_err(setup)?
        .with_gradients(options.gradients);
    rotor.newton.time_points_in_parallel = options.time_points_in_parallel;
    let sqp = Sqp::new(rotor.settings());
    let checkpoint = if let Some(c) = resumed {
        // The analyses of the normalisation, rerun by `RotorProblem::new`, are the
        // price of resuming and are not counted again.
        rotor.analyses = c.analyses;
        rotor.newton_iterations = c.newton_iterations;
        rotor.free_vibrations = c.free_vibrations;
        rotor.warm_starts = c.warm_starts.clone();
        c
    } else {
        let x0 = x0.map_or_else(|| rotor.start_values(), <[f64]>::to_vec);
        let state = sqp.start(&mut rotor, &x0).map_err(sqp_error)?;
        Checkpoint {
            state,
            history: Vec::new(),
            analyses: 0,
            seconds: 0.0,
            gradients: Some(options.gradients),
            problem_digest: Some(digest.clone()),
            newton_iterations: rotor.newton_iterations,
            free_vibrations: rotor.free_vibrations,
            warm_starts: rotor.warm_starts.clone(),
            refusals: Vec::new(),
        }
    };
    let earlier = checkpoint.seconds;
    let mut state = checkpoint.state;
    let mut history = checkpoint.history;
    let mut refusals = checkpoint.refusals;
    // `Sqp::run`'s loop, by hand: the checkpoint needs the problem's analysis count
    // between iterations.
    while state.status() == SqpStatus::Running {
        let record = sqp.step(&mut rotor, &mut state).map_err(sqp_error)?;
        let reason = match record.outcome {
            StepOutcome::EvaluationFailed => Some(rotor.last_failure.clone().unwrap_or_default()),
            StepOutcome::Rejected => rotor.basis_change(),
            _ => None,
        };
        if let Some(reason) = reason {
            refusals.push(super::Refusal {
                iteration: record.iteration,
                reason,
            });
        }
        history.push(record);
        // Checkpoint after every iteration, before anything else can stop the run: an
        // interrupted run loses nothing.
        let c = Checkpoint {
            state: state.clone(),
            history: history.clone(),
            analyses: rotor.analyses,
            seconds: earlier + clock.elapsed().as_secs_f64(),
            gradients: Some(options.gradients),
            problem_digest: Some(digest.clone()),
            newton_iterations: rotor.newton_iterations,
            free_vibrations: rotor.free_vibrations,
            warm_starts: rotor.warm_starts.clone(),
            refusals: refusals.clone(),
        };
        out.write(
            CHECKPOINT,
            &serde_json::to_string(&c).expect("checkpoints serialise"),
        )?;
        progress(history.last().expect("just pushed"));
    }
    let design = rotor.design_at_optimum(&state.x());
    let optimum = rotor.problem_at(&design.x);
    let seconds = earlier + clock.elapsed().as_secs_f64();
    let summary = report::write(
        &rotor, &state, &history, &refusals, &design, &optimum, seconds, &digest, &out,
    )?;
    Ok(OptimizationOutcome {
        status: state.status(),
        optimum,
        history,
        summary,
    })
}

fn read_checkpoint(path: &Path) -> Result<Checkpoint, OptimizationError> {
    let fail = |message: String| OptimizationError::Checkpoint {
        path: path.display().to_string(),
        message,
    };
    let text = std::fs::read_to_string(path)
        .map_err(|e| fail(format!("cannot read the checkpoint to resume: {e}")))?;
    serde_json::from_str(&text).map_err(|e| fail(format!("not a checkpoint: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_digest_is_of_the_numbers_and_the_gradients() {
        let file = "problems/lim-chopra-optimization.json";
        let p = Problem::from_json(
            include_str!("../../problems/lim-chopra-optimization.json"),
            file,
        )
        .unwrap();
        let digest = problem_digest(&p, GradientMethod::Direct);
        let mut described = p.clone();
        described.description = "another description".to_string();
        described.schema = None;
        assert_eq!(problem_digest(&described, GradientMethod::Direct), digest);
        let fd = GradientMethod::FiniteDifference {
            relative_step: 1e-4,
        };
        assert_ne!(problem_digest(&p, fd), digest);
        let mut moved = p.clone();
        moved.design_variables[0].upper *= 1.01;
        assert_ne!(problem_digest(&moved, GradientMethod::Direct), digest);
        // A start is part of the digest, to its last bit; no start is the file's design.
        assert_eq!(
            problem_digest_from(&p, GradientMethod::Direct, None),
            digest
        );
        let n = p.design_variables().len();
        let x0 = vec![0.01_f64; n];
        let mut nudged = x0.clone();
        nudged[n - 1] = f64::from_bits(nudged[n - 1].to_bits() + 1);
        let from = |x: &[f64]| problem_digest_from(&p, GradientMethod::Direct, Some(x));
        assert_ne!(from(&x0), digest);
        assert_ne!(from(&x0), from(&nudged));
        assert_eq!(from(&x0), from(&x0.clone()));
    }

    /// The gradient methods keep the names the checkpoints (and their digests) were
    /// written with: the shipped checkpoint reads, its method is the direct one, and its
    /// digest is the one this code computes for the shipped problem.
    #[test]
    fn the_shipped_checkpoint_reads_with_its_gradient_method() {
        let checkpoint: Checkpoint = serde_json::from_str(include_str!(
            "../../results/lim-chopra-optimization/checkpoint.json"
        ))
        .unwrap();
        assert_eq!(checkpoint.gradients, Some(GradientMethod::Direct));
        let p = Problem::from_json(
            include_str!("../../problems/lim-chopra-optimization.json"),
            "problems/lim-chopra-optimization.json",
        )
        .unwrap();
        assert_eq!(
            checkpoint.problem_digest,
            Some(problem_digest(&p, GradientMethod::Direct))
        );
        let fd = GradientMethod::FiniteDifference {
            relative_step: 1e-4,
        };
        let text = serde_json::to_string(&fd).unwrap();
        assert_eq!(text, r#"{"finite_difference":{"relative_step":0.0001}}"#);
        assert_eq!(serde_json::from_str::<GradientMethod>(&text).unwrap(), fd);
        assert_eq!(
            serde_json::to_string(&GradientMethod::Adjoint).unwrap(),
            r#""adjoint""#
        );
    }
}
