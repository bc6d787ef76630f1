//! Parametric studies (the paper's Figs. 5–7): one design property varied over a list of
//! values, each case a trimmed analysis with its Floquet stability, the cases run in
//! parallel.
//!
//! A case that does not trim, or trims to an unstable periodic solution, stays in the
//! results with its status: a sweep through an instability is the point of Fig. 6, and
//! the loads of an unstable blade are not loads it would fly with, so they are never
//! drawn as if they were. With the Peters–He inflow, which the stability analysis does
//! not carry yet, a case is trimmed and its loads drawn, and its status says that its
//! stability was not analysed.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::analysis::Analysis;
use crate::output::Output;
use crate::plots::{self, LineChart, MarkerShape, Markers, PlotError, Series};
use crate::problem::{Problem, ProblemError, Property};
use crate::response::NewtonSettings;
use crate::sensitivity::output_values;
use crate::stability::{self, Stability};

/// What a sweep varies.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variation {
    /// A concentrated non-structural mass of `fraction` times the blade mass added at
    /// the element given by each value (0-based, root first), at chordwise offset
    /// `offset` (y_ns/R from the elastic axis, positive forward).
    NsmElement {
        /// The added mass as a fraction of the blade mass.
        fraction: f64,
        /// Its chordwise offset y_ns/R.
        offset: f64,
    },
    /// The c.g. offset e_g/R (positive forward of the elastic axis) set to each value on
    /// every element.
    CgOffset,
    /// A stiffness of every element ([`Variation::SCALED`]) multiplied by each value.
    Scale(Property),
    /// The weight coefficient over solidity C_W/σ set to each value: the trimmed
    /// collective follows (each case's `theta_75_deg` output), so this is the sweep over
    /// collective pitch of a trimmed rotor.
    Weight,
    /// The advance ratio μ set to each value, the vehicle retrimmed at each: how the
    /// hub loads and the stability change with flight speed.
    AdvanceRatio,
}

impl Variation {
    /// The properties a sweep scales, each with the symbol its help names it by: the
    /// bending and torsional stiffnesses the paper varies. The one list: `rotoropt
    /// sweep --vary` offers these.
    pub const SCALED: [(Property, &'static str); 3] = [
        (Property::EiFlap, "EI flap"),
        (Property::EiLag, "EI lag"),
        (Property::Gj, "GJ"),
    ];

    /// A short name, e.g. `nsm_element` or `ei_lag`.
    pub fn name(&self) -> &'static str {
        match self {
            Variation::NsmElement { .. } => "nsm_element",
            Variation::CgOffset => "cg_offset",
            Variation::Scale(kind) => kind.name(),
            Variation::Weight => "weight_coefficient",
            Variation::AdvanceRatio => "advance_ratio",
        }
    }

    /// The label of the plots' horizontal axis.
    pub fn axis_label(&self) -> String {
        match self {
            Variation::NsmElement { .. } => "spanwise position of the added mass, x/R".to_string(),
            Variation::CgOffset => "blade c.g., % chord from the leading edge".to_string(),
            Variation::Scale(kind) => format!("{0} / {0} (baseline)", kind.name()),
            Variation::Weight => "weight coefficient over solidity C_W/σ".to_string(),
            Variation::AdvanceRatio => "advance ratio μ".to_string(),
        }
    }
}

/// One case of a sweep: the swept value and the problem it gives.
#[derive(Debug, Clone)]
pub struct Case {
    /// What the case is, e.g. `element 3` or `ei_lag × 0.9`.
    pub label: String,
    /// The swept value as given.
    pub value: f64,
    /// Where the case goes along the plots' horizontal axis.
    pub abscissa: f64,
    /// The problem of the case.
    pub problem: Problem,
}

/// Why a sweep could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A swept value is not allowed.
    #[error("{file}: --vary {kind}: value {value}: {allowed}")]
    Value {
        /// The problem file.
        file: String,
        /// The variation's name.
        kind: String,
        /// The value.
        value: f64,
        /// What is allowed.
        allowed: String,
    },
    /// A case's problem is not physical (validation names the field and the value).
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// A list of values could not be read.
    #[error("--over {spec}: {message}")]
    Spec {
        /// The text given.
        spec: String,
        /// What is wrong and what is expected.
        message: String,
    },
}

