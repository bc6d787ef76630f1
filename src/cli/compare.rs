//! `rotoropt compare`: designs side by side.

use std::path::{Path, PathBuf};

use rotoropt::analysis::Analysis;
use rotoropt::limits;
use rotoropt::plots;
use rotoropt::response::NewtonSettings;
use rotoropt::structure::Property;

use super::{CliError, create_dir, emit, forward_flight_problem, warn, within_limits};

/// The arguments of `rotoropt compare`.
#[derive(clap::Args)]
pub struct Args {
    /// Two or more problem files (the first is the reference).
    #[arg(num_args = 2.., required = true)]
    files: Vec<PathBuf>,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Write SVG plots comparing the designs here.
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
}

/// Runs `rotoropt compare`.
pub fn run(args: Args) -> Result<(), CliError> {
    run_compare(&args.files, args.json, args.plots.as_deref())
}

/// One design's row in `rotoropt compare`.
#[derive(serde::Serialize)]
struct DesignRow {
    file: String,
    properties: std::collections::BTreeMap<String, Vec<f64>>,
    mass: f64,
    inertia: f64,
    frequencies: std::collections::BTreeMap<String, f64>,
    trim: rotoropt::analysis::TrimReport,
    hub_loads_4p: rotoropt::analysis::Loads,
    /// Damping ratio of each flap, lag and torsion exponent (Floquet, or hover
    /// eigenanalysis), by label.
    damping: std::collections::BTreeMap<String, f64>,
    /// The objective of the first optimisation problem among the files, at this design's
    /// values of its design variables.
    objective: Option<f64>,
    /// That problem's constraints g ≤ 0 at this design, by name.
    constraints: std::collections::BTreeMap<String, f64>,
    /// This design in each flight condition of that problem: hub loads and objective.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    conditions: Vec<rotoropt::optimization::ConditionLoads>,
}

/// Steps a revolution for the Floquet analysis of `compare` (180 resolve the flap, lag
/// and torsion exponents to 1e-5 of the 720-step result).
const COMPARE_FLOQUET_STEPS: usize = 180;

/// A flight condition in a table or a plot, e.g. `μ 0.3, C_W/σ 0.07`.
fn condition_label(c: &rotoropt::optimization::ConditionLoads) -> String {
    format!(
        "μ {}, C_W/σ {}",
        c.advance_ratio, c.weight_coefficient_over_solidity
    )
}

