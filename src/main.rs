//! The `rotoropt` command: a thin layer over the library.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use rotoropt::analysis::{Analysis, ValidityWarning};
use rotoropt::limits;
use rotoropt::modes::{self, ModeSummary};
use rotoropt::plots::{self, LineChart, Series};
use rotoropt::problem::Problem;
use rotoropt::response::{NewtonSettings, format_history};
use rotoropt::structure::{BladeStructure, Property};
use rotoropt::sweep::SweepSettings;

/// Parses `PROPERTY=FACTOR` for `--scale`.
fn parse_scale(text: &str) -> Result<(Property, f64), String> {
    let (name, factor) = text
        .split_once('=')
        .ok_or_else(|| format!("`{text}`: expected PROPERTY=FACTOR, e.g. ei_lag=1.2"))?;
    let property = Property::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = Property::ALL.iter().map(|p| p.name()).collect();
        format!("`{name}` is not a property; one of: {}", names.join(", "))
    })?;
    let factor: f64 = factor
        .parse()
        .map_err(|_| format!("`{factor}` is not a number"))?;
    if !factor.is_finite() {
        return Err(format!("`{factor}` is not a finite number"));
    }
    Ok((property, factor))
}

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

/// What every command's exit status means (printed after each `--help`).
const EXIT_STATUS: &str = "Exit status:
  0  success
  1  the run failed: the trim or response did not converge, a solution is not trimmed \
(its loads do not balance the vehicle), a --check disagrees, or optimize stopped without \
meeting the KKT conditions (its iteration limit included); the residual history or the \
reason is printed
  2  bad input: the problem file, an option, a checkpoint or an --out directory, or a \
run beyond the work and memory limits (--max-minutes, --max-memory-gb, --allow-large)";

#[derive(Parser)]
#[command(
    name = "rotoropt",
    version,
    about = "Helicopter rotor blade analysis, sensitivities and optimisation for low vibration",
    after_help = EXIT_STATUS
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Refuse a run whose estimated work exceeds this many minutes (on one core) [default:
    /// 60]. The estimate comes from the problem's sizes before anything is computed.
    #[arg(
        long,
        global = true,
        value_name = "MINUTES",
        allow_negative_numbers = true
    )]
    max_minutes: Option<f64>,
    /// Refuse a run whose estimated peak memory exceeds this many GB [default: 4].
    #[arg(long, global = true, value_name = "GB", allow_negative_numbers = true)]
    max_memory_gb: Option<f64>,
    /// Lift both limits: run whatever the problem asks for.
    #[arg(long, global = true)]
    allow_large: bool,
}

/// The limits of this run, set once from the command line before any command runs.
static LIMITS: std::sync::OnceLock<rotoropt::limits::Limits> = std::sync::OnceLock::new();

/// Refuses (exit 2) a run whose estimate exceeds the limits.
fn within_limits(
    estimate: &rotoropt::limits::Estimate,
    file: &Path,
    run: &str,
) -> Result<(), CliError> {
    let limits = LIMITS.get().copied().unwrap_or_default();
    estimate
        .check(&limits, &file.display().to_string(), run)
        .map_err(CliError::Limit)
}

/// The limits from `--max-minutes`, `--max-memory-gb` and `--allow-large`.
fn limits_from(cli: &Cli) -> Result<rotoropt::limits::Limits, CliError> {
    use rotoropt::limits::Limits;
    if cli.allow_large {
        return Ok(Limits::NONE);
    }
    let mut limits = Limits::default();
    for (option, value, unit, slot) in [
        ("--max-minutes", cli.max_minutes, 60.0, &mut limits.seconds),
        ("--max-memory-gb", cli.max_memory_gb, 1e9, &mut limits.bytes),
    ] {
        if let Some(v) = value {
            if v.is_nan() || v <= 0.0 {
                return Err(CliError::Usage(format!(
                    "{option} {v}: must be a positive number (--allow-large lifts the limits)"
                )));
            }
            *slot = v * unit;
        }
    }
    Ok(limits)
}

/// How `rotoropt sensitivity` computes derivatives.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum MethodArg {
    /// Direct or adjoint, whichever needs fewer solves.
    Auto,
    /// One solve per design variable.
    Direct,
    /// One transposed solve per output.
    Adjoint,
    /// Central finite differences (the check and the timing baseline).
    Fd,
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
        GradientsArg::Analytic => Ok(GradientMethod::Analytic),
        GradientsArg::Fd if step > 0.0 && step < 1.0 => Ok(GradientMethod::FiniteDifference {
            relative_step: step,
        }),
        GradientsArg::Fd => Err(CliError::Usage(format!(
            "--step {step}: the relative finite-difference step must lie in (0, 1)"
        ))),
    }
}

/// What `rotoropt sweep` varies.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
#[value(rename_all = "snake_case")]
enum VaryArg {
    /// Non-structural mass added at each element in turn (values: element numbers,
    /// 0 = root).
    NsmElement,
    /// Uniform c.g. offset e_g/R, positive forward of the elastic axis (values: offsets).
    CgOffset,
    /// Uniform scaling of EI flap (values: factors on the baseline).
    EiFlap,
    /// Uniform scaling of EI lag (values: factors on the baseline).
    EiLag,
    /// Uniform scaling of GJ (values: factors on the baseline).
    Gj,
    /// The weight coefficient over solidity C_W/σ (values: C_W/σ), and with it the
    /// trimmed collective.
    WeightCoefficient,
}

