//! Start states shared by the tasks: the `initial` of a scene task or the `--initial` /
//! `--from-orbit` file of the command line ([`InitialState`], read by [`read_initial`] and
//! [`read_orbit_state`]), checked against a model by [`initial_state_for`]; and the state of a
//! report ([`StateReport`]).

use super::{parse_json, SceneError};
use crate::integrate::{State, Time};
use crate::model::ModelConfig;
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
/// claims (issue 18: `"period": u64::MAX` or `"tau": 1e300` integrated nothing and reported the
/// start as the end).
pub const MAX_INITIAL_PERIOD: u64 = 1_000_000_000;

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
            return Err(SceneError::invalid(key, bad, "finite numbers"));
        }
    }
    let tp = std::f64::consts::TAU / omega;
    let time = match (init.period, init.phase, init.tau) {
        (Some(k), ph, _) => {
            if k > MAX_INITIAL_PERIOD {
                return Err(SceneError::invalid(
                    "initial.period",
                    k,
                    format!("an integer in 0..={MAX_INITIAL_PERIOD}"),
                ));
            }
            let ph = ph.unwrap_or(0.0);
            if !(ph.is_finite() && (0.0..tp).contains(&ph)) {
                return Err(SceneError::invalid(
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
                return Err(SceneError::invalid(
                    "initial.tau",
                    tau,
                    "a finite number >= 0",
                ));
            }
            if tau > max_tau {
                return Err(SceneError::invalid(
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

/// Read an `--initial` file: a state ([`InitialState`]), or a whole `simulate --json` document
/// whose `final` object is taken (its `tau` ignored in favour of `period` and `phase`).
///
/// # Errors
/// [`SceneError::Io`] if the file cannot be read, [`SceneError::Malformed`] if it is not such a
/// document.
pub fn read_initial(path: &str) -> Result<InitialState, SceneError> {
    // At most `STATE_MAX_BYTES` (64 MiB), a byte-order mark dropped (issue 18).
    let text = crate::files::read_capped(path, crate::files::STATE_MAX_BYTES, "--initial file")
        .map_err(super::report::files_error)?;
    let source = format!("--initial file {path}");
    #[derive(serde::Deserialize)]
    struct Document {
        #[serde(rename = "final")]
        final_state: InitialState,
    }
    let v: serde_json::Value = parse_json(&text, &source)?;
    if v.get("final").is_some() {
        Ok(parse_json::<Document>(&text, &source)?.final_state)
    } else {
        parse_json::<InitialState>(&text, &source)
    }
}

/// The start state of `wear --from-orbit`: the "state" of an `orbit --json` document, or a
/// plain state file as for [`read_initial`].
///
/// # Errors
/// As [`read_initial`], naming `--from-orbit`.
pub fn read_orbit_state(path: &str) -> Result<InitialState, SceneError> {
    let text = crate::files::read_capped(path, crate::files::STATE_MAX_BYTES, "--from-orbit file")
        .map_err(super::report::files_error)?;
    let source = format!("--from-orbit file {path}");
    let v: serde_json::Value = parse_json(&text, &source)?;
    match v.get("state") {
        Some(state) => {
            let mut st = state.clone();
            if let Some(o) = st.as_object_mut() {
                o.remove("tau");
            }
            serde_json::from_value(st).map_err(|e| SceneError::Malformed {
                source_name: source,
                message: format!("at `state`: {e}"),
            })
        }
        None => read_initial(path),
    }
}
