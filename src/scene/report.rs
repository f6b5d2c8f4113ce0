//! What every task hands back: a [`Report`] (its text and its `--json` document) and the
//! [`Outputs`] it prepared (file path and bytes). A task writes nothing itself; the caller
//! commits all outputs together with [`Outputs::commit`] once the whole task succeeded, so a
//! failing task leaves no file and prints nothing.

use super::SceneError;
use crate::files::{commit_all, FilesError};
use std::path::PathBuf;

/// A task's report: the text printed without `--json` and the JSON document printed with it.
pub trait Report {
    /// The text report, every line ending in `\n` (empty for a task that prints nothing).
    fn text(&self) -> String;
    /// The `--json` document (one line unless the task's documented format is pretty).
    ///
    /// # Errors
    /// serde's, if the report holds a value JSON cannot represent.
    fn json(&self) -> serde_json::Result<String>;
}

/// The files a task prepared, in the order they are written.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Outputs(pub Vec<(String, Vec<u8>)>);

impl Outputs {
    /// Add `bytes` for `path` when both are given (a task's optional output).
    pub fn add(&mut self, path: Option<&String>, bytes: Option<&String>) {
        if let (Some(p), Some(b)) = (path, bytes) {
            self.0.push((p.clone(), b.as_bytes().to_vec()));
        }
    }

    /// The paths, in order.
    pub fn paths(&self) -> Vec<&str> {
        self.0.iter().map(|(p, _)| p.as_str()).collect()
    }

    /// Write every prepared file, all or none ([`crate::files::commit_all`]: exclusive
    /// temporary files in each target's directory, checked again, then renamed together;
    /// `docs/files.md`). The written paths, in order.
    ///
    /// # Errors
    /// The [`FilesError`] of the first file that cannot be written; then no file was replaced.
    pub fn commit(&self) -> Result<Vec<PathBuf>, FilesError> {
        commit_all(self.0.iter().map(|(p, b)| (PathBuf::from(p), b.as_slice())))
    }
}

/// A finished task: its report and the outputs still to commit.
pub struct Run {
    /// The report.
    pub report: Box<dyn Report>,
    /// The prepared files.
    pub outputs: Outputs,
    /// Outputs already streamed to their temporary files during the run (the `simulate` CSV),
    /// committed before and together with `outputs` ([`Run::commit`]).
    pub streamed: Option<crate::files::OutputSet>,
}

impl Run {
    /// A run of `report` with `outputs`.
    pub fn new(report: impl Report + 'static, outputs: Outputs) -> Run {
        Run {
            report: Box::new(report),
            outputs,
            streamed: None,
        }
    }

    /// This run with the outputs streamed into `set` during the run.
    pub fn with_streamed(mut self, set: crate::files::OutputSet) -> Run {
        self.streamed = Some(set);
        self
    }

    /// Commit every output, the streamed ones first, all or none (as [`Outputs::commit`]).
    /// The written paths, in order.
    ///
    /// # Errors
    /// As [`Outputs::commit`].
    pub fn commit(&mut self) -> Result<Vec<PathBuf>, FilesError> {
        match self.streamed.take() {
            None => self.outputs.commit(),
            Some(mut set) => {
                for (p, b) in &self.outputs.0 {
                    set.add(p, b)?;
                }
                set.commit()
            }
        }
    }
}

/// Fail before any work if an output cannot be written ([`crate::files::check_targets`]: the
/// directory exists and takes a new file, the target is absent or a writable regular file, no
/// path twice), so nothing is computed in vain and nothing is written when a later output could
/// not be.
///
/// # Errors
/// [`SceneError::Io`] naming the path and the reason (the [`FilesError`] message).
pub fn check_outputs(paths: &[Option<&str>]) -> Result<(), SceneError> {
    let given: Vec<&str> = paths.iter().flatten().copied().collect();
    crate::files::check_targets(&given).map_err(files_error)
}

/// A [`FilesError`] as a [`SceneError::Io`] (same message: path first, then the reason).
pub fn files_error(e: FilesError) -> SceneError {
    let path = e.path().display().to_string();
    let full = e.to_string();
    let message = full
        .strip_prefix(&format!("{path}: "))
        .map(String::from)
        .unwrap_or(full);
    SceneError::Io { path, message }
}

/// `x` rounded to 6 decimals for a text report, or `x` itself where `x * 1e6` overflows
/// (`sdof.beta=1e306` would print `x = [inf]` while the JSON holds 5.7e303); bit-identical
/// to `(x * 1e6).round() / 1e6` wherever that is finite.
pub fn round6(x: f64) -> f64 {
    let r = (x * 1e6).round() / 1e6;
    if r.is_finite() || !x.is_finite() {
        r
    } else {
        x
    }
}

/// `writeln!` into a `String` (infallible), for the text reports.
macro_rules! line {
    ($s:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($s, $($arg)*);
    }};
}
pub(crate) use line;

/// Implement [`Report`] for a serde report with a text function: `json` is compact
/// (`serde_json::to_string`), or pretty with `pretty`.
macro_rules! report {
    ($ty:ty, $text:path) => {
        impl $crate::scene::report::Report for $ty {
            fn text(&self) -> String {
                $text(self)
            }
            fn json(&self) -> serde_json::Result<String> {
                serde_json::to_string(self)
            }
        }
    };
    ($ty:ty, $text:path, pretty) => {
        impl $crate::scene::report::Report for $ty {
            fn text(&self) -> String {
                $text(self)
            }
            fn json(&self) -> serde_json::Result<String> {
                serde_json::to_string_pretty(self)
            }
        }
    };
}
pub(crate) use report;
