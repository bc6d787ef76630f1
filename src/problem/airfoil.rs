//! Airfoil tables in the problem file: the C81 files they may come from (read into the
//! problem as it is loaded) and the checks of a table's grid and values.
//!
//! C81 is the table format rotorcraft codes exchange: a header of the airfoil's name in
//! 30 characters and six two-digit counts (Mach numbers and angles of attack for c_l,
//! then for c_d, then for c_m), then for each coefficient a line of Mach numbers (7
//! blank columns, then up to nine 7-character fields, continued on further lines
//! likewise) and for each angle of attack a line of the angle and up to nine values,
//! continued on lines of 7 blank columns and up to nine values. Fields are fixed
//! 7-character columns (`A30,6I2`, `7X,9F7.0`, `10F7.0/(7X,9F7.0)`), so numbers may run
//! together and are read by column, never split at blanks.

use std::path::{Path, PathBuf};

use super::validation::Checker;
use super::{Airfoil, AirfoilTable, CoefficientTable, ProblemError, Short};

/// The width of a C81 field.
const FIELD: usize = 7;
/// The values on one C81 line (after the angle or the 7 blank columns).
const PER_LINE: usize = 9;
/// The width of the C81 name.
const NAME: usize = 30;

/// The path of a table's C81 file: as given if absolute, else from the directory of the
/// problem file `file`.
fn c81_path(file: &str, given: &str) -> PathBuf {
    let given = Path::new(given);
    if given.is_absolute() {
        return given.to_path_buf();
    }
    Path::new(file)
        .parent()
        .map_or_else(|| given.to_path_buf(), |dir| dir.join(given))
}

/// Reads a table's C81 file into the table (its `c81` field then gone), so that the
/// problem carries its table wherever it goes: a run directory, a shard, a sweep case.
pub(super) fn resolve(airfoil: &mut Airfoil, file: &str) -> Result<(), ProblemError> {
    let Some(table) = &mut airfoil.table else {
        return Ok(());
    };
    let Some(given) = table.c81.clone() else {
        return Ok(());
    };
    let invalid = |allowed: String| ProblemError::Invalid {
        file: file.to_string(),
        path: "airfoil.table.c81".to_string(),
        value: format!("{given:?}"),
        allowed,
    };
    if table.lift.is_some() || table.drag.is_some() || table.moment.is_some() {
        return Err(invalid(
            "give the table either as a C81 file or inline (lift, drag, moment), not both"
                .to_string(),
        ));
    }
    let path = c81_path(file, &given);
    let text = std::fs::read(&path).map_err(|error| {
        invalid(format!(
            "cannot read the C81 file {}: {error}",
            path.display()
        ))
    })?;
    let text = String::from_utf8_lossy(&text);
    let read = parse_c81(&text)
        .map_err(|(line, what)| invalid(format!("{}:{line}: {what}", path.display())))?;
    if table.name.is_empty() {
        table.name = read.name;
    }
    table.c81 = None;
    table.lift = read.lift;
    table.drag = read.drag;
    table.moment = read.moment;
    Ok(())
}

/// A C81 file's table, or the line (1-based) and what is wrong there.
pub(crate) fn parse_c81(text: &str) -> Result<AirfoilTable, (usize, String)> {
    let lines: Vec<&str> = text.lines().collect();
    let header = lines.first().ok_or((1, "the file is empty".to_string()))?;
    let name: String = header.chars().take(NAME).collect();
    let rest: String = header.chars().skip(NAME).collect();
    let counts = header_counts(&rest).ok_or_else(|| {
        (
            1,
            format!(
                "expected the name in columns 1-30 and six counts (Mach numbers and \
                 angles for c_l, c_d, c_m) in two-digit fields after it, found {rest:?}"
            ),
        )
    })?;
    let mut at = 1;
    let mut coefficient = |which: &str, machs: usize, angles: usize| {
        read_coefficient(&lines, &mut at, machs, angles)
            .map_err(|(line, what)| (line, format!("{which} table: {what}")))
    };
    let lift = coefficient("c_l", counts[0], counts[1])?;
    let drag = coefficient("c_d", counts[2], counts[3])?;
    let moment = coefficient("c_m", counts[4], counts[5])?;
    Ok(AirfoilTable {
        c81: None,
        name: name.trim().to_string(),
        lift: Some(lift),
        drag: Some(drag),
        moment: Some(moment),
    })
}

