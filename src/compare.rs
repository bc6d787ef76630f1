//! Designs side by side: each design's section properties, mass, inertia, frequencies,
//! trim, N_b/rev hub loads and Floquet damping, and the objective and constraints of the
//! first optimisation problem among them evaluated at every design, with the change of
//! each against the first design.
//!
//! [`compare`] analyses the designs and returns a [`Comparison`]: the designs as they are
//! ([`Design`]) and the table a person reads ([`Row`]s), each row with the notation its
//! quantity is read in and whether its change is a percentage or a difference.
//! `rotoropt compare` prints the table and serialises the whole with `--json`.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use crate::analysis::{Analysis, COMPONENTS, Loads, TrimReport, ValidityWarning};
use crate::limits;
use crate::optimization::{
    ConditionLoads, RotorProblem, SetupError, autorotational_inertia, blade_mass, constraint_names,
};
use crate::plots::{self, PlotError};
use crate::problem::Problem;
use crate::response::{NewtonSettings, ResponseError};
use crate::sqp::NlpProblem;
use crate::structure::{DofKind, Property};

/// Steps a revolution of the Floquet analysis of each design (180 resolve the flap, lag
/// and torsion exponents to 1e-5 of the 720-step result).
pub const FLOQUET_STEPS: usize = 180;

/// One design as analysed.
#[derive(Debug, Clone, Serialize)]
pub struct Design {
    /// The problem file.
    pub file: String,
    /// Every section property of every element, by property name.
    pub properties: BTreeMap<String, Vec<f64>>,
    /// Blade mass /m0R.
    pub mass: f64,
    /// Autorotational inertia /m0R³.
    pub inertia: f64,
    /// Rotating natural frequencies /rev, by mode name.
    pub frequencies: BTreeMap<String, f64>,
    /// The trim.
    pub trim: TrimReport,
    /// Fixed-frame N_b/rev hub loads.
    pub hub_loads_4p: Loads,
    /// Damping ratio of each flap, lag and torsion exponent (Floquet, or hover
    /// eigenanalysis), by label.
    pub damping: BTreeMap<String, f64>,
    /// The objective of the first optimisation problem among the files, at this design's
    /// values of its design variables.
    pub objective: Option<f64>,
    /// That problem's constraints g ≤ 0 at this design, by name.
    pub constraints: BTreeMap<String, f64>,
    /// This design in each flight condition of that problem: hub loads and objective.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub conditions: Vec<ConditionLoads>,
    /// Where the design's trimmed solution lies outside the model's validity.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<ValidityWarning>,
}

/// How a row's numbers are written: the notation its quantity is usually read in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Notation {
    /// Fixed point with this many decimals (frequencies 4.2000 /rev, angles 8.340°).
    Fixed {
        /// Decimals after the point.
        decimals: usize,
    },
    /// Scientific with this many decimals of the mantissa (hub loads 5.488e-4).
    Scientific {
        /// Decimals of the mantissa.
        decimals: usize,
    },
}

impl Notation {
    /// `value` in this notation; a missing value (NaN) as "—", and a value that rounds
    /// to zero without a sign (an active constraint at -1e-10 reads 0.00000).
    pub fn format(self, value: f64) -> String {
        let text = match (self, value.is_nan()) {
            (_, true) => return "—".to_string(),
            (Notation::Fixed { decimals }, false) => format!("{value:.decimals$}"),
            (Notation::Scientific { decimals }, false) => format!("{value:.decimals$e}"),
        };
        match text.strip_prefix('-') {
            Some(unsigned) if unsigned.parse::<f64>() == Ok(0.0) => unsigned.to_string(),
            _ => text,
        }
    }

    /// A change of `difference`, signed, in this notation.
    pub(crate) fn format_difference(self, difference: f64) -> String {
        match self {
            Notation::Fixed { decimals } => format!("{difference:+.decimals$}"),
            Notation::Scientific { decimals } => format!("{difference:+.decimals$e}"),
        }
    }

