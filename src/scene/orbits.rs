//! The `orbit` and `continue` tasks: periodic orbits, their multipliers, and branches with their
//! bifurcations (paper Sections 3.2, 4 and 6.1).

use super::tasks::{initial_state_for, InitialState};
use super::SceneError;
use crate::continuation::{continue_branch, Branch, ContinuationSettings, Param};
use crate::integrate::State;
use crate::model::ModelConfig;
use crate::orbit::{mirror_start, solve, transient_guess, NewtonSettings, Orbit, ShootInfo};
use crate::plot::{Figure, Series, Style};
use crate::poincare::{PoincareMap, SectionKind};
use serde::{Deserialize, Serialize};

fn default_k() -> usize {
    1
}
fn default_transient() -> usize {
    300
}
fn default_true() -> bool {
    true
}

fn check_omega(key: &str, w: f64) -> Result<(), SceneError> {
    if w.is_finite() && w > 0.0 {
        Ok(())
    } else {
        Err(SceneError::invalid(key, w.to_string(), "a finite number > 0"))
    }
}

fn check_k(k: usize) -> Result<(), SceneError> {
    if (1..=1000).contains(&k) {
        Ok(())
    } else {
        Err(SceneError::invalid("period", k.to_string(), "an integer in 1..=1000"))
    }
}

/// `orbit`: a periodic orbit by Newton from a transient (or a given state).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrbitTask {
    /// Forcing frequency omega (> 0).
    pub omega: f64,
    /// Section: `impact` (Sigma, default) or `time` (Sigma_t).
    #[serde(default)]
    pub section: SectionKind,
    /// Map iterates `k` of the fixed point: impacts on Sigma per orbit, or forcing periods on
    /// Sigma_t (default 1).
    #[serde(default = "default_k")]
    pub period: usize,
    /// Map iterates from the start state before Newton (default 300).
    #[serde(default = "default_transient")]
    pub transient: usize,
    /// Start state (default: from rest).
    #[serde(default)]
    pub initial: Option<InitialState>,
    /// Also report the mirror orbit (x -> -x, tau -> tau + T/2), built by symmetry (default false).
    #[serde(default)]
    pub mirror: bool,
}

impl OrbitTask {
    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<(), SceneError> {
        check_omega("omega", self.omega)?;
        check_k(self.period)
    }
}

/// A state in a report: time and the dof vectors.
#[derive(Debug, Clone, Serialize)]
pub struct StateReport {
    /// Dimensionless time.
    pub tau: f64,
    /// Forcing-period index.
    pub period: u64,
    /// Phase in the period.
    pub phase: f64,
    /// Displacements.
    pub x: Vec<f64>,
    /// Velocities.
    pub v: Vec<f64>,
}

impl StateReport {
    /// From a state of a model with `n` dofs and period `tp`.
    pub fn of(s: &State, tp: f64) -> StateReport {
        let n = s.y.len() / 2;
        StateReport {
            tau: s.time.tau(tp),
            period: s.time.period,
            phase: s.time.phase,
            x: s.y.rows(0, n).iter().copied().collect(),
            v: s.y.rows(n, n).iter().copied().collect(),
        }
    }
}

/// Report of the `orbit` task (`vibroimpact orbit --json`).
#[derive(Debug, Clone, Serialize)]
pub struct OrbitReport {
    /// True when Newton converged (otherwise the command fails with the error).
    pub converged: bool,
    /// Forcing frequency.
    pub omega: f64,
    /// Section used.
    pub section: SectionKind,
    /// Forcing periods `n` the orbit spans.
    pub period: u64,
    /// Map iterates `k`.
    pub k: usize,
    /// Impacts on Sigma (site 1) per orbit period.
    pub impacts_per_period: usize,
    /// Impact velocities on Sigma along the orbit.
    pub section_velocities: Vec<f64>,
    /// Impact velocities on site 2 along the orbit.
    pub site2_velocities: Vec<f64>,
    /// The fixed point as a state.
    pub state: StateReport,
    /// Floquet multipliers `[re, im]` by decreasing modulus.
    pub multipliers: Vec<[f64; 2]>,
    /// Largest multiplier modulus.
    pub spectral_radius: f64,
    /// All multipliers inside the unit circle.
    pub stable: bool,
    /// The orbit is its own mirror image.
    pub symmetric: bool,
    /// Final Newton residual `|F|_inf`.
    pub residual: f64,
    /// Newton iterations.
    pub iterations: usize,
    /// The mirror orbit's impact velocities on Sigma (when asked and the orbit is asymmetric).
    pub mirror_section_velocities: Option<Vec<f64>>,
}

