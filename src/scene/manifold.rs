//! `manifold`: the stable and unstable half-manifolds of a period-one saddle and their
//! homoclinic intersections (paper Section 6.2.3, Figs. 19-20); the saddle search and the
//! scaled coordinates it sets up are shared with `basin`.

use super::report::{line, report, Outputs, Run};
use super::SceneError;
use crate::manifold::picture::{self, map_power, nearest_focus};
pub(crate) use crate::manifold::picture::{lift_near, plot_axes, setup, Setup};
use crate::manifold::{
    crossings, Crossing, ForwardMap, HalfManifold, InverseMap, Resolution, Stability,
};
use crate::model::{ModelConfig, ModelKind};
use crate::orbit::Orbit;
use crate::plot::{Figure, Series, Style};
use crate::poincare::SectionKind;
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

pub(crate) fn default_transient() -> usize {
    300
}
pub(crate) fn default_length() -> f64 {
    10.0
}

pub(crate) fn invalid(key: &str, value: impl std::fmt::Display, allowed: &str) -> SceneError {
    SceneError::invalid(key, value, allowed)
}

pub(crate) fn check_common(
    omega: f64,
    continue_from: Option<f64>,
    transient: usize,
) -> Result<(), SceneError> {
    if !(omega.is_finite() && omega > 0.0) {
        return Err(invalid("omega", omega, "a finite number > 0"));
    }
    if let Some(w) = continue_from {
        if !(w.is_finite() && w > 0.0) || w == omega {
            return Err(invalid(
                "continue_from",
                w,
                "a finite number > 0 other than omega",
            ));
        }
    }
    if transient > 1_000_000 {
        return Err(invalid("transient", transient, "an integer <= 1000000"));
    }
    Ok(())
}

/// `manifold`: the half-manifolds of a period-one saddle (Figs. 19, 20).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
#[serde(deny_unknown_fields)]
pub struct ManifoldTask {
    /// Forcing frequency omega of the saddle, in [1e-4, 1e4].
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub omega: f64,
    /// Section: impact (Sigma, eq. 2) or time (Sigma_t, eq. 14).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, value_enum, default_value_t))]
    pub section: SectionKind,
    /// Reach the saddle by continuation from this omega (e.g. 4.8 for the s.d.o.f. at 4.4;
    /// default: Newton from a transient from rest at omega).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub continue_from: Option<f64>,
    /// Map iterates of the transient from rest before Newton, 0..=1e6.
    #[serde(default = "default_transient")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = default_transient()))]
    pub transient: usize,
    /// Arclength of each half-manifold, scaled units (coordinates divided by the fixed
    /// points' size); (0, 1000].
    #[serde(default = "default_length")]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = default_length(), allow_negative_numbers = true)
    )]
    pub length: f64,
    /// Also the stable half-manifolds (default: true for the s.d.o.f., which has an inverse map;
    /// the beam has none, so `true` with the beam is an error; the command line's `--no-stable`
    /// sets false).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub stable: Option<bool>,
    /// Write the figure (SVG).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub svg: Option<String>,
    /// Write the curves (CSV: curve,index,level,u0,u1,...).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub csv: Option<String>,
    /// The saddle is entry N of the census at omega on the section (`orbit --search`); without
    /// it (and without --continue-from) a census is run only when the transient's end gives no
    /// saddle, and its first saddle taken.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_name = "N"))]
    pub orbit: Option<usize>,
    /// Window starts of that census, 1..=4096.
    #[serde(default = "super::census::default_starts")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = super::census::default_starts()))]
    pub starts: usize,
}

impl ManifoldTask {
    /// How the saddle is found: by continuation from `continue_from`, as census entry
    /// `orbit`, or from the transient (with the census as the fallback).
    pub fn saddle_search(&self) -> crate::manifold::fixed::SaddleSearch {
        crate::manifold::fixed::SaddleSearch {
            omega: self.omega,
            section: self.section,
            continue_from: self.continue_from,
            transient: self.transient,
            orbit: self.orbit,
            starts: self.starts,
        }
    }

