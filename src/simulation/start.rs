//! Start states: the `initial` of a task (a scene's or an `--initial` file's state, time as
//! `(period, phase)` or `tau`), checked against a model ([`start_state`]).

use super::{State, Time};
use crate::model::{InvalidValue, ModelKind, System};
use serde::{Deserialize, Serialize};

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

/// The largest forcing-period index an initial state may start at (`initial.period`, and
/// `initial.tau` <= this many periods): `tau = period T + phase` then keeps a resolution of
/// `1e9 * 2^-52`, about `2.2e-7` of a period, in f64, so a run from there integrates what it
/// claims (`"period": u64::MAX` or `"tau": 1e300` would integrate nothing and report the
/// start as the end).
pub const MAX_INITIAL_PERIOD: u64 = 1_000_000_000;

/// The start state of a task: from rest, or the checked [`InitialState`] at forcing frequency
/// `omega` (`model` names the model in a refusal of the vectors' length).
///
/// # Errors
/// [`InvalidValue`] naming `initial.x`, `initial.v`, `initial.period`, `initial.phase` or
/// `initial.tau`: a wrong length, a non-finite value or a time out of range.
pub fn start_state(
    model: ModelKind,
    sys: &System,
    omega: f64,
    initial: Option<&InitialState>,
) -> Result<State, InvalidValue> {
    let Some(init) = initial else {
        return Ok(State::at_rest(sys));
    };
    let n = sys.ndof();
    let model = serde_json::to_value(model)
        .ok()
        .and_then(|m| m.as_str().map(String::from))
        .unwrap_or_default();
    for (key, vals) in [("initial.x", &init.x), ("initial.v", &init.v)] {
        if vals.len() != n {
            return Err(InvalidValue::new(
                key,
                format!("of length {}", vals.len()),
                format!("length {n} (one value per degree of freedom of model = {model})"),
            ));
        }
        if let Some(bad) = vals.iter().find(|z| !z.is_finite()) {
            return Err(InvalidValue::new(key, bad, "finite numbers"));
        }
    }
    let tp = std::f64::consts::TAU / omega;
    let time = match (init.period, init.phase, init.tau) {
        (Some(k), ph, _) => {
            if k > MAX_INITIAL_PERIOD {
                return Err(InvalidValue::new(
                    "initial.period",
                    k,
                    format!("an integer in 0..={MAX_INITIAL_PERIOD}"),
                ));
            }
            let ph = ph.unwrap_or(0.0);
            if !(ph.is_finite() && (0.0..tp).contains(&ph)) {
                return Err(InvalidValue::new(
                    "initial.phase",
                    ph,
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
            let max_tau = MAX_INITIAL_PERIOD as f64 * tp;
            if !(tau.is_finite() && tau >= 0.0) {
                return Err(InvalidValue::new(
                    "initial.tau",
                    tau,
                    "a finite number >= 0",
                ));
            }
            if tau > max_tau {
                return Err(InvalidValue::new(
                    "initial.tau",
                    format!("{tau:e}"),
                    format!("[0, {max_tau}] ({MAX_INITIAL_PERIOD} forcing periods of T = {tp})"),
                ));
            }
            Time::ZERO.add(tau, tp)
        }
    };
    Ok(State::new(sys, time, &init.x, &init.v))
}