/// `v` rounded to 12 significant digits: a computed value such as 0.7 + 0.05 comes out
/// as 0.75 rather than 0.7500000000000001, in labels and in files.
pub fn round_significant(v: f64) -> f64 {
    format!("{v:.11e}")
        .parse()
        .expect("a formatted number parses")
}

/// The most cases one sweep may have (each is a trimmed analysis with its Floquet
/// stability, about 2 s here: 10 000 is already half a day on two cores).
pub(crate) const MAX_CASES: usize = 10_000;

/// Reads a list of values: `start:stop:count` (count evenly spaced values, ends
/// included, rounded by [`round_significant`]) or a comma list `a,b,c`.
pub fn parse_values(spec: &str) -> Result<Vec<f64>, SweepError> {
    let fail = |message: String| SweepError::Spec {
        spec: spec.to_string(),
        message,
    };
    let number = |text: &str| -> Result<f64, SweepError> {
        let v: f64 = text
            .trim()
            .parse()
            .map_err(|_| fail(format!("`{}` is not a number", text.trim())))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(fail(format!("`{}` is not a finite number", text.trim())))
        }
    };
    let parts: Vec<&str> = spec.split(':').collect();
    let values = match parts.as_slice() {
        [single] => single
            .split(',')
            .map(number)
            .collect::<Result<Vec<f64>, _>>()?,
        [start, stop, count] => {
            let (start, stop) = (number(start)?, number(stop)?);
            let count: usize = count.trim().parse().map_err(|_| {
                fail(format!(
                    "the count `{}` must be a whole number of values, at least 2",
                    count.trim()
                ))
            })?;
            if count < 2 {
                return Err(fail(format!(
                    "the count {count} must be at least 2 (for one value, give just the value)"
                )));
            }
            // Refused before the values are made: a count that cannot be meant must not
            // allocate first and fail after.
            if count > MAX_CASES {
                return Err(fail(format!(
                    "the count {count} is more than the {MAX_CASES} cases a sweep may have"
                )));
            }
            if start == stop {
                return Err(fail("start and stop are equal".to_string()));
            }
            (0..count)
                .map(|i| {
                    let t = i as f64 / (count - 1) as f64;
                    let v = start + (stop - start) * t;
                    format!("{v:.11e}")
                        .parse()
                        .expect("a formatted number parses")
                })
                .collect()
        }
        _ => {
            return Err(fail(
                "expected start:stop:count (e.g. 0.7:1.3:13) or a comma list (e.g. 0.9,1,1.1)"
                    .to_string(),
            ));
        }
    };
    Ok(values)
}

