//! `basin`: basins of attraction by brute force (on a beam in the `(phase, v_c)` or `(x_c, v_c)`
//! plane through the saddle), with the stable half-manifolds (s.d.o.f.)
//! overlaid: the foci next to a saddle and every other attractor a cell reaches (classified as
//! the period maps are); shardable by cell (`--shard K/N --out FILE`, joined by `merge`). The
//! numerics are [`crate::manifold::basin`].

use super::manifold::{
    check_common, default_length, default_transient, half_manifolds, invalid, lift_near, plot_axes,
    setup,
};
use super::report::{line, report, Outputs, Run};
use super::SceneError;
use crate::manifold::basin::{
    self, distance_to_stable, Basin, BasinCell, BasinDoc, BasinPlane, BasinSettings, BasinStudy,
};
use crate::manifold::{HalfManifold, Resolution, Stability};
use crate::model::{ModelConfig, ModelKind};
use crate::poincare::SectionKind;
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

/// The most cells per axis of a basin picture (2000: 4e6 cells).
pub const MAX_GRID: usize = 2000;

/// The arclength of the overlaid stable half-manifolds: as given, else 10 on a 2-D section and
/// 0 on a beam's.
///
/// # Errors
/// [`SceneError::InvalidValue`] for a length above 0 on a beam.
fn overlay_length(t: &BasinTask, flat: bool) -> Result<f64, SceneError> {
    match (t.length, flat) {
        (Some(l), false) if l > 0.0 => Err(invalid(
            "length",
            l,
            "0 on a beam (its saddle's stable manifold is a hypersurface of the section; the \
             1-D half-manifolds are not its cut with the picture's plane)",
        )),
        (Some(l), _) => Ok(l),
        (None, true) => Ok(default_length()),
        (None, false) => Ok(0.0),
    }
}

pub(crate) fn default_grid() -> usize {
    100
}
pub(crate) fn default_max_iter() -> usize {
    3000
}

/// `basin`: basins of attraction of the foci by brute force, with the stable manifold overlaid.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
#[serde(deny_unknown_fields)]
pub struct BasinTask {
    /// Forcing frequency omega, in [1e-4, 1e4].
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub omega: f64,
    /// Section: impact or time.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, value_enum, default_value_t))]
    pub section: SectionKind,
    /// Reach the saddle by continuation from this omega (as for `manifold`).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub continue_from: Option<f64>,
    /// Map iterates of the transient from rest before Newton, 0..=1e6.
    #[serde(default = "default_transient")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = default_transient()))]
    pub transient: usize,
    /// Cells per axis (default 100, range 2..=2000; the command line's `--grid`, read as a
    /// signed integer so that a negative one is refused by this range).
    #[serde(default = "default_grid")]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub grid: usize,
    /// Window `[u0_min, u0_max, u1_min, u1_max]` (default: centred on the saddle, 6 times the
    /// largest focus offset in each coordinate, at most T wide in phase, `v >= 0` on Sigma; the
    /// command line parses `--window u0_min,u0_max,u1_min,u1_max`).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub window: Option<[f64; 4]>,
    /// Most map iterates per cell (default 3000, range 1..=1000000; `--max-iter` as `grid`).
    #[serde(default = "default_max_iter")]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub max_iter: usize,
    /// Arclength of the overlaid stable half-manifolds (default 10 on the s.d.o.f., 0 on a
    /// beam, which has none to overlay; 0: none).
    ///
    /// A beam's saddle's stable manifold is a hypersurface of the section, whose cut with the
    /// picture's plane (the basin boundary there) the 1-D stable half-manifolds are not; only 0
    /// is accepted there.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub length: Option<f64>,
    /// Write the figure (SVG).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub svg: Option<String>,
    /// Compute only the K-th of N parts (cells c = i * grid + j with c mod N = K - 1; needs
    /// --out). A part writes its document and no figure; `merge` joins the parts.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, value_name = "K/N"))]
    pub shard: Option<String>,
    /// Write the basin document (JSON; the input of `merge`).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub out: Option<String>,
}