#[derive(Subcommand)]
enum Command {
    /// Coupled rotating natural modes of the blade.
    #[command(after_help = EXIT_STATUS)]
    Modes {
        /// The problem file.
        file: PathBuf,
        /// Print JSON on stdout instead of a table.
        #[arg(long)]
        json: bool,
        /// Also draw the fan (Campbell) diagram, 0 to 120% rotor speed, to this SVG.
        #[arg(long, value_name = "OUT.svg")]
        fan: Option<PathBuf>,
        /// Split every beam element into this many equal elements (mesh convergence).
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=64))]
        refine: u64,
        /// Scale a property of every element, e.g. `--scale ei_lag=1.2` (repeatable).
        #[arg(long, value_name = "PROPERTY=FACTOR", value_parser = parse_scale)]
        scale: Vec<(Property, f64)>,
    },
    /// Trim the rotor in forward flight, find the periodic blade response and the hub
    /// loads.
    #[command(after_help = EXIT_STATUS)]
    Analyze {
        /// The problem file.
        file: PathBuf,
        /// Print JSON on stdout instead of a summary.
        #[arg(long)]
        json: bool,
        /// Print the Newton residual history on stderr.
        #[arg(long)]
        verbose: bool,
        /// Write SVG plots (tip response against azimuth, root-load harmonics, the phasors
        /// of each N_b/rev hub load by integral and by mode) here.
        #[arg(long, value_name = "DIR")]
        plots: Option<PathBuf>,
        /// Most Newton iterations before the run counts as not converged.
        #[arg(long, default_value_t = NewtonSettings::default().max_iterations)]
        max_iterations: usize,
        /// Convergence tolerance on the largest response and trim residual.
        #[arg(long, default_value_t = NewtonSettings::default().tolerance, allow_negative_numbers = true)]
        tolerance: f64,
        /// Also the aeroelastic stability after the trim (Floquet or hover eigenanalysis;
        /// "stability" in --json). With 720 steps it costs about 20 trimmed analyses.
        #[arg(long)]
        stability: bool,
        /// Runge–Kutta steps a revolution for --stability.
        #[arg(long, default_value_t = rotoropt::stability::FLOQUET_STEPS)]
        steps: usize,
    },
    /// Exact derivatives of the trim, response, frequencies and hub loads with respect to
    /// the problem's design variables.
    #[command(after_help = EXIT_STATUS)]
    Sensitivity {
        /// The problem file (with a design_variables section).
        file: PathBuf,
        /// auto picks direct or adjoint by the counts; fd is central differences.
        #[arg(long, value_enum, default_value_t = MethodArg::Auto)]
        method: MethodArg,
        /// Relative step of the finite differences (times each variable's scale).
        #[arg(long, default_value_t = 1e-4, allow_negative_numbers = true)]
        step: f64,
        /// Print JSON on stdout.
        #[arg(long)]
        json: bool,
        /// Run the analytic method and central differences side by side, print the worst
        /// disagreement per output, exit 1 if any exceeds --check-tolerance.
        #[arg(long)]
        check: bool,
        /// Tolerance of --check, relative to each output's largest scaled gradient
        /// component.
        #[arg(long, default_value_t = 1e-5, allow_negative_numbers = true)]
        check_tolerance: f64,
        /// Draw the paper's Figs. 2, 3, 8 and 9 as SVG bar charts here (derivatives by
        /// design variable and element, analytic beside central differences).
        #[arg(long, value_name = "DIR")]
        plots: Option<PathBuf>,
        /// Also the damping of every mode (outputs real_part_lag_1, damping_ratio_lag_1,
        /// …; Floquet or hover eigenanalysis, exact derivatives through the transition
        /// matrix). Costs about 2.5 stability analyses per design variable.
        #[arg(long)]
        stability: bool,
        /// Runge–Kutta steps a revolution for --stability.
        #[arg(long, default_value_t = rotoropt::stability::FLOQUET_STEPS)]
        steps: usize,
        /// Azimuth of the tip-response outputs, degrees (repeat for several; outputs
        /// tip_flap_<DEG>deg, ...).
        #[arg(
            long = "azimuth",
            value_name = "DEG",
            default_values_t = [0.0],
            allow_negative_numbers = true
        )]
        azimuths: Vec<f64>,
    },
    /// Minimise the weighted N_b/rev hub loads over the design variables (SQP with
    /// Clarabel QP subproblems), under the problem's optimization section.
    #[command(after_help = EXIT_STATUS)]
    Optimize {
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
    },
    /// Designs side by side: design properties, mass, inertia, frequencies, trim and hub
    /// loads, with the change against the first.
    #[command(after_help = EXIT_STATUS)]
    Compare {
        /// Two or more problem files (the first is the reference).
        #[arg(num_args = 2.., required = true)]
        files: Vec<PathBuf>,
        /// Print JSON on stdout.
        #[arg(long)]
        json: bool,
        /// Write SVG plots comparing the designs here.
        #[arg(long, value_name = "DIR")]
        plots: Option<PathBuf>,
    },
    /// Convergence of the 4P hub loads with time elements, Lagrange order and modes
    /// (a markdown table on stdout).
    #[command(after_help = EXIT_STATUS)]
    Convergence {
        /// The problem file.
        file: PathBuf,
    },
    /// Aeroelastic stability about the trimmed periodic response: hover eigenanalysis,
    /// or Floquet theory in forward flight.
    #[command(after_help = EXIT_STATUS)]
    Stability {
        /// The problem file.
        file: PathBuf,
        /// Print JSON on stdout.
        #[arg(long)]
        json: bool,
        /// Runge–Kutta steps a revolution for the Floquet transition matrix.
        #[arg(long, default_value_t = rotoropt::stability::FLOQUET_STEPS)]
        steps: usize,
    },
    /// A parametric study: one design property varied over a list of values, each case
    /// trimmed, with its hub loads, frequencies and Floquet stability, run in parallel.
    #[command(after_help = EXIT_STATUS)]
    Sweep {
        /// The problem file.
        file: PathBuf,
        /// What to vary.
        #[arg(long, value_enum)]
        vary: VaryArg,
        /// The values: start:stop:count (evenly spaced, ends included) or a comma list.
        /// Element numbers (0 = root) for nsm_element, e_g/R for cg_offset, factors on
        /// the baseline for ei_flap, ei_lag and gj.
        #[arg(long, value_name = "SPEC", allow_hyphen_values = true)]
        over: String,
        /// nsm_element: the added mass as a fraction of the blade mass [default: 0.05].
        #[arg(long, value_name = "FRACTION", allow_negative_numbers = true)]
        nsm_fraction: Option<f64>,
        /// nsm_element: its chordwise offset y_ns/R from the elastic axis, positive
        /// forward (0.0055 is 15% chord for c/R = 0.055 with the axis at 25%)
        /// [default: 0].
        #[arg(long, value_name = "OFFSET", allow_hyphen_values = true)]
        nsm_offset: Option<f64>,
        /// Outputs to plot and tabulate, as `rotoropt sensitivity` names them.
        #[arg(long, value_delimiter = ',', default_value = "fz_4p,root_my_3p")]
        plot: Vec<String>,
        /// Write sweep.json, sweep.csv and one SVG per plotted output here.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Print the results as JSON on stdout instead of a table.
        #[arg(long)]
        json: bool,
        /// Runge–Kutta steps a revolution for the Floquet transition matrix.
        #[arg(long, default_value_t = rotoropt::stability::FLOQUET_STEPS)]
        floquet_steps: usize,
        /// Most Newton iterations before a case counts as not trimmed.
        #[arg(long, default_value_t = NewtonSettings::default().max_iterations)]
        max_iterations: usize,
    },
    /// Regenerate every result of Lim & Chopra (1990) — each figure as CSV/JSON and SVG —
    /// and REPORT.md, which puts each of the paper's statements beside our number.
    ///
    /// It costs about 2 minutes of wall time on a 2-core machine and uses every core (the
    /// optimisation on one thread, the 66 sweep cases with their Floquet analyses and the
    /// derivatives on the rest); it writes about 40 files.
    #[command(after_help = EXIT_STATUS)]
    Reproduce {
        /// Where to write the results.
        #[arg(long, value_name = "DIR", default_value = "results/lim-chopra-1990")]
        out: PathBuf,
    },
    /// Print the JSON Schema of the problem file.
    Schema,
}