/// The cases of a sweep of `base` (read from `file`), each validated. The file's design
/// variables and optimisation sections are dropped from the cases: their bounds are the
/// optimiser's, not the physics', and do not limit a sweep.
pub fn cases(
    base: &Problem,
    file: &str,
    variation: Variation,
    values: &[f64],
) -> Result<Vec<Case>, SweepError> {
    let mut start = base.derived();
    start.design_variables.clear();
    start.optimization = None;
    let bad = |value: f64, allowed: String| SweepError::Value {
        file: file.to_string(),
        kind: variation.name().to_string(),
        value,
        allowed,
    };
    let n = base.blade.elements.len();
    let chord = base.rotor.chord;
    let elastic_axis = base.blade.elastic_axis_chord;
    let mut out = Vec::with_capacity(values.len());
    for &value in values {
        let mut p = start.clone();
        let (label, abscissa) = match variation {
            Variation::NsmElement { fraction, offset } => {
                if !(fraction > 0.0 && fraction.is_finite()) {
                    return Err(bad(
                        fraction,
                        "the added mass fraction (--nsm-fraction) must be positive".to_string(),
                    ));
                }
                if value.fract() != 0.0 || value < 0.0 || value >= n as f64 {
                    return Err(bad(
                        value,
                        format!("must be an element number from 0 (root) to {} (tip)", n - 1),
                    ));
                }
                let element = value as usize;
                let added = fraction * crate::structure::blade_mass(base);
                let e = &mut p.blade.elements[element];
                // Merged with any mass already there: one point mass at their combined
                // centre of mass.
                e.nsm_offset = (e.nsm * e.nsm_offset + added * offset) / (e.nsm + added);
                e.nsm += added;
                let station: f64 = base.blade.elements[..element]
                    .iter()
                    .map(|e| e.length)
                    .sum::<f64>()
                    + e.nsm_station * e.length;
                (format!("element {element}"), station)
            }
            Variation::CgOffset => {
                for e in &mut p.blade.elements {
                    e.cg_offset = value;
                }
                let percent = 100.0 * (elastic_axis - value / chord);
                (format!("cg_offset {value} ({percent:.1}% chord)"), percent)
            }
            Variation::Scale(kind) => {
                if !Variation::SCALED.iter().any(|&(scaled, _)| scaled == kind) {
                    let names: Vec<&str> = Variation::SCALED.iter().map(|s| s.0.name()).collect();
                    let (last, others) = names.split_last().expect("a sweep scales something");
                    return Err(bad(
                        value,
                        format!(
                            "{} cannot be scaled; scale {} or {last}",
                            kind.name(),
                            others.join(", ")
                        ),
                    ));
                }
                if !value.is_finite() || value <= 0.0 {
                    return Err(bad(
                        value,
                        "a stiffness factor must be positive".to_string(),
                    ));
                }
                for e in &mut p.blade.elements {
                    *kind.value_mut(e) *= value;
                }
                (format!("{} × {value}", kind.name()), value)
            }
            Variation::Weight => {
                // The flight's own validation gives the allowed range.
                p.flight.weight_coefficient_over_solidity = value;
                (format!("C_W/σ = {value}"), value)
            }
            Variation::AdvanceRatio => {
                // As for the weight: the flight's validation gives the allowed range.
                p.flight.advance_ratio = value;
                (format!("μ = {value}"), value)
            }
        };
        p.validate(&format!("{file} (sweep case {label})"))?;
        out.push(Case {
            label,
            value,
            abscissa,
            problem: p,
        });
    }
    Ok(out)
}

/// How each case is computed.
#[derive(Debug, Clone)]
pub struct SweepSettings {
    /// The trim and response Newton iteration.
    pub newton: NewtonSettings,
    /// Runge–Kutta steps a revolution for the Floquet transition matrix.
    pub floquet_steps: usize,
}

impl Default for SweepSettings {
    fn default() -> Self {
        SweepSettings {
            newton: NewtonSettings::default(),
            floquet_steps: stability::FLOQUET_STEPS,
        }
    }
}

/// What became of a case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CaseStatus {
    /// Trimmed, and every mode decays.
    Ok,
    /// Trimmed, but some mode grows: its loads are those of a periodic solution the
    /// blade would not stay on.
    Unstable,
    /// The trim and response did not converge.
    NotTrimmed,
}

impl CaseStatus {
    /// The status as written in the CSV.
    pub fn name(self) -> &'static str {
        match self {
            CaseStatus::Ok => "ok",
            CaseStatus::Unstable => "unstable",
            CaseStatus::NotTrimmed => "not_trimmed",
        }
    }
}

/// The result of one case.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CaseResult {
    /// What the case is.
    pub label: String,
    /// The swept value.
    pub value: f64,
    /// Its position along the plots' horizontal axis.
    pub abscissa: f64,
    /// Ok, unstable or not trimmed.
    pub status: CaseStatus,
    /// Why the case did not trim.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Newton iterations of the trim.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iterations: Option<usize>,
    /// Every output of the analysis by name (as `rotoropt sensitivity` names them:
    /// `fz_4p`, `root_my_3p`, `frequency_lag_2`, …, with the stability's
    /// `damping_ratio_torsion_1`, `real_part_lag_1`, …); empty when the case did not trim.
    pub outputs: BTreeMap<Output, f64>,
    /// The largest real part of the Floquet exponents, /rev (positive: unstable).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_real_part: Option<f64>,
    /// The mode with that exponent, e.g. `torsion 1`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub least_stable_mode: Option<String>,
    /// The stability analysis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stability: Option<Stability>,
    /// Where the case lies outside the model's validity ([`crate::analysis::validity`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<crate::analysis::ValidityWarning>,
}

impl CaseResult {
    /// The value of an output if the case is a valid result: trimmed and stable.
    pub fn valid(&self, output: &Output) -> Option<f64> {
        (self.status == CaseStatus::Ok)
            .then(|| self.outputs.get(output).copied())
            .flatten()
    }
}