impl BasinTask {
    /// The part to compute.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] for `shard`.
    pub fn part(&self) -> Result<crate::sweep::Shard, SceneError> {
        match &self.shard {
            None => Ok(crate::sweep::Shard::WHOLE),
            Some(s) => super::diagram::parse_shard(s),
        }
    }

    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<(), SceneError> {
        check_common(self.omega, self.continue_from, self.transient)?;
        if !(2..=MAX_GRID).contains(&self.grid) {
            return Err(invalid(
                "grid",
                self.grid,
                &format!("an integer in 2..={MAX_GRID}"),
            ));
        }
        if !(1..=1_000_000).contains(&self.max_iter) {
            return Err(invalid(
                "max_iter",
                self.max_iter,
                "an integer in 1..=1000000",
            ));
        }
        if let Some(w) = self.window {
            if !(w.iter().all(|z| z.is_finite()) && w[0] < w[1] && w[2] < w[3]) {
                return Err(invalid(
                    "window",
                    format!("{w:?}"),
                    "four finite numbers u0_min < u0_max, u1_min < u1_max",
                ));
            }
        }
        if let Some(l) = self.length {
            if !(l.is_finite() && (0.0..=1000.0).contains(&l)) {
                return Err(invalid("length", l, "a finite number in [0, 1000]"));
            }
        }
        if self.part()? != crate::sweep::Shard::WHOLE && self.out.is_none() {
            return Err(invalid(
                "out",
                "absent",
                "a file for the part's document when shard is a part K/N with N > 1",
            ));
        }
        Ok(())
    }
}

/// Report of the `basin` task.
#[derive(Debug, Clone, Serialize)]
pub struct BasinReport {
    /// Forcing frequency.
    pub omega: f64,
    /// Section.
    pub section: SectionKind,
    /// The saddle's coordinates.
    pub saddle: Vec<f64>,
    /// The foci next to the saddle (the known attractors; every attractor met, foci first, is
    /// in `basin.attractors`).
    pub attractors: Vec<[f64; 2]>,
    /// The settings used.
    pub settings: BasinSettings,
    /// On a beam, the two coordinates of the picture's plane through the saddle (every other
    /// section coordinate held at the saddle's value); absent on a 2-D section.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plane: Option<[String; 2]>,
    /// The basin picture's counts and labels.
    pub basin: Basin,
    /// Boundary cells (neighbours with different labels).
    pub boundary_cells: usize,
    /// Fraction of the boundary cells within 3 cell diagonals of the stable manifold (or a
    /// translate by T on Sigma), when it was computed.
    pub boundary_near_stable_manifold: Option<f64>,
    /// Arclengths of the overlaid stable half-manifolds (scaled).
    pub stable_arclengths: Vec<f64>,
    /// SVG text (written by the caller).
    #[serde(skip)]
    pub svg: Option<String>,
    /// The stable half-manifolds (not serialized).
    #[serde(skip)]
    pub stable_curves: Vec<Vec<DVector<f64>>>,
    /// The basin document (not serialized; written to `out`).
    #[serde(skip)]
    pub doc: Option<String>,
}

/// What a basin run resolved before the cells: the set-up, the study and its foci, the plotted
/// coordinates and the overlay's arclength.
struct Resolved {
    su: super::manifold::Setup,
    study: BasinStudy,
    /// The plotted coordinates' names on a beam (`None` on a 2-D section).
    plane: Option<[String; 2]>,
    length: f64,
}

