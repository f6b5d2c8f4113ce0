//! What every task hands back: a [`Report`] (its text and its `--json` document) and the
//! [`Outputs`] it prepared (file path and bytes). A task writes nothing itself; the caller
//! commits all outputs together with [`Outputs::commit`] once the whole task succeeded, so a
//! failing task leaves no file and prints nothing.

use super::{write_atomic, SceneError};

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

    /// Write every prepared file, in order, each atomically ([`write_atomic`]). (Not yet
    /// all-or-nothing across files: a later issue makes the commit transactional; this is the
    /// one place that will change.)
    ///
    /// # Errors
    /// [`SceneError::Io`] of the first file that cannot be written.
    pub fn commit(&self) -> Result<(), SceneError> {
        for (path, bytes) in &self.0 {
            write_atomic(path, bytes)?;
        }
        Ok(())
    }
}

/// A finished task: its report and the outputs still to commit.
pub struct Run {
    /// The report.
    pub report: Box<dyn Report>,
    /// The prepared files.
    pub outputs: Outputs,
}

impl Run {
    /// A run of `report` with `outputs`.
    pub fn new(report: impl Report + 'static, outputs: Outputs) -> Run {
        Run {
            report: Box::new(report),
            outputs,
        }
    }
}

/// Fail before any work if an output's directory does not exist (so nothing is computed in
/// vain and nothing is written when a later output could not be).
///
/// # Errors
/// [`SceneError::Io`] naming the path.
pub fn check_outputs(paths: &[Option<&str>]) -> Result<(), SceneError> {
    for p in paths.iter().flatten() {
        let path = std::path::Path::new(p);
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(std::path::Path::new("."));
        if !dir.is_dir() {
            return Err(SceneError::Io {
                path: (*p).into(),
                message: format!("cannot write: directory {} does not exist", dir.display()),
            });
        }
        if path.is_dir() {
            return Err(SceneError::Io {
                path: (*p).into(),
                message: "cannot write: is a directory".into(),
            });
        }
    }
    Ok(())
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
