//! `trajectory`: contact-node phase portraits, time histories and stroboscopic points (paper
//! Figs. 3-5, 10, 11, 16): `x(tau)`, `v(tau)` sampled on a grid plus every contact switch (so
//! the corners of the phase portrait are exact), one curve per omega or parameter value.

use super::checks::{check_param, check_positive};
use super::initial::{initial_state_for, StateReport};
use super::report::{check_outputs, line, report, Outputs, Run};
use super::SceneError;
use crate::continuation::{with_param, Param};
use crate::model::ModelConfig;
use crate::plot::{Figure, Series, Style};
use crate::simulation::{Schedule, State};
use crate::sweep::rebase;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The most samples of a `trajectory` run, all curves together (`curves * periods *
/// samples_per_period`, 2e7): each held with its CSV row and figure text until written
/// (`scene::memory::TRAJECTORY_ITEM_BYTES`).
pub const MAX_SAMPLES: u64 = 20_000_000;

fn bad(key: &str, value: impl std::fmt::Display, allowed: impl std::fmt::Display) -> SceneError {
    SceneError::invalid(key, value, allowed)
}

/// What a trajectory figure shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum PlotKind {
    /// Phase portrait: `v` against `x` of the contact node (Figs. 3, 4, 11, 16).
    #[default]
    Phase,
    /// Time history: `x` against `tau` (Fig. 5).
    Time,
}

fn default_spp() -> u32 {
    200
}
fn default_follow_steps() -> usize {
    20
}

/// `trajectory`: the contact node's `x` and `v` over `periods` forcing periods after a
/// transient of `transient` periods from rest, for one or several curves (omegas, or values of
/// a model key at one omega).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
#[serde(deny_unknown_fields)]
pub struct TrajectoryTask {
    /// Forcing frequency (repeatable: one curve each, drawn solid, dotted, dashed; exactly one
    /// with --values).
    #[cfg_attr(
        feature = "cli",
        arg(long, required = true, allow_negative_numbers = true)
    )]
    pub omega: Vec<f64>,
    /// A model key varied between curves at one omega (with --values), e.g. contact.gap1.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub param: Option<String>,
    /// Values of --param, comma-separated: one curve each.
    #[serde(default)]
    #[cfg_attr(
        feature = "cli",
        arg(long, value_delimiter = ',', allow_negative_numbers = true)
    )]
    pub values: Vec<f64>,
    /// Forcing periods recorded, 1..=1e6.
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub periods: u64,
    /// Forcing periods discarded first, 0..=1e8.
    #[serde(default)]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t, allow_negative_numbers = true)
    )]
    pub transient: u64,
    /// Samples per forcing period, 1..=1e5 (every contact switch is added).
    #[serde(default = "default_spp")]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = default_spp(), allow_negative_numbers = true)
    )]
    pub samples_per_period: u32,
    /// Only the points on Sigma_t (one per period), drawn as circles (Fig. 10).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub strobe: bool,
    /// Phase portrait (v vs x) or time history (x vs tau).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, value_enum, default_value_t))]
    pub plot: PlotKind,
    /// Axis ranges `[h0, h1, v0, v1]`: `x0, x1, v0, v1` of a phase portrait (zoom, Fig. 4),
    /// `tau0, tau1, x0, x1` of a time history. The CSV holds all points. (The command line
    /// parses `--window h0,h1,v0,v1`.)
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub window: Option<[f64; 4]>,
    /// Reach the attractor by a ramp in omega from this value (from rest there), keeping the
    /// branch a slow sweep follows.
    ///
    /// From rest at this value, --transient periods are integrated at each of --follow-steps
    /// omegas evenly from it to the curve's omega, each from the previous final state (the
    /// forcing phase angle kept). Selects the branch a slow sweep follows where attractors
    /// coexist (the period-one branch of the default beam in 6.42-6.5112, up to its cyclic
    /// fold, where from rest the motion falls on a chaotic attractor). Not with --param.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub follow_from: Option<f64>,
    /// Omegas in the ramp, 2..=1e4 (each integrated --transient periods).
    #[serde(default = "default_follow_steps")]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = default_follow_steps(), allow_negative_numbers = true)
    )]
    pub follow_steps: usize,
    /// Draw the mirror image x -> -x, v -> -v (the mirror orbit, Fig. 11b; exact by the
    /// symmetry of the two-sided stops when gap1 = gap2) instead of the computed curve.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub mirror: bool,
    /// Write the points (CSV: curve,omega,value,tau,x,v,kinetic,strain,contact,load).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub csv: Option<String>,
    /// Write the figure (SVG).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub svg: Option<String>,
    /// Node drawn / analysed (default: the contact node; 0 for the s.d.o.f.).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub node: Option<usize>,
}

