//! `rotoropt reproduce`: regenerates the paper's results and says how its statements
//! compare with ours.

use std::path::PathBuf;

use super::{CliError, emit};

/// The arguments of `rotoropt reproduce`.
#[derive(clap::Args)]
pub struct Args {
    /// Where to write the results.
    #[arg(long, value_name = "DIR", default_value = "results/lim-chopra-1990")]
    out: PathBuf,
}

/// Runs `rotoropt reproduce`.
pub fn run(args: Args) -> Result<(), CliError> {
    let out = args.out.as_path();
    let started = std::time::Instant::now();
    let progress = indicatif::MultiProgress::new();
    let outcome = super::paper::reproduce(out, &progress)?;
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