/// The set-up of a basin picture: the saddle and foci, the plane (the section itself on the
/// s.d.o.f., the `(phase, v_c)` or `(x_c, v_c)` plane through the saddle on a beam), the window,
/// the capture radius, the foci's points on Sigma_t.
fn resolve(cfg: &ModelConfig, t: &BasinTask) -> Result<Resolved, crate::Error> {
    t.validate()?;
    // The s.d.o.f.'s sections are 2-D (the picture is the section), a beam's are not.
    let flat = cfg.model == ModelKind::Sdof;
    let length = overlay_length(t, flat)?;
    let su = setup(
        cfg,
        &crate::manifold::fixed::SaddleSearch {
            omega: t.omega,
            section: t.section,
            continue_from: t.continue_from,
            transient: t.transient,
            orbit: None,
            starts: super::census::default_starts(),
        },
    )?;
    if su.foci.is_empty() {
        return Err(crate::manifold::ManifoldError::NoFoci { omega: t.omega }.into());
    }
    let (axes, names) = plot_axes(cfg, t.section)?;
    let [a0, a1] = axes;
    let p = su.fp.saddle.coords.clone();
    let tp = su.tp;
    // Default window: centred on the saddle, 6 times the largest focus offset per coordinate
    // (the spirals of W^s around the foci reach about 5 times that at beta = 41.1), the phase
    // span at most T and v >= 0 on Sigma.
    let window = t.window.unwrap_or_else(|| {
        let d0 = su
            .foci
            .iter()
            .map(|f| (f[a0] - p[a0]).abs())
            .fold(0.0, f64::max)
            .max(1e-3 * su.scale[a0]);
        let d1 = su
            .foci
            .iter()
            .map(|f| (f[a1] - p[a1]).abs())
            .fold(0.0, f64::max)
            .max(1e-3 * su.scale[a1]);
        let h0 = match t.section {
            SectionKind::Impact => (6.0 * d0).min(0.5 * tp),
            SectionKind::Stroboscopic => 6.0 * d0,
        };
        let lo1 = if t.section == SectionKind::Impact {
            (p[a1] - 6.0 * d1).max(0.0)
        } else {
            p[a1] - 6.0 * d1
        };
        [p[a0] - h0, p[a0] + h0, lo1, p[a1] + 6.0 * d1]
    });
    // Capture radius: a quarter of the smallest scaled distance among the saddle and the foci
    // (all coordinates), so that a captured point is nearer its focus than halfway to anything
    // else.
    let mut pts: Vec<&DVector<f64>> = su.foci.iter().collect();
    pts.push(&p);
    let mut dmin = f64::INFINITY;
    for i in 0..pts.len() {
        for j in i + 1..pts.len() {
            let mut a = pts[i].clone();
            if t.section == SectionKind::Impact {
                a = lift_near(&a, pts[j], t.section, tp);
            }
            dmin = dmin.min(Resolution::new(su.scale.clone()).dist(&a, pts[j]));
        }
    }
    let settings = BasinSettings {
        window,
        grid: t.grid,
        max_iter: t.max_iter,
        capture: 0.25 * dmin,
        confirm: 10,
        scale: [su.scale[a0], su.scale[a1]],
        classify: crate::classify::ClassifySettings::default(),
    };
    let foci: Vec<[f64; 2]> = su.foci.iter().map(|f| [f[a0], f[a1]]).collect();
    let sys = cfg.build()?;
    let c = sys.dof(sys.reference_face());
    let strobe_axes = [c, sys.ndof() + c];
    // The foci on Sigma_t: from the section point to the next period start (on Sigma_t already
    // for a Sigma_t picture).
    let foci_t = match t.section {
        SectionKind::Stroboscopic => foci.clone(),
        SectionKind::Impact => {
            let mut strobe =
                crate::poincare::PoincareMap::new(&sys, t.omega, SectionKind::Stroboscopic)?;
            let mut out = Vec::new();
            for f in &su.foci {
                let mut st = su.map.state_from(f, 1000).ok_or_else(|| {
                    invalid(
                        "omega",
                        t.omega,
                        "an omega whose foci lie on the impact section",
                    )
                })?;
                strobe.to_section(&mut st)?;
                let q = strobe.coords(&st);
                out.push([q[strobe_axes[0]], q[strobe_axes[1]]]);
            }
            out
        }
    };
    let plane = (!flat).then(|| BasinPlane {
        axes,
        strobe_axes,
        through: p.iter().copied().collect(),
        foci: su
            .foci
            .iter()
            .map(|f| f.iter().copied().collect())
            .collect(),
        scale: su.scale.clone(),
    });
    let study = BasinStudy {
        omega: t.omega,
        section: t.section,
        continue_from: t.continue_from,
        transient: t.transient,
        settings,
        saddle: [p[a0], p[a1]],
        foci,
        foci_t,
        model: cfg.clone(),
        plane,
    };
    Ok(Resolved {
        su,
        study,
        plane: (!flat).then_some(names),
        length,
    })
}

/// Compute the cells of part `part` and their document.
fn compute_part(r: &Resolved, part: crate::sweep::Shard) -> BasinDoc {
    let st = &r.study;
    let held = basin::part_cells(st.settings.grid, part);
    let ends = basin::cell_ends_on(&r.su.map, st.omega, &st.plane(), &st.settings, &held);
    let cells = held
        .into_iter()
        .zip(ends)
        .map(|(index, end)| BasinCell { index, end })
        .collect();
    BasinDoc::new(st, part, cells)
}

fn doc_json(doc: &BasinDoc) -> Result<String, SceneError> {
    serde_json::to_string(doc).map_err(|e| SceneError::Io {
        path: "json".into(),
        message: e.to_string(),
    })
}

