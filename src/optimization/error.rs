//! What stops an optimisation run ([`super::run`]), apart from the driver so that the
//! output directory and the report, which the driver uses, can name it too.

use crate::plots::PlotError;
use crate::response::ResponseError;
use crate::sqp::SqpError;

/// What stops [`super::run`].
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
    /// The output directory cannot take the run: it cannot be created or written, a
    /// file the run writes is a directory there, or it holds an earlier run and neither
    /// resuming nor overwriting was asked for.
    #[error("{path}: {message}")]
    OutDir {
        /// The directory, or the file in it.
        path: String,
        /// Why, and what to do.
        message: String,
    },
    /// Another run holds the output directory's lock.
    #[error("another rotoropt optimize ({holder}) holds {lock}: {advice}")]
    Locked {
        /// The lock file.
        lock: String,
        /// Its process, host and start.
        holder: String,
        /// What to do.
        advice: String,
    },
    /// The starting design does not trim: the run failed on a well-formed problem.
    #[error("{file}: {source}")]
    Start {
        /// The problem file.
        file: String,
        /// Why.
        source: super::SetupError,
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
    /// An output file could not be written, in a directory that could be written
    /// when the run started (say, the disk filled up).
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
    /// Whether the error is in what the user gave (the problem file, the checkpoint,
    /// the output directory) rather than in the run.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            OptimizationError::Setup { .. }
                | OptimizationError::Checkpoint { .. }
                | OptimizationError::OutDir { .. }
                | OptimizationError::Locked { .. }
        )
    }
}
