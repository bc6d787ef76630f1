//! `rotoropt compare`: designs side by side ([`rotoropt::compare`]), as an aligned table
//! or JSON, with plots.

use std::path::PathBuf;

use rotoropt::compare::{self, CompareError, Comparison};

use super::{CliError, create_dir, emit, forward_flight_problem, warn, within_limits};

/// The arguments of `rotoropt compare`.
#[derive(clap::Args)]
pub struct Args {
    /// Two or more problem files (the first is the reference).
    #[arg(num_args = 2.., required = true)]
    files: Vec<PathBuf>,
    /// Print JSON on stdout: the designs and the table.
    #[arg(long)]
    json: bool,
    /// Write SVG plots comparing the designs here.
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
}

/// Runs `rotoropt compare`.
pub fn run(args: Args) -> Result<(), CliError> {
    let designs = args
        .files
        .iter()
        .map(|f| Ok((f.display().to_string(), forward_flight_problem(f)?)))
        .collect::<Result<Vec<_>, CliError>>()?;
    let problems: Vec<_> = designs.iter().map(|(_, p)| p.clone()).collect();
    let estimate = compare::estimate(&problems).expect("clap asks for two files or more");
    within_limits(&estimate, &args.files[0], "the comparison")?;
    let bar = indicatif::ProgressBar::new(designs.len() as u64);
    let comparison = compare::compare(&designs, &mut |done, file| {
        bar.set_position(done as u64);
        bar.set_message(file.to_string());
    });
    bar.finish_and_clear();
    let comparison = comparison.map_err(|error| match error {
        CompareError::Setup {
            input: true,
            message,
            file,
        } => CliError::Usage(format!("{file}: {message}")),
        CompareError::Setup { .. } => CliError::CheckFailed(error.to_string()),
        CompareError::Response { file, source } => CliError::Response { file, source },
        CompareError::Evaluation { .. } => CliError::Usage(error.to_string()),
    })?;
    for d in &comparison.designs {
        warn(&d.file, &d.warnings);
    }
    if args.json {
        emit(&serde_json::to_string_pretty(&comparison).expect("comparisons serialise"));
    } else {
        emit(&table(&comparison));
    }
    if let Some(dir) = &args.plots {
        create_dir(dir)?;
        comparison.draw(dir)?;
        if !args.json {
            emit(&format!("plots written to {}", dir.display()));
        }
    }
    Ok(())
}

/// The comparison as a plain-text table: the designs numbered, then one line a
/// quantity, its unit, its value at each design and, after every design but the first,
/// its change against the first. Every column is aligned whatever its longest entry.
fn table(comparison: &Comparison) -> String {
    let n = comparison.designs.len();
    let change_header = |k: usize| {
        if n == 2 {
            "change".to_string()
        } else {
            format!("change [{k}]")
        }
    };
    let mut header = vec!["quantity".to_string(), "unit".to_string()];
    for k in 0..n {
        header.push(format!("[{k}]"));
        if k > 0 {
            header.push(change_header(k));
        }
    }
    let mut lines = vec![header];
    for row in &comparison.table {
        let mut cells = vec![row.quantity.clone(), row.unit.clone()];
        for (k, &v) in row.values.iter().enumerate() {
            cells.push(row.notation.format(v));
            if k > 0 {
                cells.push(row.format_change(k));
            }
        }
        lines.push(cells);
    }
    let widths: Vec<usize> = (0..lines[0].len())
        .map(|c| {
            lines
                .iter()
                .map(|l| l[c].chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut out = String::new();
    for (k, d) in comparison.designs.iter().enumerate() {
        out += &format!("[{k}] {}\n", d.file);
    }
    out += "\n";
    for line in &lines {
        let mut text = String::new();
        for (c, (cell, width)) in line.iter().zip(&widths).enumerate() {
            // Names to the left, numbers to the right.
            if c < 2 {
                text += &format!("{cell:<width$}  ");
            } else {
                text += &format!("  {cell:>width$}");
            }
        }
        out += text.trim_end();
        out += "\n";
    }
    out
}
