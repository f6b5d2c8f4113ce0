//! The `wear` task: work-rates on a periodic orbit, the wear-driven gap evolution (eq. 13) and
//! the incremental against the linear lifetime (paper Sections 5 and 6.2, Figs. 13-16). Any
//! model: every face wears, the control face's gap is the path's parameter (the paper's site 1
//! by default; `face`). The paper's rod keeps its documented report (`x1`, `x2`, `<w>_1`, `<w>_2`), any
//! other model reports every face ([`super::naming`]).

use super::checks::{face_of, require_mirror};
use super::initial::{initial_state_for, InitialState, StateReport};
use super::naming::face_label;
use super::report::{line, Outputs, Report, Run};
use super::SceneError;
use crate::model::{FaceId, ModelConfig, System};
use crate::orbit::{solve, switch_to_asymmetric, transient_guess, NewtonSettings};
use crate::plot::{Figure, Series, Style};
use crate::poincare::{PoincareMap, SectionKind};
pub use crate::wear::PhaseOrbit;
use crate::wear::{
    gap_evolution, lifetime, orbit_work, Lifetime, WearPath, WearSettings, WearStep, WearStop,
};
use serde::{Deserialize, Serialize};

fn default_step() -> f64 {
    0.01
}
fn default_transient() -> usize {
    1000
}
fn default_targets() -> Vec<f64> {
    vec![2.0, 3.0]
}

/// `wear`: follow the stable orbit while every face wears (eq. 13), the control face's gap
/// (site 1's by default) the parameter.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
#[serde(deny_unknown_fields)]
pub struct WearTask {
    /// Forcing frequency omega, in [1e-4, 1e4].
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub omega: f64,
    /// Final gap of the control face (units of X0, > its gap in the model; site 1's by
    /// default: contact.gap1).
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub to_gap: f64,
    /// RK4 step in x1, in [1e-6, 1].
    #[serde(default = "default_step")]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = default_step(), allow_negative_numbers = true)
    )]
    pub step: f64,
    /// Impact-map iterates of the transient that gives the start orbit, 0..=1e7.
    #[serde(default = "default_transient")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = default_transient()))]
    pub transient: usize,
    /// Start the transient from this state (default: rest; the command line reads it from the
    /// `--from-orbit` file, and then runs no transient).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub initial: Option<InitialState>,
    /// Start from the asymmetric orbit found by branch switching at the symmetric one.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub asymmetric: bool,
    /// Start from the mirror image of the start orbit (site 1 and 2 swap roles).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub mirror: bool,
    /// Gaps x1 at which to record the contact-node phase orbit (Fig. 16), comma-separated.
    #[serde(default)]
    #[cfg_attr(
        feature = "cli",
        arg(long, value_delimiter = ',', allow_negative_numbers = true)
    )]
    pub orbits_at: Vec<f64>,
    /// Target gaps of the lifetime comparison, comma-separated (the default: the two readings
    /// of "a wear depth twice the initial gap").
    #[serde(default = "default_targets")]
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            value_delimiter = ',',
            default_value = crate::cli::comma_list(&default_targets()),
            allow_negative_numbers = true
        )
    )]
    pub targets: Vec<f64>,
    /// Keep following the orbit after it loses stability (without it the path stops there, as
    /// the paper follows stable branches).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub follow_unstable: bool,
    /// Figure prefix: PREFIX-ratio.svg (Fig. 13), PREFIX-work.svg (Fig. 14), PREFIX-gaps.svg
    /// (Fig. 15) and, with --orbits-at, PREFIX-orbits.svg (Fig. 16).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub svg: Option<String>,
    /// Write the path (CSV: x1, x2, ratio, w1, w2, T, stable; a model beyond the paper's rod:
    /// every face's gap and work-rate, T, the spectral radius).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub csv: Option<String>,
    /// The control face whose gap is the path's parameter, `K+` or `K-` (default: site 0's
    /// positive face, the paper's site 1, or its negative face when it has none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub face: Option<String>,
    /// Start on entry N of the census at omega on Sigma_t (`orbit --search --section time`)
    /// instead of the transient's end; without it a census is run only when Newton does not
    /// converge from the transient's end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_name = "N"))]
    pub orbit: Option<usize>,
    /// Window starts of that census, 1..=4096.
    #[serde(default = "super::census::default_starts")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = super::census::default_starts()))]
    pub starts: usize,
}

