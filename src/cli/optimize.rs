//! `rotoropt optimize`: one optimisation, or a study of several (`--starts`,
//! `--mass-caps`), with progress bars on stderr and a summary on stdout.

use std::path::{Path, PathBuf};

use rotoropt::limits;
use rotoropt::problem::Problem;

use super::{CliError, emit, forward_flight_problem, warn, within_limits};

/// Parses `--starts N`: a whole number, at least 1.
fn parse_starts(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!(
            "`{text}`: give a whole number of starts, at least 1 (start 0 is the file's design)"
        )),
    }
}

/// Parses one cap of `--mass-caps`: a positive finite ratio to the file's design's mass.
fn parse_mass_cap(text: &str) -> Result<f64, String> {
    let cap: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a number; give caps like 1.0,1.05,1.1"))?;
    if !cap.is_finite() || cap <= 0.0 {
        return Err(format!(
            "`{text}`: a cap is a ratio to the file's design's blade mass, a positive finite number"
        ));
    }
    Ok(cap)
}

/// How `rotoropt optimize` computes gradients.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum GradientsArg {
    /// Exact sensitivities (direct method).
    Analytic,
    /// Central finite differences: 2n + 1 analyses per gradient.
    Fd,
}

fn gradient_method(
    arg: GradientsArg,
    step: f64,
) -> Result<rotoropt::optimization::GradientMethod, CliError> {
    use rotoropt::optimization::GradientMethod;
    match arg {
        GradientsArg::Analytic => Ok(GradientMethod::Direct),
        GradientsArg::Fd if step > 0.0 && step < 1.0 => Ok(GradientMethod::FiniteDifference {
            relative_step: step,
        }),
        GradientsArg::Fd => Err(CliError::Usage(format!(
            "--step {step}: the relative finite-difference step must lie in (0, 1)"
        ))),
    }
}

/// The arguments of `rotoropt optimize`.
#[derive(clap::Args)]
pub struct Args {
    /// The problem file (with design_variables and optimization sections).
    file: PathBuf,
    /// Directory for the checkpoint, the history, the optimum and the plots. The run
    /// locks it (DIR/.lock) and writes every file whole (a temporary renamed into
    /// place); a directory that holds an earlier run is refused without --resume or
    /// --force.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Continue the run checkpointed in --out (refused if the checkpoint is of
    /// another problem file or other gradients).
    #[arg(long)]
    resume: bool,
    /// Start afresh in an --out that holds an earlier run, removing that run's files
    /// (only those an optimize run writes).
    #[arg(long, conflicts_with = "resume")]
    force: bool,
    /// analytic: exact sensitivities; fd: central differences (for comparison).
    #[arg(long, value_enum, default_value_t = GradientsArg::Analytic)]
    gradients: GradientsArg,
    /// Relative step of --gradients fd (times each variable's scale).
    #[arg(long, default_value_t = 1e-4, allow_negative_numbers = true)]
    step: f64,
    /// Run N optimisations, from N starts: start 0 is the file's design, starts 1 to
    /// N−1 a maximin Latin hypercube in the design variables scaled to their ranges
    /// (seed 16), each a whole run in DIR/start-K (at most as many at a time as there
    /// are cores, one thread each); every run keeps the file's design as its baseline
    /// (the objective's normalisers, the mass and inertia references). Then groups
    /// the converged optima into distinct designs (every scaled variable within 0.02
    /// of the group's best), orders them by objective then start, and writes
    /// DIR/comparison.json, comparison.csv/.md, starts.json/.csv and
    /// optima_<kind>.svg. Exits 1 only if no start converged (the others are
    /// reported, never dropped). --resume resumes the unfinished runs and reads the
    /// finished ones back; --force restarts them all.
    #[arg(long, value_name = "N", value_parser = parse_starts, conflicts_with = "mass_caps")]
    starts: Option<usize>,
    /// Run one optimisation per mass cap (optimization.max_mass_ratio replaced by
    /// each, a problem without one included), in the order given, each in
    /// DIR/mass-cap-X and started from the optimum of the last cap before it that
    /// converged (the first from the file's design), the file's design the baseline
    /// throughout; writes DIR/trade_off.json/.csv and trade_off.svg (the objective
    /// against the cap). Exits 1 if any cap's run did not converge. --resume and
    /// --force as for --starts.
    #[arg(long, value_name = "CAPS", value_delimiter = ',', value_parser = parse_mass_cap)]
    mass_caps: Option<Vec<f64>>,
    /// With --starts: run only the K-th of N contiguous slices of the starts (1 <= K <=
    /// N: a job array's task), each in DIR/start-K as one process would, recording in
    /// DIR/shard.json how each ended; `rotoropt merge` joins the N shards' directories
    /// into the comparison one process writes.
    #[arg(long, value_name = "K/N", requires = "starts")]
    shard: Option<rotoropt::shard::Shard>,
    /// Threads for a single optimisation: above 1, each analysis's and gradient's passes
    /// over the time points run in parallel; the iterates, the optimum and every file
    /// are the same to the last bit as with one thread. Not with --starts or
    /// --mass-caps (--starts already runs one start a core).
    #[arg(long, default_value_t = 1, conflicts_with_all = ["starts", "mass_caps"])]
    threads: usize,
}

