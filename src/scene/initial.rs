//! Start states shared by the tasks: the `initial` of a scene task or the `--initial` /
//! `--from-orbit` file of the command line ([`InitialState`], read by [`read_initial`] and
//! [`read_orbit_state`]), checked against a model by [`initial_state_for`] (the checks are
//! [`crate::simulation::start_state`]'s); and the state of a report ([`StateReport`]).

use super::{parse_json, SceneError};
use crate::model::ModelConfig;
use crate::simulation::State;
pub use crate::simulation::{InitialState, MAX_INITIAL_PERIOD};
use serde::Serialize;

/// The start state of a task: from rest, or the checked [`InitialState`] at forcing frequency
/// `omega` ([`crate::simulation::start_state`]).
///
/// # Errors
/// [`SceneError::InvalidValue`] for a wrong length, a non-finite value or a time out of range.
pub fn initial_state_for(
    cfg: &ModelConfig,
    sys: &crate::model::System,
    omega: f64,
    initial: Option<&InitialState>,
) -> Result<State, SceneError> {
    crate::simulation::start_state(cfg.model, sys, omega, initial).map_err(SceneError::InvalidValue)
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
    // At most `STATE_MAX_BYTES` (64 MiB), a byte-order mark dropped.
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