/// A sweep's results.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Sweep {
    /// What was varied.
    pub variation: Variation,
    /// The plots' horizontal axis.
    pub axis_label: String,
    /// Floquet steps a revolution used.
    pub floquet_steps: usize,
    /// The cases in the order given.
    pub cases: Vec<CaseResult>,
}

/// A sweep as a study: what is varied over which values, how each case is computed and
/// what is plotted. Its digest ties a sweep's shards together ([`crate::shard`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepStudy {
    /// What is varied.
    pub variation: Variation,
    /// The values, in order (exactly as parsed).
    pub values: Vec<f64>,
    /// Runge–Kutta steps a revolution for the Floquet transition matrix.
    pub floquet_steps: usize,
    /// Most Newton iterations of a case's trim.
    pub max_iterations: usize,
    /// The outputs plotted and tabulated.
    pub plot: Vec<String>,
}

impl SweepStudy {
    /// The digest of this sweep of `problem` ([`crate::shard::study_digest`]).
    pub fn digest(&self, problem: &Problem) -> String {
        crate::shard::study_digest(problem, crate::shard::StudyKind::Sweep, self)
    }

    /// The sweep's results from its cases' (in the cases' order).
    pub fn sweep(&self, cases: Vec<CaseResult>) -> Sweep {
        Sweep {
            variation: self.variation,
            axis_label: self.variation.axis_label(),
            floquet_steps: self.floquet_steps,
            cases,
        }
    }
}

/// Runs one case: trim, loads, stability.
pub fn run_case(case: &Case, settings: &SweepSettings) -> CaseResult {
    let mut result = CaseResult {
        label: case.label.clone(),
        value: case.value,
        abscissa: case.abscissa,
        status: CaseStatus::NotTrimmed,
        error: None,
        iterations: None,
        outputs: BTreeMap::new(),
        max_real_part: None,
        least_stable_mode: None,
        stability: None,
        warnings: Vec::new(),
    };
    let analysis = match Analysis::run(&case.problem, &settings.newton) {
        Ok(a) => a,
        Err(e) => {
            result.error = Some(e.to_string());
            return result;
        }
    };
    result.iterations = Some(analysis.solution.history.len() - 1);
    result.outputs = output_values(&analysis);
    result.warnings = crate::analysis::validity(&analysis);
    let s = stability::stability(
        &analysis,
        settings.floquet_steps,
        stability::InHover::Eigenanalysis,
    );
    // The damping of each mode is an output like the others, so that `--plot
    // damping_ratio_torsion_1` draws damping against the parameter.
    result
        .outputs
        .extend(stability::sensitivity::output_values(&s));
    if let Some(worst) = s
        .modes
        .iter()
        .max_by(|a, b| a.real_part.total_cmp(&b.real_part))
    {
        result.max_real_part = Some(worst.real_part);
        result.least_stable_mode = Some(crate::modes::mode_name(worst.kind, worst.index));
    }
    result.status = if s.stable {
        CaseStatus::Ok
    } else {
        CaseStatus::Unstable
    };
    result.stability = Some(s);
    result
}

/// Runs every case in parallel (rayon), calling `done` as each finishes; the results
/// are in the order of `cases` whatever the order they finish in, and each is computed
/// on one thread from its own problem, so they do not depend on the scheduling.
pub fn run(
    cases: &[Case],
    settings: &SweepSettings,
    done: &(dyn Fn(&CaseResult) + Sync),
) -> Vec<CaseResult> {
    cases
        .par_iter()
        .map(|case| {
            let r = run_case(case, settings);
            done(&r);
            r
        })
        .collect()
}

/// Outputs present in any case, in their names' order.
fn output_names(series: &[(&str, &Sweep)]) -> BTreeSet<Output> {
    series
        .iter()
        .flat_map(|(_, s)| s.cases.iter().flat_map(|c| c.outputs.keys().copied()))
        .collect()
}