    /// Check the task's values against the model.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<(), SceneError> {
        check_common(self.omega, self.continue_from, self.transient)?;
        super::census::check_census_of(self.orbit, self.starts, self.transient)?;
        if let (Some(n), Some(w)) = (self.orbit, self.continue_from) {
            return Err(invalid(
                "orbit",
                n,
                &format!(
                    "no census entry with continue_from = {w} (the saddle comes from one or the other)"
                ),
            ));
        }
        if !(self.length.is_finite() && self.length > 0.0 && self.length <= 1000.0) {
            return Err(invalid(
                "length",
                self.length,
                "a finite number in (0, 1000]",
            ));
        }
        Ok(())
    }
}

/// A fixed point in a report.
#[derive(Debug, Clone, Serialize)]
pub struct PointReport {
    /// Reduced section coordinates (the phase lifted next to the saddle's on Sigma).
    pub coords: Vec<f64>,
    /// Multiplier moduli, decreasing.
    pub multipliers_abs: Vec<f64>,
    /// Impact velocities on Sigma along the orbit.
    pub section_velocities: Vec<f64>,
    /// Mirror-symmetric orbit.
    pub symmetric: bool,
    /// The two plotted coordinates (see `plot_axes` of the report).
    pub plot: [f64; 2],
}

/// One half-manifold in a report.
#[derive(Debug, Clone, Serialize)]
pub struct CurveReport {
    /// Name: `Wu+`, `Wu-`, `Ws+`, `Ws-`.
    pub name: String,
    /// Summary of the computation.
    #[serde(flatten)]
    pub curve: HalfManifold,
    /// Number of points.
    pub points: usize,
    /// The focus nearest to the curve's last point (index into `foci`), if any focus is known.
    pub end_nearest_focus: Option<usize>,
    /// Scaled distance of the last point to that focus (small: the curve spirals into it).
    pub end_distance: Option<f64>,
    /// Smallest scaled distance of the curve's last 20 % to that focus.
    pub tail_min_distance: Option<f64>,
    /// Where the curve's last point goes: its plotted coordinates after [`SETTLE`] more map
    /// iterates (unstable half-manifolds only; `None` if the map failed).
    pub destination: Option<[f64; 2]>,
    /// Scaled distance between the last two of those iterates (near 0: a period-one attractor).
    pub destination_step: Option<f64>,
    /// Scaled distance of the destination to the nearest focus and to the saddle.
    pub destination_distances: Option<[f64; 2]>,
    /// Index (into `foci`) of the focus nearest the destination.
    pub destination_focus: Option<usize>,
}

/// Map iterates after the end of an unstable half-manifold to see where it goes (2000: many
/// e-folding times of the slowest contraction at the foci, exp(-zeta T) = 0.993 per period).
pub const SETTLE: usize = 2000;

/// Homoclinic intersections of `W^u` and `W^s` of the saddle.
#[derive(Debug, Clone, Serialize)]
pub struct HomoclinicReport {
    /// True if any transversal crossing was found away from the saddle.
    pub found: bool,
    /// Number of crossings (all pairs of half-manifolds, all translates).
    pub count: usize,
    /// Up to 20 crossings, `(pair, point)`.
    pub examples: Vec<(String, Crossing)>,
    /// Radius (scaled) around the saddle excluded from the search.
    pub exclude_radius: f64,
}

/// Report of the `manifold` task.
#[derive(Debug, Clone, Serialize)]
pub struct ManifoldReport {
    /// Forcing frequency.
    pub omega: f64,
    /// Section.
    pub section: SectionKind,
    /// Model kind.
    pub model: ModelKind,
    /// The saddle.
    pub saddle: PointReport,
    /// Unstable multiplier.
    pub mu: f64,
    /// Stable multiplier (2-D maps).
    pub lambda_s: Option<f64>,
    /// The stable foci found (a focus and its mirror).
    pub foci: Vec<PointReport>,
    /// Coordinate scales of the distances.
    pub resolution: Resolution,
    /// The half-manifolds.
    pub curves: Vec<CurveReport>,
    /// Homoclinic intersections (when the stable manifolds were computed).
    pub homoclinic: Option<HomoclinicReport>,
    /// Names of the two plotted coordinates.
    pub plot_axes: [String; 2],
    /// SVG text (written by the caller).
    #[serde(skip)]
    pub svg: Option<String>,
    /// CSV text (written by the caller).
    #[serde(skip)]
    pub csv: Option<String>,
    /// The curves' points (for tests and callers; not serialized).
    #[serde(skip)]
    pub polylines: Vec<Vec<DVector<f64>>>,
}