/// Run the `basin` task (on any model: a beam's picture is a plane through the saddle).
///
/// # Errors
/// Bad input (a stable overlay `length` above 0 on a beam), no saddle, a failed figure.
pub fn run_basin(cfg: &ModelConfig, t: &BasinTask) -> Result<BasinReport, crate::Error> {
    if t.part()? != crate::sweep::Shard::WHOLE {
        return Err(invalid(
            "shard",
            t.shard.as_deref().unwrap_or(""),
            "1/1 for the whole picture (a part K/N is computed by `prepare`, written to `out`)",
        )
        .into());
    }
    let r = resolve(cfg, t)?;
    let doc = compute_part(&r, crate::sweep::Shard::WHOLE);
    let b = doc.finish();
    let (su, window) = (&r.su, r.study.settings.window);
    let p = su.fp.saddle.coords.clone();
    let saddle2 = DVector::from_column_slice(&r.study.saddle);
    let tp = su.tp;
    let settings = r.study.settings.clone();
    let attractors = r.study.foci.clone();
    let bc = b.boundary_cells();
    let mut res = Resolution::new(su.scale.clone());
    res.max_length = r.length;
    // Only on a 2-D section (`overlay_length` is 0 on a beam's).
    let stable: Vec<HalfManifold> = if r.length > 0.0 {
        half_manifolds(cfg, su, t.omega, t.section, true, &res)?
            .into_iter()
            .filter(|c| c.1.kind == Stability::Stable)
            .map(|c| c.1)
            .collect()
    } else {
        Vec::new()
    };
    let stable_arclengths: Vec<f64> = stable.iter().map(|h| h.arclength).collect();
    let stable_curves: Vec<Vec<DVector<f64>>> = stable.into_iter().map(|h| h.points).collect();
    let near = (!stable_curves.is_empty() && !bc.is_empty()).then(|| {
        let h0 = (window[1] - window[0]) / t.grid as f64 / su.scale[0];
        let h1 = (window[3] - window[2]) / t.grid as f64 / su.scale[1];
        let tol = 3.0 * h0.hypot(h1);
        let ok = bc
            .iter()
            .filter(|&&(i, j)| {
                let c = b.center(i, j);
                let q = DVector::from_vec(vec![c[0], c[1]]);
                stable_curves
                    .iter()
                    .any(|curve| distance_to_stable(&q, curve, &su.scale, t.section, tp) <= tol)
            })
            .count();
        ok as f64 / bc.len() as f64
    });
    let svg = match &t.svg {
        Some(_) => Some(
            basin_svg(
                t.omega,
                cfg,
                &b,
                &stable_curves,
                &saddle2,
                &attractors,
                t.section,
                tp,
            )
            .map_err(|e| SceneError::Io {
                path: "svg".into(),
                message: e.to_string(),
            })?,
        ),
        None => None,
    };
    Ok(BasinReport {
        omega: t.omega,
        section: t.section,
        saddle: p.iter().copied().collect(),
        attractors,
        settings,
        plane: r.plane.clone(),
        boundary_cells: bc.len(),
        boundary_near_stable_manifold: near,
        stable_arclengths,
        basin: b,
        svg,
        stable_curves,
        doc: match &t.out {
            Some(_) => Some(doc_json(&doc)?),
            None => None,
        },
    })
}

/// The colour of attractor `l` of a basin picture: the two foci red and blue as before, then a
/// fixed cycle; white off the section, grey undecided.
fn colour(l: i32) -> plotters::style::RGBColor {
    use plotters::style::RGBColor;
    const CYCLE: [RGBColor; 8] = [
        RGBColor(240, 170, 170),
        RGBColor(170, 190, 240),
        RGBColor(150, 215, 150),
        RGBColor(245, 210, 120),
        RGBColor(200, 160, 230),
        RGBColor(120, 210, 215),
        RGBColor(235, 150, 205),
        RGBColor(120, 120, 120),
    ];
    match l {
        basin::OFF_SECTION => RGBColor(255, 255, 255),
        basin::UNDECIDED => RGBColor(200, 200, 200),
        k => CYCLE[k as usize % CYCLE.len()],
    }
}