/// The six counts of a C81 header after the name: in two-digit fields (`6I2`), or, as
/// some writers widen them, six integers apart by blanks.
fn header_counts(rest: &str) -> Option<[usize; 6]> {
    let chars: Vec<char> = rest.chars().collect();
    let fixed: Option<Vec<usize>> = (chars.len() >= 12)
        .then(|| {
            (0..6)
                .map(|k| {
                    let field: String = chars[2 * k..2 * k + 2].iter().collect();
                    field.trim().parse().ok()
                })
                .collect()
        })
        .flatten();
    let counts = match fixed {
        Some(c) if chars[12..].iter().all(|c| c.is_whitespace()) => c,
        _ => rest
            .split_whitespace()
            .map(|t| t.parse().ok())
            .collect::<Option<Vec<usize>>>()?,
    };
    <[usize; 6]>::try_from(counts).ok()
}

/// The 7-character field `k` (0-based) of a line, as a number.
fn field(line: &str, number: usize, k: usize) -> Result<f64, (usize, String)> {
    let chars: Vec<char> = line.chars().collect();
    let (start, end) = (k * FIELD, (k + 1) * FIELD);
    if chars.len() <= start {
        return Err((
            number,
            format!(
                "the line has {} characters: expected a number in columns {}-{end}",
                chars.len(),
                start + 1
            ),
        ));
    }
    let text: String = chars[start..end.min(chars.len())].iter().collect();
    // Fortran writes a D exponent as well as an E.
    let value = text.trim().replace(['D', 'd'], "E");
    value.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or((
        number,
        format!(
            "columns {}-{end} hold {text:?}, not a number (C81 fields are 7 columns wide)",
            start + 1
        ),
    ))
}

/// Reads `count` values from line `at` on: fields `first..` of the first line, fields
/// 1..10 of each continuation line (nine a line).
fn read_values(
    lines: &[&str],
    at: &mut usize,
    count: usize,
    first: usize,
) -> Result<Vec<f64>, (usize, String)> {
    let mut values = Vec::with_capacity(count);
    let mut k = first;
    while values.len() < count {
        let line = lines
            .get(*at)
            .ok_or((*at + 1, "the file ends before the table does".to_string()))?;
        values.push(field(line, *at + 1, k)?);
        k += 1;
        if k == first + PER_LINE && values.len() < count {
            *at += 1;
            k = 1;
        }
    }
    *at += 1;
    Ok(values)
}

/// One coefficient's block: the Mach numbers, then a row for each angle of attack.
fn read_coefficient(
    lines: &[&str],
    at: &mut usize,
    machs: usize,
    angles: usize,
) -> Result<CoefficientTable, (usize, String)> {
    if machs == 0 || angles == 0 {
        return Err((
            1,
            format!("{machs} Mach numbers and {angles} angles: each must be at least 1"),
        ));
    }
    let mach = read_values(lines, at, machs, 1)?;
    let mut alpha_deg = Vec::with_capacity(angles);
    let mut values = Vec::with_capacity(angles);
    for _ in 0..angles {
        let line = lines
            .get(*at)
            .ok_or((*at + 1, "the file ends before the table does".to_string()))?;
        alpha_deg.push(field(line, *at + 1, 0)?);
        values.push(read_values(lines, at, machs, 1)?);
    }
    Ok(CoefficientTable {
        mach,
        alpha_deg,
        values,
    })
}

/// A number in a 7-character field, with as many decimals as fit.
#[cfg(test)]
fn seven(value: f64) -> String {
    (0..=5)
        .rev()
        .map(|decimals| format!("{value:>7.decimals$}"))
        .find(|text| text.len() <= FIELD)
        .unwrap_or_else(|| format!("{value:>7.0e}"))
}

/// The table as a C81 file (the counts must fit two digits: at most 99); what the
/// shipped table's test writes.
#[cfg(test)]
pub(crate) fn write_c81(table: &AirfoilTable) -> String {
    let parts = [&table.lift, &table.drag, &table.moment].map(|t| {
        t.as_ref()
            .expect("a written table has all three coefficients")
    });
    let mut out = format!("{:<30}", table.name.chars().take(NAME).collect::<String>());
    for part in parts {
        out.push_str(&format!(
            "{:>2}{:>2}",
            part.mach.len(),
            part.alpha_deg.len()
        ));
    }
    out.push('\n');
    let write_row = |out: &mut String, lead: String, values: &[f64]| {
        for (k, chunk) in values.chunks(PER_LINE).enumerate() {
            out.push_str(if k == 0 { &lead } else { "       " });
            for v in chunk {
                out.push_str(&seven(*v));
            }
            out.push('\n');
        }
    };
    for part in parts {
        write_row(&mut out, " ".repeat(FIELD), &part.mach);
        for (alpha, row) in part.alpha_deg.iter().zip(&part.values) {
            write_row(&mut out, seven(*alpha), row);
        }
    }
    out
}

