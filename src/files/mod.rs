//! Safe output files and bounded input files (guarantees and caps in `docs/files.md`).
//!
//! - [`OutputSet`]: all outputs of one command are checked up front ([`check_targets`]), written
//!   to temporary files created exclusively in each target's directory, and committed together
//!   by renames, or none is ([`OutputSet::commit`], [`commit_all`]).
//! - [`install_signal_cleanup`]: SIGINT, SIGTERM and SIGHUP remove every live temporary file and
//!   exit with 128 + the signal number (installed by [`OutputSet::new`] as well).
//! - [`resolve_scene_path`]: an output path named inside a scene file is resolved relative to the
//!   scene file's directory and kept inside it unless explicitly allowed.
//! - [`read_capped`]: reads at most a cap ([`SCENE_MAX_BYTES`], [`STATE_MAX_BYTES`],
//!   [`DOCUMENT_MAX_BYTES`]), strips a UTF-8 byte-order mark, rejects invalid UTF-8 with the byte
//!   offset.
//!
//! - [`progress`]: the progress bar of a long run on stderr (off a terminal or with `--quiet`
//!   hidden), and the hook [`progress::report`] the engines call.
//!
//! Every failure is a [`FilesError`] that names the path; [`FilesError::kind`] tells bad input
//! (exit 2) from an I/O failure.
//!
//! ```
//! use vibroimpact::files::{OutputSet, read_capped, SCENE_MAX_BYTES};
//! use std::io::Write;
//! let dir = tempfile::tempdir().unwrap();
//! let mut set = OutputSet::new().unwrap();
//! set.add(dir.path().join("a.json"), b"{}").unwrap();
//! let csv = set.create(dir.path().join("b.csv")).unwrap();   // streamed
//! writeln!(csv, "tau,x,v").unwrap();
//! let written = set.commit().unwrap();
//! assert_eq!(written.len(), 2);
//! let text = read_capped(&written[0], SCENE_MAX_BYTES, "scene file").unwrap();
//! assert_eq!(text, "{}");
//! ```

mod backup;
mod dir;
mod error;
mod input;
mod output;
pub mod progress;
mod scene_path;
mod signals;

pub use error::{escape_control, FilesError, FilesErrorKind};
pub use input::{read_capped, DOCUMENT_MAX_BYTES, SCENE_MAX_BYTES, STATE_MAX_BYTES};
pub use output::{check_name, check_target, check_targets, commit_all, OutputSet, PreparedFile};
pub use scene_path::resolve_scene_path;
pub use signals::{install_signal_cleanup, live_temp_files};