/// The axis names and the caption of a basin picture.
fn basin_axes(
    omega: f64,
    cfg: &ModelConfig,
    section: SectionKind,
) -> Result<((String, String), String), crate::plot::PlotError> {
    Ok(if cfg.model == ModelKind::Sdof {
        let names = match section {
            SectionKind::Impact => ("tau mod T (impact phase, lifted)", "v (impact velocity)"),
            SectionKind::Stroboscopic => ("x at tau = 0 mod T", "v at tau = 0 mod T"),
        };
        let caption = format!(
            "Basins at omega = {omega}, beta = {} (grey: undecided)",
            cfg.sdof.beta
        );
        ((names.0.to_string(), names.1.to_string()), caption)
    } else {
        let (_, [a, b]) = plot_axes(cfg, section).map_err(crate::plot::PlotError::draw)?;
        let caption = format!(
            "Basins at omega = {omega}, plane through the saddle, other coordinates held (grey: undecided)"
        );
        ((a, b), caption)
    })
}

/// The figure of a basin picture (the cells coloured by attractor, a legend with each
/// attractor's cell count, `stable` curves, the saddle `p` and the foci `att` overlaid, all in
/// the picture's plane).
#[allow(clippy::too_many_arguments)]
pub(crate) fn basin_svg(
    omega: f64,
    cfg: &ModelConfig,
    b: &Basin,
    stable: &[Vec<DVector<f64>>],
    p: &DVector<f64>,
    att: &[[f64; 2]],
    section: SectionKind,
    tp: f64,
) -> Result<String, crate::plot::PlotError> {
    use plotters::prelude::*;
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (800, 640)).into_drawing_area();
        root.fill(&WHITE).map_err(crate::plot::PlotError::draw)?;
        let w = b.window;
        let ((xn, yn), caption) = basin_axes(omega, cfg, section)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(caption, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(w[0]..w[1], w[2]..w[3])
            .map_err(crate::plot::PlotError::draw)?;
        chart
            .configure_mesh()
            .x_desc(xn)
            .y_desc(yn)
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(crate::plot::PlotError::draw)?;
        let n = b.grid;
        let h0 = (w[1] - w[0]) / n as f64;
        let h1 = (w[3] - w[2]) / n as f64;
        let col = colour;
        // One rectangle per run of equal labels in a row (keeps the SVG small).
        for i in 0..n {
            let mut j = 0;
            while j < n {
                let l = b.labels[i * n + j];
                let mut k = j;
                while k + 1 < n && b.labels[i * n + k + 1] == l {
                    k += 1;
                }
                let x0 = w[0] + j as f64 * h0;
                let x1 = w[0] + (k + 1) as f64 * h0;
                let y0 = w[2] + i as f64 * h1;
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x0, y0), (x1, y0 + h1)],
                        col(l).filled(),
                    )))
                    .map_err(crate::plot::PlotError::draw)?;
                j = k + 1;
            }
        }
        // Stable manifolds with their translates by T that cross the window.
        for (ci, c) in stable.iter().enumerate() {
            let shifts: Vec<i64> = if section == SectionKind::Impact {
                (-3..=3).collect()
            } else {
                vec![0]
            };
            for m in shifts {
                let mut run: Vec<(f64, f64)> = Vec::new();
                let mut flush = |run: &mut Vec<(f64, f64)>| -> Result<(), crate::plot::PlotError> {
                    if run.len() > 1 {
                        chart
                            .draw_series(LineSeries::new(
                                run.clone(),
                                if ci == 0 {
                                    BLACK.stroke_width(2)
                                } else {
                                    RGBColor(60, 60, 60).stroke_width(1)
                                },
                            ))
                            .map_err(crate::plot::PlotError::draw)?;
                    }
                    run.clear();
                    Ok(())
                };
                for q in c {
                    let x = q[0] + m as f64 * tp;
                    if q[0].is_finite()
                        && q[1].is_finite()
                        && x >= w[0]
                        && x <= w[1]
                        && q[1] >= w[2]
                        && q[1] <= w[3]
                    {
                        run.push((x, q[1]));
                    } else {
                        flush(&mut run)?;
                    }
                }
                flush(&mut run)?;
            }
        }
        // The legend: each attractor (and the undecided cells) with its count.
        let undecided = b.counts[b.attractors.len()];
        let entries = b
            .attractors
            .iter()
            .enumerate()
            .map(|(i, a)| (i as i32, format!("{} ({} cells)", a.label, a.cells)))
            .chain(
                (undecided > 0)
                    .then(|| (basin::UNDECIDED, format!("undecided ({undecided} cells)"))),
            );
        for (l, label) in entries {
            let c = col(l);
            chart
                .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
                .map_err(crate::plot::PlotError::draw)?
                .label(label)
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(crate::plot::PlotError::draw)?;
        chart
            .draw_series(std::iter::once(Cross::new(
                (p[0], p[1]),
                7,
                RGBColor(20, 140, 60).stroke_width(3),
            )))
            .map_err(crate::plot::PlotError::draw)?;
        chart
            .draw_series(
                att.iter()
                    .map(|a| Cross::new((a[0], a[1]), 7, BLACK.stroke_width(3))),
            )
            .map_err(crate::plot::PlotError::draw)?;
        root.present().map_err(crate::plot::PlotError::draw)?;
    }
    Ok(buf)
}

