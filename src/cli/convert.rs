//! `rotoropt convert`: a problem file written as the other kind, SI or non-dimensional,
//! for the same non-dimensional rotor.

use std::path::PathBuf;

use rotoropt::problem::{Problem, Reference};

use super::{CliError, emit, write_file};

/// The arguments of `rotoropt convert`.
#[derive(clap::Args)]
pub struct Args {
    /// The problem file (either kind).
    file: PathBuf,
    /// The kind of file to write: `si` (the rotor, blade and flight sections in SI, for a
    /// rotor of the reference below) or `nondimensional`.
    #[arg(long, value_enum)]
    to: Kind,
    /// Write the file here instead of to stdout.
    #[arg(long, value_name = "PATH")]
    out: Option<PathBuf>,
    /// With --to si: the rotor radius R, m (default: an SI file's own; required for a
    /// non-dimensional file).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    radius_m: Option<f64>,
    /// With --to si: the rotor speed Ω, rad/s (default: an SI file's own).
    #[arg(long, value_name = "RAD_S", allow_negative_numbers = true)]
    rotor_speed_rad_s: Option<f64>,
    /// With --to si: the reference mass per length m0, kg/m (default: an SI file's
    /// own). The air density follows from the Lock number, γ = 3ρacR/m0.
    #[arg(long, value_name = "KG_M", allow_negative_numbers = true)]
    m0_kg_m: Option<f64>,
}

/// The kind of problem file to write.
#[derive(Clone, Copy, clap::ValueEnum)]
enum Kind {
    /// Dimensional, `"units": "si"`.
    Si,
    /// Non-dimensional, as the analysis uses it.
    Nondimensional,
}

/// Runs `rotoropt convert`.
pub fn run(args: Args) -> Result<(), CliError> {
    let loaded = Problem::load_file(&args.file)?;
    let options = [
        ("--radius-m", args.radius_m),
        ("--rotor-speed-rad-s", args.rotor_speed_rad_s),
        ("--m0-kg-m", args.m0_kg_m),
    ];
    let text = match args.to {
        Kind::Nondimensional => {
            if let Some((option, _)) = options.iter().find(|(_, v)| v.is_some()) {
                return Err(CliError::Usage(format!(
                    "{option}: the reference is for --to si only (a non-dimensional file \
                     has none)"
                )));
            }
            loaded.problem.to_json()
        }
        Kind::Si => {
            let reference = reference(&options, loaded.reference, &args.file)?;
            let text = loaded.problem.to_si(&reference).to_json();
            // Never write a file that would be refused: a reference outside the SI
            // file's ranges is named as the written file would name it.
            let written = format!("{} as SI", args.file.display());
            Problem::load_json(&text, &written)?;
            text
        }
    };
    match &args.out {
        Some(path) => write_file(path, &(text + "\n")),
        None => {
            emit(&text);
            Ok(())
        }
    }
}

/// The reference of the SI file to write: each option given, else the file's own.
fn reference(
    options: &[(&str, Option<f64>); 3],
    own: Option<Reference>,
    file: &std::path::Path,
) -> Result<Reference, CliError> {
    let own = own.map(|r| [r.radius_m, r.rotor_speed_rad_s, r.mass_per_length_kg_m]);
    let mut values = [0.0; 3];
    let mut missing = Vec::new();
    for (k, (option, given)) in options.iter().enumerate() {
        match given.or(own.map(|o| o[k])) {
            Some(v) if v > 0.0 && v.is_finite() => values[k] = v,
            Some(v) => {
                return Err(CliError::Usage(format!(
                    "{option} {v}: must be a positive number"
                )));
            }
            None => missing.push(*option),
        }
    }
    if !missing.is_empty() {
        return Err(CliError::Usage(format!(
            "{}: a non-dimensional file has no reference: --to si needs the rotor's \
             --radius-m, --rotor-speed-rad-s and --m0-kg-m (missing {})",
            file.display(),
            missing.join(", ")
        )));
    }
    let [radius_m, rotor_speed_rad_s, mass_per_length_kg_m] = values;
    Ok(Reference {
        radius_m,
        rotor_speed_rad_s,
        mass_per_length_kg_m,
    })
}