fn orbit_report(o: &Orbit, info: ShootInfo, omega: f64, tp: f64) -> OrbitReport {
    OrbitReport {
        converged: true,
        omega,
        section: o.section,
        period: o.periods,
        k: o.k,
        impacts_per_period: o.impacts(),
        section_velocities: o.section_velocities.clone(),
        site2_velocities: o.site2_velocities.clone(),
        state: StateReport::of(&o.start, tp),
        multipliers: o.multipliers.iter().map(|m| [m.re, m.im]).collect(),
        spectral_radius: o.spectral_radius(),
        stable: o.stable(),
        symmetric: o.symmetric,
        residual: info.residual,
        iterations: info.iterations,
        mirror_section_velocities: None,
    }
}

/// Run the `orbit` task.
///
/// # Errors
/// Bad input ([`SceneError`]) or a failed solve ([`crate::Error::Orbit`]).
pub fn run_orbit(cfg: &ModelConfig, t: &OrbitTask) -> Result<OrbitReport, crate::Error> {
    t.validate()?;
    let sys = cfg.build()?;
    let mut map = PoincareMap::new(&sys, t.omega, t.section)?;
    let start = initial_state_for(cfg, &sys, t.omega, t.initial.as_ref())?;
    let guess = transient_guess(&mut map, &start, t.transient)?;
    let (o, info) = solve(&mut map, &guess, t.period, &NewtonSettings::default())?;
    let mut r = orbit_report(&o, info, t.omega, map.period());
    if t.mirror && !o.symmetric {
        let m = mirror_start(&mut map, &o)?;
        let (om, _) = solve(&mut map, &m, o.k, &NewtonSettings::default())?;
        r.mirror_section_velocities = Some(om.section_velocities);
    }
    Ok(r)
}

fn default_lyapunov_section() -> SectionKind {
    SectionKind::Stroboscopic
}
fn default_lyapunov_transient() -> usize {
    300
}
fn default_lyapunov_iterates() -> usize {
    2000
}

/// `lyapunov`: the largest Lyapunov exponent of the Poincaré map
/// ([`crate::poincare::largest_lyapunov`]): positive on a chaotic attractor (the paper's
/// "chaos at 6.515", Section 6.1), `ln |mu_max|` per iterate on a stable periodic orbit.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LyapunovTask {
    /// Forcing frequency omega, > 0.
    pub omega: f64,
    /// Section (default `time`, Sigma_t: the exponent is per forcing period).
    #[serde(default = "default_lyapunov_section")]
    pub section: SectionKind,
    /// Map iterates before the tangent vector is started (default 300), `0..=10000000`.
    #[serde(default = "default_lyapunov_transient")]
    pub transient: usize,
    /// Map iterates averaged (default 2000), `2..=10000000`.
    #[serde(default = "default_lyapunov_iterates")]
    pub iterates: usize,
    /// Start state (default: from rest; give a state on a branch to measure its attractor).
    #[serde(default)]
    pub initial: Option<InitialState>,
}

impl LyapunovTask {
    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<(), SceneError> {
        check_omega("omega", self.omega)?;
        let bad = |key: &str, v: usize, allowed: &str| SceneError::invalid(key, v.to_string(), allowed);
        if self.transient > 10_000_000 {
            return Err(bad("transient", self.transient, "an integer in 0..=10000000"));
        }
        if !(2..=10_000_000).contains(&self.iterates) {
            return Err(bad("iterates", self.iterates, "an integer in 2..=10000000"));
        }
        Ok(())
    }
}

/// Report of the `lyapunov` task.
#[derive(Debug, Clone, Serialize)]
pub struct LyapunovReport {
    /// Forcing frequency.
    pub omega: f64,
    /// Section used.
    pub section: SectionKind,
    /// The estimate (exponent per map iterate, its first half, iterates).
    pub estimate: crate::poincare::LyapunovEstimate,
}

/// Run the `lyapunov` task.
///
/// # Errors
/// Bad input ([`SceneError`]) or a failed map iterate (for example no impact on Sigma).
pub fn run_lyapunov(cfg: &ModelConfig, t: &LyapunovTask) -> Result<LyapunovReport, crate::Error> {
    t.validate()?;
    let sys = cfg.build()?;
    let mut map = PoincareMap::new(&sys, t.omega, t.section)?;
    let mut start = initial_state_for(cfg, &sys, t.omega, t.initial.as_ref())?;
    map.to_section(&mut start)?;
    let estimate = crate::poincare::largest_lyapunov(&mut map, &start, t.transient, t.iterates)?;
    Ok(LyapunovReport {
        omega: t.omega,
        section: t.section,
        estimate,
    })
}

