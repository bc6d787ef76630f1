//! The `rotoropt` command: parses the command line, runs the command (each in its file
//! of `cli/`, which prints what the library computes) and exits with its status.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cli;

use cli::{CliError, EXIT_STATUS};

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

#[derive(Subcommand)]
enum Command {
    /// Coupled rotating natural modes of the blade.
    #[command(after_help = EXIT_STATUS)]
    Modes(cli::modes::Args),
    /// Trim the rotor in forward flight, find the periodic blade response and the hub
    /// loads.
    #[command(after_help = EXIT_STATUS)]
    Analyze(cli::analyze::Args),
    /// Exact derivatives of the trim, response, frequencies and hub loads with respect to
    /// the problem's design variables.
    #[command(after_help = EXIT_STATUS)]
    Sensitivity(cli::sensitivity::Args),
    /// Minimise the weighted N_b/rev hub loads over the design variables (SQP with
    /// Clarabel QP subproblems), under the problem's optimization section.
    #[command(after_help = EXIT_STATUS)]
    Optimize(cli::optimize::Args),
    /// Designs side by side: design properties, mass, inertia, frequencies, trim and hub
    /// loads, with the change against the first.
    #[command(after_help = EXIT_STATUS)]
    Compare(cli::compare::Args),
    /// Convergence of the 4P hub loads with time elements, Lagrange order and modes
    /// (a markdown table on stdout).
    #[command(after_help = EXIT_STATUS)]
    Convergence(cli::convergence::Args),
    /// Aeroelastic stability about the trimmed periodic response: hover eigenanalysis,
    /// or Floquet theory in forward flight.
    #[command(after_help = EXIT_STATUS)]
    Stability(cli::stability::Args),
    /// A parametric study: one design property varied over a list of values, each case
    /// trimmed, with its hub loads, frequencies and Floquet stability, run in parallel.
    #[command(after_help = EXIT_STATUS)]
    Sweep(cli::sweep::Args),
    /// Join the shards of one study (`sweep --shard K/N`, `optimize --starts M --shard
    /// K/N`, each in its own --out) into what one process writes; refuses (exit 2)
    /// shards of different studies, and missing or duplicated slices.
    #[command(after_help = EXIT_STATUS)]
    Merge(cli::merge::Args),
    /// Regenerate every result of Lim & Chopra (1990) — each figure as CSV/JSON and SVG —
    /// and REPORT.md, which puts each of the paper's statements beside our number.
    ///
    /// It costs about 2 minutes of wall time on a 2-core machine and uses every core (the
    /// optimisation on one thread, the 66 sweep cases with their Floquet analyses and the
    /// derivatives on the rest); it writes about 40 files.
    #[command(after_help = EXIT_STATUS)]
    Reproduce(cli::reproduce::Args),
    /// Write a problem file as the other kind: SI (dimensional, for a rotor of a given
    /// radius, speed and reference mass per length) or non-dimensional.
    #[command(after_help = EXIT_STATUS)]
    Convert(cli::convert::Args),
    /// Print the JSON Schema of the problem file (`--si`: of the SI problem file).
    Schema(cli::schema::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = limits_from(&cli).and_then(|limits| {
        cli::LIMITS.set(limits).expect("the limits are set once");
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
        Command::Modes(args) => cli::modes::run(args),
        Command::Analyze(args) => cli::analyze::run(args),
        Command::Sensitivity(args) => cli::sensitivity::run(args),
        Command::Optimize(args) => cli::optimize::run(args),
        Command::Compare(args) => cli::compare::run(args),
        Command::Convergence(args) => cli::convergence::run(args),
        Command::Stability(args) => cli::stability::run(args),
        Command::Sweep(args) => cli::sweep::run(args),
        Command::Merge(args) => cli::merge::run(args),
        Command::Reproduce(args) => cli::reproduce::run(args),
        Command::Convert(args) => cli::convert::run(args),
        Command::Schema(args) => cli::schema::run(args),
    }
}