impl TrajectoryTask {
    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<(), SceneError> {
        self.validate_inner(None)
    }

    /// Check the task's values and that the model accepts every value of `param`.
    ///
    /// # Errors
    /// As [`TrajectoryTask::validate`].
    pub fn validate_for(&self, cfg: &ModelConfig) -> Result<(), SceneError> {
        self.validate_inner(Some(cfg))
    }

    fn validate_inner(&self, cfg: Option<&ModelConfig>) -> Result<(), SceneError> {
        if self.omega.is_empty() || self.omega.len() > 16 {
            return Err(bad(
                "omega",
                format!("{} value(s)", self.omega.len()),
                "1 to 16 forcing frequencies",
            ));
        }
        for &w in &self.omega {
            check_positive("omega", w)?;
        }
        match &self.param {
            Some(p) => {
                if self.omega.len() != 1 {
                    return Err(bad(
                        "omega",
                        format!("{} value(s)", self.omega.len()),
                        "exactly one forcing frequency when param is given",
                    ));
                }
                if self.values.is_empty() || self.values.len() > 16 {
                    return Err(bad(
                        "values",
                        format!("{} value(s)", self.values.len()),
                        format!("1 to 16 values of {p}"),
                    ));
                }
                if p == "omega" {
                    return Err(bad(
                        "param",
                        p,
                        "a model key (give several omegas with omega instead)",
                    ));
                }
                let vals: Vec<(&str, f64)> = self.values.iter().map(|&v| ("values", v)).collect();
                check_param(cfg, "param", p, Some(self.omega[0]), &vals)?;
            }
            None => {
                if !self.values.is_empty() {
                    return Err(bad(
                        "values",
                        format!("{} value(s)", self.values.len()),
                        "none unless param is given",
                    ));
                }
            }
        }
        if !(1..=1_000_000).contains(&self.periods) {
            return Err(bad("periods", self.periods, "an integer in 1..=1000000"));
        }
        if self.transient > 100_000_000 {
            return Err(bad(
                "transient",
                self.transient,
                "an integer in 0..=100000000",
            ));
        }
        if !(1..=100_000).contains(&self.samples_per_period) {
            return Err(bad(
                "samples_per_period",
                self.samples_per_period,
                "an integer in 1..=100000",
            ));
        }
        if !self.strobe && self.periods * self.samples_per_period as u64 > MAX_SAMPLES {
            return Err(bad("periods", self.periods, format!("at most 2e7 samples: periods * samples_per_period <= 20000000 (samples_per_period = {})", self.samples_per_period)));
        }
        // The curves are held together (computed in parallel): 2e7 samples in all.
        let curves = self.omega.len().max(self.values.len()) as u64;
        if !self.strobe && curves * self.periods * self.samples_per_period as u64 > MAX_SAMPLES {
            return Err(bad("periods", self.periods, format!("at most 2e7 samples in all curves: curves * periods * samples_per_period <= {MAX_SAMPLES} (curves = {curves}, samples_per_period = {}; each sample held with its text until written, scene::memory)", self.samples_per_period)));
        }
        if let Some(w0) = self.follow_from {
            check_positive("follow_from", w0)?;
            if self.param.is_some() {
                return Err(bad(
                    "follow_from",
                    w0,
                    "absent when param is given (the ramp is in omega)",
                ));
            }
        }
        if !(2..=10_000).contains(&self.follow_steps) {
            return Err(bad(
                "follow_steps",
                self.follow_steps,
                "an integer in 2..=10000",
            ));
        }
        if let Some(w) = self.window {
            if !(w.iter().all(|z| z.is_finite()) && w[1] > w[0] && w[3] > w[2]) {
                return Err(bad(
                    "window",
                    format!("{},{},{},{}", w[0], w[1], w[2], w[3]),
                    "four finite numbers h0,h1,v0,v1 with h0 < h1 and v0 < v1",
                ));
            }
        }
        Ok(())
    }
}