/// The lines of a basin picture's counts: every attractor with its cells, the undecided cells
/// and why, the cells off the section.
pub(crate) fn counts_text(b: &Basin) -> String {
    let mut out = String::new();
    let na = b.attractors.len();
    let list: Vec<String> = b
        .attractors
        .iter()
        .map(|a| format!("{} {}", a.label, a.cells))
        .collect();
    line!(out, "attractors (cells): {}", list.join(", "));
    line!(
        out,
        "undecided {}, off the section {}; {} cells captured by a focus (mean {:.1} iterates), {} classified",
        b.counts[na],
        b.counts[na + 1],
        b.captured,
        b.mean_iterations,
        b.counts[..na].iter().sum::<usize>() - b.captured
    );
    for (reason, n) in &b.undecided {
        line!(out, "  undecided: {n} cells: {reason}");
    }
    out
}

fn text(r: &BasinReport) -> String {
    let mut out = String::new();
    line!(
        out,
        "omega = {}, section = {:?}, grid {}x{}, window {:?}",
        r.omega,
        r.section,
        r.basin.grid,
        r.basin.grid,
        r.basin.window
    );
    if let Some([a, b]) = &r.plane {
        line!(
            out,
            "plane through the saddle: ({a}, {b}), the other {} section coordinates held at the saddle's",
            r.saddle.len() - 2
        );
    }
    out.push_str(&counts_text(&r.basin));
    line!(out, "{} boundary cells", r.boundary_cells);
    if let Some(f) = r.boundary_near_stable_manifold {
        line!(
            out,
            "boundary cells within 3 cell diagonals of W^s: {:.1} %",
            100.0 * f
        );
    }
    out
}
report!(BasinReport, text);

/// A computed part of a basin picture.
#[derive(Debug, Clone, Serialize)]
pub struct BasinPartReport {
    /// Which part.
    pub shard: crate::sweep::Shard,
    /// Cells computed.
    pub cells: usize,
    /// Cells captured by a focus.
    pub captured: usize,
    /// The study hash.
    pub study_hash: String,
}

fn part_text(r: &BasinPartReport) -> String {
    let mut out = String::new();
    line!(
        out,
        "basin part {}/{}: {} cells ({} captured by a focus, the others classified), study hash {}; merge the parts for the picture",
        r.shard.k,
        r.shard.n,
        r.cells,
        r.captured,
        r.study_hash
    );
    out
}
report!(BasinPartReport, part_text);

/// Run the `basin` task (or the part it names) and prepare its document and figure.
///
/// # Errors
/// As [`run_basin`].
pub fn prepare(cfg: &ModelConfig, t: &BasinTask) -> Result<Run, crate::Error> {
    let part = t.part()?;
    if part != crate::sweep::Shard::WHOLE {
        if t.svg.is_some() {
            return Err(invalid(
                "svg",
                "given",
                "no figure for a part (merge the parts, then --svg)",
            )
            .into());
        }
        let r = resolve(cfg, t)?;
        let doc = compute_part(&r, part);
        let text = doc_json(&doc)?;
        let mut out = Outputs::default();
        out.add(t.out.as_ref(), Some(&text));
        let captured = doc
            .cells
            .iter()
            .filter(|c| matches!(c.end, basin::CellEnd::Captured { .. }))
            .count();
        let rep = BasinPartReport {
            shard: part,
            cells: doc.cells.len(),
            captured,
            study_hash: doc.study_hash,
        };
        return Ok(Run::new(rep, out));
    }
    let r = run_basin(cfg, t)?;
    let mut out = Outputs::default();
    out.add(t.svg.as_ref(), r.svg.as_ref());
    out.add(t.out.as_ref(), r.doc.as_ref());
    Ok(Run::new(r, out))
}