/// Runs `rotoropt optimize`.
pub fn run(args: Args) -> Result<(), CliError> {
    let method = gradient_method(args.gradients, args.step)?;
    let options = rotoropt::optimization::studies::StudyOptions {
        out: args.out.clone(),
        resume: args.resume,
        force: args.force,
        gradients: method,
    };
    match (args.starts, args.mass_caps) {
        (Some(n), _) => match args.shard {
            Some(shard) => run_starts_shard(&args.file, &options, n, shard),
            None => run_starts(&args.file, &options, n),
        },
        (None, Some(caps)) => run_mass_caps(&args.file, &options, &caps),
        (None, None) => {
            let pool = super::thread_pool(args.threads)?;
            let options = rotoropt::optimization::RunOptions {
                out: args.out.clone(),
                resume: args.resume,
                force: args.force,
                gradients: method,
                time_points_in_parallel: args.threads > 1,
            };
            pool.install(|| run_optimize(&args.file, &options))
        }
    }
}

fn run_optimize(file: &Path, options: &rotoropt::optimization::RunOptions) -> Result<(), CliError> {
    use rotoropt::optimization;
    use rotoropt::sqp::SqpStatus;
    let (gradients, out) = (options.gradients, options.out.as_path());
    let problem = forward_flight_problem(file)?;
    within_limits(
        &limits::optimization(
            &problem,
            matches!(
                gradients,
                rotoropt::optimization::GradientMethod::FiniteDifference { .. }
            ),
        ),
        file,
        "the optimisation (at its iteration limit)",
    )?;
    let name = file.display().to_string();
    let iterations = problem
        .optimization
        .as_ref()
        .map_or(0, |o| o.max_iterations);
    let bar = indicatif::ProgressBar::new(iterations as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg} {elapsed}")
            .expect("the template is valid"),
    );
    let outcome = optimization::run(&problem, &name, options, &mut |record| {
        bar.set_position(record.iteration as u64);
        bar.set_message(format!(
            "objective {:.4} violation {:.1e} KKT {:.1e}",
            record.objective, record.max_violation, record.kkt.stationarity
        ));
    });
    bar.finish_and_clear();
    let outcome = outcome?;
    let s = &outcome.summary;
    let mut text = format!(
        "{name}: SQP {:?} after {} iterations, {} trimmed analyses, {:.1} s; objective {:.4} (start 1)\n",
        s.status, s.iterations, s.analyses, s.wall_time_seconds, s.objective,
    );
    for c in &s.conditions {
        text += &format!(
            "{}P hub loads at μ = {}, C_W/σ = {}, start → optimum:\n",
            problem.rotor.blades, c.advance_ratio, c.weight_coefficient_over_solidity
        );
        for l in &c.hub_loads {
            text += &format!(
                "  {}: {:.4e} → {:.4e} ({:+.1}%)\n",
                l.component, l.baseline, l.optimum, l.change_percent
            );
        }
    }
    if !s.active_constraints.is_empty() {
        text += &format!("active constraints: {}\n", s.active_constraints.join(", "));
    }
    if !s.active_bounds.is_empty() {
        let bounds: Vec<String> = s
            .active_bounds
            .iter()
            .map(|b| format!("{} ({:?})", b.variable, b.bound).to_lowercase())
            .collect();
        text += &format!("at a bound: {}\n", bounds.join(", "));
    }
    for v in &s.inactive_variables {
        text += &format!("inactive: {}: {}\n", v.variable, v.reason);
    }
    text += &format!("written to {}", out.display());
    for c in &s.conditions {
        warn(
            &format!("{name}: the optimum at μ = {}", c.advance_ratio),
            &c.warnings,
        );
    }
    emit(&text);
    if outcome.status != SqpStatus::Converged {
        // A run that stalls against refused trial designs (no trim, a constrained mode
        // without a clear name, a change of modal basis) says why, not only that it stopped.
        let refused = match s.refusals.last() {
            Some(last) => format!(
                "; {} trial designs were refused, the last (iteration {}): {} (all of them in \
                 summary.json's refusals)",
                s.refusals.len(),
                last.iteration,
                last.reason
            ),
            None => String::new(),
        };
        return Err(CliError::CheckFailed(format!(
            "{name}: the optimiser stopped without meeting the KKT conditions ({:?}); the last design is in {}{refused}",
            outcome.status,
            out.join("optimum.json").display()
        )));
    }
    Ok(())
}

