//! `rotoropt reproduce`: every result of Lim & Chopra (1990) regenerated from the shipped
//! problem files — each figure as data (CSV, JSON) and SVG — and a generated REPORT.md
//! that puts each of the paper's statements beside our number, with a verdict.
//!
//! The work is independent analyses, run in parallel (rayon): the optimisation, which is
//! sequential, on one thread while the timing of the derivatives (Fig. 4, sequential by
//! nature) and then the sweeps and derivatives share the others. Every result is computed
//! on one thread from its own problem, so the files do not depend on the scheduling;
//! only the timings (fig4_timing.json, fig4_timing.svg, TIMING.md) differ between runs.

mod compute;
mod figures;
mod report;
mod statements;

use std::path::Path;

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

use rotoropt::problem::{Problem, ProblemError};

use statements::Statement;

/// The paper's baseline rotor (problems/lim-chopra-baseline.json), built in so that the
/// command reproduces the same study wherever it runs.
pub const BASELINE: &str = include_str!("../../../problems/lim-chopra-baseline.json");

/// The JAHS 1989 style optimisation problem (problems/lim-chopra-optimization.json).
pub const OPTIMIZATION: &str = include_str!("../../../problems/lim-chopra-optimization.json");

/// Runge–Kutta steps a revolution for the Floquet analyses of the study. 180 resolve the
/// flap, lag and torsion exponents to 1e-5 /rev of the 720-step values (results/VALIDATION.md,
/// stability) at a quarter of the cost; only the second axial mode (66/rev), near the
/// edge of RK4's stability at this step, is over-damped, and it is far from unstable.
pub const FLOQUET_STEPS: usize = 180;

/// Files whose content changes from run to run (measured times); every other file is
/// the same for the same code.
pub const RUN_DEPENDENT: [&str; 3] = ["fig4_timing.json", "fig4_timing.svg", "TIMING.md"];

/// Why the study could not be completed.
#[derive(Debug, thiserror::Error)]
pub enum ReproduceError {
    /// A built-in problem file does not parse (it is part of the program).
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// A sweep could not be set up.
    #[error(transparent)]
    Sweep(#[from] rotoropt::sweep::SweepError),
    /// A computation the study needs failed.
    #[error("{what}: {message}")]
    Failed {
        /// Which computation.
        what: String,
        /// Why.
        message: String,
    },
    /// A plot could not be written.
    #[error(transparent)]
    Plot(#[from] rotoropt::plots::PlotError),
    /// A file could not be written.
    #[error("{path}: cannot write: {source}")]
    Io {
        /// The file or directory.
        path: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

/// What the run produced, for the command's summary.
pub struct Outcome {
    /// Every statement with its verdict.
    pub statements: Vec<Statement>,
    /// The files written, relative to the output directory.
    pub files: Vec<String>,
}

/// Runs the study and writes everything into `out` (created if needed), showing
/// progress bars in `progress`.
pub fn reproduce(out: &Path, progress: &MultiProgress) -> Result<Outcome, ReproduceError> {
    let baseline = Problem::from_json(BASELINE, "problems/lim-chopra-baseline.json")?;
    let optimization = Problem::from_json(OPTIMIZATION, "problems/lim-chopra-optimization.json")?;
    std::fs::create_dir_all(out).map_err(|source| ReproduceError::Io {
        path: out.display().to_string(),
        source,
    })?;
    let results = compute::run(&baseline, &optimization, progress)?;
    let statements = statements::all(&results);
    let mut files = figures::write(out, &results)?;
    let reports = report::write(out, &results, &statements, files.clone())?;
    files.extend(reports);
    Ok(Outcome { statements, files })
}

/// A progress bar in `progress` with the study's style.
fn bar(progress: &MultiProgress, length: usize, what: &str) -> ProgressBar {
    let bar = progress.add(ProgressBar::new(length as u64));
    bar.set_style(
        ProgressStyle::with_template(&format!("{what:<13} {{bar:30}} {{pos}}/{{len}} {{msg}}"))
            .expect("the template is valid"),
    );
    bar
}