/// One curve of a trajectory.
#[derive(Debug, Clone, Serialize)]
pub struct Curve {
    /// Forcing frequency.
    pub omega: f64,
    /// The value of the varied model key, if any.
    pub value: Option<f64>,
    /// Legend label.
    pub label: String,
    /// Sample times tau.
    pub tau: Vec<f64>,
    /// Contact-node displacement `x_c` (units of X0).
    pub x: Vec<f64>,
    /// Contact-node velocity `v_c = dx_c / dtau`.
    pub v: Vec<f64>,
    /// Impact velocities on Sigma (site 1) over the recorded periods.
    pub section_velocities: Vec<f64>,
    /// The energies of each sample, `[kinetic, strain, contact, load]` in units of
    /// `m omega0^2 X0^2` ([`crate::model::System::energies`]; their sum is conserved without
    /// damping and harmonic load); computed only when the CSV is asked for, else empty.
    pub energies: Vec<[f64; 4]>,
    /// The state at the end (usable as an `initial` state of `orbit`, `continue`, `simulate`;
    /// not mirrored).
    pub final_state: StateReport,
}

/// Report of the `trajectory` task.
#[derive(Debug, Clone, Serialize)]
pub struct TrajectoryReport {
    /// The curves (points not serialized; see the CSV).
    pub curves: Vec<CurveSummary>,
    /// The full curves (not serialized).
    #[serde(skip)]
    pub data: Vec<Curve>,
    /// SVG text (written by the caller).
    #[serde(skip)]
    pub svg: Option<String>,
    /// CSV text (written by the caller).
    #[serde(skip)]
    pub csv: Option<String>,
}

/// Summary of one curve in the JSON report.
#[derive(Debug, Clone, Serialize)]
pub struct CurveSummary {
    /// Forcing frequency.
    pub omega: f64,
    /// Value of the varied key.
    pub value: Option<f64>,
    /// Number of points.
    pub points: usize,
    /// Range of `x`.
    pub x_range: [f64; 2],
    /// Range of `v`.
    pub v_range: [f64; 2],
    /// Distinct impact velocities on Sigma (rounded to 1e-6 relative), at most 16.
    pub section_velocities: Vec<f64>,
    /// Impacts on Sigma over the recorded periods.
    pub impacts: usize,
    /// The state at the end of the curve (an `initial` state for `orbit`, `continue`,
    /// `simulate`: e.g. the period-one orbit past the point where from rest falls on chaos).
    #[serde(rename = "final")]
    pub final_state: StateReport,
}

/// Integrate one curve: transient, then samples (or stroboscopic points) and every switch.
/// `(tau, x, v, impact velocities on Sigma, energies, final state)` of one curve.
type CurveData = (
    Vec<f64>,
    Vec<f64>,
    Vec<f64>,
    Vec<f64>,
    Vec<[f64; 4]>,
    StateReport,
);

fn trajectory_curve(
    cfg: &ModelConfig,
    omega: f64,
    t: &TrajectoryTask,
) -> Result<CurveData, crate::Error> {
    let (sys, c) = super::checks::model_and_reading(cfg, t.node)?;
    let mut integ = crate::simulation::Runner::exact(&sys, omega)?;
    let tp = std::f64::consts::TAU / omega;
    let mut st = initial_state_for(cfg, &sys, omega, None)?;
    if t.mirror {
        super::checks::require_mirror(&sys, "mirror")?;
    }
    // The impacts counted: on the observed site's reference face (its positive face, else its
    // negative one), site 0's when no site is at the observed dof.
    let site = sys
        .sites
        .iter()
        .position(|s| Some(s.dof) == c.coordinate())
        .unwrap_or(0);
    let face = match sys.sites[site].pos {
        Some(_) => crate::model::FaceId::new(site, crate::model::Side::Pos),
        None => crate::model::FaceId::new(site, crate::model::Side::Neg),
    };
    let n = sys.ndof();
    if let Some(w0) = t.follow_from {
        let steps = t.follow_steps.max(2);
        let mut tp_old = std::f64::consts::TAU / w0;
        for j in 0..steps - 1 {
            let wj = w0 + (omega - w0) * j as f64 / (steps - 1) as f64;
            let tj = std::f64::consts::TAU / wj;
            st = rebase(&sys, st, tp_old, tj);
            crate::simulation::settle(&sys, wj, &mut st, t.transient)?;
            tp_old = tj;
        }
        st = rebase(&sys, st, tp_old, tp);
    }
    let end = st.time.period + t.transient;
    integ.sample(&mut st, end, Schedule::None, |_, _| {}, |_| {})?;
    let base = st.time.period;
    let cap = if t.strobe {
        t.periods as usize + 1
    } else {
        (t.periods * t.samples_per_period as u64) as usize + 1
    };
    let mut tau = Vec::with_capacity(cap);
    let mut x = Vec::with_capacity(cap);
    let mut v = Vec::with_capacity(cap);
    let mut sec = Vec::new();
    // The energies only for the CSV, the one output that shows them (O(n^2) a sample).
    let mut energies = Vec::with_capacity(if t.csv.is_some() { cap } else { 0 });
    {
        let pts = std::cell::RefCell::new((&mut tau, &mut x, &mut v, &mut energies));
        let push = |s: &State| {
            let mut p = pts.borrow_mut();
            p.0.push(s.time.tau(tp));
            p.1.push(c.displacement(&s.y));
            p.2.push(c.velocity(&s.y, n));
            if t.csv.is_some() {
                let (x, v) = (s.y.rows(0, n).into_owned(), s.y.rows(n, n).into_owned());
                let e = sys.energies_at(&x, &v, omega, s.time.tau(tp));
                p.3.push([e.kinetic, e.strain, e.contact, e.load]);
            }
        };
        push(&st);
        let m = if t.strobe {
            1
        } else {
            t.samples_per_period as u64
        };
        integ.sample(
            &mut st,
            base + t.periods,
            Schedule::PerPeriod(m),
            |e, s| {
                // Impacts on Sigma of the curve drawn: of the mirror image, the mirror face's.
                let on_sigma = if t.mirror {
                    e.is_impact_on(face.mirror())
                } else {
                    e.is_impact_on(face)
                };
                if on_sigma {
                    sec.push(if t.mirror { -e.v } else { e.v });
                }
                if !t.strobe {
                    push(s);
                }
            },
            push,
        )?;
    }
    if t.mirror {
        x.iter_mut().for_each(|z| *z = -*z);
        v.iter_mut().for_each(|z| *z = -*z);
    }
    Ok((tau, x, v, sec, energies, StateReport::of(&st, tp)))
}

