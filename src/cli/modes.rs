//! `rotoropt modes`: the coupled rotating natural modes, as a table or JSON, and the fan
//! diagram.

use std::path::PathBuf;

use rotoropt::limits;
use rotoropt::modes::{self, ModeSummary};
use rotoropt::problem::Problem;
use rotoropt::structure::{BladeStructure, Property};

use super::{CliError, emit, within_limits};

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

/// The arguments of `rotoropt modes`.
#[derive(clap::Args)]
pub struct Args {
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
}

/// Runs `rotoropt modes`.
pub fn run(args: Args) -> Result<(), CliError> {
    let (file, json, fan, refine, scale) = (
        args.file.as_path(),
        args.json,
        args.fan.as_deref(),
        args.refine as usize,
        args.scale.as_slice(),
    );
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
        rotoropt::figures::draw_fan(out, &diagram)?;
        if !json {
            emit(&format!("fan diagram written to {}", out.display()));
        }
    }
    Ok(())
}
