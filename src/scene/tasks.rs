//! Tasks a scene or the command line can run, and their reports (serialized as the `--json`
//! documents of the CLI).

use super::SceneError;
use crate::integrate::{
    exact::ExactIntegrator, newmark::NewmarkIntegrator, run_until, Event, Integrator, State, Time,
};
use crate::model::{modes, ModelConfig, ModelKind};
use serde::{Deserialize, Serialize};

/// Which integrator a simulation uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorKind {
    /// Closed-form pieces with exact contact-switch location (default).
    #[default]
    Exact,
    /// Newmark average acceleration with the step cut at contact switches.
    Newmark,
}

/// A task of a scene, tagged by `kind`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Task {
    /// Eigenfrequencies of the beam without contact.
    Modes(ModesTask),
    /// A time integration from rest or from a given state.
    Simulate(SimulateTask),
    /// A periodic orbit by Newton, with its multipliers.
    Orbit(super::orbits::OrbitTask),
    /// A branch of periodic orbits in a parameter, with its bifurcations.
    Continue(super::orbits::ContinueTask),
    /// The largest Lyapunov exponent of a Poincaré map (chaos as a number).
    Lyapunov(super::orbits::LyapunovTask),
    /// Wear-driven gap evolution and lifetime along a stable orbit.
    Wear(super::wear::WearTask),
    /// The calibration study of the unprinted beam configuration.
    Calibrate(super::calibrate::CalibrateTask),
    /// A brute-force bifurcation diagram (Fig. 2).
    Diagram(super::figures::DiagramTask),
    /// Contact-node phase portraits, time histories and stroboscopic clouds (Figs. 3-5, 10, 11, 16).
    Trajectory(super::figures::TrajectoryTask),
    /// The displacement PSD of the contact node (Fig. 6).
    Psd(super::figures::PsdTask),
    /// Half-manifolds of a saddle and their homoclinic intersections (Figs. 19-20).
    Manifold(super::manifolds::ManifoldTask),
    /// Basins of attraction by brute force, with the stable manifold overlaid.
    Basin(super::manifolds::BasinTask),
}

impl Task {
    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field and its allowed range.
    pub fn validate(&self) -> Result<(), SceneError> {
        match self {
            Task::Modes(_) => Ok(()),
            Task::Simulate(s) => s.validate(),
            Task::Orbit(o) => o.validate(),
            Task::Lyapunov(l) => l.validate(),
            Task::Continue(c) => c.validate(),
            Task::Wear(w) => w.validate(),
            Task::Calibrate(_) => Ok(()),
            Task::Diagram(d) => d.validate(),
            Task::Trajectory(t) => t.validate(),
            Task::Psd(p) => p.validate(),
            Task::Manifold(m) => m.validate(),
            Task::Basin(b) => b.validate(),
        }
    }
}

/// `modes`: the FE eigenfrequencies (and, for comparison, the continuous beam's).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModesTask {}

/// Report of the `modes` task (`vibroimpact modes --json`).
#[derive(Debug, Clone, Serialize)]
pub struct ModesReport {
    /// Number of elements.
    pub elements: usize,
    /// The fundamental FE eigenfrequency of the beam without contact, rad/s.
    pub fundamental_rad_s: f64,
    /// The time scale omega0 of eq. 1 in rad/s, as `beam.omega0` defines it (default
    /// `sqrt(k1 / m)` = 47.0665 rad/s; see [`crate::model::Omega0`]).
    pub omega0_rad_s: f64,
    /// The definition behind `omega0_rad_s`.
    pub omega0_definition: crate::model::Omega0,
    /// All FE eigenfrequencies in rad/s, ascending.
    pub frequencies_rad_s: Vec<f64>,
    /// `frequencies_rad_s / fundamental_rad_s`.
    pub ratios: Vec<f64>,
    /// `frequencies_rad_s / omega0_rad_s`: the eigenfrequencies in the dimensionless time of
    /// eq. 1 (compare with the forcing frequency omega).
    pub dimensionless: Vec<f64>,
    /// The first four eigenfrequencies of the continuous beam with the same supports, rad/s.
    pub continuous_rad_s: Vec<f64>,
}

