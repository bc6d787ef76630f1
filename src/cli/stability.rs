//! `rotoropt stability`: the aeroelastic stability about the trimmed response, as a table
//! or JSON.

use std::path::PathBuf;

use rotoropt::analysis::Analysis;
use rotoropt::limits;
use rotoropt::response::NewtonSettings;

use super::{
    CliError, check_steps, emit, forward_flight_problem, report_error, warn, within_limits,
};

/// The arguments of `rotoropt stability`.
#[derive(clap::Args)]
pub struct Args {
    /// The problem file.
    file: PathBuf,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Runge–Kutta steps a revolution for the Floquet transition matrix.
    #[arg(long, default_value_t = rotoropt::stability::FLOQUET_STEPS)]
    steps: usize,
}

/// Runs `rotoropt stability`.
pub fn run(args: Args) -> Result<(), CliError> {
    let (file, json, steps) = (args.file.as_path(), args.json, args.steps);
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
    let report = rotoropt::reports::stability_report(&analysis, steps)
        .map_err(|e| report_error(&name, Some(steps), e))?;
    warn(&name, &rotoropt::analysis::validity(&analysis));
    if json {
        emit(&serde_json::to_string_pretty(&report).expect("reports serialise"));
        return Ok(());
    }
    emit(&table(&name, &report));
    Ok(())
}

/// The stability report as a table.
pub fn table(name: &str, report: &rotoropt::stability::Stability) -> String {
    let width = if report.modes.iter().any(|m| m.multiblade.is_some()) {
        26
    } else {
        12
    };
    let mut out = format!(
        "{name}: {} — {}\n{:<width$} {:>10} {:>12} {:>14}\n",
        report.method,
        if report.stable { "stable" } else { "UNSTABLE" },
        "mode",
        "ω /rev",
        "σ /rev",
        "damping ratio"
    );
    for m in &report.modes {
        let name = rotoropt::stability::mode_name(m.kind, m.index);
        let name = match &m.multiblade {
            Some(copy) => format!("{name} ({copy})"),
            None => name,
        };
        out += &format!(
            "{:<width$} {:>10.4} {:>12.5} {:>14.5}{}\n",
            name,
            m.frequency_per_rev,
            m.real_part,
            m.damping_ratio,
            if m.real_part >= 0.0 {
                "  unstable"
            } else if m.unresolved {
                "  (below: unresolved)"
            } else {
                ""
            }
        );
    }
    for note in report.notes() {
        out += &format!("note: {note}\n");
    }
    out
}