    /// Fixed point with enough decimals for `digits` significant digits of the largest
    /// of `values` (section properties, whose scales differ by decades from one property
    /// to the next: 0.0108 for EI flap, 200 for EA).
    fn significant(values: &[f64], digits: i32) -> Notation {
        let largest = values
            .iter()
            .filter(|v| v.is_finite())
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        let decimals = if largest > 0.0 {
            (digits - 1 - largest.log10().floor() as i32).clamp(0, 9)
        } else {
            digits - 1
        };
        Notation::Fixed {
            decimals: decimals as usize,
        }
    }
}

/// How a row's change against the first design is given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Change {
    /// Percent of the first design's value: quantities with a scale of their own
    /// (mass, frequencies, loads, the objective, stiffnesses).
    Percent,
    /// The difference, in the row's notation: quantities near or through zero, whose
    /// percentage would say nothing (constraints g, trim angles, damping ratios,
    /// offsets, added masses).
    Difference,
}

/// One row of the table: a quantity at every design.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// What the row is, e.g. "torsion 1 frequency" or "g: mass ≤ 1.1 × start".
    pub quantity: String,
    /// Its unit ("" for a ratio or a constraint).
    pub unit: String,
    /// How its numbers are written.
    pub notation: Notation,
    /// How its change is given.
    pub change: Change,
    /// Its value at each design, in the order of the designs (NaN, `null` in JSON,
    /// where a design has no such quantity).
    pub values: Vec<f64>,
    /// The change of each design against the first (the first's `None`), in percent or
    /// as a difference as `change` says; `None` where it is undefined (a percentage of
    /// zero, a value missing).
    pub changes: Vec<Option<f64>>,
}

impl Row {
    fn new(
        quantity: impl Into<String>,
        unit: &str,
        notation: Notation,
        change: Change,
        values: Vec<f64>,
    ) -> Row {
        let first = values[0];
        let changes = values
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                let d = match change {
                    Change::Percent if first == 0.0 => return None,
                    Change::Percent => 100.0 * (v / first - 1.0),
                    Change::Difference => v - first,
                };
                (k > 0 && d.is_finite()).then_some(d)
            })
            .collect();
        Row {
            quantity: quantity.into(),
            unit: unit.to_string(),
            notation,
            change,
            values,
            changes,
        }
    }

    /// The change of design `k` as printed: "+10.0%" or "+0.01234"; "" where undefined.
    pub fn format_change(&self, k: usize) -> String {
        match (self.changes.get(k).copied().flatten(), self.change) {
            (None, _) => String::new(),
            (Some(p), Change::Percent) => format!("{p:+.1}%"),
            (Some(d), Change::Difference) => self.notation.format_difference(d),
        }
    }
}

/// The designs and their table.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// Each design, the reference first.
    pub designs: Vec<Design>,
    /// The table, row by row.
    pub table: Vec<Row>,
}

/// What stops a comparison; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// The optimisation problem of a file cannot be set up (`input`: as given; otherwise
    /// its start does not trim).
    #[error("{file}: {message}")]
    Setup {
        /// The file.
        file: String,
        /// Why.
        message: String,
        /// Whether the input is at fault.
        input: bool,
    },
    /// A design does not trim.
    #[error("{file}: {source}")]
    Response {
        /// The file.
        file: String,
        /// Why.
        source: ResponseError,
    },
    /// The objective or the constraints cannot be evaluated at a design.
    #[error("{file}: {message}")]
    Evaluation {
        /// The file.
        file: String,
        /// Why.
        message: String,
    },
}

/// The work and memory of comparing `problems`: a trimmed analysis and a Floquet analysis
/// of each.
pub fn estimate(problems: &[Problem]) -> Option<limits::Estimate> {
    problems
        .iter()
        .map(|p| limits::stability(p, FLOQUET_STEPS, "(compare's Floquet)", limits::is_hover(p)))
        .reduce(limits::Estimate::then)
}

/// A flight condition in a table or a plot, e.g. `μ 0.3, C_W/σ 0.07`.
pub(crate) fn condition_label(c: &ConditionLoads) -> String {
    format!(
        "μ {}, C_W/σ {}",
        c.advance_ratio, c.weight_coefficient_over_solidity
    )
}

