//! The `wear` task: work-rates on a periodic orbit, the wear-driven gap evolution (eq. 13) and
//! the incremental against the linear lifetime (paper Sections 5 and 6.2, Figs. 13-16).

use super::initial::{initial_state_for, InitialState, StateReport};
use super::report::{line, Outputs, Report, Run};
use super::SceneError;
use crate::integrate::{run_until, State};
use crate::model::ModelConfig;
use crate::orbit::{solve, switch_to_asymmetric, transient_guess, NewtonSettings};
use crate::plot::{Figure, Series, Style};
use crate::poincare::{PoincareMap, SectionKind};
use crate::wear::{lifetime, orbit_work, wear_evolution, Lifetime, WearPath, WearSettings};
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

/// `wear`: follow the stable orbit while site 1 wears (eq. 13).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WearTask {
    /// Forcing frequency omega (> 0).
    pub omega: f64,
    /// Final gap of site 1 (> the model's `contact.gap1`).
    pub to_gap: f64,
    /// RK4 step in `x1` (default 0.01).
    #[serde(default = "default_step")]
    pub step: f64,
    /// Impact-map iterates of the transient that gives the start orbit (default 1000).
    #[serde(default = "default_transient")]
    pub transient: usize,
    /// Start the transient from this state (default: rest).
    #[serde(default)]
    pub initial: Option<InitialState>,
    /// Start from the asymmetric orbit reached by branch switching at the symmetric orbit found
    /// by the transient (default false).
    #[serde(default)]
    pub asymmetric: bool,
    /// Start from the mirror image of the start orbit (site 1 and 2 swap roles; default false).
    #[serde(default)]
    pub mirror: bool,
    /// Gaps `x1` at which to record the phase orbit of the contact node (Fig. 16).
    #[serde(default)]
    pub orbits_at: Vec<f64>,
    /// Target gaps of the lifetime comparison (default [2, 3]: the two readings of "a wear
    /// depth twice the initial gap").
    #[serde(default = "default_targets")]
    pub targets: Vec<f64>,
    /// Follow the orbit after it loses stability (default false: stop there, as the paper
    /// follows stable branches).
    #[serde(default)]
    pub follow_unstable: bool,
    /// Write the figures to `PREFIX-ratio.svg` (Fig. 13), `PREFIX-work.svg` (Fig. 14),
    /// `PREFIX-gaps.svg` (Fig. 15) and, with `orbits_at`, `PREFIX-orbits.svg` (Fig. 16).
    #[serde(default)]
    pub svg: Option<String>,
    /// Write the path (x1, x2, ratio, w1, w2, T, stable) to this CSV file.
    #[serde(default)]
    pub csv: Option<String>,
}

impl WearTask {
    /// Check the task's values against the model.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<(), SceneError> {
        let bad = |key: &str, v: String, allowed: &str| SceneError::invalid(key, v, allowed);
        super::checks::check_transient(self.transient)?;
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
        if let Some(x) = self
            .orbits_at
            .iter()
            .chain(&self.targets)
            .find(|x| !(x.is_finite() && **x > 0.0))
        {
            return Err(bad("orbits_at/targets", x.to_string(), "finite gaps > 0"));
        }
        Ok(())
    }
}

/// The phase orbit of the contact node at one gap (Fig. 16).
#[derive(Debug, Clone, Serialize)]
pub struct PhaseOrbit {
    /// Gap of site 1.
    pub x1: f64,
    /// Gap of site 2 there.
    pub x2: f64,
    /// Contact-node `(x, v)` samples over one orbit period (256 per forcing period).
    pub points: Vec<[f64; 2]>,
}