fn run_compare(files: &[PathBuf], json: bool, plots: Option<&Path>) -> Result<(), CliError> {
    use rotoropt::optimization::{RotorProblem, autorotational_inertia, blade_mass};
    use rotoropt::sqp::NlpProblem;
    let problems = files
        .iter()
        .map(|f| forward_flight_problem(f))
        .collect::<Result<Vec<_>, _>>()?;
    let estimate = problems
        .iter()
        .map(|p| {
            limits::stability(
                p,
                COMPARE_FLOQUET_STEPS,
                "(compare's Floquet)",
                limits::is_hover(p),
            )
        })
        .reduce(limits::Estimate::then)
        .expect("clap asks for two files or more");
    within_limits(&estimate, &files[0], "the comparison")?;
    // The objective and constraints are those of the first file with an optimisation
    // section, evaluated at every design's values of its design variables.
    let mut rotor = match problems
        .iter()
        .zip(files)
        .find(|(p, _)| p.optimization.is_some())
    {
        Some((p, f)) => Some((
            RotorProblem::new(p).map_err(|error| match error {
                rotoropt::optimization::SetupError::Input(m) => {
                    CliError::Usage(format!("{}: {m}", f.display()))
                }
                other => CliError::CheckFailed(format!("{}: {other}", f.display())),
            })?,
            rotoropt::optimization::constraint_names(p),
        )),
        None => None,
    };
    let mut rows = Vec::new();
    let bar = indicatif::ProgressBar::new(files.len() as u64);
    for (file, problem) in files.iter().zip(&problems) {
        let name = file.display().to_string();
        bar.set_message(name.clone());
        let analysis = Analysis::run(problem, &NewtonSettings::default()).map_err(|source| {
            CliError::Response {
                file: name.clone(),
                source,
            }
        })?;
        let report = analysis.report();
        warn(&name, &report.warnings);
        let mut damping = std::collections::BTreeMap::new();
        for m in rotoropt::stability::stability(&analysis, COMPARE_FLOQUET_STEPS, false).modes {
            if m.kind != rotoropt::structure::DofKind::Axial {
                damping
                    .entry(format!("{:?} {}", m.kind, m.index).to_lowercase())
                    .or_insert(m.damping_ratio);
            }
        }
        let (mut objective, mut constraints) = (None, std::collections::BTreeMap::new());
        let mut conditions = Vec::new();
        if let Some((rotor, names)) = &mut rotor {
            let n = problem.blade.elements.len();
            if rotor.variables().iter().all(|v| v.element < n) {
                let x: Vec<f64> = rotor
                    .variables()
                    .iter()
                    .map(|v| v.kind.value(&problem.blade.elements[v.element]))
                    .collect();
                let values = rotor
                    .evaluate(&x)
                    .map_err(|e| CliError::Usage(format!("{name}: {e}")))?;
                objective = Some(values.objective);
                constraints = names.iter().cloned().zip(values.inequality).collect();
                conditions = rotor.evaluated_conditions().unwrap_or_default();
            }
        }
        let mut properties = std::collections::BTreeMap::new();
        for p in Property::ALL {
            properties.insert(
                p.name().to_string(),
                problem.blade.elements.iter().map(|e| p.value(e)).collect(),
            );
        }
        rows.push(DesignRow {
            file: name,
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
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    if json {
        emit(&serde_json::to_string_pretty(&rows).expect("rows serialise"));
    } else {
        let first = &rows[0];
        let change = |a: f64, b: f64| {
            if a == 0.0 {
                String::new()
            } else {
                format!(" ({:+.1}%)", 100.0 * (b / a - 1.0))
            }
        };
        let mut out = String::new();
        for (k, row) in rows.iter().enumerate() {
            out += &format!("[{k}] {}\n", row.file);
        }
        let mut line = |label: &str, values: Vec<f64>| {
            out += &format!("{label:<24}");
            for (k, v) in values.iter().enumerate() {
                let delta = if k == 0 {
                    String::new()
                } else {
                    change(values[0], *v)
                };
                out += &format!(" {:>12.5e}{:<10}", v, delta);
            }
            out += "\n";
        };
        line("mass", rows.iter().map(|r| r.mass).collect());
        line(
            "autorotational inertia",
            rows.iter().map(|r| r.inertia).collect(),
        );
        for mode in first.frequencies.keys() {
            line(
                &format!("{mode} /rev"),
                rows.iter()
                    .map(|r| r.frequencies.get(mode).copied().unwrap_or(f64::NAN))
                    .collect(),
            );
        }
        line(
            "theta_75 deg",
            rows.iter().map(|r| r.trim.theta_75_deg).collect(),
        );
        line(
            "theta_1c deg",
            rows.iter().map(|r| r.trim.theta_1c_deg).collect(),
        );
        line(
            "theta_1s deg",
            rows.iter().map(|r| r.trim.theta_1s_deg).collect(),
        );
        line(
            "alpha_s deg",
            rows.iter().map(|r| r.trim.alpha_s_deg).collect(),
        );
        for (k, c) in rotoropt::analysis::COMPONENTS.iter().enumerate() {
            line(
                &format!("{c} 4P"),
                rows.iter().map(|r| r.hub_loads_4p.to_array()[k]).collect(),
            );
        }
        for mode in first.damping.keys() {
            line(
                &format!("{mode} damping"),
                rows.iter()
                    .map(|r| r.damping.get(mode).copied().unwrap_or(f64::NAN))
                    .collect(),
            );
        }
        if rows.iter().any(|r| r.objective.is_some()) {
            line(
                "objective",
                rows.iter()
                    .map(|r| r.objective.unwrap_or(f64::NAN))
                    .collect(),
            );
        }
        // Several conditions: each design's objective and loads in each.
        let several = if first.conditions.len() > 1 {
            first.conditions.as_slice()
        } else {
            &[]
        };
        for (k, c) in several.iter().enumerate() {
            let at = condition_label(c);
            let of = |value: &dyn Fn(&rotoropt::optimization::ConditionLoads) -> f64| {
                rows.iter()
                    .map(|r| r.conditions.get(k).map_or(f64::NAN, value))
                    .collect()
            };
            line(&format!("objective at {at}"), of(&|c| c.objective));
            for (j, name) in rotoropt::analysis::COMPONENTS.iter().enumerate() {
                line(
                    &format!("{name} 4P at {at}"),
                    of(&|c| c.hub_loads_4p.to_array()[j]),
                );
            }
        }
        if let Some((_, names)) = &rotor {
            for c in names {
                line(
                    &format!("g: {c}"),
                    rows.iter()
                        .map(|r| r.constraints.get(c).copied().unwrap_or(f64::NAN))
                        .collect(),
                );
            }
        }
        for (name, values) in &first.properties {
            for e in 0..values.len() {
                let all: Vec<f64> = rows
                    .iter()
                    .map(|r| r.properties[name].get(e).copied().unwrap_or(f64::NAN))
                    .collect();
                if all.iter().any(|v| *v != all[0]) {
                    line(&format!("{name}[{e}]"), all);
                }
            }
        }
        emit(&out);
    }
    if let Some(dir) = plots {
        create_dir(dir)?;
        plots::bar_chart(
            &dir.join("hub_loads_4p.svg"),
            &plots::BarChart {
                title: "4P hub loads, fixed frame",
                y_label: "amplitude (m0Ω²R², m0Ω²R³)",
                categories: rotoropt::analysis::COMPONENTS
                    .iter()
                    .map(|c| c.to_string())
                    .collect(),
                series: rows
                    .iter()
                    .enumerate()
                    .map(|(k, r)| {
                        (
                            format!("[{k}] {}", r.file),
                            r.hub_loads_4p.to_array().to_vec(),
                        )
                    })
                    .collect(),
            },
        )?;
        if rows[0].conditions.len() > 1 {
            plots::bar_chart(
                &dir.join("objective_by_condition.svg"),
                &plots::BarChart {
                    title: "objective in each flight condition (1 at the problem's start)",
                    y_label: "Σ w_k (F_k/F_k,first)²",
                    categories: rows[0].conditions.iter().map(condition_label).collect(),
                    series: rows
                        .iter()
                        .enumerate()
                        .map(|(k, r)| {
                            let values = r.conditions.iter().map(|c| c.objective);
                            (format!("[{k}] {}", r.file), values.collect())
                        })
                        .collect(),
                },
            )?;
        }
        // Spanwise distributions of the design properties, one chart each.
        for name in ["nsm", "nsm_offset", "cg_offset", "ei_flap", "ei_lag", "gj"] {
            let n = rows[0].properties[name].len();
            plots::bar_chart(
                &dir.join(format!("{name}.svg")),
                &plots::BarChart {
                    title: &format!("{name} by element"),
                    y_label: name,
                    categories: (0..n).map(|e| format!("element {e}")).collect(),
                    series: rows
                        .iter()
                        .enumerate()
                        .map(|(k, r)| (format!("[{k}] {}", r.file), r.properties[name].clone()))
                        .collect(),
                },
            )?;
        }
        if !json {
            emit(&format!("plots written to {}", dir.display()));
        }
    }
    Ok(())
}
