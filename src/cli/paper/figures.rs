//! The study's data files and SVG figures, one set per figure of the paper.

use std::path::Path;

use serde::Serialize;

use super::ReproduceError;
use super::compute::{
    FZ_4P, LAG_2_FREQUENCY, MIDSPAN_OUTPUTS, MX_4P, ROBUSTNESS_OUTPUTS, ROOT_MY_3P, Results,
};
use rotoropt::analysis::COMPONENTS;
use rotoropt::output::{LoadComponent, Output};
use rotoropt::plots::{self, BarChart, LineChart, Series};
use rotoropt::sweep::{self, Sweep};

/// Writes files into a directory and remembers their names.
pub(super) struct Writer<'a> {
    dir: &'a Path,
    /// The files written, in order.
    pub files: Vec<String>,
}

impl<'a> Writer<'a> {
    pub(super) fn new(dir: &'a Path) -> Self {
        Writer {
            dir,
            files: Vec::new(),
        }
    }

    /// The path of a file in the directory, recorded as written.
    pub(super) fn path(&mut self, name: &str) -> std::path::PathBuf {
        self.files.push(name.to_string());
        self.dir.join(name)
    }

    pub(super) fn text(&mut self, name: &str, text: &str) -> Result<(), ReproduceError> {
        let path = self.path(name);
        std::fs::write(&path, text).map_err(|source| ReproduceError::Io {
            path: path.display().to_string(),
            source,
        })
    }

    pub(super) fn json(
        &mut self,
        name: &str,
        value: &impl Serialize,
    ) -> Result<(), ReproduceError> {
        let text = serde_json::to_string_pretty(value).expect("results serialise");
        self.text(name, &(text + "\n"))
    }
}

/// The label of a chordwise position of the added mass.
pub fn chord_label(at: f64, elastic_axis: f64) -> String {
    let side = if at < elastic_axis {
        "forward"
    } else if at > elastic_axis {
        "aft"
    } else {
        "elastic axis"
    };
    format!("{:.0}% chord ({side})", 100.0 * at)
}

/// Every data file and figure; returns the files' names.
pub fn write(dir: &Path, r: &Results) -> Result<Vec<String>, ReproduceError> {
    let mut w = Writer::new(dir);
    fig1(&mut w, r)?;
    figs_2_3(&mut w, r)?;
    fig4(&mut w, r)?;
    sweeps(&mut w, r)?;
    figs_8_9(&mut w, r)?;
    tables(&mut w, r)?;
    optimisation(&mut w, r)?;
    Ok(w.files)
}

fn fig1(w: &mut Writer, r: &Results) -> Result<(), ReproduceError> {
    let mut csv = String::from("harmonic");
    for c in COMPONENTS {
        csv += &format!(",{c}");
    }
    csv += "\n";
    for (name, loads) in &r.baseline.root_load_harmonics {
        csv += name;
        for v in loads.to_array() {
            csv += &format!(",{v}");
        }
        csv += "\n";
    }
    w.text("fig1_root_load_harmonics.csv", &csv)?;
    #[derive(Serialize)]
    struct Baseline<'a> {
        analysis: &'a rotoropt::analysis::AnalysisReport,
        stability: &'a Option<rotoropt::stability::Stability>,
    }
    w.json(
        "baseline.json",
        &Baseline {
            analysis: &r.baseline,
            stability: &r.baseline_case.stability,
        },
    )?;
    let pick = |k: usize| -> Vec<f64> {
        (1..=6)
            .map(|n| r.baseline.root_load_harmonics[&format!("{n}p")].to_array()[k])
            .collect()
    };
    plots::root_load_harmonics(
        &w.path("fig1_root_load_harmonics.svg"),
        "Fig. 1: harmonics of the blade root loads, rotating frame",
        &pick,
    )?;
    Ok(())
}