/// `continue`: a branch of periodic orbits in a parameter.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContinueTask {
    /// `omega` or a numeric model key (`contact.gap1`, `sdof.beta`, ...).
    pub param: String,
    /// Start value of the parameter.
    pub from: f64,
    /// End value.
    pub to: f64,
    /// Parameter step (sequential) or initial arclength step (default |to - from| / 100).
    #[serde(default)]
    pub step: Option<f64>,
    /// Forcing frequency when the parameter is not omega.
    #[serde(default)]
    pub omega: Option<f64>,
    /// Section (default impact).
    #[serde(default)]
    pub section: SectionKind,
    /// Map iterates of the fixed point (default 1).
    #[serde(default = "default_k")]
    pub period: usize,
    /// Pseudo-arclength continuation (passes folds) instead of sequential.
    #[serde(default)]
    pub arclength: bool,
    /// Map iterates of the transient that gives the first guess (default 300).
    #[serde(default = "default_transient")]
    pub transient: usize,
    /// Start state of the transient (default: from rest).
    #[serde(default)]
    pub initial: Option<InitialState>,
    /// Locate bifurcations to 1e-9 (default true).
    #[serde(default = "default_true")]
    pub locate: bool,
    /// Write the branch figure here.
    #[serde(default)]
    pub svg: Option<String>,
    /// Write the branch points (param, stable, impacts, v...) here.
    #[serde(default)]
    pub csv: Option<String>,
    /// Add the work-rates `<w>_1`, `<w>_2` (eq. 9) of every point (Fig. 12).
    #[serde(default)]
    pub work_rate: bool,
    /// Start on the asymmetric branch: branch switching at the symmetric orbit the transient
    /// finds at `from` (default false).
    #[serde(default)]
    pub asymmetric: bool,
}

impl ContinueTask {
    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<(), SceneError> {
        let bad = |key: &str, v: String, allowed: &str| SceneError::invalid(key, v, allowed);
        if !self.from.is_finite() {
            return Err(bad("from", self.from.to_string(), "a finite number"));
        }
        if !self.to.is_finite() || self.to == self.from {
            return Err(bad("to", self.to.to_string(), "a finite number != from"));
        }
        if let Some(h) = self.step {
            if !(h.is_finite() && h > 0.0) {
                return Err(bad("step", h.to_string(), "a finite number > 0"));
            }
            if (self.to - self.from).abs() / h > 1e6 {
                return Err(bad("step", h.to_string(), "at least |to - from| / 1e6"));
            }
        }
        if self.param == "omega" {
            for (k, v) in [("from", self.from), ("to", self.to)] {
                check_omega(k, v)?;
            }
        } else {
            match self.omega {
                Some(w) => check_omega("omega", w)?,
                None => {
                    return Err(bad(
                        "omega",
                        "missing".into(),
                        &format!(
                            "a forcing frequency > 0 (needed when param = {})",
                            self.param
                        ),
                    ))
                }
            }
            if !super::valid_keys().iter().any(|k| k == &self.param) {
                return Err(SceneError::UnknownKey {
                    key: self.param.clone(),
                    valid: super::valid_keys(),
                });
            }
        }
        check_k(self.period)
    }
}

/// Report of the `continue` task.
#[derive(Debug, Clone, Serialize)]
pub struct ContinueReport {
    /// The branch with its points and bifurcations.
    #[serde(flatten)]
    pub branch: Branch,
    /// The section.
    pub section: SectionKind,
    /// Work-rates `[<w>_1, <w>_2]` of each point, when asked (`--work-rate`).
    pub work_rates: Option<Vec<[f64; 2]>>,
    /// SVG text of the figure (written by the caller, not serialized).
    #[serde(skip)]
    pub svg: Option<String>,
    /// CSV text of the points (written by the caller, not serialized).
    #[serde(skip)]
    pub csv: Option<String>,
}