/// Report of the `wear` task.
#[derive(Debug, Clone, Serialize)]
pub struct WearReport {
    /// The start orbit.
    pub start: StateReport,
    /// Impact velocities of the start orbit on site 1 and site 2.
    pub start_velocities: (Vec<f64>, Vec<f64>),
    /// Work-rates `<w>_1`, `<w>_2` of the start orbit.
    pub start_work_rates: (f64, f64),
    /// The path (Figs. 13-15).
    #[serde(flatten)]
    pub path: WearPath,
    /// Incremental against linear lifetime for each target gap.
    pub lifetimes: Vec<Lifetime>,
    /// Phase orbits at the requested gaps (Fig. 16).
    pub phase_orbits: Vec<PhaseOrbit>,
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
    if t.to_gap <= cfg.contact.gap1 {
        return Err(SceneError::invalid(
            "to_gap",
            t.to_gap,
            format!("a gap above contact.gap1 = {}", cfg.contact.gap1),
        )
        .into());
    }
    let sys = cfg.build()?;
    let mut map = PoincareMap::new(&sys, t.omega, SectionKind::Stroboscopic)?;
    let start = initial_state_for(cfg, &sys, t.omega, t.initial.as_ref())?;
    let guess = transient_guess(&mut map, &start, t.transient)?;
    let newton = NewtonSettings::default();
    let (mut o, _) = solve(&mut map, &guess, 1, &newton)?;
    if t.asymmetric && o.symmetric {
        o = switch_to_asymmetric(&mut map, &o, &[1e-3, 1e-2, 3e-2, 0.1, 0.3], &newton)?;
    }
    if t.mirror {
        let m = crate::orbit::mirror_start(&mut map, &o)?;
        o = solve(&mut map, &m, 1, &newton)?.0;
    }
    let w0 = orbit_work(&mut map, &o)?.rates();
    let settings = WearSettings {
        omega: t.omega,
        x1_to: t.to_gap,
        h: t.step,
        k: o.periods as usize,
        stop_unstable: !t.follow_unstable,
        newton,
    };
    let path = wear_evolution(cfg, &o.start, &settings)?;
    let lifetimes = t.targets.iter().map(|&x| lifetime(&path, x)).collect();
    let phase_orbits = t
        .orbits_at
        .iter()
        .filter_map(|&x| phase_orbit(cfg, t.omega, &path, x))
        .collect::<Vec<_>>();
    let tp = map.period();
    let mut figures = Vec::new();
    if let Some(prefix) = &t.svg {
        for (name, fig) in wear_figures(&path, &phase_orbits, t.omega) {
            let svg = crate::plot::render_svg(&fig).map_err(|e| SceneError::Io {
                path: prefix.clone(),
                message: e,
            })?;
            figures.push((format!("{prefix}-{name}.svg"), svg));
        }
    }
    let csv = t.csv.as_ref().map(|_| {
        let mut s = String::from("x1,x2,ratio,w1,w2,T,stable,spectral_radius\n");
        for p in &path.steps {
            s.push_str(&format!(
                "{:.10},{:.10},{:.10},{:.10e},{:.10e},{:.10e},{},{:.8}\n",
                p.x1, p.x2, p.ratio, p.w1, p.w2, p.t, p.stable, p.spectral_radius
            ));
        }
        s
    });
    Ok(WearReport {
        start: StateReport::of(&o.start, tp),
        start_velocities: (o.section_velocities.clone(), o.site2_velocities.clone()),
        start_work_rates: w0,
        path,
        lifetimes,
        phase_orbits,
        figures,
        csv,
    })
}

/// The contact-node phase orbit at gap `x1` on the path (the nearest path point's orbit).
fn phase_orbit(cfg: &ModelConfig, omega: f64, path: &WearPath, x1: f64) -> Option<PhaseOrbit> {
    let p = path
        .steps
        .iter()
        .min_by(|a, b| (a.x1 - x1).abs().total_cmp(&(b.x1 - x1).abs()))?;
    if (p.x1 - x1).abs() > path.h {
        return None;
    }
    let mut c = *cfg;
    c.contact.gap1 = p.x1;
    c.contact.gap2 = p.x2;
    let sys = c.build().ok()?;
    let mut integ = crate::integrate::exact::ExactIntegrator::new(&sys, omega).ok()?;
    let tp = std::f64::consts::TAU / omega;
    let mut st: State = p.start.clone();
    let n = sys.ndof();
    let dof = sys.contact.dof;
    let mut points = vec![[st.y[dof], st.y[n + dof]]];
    let p0 = st.time.period;
    for target in crate::integrate::sample_times(p0, 1, 256, tp) {
        run_until(&mut integ, &mut st, target, |_, _| {}).ok()?;
        points.push([st.y[dof], st.y[n + dof]]);
    }
    Some(PhaseOrbit {
        x1: p.x1,
        x2: p.x2,
        points,
    })
}