/// Analyses each design (file name, problem), the first the reference.
/// `progress(done, file)` is called before each design with the number done, and once
/// at the end with an empty name.
pub fn compare(
    designs: &[(String, Problem)],
    progress: &mut dyn FnMut(usize, &str),
) -> Result<Comparison, CompareError> {
    // The objective and constraints are those of the first file with an optimisation
    // section, evaluated at every design's values of its design variables.
    let mut rotor = match designs.iter().find(|(_, p)| p.optimization.is_some()) {
        Some((file, p)) => Some((
            RotorProblem::new(p).map_err(|error| CompareError::Setup {
                file: file.clone(),
                input: matches!(error, SetupError::Input(_)),
                message: error.to_string(),
            })?,
            constraint_names(p),
        )),
        None => None,
    };
    let mut analysed = Vec::new();
    for (k, (file, problem)) in designs.iter().enumerate() {
        progress(k, file);
        analysed.push(design(file, problem, rotor.as_mut())?);
    }
    progress(designs.len(), "");
    let names = rotor.map(|(_, names)| names).unwrap_or_default();
    Ok(Comparison {
        table: table(&analysed, &names),
        designs: analysed,
    })
}

/// One design analysed, and evaluated in `rotor`'s optimisation problem if its design
/// variables are elements the design has.
fn design(
    file: &str,
    problem: &Problem,
    rotor: Option<&mut (RotorProblem, Vec<String>)>,
) -> Result<Design, CompareError> {
    let analysis = Analysis::run(problem, &NewtonSettings::default()).map_err(|source| {
        CompareError::Response {
            file: file.to_string(),
            source,
        }
    })?;
    let report = analysis.report();
    let mut damping = BTreeMap::new();
    for m in crate::stability::stability(
        &analysis,
        FLOQUET_STEPS,
        crate::stability::InHover::Eigenanalysis,
    )
    .modes
    {
        if m.kind != DofKind::Axial {
            damping
                .entry(crate::modes::mode_name(m.kind, m.index))
                .or_insert(m.damping_ratio);
        }
    }
    let (mut objective, mut constraints, mut conditions) = (None, BTreeMap::new(), Vec::new());
    if let Some((rotor, names)) = rotor {
        let n = problem.blade.elements.len();
        if rotor.variables().iter().all(|v| v.element < n) {
            let x: Vec<f64> = rotor.variables().iter().map(|v| v.get(problem)).collect();
            let values = rotor.evaluate(&x).map_err(|e| CompareError::Evaluation {
                file: file.to_string(),
                message: e.to_string(),
            })?;
            objective = Some(values.objective);
            constraints = names.iter().cloned().zip(values.inequality).collect();
            conditions = rotor.evaluated_conditions().unwrap_or_default();
        }
    }
    let properties = Property::ALL
        .iter()
        .map(|p| {
            let values = problem.blade.elements.iter().map(|e| p.value(e)).collect();
            (p.name().to_string(), values)
        })
        .collect();
    Ok(Design {
        file: file.to_string(),
        properties,
        mass: blade_mass(problem),
        inertia: autorotational_inertia(problem),
        frequencies: report
            .modes
            .iter()
            .map(|m| (m.name(), m.frequency_per_rev))
            .collect(),
        trim: report.trim,
        hub_loads_4p: report.hub_loads_4p,
        damping,
        objective,
        constraints,
        conditions,
        warnings: report.warnings,
    })
}

/// The unit of hub load component `k` (forces, then moments).
fn load_unit(k: usize) -> &'static str {
    if k < 3 { "m0Ω²R²" } else { "m0Ω²R³" }
}