/// Lift the phase of `u` (Sigma) to the representative nearest `p`.
fn point_report(o: &Orbit, coords: &DVector<f64>, axes: [usize; 2]) -> PointReport {
    PointReport {
        plot: [coords[axes[0]], coords[axes[1]]],
        coords: coords.iter().copied().collect(),
        multipliers_abs: o.multipliers.iter().map(|m| m.norm()).collect(),
        section_velocities: o.section_velocities.clone(),
        symmetric: o.symmetric,
    }
}

/// The requested half-manifolds of the saddle: the unstable pair, and with `stable` the stable
/// pair under the inverse map (the s.d.o.f. only: a bad-input refusal of `stable` otherwise).
pub(crate) fn half_manifolds(
    cfg: &ModelConfig,
    su: &Setup,
    omega: f64,
    section: SectionKind,
    stable: bool,
    res: &Resolution,
) -> Result<Vec<(String, HalfManifold)>, crate::Error> {
    let mut out = picture::unstable_halves(su, res);
    if stable {
        let fp = &su.fp;
        let (lam, e_s) = fp.stable.clone().ok_or_else(|| {
            invalid(
                "stable",
                true,
                "false: the saddle has no real stable multiplier with a computable eigenvector",
            )
        })?;
        let ks = map_power(1.0 / lam);
        let sys = cfg.build()?;
        let sec = crate::poincare::Section::of(section, None, &sys)?;
        let mut inv = InverseMap::new(&sys, omega, sec, ks, fp.saddle.periods * ks as u64)
            .map_err(|e| match e {
                crate::manifold::inverse::InverseError::NotSdof => invalid(
                    "stable",
                    true,
                    "false for model = beam (the inverse map is implemented for the s.d.o.f. only)",
                ),
                e => invalid(
                    "stable",
                    true,
                    &format!("false here: {e} (the inverse map is the closed form of eq. (A.2))"),
                ),
            })?;
        out.extend(picture::stable_halves(su, &mut inv, lam, &e_s, res));
    }
    Ok(out)
}

