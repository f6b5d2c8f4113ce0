//! Time integration of the piecewise-linear system (eq. 1) with exact location of every contact
//! switch.
//!
//! Two integrators share one interface, [`Integrator::step`], which advances a [`State`] until
//! the next contact switch (applied inside the integrator, reported as [`Step::Contact`]), until
//! an internal step ends ([`Step::Internal`], Newmark only), or until the requested time
//! ([`Step::Reached`]):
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
pub mod multi;
pub mod multi_newmark;
pub mod newmark;
pub mod root;
pub mod signal;
mod tables;
mod terms;

use crate::model::{ContactState, ModelError, System};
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
    /// Contact state of `y`.
    pub contact: ContactState,
}

impl State {
    /// All displacements and velocities zero at tau = 0 ("from rest").
    pub fn at_rest(sys: &System) -> State {
        State {
            time: Time::ZERO,
            y: DVector::zeros(2 * sys.ndof()),
            contact: ContactState::Free,
        }
    }

    /// A state from given `x` and `v` at `time`; the contact state follows from `x_c`.
    pub fn new(sys: &System, time: Time, x: &[f64], v: &[f64]) -> State {
        let n = sys.ndof();
        let mut y = DVector::zeros(2 * n);
        for i in 0..n {
            y[i] = x[i];
            y[n + i] = v[i];
        }
        let c = &sys.contact;
        State {
            time,
            contact: ContactState::of_displacement(y[c.dof], c.gap1, c.gap2),
            y,
        }
    }

    /// Contact-node displacement `x_c`.
    pub fn xc(&self, sys: &System) -> f64 {
        self.y[sys.contact.dof]
    }

    /// Contact-node velocity `v_c`.
    pub fn vc(&self, sys: &System) -> f64 {
        self.y[sys.ndof() + sys.contact.dof]
    }
}

/// Whether a contact switch engages or releases a spring.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// The contact node reaches a gap from inside: the spring engages (impact).
    Enter,
    /// The contact node returns inside the gaps: the spring releases.
    Leave,
}

/// A contact switch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Event {
    /// Time of the switch.
    #[serde(skip)]
    pub time: Time,
    /// Dimensionless time tau of the switch.
    pub tau: f64,
    /// Contact site, 1 (at `+x1`) or 2 (at `-x2`).
    pub site: u8,
    /// Enter or leave.
    pub kind: EventKind,
    /// Contact-node displacement at the switch (`+x1` or `-x2` up to round-off).
    pub x: f64,
    /// Contact-node velocity at the switch (the impact velocity for `Enter`).
    pub v: f64,
}

impl Event {
    /// Builds the event of the switch from `from` to `to` at `time`, with contact-node `x`, `v`.
    pub fn switch(
        from: ContactState,
        to: ContactState,
        time: Time,
        t_period: f64,
        x: f64,
        v: f64,
    ) -> Event {
        let (site, kind) = match (from, to) {
            (ContactState::Free, s) => (s.site(), EventKind::Enter),
            (s, _) => (s.site(), EventKind::Leave),
        };
        Event {
            time,
            tau: time.tau(t_period),
            site,
            kind,
            x,
            v,
        }
    }

    /// True for an impact on site 1 with `v > 0`: a point of the impact section Sigma (eq. 2).
    pub fn is_impact_section(&self) -> bool {
        self.site == 1 && self.kind == EventKind::Enter
    }
}

/// What one call of [`Integrator::step`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// An internal time step ended (fixed-step integrators; the exact integrator at a sample
    /// time of a signal load, [`signal`]).
    Internal,
    /// A contact switch happened; the state is at the switch, in its new contact state.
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
    /// [`IntegrateError::NonFinite`] or [`IntegrateError::StepLimit`].
    fn step(&mut self, state: &mut State, until: Time) -> Result<Step, IntegrateError>;
}

/// Advance `state` to `until`, calling `on_event` at every contact switch.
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
            Step::Contact(e) => on_event(&e, state),
            Step::Internal => {}
        }
    }
}

/// Advance `state` until the next event accepted by `stop`, or until `until`, whichever is
/// first. Returns the event that stopped the run, or `None` if `until` was reached.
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
            Step::Contact(e) if stop(&e) => return Ok(Some(e)),
            _ => {}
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