fn range(s: &[f64]) -> [f64; 2] {
    s.iter().fold([f64::INFINITY, f64::NEG_INFINITY], |r, &a| {
        [r[0].min(a), r[1].max(a)]
    })
}

fn distinct(vals: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for &v in vals {
        if !out
            .iter()
            .any(|&u| (u - v).abs() <= 1e-6 * u.abs().max(v.abs()).max(1e-12))
        {
            out.push(v);
            if out.len() >= 16 {
                break;
            }
        }
    }
    out
}

/// Run the `trajectory` task; curves are computed in parallel (one thread each).
///
/// # Errors
/// Bad input or an integration failure.
pub fn run_trajectory(
    cfg: &ModelConfig,
    t: &TrajectoryTask,
) -> Result<TrajectoryReport, crate::Error> {
    t.validate_for(cfg)?;
    let specs: Vec<(ModelConfig, f64, Option<f64>, String)> = match &t.param {
        Some(p) => {
            let par = Param::parse(p)?;
            t.values
                .iter()
                .map(|&val| {
                    with_param(cfg, t.omega[0], &par, val)
                        .map(|(c, w)| (c, w, Some(val), format!("{p} = {val}")))
                })
                .collect::<Result<_, _>>()?
        }
        None => t
            .omega
            .iter()
            .map(|&w| (cfg.clone(), w, None, format!("omega = {w}")))
            .collect(),
    };
    let data: Vec<Curve> = specs
        .par_iter()
        .map(|(c, w, val, label)| {
            trajectory_curve(c, *w, t).map(|(tau, x, v, sec, energies, fin)| Curve {
                omega: *w,
                value: *val,
                label: label.clone(),
                tau,
                x,
                v,
                section_velocities: sec,
                energies,
                final_state: fin,
            })
        })
        .collect::<Result<_, _>>()?;
    report_from_curves(data, t)
}

/// The report of the integrated curves: summaries, figure and CSV.
///
/// # Errors
/// A figure failure.
pub(crate) fn report_from_curves(
    data: Vec<Curve>,
    t: &TrajectoryTask,
) -> Result<TrajectoryReport, crate::Error> {
    let curves = data
        .iter()
        .map(|cv| CurveSummary {
            omega: cv.omega,
            value: cv.value,
            points: cv.x.len(),
            x_range: range(&cv.x),
            v_range: range(&cv.v),
            section_velocities: distinct(&cv.section_velocities),
            impacts: cv.section_velocities.len(),
            final_state: cv.final_state.clone(),
        })
        .collect();
    let svg = match &t.svg {
        Some(_) => Some(
            crate::plot::render_svg(&trajectory_figure(&data, t)).map_err(|e| SceneError::Io {
                path: "svg".into(),
                message: e.to_string(),
            })?,
        ),
        None => None,
    };
    let csv = t.csv.as_ref().map(|_| trajectory_csv(&data));
    Ok(TrajectoryReport {
        curves,
        data,
        svg,
        csv,
    })
}

