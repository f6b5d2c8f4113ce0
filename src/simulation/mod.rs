//! Runs of the integrators for the tasks: from a start state over forcing periods, every contact
//! switch shown to the caller, the state sampled at equally spaced times, the periods done
//! reported for a progress line ([`run`], [`Schedule`]); the integrator a task asks for
//! ([`IntegratorKind`], [`Runner`]); start states ([`start`]). The tasks above drive time only
//! through this module: they receive the switches and the samples and turn them into reports,
//! figures and files.
//!
//! [`run`] steps the integrator exactly as [`crate::integrate::run_until`] does (the same calls
//! to [`Integrator::step`], the same stops at the sample times), so a task's numbers do not
//! depend on whether it samples or reports progress.

pub mod start;

/// The exact integrator's memory bounds (its per-state tables, the process-wide cache), for
/// the tasks' stated bounds (`scene::memory`).
pub use crate::integrate::exact::{
    eigen_cache_for, EIGEN_CACHE_BYTES, PRODUCTS_BYTES, STATE_TABLES_BYTES,
};
use crate::integrate::{exact::ExactIntegrator, newmark::NewmarkIntegrator, Integrator, Step};
pub use crate::integrate::{Event, EventKind, IntegrateError, State, Time};
use crate::model::System;
use serde::{Deserialize, Serialize};
pub use start::{start_state, InitialState, MAX_INITIAL_PERIOD};

/// Which integrator a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum IntegratorKind {
    /// Closed-form pieces with exact contact-switch location (default).
    #[default]
    Exact,
    /// Newmark average acceleration with the step cut at contact switches.
    Newmark,
}

/// The integrator of a run, of the kind a task asks for.
pub struct Runner {
    integ: Box<dyn Integrator>,
}

impl Runner {
    /// The integrator of `kind` for `sys` at forcing frequency `omega`; `dt` is Newmark's time
    /// step (default `T / 256`), unused by the exact integrator.
    ///
    /// # Errors
    /// As [`ExactIntegrator::new`] / [`NewmarkIntegrator::new`] (omega out of range, a model
    /// that cannot be factorized).
    pub fn new(
        sys: &System,
        omega: f64,
        kind: IntegratorKind,
        dt: Option<f64>,
    ) -> Result<Runner, IntegrateError> {
        let integ: Box<dyn Integrator> = match kind {
            IntegratorKind::Exact => Box::new(ExactIntegrator::new(sys, omega)?),
            IntegratorKind::Newmark => {
                let tp = std::f64::consts::TAU / omega;
                Box::new(NewmarkIntegrator::new(
                    sys,
                    omega,
                    dt.unwrap_or(tp / 256.0),
                )?)
            }
        };
        Ok(Runner { integ })
    }

    /// The exact integrator of `sys` at `omega`.
    ///
    /// # Errors
    /// As [`ExactIntegrator::new`].
    pub fn exact(sys: &System, omega: f64) -> Result<Runner, IntegrateError> {
        Runner::new(sys, omega, IntegratorKind::Exact, None)
    }

    /// Whether the run's `on_event` reads the state at a switch ([`Integrator::set_switch_states`];
    /// default: it does). With `false` the state shown to `on_event` may be unformed (all `NaN`);
    /// the samples and the final state are always formed.
    pub fn switch_states(&mut self, wanted: bool) {
        self.integ.set_switch_states(wanted);
    }

    /// The forcing period `T = 2 pi / omega`.
    pub fn period(&self) -> f64 {
        std::f64::consts::TAU / self.integ.omega()
    }

    /// [`run`] with this integrator.
    ///
    /// # Errors
    /// As [`run`].
    pub fn run<E: From<IntegrateError>>(
        &mut self,
        state: &mut State,
        end: u64,
        schedule: Schedule,
        on_event: impl FnMut(&Event, &State),
        on_sample: impl FnMut(&State) -> Result<(), E>,
        on_period: impl FnMut(u64),
    ) -> Result<(), E> {
        run(
            self.integ.as_mut(),
            state,
            end,
            schedule,
            on_event,
            on_sample,
            on_period,
        )
    }