fn wear_figures(path: &WearPath, orbits: &[PhaseOrbit], omega: f64) -> Vec<(&'static str, Figure)> {
    let pts = |f: &dyn Fn(&crate::wear::WearStep) -> (f64, f64)| {
        path.steps.iter().map(f).collect::<Vec<_>>()
    };
    let mut out = vec![
        (
            "ratio",
            Figure {
                x_range: None,
                y_range: None,
                log_y: false,
                title: format!("Gap ratio x2/x1 vs gap x1 at omega = {omega} (Fig. 13)"),
                xlabel: "x1 (gap of site 1, units of X0)".into(),
                ylabel: "x2 / x1".into(),
                series: vec![Series {
                    points: pts(&|p| (p.x1, p.ratio)),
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
                title: format!("Impact work-rate vs gap x1 at omega = {omega} (Fig. 14)"),
                xlabel: "x1 (gap of site 1, units of X0)".into(),
                ylabel: "<w> (units k_c X0^2 per unit tau)".into(),
                series: vec![
                    Series {
                        points: pts(&|p| (p.x1, p.w1)),
                        style: Style::Solid,
                        color: 0,
                        label: "site 1".into(),
                    },
                    Series {
                        points: pts(&|p| (p.x1, p.w2)),
                        style: Style::Dashed,
                        color: 2,
                        label: "site 2".into(),
                    },
                ],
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
                series: vec![
                    Series {
                        points: pts(&|p| (p.t, p.x1)),
                        style: Style::Solid,
                        color: 0,
                        label: "x1".into(),
                    },
                    Series {
                        points: pts(&|p| (p.t, p.x2)),
                        style: Style::Dashed,
                        color: 2,
                        label: "x2".into(),
                    },
                ],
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
                        label: format!("x1 = {:.3}", o.x1),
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
        let task = self;
        let mut out = String::new();
        line!(
            out,
            "omega = {}: start orbit impact velocities site 1 {:?}, site 2 {:?}",
            task.omega,
            r.start_velocities.0,
            r.start_velocities.1
        );
        line!(
            out,
            "start work-rates <w>_1 = {:.6e}, <w>_2 = {:.6e}",
            r.start_work_rates.0,
            r.start_work_rates.1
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
        let n = r.path.steps.len();
        let every = (n / 20).max(1);
        for (i, p) in r.path.steps.iter().enumerate() {
            if i % every == 0 || i + 1 == n {
                line!(
                    out,
                    "{:>9.4} {:>9.4} {:>8.4} {:>12.5e} {:>12.5e} {:>12.5e} {:>7}",
                    p.x1,
                    p.x2,
                    p.ratio,
                    p.w1,
                    p.w2,
                    p.t,
                    p.stable
                );
            }
        }
        if let Some(s) = &r.path.stopped {
            line!(out, "stopped: {s}");
        }
        for l in &r.lifetimes {
            match (l.incremental, l.ratio) {
            (Some(t), Some(q)) => line!(out, "to gap {:.3} (wear depth {:.3}): incremental T = {:.6e}, linear = {:.6e}, incremental / linear = {:.4}", l.target_gap, l.wear_depth, t, l.linear, q),
            _ => line!(out, "to gap {:.3}: not reached (linear estimate {:.6e})", l.target_gap, l.linear),
        }
        }
        out
    }
    fn json(&self) -> serde_json::Result<String> {
        serde_json::to_string(&self.r)
    }
}

/// Run the `wear` task with a progress bar over the gap range on a terminal (unless `quiet`;
/// the wear integration reports each step, [`crate::files::progress::report`]) and prepare its
/// figures and CSV.
///
/// # Errors
/// As [`run_wear`].
pub fn prepare(cfg: &ModelConfig, t: &WearTask, quiet: bool) -> Result<Run, crate::Error> {
    let bar = crate::files::progress::Progress::fraction(
        &format!("gap1 {} -> {}", cfg.contact.gap1, t.to_gap),
        quiet,
    );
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
