//! SVG figures (plotters): axes labelled in the paper's variables, solid / dotted / dashed lines,
//! point clouds, optional fixed axis ranges (zoom windows, Fig. 4) and a logarithmic y axis
//! (PSD, Fig. 6). Only built when a command is asked for `--svg`.

use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::series::DashedLineSeries;

/// A figure that could not be drawn: the message of plotters' SVG backend (or of the model
/// whose coordinates a figure names).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct PlotError {
    /// What failed.
    pub message: String,
}

impl PlotError {
    /// The error of a failed drawing call.
    pub fn draw(e: impl std::fmt::Display) -> PlotError {
        PlotError {
            message: e.to_string(),
        }
    }
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Solid line (stable branches, time histories).
    Solid,
    /// Dashed line (unstable branches; the paper's "broken line").
    Dashed,
    /// Dotted line (the paper's second curve in overlays, Figs. 3, 4, 7a).
    Dotted,
    /// Hollow circles (stroboscopic point clouds, Fig. 10: "marked with a black circle").
    Circles,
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
    /// Fixed x-axis range `(min, max)` (default `None`: the data's range plus 3 %). Lines are
    /// clipped to the plotted area.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y-axis range `(min, max)` (default `None`), in data units even when `log_y`.
    pub y_range: Option<(f64, f64)>,
    /// Logarithmic y axis (default `false`): points with `y <= 0` are not drawn; tick labels
    /// are powers of ten.
    pub log_y: bool,
}

impl Figure {
    /// A figure with automatic linear axes.
    pub fn new(
        title: impl Into<String>,
        xlabel: impl Into<String>,
        ylabel: impl Into<String>,
        series: Vec<Series>,
    ) -> Figure {
        Figure {
            title: title.into(),
            xlabel: xlabel.into(),
            ylabel: ylabel.into(),
            series,
            x_range: None,
            y_range: None,
            log_y: false,
        }
    }
}

fn color(i: usize) -> RGBColor {
    [
        BLACK,
        RGBColor(200, 30, 30),
        RGBColor(30, 60, 200),
        RGBColor(130, 130, 130),
        RGBColor(20, 140, 60),
    ][i % 5]
}

fn bounds(fig: &Figure) -> ((f64, f64), (f64, f64)) {
    let (x, y) = data_bounds(fig);
    let ty = |v: f64| if fig.log_y { v.log10() } else { v };
    let x = fig
        .x_range
        .filter(|r| r.0.is_finite() && r.1.is_finite() && r.1 > r.0)
        .unwrap_or(x);
    let y = fig
        .y_range
        .map(|r| (ty(r.0), ty(r.1)))
        .filter(|r| r.0.is_finite() && r.1.is_finite() && r.1 > r.0)
        .unwrap_or(y);
    (x, y)
}

/// The series transformed to plot coordinates (`log10 y` on a log axis).
fn plotted(fig: &Figure, s: &Series) -> Vec<(f64, f64)> {
    if fig.log_y {
        s.points
            .iter()
            .map(|&(x, y)| (x, if y > 0.0 { y.log10() } else { f64::NAN }))
            .collect()
    } else {
        s.points.clone()
    }
}

fn data_bounds(fig: &Figure) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    let transformed: Vec<Vec<(f64, f64)>> = fig.series.iter().map(|s| plotted(fig, s)).collect();
    for s in &transformed {
        for &(x, y) in s {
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
        let d = if b > a {
            0.03 * (b - a)
        } else {
            0.5 * a.abs().max(1.0)
        };
        (a - d, b + d)
    };
    (pad(x0, x1), pad(y0, y1))
}