/// The problem of a study, checked against the limits for `runs` optimisations.
fn study_problem(
    file: &Path,
    options: &rotoropt::optimization::studies::StudyOptions,
    runs: usize,
    option: &str,
) -> Result<Problem, CliError> {
    let problem = forward_flight_problem(file)?;
    let fd = matches!(
        options.gradients,
        rotoropt::optimization::GradientMethod::FiniteDifference { .. }
    );
    within_limits(
        &limits::optimization(&problem, fd)
            .repeated(runs as f64, limits::Driver::new(option, runs, runs as f64)),
        file,
        "the optimisations (each at its iteration limit)",
    )?;
    Ok(problem)
}

/// A study's progress on stderr: one bar for the runs done, and one for each run going.
struct StudyBars {
    multi: indicatif::MultiProgress,
    total: indicatif::ProgressBar,
    iterations: u64,
    running: std::sync::Mutex<std::collections::BTreeMap<String, indicatif::ProgressBar>>,
}

impl StudyBars {
    fn new(runs: usize, iterations: usize) -> StudyBars {
        let multi = indicatif::MultiProgress::new();
        let total = multi.add(indicatif::ProgressBar::new(runs as u64));
        total.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} runs done {elapsed}")
                .expect("the template is valid"),
        );
        StudyBars {
            multi,
            total,
            iterations: iterations as u64,
            running: std::sync::Mutex::new(std::collections::BTreeMap::new()),
        }
    }

    fn finish(&self) {
        self.total.finish_and_clear();
        let _ = self.multi.clear();
    }
}

impl rotoropt::optimization::studies::StudyProgress for StudyBars {
    fn started(&self, run: &str, resumed: bool) {
        let bar = self.multi.add(indicatif::ProgressBar::new(self.iterations));
        bar.set_style(
            indicatif::ProgressStyle::with_template("{prefix:>16} {bar:20} {pos}/{len} {msg}")
                .expect("the template is valid"),
        );
        bar.set_prefix(run.to_string());
        if resumed {
            bar.set_message("resuming");
        }
        self.running
            .lock()
            .expect("no bar update panics")
            .insert(run.to_string(), bar);
    }

    fn iteration(&self, run: &str, record: &rotoropt::sqp::IterationRecord) {
        if let Some(bar) = self.running.lock().expect("no bar update panics").get(run) {
            bar.set_position(record.iteration as u64);
            bar.set_message(format!(
                "objective {:.4} violation {:.1e} KKT {:.1e}",
                record.objective, record.max_violation, record.kkt.stationarity
            ));
        }
    }

    fn finished(&self, run: &str, how: &str) {
        if let Some(bar) = self
            .running
            .lock()
            .expect("no bar update panics")
            .remove(run)
        {
            bar.finish_and_clear();
            self.multi.remove(&bar);
        }
        let _ = self.multi.println(format!("{run}: {how}"));
        self.total.inc(1);
    }
}

/// A study's error as the command reports it.
fn study_error(error: rotoropt::optimization::studies::StudyError) -> CliError {
    if error.is_input() {
        CliError::Usage(error.to_string())
    } else {
        CliError::CheckFailed(error.to_string())
    }
}

fn run_starts(
    file: &Path,
    options: &rotoropt::optimization::studies::StudyOptions,
    starts: usize,
) -> Result<(), CliError> {
    use rotoropt::optimization::studies::multistart;
    let problem = study_problem(file, options, starts, "--starts")?;
    let name = file.display().to_string();
    let iterations = problem
        .optimization
        .as_ref()
        .map_or(0, |o| o.max_iterations);
    let bars = StudyBars::new(starts, iterations);
    let comparison = multistart::run_starts(&problem, &name, options, starts, &bars);
    bars.finish();
    let comparison = comparison.map_err(study_error)?;
    report_starts(&name, &comparison, &options.out, false)
}