/// Run the `manifold` task.
///
/// # Errors
/// Bad input ([`SceneError`]), no saddle, map failures, a failed figure.
pub fn run_manifold(cfg: &ModelConfig, t: &ManifoldTask) -> Result<ManifoldReport, crate::Error> {
    t.validate()?;
    let stable = t.stable.unwrap_or(cfg.model == ModelKind::Sdof);
    if stable && cfg.model != ModelKind::Sdof {
        return Err(invalid(
            "stable",
            true,
            "false for model = beam (the inverse map is implemented for the s.d.o.f. only)",
        )
        .into());
    }
    let su = setup(cfg, &t.saddle_search())?;
    let mut res = Resolution::new(su.scale.clone());
    res.max_length = t.length;
    let curves = half_manifolds(cfg, &su, t.omega, t.section, stable, &res)?;
    let tp = su.tp;
    let p = su.fp.saddle.coords.clone();
    let (axes, names) = plot_axes(cfg, t.section)?;
    let mut reports = Vec::new();
    for (name, h) in &curves {
        let last = h
            .points
            .iter()
            .rev()
            .find(|q| q.iter().all(|z| z.is_finite()));
        let near = last.and_then(|q| nearest_focus(q, &su.foci, &res, t.section, tp));
        let tail_min = near.map(|(i, _)| {
            let from = h.points.len() * 4 / 5;
            h.points[from..]
                .iter()
                .filter(|q| q.iter().all(|z| z.is_finite()))
                .map(|q| res.dist(&lift_near(q, &su.foci[i], t.section, tp), &su.foci[i]))
                .fold(f64::INFINITY, f64::min)
        });
        let mut dest = None;
        let mut dest_focus = None;
        if h.kind == Stability::Unstable {
            if let Some(q0) = last {
                let mut fwd = ForwardMap {
                    map: su.map.clone(),
                    k: 1,
                    periods: su.fp.saddle.periods,
                };
                let mut q = q0.clone();
                let mut prev = q.clone();
                let mut ok = true;
                for _ in 0..SETTLE {
                    prev = q.clone();
                    match crate::manifold::LiftedMap::apply(&mut fwd, &q) {
                        Some(x) => q = x,
                        None => {
                            ok = false;
                            break;
                        }
                    }
                }
                if ok {
                    let step = res.dist(&lift_near(&q, &prev, t.section, tp), &prev);
                    let nf = nearest_focus(&q, &su.foci, &res, t.section, tp);
                    let df = nf.map(|x| x.1).unwrap_or(f64::INFINITY);
                    dest_focus = nf.map(|x| x.0);
                    let ds = res.dist(&lift_near(&q, &p, t.section, tp), &p);
                    let ql = lift_near(&q, &p, t.section, tp);
                    dest = Some(([ql[axes[0]], ql[axes[1]]], step, [df, ds]));
                }
            }
        }
        reports.push(CurveReport {
            destination: dest.map(|d| d.0),
            destination_step: dest.map(|d| d.1),
            destination_distances: dest.map(|d| d.2),
            destination_focus: dest_focus,
            name: name.clone(),
            curve: h.clone(),
            points: h.points.len(),
            end_nearest_focus: near.map(|x| x.0),
            end_distance: near.map(|x| x.1),
            tail_min_distance: tail_min,
        });
    }
    let homoclinic = stable.then(|| {
        let exclude_radius = 1e-3;
        let period = (t.section == SectionKind::Impact).then_some(tp);
        let mut all = Vec::new();
        for (na, a) in curves.iter().filter(|c| c.1.kind == Stability::Unstable) {
            for (nb, b) in curves.iter().filter(|c| c.1.kind == Stability::Stable) {
                for c in crossings(&a.points, &b.points, &res.scale, period, &p, exclude_radius) {
                    all.push((format!("{na} x {nb}"), c));
                }
            }
        }
        HomoclinicReport {
            found: !all.is_empty(),
            count: all.len(),
            examples: all.iter().take(20).cloned().collect(),
            exclude_radius,
        }
    });
    let svg = match &t.svg {
        Some(_) => Some(
            crate::plot::render_svg(&manifold_figure(
                t.omega, cfg, &curves, &p, &su.foci, axes, &names,
            ))
            .map_err(|e| SceneError::Io {
                path: "svg".into(),
                message: e.to_string(),
            })?,
        ),
        None => None,
    };
    let csv = t.csv.as_ref().map(|_| curves_csv(&curves));
    Ok(ManifoldReport {
        omega: t.omega,
        section: t.section,
        model: cfg.model,
        saddle: point_report(&su.fp.saddle, &p, axes),
        mu: su.fp.mu,
        lambda_s: su.fp.stable.as_ref().map(|s| s.0),
        foci: su
            .fp
            .foci
            .iter()
            .zip(&su.foci)
            .map(|(o, c)| point_report(o, c, axes))
            .collect(),
        resolution: res,
        polylines: curves.iter().map(|c| c.1.points.clone()).collect(),
        curves: reports,
        homoclinic,
        plot_axes: names,
        svg,
        csv,
    })
}