impl WearTask {
    /// Check the task's values against the model.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<(), SceneError> {
        let bad = |key: &str, v: String, allowed: &str| SceneError::invalid(key, v, allowed);
        super::checks::check_transient(self.transient)?;
        super::census::check_census_of(self.orbit, self.starts, self.transient)?;
        if !(self.omega.is_finite() && self.omega > 0.0) {
            return Err(bad("omega", self.omega.to_string(), "a finite number > 0"));
        }
        // Bounded below so that the gap path takes at most about 1e6 Newton solves per unit
        // of gap (`--step 1e-9` ran until killed).
        if !(self.step.is_finite() && (1e-6..=1.0).contains(&self.step)) {
            return Err(bad("step", self.step.to_string(), "a number in [1e-6, 1]"));
        }
        if !(self.to_gap.is_finite() && self.to_gap > 0.0 && self.to_gap <= 100.0) {
            return Err(bad(
                "to_gap",
                self.to_gap.to_string(),
                "a gap in (0, 100] (units of X0), above contact.gap1",
            ));
        }
        super::checks::check_wear_steps(self.to_gap, self.step)?;
        for (field, list) in [("orbits_at", &self.orbits_at), ("targets", &self.targets)] {
            if let Some(x) = list.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
                return Err(bad(field, x.to_string(), "finite gaps > 0"));
            }
        }
        Ok(())
    }
}

/// One face at the start of a wear path (a model beyond the paper's rod).
#[derive(Debug, Clone, Serialize)]
pub struct WearFace {
    /// `site K +` / `site K -`.
    pub face: String,
    /// The face's initial gap.
    pub gap: f64,
    /// Impact velocities of the start orbit on the face.
    pub velocities: Vec<f64>,
    /// The face's start work-rate (eq. 9).
    pub work_rate: f64,
}

/// One point of the path as the report writes it: the paper's rod
/// `{x1, x2, ratio, w1, w2, t, stable, spectral_radius, impacts: [n1, n2]}`, any other model
/// `{gaps, rates, impacts, t, stable, spectral_radius}` per face (in `faces` order).
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum StepRecord {
    /// The paper's rod.
    Paper {
        /// Gap of site 1 (control parameter, units of X0).
        x1: f64,
        /// Gap of site 2 (eq. 13).
        x2: f64,
        /// `x2 / x1` (Fig. 13).
        ratio: f64,
        /// `<w>_1` (Fig. 14), units `k_c X0^2` per unit tau.
        w1: f64,
        /// `<w>_2`.
        w2: f64,
        /// Wear time `T` (eq. 13, contains `k'`; Fig. 15).
        t: f64,
        /// The orbit is stable.
        stable: bool,
        /// Largest multiplier modulus.
        spectral_radius: f64,
        /// Impacts on site 1 and site 2 per orbit period.
        impacts: (usize, usize),
    },
    /// Any other model.
    Faces {
        /// Per face: the gap.
        gaps: Vec<f64>,
        /// Per face: the work-rate.
        rates: Vec<f64>,
        /// Per face: impacts per orbit period.
        impacts: Vec<usize>,
        /// Wear time `T`.
        t: f64,
        /// The orbit is stable.
        stable: bool,
        /// Largest multiplier modulus.
        spectral_radius: f64,
    },
}