fn figs_2_3(w: &mut Writer, r: &Results) -> Result<(), ReproduceError> {
    let m = &r.midspan;
    let scales = r.midspan_scales();
    for (output, (file, title)) in MIDSPAN_OUTPUTS.iter().zip([
        (
            "fig2_tip_flap_derivatives",
            "Fig. 2: tip flap response at ψ = 0",
        ),
        (
            "fig3_vertical_shear_derivatives",
            "Fig. 3: 4P vertical hub shear",
        ),
    ]) {
        let (a, c) = (&m.analytic[output], &m.central[output]);
        let mut csv = String::from("variable,step,analytic,central_difference,design_range\n");
        for j in 0..m.variables.len() {
            // + 0.0 writes an exactly zero derivative as 0 rather than -0.
            csv += &format!(
                "{},{},{},{},{}\n",
                m.variables[j],
                m.steps[j],
                a[j] + 0.0,
                c[j] + 0.0,
                scales[j]
            );
        }
        w.text(&format!("{file}.csv"), &csv)?;
        plots::bar_chart(
            &w.path(&format!("{file}.svg")),
            &BarChart {
                title: &format!(
                    "{title}: derivatives at element {} (× design range)",
                    m.element
                ),
                y_label: "dO/dD × range of D",
                categories: m.variables.clone(),
                series: vec![
                    (
                        "analytic".to_string(),
                        a.iter().zip(&scales).map(|(g, s)| g * s).collect(),
                    ),
                    (
                        "central differences ±3%".to_string(),
                        c.iter().zip(&scales).map(|(g, s)| g * s).collect(),
                    ),
                ],
            },
        )?;
    }
    Ok(())
}

fn fig4(w: &mut Writer, r: &Results) -> Result<(), ReproduceError> {
    let t = &r.timing;
    w.json("fig4_timing.json", t)?;
    let points = |v: &[f64]| -> Vec<(f64, f64)> {
        t.counts
            .iter()
            .zip(v)
            .map(|(&n, &s)| (n as f64, s))
            .collect()
    };
    let top = t.finite_difference_s.iter().copied().fold(0.0, f64::max);
    plots::line_chart(
        &w.path("fig4_timing.svg"),
        &LineChart {
            title: "Fig. 4: time for the derivatives on this machine (varies run to run)",
            x_label: "number of design variables",
            y_label: "seconds",
            x_range: (0.0, t.counts.last().copied().unwrap_or(1) as f64),
            y_range: (0.0, 1.1 * top.max(1e-3)),
            series: vec![
                Series {
                    label: "central differences".to_string(),
                    points: points(&t.finite_difference_s),
                    reference: false,
                },
                Series {
                    label: "direct analytic".to_string(),
                    points: points(&t.analytic_s),
                    reference: false,
                },
            ],
        },
    )?;
    Ok(())
}

/// One sweep figure: one output of some sweeps against the swept value.
struct SweepFigure<'a> {
    file: &'a str,
    title: &'a str,
    y_label: &'a str,
    output: Output,
    reference: Option<(&'a str, f64)>,
}

fn sweep_set(
    w: &mut Writer,
    name: &str,
    series: &[(&str, &Sweep)],
    figures: &[SweepFigure],
) -> Result<(), ReproduceError> {
    #[derive(Serialize)]
    struct Named<'a> {
        series: &'a str,
        sweep: &'a Sweep,
    }
    let named: Vec<Named> = series
        .iter()
        .map(|(series, sweep)| Named { series, sweep })
        .collect();
    w.json(&format!("{name}.json"), &named)?;
    w.text(&format!("{name}.csv"), &sweep::to_csv(series))?;
    for f in figures {
        sweep::plot(
            &w.path(f.file),
            f.title,
            f.y_label,
            &f.output,
            series,
            f.reference,
        )?;
    }
    Ok(())
}