/// Prints a several-starts study's comparison (the table, or with `json` the JSON) and
/// fails (exit 1) if no start converged; warns of the starts that did not.
fn report_starts(
    name: &str,
    comparison: &rotoropt::optimization::studies::multistart::Comparison,
    out: &Path,
    json: bool,
) -> Result<(), CliError> {
    use rotoropt::optimization::studies::multistart;
    let starts = comparison.runs.len();
    if json {
        emit(&serde_json::to_string_pretty(comparison).expect("comparisons serialise"));
    } else {
        let mut text = format!(
            "{name}: {starts} starts, {} converged, {} distinct optima (scaled variables within {} of each other are one design)\n\n{}",
            comparison.converged(),
            comparison.optima.len(),
            multistart::SAME_DESIGN,
            comparison.short_table()
        );
        for r in comparison.runs.iter().filter(|r| r.error.is_some()) {
            text += &format!(
                "\nstart {} failed: {}",
                r.start,
                r.error.as_deref().unwrap_or_default()
            );
        }
        text += &format!("\nwritten to {}", out.display());
        emit(&text);
    }
    let unconverged: Vec<String> = comparison
        .runs
        .iter()
        .filter(|r| !r.status.is_some_and(|s| s.is_converged()))
        .map(|r| r.dir.clone())
        .collect();
    if comparison.converged() == 0 {
        return Err(CliError::CheckFailed(format!(
            "{name}: no start converged; the runs' last designs are in {}",
            out.join("start-K").display()
        )));
    }
    if !unconverged.is_empty() {
        eprintln!(
            "warning: {name}: {} of {starts} starts did not converge ({}); they are reported beside the optima",
            unconverged.len(),
            unconverged.join(", ")
        );
    }
    Ok(())
}

/// `optimize --starts N --shard K/N`: the shard's slice of the starts.
fn run_starts_shard(
    file: &Path,
    options: &rotoropt::optimization::studies::StudyOptions,
    starts: usize,
    shard: rotoropt::shard::Shard,
) -> Result<(), CliError> {
    use rotoropt::optimization::studies::multistart;
    let runs = shard.cases(starts).len();
    let problem = study_problem(file, options, runs, "--starts with --shard")?;
    let name = file.display().to_string();
    let iterations = problem
        .optimization
        .as_ref()
        .map_or(0, |o| o.max_iterations);
    let bars = StudyBars::new(runs, iterations);
    let ran = multistart::run_starts_shard(&problem, &name, options, starts, shard, &bars);
    bars.finish();
    let ran = ran.map_err(study_error)?;
    emit(&format!(
        "{name}: {starts} starts, shard {shard}: {} of them (starts {} to {}) run in {}; join every shard with rotoropt merge",
        ran.len(),
        ran.start,
        ran.end.saturating_sub(1),
        options.out.display()
    ));
    Ok(())
}

/// `rotoropt merge` of a several-starts study's shards.
pub(super) fn merge_starts(
    shards: &[(PathBuf, rotoropt::shard::ShardFile<serde_json::Value>)],
    out: &Path,
    force: bool,
    json: bool,
) -> Result<(), CliError> {
    use rotoropt::optimization::studies::{StudyOptions, multistart};
    let options = StudyOptions {
        out: out.to_path_buf(),
        resume: false,
        force,
        gradients: rotoropt::optimization::GradientMethod::Direct,
    };
    let comparison = multistart::merge_starts(shards, &options).map_err(study_error)?;
    report_starts(&comparison.problem, &comparison, out, json)
}

fn run_mass_caps(
    file: &Path,
    options: &rotoropt::optimization::studies::StudyOptions,
    caps: &[f64],
) -> Result<(), CliError> {
    use rotoropt::optimization::studies::mass_caps;
    mass_caps::check_caps(caps).map_err(study_error)?;
    let problem = study_problem(file, options, caps.len(), "--mass-caps")?;
    let name = file.display().to_string();
    let iterations = problem
        .optimization
        .as_ref()
        .map_or(0, |o| o.max_iterations);
    let bars = StudyBars::new(caps.len(), iterations);
    let trade_off = mass_caps::run_mass_caps(&problem, &name, options, caps, &bars);
    bars.finish();
    let trade_off = trade_off.map_err(study_error)?;
    emit(&format!(
        "{name}: the optimum against the mass cap\n\n{}\nwritten to {}",
        trade_off.markdown(),
        options.out.display()
    ));
    if !trade_off.all_converged() {
        let failed: Vec<String> = trade_off
            .points
            .iter()
            .filter(|p| !p.status.is_some_and(|s| s.is_converged()))
            .map(|p| p.dir.clone())
            .collect();
        return Err(CliError::CheckFailed(format!(
            "{name}: the optimisation did not converge at {}: the trade-off is incomplete",
            failed.join(", ")
        )));
    }
    Ok(())
}