impl StepRecord {
    fn of(p: &WearStep, paper: bool) -> StepRecord {
        if paper {
            let (x1, x2) = (p.gap(FaceId::PAPER_SITE1), p.gap(FaceId::PAPER_SITE2));
            return StepRecord::Paper {
                x1,
                x2,
                ratio: x2 / x1,
                w1: p.rate(FaceId::PAPER_SITE1),
                w2: p.rate(FaceId::PAPER_SITE2),
                t: p.t,
                stable: p.stable,
                spectral_radius: p.spectral_radius,
                impacts: (
                    p.impacts_on(FaceId::PAPER_SITE1),
                    p.impacts_on(FaceId::PAPER_SITE2),
                ),
            };
        }
        StepRecord::Faces {
            gaps: p.gaps.clone(),
            rates: p.rates.clone(),
            impacts: p.impacts.clone(),
            t: p.t,
            stable: p.stable,
            spectral_radius: p.spectral_radius,
        }
    }
}

/// The path as the report writes it (the fields of [`WearPath`]).
#[derive(Debug, Clone, Serialize)]
pub struct PathReport {
    /// Forcing frequency.
    pub omega: f64,
    /// Step in the control gap.
    pub h: f64,
    /// The path.
    pub steps: Vec<StepRecord>,
    /// Why it ended before the target, if it did.
    pub stopped: Option<WearStop>,
    /// The control gap where impacts at a face ceased, if they did.
    pub impacts_cease_at: Option<f64>,
}

/// Report of the `wear` task.
#[derive(Debug, Clone, Serialize)]
pub struct WearReport {
    /// The start orbit.
    pub start: StateReport,
    /// The census entry the path started on, when not from the transient (absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub census_start: Option<super::census::CensusStart>,
    /// Impact velocities of the start orbit on site 1 and site 2 (the paper's rod).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start_velocities: Option<(Vec<f64>, Vec<f64>)>,
    /// Work-rates `<w>_1`, `<w>_2` of the start orbit (the paper's rod).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start_work_rates: Option<(f64, f64)>,
    /// The control face (a model beyond the paper's rod).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub control: Option<String>,
    /// Every face at the start, in the order of each step's lists (a model beyond the paper's
    /// rod).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub faces: Option<Vec<WearFace>>,
    /// The path (Figs. 13-15).
    #[serde(flatten)]
    pub path: PathReport,
    /// Incremental against linear lifetime for each target gap.
    pub lifetimes: Vec<Lifetime>,
    /// Phase orbits at the requested gaps (Fig. 16).
    pub phase_orbits: Vec<PhaseOrbit>,
    /// Forcing periods of the start orbit (for the text).
    #[serde(skip)]
    pub periods: u64,
    /// SVG files to write (path, text); not serialized.
    #[serde(skip)]
    pub figures: Vec<(String, String)>,
    /// CSV text; not serialized.
    #[serde(skip)]
    pub csv: Option<String>,
}

