//! SVG plots (plotters, SVG backend: text goes into the file as `<text>`, so no system
//! fonts are needed).

use std::path::Path;

use plotters::prelude::*;

/// One named curve.
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
    /// Draw dashed and grey (reference lines such as n/rev).
    pub reference: bool,
}

/// A line chart.
pub struct LineChart<'a> {
    /// Title above the plot.
    pub title: &'a str,
    /// x-axis label.
    pub x_label: &'a str,
    /// y-axis label.
    pub y_label: &'a str,
    /// x range.
    pub x_range: (f64, f64),
    /// y range.
    pub y_range: (f64, f64),
    /// The curves.
    pub series: Vec<Series>,
}

/// `points` cut to the band `low ≤ y ≤ high`: a stretch outside it becomes a gap (a
/// non-finite point), and where the curve leaves or enters the band the crossing, found
/// by linear interpolation, ends or starts the drawn run, so the line stops at the edge
/// rather than running along it.
pub fn clip(points: &[(f64, f64)], (low, high): (f64, f64)) -> Vec<(f64, f64)> {
    let inside = |y: f64| (low..=high).contains(&y);
    let gap = (f64::NAN, f64::NAN);
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(points.len());
    for (k, &(x, y)) in points.iter().enumerate() {
        if k > 0 {
            let (x0, y0) = points[k - 1];
            if inside(y0) != inside(y) && y0.is_finite() && y.is_finite() {
                let edge = if inside(y0) {
                    if y > high { high } else { low }
                } else if y0 > high {
                    high
                } else {
                    low
                };
                let crossing = (x0 + (x - x0) * (edge - y0) / (y - y0), edge);
                if inside(y0) {
                    out.push(crossing);
                    out.push(gap);
                } else {
                    out.push(crossing);
                }
            }
        }
        if inside(y) {
            out.push((x, y));
        } else if out.last().is_some_and(|p| p.1.is_finite()) || out.is_empty() {
            out.push(gap);
        }
    }
    out
}

/// The band the fan diagram plots, /rev of the design speed: up to just above 6/rev at
/// 120% speed, the resonances that matter.
pub const FAN_FREQUENCY_RANGE: (f64, f64) = (0.0, 8.0);

/// The fan diagram's curves as drawn: the 1 to 6/rev lines, then one curve per mode,
/// labelled as at the design speed, clipped to [`FAN_FREQUENCY_RANGE`] (a mode wholly
/// above it, an axial one, is not drawn).
pub fn fan_series(diagram: &crate::modes::FanDiagram) -> Vec<Series> {
    let top = diagram.speeds.last().copied().unwrap_or(1.0);
    let mut series: Vec<Series> = (1..=6)
        .map(|n| Series {
            label: format!("{n}/rev"),
            points: vec![(0.0, 0.0), (top, top * n as f64)],
            reference: true,
        })
        .collect();
    for curve in &diagram.curves {
        let points: Vec<(f64, f64)> = diagram
            .speeds
            .iter()
            .copied()
            .zip(curve.frequencies.iter().copied())
            .collect();
        series.push(Series {
            label: crate::stability::mode_name(curve.kind, curve.kind_index),
            points: clip(&points, FAN_FREQUENCY_RANGE),
            reference: false,
        });
    }
    series
}

/// Error writing a plot.
#[derive(Debug, thiserror::Error)]
#[error("{file}: cannot write the plot: {message}")]
pub struct PlotError {
    /// The file.
    pub file: String,
    /// What went wrong.
    pub message: String,
}

/// Ten colours (Tableau's), so that the hub-load phasors' nine parts never share one.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
];

/// How a set of markers is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum MarkerShape {
    /// A filled dot.
    Dot,
    /// An open ring (points that are not valid results, such as unstable cases).
    Ring,
    /// A cross (points where there is no result at all).
    Cross,
}

/// Points drawn as markers, not joined.
pub(crate) struct Markers {
    /// Legend label (`None`: no legend entry).
    pub label: Option<String>,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
    /// The shape.
    pub shape: MarkerShape,
    /// `Some(k)`: the colour of the k-th non-reference series; `None`: black.
    pub colour: Option<usize>,
}