/// What can stop a command; each prints as one clear message.
#[derive(Debug, thiserror::Error)]
enum CliError {
    #[error(transparent)]
    Problem(#[from] rotoropt::problem::ProblemError),
    #[error("{file}: {source}")]
    Modes {
        file: String,
        source: rotoropt::modes::ModesError,
    },
    #[error(transparent)]
    Plot(#[from] rotoropt::plots::PlotError),
    #[error("{file}: {source}")]
    Response {
        file: String,
        source: rotoropt::response::ResponseError,
    },
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    Limit(rotoropt::limits::LimitError),
    #[error("{file}: {source}")]
    Sensitivity {
        file: String,
        source: rotoropt::sensitivity::SensitivityError,
    },
    #[error("{file}: {source}")]
    Damping {
        file: String,
        source: rotoropt::stability::sensitivity::StabilitySensitivityError,
    },
    #[error("{0}")]
    CheckFailed(String),
    #[error(transparent)]
    Optimization(#[from] rotoropt::optimization::OptimizationError),
    #[error(transparent)]
    Sweep(#[from] rotoropt::sweep::SweepError),
    #[error(transparent)]
    Reproduce(#[from] rotoropt::reproduce::ReproduceError),
    #[error("{path}: cannot write there: {source}")]
    Output {
        path: String,
        source: std::io::Error,
    },
}

impl CliError {
    /// 2 for bad input, 1 for an analysis that failed.
    fn exit_code(&self) -> u8 {
        match self {
            CliError::Problem(_) | CliError::Usage(_) | CliError::Sweep(_) | CliError::Limit(_) => {
                2
            }
            CliError::Optimization(e) if e.is_input() => 2,
            _ => 1,
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = limits_from(&cli).and_then(|limits| {
        LIMITS.set(limits).expect("the limits are set once");
        run(cli.command)
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

fn run(command: Command) -> Result<(), CliError> {
    match command {
        Command::Modes {
            file,
            json,
            fan,
            refine,
            scale,
        } => run_modes(&file, json, fan.as_deref(), refine as usize, &scale),
        Command::Analyze {
            file,
            json,
            verbose,
            plots,
            max_iterations,
            tolerance,
            stability,
            steps,
        } => run_analyze(
            &file,
            json,
            verbose,
            plots.as_deref(),
            &NewtonSettings {
                max_iterations,
                tolerance,
            },
            stability.then_some(steps),
        ),
        Command::Convergence { file } => run_convergence(&file),
        Command::Optimize {
            file,
            out,
            resume,
            force,
            gradients,
            step,
            starts,
            mass_caps,
        } => gradient_method(gradients, step).and_then(|method| {
            let options = rotoropt::optimization::studies::StudyOptions {
                out: out.clone(),
                resume,
                force,
                gradients: method,
            };
            match (starts, mass_caps) {
                (Some(n), _) => run_starts(&file, &options, n),
                (None, Some(caps)) => run_mass_caps(&file, &options, &caps),
                (None, None) => run_optimize(&file, &out, resume, force, method),
            }
        }),
        Command::Compare { files, json, plots } => run_compare(&files, json, plots.as_deref()),
        Command::Sensitivity {
            file,
            method,
            step,
            json,
            check,
            check_tolerance,
            plots,
            stability,
            steps,
            azimuths,
        } => run_sensitivity(
            &file,
            method,
            (step, &azimuths),
            json,
            (check, check_tolerance),
            plots.as_deref(),
            stability.then_some(steps),
        ),
        Command::Stability { file, json, steps } => run_stability(&file, json, steps),
        Command::Sweep {
            file,
            vary,
            over,
            nsm_fraction,
            nsm_offset,
            plot,
            out,
            json,
            floquet_steps,
            max_iterations,
        } => run_sweep(
            &file,
            vary,
            &over,
            (nsm_fraction, nsm_offset),
            &plot,
            out.as_deref(),
            json,
            SweepSettings {
                newton: NewtonSettings {
                    max_iterations,
                    ..NewtonSettings::default()
                },
                floquet_steps,
            },
        ),
        Command::Reproduce { out } => run_reproduce(&out),
        Command::Schema => {
            let schema = schemars::schema_for!(Problem);
            println!(
                "{}",
                serde_json::to_string_pretty(&schema).expect("schema serialises")
            );
            Ok(())
        }
    }
}

/// The problem of a command that trims the rotor in forward flight, refused if it
/// leaves out a term only the structural modes can leave out.
fn forward_flight_problem(file: &Path) -> Result<Problem, CliError> {
    let problem = Problem::from_file(file)?;
    problem.require_forward_flight_model(&file.display().to_string())?;
    Ok(problem)
}

fn run_modes(
    file: &Path,
    json: bool,
    fan: Option<&Path>,
    refine: usize,
    scale: &[(Property, f64)],
) -> Result<(), CliError> {
    let mut problem = Problem::from_file(file)?;
    if !scale.is_empty() {
        problem = problem.derived();
    }
    for &(property, factor) in scale {
        for e in &mut problem.blade.elements {
            *property.value_mut(e) *= factor;
        }
    }
    // Scaled values must still be physical (a factor of zero on a stiffness, say).
    problem.validate(&format!("{} (after --scale)", file.display()))?;
    within_limits(&limits::modes(&problem, refine), file, "the modes")?;
    let problem = rotoropt::structure::refine(&problem, refine);
    let name = file.display().to_string();
    let pitch = rotoropt::flight::reference_pitch(&problem);
    let structure = BladeStructure::from_problem(&problem, pitch);
    let start = BladeStructure::start_of(&problem, pitch);
    let counts = &problem.discretisation.modes;
    let modes_error = |source| CliError::Modes {
        file: name.clone(),
        source,
    };
    let set =
        modes::rotating_modes(&structure, start.as_ref(), 1.0, counts).map_err(modes_error)?;
    let summary = set.summary();
    let mut out = String::new();
    if json {
        #[derive(serde::Serialize)]
        struct ModesOutput<'a> {
            modes: &'a [ModeSummary],
        }
        out = serde_json::to_string_pretty(&ModesOutput { modes: &summary })
            .expect("modes serialise");
    } else {
        out += &format!(
            "{:>4}  {:<10} {:>9}   kinetic energy: axial   lag  flap torsion\n",
            "mode", "kind", "ω /rev"
        );
        for m in &summary {
            out += &format!(
                "{:>4}  {:<10} {:>9.4}                   {:5.3} {:5.3} {:5.3} {:5.3}\n",
                m.index,
                m.name(),
                m.frequency_per_rev,
                m.energy.axial,
                m.energy.lag,
                m.energy.flap,
                m.energy.torsion
            );
        }
        for m in &summary {
            if let Some(matched) = &m.matched {
                out += &format!(
                    "{}: no two-to-one majority of kinetic energy; named after the file's \
                     {} (modal assurance {:.3})\n",
                    rotoropt::stability::mode_name(m.kind, m.kind_index),
                    rotoropt::stability::mode_name(matched.kind, matched.kind_index),
                    matched.mac
                );
            }
            if let Some(with) = &m.kept_with {
                out += &format!(
                    "{}: kept beyond the problem's counts, beside {with}: the two share each \
                     other's shapes, and keeping both keeps the basis continuous as they veer\n",
                    m.name()
                );
            }
        }
    }
    for warning in set.identity_warnings() {
        eprintln!("warning: {name}: {warning}");
    }
    emit(&out);
    if let Some(out) = fan {
        let diagram =
            modes::fan_diagram(&structure, start.as_ref(), counts, 1.2).map_err(modes_error)?;
        draw_fan(out, &diagram)?;
        if !json {
            emit(&format!("fan diagram written to {}", out.display()));
        }
    }
    Ok(())
}

fn run_analyze(
    file: &Path,
    json: bool,
    verbose: bool,
    plots: Option<&Path>,
    settings: &NewtonSettings,
    stability_steps: Option<usize>,
) -> Result<(), CliError> {
    let problem = forward_flight_problem(file)?;
    let name = file.display().to_string();
    if !(settings.tolerance > 0.0 && settings.tolerance.is_finite()) {
        return Err(CliError::Usage(format!(
            "--tolerance {}: must be a positive number",
            settings.tolerance
        )));
    }
    if settings.max_iterations == 0 {
        return Err(CliError::Usage(
            "--max-iterations 0: Newton needs at least one iteration".to_string(),
        ));
    }
    if let Some(steps) = stability_steps {
        check_steps(steps)?;
    }
    let estimate = match stability_steps {
        Some(steps) => limits::stability(&problem, steps, "--steps", limits::is_hover(&problem)),
        None => limits::analysis(&problem),
    };
    within_limits(&estimate, file, "the analysis")?;
    let started = std::time::Instant::now();
    let analysis = Analysis::run(&problem, settings).map_err(|source| CliError::Response {
        file: name.clone(),
        source,
    })?;
    let elapsed = started.elapsed();
    if let Some(steps) = stability_steps {
        check_resolved_steps(&analysis.model, &name, "--steps", steps)?;
    }
    let mut report = analysis.report();
    warn(&name, &report.warnings);
    report.stability =
        stability_steps.map(|steps| rotoropt::stability::stability(&analysis, steps, false));
    let breakdown = rotoropt::hub_load_breakdown::hub_load_breakdown(&analysis);
    report.hub_load_breakdown = Some(breakdown.clone());
    if verbose {
        eprintln!(
            "{}: converged in {} iterations ({:.0} ms){}",
            name,
            report.iterations,
            elapsed.as_secs_f64() * 1e3,
            format_history(&report.residual_history)
        );
    }
    if json {
        emit(&serde_json::to_string_pretty(&report).expect("reports serialise"));
    } else {
        let t = &report.trim;
        let mut out = format!(
            "{name}: trimmed in {} Newton iterations ({:.0} ms)\n\
             trim: θ_0.75 {:.3}°, θ_1c {:.3}°, θ_1s {:.3}°, α_s {:.3}°, φ_s {:.3}°, λ₀ {:.5}\n\
             C_T/σ {:.5}\n\
             hub loads, fixed frame (forces /m0Ω²R², moments /m0Ω²R³):\n\
             {:>10} {:>12} {:>12}\n",
            report.iterations,
            elapsed.as_secs_f64() * 1e3,
            t.theta_75_deg,
            t.theta_1c_deg,
            t.theta_1s_deg,
            t.alpha_s_deg,
            t.phi_s_deg,
            t.inflow,
            report.thrust_coefficient_over_solidity,
            "",
            "mean",
            format!("{}P", problem.rotor.blades)
        );
        let mean = report.hub_loads_mean.to_array();
        let vib = report.hub_loads_4p.to_array();
        for (k, name) in rotoropt::analysis::COMPONENTS.iter().enumerate() {
            out += &format!("{:>10} {:>12.4e} {:>12.4e}\n", name, mean[k], vib[k]);
        }
        out += &breakdown.table();
        if let Some(stability) = &report.stability {
            out += &stability_table(&name, stability);
        }
        emit(&out);
    }
    if let Some(dir) = plots {
        draw_analysis(dir, &analysis)?;
        breakdown.draw(dir)?;
        if !json {
            emit(&format!("plots written to {}", dir.display()));
        }
    }
    Ok(())
}

fn run_sensitivity(
    file: &Path,
    method: MethodArg,
    (step, azimuths): (f64, &[f64]),
    json: bool,
    (check, check_tolerance): (bool, f64),
    plots: Option<&Path>,
    stability_steps: Option<usize>,
) -> Result<(), CliError> {
    use rotoropt::sensitivity::{self, Method};
    use rotoropt::stability::sensitivity as damping;
    let problem = forward_flight_problem(file)?;
    let name = file.display().to_string();
    if !(step > 0.0 && step < 0.5) {
        return Err(CliError::Usage(format!(
            "--step {step}: the relative step must lie in (0, 0.5)"
        )));
    }
    if let Some(bad) = azimuths.iter().find(|a| !a.is_finite()) {
        return Err(CliError::Usage(format!(
            "--azimuth {bad}: the azimuth must be a finite number of degrees"
        )));
    }
    if problem.design_variables.is_empty() {
        return Err(CliError::Problem(
            rotoropt::problem::ProblemError::Invalid {
                file: name.clone(),
                path: "design_variables".to_string(),
                value: "absent".to_string(),
                allowed: "sensitivity differentiates with respect to the design variables: give \
                      at least one"
                    .to_string(),
            },
        ));
    }
    if let Some(steps) = stability_steps {
        check_steps(steps)?;
    }
    let finite_differences = method == MethodArg::Fd || check || plots.is_some();
    within_limits(
        &limits::sensitivity(&problem, finite_differences, stability_steps),
        file,
        "the sensitivities",
    )?;
    if let Some(steps) = stability_steps {
        check_floquet_steps(&problem, &name, "--steps", steps)?;
    }
    let outputs = |analysis: &Analysis| {
        let mut values = sensitivity::output_values_at(analysis, azimuths);
        if let Some(steps) = stability_steps {
            values.extend(damping::output_values(&rotoropt::stability::stability(
                analysis, steps, false,
            )));
        }
        values
    };
    let wrap = |source| CliError::Sensitivity {
        file: name.clone(),
        source,
    };
    let settings = NewtonSettings {
        tolerance: 1e-12,
        ..NewtonSettings::default()
    };
    let variables = problem.design_variables();
    let fd = |problem: &Problem| {
        let bar = indicatif::ProgressBar::new(variables.len() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "central differences {bar:30} {pos}/{len} variables {elapsed}",
            )
            .expect("the template is valid"),
        );
        let result = sensitivity::finite_difference_of(
            problem,
            step,
            &settings,
            &outputs,
            &mut |done, _| bar.set_position(done as u64),
        );
        bar.finish_and_clear();
        result
    };
    let started = std::time::Instant::now();
    let report = match method {
        MethodArg::Fd => fd(&problem).map_err(wrap)?,
        other => {
            let chosen = match other {
                MethodArg::Direct => Method::Direct,
                MethodArg::Adjoint => Method::Adjoint,
                // Both share the partials; the solves are the difference.
                _ if variables.len() > 40 => Method::Adjoint,
                _ => Method::Direct,
            };
            let mut report =
                sensitivity::analytic_at(&problem, chosen, &settings, azimuths).map_err(wrap)?;
            if let Some(steps) = stability_steps {
                let modes = damping::damping_sensitivities(&problem, &settings, steps).map_err(
                    |source| CliError::Damping {
                        file: name.clone(),
                        source,
                    },
                )?;
                report.outputs.extend(modes.outputs());
            }
            report
        }
    };
    let elapsed = started.elapsed();
    warn(&name, &report.warnings);
    if json && !check {
        emit(&serde_json::to_string_pretty(&report).expect("reports serialise"));
    } else if !check {
        let mut out = format!(
            "{name}: derivatives of {} outputs with respect to {} design variables ({:.2} s)\n",
            report.outputs.len(),
            report.design_variables.len(),
            elapsed.as_secs_f64()
        );
        for (output, g) in &report.outputs {
            out += &format!("\n{output} = {:.6e}\n", g.value);
            for (v, d) in report.design_variables.iter().zip(&g.gradient) {
                out += &format!("  d/d{v:<16} {d:>14.6e}\n");
            }
        }
        emit(&out);
    }
    let reference = if check || plots.is_some() {
        Some(fd(&problem).map_err(wrap)?)
    } else {
        None
    };
    if let (Some(dir), Some(reference)) = (plots, &reference) {
        draw_sensitivities(dir, &problem, &report, reference)?;
        if !json {
            emit(&format!("plots written to {}", dir.display()));
        }
    }
    if let (true, Some(reference)) = (check, &reference) {
        let scales: Vec<f64> = variables.iter().map(|v| v.scale).collect();
        let worst = sensitivity::disagreements(&report, reference, &scales);
        let mut out = format!(
            "worst disagreement with central differences (step {step}), relative to each \
             output's largest scaled gradient component:\n"
        );
        let mut failed = Vec::new();
        let mut unresolved = Vec::new();
        for (output, d) in &worst {
            let noise = sensitivity::difference_noise(d.value, step);
            let w = d.relative();
            let verdict = if w <= check_tolerance {
                "ok"
            } else if d.worst <= check_tolerance * d.largest + noise {
                unresolved.push(format!("{output} ({:.1e} against {noise:.1e})", d.worst));
                "ok, within the differences' round-off"
            } else {
                failed.push(output.clone());
                "FAILS"
            };
            out += &format!("  {output:<24} {w:>10.2e}  {verdict}\n");
        }
        if !unresolved.is_empty() {
            out += &format!(
                "within round-off: the largest difference of a scaled component is within \
                 the tolerance plus what central differences can resolve, |value| × {:e} / \
                 (2 × step) (a gradient that small, such as an axial frequency's against a \
                 stiffness, exactly zero, is only bounded by differences): {}\n",
                sensitivity::OUTPUT_ROUND_OFF,
                unresolved.join(", ")
            );
        }
        emit(&out);
        if !failed.is_empty() {
            return Err(CliError::CheckFailed(format!(
                "{name}: {} outputs disagree with central differences by more than {check_tolerance}: {}",
                failed.len(),
                failed.join(", ")
            )));
        }
    }
    Ok(())
}

/// The paper's sensitivity figures: each a bar chart of one output's derivatives, the
/// analytic value beside the central difference, scaled by the variable's scale so that
/// the kinds compare. Figs. 2 and 3: the six kinds at the midspan element; Figs. 8 and 9:
/// every design variable.
fn draw_sensitivities(
    dir: &Path,
    problem: &Problem,
    analytic: &rotoropt::sensitivity::Sensitivities,
    fd: &rotoropt::sensitivity::Sensitivities,
) -> Result<(), CliError> {
    create_dir(dir)?;
    let variables = problem.design_variables();
    let midspan = problem.blade.elements.len() / 2;
    let nb = problem.rotor.blades;
    let figures = [
        (
            "fig2_tip_flap.svg",
            "tip_flap_0deg".to_string(),
            "Tip flap response at ψ = 0",
            true,
        ),
        (
            "fig3_vertical_shear.svg",
            format!("fz_{nb}p"),
            "4P vertical hub shear",
            true,
        ),
        (
            "fig8_vertical_shear.svg",
            format!("fz_{nb}p"),
            "4P vertical hub shear",
            false,
        ),
        (
            "fig9_rolling_moment.svg",
            format!("mx_{nb}p"),
            "4P rolling hub moment",
            false,
        ),
    ];
    for (file, output, what, midspan_only) in figures {
        let (Some(a), Some(f)) = (analytic.outputs.get(&output), fd.outputs.get(&output)) else {
            continue;
        };
        let picked: Vec<usize> = (0..variables.len())
            .filter(|&j| !midspan_only || variables[j].element == midspan)
            .collect();
        let title = if midspan_only {
            format!("{what}: derivatives at element {midspan} (× variable scale)")
        } else {
            format!("{what}: derivatives (× variable scale)")
        };
        plots::bar_chart(
            &dir.join(file),
            &plots::BarChart {
                title: &title,
                y_label: "dO/dD × scale",
                categories: picked.iter().map(|&j| variables[j].name()).collect(),
                series: vec![
                    (
                        "analytic".to_string(),
                        picked
                            .iter()
                            .map(|&j| a.gradient[j] * variables[j].scale)
                            .collect(),
                    ),
                    (
                        "central differences".to_string(),
                        picked
                            .iter()
                            .map(|&j| f.gradient[j] * variables[j].scale)
                            .collect(),
                    ),
                ],
            },
        )?;
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn run_sweep(
    file: &Path,
    vary: VaryArg,
    over: &str,
    (nsm_fraction, nsm_offset): (Option<f64>, Option<f64>),
    plot: &[String],
    out: Option<&Path>,
    json: bool,
    settings: SweepSettings,
) -> Result<(), CliError> {
    use rotoropt::problem::DesignKind;
    use rotoropt::sweep::{self, Variation};
    let problem = forward_flight_problem(file)?;
    let name = file.display().to_string();
    let variation = match vary {
        VaryArg::NsmElement => Variation::NsmElement {
            fraction: nsm_fraction.unwrap_or(0.05),
            offset: nsm_offset.unwrap_or(0.0),
        },
        _ if nsm_fraction.is_some() || nsm_offset.is_some() => {
            return Err(CliError::Usage(
                "--nsm-fraction and --nsm-offset go with --vary nsm_element only".to_string(),
            ));
        }
        VaryArg::CgOffset => Variation::CgOffset,
        VaryArg::EiFlap => Variation::Scale(DesignKind::EiFlap),
        VaryArg::EiLag => Variation::Scale(DesignKind::EiLag),
        VaryArg::Gj => Variation::Scale(DesignKind::Gj),
        VaryArg::WeightCoefficient => Variation::Weight,
    };
    if settings.floquet_steps < 16 {
        return Err(CliError::Usage(format!(
            "--floquet-steps {}: use at least 16 steps a revolution",
            settings.floquet_steps
        )));
    }
    if settings.newton.max_iterations == 0 {
        return Err(CliError::Usage(
            "--max-iterations 0: Newton needs at least one iteration".to_string(),
        ));
    }
    let values = sweep::parse_values(over)?;
    let case = limits::stability(&problem, settings.floquet_steps, "--floquet-steps", false);
    let count = values.len() as f64;
    within_limits(
        &case.repeated(count, limits::Driver::new("--over", over, count / 15.0)),
        file,
        "the sweep",
    )?;
    check_floquet_steps(&problem, &name, "--floquet-steps", settings.floquet_steps)?;
    let cases = sweep::cases(&problem, &name, variation, &values)?;
    let bar = indicatif::ProgressBar::new(cases.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("sweep {bar:30} {pos}/{len} cases {elapsed}")
            .expect("the template is valid"),
    );
    let results = sweep::run(&cases, &settings, &|_| bar.inc(1));
    bar.finish_and_clear();
    for case in &results {
        warn(&format!("{name} ({})", case.label), &case.warnings);
    }
    let result = sweep::Sweep {
        variation,
        axis_label: variation.axis_label(),
        floquet_steps: settings.floquet_steps,
        cases: results,
    };
    let series = [(variation.name(), &result)];
    if let Some(dir) = out {
        create_dir(dir)?;
        write_file(
            &dir.join("sweep.json"),
            &serde_json::to_string_pretty(&result).expect("sweeps serialise"),
        )?;
        write_file(&dir.join("sweep.csv"), &sweep::to_csv(&series))?;
    }
    // The output names are known once a case has run; the data is written by then.
    for output in plot {
        sweep::check_output(&series, output)
            .map_err(|m| CliError::Usage(format!("--plot: {m}")))?;
    }
    if json {
        emit(&serde_json::to_string_pretty(&result).expect("sweeps serialise"));
    } else {
        emit(&format!(
            "{name}: sweep of {}\n{}",
            variation.name(),
            sweep::table(&result, plot)
        ));
    }
    if let Some(dir) = out {
        for output in plot {
            sweep::plot(
                &dir.join(format!("{output}.svg")),
                &format!("{output} against {}", variation.name()),
                output,
                output,
                &series,
                None,
            )?;
        }
        if !json {
            emit(&format!("written to {}", dir.display()));
        }
    }
    Ok(())
}

fn run_reproduce(out: &Path) -> Result<(), CliError> {
    let started = std::time::Instant::now();
    let progress = indicatif::MultiProgress::new();
    let outcome = rotoropt::reproduce::reproduce(out, &progress)?;
    progress.clear().ok();
    let mut counts = std::collections::BTreeMap::new();
    for s in &outcome.statements {
        *counts.entry(s.verdict.text()).or_insert(0) += 1;
    }
    let mut text = format!(
        "{} files written to {} in {:.0} s; {}: the paper's statements against ours:\n",
        outcome.files.len(),
        out.display(),
        started.elapsed().as_secs_f64(),
        out.join("REPORT.md").display()
    );
    for (verdict, n) in counts {
        text += &format!("  {verdict}: {n}\n");
    }
    emit(&text);
    Ok(())
}

/// Refuses (exit 2) Floquet steps too coarse for the kept modes of `model`.
fn check_resolved_steps(
    model: &rotoropt::response::ForwardFlight,
    name: &str,
    option: &str,
    steps: usize,
) -> Result<(), CliError> {
    rotoropt::stability::check_steps(model, steps, false)
        .map_err(|message| CliError::Usage(format!("{name}: {option} {steps}: {message}")))
}

/// [`check_resolved_steps`] from the problem's modes alone, before any trim is paid for
/// (for commands whose analyses run inside the library). Call it after the limits: the
/// modes are the first thing a too-large problem would allocate.
fn check_floquet_steps(
    problem: &Problem,
    name: &str,
    option: &str,
    steps: usize,
) -> Result<(), CliError> {
    let model =
        rotoropt::response::ForwardFlight::new(problem).map_err(|source| CliError::Response {
            file: name.to_string(),
            source,
        })?;
    check_resolved_steps(&model, name, option, steps)
}

/// Runge–Kutta steps a revolution below 16 resolve nothing.
fn check_steps(steps: usize) -> Result<(), CliError> {
    if steps < 16 {
        return Err(CliError::Usage(format!(
            "--steps {steps}: use at least 16 steps a revolution"
        )));
    }
    Ok(())
}

fn run_stability(file: &Path, json: bool, steps: usize) -> Result<(), CliError> {
    let problem = forward_flight_problem(file)?;
    let name = file.display().to_string();
    check_steps(steps)?;
    within_limits(
        &limits::stability(&problem, steps, "--steps", limits::is_hover(&problem)),
        file,
        "the stability analysis",
    )?;
    let analysis = Analysis::run(&problem, &NewtonSettings::default()).map_err(|source| {
        CliError::Response {
            file: name.clone(),
            source,
        }
    })?;
    check_resolved_steps(&analysis.model, &name, "--steps", steps)?;
    warn(&name, &rotoropt::analysis::validity(&analysis));
    let report = rotoropt::stability::stability(&analysis, steps, false);
    if json {
        emit(&serde_json::to_string_pretty(&report).expect("reports serialise"));
        return Ok(());
    }
    emit(&stability_table(&name, &report));
    Ok(())
}

/// The stability report as a table.
fn stability_table(name: &str, report: &rotoropt::stability::Stability) -> String {
    let mut out = format!(
        "{name}: {} — {}\n{:<12} {:>10} {:>12} {:>14}\n",
        report.method,
        if report.stable { "stable" } else { "UNSTABLE" },
        "mode",
        "ω /rev",
        "σ /rev",
        "damping ratio"
    );
    for m in &report.modes {
        out += &format!(
            "{:<12} {:>10.4} {:>12.5} {:>14.5}{}\n",
            format!("{:?} {}", m.kind, m.index).to_lowercase(),
            m.frequency_per_rev,
            m.real_part,
            m.damping_ratio,
            if m.real_part >= 0.0 { "  unstable" } else { "" }
        );
    }
    for note in report.notes() {
        out += &format!("note: {note}\n");
    }
    out
}

/// One design's row in `rotoropt compare`.
#[derive(serde::Serialize)]
struct DesignRow {
    file: String,
    properties: std::collections::BTreeMap<String, Vec<f64>>,
    mass: f64,
    inertia: f64,
    frequencies: std::collections::BTreeMap<String, f64>,
    trim: rotoropt::analysis::TrimReport,
    hub_loads_4p: rotoropt::analysis::Loads,
    /// Damping ratio of each flap, lag and torsion exponent (Floquet, or hover
    /// eigenanalysis), by label.
    damping: std::collections::BTreeMap<String, f64>,
    /// The objective of the first optimisation problem among the files, at this design's
    /// values of its design variables.
    objective: Option<f64>,
    /// That problem's constraints g ≤ 0 at this design, by name.
    constraints: std::collections::BTreeMap<String, f64>,
    /// This design in each flight condition of that problem: hub loads and objective.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    conditions: Vec<rotoropt::optimization::ConditionLoads>,
}

/// Steps a revolution for the Floquet analysis of `compare` (180 resolve the flap, lag
/// and torsion exponents to 1e-5 of the 720-step result).
const COMPARE_FLOQUET_STEPS: usize = 180;

/// A flight condition in a table or a plot, e.g. `μ 0.3, C_W/σ 0.07`.
fn condition_label(c: &rotoropt::optimization::ConditionLoads) -> String {
    format!(
        "μ {}, C_W/σ {}",
        c.advance_ratio, c.weight_coefficient_over_solidity
    )
}

fn run_compare(files: &[PathBuf], json: bool, plots: Option<&Path>) -> Result<(), CliError> {
    use rotoropt::optimization::{RotorProblem, autorotational_inertia, blade_mass};
    use rotoropt::sqp::NlpProblem;
    let problems = files
        .iter()
        .map(|f| forward_flight_problem(f))
        .collect::<Result<Vec<_>, _>>()?;
    let estimate = problems
        .iter()
        .map(|p| {
            limits::stability(
                p,
                COMPARE_FLOQUET_STEPS,
                "(compare's Floquet)",
                limits::is_hover(p),
            )
        })
        .reduce(limits::Estimate::then)
        .expect("clap asks for two files or more");
    within_limits(&estimate, &files[0], "the comparison")?;
    // The objective and constraints are those of the first file with an optimisation
    // section, evaluated at every design's values of its design variables.
    let mut rotor = match problems
        .iter()
        .zip(files)
        .find(|(p, _)| p.optimization.is_some())
    {
        Some((p, f)) => Some((
            RotorProblem::new(p).map_err(|error| match error {
                rotoropt::optimization::SetupError::Input(m) => {
                    CliError::Usage(format!("{}: {m}", f.display()))
                }
                other => CliError::CheckFailed(format!("{}: {other}", f.display())),
            })?,
            rotoropt::optimization::constraint_names(p),
        )),
        None => None,
    };
    let mut rows = Vec::new();
    let bar = indicatif::ProgressBar::new(files.len() as u64);
    for (file, problem) in files.iter().zip(&problems) {
        let name = file.display().to_string();
        bar.set_message(name.clone());
        let analysis = Analysis::run(problem, &NewtonSettings::default()).map_err(|source| {
            CliError::Response {
                file: name.clone(),
                source,
            }
        })?;
        let report = analysis.report();
        warn(&name, &report.warnings);
        let mut damping = std::collections::BTreeMap::new();
        for m in rotoropt::stability::stability(&analysis, COMPARE_FLOQUET_STEPS, false).modes {
            if m.kind != rotoropt::structure::DofKind::Axial {
                damping
                    .entry(format!("{:?} {}", m.kind, m.index).to_lowercase())
                    .or_insert(m.damping_ratio);
            }
        }
        let (mut objective, mut constraints) = (None, std::collections::BTreeMap::new());
        let mut conditions = Vec::new();
        if let Some((rotor, names)) = &mut rotor {
            let n = problem.blade.elements.len();
            if rotor.variables().iter().all(|v| v.element < n) {
                let x: Vec<f64> = rotor
                    .variables()
                    .iter()
                    .map(|v| v.kind.value(&problem.blade.elements[v.element]))
                    .collect();
                let values = rotor
                    .evaluate(&x)
                    .map_err(|e| CliError::Usage(format!("{name}: {e}")))?;
                objective = Some(values.objective);
                constraints = names.iter().cloned().zip(values.inequality).collect();
                conditions = rotor.evaluated_conditions().unwrap_or_default();
            }
        }
        let mut properties = std::collections::BTreeMap::new();
        for p in Property::ALL {
            properties.insert(
                p.name().to_string(),
                problem.blade.elements.iter().map(|e| p.value(e)).collect(),
            );
        }
        rows.push(DesignRow {
            file: name,
            properties,
            mass: blade_mass(problem),
            inertia: autorotational_inertia(problem),
            frequencies: report
                .modes
                .iter()
                .map(|m| (m.name(), m.frequency_per_rev))
                .collect(),
            trim: report.trim,
            hub_loads_4p: report.hub_loads_4p,
            damping,
            objective,
            constraints,
            conditions,
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    if json {
        emit(&serde_json::to_string_pretty(&rows).expect("rows serialise"));
    } else {
        let first = &rows[0];
        let change = |a: f64, b: f64| {
            if a == 0.0 {
                String::new()
            } else {
                format!(" ({:+.1}%)", 100.0 * (b / a - 1.0))
            }
        };
        let mut out = String::new();
        for (k, row) in rows.iter().enumerate() {
            out += &format!("[{k}] {}\n", row.file);
        }
        let mut line = |label: &str, values: Vec<f64>| {
            out += &format!("{label:<24}");
            for (k, v) in values.iter().enumerate() {
                let delta = if k == 0 {
                    String::new()
                } else {
                    change(values[0], *v)
                };
                out += &format!(" {:>12.5e}{:<10}", v, delta);
            }
            out += "\n";
        };
        line("mass", rows.iter().map(|r| r.mass).collect());
        line(
            "autorotational inertia",
            rows.iter().map(|r| r.inertia).collect(),
        );
        for mode in first.frequencies.keys() {
            line(
                &format!("{mode} /rev"),
                rows.iter()
                    .map(|r| r.frequencies.get(mode).copied().unwrap_or(f64::NAN))
                    .collect(),
            );
        }
        line(
            "theta_75 deg",
            rows.iter().map(|r| r.trim.theta_75_deg).collect(),
        );
        line(
            "theta_1c deg",
            rows.iter().map(|r| r.trim.theta_1c_deg).collect(),
        );
        line(
            "theta_1s deg",
            rows.iter().map(|r| r.trim.theta_1s_deg).collect(),
        );
        line(
            "alpha_s deg",
            rows.iter().map(|r| r.trim.alpha_s_deg).collect(),
        );
        for (k, c) in rotoropt::analysis::COMPONENTS.iter().enumerate() {
            line(
                &format!("{c} 4P"),
                rows.iter().map(|r| r.hub_loads_4p.to_array()[k]).collect(),
            );
        }
        for mode in first.damping.keys() {
            line(
                &format!("{mode} damping"),
                rows.iter()
                    .map(|r| r.damping.get(mode).copied().unwrap_or(f64::NAN))
                    .collect(),
            );
        }
        if rows.iter().any(|r| r.objective.is_some()) {
            line(
                "objective",
                rows.iter()
                    .map(|r| r.objective.unwrap_or(f64::NAN))
                    .collect(),
            );
        }
        // Several conditions: each design's objective and loads in each.
        let several = if first.conditions.len() > 1 {
            first.conditions.as_slice()
        } else {
            &[]
        };
        for (k, c) in several.iter().enumerate() {
            let at = condition_label(c);
            let of = |value: &dyn Fn(&rotoropt::optimization::ConditionLoads) -> f64| {
                rows.iter()
                    .map(|r| r.conditions.get(k).map_or(f64::NAN, value))
                    .collect()
            };
            line(&format!("objective at {at}"), of(&|c| c.objective));
            for (j, name) in rotoropt::analysis::COMPONENTS.iter().enumerate() {
                line(
                    &format!("{name} 4P at {at}"),
                    of(&|c| c.hub_loads_4p.to_array()[j]),
                );
            }
        }
        if let Some((_, names)) = &rotor {
            for c in names {
                line(
                    &format!("g: {c}"),
                    rows.iter()
                        .map(|r| r.constraints.get(c).copied().unwrap_or(f64::NAN))
                        .collect(),
                );
            }
        }
        for (name, values) in &first.properties {
            for e in 0..values.len() {
                let all: Vec<f64> = rows
                    .iter()
                    .map(|r| r.properties[name].get(e).copied().unwrap_or(f64::NAN))
                    .collect();
                if all.iter().any(|v| *v != all[0]) {
                    line(&format!("{name}[{e}]"), all);
                }
            }
        }
        emit(&out);
    }
    if let Some(dir) = plots {
        create_dir(dir)?;
        plots::bar_chart(
            &dir.join("hub_loads_4p.svg"),
            &plots::BarChart {
                title: "4P hub loads, fixed frame",
                y_label: "amplitude (m0Ω²R², m0Ω²R³)",
                categories: rotoropt::analysis::COMPONENTS
                    .iter()
                    .map(|c| c.to_string())
                    .collect(),
                series: rows
                    .iter()
                    .enumerate()
                    .map(|(k, r)| {
                        (
                            format!("[{k}] {}", r.file),
                            r.hub_loads_4p.to_array().to_vec(),
                        )
                    })
                    .collect(),
            },
        )?;
        if rows[0].conditions.len() > 1 {
            plots::bar_chart(
                &dir.join("objective_by_condition.svg"),
                &plots::BarChart {
                    title: "objective in each flight condition (1 at the problem's start)",
                    y_label: "Σ w_k (F_k/F_k,first)²",
                    categories: rows[0].conditions.iter().map(condition_label).collect(),
                    series: rows
                        .iter()
                        .enumerate()
                        .map(|(k, r)| {
                            let values = r.conditions.iter().map(|c| c.objective);
                            (format!("[{k}] {}", r.file), values.collect())
                        })
                        .collect(),
                },
            )?;
        }
        // Spanwise distributions of the design properties, one chart each.
        for name in ["nsm", "nsm_offset", "cg_offset", "ei_flap", "ei_lag", "gj"] {
            let n = rows[0].properties[name].len();
            plots::bar_chart(
                &dir.join(format!("{name}.svg")),
                &plots::BarChart {
                    title: &format!("{name} by element"),
                    y_label: name,
                    categories: (0..n).map(|e| format!("element {e}")).collect(),
                    series: rows
                        .iter()
                        .enumerate()
                        .map(|(k, r)| (format!("[{k}] {}", r.file), r.properties[name].clone()))
                        .collect(),
                },
            )?;
        }
        if !json {
            emit(&format!("plots written to {}", dir.display()));
        }
    }
    Ok(())
}

fn run_optimize(
    file: &Path,
    out: &Path,
    resume: bool,
    force: bool,
    gradients: rotoropt::optimization::GradientMethod,
) -> Result<(), CliError> {
    use rotoropt::optimization::{self, RunOptions};
    use rotoropt::sqp::SqpStatus;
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
    let options = RunOptions {
        out: out.to_path_buf(),
        resume,
        force,
        gradients,
    };
    let outcome = optimization::run(&problem, &name, &options, &mut |record| {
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
        return Err(CliError::CheckFailed(format!(
            "{name}: the optimiser stopped without meeting the KKT conditions ({:?}); the last design is in {}",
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
    text += &format!("\nwritten to {}", options.out.display());
    emit(&text);
    let unconverged: Vec<String> = comparison
        .runs
        .iter()
        .filter(|r| !r.status.is_some_and(|s| s.is_converged()))
        .map(|r| r.dir.clone())
        .collect();
    if comparison.converged() == 0 {
        return Err(CliError::CheckFailed(format!(
            "{name}: no start converged; the runs' last designs are in {}",
            options.out.join("start-K").display()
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

fn run_convergence(file: &Path) -> Result<(), CliError> {
    use rotoropt::problem::ModeCounts;
    let base = forward_flight_problem(file)?;
    let name = file.display().to_string();
    let d = &base.discretisation;
    let modes = |flap, lag, torsion, axial| ModeCounts {
        flap,
        lag,
        torsion,
        axial,
    };
    let mut cases: Vec<(String, usize, usize, ModeCounts)> = Vec::new();
    for elements in [3, 4, 6, 8, 12] {
        cases.push((
            "time elements".into(),
            elements,
            d.time_order,
            d.modes.clone(),
        ));
    }
    for order in [2, 3, 5, 6] {
        cases.push((
            "Lagrange order".into(),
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
        cases.push(("modes".into(), d.time_elements, d.time_order, m));
    }
    cases.push(("reference".into(), 12, 6, modes(4, 4, 3, 2)));
    let case_problem = |elements: usize, order: usize, m: &ModeCounts| {
        let mut p = base.clone();
        p.discretisation.time_elements = elements;
        p.discretisation.time_order = order;
        p.discretisation.modes = m.clone();
        p
    };
    let estimate = cases
        .iter()
        .map(|(_, elements, order, m)| limits::analysis(&case_problem(*elements, *order, m)))
        .fold(limits::analysis(&base), limits::Estimate::then);
    within_limits(&estimate, file, "the convergence study")?;
    let progress = indicatif::ProgressBar::new(cases.len() as u64 + 1);
    progress.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {msg}")
            .expect("the template is valid"),
    );
    let run =
        |elements: usize, order: usize, m: &ModeCounts| -> Result<Option<[f64; 6]>, CliError> {
            let p = case_problem(elements, order, m);
            p.validate(&name)?;
            // A discretisation too coarse to converge is a finding of the study, not an
            // error of the command.
            Ok(Analysis::run(&p, &NewtonSettings::default())
                .ok()
                .map(|a| a.report().hub_loads_4p.to_array()))
        };
    progress.set_message("baseline");
    let baseline =
        run(d.time_elements, d.time_order, &d.modes)?.ok_or_else(|| CliError::Response {
            file: name.clone(),
            source: rotoropt::response::ResponseError::NotConverged {
                history: Vec::new(),
            },
        })?;
    progress.inc(1);
    let mut rows = Vec::new();
    for (what, elements, order, m) in &cases {
        progress.set_message(format!("{what}: {elements} × {order}"));
        let started = std::time::Instant::now();
        let loads = run(*elements, *order, m)?;
        rows.push((
            what.clone(),
            *elements,
            *order,
            m.clone(),
            loads,
            started.elapsed(),
        ));
        progress.inc(1);
    }
    progress.finish_and_clear();
    let Some(reference) = rows.last().expect("the reference case is in the list").4 else {
        return Err(CliError::Response {
            file: name,
            source: rotoropt::response::ResponseError::NotConverged {
                history: Vec::new(),
            },
        });
    };
    let mut out = format!(
        "Convergence of the {}P hub loads (fixed frame, ×10⁴), {name}\n\n\
         | varied | time elements × order | modes (flap, lag, torsion, axial) | fx | fy | fz | mx | my | mz | largest change from reference | analysis time |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
        base.rotor.blades
    );
    let change = |v: &[f64; 6]| {
        (0..6)
            .map(|i| (v[i] / reference[i] - 1.0).abs())
            .fold(0.0, f64::max)
    };
    let row =
        |what: &str, e: usize, o: usize, m: &ModeCounts, v: Option<&[f64; 6]>, time: String| {
            let (loads, worst) = match v {
                Some(v) => (
                    v.iter()
                        .map(|x| format!("{:.4}", 1e4 * x))
                        .collect::<Vec<_>>()
                        .join(" | "),
                    format!("{:.2}%", 100.0 * change(v)),
                ),
                None => (["—"; 6].join(" | "), "did not converge".to_string()),
            };
            format!(
                "| {what} | {e} × {o} | {}, {}, {}, {} | {loads} | {worst} | {time} |\n",
                m.flap, m.lag, m.torsion, m.axial
            )
        };
    out += &row(
        "baseline (paper)",
        d.time_elements,
        d.time_order,
        &d.modes,
        Some(&baseline),
        String::new(),
    );
    for (what, e, o, m, v, t) in &rows {
        out += &row(
            what,
            *e,
            *o,
            m,
            v.as_ref(),
            format!("{:.2} s", t.as_secs_f64()),
        );
    }
    emit(&out);
    Ok(())
}

fn write_file(path: &Path, text: &str) -> Result<(), CliError> {
    std::fs::write(path, text).map_err(|source| CliError::Output {
        path: path.display().to_string(),
        source,
    })
}

fn create_dir(dir: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|source| CliError::Output {
        path: dir.display().to_string(),
        source,
    })
}

fn draw_analysis(dir: &Path, analysis: &Analysis) -> Result<(), CliError> {
    create_dir(dir)?;
    let samples: Vec<f64> = (0..=360).map(|k| k as f64).collect();
    let tips: Vec<[f64; 3]> = samples
        .iter()
        .map(|&deg| {
            analysis
                .model
                .tip_response(&analysis.solution.nodal, deg.to_radians())
        })
        .collect();
    for (k, (file, title, label, scale)) in [
        ("tip_flap.svg", "Tip flap response", "w/R", 1.0),
        ("tip_lag.svg", "Tip lag response", "v/R", 1.0),
        (
            "tip_torsion.svg",
            "Tip elastic twist",
            "φ (deg)",
            180.0 / std::f64::consts::PI,
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let points: Vec<(f64, f64)> = samples
            .iter()
            .zip(&tips)
            .map(|(&d, t)| (d, t[k] * scale))
            .collect();
        let (low, high) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                (l.min(p.1), h.max(p.1))
            });
        let pad = 0.1 * (high - low).max(1e-9);
        plots::line_chart(
            &dir.join(file),
            &LineChart {
                title,
                x_label: "azimuth ψ (deg)",
                y_label: label,
                x_range: (0.0, 360.0),
                y_range: (low - pad, high + pad),
                series: vec![Series {
                    label: label.to_string(),
                    points,
                    reference: false,
                }],
            },
        )?;
    }
    // The paper's Fig. 1: harmonics of the radial and vertical root shears and the flap
    // moment in the rotating frame.
    let rotating = &analysis.hub_loads.rotating;
    let pick = |component: usize| {
        rotating
            .iter()
            .filter(|h| h.n > 0)
            .map(|h| h.amplitude()[component])
            .collect()
    };
    plots::root_load_harmonics(
        &dir.join("root_load_harmonics.svg"),
        "Harmonics of the blade root loads, rotating frame",
        &pick,
    )?;
    Ok(())
}

/// Writes a block of output to stdout. A closed pipe (`rotoropt modes … | head`) is not
/// an error of ours, so it is ignored rather than allowed to panic.
/// Says on stderr where a solution lies outside the model's validity (the --json reports
/// carry the same as `warnings`).
fn warn(name: &str, warnings: &[ValidityWarning]) {
    for w in warnings {
        eprintln!("warning: {name}: {}", w.message);
    }
}

fn emit(text: &str) {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    let _ = writeln!(stdout, "{}", text.trim_end_matches('\n'));
}

fn draw_fan(out: &Path, diagram: &modes::FanDiagram) -> Result<(), CliError> {
    let series = plots::fan_series(diagram);
    plots::line_chart(
        out,
        &LineChart {
            title: "Fan diagram: rotating natural frequencies",
            x_label: "rotor speed Ω/Ω₀",
            y_label: "frequency ω/Ω₀",
            x_range: (0.0, 1.2),
            y_range: plots::FAN_FREQUENCY_RANGE,
            series,
        },
    )?;
    Ok(())
}
