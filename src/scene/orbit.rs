//! `orbit`: a periodic orbit (fixed point of `P^k`) by Newton from a transient or a given
//! state, with its Floquet multipliers and optionally its mirror orbit (`vibroimpact orbit`).

use super::checks::{check_k, check_positive as check_omega};
use super::initial::{initial_state_for, InitialState, StateReport};
use super::report::{line, report, Outputs, Run};
use super::SceneError;
use crate::model::ModelConfig;
use crate::orbit::{mirror_start, solve, transient_guess, NewtonSettings, Orbit, ShootInfo};
use crate::poincare::{PoincareMap, SectionKind};
use serde::{Deserialize, Serialize};

fn default_k() -> usize {
    1
}
fn default_transient() -> usize {
    300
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
    /// Impact section on this face, `K+` / `K-` (site K from 0, as `contacts.K`; issue 14);
    /// default none: site 0's positive face (the paper's Sigma). Given, the orbit is solved by
    /// the multi-site solver (`scene::supported_orbit`), on the paper's model too.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub face: Option<String>,
}

impl OrbitTask {
    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<(), SceneError> {
        check_omega("omega", self.omega)?;
        super::checks::check_transient(self.transient)?;
        check_k(self.period)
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

fn text(r: &OrbitReport) -> String {
    let mut out = String::new();
    line!(
        out,
        "omega = {}, section = {:?}: period-{} orbit (k = {}), {} impact(s) on Sigma per period",
        r.omega,
        r.section,
        r.period,
        r.k,
        r.impacts_per_period
    );
    line!(
        out,
        "Newton: {} iterations, residual {:.2e}",
        r.iterations,
        r.residual
    );
    line!(
        out,
        "impact velocities on Sigma: {:?}",
        r.section_velocities
    );
    line!(
        out,
        "symmetric: {}, stable: {} (largest |multiplier| = {:.6})",
        r.symmetric,
        r.stable,
        r.spectral_radius
    );
    for m in r.multipliers.iter().take(6) {
        line!(
            out,
            "  multiplier {:+.6} {:+.6}i  |{:.6}|",
            m[0],
            m[1],
            m[0].hypot(m[1])
        );
    }
    if let Some(mv) = &r.mirror_section_velocities {
        line!(out, "mirror orbit: impact velocities on Sigma {:?}", mv);
    }
    out
}
report!(OrbitReport, text, pretty);

/// Run the `orbit` task (it writes no file).
///
/// # Errors
/// As [`run_orbit`].
pub fn prepare(cfg: &ModelConfig, t: &OrbitTask) -> Result<Run, crate::Error> {
    Ok(Run::new(run_orbit(cfg, t)?, Outputs::default()))
}