fn manifold_figure(
    omega: f64,
    cfg: &ModelConfig,
    curves: &[(String, HalfManifold)],
    p: &DVector<f64>,
    foci: &[DVector<f64>],
    axes: [usize; 2],
    names: &[String; 2],
) -> Figure {
    let proj = |q: &DVector<f64>| (q[axes[0]], q[axes[1]]);
    let mut series = Vec::new();
    for (i, (name, h)) in curves.iter().enumerate() {
        let style = if h.kind == Stability::Unstable {
            Style::Dashed
        } else {
            Style::Solid
        };
        let color = match (h.kind, i % 2) {
            (Stability::Unstable, 0) => 1,
            (Stability::Unstable, _) => 2,
            (Stability::Stable, 0) => 0,
            (Stability::Stable, _) => 3,
        };
        series.push(Series {
            points: h.points.iter().map(proj).collect(),
            style,
            color,
            label: name.clone(),
        });
    }
    series.push(Series {
        points: vec![proj(p)],
        style: Style::Markers,
        color: 4,
        label: "S (saddle)".into(),
    });
    series.push(Series {
        points: foci.iter().map(proj).collect(),
        style: Style::Markers,
        color: 0,
        label: "x (stable foci)".into(),
    });
    let model = match cfg.model {
        ModelKind::Sdof => format!("s.d.o.f., beta = {}", cfg.sdof.beta),
        ModelKind::Beam => "beam".to_string(),
    };
    Figure {
        x_range: None,
        y_range: None,
        log_y: false,
        title: format!(
            "Half-manifolds of the saddle at omega = {omega} ({model}); dashed W^u, solid W^s"
        ),
        xlabel: names[0].clone(),
        ylabel: names[1].clone(),
        series,
    }
}

fn text(r: &ManifoldReport) -> String {
    let mut out = String::new();
    line!(
        out,
        "omega = {}, section = {:?}; plotted ({}, {})",
        r.omega,
        r.section,
        r.plot_axes[0],
        r.plot_axes[1]
    );
    line!(
        out,
        "saddle S at {:?}, mu = {:.6}, lambda_s = {:?}",
        r.saddle.plot,
        r.mu,
        r.lambda_s
    );
    for (i, f) in r.foci.iter().enumerate() {
        line!(
            out,
            "focus {i}: {:?} (|multiplier| {:.6})",
            f.plot,
            f.multipliers_abs.first().copied().unwrap_or(0.0)
        );
    }
    for c in &r.curves {
        line!(
        out,
            "{}: {} points, {} levels, arclength {:.3}, {} breaks; end nearest focus {:?} at distance {:.3e} (tail min {:.3e})",
            c.name,
            c.points,
            c.curve.level_count,
            c.curve.arclength,
            c.curve.breaks,
            c.end_nearest_focus,
            c.end_distance.unwrap_or(f64::NAN),
            c.tail_min_distance.unwrap_or(f64::NAN)
        );
        if let (Some(d), Some(st), Some(dd)) =
            (c.destination, c.destination_step, c.destination_distances)
        {
            line!(
        out,
                "  after {} more iterates: {:?}, last step {:.2e}, distance to nearest focus ({:?}) {:.3e}, to the saddle {:.3e}",
                SETTLE,
                d,
                st,
                c.destination_focus,
                dd[0],
                dd[1]
            );
        }
    }
    if let Some(h) = &r.homoclinic {
        line!(
            out,
            "homoclinic intersections: {} ({} crossings)",
            if h.found { "yes" } else { "no" },
            h.count
        );
    }
    out
}
report!(ManifoldReport, text);

/// Run the `manifold` task and prepare its figure and CSV.
///
/// # Errors
/// As [`run_manifold`].
pub fn prepare(cfg: &ModelConfig, t: &ManifoldTask) -> Result<Run, crate::Error> {
    let r = run_manifold(cfg, t)?;
    let mut out = Outputs::default();
    out.add(t.svg.as_ref(), r.svg.as_ref());
    out.add(t.csv.as_ref(), r.csv.as_ref());
    Ok(Run::new(r, out))
}

/// The curves as CSV (`curve,index,level,coords`): a break of a curve (its non-finite marker
/// point) as empty cells, not `NaN`.
fn curves_csv(curves: &[(String, HalfManifold)]) -> String {
    use std::fmt::Write;
    let mut s = String::from("curve,index,level,coords\n");
    for (name, h) in curves {
        for (i, (q, l)) in h.points.iter().zip(&h.levels).enumerate() {
            let cs: Vec<String> = q
                .iter()
                .map(|z| {
                    if z.is_finite() {
                        format!("{z:.12e}")
                    } else {
                        String::new()
                    }
                })
                .collect();
            let _ = writeln!(s, "{name},{i},{l},{}", cs.join(","));
        }
    }
    s
}