/// The cases of one or more sweeps as CSV: one row a case, the first column naming its
/// sweep, every output a column (empty where the case did not trim).
pub fn to_csv(series: &[(&str, &Sweep)]) -> String {
    let names = output_names(series);
    let mut csv = String::from(
        "series,case,value,abscissa,status,iterations,max_real_part,least_stable_mode",
    );
    for n in &names {
        csv += &format!(",{n}");
    }
    csv += ",error\n";
    let quote = |t: &str| format!("\"{}\"", t.replace('"', "\"\""));
    for (label, sweep) in series {
        for c in &sweep.cases {
            csv += &format!(
                "{},{},{},{},{},{},{},{}",
                quote(label),
                quote(&c.label),
                c.value,
                c.abscissa,
                c.status.name(),
                c.iterations.map_or(String::new(), |i| i.to_string()),
                c.max_real_part.map_or(String::new(), |v| v.to_string()),
                c.least_stable_mode.clone().unwrap_or_default()
            );
            for n in &names {
                csv += ",";
                if let Some(v) = c.outputs.get(n) {
                    csv += &v.to_string();
                }
            }
            csv += &format!(",{}\n", c.error.as_deref().map(quote).unwrap_or_default());
        }
    }
    csv
}

/// A text table of the cases: label, status, the given outputs and the largest Floquet
/// real part.
pub fn table(sweep: &Sweep, outputs: &[Output]) -> String {
    let mut out = format!("{:<32} {:<12}", "case", "status");
    for o in outputs {
        out += &format!(" {o:>14}");
    }
    out += &format!(" {:>14}  least stable mode\n", "max Re /rev");
    for c in &sweep.cases {
        out += &format!("{:<32} {:<12}", c.label, c.status.name());
        for o in outputs {
            out += &match c.outputs.get(o) {
                Some(v) => format!(" {v:>14.6e}"),
                None => format!(" {:>14}", "—"),
            };
        }
        out += &match (&c.max_real_part, &c.least_stable_mode) {
            (Some(v), Some(m)) => format!(" {v:>14.5}  {m}\n"),
            // The first line of the error says why; the rest is the residual history.
            _ => format!(
                " {:>14}  {}\n",
                "—",
                c.error
                    .as_deref()
                    .and_then(|e| e.lines().next())
                    .unwrap_or("")
            ),
        };
    }
    out
}

