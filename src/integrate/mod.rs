//! Time integration of the piecewise-linear system (eq. 1) with exact location of every contact
//! switch.
//!
//! Two integrators share one interface, [`Integrator::step`], which advances a [`State`] until
//! the next contact switch (applied inside the integrator, reported as [`Step::Contact`] with
//! the face that switched, diffsol's `RootFound(t, idx)` shape; simultaneous switches of other
//! faces at the same instant in [`Integrator::events`]), until an internal step ends
//! ([`Step::Internal`]: a Newmark step, a sample time of a signal load), or until the requested
//! time ([`Step::Reached`]). The contact state is the set of engaged faces of every site
//! ([`FaceSet`]); the paper's rod is one site with two faces.
//! - [`exact::ExactIntegrator`]: closed-form pieces through the eigendecomposition of each contact
//!   state's first-order matrix; error from round-off and the root tolerance only.
//! - [`newmark::NewmarkIntegrator`]: the paper's average-acceleration Newmark scheme with the step
//!   cut to land on each contact switch.
//!
//! [`root::RootFinder`] is the contact-switch search shared by the exact integrator, the backward
//! s.d.o.f. flow ([`crate::manifold::inverse`]) and the wear series ([`crate::wear`]): it steps by
//! caller-proven root-free lengths, so no crossing is missed.
//!
//! Time is kept as a forcing-period index plus a phase in `[0, T)`, `T = 2 pi / omega`, so that the
//! forcing phase stays exact over arbitrarily long runs.

pub mod exact;
mod lanes;
pub mod newmark;
mod panel;
pub mod root;
pub(crate) mod series;
pub mod signal;
mod tables;
mod terms;
mod vinv;

use crate::model::{FaceId, FaceSet, ModelError, Side, System};
use nalgebra::DVector;
use serde::Serialize;

/// Errors of the integrators.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntegrateError {
    /// The model could not be prepared (singular matrix, resonance without damping).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A value handed to an integrator is out of range.
    #[error("invalid value {value} for `{key}`: allowed {allowed}")]
    InvalidParameter {
        /// The option or scene key.
        key: String,
        /// The value given.
        value: String,
        /// The allowed range.
        allowed: String,
    },
    /// The state became non-finite (NaN or infinite).
    #[error("state became non-finite at tau = {tau}")]
    NonFinite {
        /// Time at which the state was found non-finite.
        tau: f64,
    },
    /// The contact-switch search took more steps than its limit within one piece.
    #[error("contact-switch search exceeded {steps} steps in one piece starting at tau = {tau}")]
    StepLimit {
        /// Start time of the piece.
        tau: f64,
        /// The limit that was reached.
        steps: usize,
    },
}

/// A point in time: `tau = period * T + phase`, `T = 2 pi / omega`, `0 <= phase < T`.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Serialize)]
pub struct Time {
    /// Number of whole forcing periods elapsed.
    pub period: u64,
    /// Time within the current forcing period, in `[0, T)`.
    pub phase: f64,
}

impl Time {
    /// tau = 0.
    pub const ZERO: Time = Time {
        period: 0,
        phase: 0.0,
    };

    /// The start of forcing period `k` (a point of the stroboscopic section, eq. 14).
    pub fn period_start(k: u64) -> Time {
        Time {
            period: k,
            phase: 0.0,
        }
    }

    /// Dimensionless time tau for forcing period `t_period`.
    pub fn tau(&self, t_period: f64) -> f64 {
        self.period as f64 * t_period + self.phase
    }

    /// `self + ds`, with the phase wrapped into `[0, T)`.
    pub fn add(self, ds: f64, t_period: f64) -> Time {
        let mut period = self.period;
        let mut phase = self.phase + ds;
        if phase >= t_period {
            let k = (phase / t_period).floor();
            phase -= k * t_period;
            period += k as u64;
            if phase >= t_period {
                phase -= t_period;
                period += 1;
            }
        }
        Time {
            period,
            phase: phase.max(0.0),
        }
    }

    /// `later - self` in tau units.
    pub fn until(self, later: Time, t_period: f64) -> f64 {
        (later.period as f64 - self.period as f64) * t_period + (later.phase - self.phase)
    }
}

/// The sample times of a trajectory: `per_period` equally spaced times in each of the forcing
/// periods `first .. first + periods`, ending on each period start (exact phases, no
/// accumulation of `k T + j T / m` in floating point).
pub fn sample_times(
    first: u64,
    periods: u64,
    per_period: u64,
    t_period: f64,
) -> impl Iterator<Item = Time> {
    let m = per_period.max(1);
    (first..first + periods).flat_map(move |k| {
        (1..=m).map(move |j| {
            if j == m {
                Time::period_start(k + 1)
            } else {
                Time {
                    period: k,
                    phase: t_period * j as f64 / m as f64,
                }
            }
        })
    })
}