/// The table of `designs`, whose constraints are named `constraints`: mass and inertia,
/// frequencies, trim, loads, damping, objective (and each condition's), constraints, then
/// the section properties where any design differs from the first.
fn table(designs: &[Design], constraints: &[String]) -> Vec<Row> {
    use Change::{Difference, Percent};
    const RATIO: Notation = Notation::Fixed { decimals: 4 };
    const FREQUENCY: Notation = Notation::Fixed { decimals: 4 };
    const ANGLE: Notation = Notation::Fixed { decimals: 3 };
    const LOAD: Notation = Notation::Scientific { decimals: 3 };
    const DAMPING: Notation = Notation::Fixed { decimals: 5 };
    const OBJECTIVE: Notation = Notation::Fixed { decimals: 6 };
    const CONSTRAINT: Notation = Notation::Fixed { decimals: 5 };
    let each = |value: &dyn Fn(&Design) -> f64| designs.iter().map(value).collect::<Vec<_>>();
    let lookup = |map: &BTreeMap<String, f64>, key: &str| map.get(key).copied().unwrap_or(f64::NAN);
    let first = &designs[0];
    let mut rows = vec![
        Row::new("mass", "m0R", RATIO, Percent, each(&|d| d.mass)),
        Row::new(
            "autorotational inertia",
            "m0R³",
            RATIO,
            Percent,
            each(&|d| d.inertia),
        ),
    ];
    for mode in first.frequencies.keys() {
        let values = each(&|d| lookup(&d.frequencies, mode));
        rows.push(Row::new(
            format!("{mode} frequency"),
            "/rev",
            FREQUENCY,
            Percent,
            values,
        ));
    }
    type Angle = fn(&TrimReport) -> f64;
    let trim: [(&str, Angle); 4] = [
        ("θ_0.75", |t| t.theta_75_deg),
        ("θ_1c", |t| t.theta_1c_deg),
        ("θ_1s", |t| t.theta_1s_deg),
        ("α_s", |t| t.alpha_s_deg),
    ];
    for (name, angle) in trim {
        rows.push(Row::new(
            name,
            "deg",
            ANGLE,
            Difference,
            each(&|d| angle(&d.trim)),
        ));
    }
    for (k, c) in COMPONENTS.iter().enumerate() {
        let values = each(&|d| d.hub_loads_4p.to_array()[k]);
        rows.push(Row::new(
            format!("{c} 4P"),
            load_unit(k),
            LOAD,
            Percent,
            values,
        ));
    }
    for mode in first.damping.keys() {
        let values = each(&|d| lookup(&d.damping, mode));
        rows.push(Row::new(
            format!("{mode} damping ratio"),
            "",
            DAMPING,
            Difference,
            values,
        ));
    }
    if designs.iter().any(|d| d.objective.is_some()) {
        let values = each(&|d| d.objective.unwrap_or(f64::NAN));
        rows.push(Row::new("objective", "", OBJECTIVE, Percent, values));
    }
    // Several conditions: each design's objective and loads in each.
    if first.conditions.len() > 1 {
        for (k, c) in first.conditions.iter().enumerate() {
            let at = condition_label(c);
            let of = |value: &dyn Fn(&ConditionLoads) -> f64| {
                each(&|d| d.conditions.get(k).map_or(f64::NAN, value))
            };
            rows.push(Row::new(
                format!("objective at {at}"),
                "",
                OBJECTIVE,
                Percent,
                of(&|c| c.objective),
            ));
            for (j, name) in COMPONENTS.iter().enumerate() {
                rows.push(Row::new(
                    format!("{name} 4P at {at}"),
                    load_unit(j),
                    LOAD,
                    Percent,
                    of(&|c| c.hub_loads_4p.to_array()[j]),
                ));
            }
        }
    }
    for c in constraints {
        let values = each(&|d| lookup(&d.constraints, c));
        rows.push(Row::new(
            format!("g: {c}"),
            "",
            CONSTRAINT,
            Difference,
            values,
        ));
    }
    for (name, values) in &first.properties {
        // Offsets pass through zero and the added masses start from it: differences.
        let change = match Property::from_name(name) {
            Some(Property::CgOffset | Property::TensionOffset | Property::NsmOffset)
            | Some(Property::Nsm) => Difference,
            _ => Percent,
        };
        // One notation for the property, so that its elements' points line up.
        let every: Vec<f64> = designs
            .iter()
            .flat_map(|d| d.properties[name].iter().copied())
            .collect();
        let notation = Notation::significant(&every, 4);
        for e in 0..values.len() {
            let all = each(&|d| d.properties[name].get(e).copied().unwrap_or(f64::NAN));
            if all.iter().any(|v| *v != all[0]) {
                rows.push(Row::new(format!("{name}[{e}]"), "", notation, change, all));
            }
        }
    }
    rows
}

