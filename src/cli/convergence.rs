//! `rotoropt convergence`: the 4P hub loads against the time and modal discretisation
//! ([`rotoropt::convergence`]), as a markdown table or JSON.

use std::path::PathBuf;

use rotoropt::convergence::{self, ConvergenceError, ConvergenceRow, ConvergenceStudy};

use super::{CliError, emit, forward_flight_problem, within_limits};

/// The arguments of `rotoropt convergence`.
#[derive(clap::Args)]
pub struct Args {
    /// The problem file.
    file: PathBuf,
    /// Print the study as JSON on stdout instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs `rotoropt convergence`.
pub fn run(args: Args) -> Result<(), CliError> {
    let base = forward_flight_problem(&args.file)?;
    let name = args.file.display().to_string();
    let cases = convergence::cases(&base);
    within_limits(
        &convergence::estimate(&base, &cases),
        &args.file,
        "the convergence study",
    )?;
    let progress = indicatif::ProgressBar::new(cases.len() as u64 + 1);
    progress.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {msg}")
            .expect("the template is valid"),
    );
    let study = convergence::run(&base, &name, &mut |done, next| {
        progress.set_position(done as u64);
        progress.set_message(next.to_string());
    });
    progress.finish_and_clear();
    let study = study.map_err(|error| match error {
        ConvergenceError::Problem(e) => CliError::Problem(e),
        ConvergenceError::Response { file, source } => CliError::Response { file, source },
    })?;
    if args.json {
        emit(&serde_json::to_string_pretty(&study).expect("studies serialise"));
    } else {
        emit(&table(&study));
    }
    Ok(())
}

/// The study as a markdown table, loads ×10⁴.
fn table(study: &ConvergenceStudy) -> String {
    let mut out = format!(
        "Convergence of the {}P hub loads (fixed frame, ×10⁴), {}\n\n\
         | varied | time elements × order | modes (flap, lag, torsion, axial) | fx | fy | fz | mx | my | mz | largest change from reference | analysis time |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
        study.blades, study.file
    );
    for row in std::iter::once(&study.baseline).chain(&study.cases) {
        out += &table_row(row);
    }
    out
}

fn table_row(row: &ConvergenceRow) -> String {
    let (loads, worst) = match (&row.hub_loads_4p, row.largest_change_from_reference) {
        (Some(v), Some(change)) => (
            v.iter()
                .map(|x| format!("{:.4}", 1e4 * x))
                .collect::<Vec<_>>()
                .join(" | "),
            format!("{:.2}%", 100.0 * change),
        ),
        _ => (["—"; 6].join(" | "), "did not converge".to_string()),
    };
    let time = row
        .analysis_seconds
        .map_or_else(String::new, |t| format!("{t:.2} s"));
    let (c, m) = (&row.case, &row.case.modes);
    format!(
        "| {} | {} × {} | {}, {}, {}, {} | {loads} | {worst} | {time} |\n",
        c.varied, c.time_elements, c.time_order, m.flap, m.lag, m.torsion, m.axial
    )
}