/// Run the `wear` task.
///
/// # Errors
/// Bad input, no start orbit, or a failed figure.
pub fn run_wear(cfg: &ModelConfig, t: &WearTask) -> Result<WearReport, crate::Error> {
    t.validate()?;
    let sys = cfg.build()?;
    let control = face_of(&sys, t.face.as_deref())?.unwrap_or_else(|| sys.reference_face());
    let g0 = sys.threshold(control).abs();
    let gap0 = sys.face(control).map_or(f64::NAN, |f| f.gap);
    if !(t.to_gap > gap0) {
        let name = if sys.paper_form() && control == FaceId::PAPER_SITE1 {
            "contact.gap1".to_string()
        } else {
            format!("the control face's ({})", face_label(&sys, control))
        };
        return Err(SceneError::invalid(
            "to_gap",
            t.to_gap,
            format!("a gap above {name} = {gap0}"),
        )
        .into());
    }
    let _ = g0;
    if t.asymmetric {
        require_mirror(&sys, "asymmetric")?;
    }
    if t.mirror {
        require_mirror(&sys, "mirror")?;
    }
    let mut map = PoincareMap::new(&sys, t.omega, SectionKind::Stroboscopic)?;
    let start = initial_state_for(cfg, &sys, t.omega, t.initial.as_ref())?;
    let census = super::census::settings(1, t.starts, t.transient);
    let guess = transient_guess(&mut map, &start, t.transient)?;
    let (guess, mut census_start) =
        super::census::chosen_start(&mut map, &start, guess, t.orbit, &census)?;
    let newton = NewtonSettings::default();
    let mut o = match solve(&mut map, &guess, 1, &newton) {
        Ok((o, _)) => o,
        Err(e) if census_start.is_none() => {
            let (st, cs) =
                super::census::fallback(&mut map, &start, 1, &census)?.map_err(|found| {
                    crate::continuation::ContinuationError::NotFound {
                        what: format!(
                            "period-one orbit at omega = {} to start the wear path on",
                            t.omega
                        ),
                        cause: format!("{e}; {found}"),
                    }
                })?;
            census_start = Some(cs);
            solve(&mut map, &st, 1, &newton)?.0
        }
        Err(e) => return Err(e.into()),
    };
    if t.asymmetric && o.symmetric {
        o = switch_to_asymmetric(&mut map, &o, &[1e-3, 1e-2, 3e-2, 0.1, 0.3], &newton)?;
    }
    if t.mirror {
        let m = crate::orbit::mirror_start(&mut map, &o)?;
        o = solve(&mut map, &m, 1, &newton)?.0;
    }
    let w0 = orbit_work(&mut map, &o)?;
    let settings = WearSettings {
        omega: t.omega,
        control,
        to: t.to_gap,
        h: t.step,
        k: o.periods as usize,
        stop_unstable: !t.follow_unstable,
        coeff: Vec::new(),
        newton,
    };
    let path = gap_evolution(&sys, &o.start, &settings)?;
    let lifetimes = t.targets.iter().map(|&x| lifetime(&path, x)).collect();
    let phase_orbits = t
        .orbits_at
        .iter()
        .filter_map(|&x| path.phase_orbit(&sys, x))
        .collect::<Vec<_>>();
    let paper = sys.paper_form() && control == FaceId::PAPER_SITE1;
    let tp = map.period();
    let mut figures = Vec::new();
    if let Some(prefix) = &t.svg {
        for (name, fig) in wear_figures(&sys, &path, &phase_orbits, t.omega) {
            let svg = crate::plot::render_svg(&fig).map_err(|e| SceneError::Io {
                path: prefix.clone(),
                message: e.to_string(),
            })?;
            figures.push((format!("{prefix}-{name}.svg"), svg));
        }
    }
    let csv = t.csv.as_ref().map(|_| path_csv(&sys, &path, paper));
    Ok(WearReport {
        start: StateReport::of(&o.start, tp),
        census_start,
        start_velocities: paper
            .then(|| (o.section_velocities.clone(), o.mirror_velocities.clone())),
        start_work_rates: paper.then(|| w0.paper_rates()),
        control: (!paper).then(|| face_label(&sys, control)),
        faces: (!paper).then(|| {
            sys.faces()
                .map(|f| WearFace {
                    face: face_label(&sys, f),
                    gap: sys.face(f).map_or(f64::NAN, |x| x.gap),
                    velocities: o.impact_velocities(f),
                    work_rate: w0.rate(f),
                })
                .collect()
        }),
        path: PathReport {
            omega: path.omega,
            h: path.h,
            steps: path
                .steps
                .iter()
                .map(|p| StepRecord::of(p, paper))
                .collect(),
            stopped: path.stopped.clone(),
            impacts_cease_at: path.impacts_cease_at,
        },
        lifetimes,
        phase_orbits,
        periods: o.periods,
        figures,
        csv,
    })
}