fn sweeps(w: &mut Writer, r: &Results) -> Result<(), ReproduceError> {
    let base = |o: Output| r.baseline_case.outputs[&o];
    let axis = r.problem.blade.elastic_axis_chord;
    let labels: Vec<String> = r.nsm.iter().map(|(at, _)| chord_label(*at, axis)).collect();
    let nsm: Vec<(&str, &Sweep)> = labels
        .iter()
        .zip(&r.nsm)
        .map(|(l, (_, s))| (l.as_str(), s))
        .collect();
    let shear = "4P vertical hub shear F_z (m0Ω²R²)";
    let moment = "3P flap moment at the root, rotating frame (m0Ω²R³)";
    let dashed = "dashed: baseline";
    sweep_set(
        w,
        "fig5_nsm",
        &nsm,
        &[
            SweepFigure {
                file: "fig5a_vertical_shear.svg",
                title: &format!("Fig. 5a: 5% blade mass added at one element; {dashed}"),
                y_label: shear,
                output: FZ_4P,
                reference: Some(("baseline", base(FZ_4P))),
            },
            SweepFigure {
                file: "fig5b_hub_moment.svg",
                title: &format!("Fig. 5b: 5% blade mass added at one element; {dashed}"),
                y_label: moment,
                output: ROOT_MY_3P,
                reference: Some(("baseline", base(ROOT_MY_3P))),
            },
        ],
    )?;
    sweep_set(
        w,
        "fig6_cg_offset",
        &[("uniform c.g. offset", &r.cg)],
        &[
            SweepFigure {
                file: "fig6a_vertical_shear.svg",
                title: &format!("Fig. 6a: uniform c.g. offset; {dashed}"),
                y_label: shear,
                output: FZ_4P,
                reference: Some(("baseline", base(FZ_4P))),
            },
            SweepFigure {
                file: "fig6b_hub_moment.svg",
                title: &format!("Fig. 6b: uniform c.g. offset; {dashed}"),
                y_label: moment,
                output: ROOT_MY_3P,
                reference: Some(("baseline", base(ROOT_MY_3P))),
            },
        ],
    )?;
    let stiffness: Vec<(&str, &Sweep)> = r.stiffness.iter().map(|(k, s)| (k.name(), s)).collect();
    sweep_set(
        w,
        "fig7_stiffness",
        &stiffness,
        &[
            SweepFigure {
                file: "fig7a_second_lag.svg",
                title: "Fig. 7a: second lag frequency; dashed: 4/rev",
                y_label: "second lag frequency (/rev)",
                output: LAG_2_FREQUENCY,
                reference: Some(("4/rev", 4.0)),
            },
            SweepFigure {
                file: "fig7b_vertical_shear.svg",
                title: &format!("Fig. 7b: uniform stiffness changes; {dashed}"),
                y_label: shear,
                output: FZ_4P,
                reference: Some(("baseline", base(FZ_4P))),
            },
            SweepFigure {
                file: "fig7c_hub_moment.svg",
                title: &format!("Fig. 7c: uniform stiffness changes; {dashed}"),
                y_label: moment,
                output: ROOT_MY_3P,
                reference: Some(("baseline", base(ROOT_MY_3P))),
            },
        ],
    )
}