/// Run the `continue` task.
///
/// # Errors
/// Bad input, no orbit at the start, or a failed figure.
pub fn run_continue(cfg: &ModelConfig, t: &ContinueTask) -> Result<ContinueReport, crate::Error> {
    t.validate()?;
    let param = Param::parse(&t.param)?;
    let omega = t.omega.unwrap_or(t.from);
    let (c0, w0) = crate::continuation::with_param(cfg, omega, &param, t.from)?;
    let sys = c0.build()?;
    let mut map = PoincareMap::new(&sys, w0, t.section)?;
    let start = initial_state_for(&c0, &sys, w0, t.initial.as_ref())?;
    let mut guess = transient_guess(&mut map, &start, t.transient)?;
    if t.asymmetric {
        let newton = NewtonSettings::default();
        let (o, _) = solve(&mut map, &guess, t.period, &newton)?;
        if o.symmetric {
            guess = crate::orbit::switch_to_asymmetric(
                &mut map,
                &o,
                &[1e-3, 1e-2, 3e-2, 0.1, 0.3],
                &newton,
            )?
            .start;
        }
    }
    let mut s = ContinuationSettings::new(
        param,
        t.from,
        t.to,
        t.step.unwrap_or((t.to - t.from).abs() / 100.0),
        t.section,
    );
    s.k = t.period;
    s.arclength = t.arclength;
    s.locate = t.locate;
    let branch = continue_branch(cfg, omega, &guess, &s).map_err(|e| SceneError::invalid("from", t.from.to_string(), format!("a parameter value with a periodic orbit ({e})")))?;
    let svg = match &t.svg {
        Some(_) => Some(
            crate::plot::render_svg(&branch_figure(&branch, t.section)).map_err(|e| {
                SceneError::Io {
                    path: "svg".into(),
                    message: e,
                }
            })?,
        ),
        None => None,
    };
    let work_rates = if t.work_rate {
        let mut out = Vec::with_capacity(branch.points.len());
        for p in &branch.points {
            let (c, w) =
                crate::continuation::with_param(cfg, omega, &Param::parse(&t.param)?, p.param)?;
            let sys = c.build()?;
            let mut map = PoincareMap::new(&sys, w, t.section)?;
            let start = p.start.clone().ok_or_else(|| SceneError::invalid("work_rate", p.param.to_string(), "a branch point with its orbit"))?;
            let mut st = start.clone();
            let until = if st.time.phase == 0.0 {
                crate::integrate::Time::period_start(st.time.period + p.kn.1)
            } else {
                st.time.add(p.kn.1 as f64 * map.period(), map.period())
            };
            let wk = crate::wear::work_until(map.integrator(), &mut st, until)?;
            let (a, b) = wk.rates();
            out.push([a, b]);
        }
        Some(out)
    } else {
        None
    };
    let csv = t.csv.as_ref().map(|_| branch_csv(&branch));
    Ok(ContinueReport {
        branch,
        section: t.section,
        work_rates,
        svg,
        csv,
    })
}

/// CSV of a branch: `param,stable,symmetric,impacts,spectral_radius,v1,v2,...`.
pub fn branch_csv(b: &Branch) -> String {
    use std::fmt::Write;
    let mut s = format!(
        "{},stable,symmetric,impacts,spectral_radius,section_velocities\n",
        b.param_name
    );
    for p in &b.points {
        let vs: Vec<String> = p
            .section_velocities
            .iter()
            .map(|v| format!("{v:.10e}"))
            .collect();
        let _ = writeln!(
            s,
            "{:.12},{},{},{},{:.8},{}",
            p.param,
            p.stable,
            p.symmetric,
            p.impacts,
            crate::continuation::spectral_radius(&p.multipliers),
            vs.join(";")
        );
    }
    s
}

/// The branch figure: section velocities against the parameter, stable solid, unstable dashed,
/// bifurcations marked (Figs. 7, 12, 17).
pub fn branch_figure(b: &Branch, section: SectionKind) -> Figure {
    let mut series = Vec::new();
    // Split into runs of equal stability and impact count; one line per velocity index.
    let mut i = 0;
    while i < b.points.len() {
        let (st, imp) = (b.points[i].stable, b.points[i].impacts);
        let mut j = i;
        while j + 1 < b.points.len()
            && b.points[j + 1].stable == st
            && b.points[j + 1].impacts == imp
        {
            j += 1;
        }
        let hi = (j + 1).min(b.points.len() - 1);
        // Velocities sorted in decreasing order, so that line v joins the v-th largest impact.
        let sorted = |p: &crate::continuation::BranchPoint| {
            let mut s = p.section_velocities.clone();
            s.sort_by(|a, b| b.total_cmp(a));
            s
        };
        for v in 0..imp {
            let pts: Vec<(f64, f64)> = b.points[i..=hi]
                .iter()
                .filter_map(|p| sorted(p).get(v).map(|&y| (p.param, y)))
                .collect();
            series.push(Series {
                points: pts,
                style: if st { Style::Solid } else { Style::Dashed },
                color: 0,
                label: String::new(),
            });
        }
        i = j + 1;
    }
    let marks: Vec<(f64, f64)> = b
        .bifurcations
        .iter()
        .filter_map(|bf| {
            let near = b.points.iter().min_by(|x, y| {
                (x.param - bf.param)
                    .abs()
                    .total_cmp(&(y.param - bf.param).abs())
            })?;
            near.section_velocities
                .iter()
                .copied()
                .reduce(f64::max)
                .map(|v| (bf.param, v))
        })
        .collect();
    series.push(Series {
        points: marks,
        style: Style::Markers,
        color: 1,
        label: "bifurcation".into(),
    });
    let sec = match section {
        SectionKind::Impact => "impact section",
        SectionKind::Stroboscopic => "orbits solved on the time section",
    };
    Figure::new(
        format!(
            "Periodic orbits vs {} ({sec}; solid stable, dashed unstable)",
            b.param_name
        ),
        b.param_name.clone(),
        "v (impact velocity at x = +x1)",
        series,
    )
}
