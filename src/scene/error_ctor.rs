//! The one constructor of [`SceneError::InvalidValue`] used by the task files (so that a change
//! of the variant's payload changes this function only).

use super::SceneError;
use std::fmt::Display;

impl SceneError {
    /// The value `value` of `key` is out of range; `allowed` says what is accepted.
    pub fn invalid(key: &str, value: impl Display, allowed: impl Display) -> SceneError {
        SceneError::InvalidValue {
            key: key.into(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }
}