/// The integrated state: time, `y = (x, v)` (length `2 n`), and the contact state it lies in.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Current time.
    pub time: Time,
    /// Displacements then velocities, dimensionless (`x = X / X0`, `v = dx / dtau`).
    pub y: DVector<f64>,
    /// The engaged faces of `y`.
    pub faces: FaceSet,
}

impl State {
    /// All displacements and velocities zero at tau = 0 ("from rest"); the faces engaged at
    /// `x = 0` (the preloaded ones) are engaged. With a constant load (gravity, a static load:
    /// [`System::constant`]) the displacements are its static equilibrium instead, and the faces
    /// those engaged there.
    pub fn at_rest(sys: &System) -> State {
        let n = sys.ndof();
        if let Some(c) = &sys.constant {
            let mut y = DVector::zeros(2 * n);
            y.rows_mut(0, n).copy_from(&c.rest);
            return State {
                time: Time::ZERO,
                faces: sys.faces_of(c.rest.as_slice()),
                y,
            };
        }
        State {
            time: Time::ZERO,
            y: DVector::zeros(2 * n),
            faces: sys.faces_of(&vec![0.0; n]),
        }
    }

    /// A state from given `x` and `v` at `time`; the faces follow from `x`.
    pub fn new(sys: &System, time: Time, x: &[f64], v: &[f64]) -> State {
        let n = sys.ndof();
        let mut y = DVector::zeros(2 * n);
        for i in 0..n {
            y[i] = x[i];
            y[n + i] = v[i];
        }
        State {
            time,
            faces: sys.faces_of(&x[..n]),
            y,
        }
    }

    /// A state of `y` at `time`, its faces from its displacements.
    pub fn from_y(sys: &System, time: Time, y: DVector<f64>) -> State {
        let n = sys.ndof();
        State {
            time,
            faces: sys.faces_of(&y.as_slice()[..n]),
            y,
        }
    }

    /// Displacement of site `j`'s dof.
    pub fn site_x(&self, sys: &System, j: usize) -> f64 {
        self.y[sys.sites[j].dof]
    }

    /// Velocity of site `j`'s dof.
    pub fn site_v(&self, sys: &System, j: usize) -> f64 {
        self.y[sys.ndof() + sys.sites[j].dof]
    }
}

/// Whether a contact switch engages or releases a spring.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// The site reaches a face's gap from inside: the face engages (impact).
    Enter,
    /// The site returns inside the face's gap: the face releases.
    Leave,
}

/// A contact switch of one face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Time of the switch.
    pub time: Time,
    /// Dimensionless time tau of the switch.
    pub tau: f64,
    /// The face that switched.
    pub face: FaceId,
    /// Enter (engage) or leave (release).
    pub kind: EventKind,
    /// The site's displacement at the switch (the face's threshold `+g` or `-g`).
    pub x: f64,
    /// The site's velocity at the switch (the impact velocity for `Enter`).
    pub v: f64,
}

impl Event {
    /// True for an impact (engaging) on face `f`: a point of that face's impact section
    /// (eq. 2 for the paper's site 1, face `0+`).
    pub fn is_impact_on(&self, f: FaceId) -> bool {
        self.face == f && self.kind == EventKind::Enter
    }

    /// True for an impact on the paper's site 1 (`0+`), the section Sigma of eq. 2.
    pub fn is_impact_section(&self) -> bool {
        self.is_impact_on(FaceId::PAPER_SITE1)
    }

    /// The site (index into [`System::sites`]).
    pub fn site(&self) -> usize {
        self.face.site
    }

    /// The side of the face.
    pub fn side(&self) -> Side {
        self.face.side
    }

    /// The paper's site number of a one-site model's face: 1 (positive), 2 (negative).
    pub fn paper_site(&self) -> u8 {
        self.face.side.paper_site()
    }
}

/// What one call of [`Integrator::step`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// An internal time step ended (fixed-step integrators; the exact integrator at a sample
    /// time of a signal load, [`signal`]).
    Internal,
    /// A contact switch happened; the state is at the switch, in its new contact state. The
    /// event is the first face's; faces that switched at the same instant follow it in
    /// [`Integrator::events`].
    Contact(Event),
    /// The requested time was reached exactly.
    Reached,
}

