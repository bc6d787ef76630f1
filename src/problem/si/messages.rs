//! A refusal of the converted problem put back in the SI file's terms: the field as the
//! file writes it, its value there with its unit, and the non-dimensional value the
//! limit is on (the limits, and why, are those of a non-dimensional file).

use serde_json::Value;

use super::super::units::{Quantity, Reference};
use super::super::{ProblemError, Short};
use super::{ELEMENT_FIELDS, SiProblem, quantity_of};

/// Where a field of the non-dimensional problem comes from in the SI file.
struct Origin {
    /// The SI file's JSON path.
    path: String,
    /// What the SI field converts as (none: a non-dimensional number in both).
    quantity: Option<Quantity>,
    /// What the non-dimensional value is, as the message names it.
    meaning: String,
}

impl Origin {
    /// A field whose non-dimensional value is its SI value over its reference.
    fn scaled(path: String, nondimensional: &str, quantity: Quantity) -> Option<Origin> {
        Some(Origin {
            path,
            quantity: Some(quantity),
            meaning: format!("{nondimensional} in units of {}", quantity.reference_name()),
        })
    }

    /// A field the non-dimensional value is derived from.
    fn derived(path: &str, quantity: Option<Quantity>, meaning: &str) -> Option<Origin> {
        Some(Origin {
            path: path.to_string(),
            quantity,
            meaning: meaning.to_string(),
        })
    }
}

/// `error`, if it names a field of the converted problem that the SI file writes
/// otherwise, renamed to that field, its value the file's with its unit and the
/// non-dimensional value beside the limit. Other errors are returned as they are: their
/// paths (`discretisation.…`, `optimization.…`, `blade.elastic_axis_chord`) are the
/// same in both kinds of file.
pub(super) fn in_si_terms(error: ProblemError, si: &SiProblem, r: &Reference) -> ProblemError {
    let ProblemError::Invalid {
        file,
        path,
        value,
        allowed,
    } = error
    else {
        return error;
    };
    let Some(origin) = origin(&path, si) else {
        return ProblemError::Invalid {
            file,
            path,
            value,
            allowed,
        };
    };
    let written = serde_json::to_value(si).expect("problem types always serialise");
    let with_unit = |v: f64| match origin.quantity {
        Some(q) => format!("{} {}", Short(v), q.si_unit()),
        None => Short(v).to_string(),
    };
    let shown = match lookup(&written, &origin.path).and_then(Value::as_f64) {
        Some(v) => with_unit(v),
        // A total (`elements[*]`): the non-dimensional value converted.
        None => match (value.parse::<f64>(), origin.quantity) {
            (Ok(v), Some(q)) => with_unit(r.to_si(q, v)),
            _ => value.clone(),
        },
    };
    // The non-dimensional value to six digits: it explains the limit, the SI value
    // beside it is the one to find in the file.
    let nondimensional = value
        .parse::<f64>()
        .ok()
        .and_then(|v| format!("{v:.5e}").parse().ok())
        .map_or(value, |v: f64| Short(v).to_string());
    ProblemError::Invalid {
        file,
        path: origin.path,
        value: shown,
        allowed: format!("{} = {nondimensional}: {allowed}", origin.meaning),
    }
}

/// The SI origin of the converted problem's field at `path`, where it differs.
fn origin(path: &str, si: &SiProblem) -> Option<Origin> {
    let (parent, leaf) = path.rsplit_once('.').unwrap_or(("", path));
    let given = |present: bool, yes: &'static str, no: &'static str| if present { yes } else { no };
    match path {
        "rotor.lock_number" => Origin::derived(
            "rotor.air_density_kg_m3",
            Some(Quantity::Density),
            "the Lock number γ = 3ρacR/m0",
        ),
        "rotor.solidity" if si.rotor.solidity.is_none() => Origin::derived(
            "rotor.chord_m",
            Some(Quantity::Length),
            "the solidity N_b c/(πR)",
        ),
        "rotor.chord" => Origin::scaled("rotor.chord_m".into(), "chord", Quantity::Length),
        "rotor.root_cutout" => Origin::scaled(
            "rotor.root_cutout_m".into(),
            "root_cutout",
            Quantity::Length,
        ),
        "rotor.hinge.flap_spring" | "rotor.hinge.lag_spring" => {
            Origin::scaled(format!("{path}_n_m_rad"), leaf, Quantity::HingeSpring)
        }
        "flight.advance_ratio" if si.flight.advance_ratio.is_none() => Origin::derived(
            "flight.flight_speed_m_s",
            Some(Quantity::Speed),
            "the advance ratio μ = V/(ΩR)",
        ),
        "flight.weight_coefficient_over_solidity" => {
            let by_weight = si.flight.gross_weight_n.is_some();
            Origin::derived(
                given(
                    by_weight,
                    "flight.gross_weight_n",
                    "flight.weight_coefficient",
                ),
                by_weight.then_some(Quantity::Force),
                given(by_weight, "C_W/σ = W/(ρπR²(ΩR)²σ)", "C_W/σ"),
            )
        }
        "flight.flat_plate_area" => Origin::scaled(
            "flight.flat_plate_area_m2".into(),
            "flat_plate_area",
            Quantity::DiscArea,
        ),
        "flight.fuselage_cg.x" | "flight.fuselage_cg.y" | "flight.fuselage_cg.below_hub" => {
            Origin::scaled(format!("{path}_m"), leaf, Quantity::Length)
        }
        _ if parent.starts_with("blade.elements[")
            || parent.starts_with("mode_names_from.elements[") =>
        {
            let field = ELEMENT_FIELDS.iter().find(|f| f.nondimensional == leaf)?;
            Origin::scaled(format!("{parent}.{}", field.si), leaf, field.quantity?)
        }
        _ if matches!(leaf, "lower" | "upper" | "scale") => {
            let index: usize = parent
                .strip_prefix("design_variables[")?
                .strip_suffix(']')?
                .parse()
                .ok()?;
            let kind = si.design_variables.get(index)?.kind;
            Origin::scaled(path.to_string(), leaf, quantity_of(kind))
        }
        _ => None,
    }
}

/// The node at a JSON path (`blade.elements[2].ei_lag_n_m2`) of `root`, if it is there
/// (a `[*]` is not).
fn lookup<'a>(root: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('.').try_fold(root, |node, segment| {
        let mut parts = segment.split('[');
        let name = parts.next()?;
        let mut node = if name.is_empty() {
            node
        } else {
            node.get(name)?
        };
        for index in parts {
            node = node.get(index.strip_suffix(']')?.parse::<usize>().ok()?)?;
        }
        Some(node)
    })
}