/// The path's CSV: the paper's rod `x1,x2,ratio,w1,w2,T,stable,spectral_radius`, any other
/// model every face's gap and work-rate, then T and the spectral radius.
fn path_csv(sys: &System, path: &WearPath, paper: bool) -> String {
    if paper {
        let mut s = String::from("x1,x2,ratio,w1,w2,T,stable,spectral_radius\n");
        for p in &path.steps {
            let (x1, x2) = (p.gap(FaceId::PAPER_SITE1), p.gap(FaceId::PAPER_SITE2));
            s.push_str(&format!(
                "{:.10},{:.10},{:.10},{:.10e},{:.10e},{:.10e},{},{:.8}\n",
                x1,
                x2,
                x2 / x1,
                p.rate(FaceId::PAPER_SITE1),
                p.rate(FaceId::PAPER_SITE2),
                p.t,
                p.stable,
                p.spectral_radius
            ));
        }
        return s;
    }
    let faces: Vec<FaceId> = sys.faces().collect();
    let names: Vec<String> = faces
        .iter()
        .map(|f| format!("gap_{f}"))
        .chain(faces.iter().map(|f| format!("w_{f}")))
        .collect();
    let mut s = format!("{},T,stable,spectral_radius\n", names.join(","));
    for p in &path.steps {
        let mut row: Vec<String> = p.gaps.iter().map(|g| format!("{g:.10}")).collect();
        row.extend(p.rates.iter().map(|w| format!("{w:.10e}")));
        s.push_str(&format!(
            "{},{:.10e},{},{:.8}\n",
            row.join(","),
            p.t,
            p.stable,
            p.spectral_radius
        ));
    }
    s
}

/// The figures of Figs. 13-16: the gap ratio (mirror face over control face) against the
/// control gap, every face's work-rate against it, every face's gap against the wear time, and
/// the phase orbits. The paper's rod: `x1`, `x2`, site 1 solid, site 2 dashed.
fn wear_figures(
    sys: &System,
    path: &WearPath,
    orbits: &[PhaseOrbit],
    omega: f64,
) -> Vec<(&'static str, Figure)> {
    let c = path.control;
    let paper = sys.paper_form() && c == FaceId::PAPER_SITE1;
    let faces: Vec<FaceId> = sys.faces().collect();
    let pts = |f: &dyn Fn(&WearStep) -> (f64, f64)| path.steps.iter().map(f).collect::<Vec<_>>();
    let (gname, gdesc) = if paper {
        (
            "x1".to_string(),
            "x1 (gap of site 1, units of X0)".to_string(),
        )
    } else {
        (
            format!("gap {c}"),
            format!(
                "gap of the control face {} (units of X0)",
                face_label(sys, c)
            ),
        )
    };
    // Per face: its label in the legends (site 1, site 2 / site K +), its style and colour.
    let legend = |i: usize, f: FaceId, gap: bool| -> (String, Style, usize) {
        let label = if paper {
            if gap {
                format!("x{}", f.side.paper_site())
            } else {
                face_label(sys, f)
            }
        } else {
            face_label(sys, f)
        };
        let style = if i % 2 == 0 {
            Style::Solid
        } else {
            Style::Dashed
        };
        (label, style, if paper { 2 * i } else { i })
    };
    let mirror = c.mirror();
    let ratio_title = if paper {
        format!("Gap ratio x2/x1 vs gap x1 at omega = {omega} (Fig. 13)")
    } else {
        format!("Gap ratio {mirror}/{c} vs gap {c} at omega = {omega} (Fig. 13)")
    };
    let mut out = vec![
        (
            "ratio",
            Figure {
                x_range: None,
                y_range: None,
                log_y: false,
                title: ratio_title,
                xlabel: gdesc.clone(),
                ylabel: if paper {
                    "x2 / x1".into()
                } else {
                    format!("gap {mirror} / gap {c}")
                },
                series: vec![Series {
                    points: pts(&|p| (p.control, p.gap(mirror) / p.control)),
                    style: Style::Solid,
                    color: 0,
                    label: String::new(),
                }],
            },
        ),
        (
            "work",
            Figure {
                x_range: None,
                y_range: None,
                log_y: false,
                title: format!("Impact work-rate vs gap {gname} at omega = {omega} (Fig. 14)"),
                xlabel: gdesc.clone(),
                ylabel: "<w> (units k_c X0^2 per unit tau)".into(),
                series: faces
                    .iter()
                    .enumerate()
                    .map(|(i, &f)| {
                        let (label, style, color) = legend(i, f, false);
                        Series {
                            points: pts(&|p| (p.control, p.rate(f))),
                            style,
                            color,
                            label,
                        }
                    })
                    .collect(),
            },
        ),
        (
            "gaps",
            Figure {
                x_range: None,
                y_range: None,
                log_y: false,
                title: format!("Gaps vs wear time at omega = {omega} (Fig. 15)"),
                xlabel: "wear time T (eq. 13, includes k')".into(),
                ylabel: "gap (units of X0)".into(),
                series: faces
                    .iter()
                    .enumerate()
                    .map(|(i, &f)| {
                        let (label, style, color) = legend(i, f, true);
                        Series {
                            points: pts(&|p| (p.t, p.gap(f))),
                            style,
                            color,
                            label,
                        }
                    })
                    .collect(),
            },
        ),
    ];
    if !orbits.is_empty() {
        out.push((
            "orbits",
            Figure {
                x_range: None,
                y_range: None,
                log_y: false,
                title: format!("Contact-node phase orbits at omega = {omega} (Fig. 16)"),
                xlabel: "x (contact node, units of X0)".into(),
                ylabel: "v = dx/dtau".into(),
                series: orbits
                    .iter()
                    .enumerate()
                    .map(|(i, o)| Series {
                        points: o.points.iter().map(|p| (p[0], p[1])).collect(),
                        style: if i == 0 { Style::Solid } else { Style::Dashed },
                        color: if i == 0 { 0 } else { 3 },
                        label: format!("{gname} = {:.3}", o.x1),
                    })
                    .collect(),
            },
        ));
    }
    out
}

