//! SVG figures (plotters): axes labelled in the paper's variables, solid / dashed lines and point
//! clouds. Only built when a command is asked for `--svg`.

use plotters::prelude::*;
use plotters::series::DashedLineSeries;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Solid line (stable branches, time histories).
    Solid,
    /// Dashed line (unstable branches).
    Dashed,
    /// Small dots (section points, brute-force diagrams).
    Points,
    /// Larger crosses (bifurcation markers).
    Markers,
}

/// One series of a figure.
#[derive(Debug, Clone)]
pub struct Series {
    /// `(x, y)` points; a line is broken where a point is not finite.
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub style: Style,
    /// Colour index into a small palette (0 black, 1 red, 2 blue, 3 grey, 4 green).
    pub color: usize,
    /// Legend label (empty: none).
    pub label: String,
}

/// A two-dimensional figure.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Title (one line).
    pub title: String,
    /// x-axis label, e.g. `omega` or `x_c`.
    pub xlabel: String,
    /// y-axis label, e.g. `v (impact velocity)`.
    pub ylabel: String,
    /// The series, drawn in order.
    pub series: Vec<Series>,
}

fn color(i: usize) -> RGBColor {
    [BLACK, RGBColor(200, 30, 30), RGBColor(30, 60, 200), RGBColor(130, 130, 130), RGBColor(20, 140, 60)][i % 5]
}

fn bounds(fig: &Figure) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for s in &fig.series {
        for &(x, y) in &s.points {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if !x0.is_finite() {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let pad = |a: f64, b: f64| {
        let d = if b > a { 0.03 * (b - a) } else { 0.5 * a.abs().max(1.0) };
        (a - d, b + d)
    };
    (pad(x0, x1), pad(y0, y1))
}

/// Split a polyline at non-finite points.
fn runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = vec![Vec::new()];
    for &p in points {
        if p.0.is_finite() && p.1.is_finite() {
            if let Some(r) = out.last_mut() {
                r.push(p);
            }
        } else if out.last().is_some_and(|r| !r.is_empty()) {
            out.push(Vec::new());
        }
    }
    out.retain(|r| !r.is_empty());
    out
}

/// Render the figure to SVG text (800 x 560 px).
///
/// # Errors
/// A message if plotters fails to draw.
pub fn render_svg(fig: &Figure) -> Result<String, String> {
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (800, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let ((x0, x1), (y0, y1)) = bounds(fig);
        let mut chart = ChartBuilder::on(&root)
            .caption(&fig.title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(&fig.xlabel)
            .y_desc(&fig.ylabel)
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| e.to_string())?;
        let mut legend = false;
        for s in &fig.series {
            let c = color(s.color);
            let label = s.label.clone();
            let drawn = match s.style {
                Style::Solid => {
                    let mut last = None;
                    for r in runs(&s.points) {
                        last = Some(chart.draw_series(LineSeries::new(r, c.stroke_width(2))).map_err(|e| e.to_string())?);
                    }
                    last
                }
                Style::Dashed => {
                    let mut last = None;
                    for r in runs(&s.points) {
                        last = Some(chart.draw_series(DashedLineSeries::new(r, 6, 4, c.stroke_width(2))).map_err(|e| e.to_string())?);
                    }
                    last
                }
                Style::Points => Some(
                    chart
                        .draw_series(s.points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()).map(|&p| Circle::new(p, 1, c.filled())))
                        .map_err(|e| e.to_string())?,
                ),
                Style::Markers => Some(
                    chart
                        .draw_series(s.points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()).map(|&p| Cross::new(p, 6, c.stroke_width(2))))
                        .map_err(|e| e.to_string())?,
                ),
            };
            if let (Some(d), false) = (drawn, label.is_empty()) {
                legend = true;
                d.label(label).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
            }
        }
        if legend {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperLeft)
                .draw()
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(buf)
}