/// The range of `values` (non-finite ones ignored) widened by 10% of its span on each
/// side, so that no point sits on the frame; a flat or empty set gets a unit-sized span.
pub(crate) fn padded_range(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let (low, high) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
    if !low.is_finite() {
        return (0.0, 1.0);
    }
    let span = high - low;
    let pad = if span > 0.0 {
        0.1 * span
    } else {
        0.1 * low.abs().max(1e-12)
    };
    (low - pad, high + pad)
}

/// The runs of finite points of a curve: a non-finite y is a gap in the line.
fn segments(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    points
        .split(|p| !(p.0.is_finite() && p.1.is_finite()))
        .filter(|run| !run.is_empty())
        .map(|run| run.to_vec())
        .collect()
}

/// Writes a drawn chart to `path` whole (see [`crate::files::write_atomic`]): a run
/// killed mid-plot leaves the previous plot or none, never half of one.
fn write_svg(path: &Path, svg: &str) -> Result<(), PlotError> {
    crate::files::write_atomic(path, svg.as_bytes()).map_err(|e| PlotError {
        file: path.display().to_string(),
        message: e.to_string(),
    })
}

/// Draws the legend of a chart's labelled series at `position`, then the drawing.
fn legend_and_present<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    ctx: &mut ChartContext<'a, DB, CT>,
    root: &DrawingArea<DB, plotters::coord::Shift>,
    position: SeriesLabelPosition,
) -> Result<(), String> {
    ctx.configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(position)
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

/// Writes `chart` to `path` as SVG. A point with a non-finite coordinate breaks its
/// curve (it is not drawn, and its neighbours are not joined across it).
pub fn line_chart(path: &Path, chart: &LineChart) -> Result<(), PlotError> {
    line_chart_with_markers(path, chart, &[])
}

/// Writes `chart` to `path` as SVG with `markers` drawn over its curves.
pub(crate) fn line_chart_with_markers(
    path: &Path,
    chart: &LineChart,
    markers: &[Markers],
) -> Result<(), PlotError> {
    let file = path.display().to_string();
    let fail = |e: &dyn std::fmt::Display| PlotError {
        file: file.clone(),
        message: e.to_string(),
    };
    let mut svg = String::new();
    let root = SVGBackend::with_string(&mut svg, (800, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let mut ctx = ChartBuilder::on(&root)
        .caption(chart.title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(
            chart.x_range.0..chart.x_range.1,
            chart.y_range.0..chart.y_range.1,
        )
        .map_err(|e| fail(&e))?;
    ctx.configure_mesh()
        .x_desc(chart.x_label)
        .y_desc(chart.y_label)
        .draw()
        .map_err(|e| fail(&e))?;
    let mut colour = 0;
    for s in &chart.series {
        if s.reference {
            let style = RGBColor(160, 160, 160).stroke_width(1);
            for run in segments(&s.points) {
                ctx.draw_series(DashedLineSeries::new(run, 6, 4, style))
                    .map_err(|e| fail(&e))?;
            }
        } else {
            let c = PALETTE[colour % PALETTE.len()];
            colour += 1;
            for (k, run) in segments(&s.points).into_iter().enumerate() {
                let drawn = ctx
                    .draw_series(LineSeries::new(run, c.stroke_width(2)))
                    .map_err(|e| fail(&e))?;
                // One legend entry per curve, however many pieces it is drawn in.
                if k == 0 {
                    drawn.label(s.label.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    });
                }
            }
        }
    }
    for m in markers {
        let c = m.colour.map_or(BLACK, |k| PALETTE[k % PALETTE.len()]);
        let points = m
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite());
        let label = m.label.clone();
        // Each shape is its own element type, so each arm draws and labels its own.
        match m.shape {
            MarkerShape::Dot => {
                let drawn = ctx
                    .draw_series(points.map(|p| Circle::new(p, 3, c.filled())))
                    .map_err(|e| fail(&e))?;
                if let Some(label) = label {
                    drawn
                        .label(label)
                        .legend(move |(x, y)| Circle::new((x + 10, y), 3, c.filled()));
                }
            }
            MarkerShape::Ring => {
                let drawn = ctx
                    .draw_series(points.map(|p| Circle::new(p, 6, c.stroke_width(2))))
                    .map_err(|e| fail(&e))?;
                if let Some(label) = label {
                    drawn
                        .label(label)
                        .legend(move |(x, y)| Circle::new((x + 10, y), 6, c.stroke_width(2)));
                }
            }
            MarkerShape::Cross => {
                let drawn = ctx
                    .draw_series(points.map(|p| Cross::new(p, 6, c.stroke_width(2))))
                    .map_err(|e| fail(&e))?;
                if let Some(label) = label {
                    drawn
                        .label(label)
                        .legend(move |(x, y)| Cross::new((x + 10, y), 6, c.stroke_width(2)));
                }
            }
        }
    }
    legend_and_present(&mut ctx, &root, SeriesLabelPosition::UpperLeft).map_err(|e| fail(&e))?;
    drop((ctx, root));
    write_svg(path, &svg)
}

/// A grouped bar chart: one group per category, one bar per series in each group.
pub struct BarChart<'a> {
    /// Title above the plot.
    pub title: &'a str,
    /// y-axis label.
    pub y_label: &'a str,
    /// Category labels along x.
    pub categories: Vec<String>,
    /// (legend label, one value per category).
    pub series: Vec<(String, Vec<f64>)>,
}

/// Writes `chart` to `path` as SVG.
pub fn bar_chart(path: &Path, chart: &BarChart) -> Result<(), PlotError> {
    let file = path.display().to_string();
    let fail = |e: &dyn std::fmt::Display| PlotError {
        file: file.clone(),
        message: e.to_string(),
    };
    let groups = chart.categories.len();
    let bars = chart.series.len().max(1);
    let (mut low, mut high) = (0.0_f64, 0.0_f64);
    for (_, values) in &chart.series {
        for &v in values {
            low = low.min(v);
            high = high.max(v);
        }
    }
    let span = (high - low).max(1e-30);
    // Many categories get a wider chart and labels turned upright.
    let width = (100 + 34 * groups as u32).max(800);
    let crowded = groups > 10;
    let mut svg = String::new();
    let root = SVGBackend::with_string(&mut svg, (width, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let mut ctx = ChartBuilder::on(&root)
        .caption(chart.title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(if crowded { 110 } else { 45 })
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..groups as f64, (low - 0.05 * span)..(high + 0.1 * span))
        .map_err(|e| fail(&e))?;
    let categories = chart.categories.clone();
    let label_style = if crowded {
        ("sans-serif", 13)
            .into_font()
            .transform(FontTransform::Rotate90)
    } else {
        ("sans-serif", 13).into_font()
    };
    ctx.configure_mesh()
        .disable_x_mesh()
        .x_label_style(label_style)
        .x_labels(groups * 2 + 1)
        .x_label_formatter(&move |x| {
            let k = (x - 0.5).round();
            if (x - 0.5 - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < categories.len() {
                categories[k as usize].clone()
            } else {
                String::new()
            }
        })
        .y_desc(chart.y_label)
        .draw()
        .map_err(|e| fail(&e))?;
    let width = 0.8 / bars as f64;
    for (s, (label, values)) in chart.series.iter().enumerate() {
        let c = PALETTE[s % PALETTE.len()];
        ctx.draw_series(values.iter().enumerate().map(|(g, &v)| {
            let x0 = g as f64 + 0.1 + s as f64 * width;
            Rectangle::new([(x0, 0.0), (x0 + width * 0.9, v)], c.filled())
        }))
        .map_err(|e| fail(&e))?
        .label(label.clone())
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], c.filled()));
    }
    legend_and_present(&mut ctx, &root, SeriesLabelPosition::UpperRight).map_err(|e| fail(&e))?;
    drop((ctx, root));
    write_svg(path, &svg)
}

/// The paper's Fig. 1: harmonics 1P–6P of one blade's radial and vertical root shears and
/// flap moment in the rotating frame; `amplitudes(component)` gives the six amplitudes of
/// a root-load component (0 radial shear, 2 vertical shear, 4 flap moment).
pub fn root_load_harmonics(
    path: &Path,
    title: &str,
    amplitudes: &dyn Fn(usize) -> Vec<f64>,
) -> Result<(), PlotError> {
    bar_chart(
        path,
        &BarChart {
            title,
            y_label: "amplitude (m0Ω²R², m0Ω²R³)",
            categories: (1..=6).map(|n| format!("{n}P")).collect(),
            series: vec![
                ("F_xR radial shear".to_string(), amplitudes(0)),
                ("F_zR vertical shear".to_string(), amplitudes(2)),
                ("M_yR flap moment".to_string(), amplitudes(4)),
            ],
        },
    )
}

/// One arrow of a phasor diagram, in the (cos, sin) plane of a harmonic.
pub(crate) struct Arrow {
    /// Legend label.
    pub label: String,
    /// Tail.
    pub from: (f64, f64),
    /// Head.
    pub to: (f64, f64),
    /// `Some(k)`: the k-th palette colour; `None`: black, drawn heavier (the total).
    pub colour: Option<usize>,
}

/// A phasor diagram: arrows in the plane of a harmonic's cosine (x) and sine (y) parts,
/// on equal scales so that angles and lengths read true.
pub(crate) struct PhasorChart<'a> {
    /// Title above the plot.
    pub title: &'a str,
    /// The unit of both axes.
    pub unit: &'a str,
    /// The arrows, drawn in order.
    pub arrows: Vec<Arrow>,
}