/// Compute the [`ModesReport`] of a beam configuration.
///
/// # Errors
/// [`SceneError::InvalidValue`] if the beam is invalid or its matrices cannot be factorized.
pub fn run_modes(cfg: &ModelConfig) -> Result<ModesReport, SceneError> {
    let mut beam_cfg = *cfg;
    beam_cfg.model = ModelKind::Beam;
    beam_cfg.validate()?;
    let f = modes::beam_eigenfrequencies(&cfg.beam)?;
    let w1 = f[0];
    let w0 = beam_cfg.build()?.omega0;
    Ok(ModesReport {
        elements: cfg.beam.elements,
        fundamental_rad_s: w1,
        omega0_rad_s: w0,
        omega0_definition: cfg.beam.omega0,
        ratios: f.iter().map(|w| w / w1).collect(),
        dimensionless: f.iter().map(|w| w / w0).collect(),
        frequencies_rad_s: f,
        continuous_rad_s: modes::continuous_eigenfrequencies(&cfg.beam, 4),
    })
}

/// The dimensionless system of a model (`vibroimpact export --json`): the matrices of eq. (1)
/// in the scaling of [`crate::model`] (`M / m`, `C / (m omega0)`, `K / (m omega0^2)`,
/// `f = F / (m omega0^2 X0)`), for cross-checks with other integrators
/// (`validation/crosscheck/`). Matrices are row-major lists of rows.
#[derive(Debug, Clone, Serialize)]
pub struct ExportReport {
    /// Number of degrees of freedom `n`.
    pub ndof: usize,
    /// Mass matrix (n x n).
    pub mass: Vec<Vec<f64>>,
    /// Damping matrix without contact (n x n); an engaged spring adds `contact_damping` on the
    /// contact dof's diagonal.
    pub damping: Vec<Vec<f64>>,
    /// Stiffness matrix without contact (n x n).
    pub stiffness: Vec<Vec<f64>>,
    /// Harmonic load amplitude `f` in `f cos(omega tau)` (n).
    pub force: Vec<f64>,
    /// Index of the contact dof in `x` (0-based).
    pub contact_dof: usize,
    /// Contact spring stiffness, dimensionless.
    pub contact_stiffness: f64,
    /// Contact dashpot of an engaged spring, dimensionless (`c_k k_c / (m omega0)` with
    /// `contact.damping` on, 0 by default).
    pub contact_damping: f64,
    /// Gap of site 1 (`x_c > gap1` engages site 1), units of X0.
    pub gap1: f64,
    /// Gap of site 2 (`x_c < -gap2` engages site 2), units of X0.
    pub gap2: f64,
    /// The reference frequency omega0 in rad/s (`tau = omega0 t`; 1 for the s.d.o.f. model).
    pub omega0: f64,
    /// The gap X0 in m (1 for the s.d.o.f. model).
    pub x0: f64,
}

/// Build the model and export its dimensionless [`ExportReport`].
///
/// # Errors
/// [`SceneError`] from an invalid configuration.
pub fn run_export(cfg: &ModelConfig) -> Result<ExportReport, SceneError> {
    let sys = cfg.build()?;
    let rows = |m: &nalgebra::DMatrix<f64>| {
        (0..m.nrows())
            .map(|i| m.row(i).iter().copied().collect())
            .collect()
    };
    Ok(ExportReport {
        ndof: sys.ndof(),
        mass: rows(&sys.mass),
        damping: rows(&sys.damping),
        stiffness: rows(&sys.stiffness),
        force: sys.force.iter().copied().collect(),
        contact_dof: sys.contact.dof,
        contact_stiffness: sys.contact.stiffness,
        contact_damping: sys.contact.damping,
        gap1: sys.contact.gap1,
        gap2: sys.contact.gap2,
        omega0: sys.omega0,
        x0: sys.x0,
    })
}

/// A state to start from: time as `(period, phase)` or as `tau`, and `x`, `v` of every dof.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialState {
    /// Forcing-period index (with `phase`); takes precedence over `tau`.
    #[serde(default)]
    pub period: Option<u64>,
    /// Phase within the period, `[0, T)`.
    #[serde(default)]
    pub phase: Option<f64>,
    /// Dimensionless time (used when `period`/`phase` are absent; default 0).
    #[serde(default)]
    pub tau: Option<f64>,
    /// Displacements, one per dof (x = X / X0).
    pub x: Vec<f64>,
    /// Velocities, one per dof (v = dx / dtau).
    pub v: Vec<f64>,
}

