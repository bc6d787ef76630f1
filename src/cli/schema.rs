//! `rotoropt schema`: the JSON Schema of the problem file, non-dimensional or SI.

use rotoropt::problem::{Problem, SiProblem};

use super::CliError;

/// The arguments of `rotoropt schema`.
#[derive(clap::Args)]
pub struct Args {
    /// The SI problem file's schema (`"units": "si"`; shipped as
    /// `problems/problem-si.schema.json`) instead of the non-dimensional one
    /// (`problems/problem.schema.json`).
    #[arg(long)]
    si: bool,
}

/// Runs `rotoropt schema`.
pub fn run(args: Args) -> Result<(), CliError> {
    let schema = if args.si {
        schemars::schema_for!(SiProblem)
    } else {
        schemars::schema_for!(Problem)
    };
    println!(
        "{}",
        serde_json::to_string_pretty(&schema).expect("schema serialises")
    );
    Ok(())
}