/// CSV of the curves: `curve,omega,value,tau,x,v,kinetic,strain,contact,load` (value empty
/// when no key is varied; the energies of [`Curve::energies`], empty where not computed).
pub fn trajectory_csv(data: &[Curve]) -> String {
    use std::fmt::Write;
    let mut s = String::from("curve,omega,value,tau,x,v,kinetic,strain,contact,load\n");
    for (i, cv) in data.iter().enumerate() {
        let val = cv.value.map(|v| v.to_string()).unwrap_or_default();
        for j in 0..cv.x.len() {
            let _ = write!(
                s,
                "{i},{},{val},{:.12},{:.12e},{:.12e}",
                cv.omega, cv.tau[j], cv.x[j], cv.v[j]
            );
            match cv.energies.get(j) {
                Some(e) => {
                    let _ = writeln!(
                        s,
                        ",{:.12e},{:.12e},{:.12e},{:.12e}",
                        e[0], e[1], e[2], e[3]
                    );
                }
                None => s.push_str(",,,,\n"),
            }
        }
    }
    s
}

/// Line styles of successive curves: the paper's solid, dotted, broken.
pub const CURVE_STYLES: [Style; 3] = [Style::Solid, Style::Dotted, Style::Dashed];

/// The trajectory figure: phase portrait, time history or stroboscopic cloud.
pub fn trajectory_figure(data: &[Curve], t: &TrajectoryTask) -> Figure {
    let series = data
        .iter()
        .enumerate()
        .map(|(i, cv)| {
            let points: Vec<(f64, f64)> = match t.plot {
                PlotKind::Phase => cv.x.iter().zip(&cv.v).map(|(&x, &v)| (x, v)).collect(),
                PlotKind::Time => cv.tau.iter().zip(&cv.x).map(|(&a, &x)| (a, x)).collect(),
            };
            let style = if t.strobe {
                Style::Circles
            } else {
                CURVE_STYLES[i % 3]
            };
            let color = if t.strobe { i % 5 } else { (i / 3) % 5 };
            let label = if data.len() > 1 {
                cv.label.clone()
            } else {
                String::new()
            };
            Series {
                points,
                style,
                color,
                label,
            }
        })
        .collect();
    let what = match (t.strobe, t.plot) {
        (true, PlotKind::Phase) => {
            format!("Stroboscopic points on Sigma_t ({} periods)", t.periods)
        }
        (true, PlotKind::Time) => "Contact-node x on Sigma_t vs tau".to_string(),
        (false, PlotKind::Phase) => "Phase portrait of the contact node".to_string(),
        (false, PlotKind::Time) => "Contact-node displacement vs time".to_string(),
    };
    let labels: Vec<&str> = data.iter().map(|c| c.label.as_str()).collect();
    let mut title = format!("{what}, {}", labels.join(", "));
    if t.mirror {
        title.push_str(" (mirror image)");
    }
    let (xl, yl) = match t.plot {
        PlotKind::Phase => (
            "x (contact-node displacement, units of X0)",
            "v (contact-node velocity dx/dtau)",
        ),
        PlotKind::Time => (
            "tau (dimensionless time omega0 t)",
            "x (contact-node displacement, units of X0)",
        ),
    };
    let mut f = Figure::new(title, xl, yl, series);
    if let Some(w) = t.window {
        f.x_range = Some((w[0], w[1]));
        f.y_range = Some((w[2], w[3]));
    }
    f
}

fn text(r: &TrajectoryReport) -> String {
    let mut out = String::new();
    for c in &r.curves {
        let what = c.value.map(|v| format!(", value {v}")).unwrap_or_default();
        line!(
        out,
            "omega = {}{what}: {} points, x in [{:.6}, {:.6}], v in [{:.6}, {:.6}], {} impacts on Sigma, distinct velocities {:?}",
            c.omega, c.points, c.x_range[0], c.x_range[1], c.v_range[0], c.v_range[1], c.impacts, c.section_velocities.iter().map(|&v| super::report::round6(v)).collect::<Vec<_>>()
        );
    }
    out
}
report!(TrajectoryReport, text);

/// Run the `trajectory` task and prepare its CSV and figure.
///
/// # Errors
/// As [`run_trajectory`]; an output directory that does not exist before any work.
pub fn prepare(cfg: &ModelConfig, task: &TrajectoryTask) -> Result<Run, crate::Error> {
    task.validate_for(cfg)?;
    check_outputs(&[task.csv.as_deref(), task.svg.as_deref()])?;
    let r = run_trajectory(cfg, task)?;
    let mut out = Outputs::default();
    out.add(task.csv.as_ref(), r.csv.as_ref());
    out.add(task.svg.as_ref(), r.svg.as_ref());
    Ok(Run::new(r, out))
}