    /// [`run`] without a sample error: the samples shown to `on_sample`.
    ///
    /// # Errors
    /// The integrator's failure.
    pub fn sample(
        &mut self,
        state: &mut State,
        end: u64,
        schedule: Schedule,
        on_event: impl FnMut(&Event, &State),
        mut on_sample: impl FnMut(&State),
    ) -> Result<(), IntegrateError> {
        self.run(
            state,
            end,
            schedule,
            on_event,
            |s: &State| {
                on_sample(s);
                Ok::<(), IntegrateError>(())
            },
            |_| {},
        )
    }
}

/// When a [`run`] stops for a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Schedule {
    /// No samples: straight to the end.
    None,
    /// `m` samples per forcing period at the times `k T + j T / m` (`j = 1..=m`, the period
    /// starts included), after the start ([`crate::integrate::sample_times`]).
    PerPeriod(u64),
    /// `m` samples per forcing period at `k T + j T / m` with `j = 0..m` (the period start first)
    /// from the start's period on, each taken once the run has reached it (a spectrum's
    /// uniform record).
    Uniform(u64),
}

/// Integrate `integ` from `state` to the start of forcing period `end`.
///
/// Every switch is shown to `on_event` with the state just after it (each face of a
/// simultaneous switch in turn); at each sample time of `schedule` the state is shown to
/// `on_sample`; `on_period(k)` is called when the run enters forcing period `k` (for a progress
/// line). A sample or a callback error ends the run with that error.
///
/// # Errors
/// The integrator's failure ([`IntegrateError`], converted into `E`) or `on_sample`'s.
pub fn run<I: Integrator + ?Sized, E: From<IntegrateError>>(
    integ: &mut I,
    state: &mut State,
    end: u64,
    schedule: Schedule,
    mut on_event: impl FnMut(&Event, &State),
    mut on_sample: impl FnMut(&State) -> Result<(), E>,
    mut on_period: impl FnMut(u64),
) -> Result<(), E> {
    let tp = std::f64::consts::TAU / integ.omega();
    let mut shown = state.time.period;
    let mut advance = |state: &mut State, until: Time| -> Result<(), E> {
        loop {
            match integ.step(state, until)? {
                Step::Reached => return Ok(()),
                Step::Contact(e) => crate::integrate::each_event(&*integ, &e, state, &mut on_event),
                Step::Internal => {}
            }
            if state.time.period != shown {
                crate::cancel::point();
                shown = state.time.period;
                on_period(shown);
            }
        }
    };
    let first = state.time.period;
    let periods = end.saturating_sub(first);
    match schedule {
        Schedule::None => advance(state, Time::period_start(end)),
        Schedule::PerPeriod(m) => {
            for target in crate::integrate::sample_times(first, periods, m, tp) {
                if target <= state.time {
                    continue;
                }
                advance(state, target)?;
                on_sample(state)?;
            }
            Ok(())
        }
        Schedule::Uniform(m) => {
            let m = m.max(1);
            for k in first..end {
                for j in 0..m {
                    let target = Time {
                        period: k,
                        phase: tp * j as f64 / m as f64,
                    };
                    if target > state.time {
                        advance(state, target)?;
                    }
                    on_sample(state)?;
                }
            }
            Ok(())
        }
    }
}

/// [`run`] of the exact integrator of `sys` at `omega` without samples or progress: the
/// transient of a task (`periods` forcing periods from `state`).
///
/// # Errors
/// As [`run`].
pub fn settle(
    sys: &System,
    omega: f64,
    state: &mut State,
    periods: u64,
) -> Result<(), IntegrateError> {
    let end = state.time.period + periods;
    Runner::exact(sys, omega)?.sample(state, end, Schedule::None, |_, _| {}, |_| {})
}