fn figs_8_9(w: &mut Writer, r: &Results) -> Result<(), ReproduceError> {
    let variables = r.problem.design_variables();
    let [base, mass] = &r.derivatives;
    let mut csv = String::from(
        "variable,design_range,fz_4p_baseline,fz_4p_with_mass,mx_4p_baseline,mx_4p_with_mass\n",
    );
    for (j, v) in variables.iter().enumerate() {
        csv += &format!(
            "{},{},{},{},{},{}\n",
            v.name(),
            v.scale,
            // + 0.0: an exactly zero derivative as 0, not -0.
            base.outputs[&FZ_4P].gradient[j] + 0.0,
            mass.outputs[&FZ_4P].gradient[j] + 0.0,
            base.outputs[&MX_4P].gradient[j] + 0.0,
            mass.outputs[&MX_4P].gradient[j] + 0.0
        );
    }
    w.text("fig8_9_derivatives.csv", &csv)?;
    let mass_label = format!(
        "with 5% blade mass at element {}",
        super::compute::FIG89_NSM_ELEMENT
    );
    for (file, output, title) in [
        (
            "fig8_vertical_shear.svg",
            FZ_4P,
            "Fig. 8: derivatives of the 4P vertical hub shear (× design range)",
        ),
        (
            "fig9_rolling_moment.svg",
            MX_4P,
            "Fig. 9: derivatives of the 4P rolling hub moment (× design range)",
        ),
    ] {
        let scaled = |s: &rotoropt::sensitivity::Sensitivities| -> Vec<f64> {
            s.outputs[&output]
                .gradient
                .iter()
                .zip(&variables)
                .map(|(g, v)| g * v.scale)
                .collect()
        };
        plots::bar_chart(
            &w.path(file),
            &BarChart {
                title,
                y_label: "dO/dD × range of D",
                categories: variables.iter().map(|v| v.name()).collect(),
                series: vec![
                    ("baseline".to_string(), scaled(base)),
                    (mass_label.clone(), scaled(mass)),
                ],
            },
        )?;
    }
    Ok(())
}

fn tables(w: &mut Writer, r: &Results) -> Result<(), ReproduceError> {
    let mut csv = String::from("design,flap_1,lag_1,lag_2,torsion_1\n");
    for f in &r.frequencies {
        csv += &format!(
            "\"{}\",{},{},{},{}\n",
            f.label, f.flap_1, f.lag_1, f.lag_2, f.torsion_1
        );
    }
    w.text("frequencies.csv", &csv)?;
    let mut csv = String::from("variant");
    for o in ROBUSTNESS_OUTPUTS {
        csv += &format!(",dln_{o}_dln_ei_flap,dln_{o}_dln_ei_lag");
    }
    csv += "\n";
    for v in &r.robustness {
        csv += &format!("\"{}\"", v.label);
        for o in ROBUSTNESS_OUTPUTS {
            let (flap, lag) = v.slopes[&o];
            csv += &format!(",{flap},{lag}");
        }
        csv += "\n";
    }
    w.text("stiffness_trends.csv", &csv)?;
    w.json("paper_like_trends.json", &r.paper_like_trends)?;
    w.json("trend_breakdowns.json", &r.trend_breakdowns)
}

fn optimisation(w: &mut Writer, r: &Results) -> Result<(), ReproduceError> {
    let o = &r.optimisation;
    let mut csv = String::from("load,baseline,optimum,change_percent\n");
    for c in LoadComponent::ALL {
        let k = c.index();
        csv += &format!(
            "{},{},{},{}\n",
            Output::hub_load(c, 4),
            o.start[k],
            o.end[k],
            100.0 * (o.end[k] / o.start[k] - 1.0)
        );
    }
    w.text("optimisation_loads.csv", &csv)?;
    let mut csv = String::from(
        "iteration,objective,max_violation,stationarity,trust_radius,outcome,evaluations\n",
    );
    for h in &o.history {
        csv += &format!(
            "{},{},{},{},{},{:?},{}\n",
            h.iteration,
            h.objective,
            h.max_violation,
            h.kkt.stationarity,
            h.trust_radius,
            h.outcome,
            h.evaluations
        );
    }
    w.text("optimisation_history.csv", &csv)?;
    w.text("optimum.json", &(o.optimum.to_json() + "\n"))?;
    w.json("optimum_stability.json", &o.stability)?;
    plots::bar_chart(
        &w.path("optimisation_loads.svg"),
        &BarChart {
            title: "Optimisation: 4P hub loads over the baseline's",
            y_label: "4P load / baseline",
            categories: COMPONENTS.iter().map(|c| format!("{c} 4P")).collect(),
            series: vec![
                ("baseline".to_string(), vec![1.0; 6]),
                (
                    "optimum".to_string(),
                    (0..6).map(|k| o.end[k] / o.start[k]).collect(),
                ),
            ],
        },
    )?;
    Ok(())
}