/// `simulate`: integrate `periods` forcing periods.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulateTask {
    /// Forcing frequency omega = Omega / omega0, > 0.
    pub omega: f64,
    /// Number of forcing periods to integrate, >= 1.
    pub periods: u64,
    /// Integrator (default `exact`).
    #[serde(default)]
    pub integrator: IntegratorKind,
    /// Newmark step dtau (default `T / 256`); ignored by the exact integrator.
    #[serde(default)]
    pub dt: Option<f64>,
    /// Periods whose events are not reported (default 0): a transient to discard.
    #[serde(default)]
    pub transient: u64,
    /// Start state (default: from rest at tau = 0).
    #[serde(default)]
    pub initial: Option<InitialState>,
    /// Samples per forcing period of the optional trajectory CSV (default 64).
    #[serde(default = "default_samples")]
    pub samples_per_period: u32,
    /// Write the contact-node trajectory `tau,x,v` to this CSV file (not stored otherwise).
    #[serde(default)]
    pub csv: Option<String>,
}

fn default_samples() -> u32 {
    64
}

impl SimulateTask {
    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field and its allowed range.
    pub fn validate(&self) -> Result<(), SceneError> {
        let bad =
            |key: &str, value: String, allowed: &str| SceneError::invalid(key, value, allowed);
        if !(self.omega.is_finite() && self.omega > 0.0) {
            return Err(bad("omega", self.omega.to_string(), "a finite number > 0"));
        }
        if self.periods == 0 {
            return Err(bad("periods", "0".into(), "an integer >= 1"));
        }
        if self.periods > 1_000_000_000 {
            return Err(bad(
                "periods",
                self.periods.to_string(),
                "an integer <= 1e9",
            ));
        }
        if let Some(dt) = self.dt {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(bad("dt", dt.to_string(), "a finite number > 0"));
            }
        }
        if self.transient >= self.periods {
            return Err(bad(
                "transient",
                self.transient.to_string(),
                &format!("an integer < periods ({})", self.periods),
            ));
        }
        if self.samples_per_period == 0 || self.samples_per_period > 100_000 {
            return Err(bad(
                "samples_per_period",
                self.samples_per_period.to_string(),
                "an integer in 1..=100000",
            ));
        }
        Ok(())
    }
}

/// The final state of a simulation (also accepted back as an [`InitialState`]).
#[derive(Debug, Clone, Serialize)]
pub struct FinalState {
    /// Dimensionless time.
    pub tau: f64,
    /// Forcing-period index.
    pub period: u64,
    /// Phase within the period.
    pub phase: f64,
    /// Displacements (x = X / X0).
    pub x: Vec<f64>,
    /// Velocities (v = dx / dtau).
    pub v: Vec<f64>,
}

/// Report of the `simulate` task (`vibroimpact simulate --json`).
#[derive(Debug, Clone, Serialize)]
pub struct SimulateReport {
    /// Forcing frequency omega.
    pub omega: f64,
    /// Forcing period T = 2 pi / omega.
    pub period: f64,
    /// Integrator used.
    pub integrator: IntegratorKind,
    /// Contact switches after the transient.
    pub events: Vec<Event>,
    /// Impact velocities on the impact section Sigma (site 1, entering) after the transient.
    pub section_velocities: Vec<f64>,
    /// The state at the end.
    #[serde(rename = "final")]
    pub final_state: FinalState,
    /// The trajectory CSV text, when asked for (written by the caller, not serialized).
    #[serde(skip)]
    pub csv: Option<String>,
}

fn initial_state(
    cfg: &ModelConfig,
    sys: &crate::model::System,
    t: &SimulateTask,
) -> Result<State, SceneError> {
    initial_state_for(cfg, sys, t.omega, t.initial.as_ref())
}