/// The `wear` report with the forcing frequency it was asked for (the text names it).
struct WearRun {
    r: WearReport,
    omega: f64,
}

impl Report for WearRun {
    fn text(&self) -> String {
        let r = &self.r;
        let mut out = String::new();
        if let Some(cs) = &r.census_start {
            line!(out, "{}", cs.text());
        }
        match (&r.start_velocities, &r.start_work_rates, &r.faces) {
            (Some(v), Some(w), _) => paper_text(self.omega, r, v, *w, &mut out),
            (_, _, Some(faces)) => faces_text(self.omega, r, faces, &mut out),
            _ => {}
        }
        if let Some(s) = &r.path.stopped {
            line!(out, "stopped: {s}");
        }
        for l in &r.lifetimes {
            match (l.incremental, l.ratio) {
                (Some(t), Some(q)) => line!(out, "to gap {:.3} (wear depth {:.3}): incremental T = {:.6e}, linear = {:.6e}, incremental / linear = {:.4}", l.target_gap, l.wear_depth, t, l.linear.unwrap_or_default(), q),
                _ => match l.linear {
                    Some(lin) => line!(out, "to gap {:.3}: not reached (linear estimate {:.6e})", l.target_gap, lin),
                    None => line!(out, "to gap {:.3}: not reached (no linear estimate: the start orbit does no work on the control face)", l.target_gap),
                },
            }
        }
        out
    }
    fn json(&self) -> serde_json::Result<String> {
        serde_json::to_string(&self.r)
    }
}

/// The rows shown: at most about 20, the last always.
fn shown(n: usize) -> impl Fn(usize) -> bool {
    let every = (n / 20).max(1);
    move |i| i % every == 0 || i + 1 == n
}