/// Clip a polyline to the rectangle `[x0, x1] x [y0, y1]` (Liang-Barsky per segment): parts
/// outside are replaced by breaks (NaN points), crossings are interpolated onto the border.
fn clip(points: &[(f64, f64)], (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> Vec<(f64, f64)> {
    let inside = |p: (f64, f64)| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1;
    let brk = (f64::NAN, f64::NAN);
    let mut out = Vec::with_capacity(points.len());
    for (i, &p) in points.iter().enumerate() {
        let finite = p.0.is_finite() && p.1.is_finite();
        let prev = if i > 0 { Some(points[i - 1]) } else { None };
        let prev = prev.filter(|q| q.0.is_finite() && q.1.is_finite());
        match (prev, finite) {
            (_, false) => out.push(brk),
            (None, true) => out.push(if inside(p) { p } else { brk }),
            (Some(q), true) => {
                // Segment q -> p, parameter t in [0, 1].
                let (dx, dy) = (p.0 - q.0, p.1 - q.1);
                let (mut t0, mut t1) = (0.0f64, 1.0f64);
                let mut visible = true;
                for (pp, qq) in [
                    (-dx, q.0 - x0),
                    (dx, x1 - q.0),
                    (-dy, q.1 - y0),
                    (dy, y1 - q.1),
                ] {
                    if pp == 0.0 {
                        if qq < 0.0 {
                            visible = false;
                        }
                    } else {
                        let r = qq / pp;
                        if pp < 0.0 {
                            t0 = t0.max(r);
                        } else {
                            t1 = t1.min(r);
                        }
                    }
                }
                if !visible || t0 > t1 {
                    out.push(brk);
                    continue;
                }
                if t0 > 0.0 {
                    out.push(brk);
                    out.push((q.0 + t0 * dx, q.1 + t0 * dy));
                }
                if t1 < 1.0 {
                    out.push((q.0 + t1 * dx, q.1 + t1 * dy));
                    out.push(brk);
                } else {
                    out.push(p);
                }
            }
        }
    }
    out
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

/// A tick label: the value rounded to 10 significant digits and printed in its shortest form,
/// so that tick positions such as `0.1 + 0.7` show as `0.8`, not `0.7999999999999999`.
fn tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let e = v.abs().log10().floor() as i32;
    let f = 10f64.powi(9 - e);
    format!("{}", (v * f).round() / f)
}

/// Render the figure to SVG text (800 x 560 px).
///
/// # Errors
/// [`PlotError`] if plotters fails to draw.
pub fn render_svg(fig: &Figure) -> Result<String, PlotError> {
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (800, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(PlotError::draw)?;
        let ((x0, x1), (y0, y1)) = bounds(fig);
        let log_y = fig.log_y;
        let ylab = move |v: &f64| {
            if log_y {
                format!("1e{v:.1}").replace(".0", "")
            } else {
                tick(*v)
            }
        };
        let xlab = |v: &f64| tick(*v);
        let mut chart = ChartBuilder::on(&root)
            .caption(&fig.title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(PlotError::draw)?;
        chart
            .configure_mesh()
            .x_desc(&fig.xlabel)
            .y_desc(&fig.ylabel)
            .y_label_formatter(&ylab)
            .x_label_formatter(&xlab)
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(PlotError::draw)?;
        let mut legend = false;
        let inside = |p: &(f64, f64)| {
            p.0.is_finite() && p.1.is_finite() && p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1
        };
        for s in &fig.series {
            let c = color(s.color);
            let label = s.label.clone();
            let pts = plotted(fig, s);
            let line = clip(&pts, (x0, x1), (y0, y1));
            let drawn = match s.style {
                Style::Solid | Style::Dashed | Style::Dotted => {
                    let mut last = None;
                    for r in runs(&line) {
                        let pen = c.stroke_width(2);
                        let drawn = match s.style {
                            Style::Dashed => chart.draw_series(DashedLineSeries::new(r, 6, 4, pen)),
                            Style::Dotted => chart.draw_series(DashedLineSeries::new(r, 2, 3, pen)),
                            _ => chart.draw_series(LineSeries::new(r, pen)),
                        };
                        last = Some(drawn.map_err(PlotError::draw)?);
                    }
                    last
                }
                Style::Circles => Some(
                    chart
                        .draw_series(
                            pts.iter()
                                .filter(|p| inside(p))
                                .map(|&p| Circle::new(p, 2, c.stroke_width(1))),
                        )
                        .map_err(PlotError::draw)?,
                ),
                Style::Points => Some(
                    chart
                        .draw_series(
                            pts.iter()
                                .filter(|p| inside(p))
                                .map(|&p| Circle::new(p, 1, c.filled())),
                        )
                        .map_err(PlotError::draw)?,
                ),
                Style::Markers => Some(
                    chart
                        .draw_series(
                            pts.iter()
                                .filter(|p| inside(p))
                                .map(|&p| Cross::new(p, 6, c.stroke_width(2))),
                        )
                        .map_err(PlotError::draw)?,
                ),
            };
            if let (Some(d), false) = (drawn, label.is_empty()) {
                legend = true;
                // The legend sample shows the line style.
                let d = d.label(label);
                match s.style {
                    Style::Dashed => {
                        d.legend(move |(x, y)| {
                            DashedPathElement::new(
                                vec![(x, y), (x + 18, y)],
                                5,
                                3,
                                c.stroke_width(2),
                            )
                        });
                    }
                    Style::Dotted => {
                        d.legend(move |(x, y)| {
                            DashedPathElement::new(
                                vec![(x, y), (x + 18, y)],
                                2,
                                3,
                                c.stroke_width(2),
                            )
                        });
                    }
                    _ => {
                        d.legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                        });
                    }
                }
            }
        }
        if legend {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperLeft)
                .draw()
                .map_err(PlotError::draw)?;
        }
        root.present().map_err(PlotError::draw)?;
    }
    Ok(buf)
}