/// The output named `output` if it is one of the sweeps' cases' (or no case trimmed);
/// the error lists those that are.
pub fn check_output(series: &[(&str, &Sweep)], output: &str) -> Result<Output, String> {
    let names = output_names(series);
    match output.parse::<Output>() {
        Ok(o) if names.is_empty() || names.contains(&o) => Ok(o),
        _ => Err(format!(
            "`{output}` is not an output; one of: {}",
            names
                .iter()
                .map(Output::name)
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// One output of one or more sweeps against the swept value, as SVG: valid cases joined
/// by a line, unstable cases as open rings (not joined: the line breaks there), cases
/// that did not trim as crosses on the lower edge; `reference` (label, value), if given,
/// as a dashed horizontal line (the baseline value, or 4/rev).
pub fn plot(
    path: &Path,
    title: &str,
    y_label: &str,
    output: &Output,
    series: &[(&str, &Sweep)],
    reference: Option<(&str, f64)>,
) -> Result<(), PlotError> {
    let all: Vec<&CaseResult> = series.iter().flat_map(|(_, s)| &s.cases).collect();
    let x_range = plots::padded_range(all.iter().map(|c| c.abscissa));
    let y_range = plots::padded_range(
        all.iter()
            .filter(|c| c.status != CaseStatus::NotTrimmed)
            .filter_map(|c| c.outputs.get(output).copied())
            .chain(reference.map(|r| r.1)),
    );
    let mut lines = Vec::new();
    let mut markers = Vec::new();
    if let Some((label, b)) = reference {
        lines.push(Series {
            label: label.to_string(),
            points: vec![(x_range.0, b), (x_range.1, b)],
            reference: true,
        });
    }
    let (mut unstable, mut failed) = (Vec::new(), Vec::new());
    for (k, (label, sweep)) in series.iter().enumerate() {
        let points: Vec<(f64, f64)> = sweep
            .cases
            .iter()
            .map(|c| (c.abscissa, c.valid(output).unwrap_or(f64::NAN)))
            .collect();
        markers.push(Markers {
            label: None,
            points: points.clone(),
            shape: MarkerShape::Dot,
            colour: Some(k),
        });
        lines.push(Series {
            label: label.to_string(),
            points,
            reference: false,
        });
        for c in &sweep.cases {
            let at = c.outputs.get(output).map(|&v| (c.abscissa, v));
            match c.status {
                CaseStatus::Ok => {}
                CaseStatus::Unstable => unstable.extend(at),
                CaseStatus::NotTrimmed => failed.push((c.abscissa, y_range.0)),
            }
        }
    }
    // Each kind of case that is not plain valid, as a legend entry where there is one.
    for (points, label, shape) in [
        (
            unstable,
            "unstable (Floquet): not a valid result",
            MarkerShape::Ring,
        ),
        (failed, "did not trim", MarkerShape::Cross),
    ] {
        if !points.is_empty() {
            markers.push(Markers {
                label: Some(label.to_string()),
                points,
                shape,
                colour: None,
            });
        }
    }
    let x_label = series
        .first()
        .map(|(_, s)| s.axis_label.clone())
        .unwrap_or_default();
    plots::line_chart_with_markers(
        path,
        &LineChart {
            title,
            x_label: &x_label,
            y_label,
            x_range,
            y_range,
            series: lines,
        },
        &markers,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_lists_are_read_and_bad_ones_named() {
        assert_eq!(parse_values("0.7:1.3:13").unwrap()[1], 0.75);
        assert_eq!(
            parse_values("0:4:5").unwrap(),
            vec![0.0, 1.0, 2.0, 3.0, 4.0]
        );
        assert_eq!(parse_values("1, 2,3").unwrap(), vec![1.0, 2.0, 3.0]);
        for bad in [
            "", "1:2", "1:2:1", "1:1:3", "a,b", "1:2:x", "inf", "1:2:3:4",
        ] {
            let e = parse_values(bad).unwrap_err().to_string();
            assert!(e.starts_with(&format!("--over {bad}:")), "{e}");
        }
    }

    #[test]
    fn cases_change_only_the_swept_property() {
        let base = Problem::from_file(Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/problems/lim-chopra-baseline.json"
        )))
        .unwrap();
        let added = Variation::NsmElement {
            fraction: 0.05,
            offset: 0.0055,
        };
        let c = cases(&base, "b.json", added, &[3.0]).unwrap();
        let e = &c[0].problem.blade.elements;
        // 5% of the blade's mass (1 m0R), at the element's midpoint, 0.7R.
        assert!((e[3].nsm - 0.05).abs() < 1e-15 && e[3].nsm_offset == 0.0055);
        assert!((c[0].abscissa - 0.7).abs() < 1e-12);
        assert_eq!(e[2], base.blade.elements[2]);
        let err = cases(&base, "b.json", added, &[5.0])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("value 5") && err.contains("0 (root) to 4"),
            "{err}"
        );
        let err = cases(&base, "b.json", Variation::CgOffset, &[0.05])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("cg_offset") && err.contains("within the chord"),
            "{err}"
        );
        let err = cases(&base, "b.json", Variation::Scale(Property::Gj), &[0.0])
            .unwrap_err()
            .to_string();
        assert!(err.contains("must be positive"), "{err}");
        // Scaling past the optimiser's bounds is allowed.
        let c = cases(&base, "b.json", Variation::Scale(Property::EiLag), &[0.5]).unwrap();
        assert_eq!(c[0].problem.blade.elements[4].ei_lag, 0.5 * 0.0268);
        let c = cases(&base, "b.json", Variation::Weight, &[0.09]).unwrap();
        assert_eq!(c[0].problem.flight.weight_coefficient_over_solidity, 0.09);
        assert_eq!(c[0].problem.blade, base.blade);
        let err = cases(&base, "b.json", Variation::Weight, &[0.5])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("weight_coefficient_over_solidity") && err.contains("[1e-5, 0.2]"),
            "{err}"
        );
        let c = cases(&base, "b.json", Variation::AdvanceRatio, &[0.35]).unwrap();
        assert_eq!(c[0].problem.flight.advance_ratio, 0.35);
        assert_eq!(c[0].label, "μ = 0.35");
        assert_eq!(c[0].problem.blade, base.blade);
        assert_eq!(
            c[0].problem.flight.weight_coefficient_over_solidity,
            base.flight.weight_coefficient_over_solidity
        );
        let err = cases(&base, "b.json", Variation::AdvanceRatio, &[0.7])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("sweep case μ = 0.7") && err.contains("flight.advance_ratio"),
            "{err}"
        );
    }
}