/// Writes `chart` to `path` as SVG.
pub(crate) fn phasor_chart(path: &Path, chart: &PhasorChart) -> Result<(), PlotError> {
    let file = path.display().to_string();
    let fail = |e: &dyn std::fmt::Display| PlotError {
        file: file.clone(),
        message: e.to_string(),
    };
    let reach = chart
        .arrows
        .iter()
        .flat_map(|a| [a.from.0, a.from.1, a.to.0, a.to.1])
        .filter(|v| v.is_finite())
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    let r = if reach > 0.0 { 1.15 * reach } else { 1.0 };
    let mut svg = String::new();
    let root = SVGBackend::with_string(&mut svg, (760, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let mut ctx = ChartBuilder::on(&root)
        .caption(chart.title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(-r..r, -r..r)
        .map_err(|e| fail(&e))?;
    ctx.configure_mesh()
        .x_desc(format!("cosine part ({})", chart.unit))
        .y_desc(format!("sine part ({})", chart.unit))
        .draw()
        .map_err(|e| fail(&e))?;
    let grey = RGBColor(160, 160, 160);
    ctx.draw_series([
        PathElement::new(vec![(-r, 0.0), (r, 0.0)], grey.stroke_width(1)),
        PathElement::new(vec![(0.0, -r), (0.0, r)], grey.stroke_width(1)),
    ])
    .map_err(|e| fail(&e))?;
    let head = 0.035 * r;
    for a in &chart.arrows {
        let (c, width) = a
            .colour
            .map_or((BLACK, 3), |k| (PALETTE[k % PALETTE.len()], 2));
        let (dx, dy) = (a.to.0 - a.from.0, a.to.1 - a.from.1);
        let length = dx.hypot(dy);
        let mut lines = vec![PathElement::new(vec![a.from, a.to], c.stroke_width(width))];
        if length > 0.0 {
            // Two barbs at ±25° back from the head.
            let (ux, uy) = (dx / length, dy / length);
            let (s, co) = 25f64.to_radians().sin_cos();
            let h = head.min(0.5 * length);
            for sign in [-1.0, 1.0] {
                let bx = -(ux * co - sign * uy * s) * h;
                let by = -(sign * ux * s + uy * co) * h;
                lines.push(PathElement::new(
                    vec![a.to, (a.to.0 + bx, a.to.1 + by)],
                    c.stroke_width(width),
                ));
            }
        }
        ctx.draw_series(lines)
            .map_err(|e| fail(&e))?
            .label(a.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(width))
            });
    }
    legend_and_present(&mut ctx, &root, SeriesLabelPosition::UpperLeft).map_err(|e| fail(&e))?;
    drop((ctx, root));
    write_svg(path, &svg)
}