/// The start state of a task: from rest, or the checked [`InitialState`] at forcing frequency
/// `omega`.
///
/// # Errors
/// [`SceneError::InvalidValue`] for a wrong length, a non-finite value or a time out of range.
pub fn initial_state_for(
    cfg: &ModelConfig,
    sys: &crate::model::System,
    omega: f64,
    initial: Option<&InitialState>,
) -> Result<State, SceneError> {
    let Some(init) = initial else {
        return Ok(State::at_rest(sys));
    };
    let n = sys.ndof();
    let model = serde_json::to_value(cfg.model)
        .ok()
        .and_then(|m| m.as_str().map(String::from))
        .unwrap_or_default();
    for (key, vals) in [("initial.x", &init.x), ("initial.v", &init.v)] {
        if vals.len() != n {
            return Err(SceneError::invalid(
                key,
                format!("of length {}", vals.len()),
                format!("length {n} (one value per degree of freedom of model = {model})"),
            ));
        }
        if let Some(bad) = vals.iter().find(|z| !z.is_finite()) {
            return Err(SceneError::invalid(key, bad.to_string(), "finite numbers"));
        }
    }
    let tp = std::f64::consts::TAU / omega;
    let time = match (init.period, init.phase, init.tau) {
        (Some(k), ph, _) => {
            let ph = ph.unwrap_or(0.0);
            if !(ph.is_finite() && (0.0..tp).contains(&ph)) {
                return Err(SceneError::invalid(
                    "initial.phase",
                    ph.to_string(),
                    format!("[0, T) with T = {tp}"),
                ));
            }
            Time {
                period: k,
                phase: ph,
            }
        }
        (None, _, tau) => {
            let tau = tau.unwrap_or(0.0);
            if !(tau.is_finite() && tau >= 0.0) {
                return Err(SceneError::invalid(
                    "initial.tau",
                    tau.to_string(),
                    "a finite number >= 0",
                ));
            }
            Time::ZERO.add(tau, tp)
        }
    };
    Ok(State::new(sys, time, &init.x, &init.v))
}

/// Run a simulation.
///
/// # Errors
/// [`SceneError::InvalidValue`] for bad input; integration failures are reported as
/// [`crate::Error::Integrate`].
pub fn run_simulate(cfg: &ModelConfig, t: &SimulateTask) -> Result<SimulateReport, crate::Error> {
    t.validate()?;
    let sys = cfg.build()?;
    let mut state = initial_state(cfg, &sys, t)?;
    let tp = std::f64::consts::TAU / t.omega;
    let mut integ: Box<dyn Integrator> = match t.integrator {
        IntegratorKind::Exact => Box::new(ExactIntegrator::new(&sys, t.omega)?),
        IntegratorKind::Newmark => Box::new(NewmarkIntegrator::new(
            &sys,
            t.omega,
            t.dt.unwrap_or(tp / 256.0),
        )?),
    };
    let start = state.time.period;
    let keep_from = Time::period_start(start + t.transient);
    let end = Time::period_start(start + t.periods);
    let mut events = Vec::new();
    let mut section = Vec::new();
    let mut record = |e: &Event, _s: &State| {
        if e.time >= keep_from {
            if e.is_impact_section() {
                section.push(e.v);
            }
            events.push(*e);
        }
    };
    let csv = if t.csv.is_some() {
        let mut text = String::from("tau,x,v\n");
        let c = sys.contact.dof;
        let n = sys.ndof();
        let m = t.samples_per_period as u64;
        let push = |text: &mut String, s: &State| {
            use std::fmt::Write;
            let _ = writeln!(
                text,
                "{:.12},{:.12e},{:.12e}",
                s.time.tau(tp),
                s.y[c],
                s.y[n + c]
            );
        };
        push(&mut text, &state);
        for target in crate::integrate::sample_times(start, t.periods, m, tp) {
            if target <= state.time {
                continue;
            }
            run_until(integ.as_mut(), &mut state, target, &mut record)?;
            push(&mut text, &state);
        }
        Some(text)
    } else {
        run_until(integ.as_mut(), &mut state, end, &mut record)?;
        None
    };
    let n = sys.ndof();
    Ok(SimulateReport {
        omega: t.omega,
        period: tp,
        integrator: t.integrator,
        events,
        section_velocities: section,
        final_state: FinalState {
            tau: state.time.tau(tp),
            period: state.time.period,
            phase: state.time.phase,
            x: state.y.rows(0, n).iter().copied().collect(),
            v: state.y.rows(n, n).iter().copied().collect(),
        },
        csv,
    })
}