/// A time integrator of the piecewise-linear system at one forcing frequency.
pub trait Integrator {
    /// The system integrated.
    fn system(&self) -> &System;
    /// Forcing frequency omega (dimensionless).
    fn omega(&self) -> f64;
    /// Forcing period `T = 2 pi / omega`.
    fn period(&self) -> f64 {
        std::f64::consts::TAU / self.omega()
    }
    /// Advance `state` towards `until` (later than or equal to `state.time`); stop at the first
    /// contact switch, internal step end, or at `until`.
    ///
    /// # Errors
    /// [`IntegrateError::NonFinite`], [`IntegrateError::StepLimit`], or
    /// [`IntegrateError::Model`] when a contact state entered for the first time cannot be
    /// prepared (an undamped resonance of that state).
    fn step(&mut self, state: &mut State, until: Time) -> Result<Step, IntegrateError>;
    /// The switches of the last [`Step::Contact`], in the order applied: the first crossing,
    /// then the faces at their threshold at the same instant (two supports hit at once).
    fn events(&self) -> &[Event];
    /// Whether the caller reads the state at a contact switch (default: it does). A task that
    /// reads only the events (their times, faces, `x` and `v`) and the states at the ends of
    /// its steps (`until`) may say `false`: an integrator may then leave `state.y` unformed at a
    /// [`Step::Contact`] (all `NaN`) and continue from its own record of it, which the exact
    /// integrator does on large many-site models ([`exact::ExactIntegrator::with_switch_states`]).
    fn set_switch_states(&mut self, _wanted: bool) {}
}

/// Advance `state` to `until`, calling `on_event` at every contact switch (each face of a
/// simultaneous switch in turn, with the state after all of them).
///
/// # Errors
/// As [`Integrator::step`].
pub fn run_until<I: Integrator + ?Sized>(
    integ: &mut I,
    state: &mut State,
    until: Time,
    mut on_event: impl FnMut(&Event, &State),
) -> Result<(), IntegrateError> {
    loop {
        match integ.step(state, until)? {
            Step::Reached => return Ok(()),
            Step::Contact(e) => each_event(integ, &e, state, &mut on_event),
            Step::Internal => {}
        }
    }
}

/// Show the switches of a [`Step::Contact`] `e` to `on_event`: `e` itself, or each face of a
/// simultaneous switch in turn ([`Integrator::events`]), each with the state after all of them.
pub fn each_event<I: Integrator + ?Sized>(
    integ: &I,
    e: &Event,
    state: &State,
    on_event: &mut impl FnMut(&Event, &State),
) {
    let evs = integ.events();
    if evs.len() <= 1 {
        on_event(e, state);
    } else {
        for e in evs {
            on_event(e, state);
        }
    }
}

/// Advance `state` until the next event accepted by `stop`, or until `until`, whichever is
/// first. Returns the event that stopped the run, or `None` if `until` was reached. Every
/// switch is shown to `stop` (each face of a simultaneous switch in turn).
///
/// # Errors
/// As [`Integrator::step`].
pub fn run_to_event<I: Integrator + ?Sized>(
    integ: &mut I,
    state: &mut State,
    until: Time,
    mut stop: impl FnMut(&Event) -> bool,
) -> Result<Option<Event>, IntegrateError> {
    loop {
        match integ.step(state, until)? {
            Step::Reached => return Ok(None),
            Step::Contact(e) => {
                let evs = integ.events();
                if evs.len() <= 1 {
                    if stop(&e) {
                        return Ok(Some(e));
                    }
                } else {
                    let mut hit = None;
                    for e in evs {
                        if stop(e) && hit.is_none() {
                            hit = Some(*e);
                        }
                    }
                    if hit.is_some() {
                        return Ok(hit);
                    }
                }
            }
            Step::Internal => {}
        }
    }
}

/// Accepted range of the dimensionless forcing frequency `omega = Omega / omega0`: four decades
/// either side of the fundamental. Outside it one forcing period spans over 1e4 fundamental
/// periods or under 1e-4 of one; the runs failed with unclear errors (`omega = 1e300`: "state
/// became non-finite at tau = 0", `1e-300`: "contact-switch search exceeded 1000000 steps").
pub const OMEGA_RANGE: (f64, f64) = (1e-4, 1e4);

pub(crate) fn check_omega(omega: f64) -> Result<(), IntegrateError> {
    if !(omega.is_finite() && omega > 0.0) {
        return Err(IntegrateError::InvalidParameter {
            key: "omega".into(),
            value: omega.to_string(),
            allowed: "a finite number > 0".into(),
        });
    }
    if !(OMEGA_RANGE.0..=OMEGA_RANGE.1).contains(&omega) {
        return Err(IntegrateError::InvalidParameter {
            key: "omega".into(),
            value: format!("{omega:e}"),
            allowed: format!(
                "a number in [{:e}, {:e}] (omega = Omega / omega0, four decades either side of the fundamental)",
                OMEGA_RANGE.0, OMEGA_RANGE.1
            ),
        });
    }
    Ok(())
}