/// A two-parameter map figure (the classic period map): one filled rectangle per cell, its
/// colour picked by class, a legend of the classes, and optional curves drawn over the cells.
#[derive(Debug, Clone)]
pub struct MapFigure {
    /// Title (one line).
    pub title: String,
    /// x-axis label (the first parameter).
    pub xlabel: String,
    /// y-axis label (the second parameter).
    pub ylabel: String,
    /// `(x, y)` cell centres with an index into `classes`.
    pub cells: Vec<(f64, f64, usize)>,
    /// Cell width and height (data units; the spacing of the grid).
    pub cell_size: (f64, f64),
    /// Legend entries `(label, (r, g, b))`, one per class, in legend order.
    pub classes: Vec<(String, (u8, u8, u8))>,
    /// Curves drawn over the cells (grazing, bifurcation curves), with their legend labels
    /// (default none; a line is broken where a point is not finite).
    pub curves: Vec<Series>,
}

/// Render a map figure to SVG text (900 x 620 px; the legend right of the plot area).
///
/// # Errors
/// [`PlotError`] if plotters fails to draw.
pub fn render_map_svg(fig: &MapFigure) -> Result<String, PlotError> {
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (900, 620)).into_drawing_area();
        root.fill(&WHITE).map_err(PlotError::draw)?;
        let (plot, side) = root.split_horizontally(720);
        let (dx, dy) = (fig.cell_size.0.abs(), fig.cell_size.1.abs());
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for &(x, y, _) in &fig.cells {
            x0 = x0.min(x - dx / 2.0);
            x1 = x1.max(x + dx / 2.0);
            y0 = y0.min(y - dy / 2.0);
            y1 = y1.max(y + dy / 2.0);
        }
        if !(x0.is_finite() && x1 > x0) {
            (x0, x1) = (x0.min(0.0), x0.max(0.0) + 1.0);
        }
        if !(y0.is_finite() && y1 > y0) {
            (y0, y1) = (y0.min(0.0), y0.max(0.0) + 1.0);
        }
        let xlab = |v: &f64| tick(*v);
        let mut chart = ChartBuilder::on(&plot)
            .caption(&fig.title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(PlotError::draw)?;
        chart
            .configure_mesh()
            .x_desc(&fig.xlabel)
            .y_desc(&fig.ylabel)
            .x_label_formatter(&xlab)
            .y_label_formatter(&xlab)
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(PlotError::draw)?;
        let rgb = |i: usize| {
            let (r, g, b) = fig.classes.get(i).map(|c| c.1).unwrap_or((255, 255, 255));
            RGBColor(r, g, b)
        };
        chart
            .draw_series(fig.cells.iter().map(|&(x, y, c)| {
                Rectangle::new(
                    [(x - dx / 2.0, y - dy / 2.0), (x + dx / 2.0, y + dy / 2.0)],
                    rgb(c).filled(),
                )
            }))
            .map_err(PlotError::draw)?;
        for s in &fig.curves {
            let c = color(s.color);
            for r in runs(&clip(&s.points, (x0, x1), (y0, y1))) {
                chart
                    .draw_series(LineSeries::new(r, c.stroke_width(3)))
                    .map_err(PlotError::draw)?;
            }
        }
        // The legend: classes, then curves.
        let mut row = 0i32;
        let mut entry = |label: &str, fill: RGBColor, line: bool| -> Result<(), PlotError> {
            let y = 40 + 22 * row;
            if line {
                side.draw(&PathElement::new(
                    vec![(8, y + 7), (30, y + 7)],
                    fill.stroke_width(3),
                ))
                .map_err(PlotError::draw)?;
            } else {
                side.draw(&Rectangle::new([(8, y), (30, y + 14)], fill.filled()))
                    .map_err(PlotError::draw)?;
                side.draw(&Rectangle::new(
                    [(8, y), (30, y + 14)],
                    BLACK.stroke_width(1),
                ))
                .map_err(PlotError::draw)?;
            }
            side.draw(&Text::new(
                label.to_string(),
                (36, y),
                ("sans-serif", 13).into_font(),
            ))
            .map_err(PlotError::draw)?;
            row += 1;
            Ok(())
        };
        for (i, (label, _)) in fig.classes.iter().enumerate() {
            entry(label, rgb(i), false)?;
        }
        for s in fig.curves.iter().filter(|s| !s.label.is_empty()) {
            entry(&s.label, color(s.color), true)?;
        }
        root.present().map_err(PlotError::draw)?;
    }
    Ok(buf)
}
