//! `rotoropt schema`: the JSON Schema of the problem file.

use rotoropt::problem::Problem;

use super::CliError;

/// Runs `rotoropt schema`.
pub fn run() -> Result<(), CliError> {
    let schema = schemars::schema_for!(Problem);
    println!(
        "{}",
        serde_json::to_string_pretty(&schema).expect("schema serialises")
    );
    Ok(())
}