/// Checks an airfoil table: read in (no C81 path left), all three coefficients, each
/// with increasing Mach numbers in [0, 2] and at least two increasing angles, a row of
/// finite values for each angle and a value in each row for each Mach number; and the
/// tip Mach number the table needs.
pub(super) fn validate_table(
    check: &Checker,
    table: &AirfoilTable,
    tip_mach: Option<f64>,
) -> Result<(), ProblemError> {
    if let Some(c81) = &table.c81 {
        return Err(check.invalid(
            "airfoil.table.c81",
            format!("{c81:?}"),
            "a C81 file is read as the problem file is loaded (Problem::from_file or \
             from_json); this problem was not"
                .to_string(),
        ));
    }
    match tip_mach {
        None => {
            return Err(check.invalid(
                "rotor.tip_mach",
                "absent",
                "an airfoil table needs the tip Mach number ΩR/a (an SI file: \
                 rotor.speed_of_sound_m_s or rotor.tip_mach), for each section's Mach \
                 number"
                    .to_string(),
            ));
        }
        Some(m) if !(m > 0.0 && m < 1.0) => {
            return Err(check.invalid(
                "rotor.tip_mach",
                Short(m),
                "must lie in (0, 1): a rotor tip is subsonic in hover".to_string(),
            ));
        }
        Some(_) => {}
    }
    for (name, part) in [
        ("lift", &table.lift),
        ("drag", &table.drag),
        ("moment", &table.moment),
    ] {
        let path = format!("airfoil.table.{name}");
        let Some(part) = part else {
            return Err(check.invalid(
                &path,
                "absent",
                "a table needs lift, drag and moment (or a C81 file in airfoil.table.c81)"
                    .to_string(),
            ));
        };
        increasing(check, &format!("{path}.mach"), &part.mach, 1, (0.0, 2.0))?;
        increasing(
            check,
            &format!("{path}.alpha_deg"),
            &part.alpha_deg,
            2,
            (-360.0, 360.0),
        )?;
        if part.values.len() != part.alpha_deg.len() {
            return Err(check.invalid(
                &format!("{path}.values"),
                format!("{} rows", part.values.len()),
                format!(
                    "must have a row for each of the {} angles in {path}.alpha_deg",
                    part.alpha_deg.len()
                ),
            ));
        }
        for (i, row) in part.values.iter().enumerate() {
            let at = format!("{path}.values[{i}]");
            if row.len() != part.mach.len() {
                return Err(check.invalid(
                    &at,
                    format!("{} values", row.len()),
                    format!(
                        "must have a value for each of the {} Mach numbers in {path}.mach",
                        part.mach.len()
                    ),
                ));
            }
            if let Some(j) = row.iter().position(|v| !v.is_finite() || v.abs() > 100.0) {
                return Err(check.invalid(
                    &format!("{at}[{j}]"),
                    Short(row[j]),
                    "must be finite and at most 100 in size (a section coefficient)".to_string(),
                ));
            }
        }
    }
    Ok(())
}

/// Knots: at least `fewest`, finite, within `range`, strictly increasing.
fn increasing(
    check: &Checker,
    path: &str,
    knots: &[f64],
    fewest: usize,
    range: (f64, f64),
) -> Result<(), ProblemError> {
    if knots.len() < fewest {
        return Err(check.invalid(
            path,
            format!("{} values", knots.len()),
            format!("must have at least {fewest}"),
        ));
    }
    for (i, &k) in knots.iter().enumerate() {
        if !(range.0..=range.1).contains(&k) {
            return Err(check.invalid(
                &format!("{path}[{i}]"),
                Short(k),
                format!("must lie in [{}, {}]", Short(range.0), Short(range.1)),
            ));
        }
        if i > 0 && k <= knots[i - 1] {
            return Err(check.invalid(
                &format!("{path}[{i}]"),
                Short(k),
                format!(
                    "must be greater than the one before it, {}: the knots of the \
                     spline increase strictly",
                    Short(knots[i - 1])
                ),
            ));
        }
    }
    Ok(())
}
