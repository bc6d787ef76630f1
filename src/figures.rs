//! The SVG figures the commands draw from what the library computed: an analysis's tip
//! response and root-load harmonics, the paper's sensitivity bar charts, the fan
//! diagram. Each writes into a directory that must exist.

use std::path::Path;

use crate::analysis::Analysis;
use crate::modes::FanDiagram;
use crate::output::{LoadComponent, Output};
use crate::plots::{self, LineChart, PlotError, Series};
use crate::problem::Problem;
use crate::sensitivity::Sensitivities;
use crate::structure::DofKind;

/// The tip flap, lag and elastic twist against azimuth (`tip_*.svg`) and the paper's
/// Fig. 1, the harmonics of the root loads in the rotating frame
/// (`root_load_harmonics.svg`).
pub fn draw_analysis(dir: &Path, analysis: &Analysis) -> Result<(), PlotError> {
    let samples: Vec<f64> = (0..=360).map(|k| k as f64).collect();
    let tips: Vec<[f64; 3]> = samples
        .iter()
        .map(|&deg| {
            analysis
                .model
                .tip_response(&analysis.solution.nodal, deg.to_radians())
        })
        .collect();
    for (k, (file, title, label, scale)) in [
        ("tip_flap.svg", "Tip flap response", "w/R", 1.0),
        ("tip_lag.svg", "Tip lag response", "v/R", 1.0),
        (
            "tip_torsion.svg",
            "Tip elastic twist",
            "φ (deg)",
            180.0 / std::f64::consts::PI,
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let points: Vec<(f64, f64)> = samples
            .iter()
            .zip(&tips)
            .map(|(&d, t)| (d, t[k] * scale))
            .collect();
        let (low, high) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                (l.min(p.1), h.max(p.1))
            });
        let pad = 0.1 * (high - low).max(1e-9);
        plots::line_chart(
            &dir.join(file),
            &LineChart {
                title,
                x_label: "azimuth ψ (deg)",
                y_label: label,
                x_range: (0.0, 360.0),
                y_range: (low - pad, high + pad),
                series: vec![Series {
                    label: label.to_string(),
                    points,
                    reference: false,
                }],
            },
        )?;
    }
    // The paper's Fig. 1: harmonics of the radial and vertical root shears and the flap
    // moment in the rotating frame.
    let rotating = &analysis.hub_loads.rotating;
    let pick = |component: usize| {
        rotating
            .iter()
            .filter(|h| h.n > 0)
            .map(|h| h.amplitude()[component])
            .collect()
    };
    plots::root_load_harmonics(
        &dir.join("root_load_harmonics.svg"),
        "Harmonics of the blade root loads, rotating frame",
        &pick,
    )?;
    Ok(())
}

/// The paper's sensitivity figures: each a bar chart of one output's derivatives, the
/// analytic value beside the central difference, scaled by the variable's scale so that
/// the kinds compare. Figs. 2 and 3: the six kinds at the midspan element; Figs. 8 and 9:
/// every design variable.
pub fn draw_sensitivities(
    dir: &Path,
    problem: &Problem,
    analytic: &Sensitivities,
    fd: &Sensitivities,
) -> Result<(), PlotError> {
    let variables = problem.design_variables();
    let midspan = problem.blade.elements.len() / 2;
    let nb = problem.rotor.blades;
    let figures = [
        (
            "fig2_tip_flap.svg",
            Output::Tip {
                kind: DofKind::Flap,
                azimuth_deg: 0.0,
            },
            "Tip flap response at ψ = 0",
            true,
        ),
        (
            "fig3_vertical_shear.svg",
            Output::hub_load(LoadComponent::Fz, nb),
            "4P vertical hub shear",
            true,
        ),
        (
            "fig8_vertical_shear.svg",
            Output::hub_load(LoadComponent::Fz, nb),
            "4P vertical hub shear",
            false,
        ),
        (
            "fig9_rolling_moment.svg",
            Output::hub_load(LoadComponent::Mx, nb),
            "4P rolling hub moment",
            false,
        ),
    ];
    for (file, output, what, midspan_only) in figures {
        let (Some(a), Some(f)) = (analytic.outputs.get(&output), fd.outputs.get(&output)) else {
            continue;
        };
        let picked: Vec<usize> = (0..variables.len())
            .filter(|&j| !midspan_only || variables[j].element == midspan)
            .collect();
        let title = if midspan_only {
            format!("{what}: derivatives at element {midspan} (× variable scale)")
        } else {
            format!("{what}: derivatives (× variable scale)")
        };
        plots::bar_chart(
            &dir.join(file),
            &plots::BarChart {
                title: &title,
                y_label: "dO/dD × scale",
                categories: picked.iter().map(|&j| variables[j].name()).collect(),
                series: vec![
                    (
                        "analytic".to_string(),
                        picked
                            .iter()
                            .map(|&j| a.gradient[j] * variables[j].scale)
                            .collect(),
                    ),
                    (
                        "central differences".to_string(),
                        picked
                            .iter()
                            .map(|&j| f.gradient[j] * variables[j].scale)
                            .collect(),
                    ),
                ],
            },
        )?;
    }
    Ok(())
}

/// The fan (Campbell) diagram, 0 to 120% rotor speed, to the SVG file `out`.
pub fn draw_fan(out: &Path, diagram: &FanDiagram) -> Result<(), PlotError> {
    let series = plots::fan_series(diagram);
    plots::line_chart(
        out,
        &LineChart {
            title: "Fan diagram: rotating natural frequencies",
            x_label: "rotor speed Ω/Ω₀",
            y_label: "frequency ω/Ω₀",
            x_range: (0.0, 1.2),
            y_range: plots::FAN_FREQUENCY_RANGE,
            series,
        },
    )?;
    Ok(())
}