/// The paper's rod: velocities, rates and the path of x1, x2, `<w>_1`, `<w>_2`.
fn paper_text(
    omega: f64,
    r: &WearReport,
    v: &(Vec<f64>, Vec<f64>),
    w: (f64, f64),
    out: &mut String,
) {
    line!(
        out,
        "omega = {}: start orbit impact velocities site 1 {:?}, site 2 {:?}",
        omega,
        v.0,
        v.1
    );
    line!(
        out,
        "start work-rates <w>_1 = {:.6e}, <w>_2 = {:.6e}",
        w.0,
        w.1
    );
    line!(
        out,
        "{:>9} {:>9} {:>8} {:>12} {:>12} {:>12} {:>7}",
        "x1",
        "x2",
        "x2/x1",
        "<w>_1",
        "<w>_2",
        "T",
        "stable"
    );
    let show = shown(r.path.steps.len());
    for (i, p) in r.path.steps.iter().enumerate() {
        if let (
            true,
            StepRecord::Paper {
                x1,
                x2,
                ratio,
                w1,
                w2,
                t,
                stable,
                ..
            },
        ) = (show(i), p)
        {
            line!(
                out,
                "{:>9.4} {:>9.4} {:>8.4} {:>12.5e} {:>12.5e} {:>12.5e} {:>7}",
                x1,
                x2,
                ratio,
                w1,
                w2,
                t,
                stable
            );
        }
    }
}

/// Any other model: every face's start, then every face's gap and work-rate along the path.
fn faces_text(omega: f64, r: &WearReport, faces: &[WearFace], out: &mut String) {
    line!(
        out,
        "omega = {}: start orbit on Sigma_t ({} forcing period(s)), control face {}",
        omega,
        r.periods,
        r.control.as_deref().unwrap_or("")
    );
    for f in faces {
        let v: Vec<String> = f.velocities.iter().map(|v| format!("{v:.6}")).collect();
        line!(
            out,
            "  {}: gap {}, impacts [{}], start work-rate {:.6e}",
            f.face,
            f.gap,
            v.join(", "),
            f.work_rate
        );
    }
    let tags: Vec<String> = faces
        .iter()
        .map(|f| f.face.trim_start_matches("site ").replace(' ', ""))
        .collect();
    let mut head = String::new();
    for t in &tags {
        head.push_str(&format!(" {:>9}", format!("gap {t}")));
    }
    for t in &tags {
        head.push_str(&format!(" {:>12}", format!("<w> {t}")));
    }
    line!(out, "{head} {:>12} {:>8}", "T", "|mu|max");
    let show = shown(r.path.steps.len());
    for (i, p) in r.path.steps.iter().enumerate() {
        if let (
            true,
            StepRecord::Faces {
                gaps,
                rates,
                t,
                spectral_radius,
                ..
            },
        ) = (show(i), p)
        {
            let mut row = String::new();
            for g in gaps {
                row.push_str(&format!(" {g:>9.4}"));
            }
            for w in rates {
                row.push_str(&format!(" {w:>12.5e}"));
            }
            line!(out, "{row} {t:>12.5e} {spectral_radius:>8.5}");
        }
    }
}

/// Run the `wear` task with a progress bar over the gap range on a terminal (unless `quiet`;
/// the wear integration reports each step, [`crate::files::progress::report`]) and prepare its
/// figures and CSV.
///
/// # Errors
/// As [`run_wear`].
pub fn prepare(cfg: &ModelConfig, t: &WearTask, quiet: bool) -> Result<Run, crate::Error> {
    let from = cfg
        .contact
        .gap1
        .map_or_else(|| "none".to_string(), |g| g.to_string());
    let bar =
        crate::files::progress::Progress::fraction(&format!("gap1 {from} -> {}", t.to_gap), quiet);
    let r = run_wear(cfg, t);
    drop(bar);
    let r = r?;
    let mut out = Outputs::default();
    for (path, text) in &r.figures {
        out.add(Some(path), Some(text));
    }
    out.add(t.csv.as_ref(), r.csv.as_ref());
    Ok(Run::new(WearRun { r, omega: t.omega }, out))
}
