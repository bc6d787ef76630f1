//! The `optimize` driver as a library function: start or resume the SQP on a rotor
//! problem, checkpoint after every iteration, and write the optimum, the history, the
//! plots and the summary to the output directory.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::plots::PlotError;
use crate::problem::Problem;
use crate::response::ResponseError;
use crate::sqp::{IterationRecord, Sqp, SqpError, SqpState, SqpStatus};

use super::report::{self, Summary};
use super::{GradientMethod, RotorProblem};

/// Where and how [`run`] runs.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Directory for the checkpoint, the history, the optimum, the plots and the summary
    /// (created if missing).
    pub out: PathBuf,
    /// Continue the run checkpointed in `out` instead of starting afresh.
    pub resume: bool,
    /// How the gradients are computed.
    pub gradients: GradientMethod,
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

/// What stops [`run`].
#[derive(Debug, thiserror::Error)]
pub enum OptimizationError {
    /// The problem cannot be optimised as given (no optimization section, the start
    /// does not trim, …).
    #[error("{file}: {message}")]
    Setup {
        /// The problem file.
        file: String,
        /// Why.
        message: String,
    },
    /// The checkpoint to resume is missing, unreadable or from another run.
    #[error("{path}: {message}")]
    Checkpoint {
        /// The checkpoint file.
        path: String,
        /// Why.
        message: String,
    },
    /// The SQP itself failed (say, its start point could not be evaluated).
    #[error("{file}: {source}")]
    Sqp {
        /// The problem file.
        file: String,
        /// The SQP's error.
        source: SqpError,
    },
    /// The final analysis of the start or the optimum, for the summary, failed.
    #[error("{file}: {source}")]
    Analysis {
        /// Which design.
        file: String,
        /// The analysis error.
        source: ResponseError,
    },
    /// An output file could not be written.
    #[error("{path}: cannot write: {source}")]
    Output {
        /// The file or directory.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A plot could not be written.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

impl OptimizationError {
    /// Whether the error is in what the user gave (the problem file, the checkpoint)
    /// rather than in the run.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            OptimizationError::Setup { .. } | OptimizationError::Checkpoint { .. }
        )
    }
}

/// Writes `text` to `path`.
pub(super) fn write_file(path: &Path, text: &str) -> Result<(), OptimizationError> {
    std::fs::write(path, text).map_err(|source| OptimizationError::Output {
        path: path.display().to_string(),
        source,
    })
}

/// Optimises `problem` (read from `file`, named in messages) under `options`, calling
/// `progress` after every iteration with its record. The state is checkpointed to
/// `out/checkpoint.json` after every iteration, so that `resume` continues an
/// interrupted run to the same iterates, bit for bit. At the end, writes `optimum.json`
/// (a runnable problem file at the last iterate), `history.json`/`.csv`,
/// `summary.json` and the SVG plots.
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
///     gradients: GradientMethod::Analytic,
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
    let clock = Instant::now();
    let out = &options.out;
    std::fs::create_dir_all(out).map_err(|source| OptimizationError::Output {
        path: out.display().to_string(),
        source,
    })?;
    let setup = |message: String| OptimizationError::Setup {
        file: file.to_string(),
        message,
    };
    let sqp_error = |source| OptimizationError::Sqp {
        file: file.to_string(),
        source,
    };
    // A checkpoint to resume is checked before the (costly) normalising analyses.
    let checkpoint_path = out.join("checkpoint.json");
    let resumed = if options.resume {
        let c = read_checkpoint(&checkpoint_path)?;
        if let Some(g) = c.gradients
            && g != options.gradients
        {
            return Err(OptimizationError::Checkpoint {
                path: checkpoint_path.display().to_string(),
                message: format!(
                    "the run was started with gradients {g:?}, not {:?}; resume it with the same --gradients",
                    options.gradients
                ),
            });
        }
        Some(c)
    } else {
        None
    };
    let mut rotor = RotorProblem::new(problem)
        .map_err(setup)?
        .with_gradients(options.gradients);
    let sqp = Sqp::new(rotor.settings());
    let checkpoint = if let Some(c) = resumed {
        // The analyses of the normalisation, rerun by `RotorProblem::new`, are the
        // price of resuming and are not counted again.
        rotor.analyses = c.analyses;
        c
    } else {
        let x0 = rotor.start_values();
        let state = sqp.start(&mut rotor, &x0).map_err(sqp_error)?;
        Checkpoint {
            state,
            history: Vec::new(),
            analyses: 0,
            seconds: 0.0,
            gradients: Some(options.gradients),
        }
    };
    let earlier = checkpoint.seconds;
    let mut state = checkpoint.state;
    let mut history = checkpoint.history;
    // `Sqp::run`'s loop, by hand: the checkpoint needs the problem's analysis count
    // between iterations.
    while state.status() == SqpStatus::Running {
        let record = sqp.step(&mut rotor, &mut state).map_err(sqp_error)?;
        history.push(record);
        // Checkpoint after every iteration, before anything else can stop the run: an
        // interrupted run loses nothing.
        let c = Checkpoint {
            state: state.clone(),
            history: history.clone(),
            analyses: rotor.analyses,
            seconds: earlier + clock.elapsed().as_secs_f64(),
            gradients: Some(options.gradients),
        };
        write_file(
            &checkpoint_path,
            &serde_json::to_string(&c).expect("checkpoints serialise"),
        )?;
        progress(history.last().expect("just pushed"));
    }
    let optimum = rotor.problem_at(&state.x());
    let seconds = earlier + clock.elapsed().as_secs_f64();
    let summary = report::write(&rotor, &state, &history, &optimum, seconds, out)?;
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