impl Comparison {
    /// Bar charts in `dir` (which must exist): the 4P hub loads of every design, the
    /// objective in each flight condition (with several), and the spanwise distribution
    /// of each design-variable property in which some design differs from the first.
    pub fn draw(&self, dir: &Path) -> Result<(), PlotError> {
        let series = |value: &dyn Fn(&Design) -> Vec<f64>| {
            self.designs
                .iter()
                .enumerate()
                .map(|(k, d)| (format!("[{k}] {}", d.file), value(d)))
                .collect()
        };
        plots::bar_chart(
            &dir.join("hub_loads_4p.svg"),
            &plots::BarChart {
                title: "4P hub loads, fixed frame",
                y_label: "amplitude (m0Ω²R², m0Ω²R³)",
                categories: COMPONENTS.iter().map(|c| c.to_string()).collect(),
                series: series(&|d| d.hub_loads_4p.to_array().to_vec()),
            },
        )?;
        let first = &self.designs[0];
        if first.conditions.len() > 1 {
            plots::bar_chart(
                &dir.join("objective_by_condition.svg"),
                &plots::BarChart {
                    title: "objective in each flight condition (1 at the problem's start)",
                    y_label: "Σ w_k (F_k/F_k,first)²",
                    categories: first.conditions.iter().map(condition_label).collect(),
                    series: series(&|d| d.conditions.iter().map(|c| c.objective).collect()),
                },
            )?;
        }
        // Spanwise distributions of the design properties, one chart each where a design
        // differs from the first (a chart of equal bars says nothing).
        for name in Property::DESIGN_VARIABLES.map(Property::name) {
            if self
                .designs
                .iter()
                .all(|d| d.properties[name] == first.properties[name])
            {
                continue;
            }
            let n = first.properties[name].len();
            plots::bar_chart(
                &dir.join(format!("{name}.svg")),
                &plots::BarChart {
                    title: &format!("{name} by element"),
                    y_label: name,
                    categories: (0..n).map(|e| format!("element {e}")).collect(),
                    series: series(&|d| d.properties[name].clone()),
                },
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_written_in_their_notation_and_zero_has_no_sign() {
        let fixed = Notation::Fixed { decimals: 4 };
        assert_eq!(fixed.format(1.1), "1.1000");
        assert_eq!(fixed.format(-1e-10), "0.0000");
        assert_eq!(fixed.format(f64::NAN), "—");
        assert_eq!(fixed.format_difference(0.0123), "+0.0123");
        let scientific = Notation::Scientific { decimals: 3 };
        assert_eq!(scientific.format(5.48757e-4), "5.488e-4");
        assert_eq!(scientific.format_difference(-1.5e-5), "-1.500e-5");
    }

    #[test]
    fn significant_digits_follow_the_largest_value() {
        // 0.011 has its first digit at 1e-2: four significant digits are five decimals.
        assert_eq!(
            Notation::significant(&[0.0, -0.0025, 0.011], 4),
            Notation::Fixed { decimals: 5 }
        );
        assert_eq!(
            Notation::significant(&[200.0, 180.0], 4),
            Notation::Fixed { decimals: 1 }
        );
        assert_eq!(
            Notation::significant(&[0.0, 0.0], 4),
            Notation::Fixed { decimals: 3 }
        );
    }

    /// A percentage of zero is undefined, not infinite; a difference is the difference;
    /// the first design has no change.
    #[test]
    fn changes_are_percentages_or_differences_against_the_first() {
        let fixed = Notation::Fixed { decimals: 5 };
        let row = Row::new(
            "g",
            "",
            fixed,
            Change::Difference,
            vec![-0.0124, 0.0, 0.002],
        );
        assert_eq!(row.changes[0], None);
        assert!((row.changes[1].unwrap() - 0.0124).abs() < 1e-15);
        assert_eq!(row.format_change(1), "+0.01240");
        assert_eq!(row.format_change(2), "+0.01440");
        let row = Row::new("m", "", fixed, Change::Percent, vec![2.0, 2.2, f64::NAN]);
        assert!((row.changes[1].unwrap() - 10.0).abs() < 1e-12);
        assert_eq!(row.format_change(1), "+10.0%");
        assert_eq!(row.changes[2], None, "a missing value has no change");
        let row = Row::new("nsm", "", fixed, Change::Percent, vec![0.0, 0.05]);
        assert_eq!(row.changes[1], None);
        assert_eq!(row.format_change(1), "");
    }
}
