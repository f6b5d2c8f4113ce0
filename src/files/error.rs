//! [`FilesError`]: every failure of the `files` module, naming the path at fault.

use std::path::PathBuf;

/// How a [`FilesError`] is classified for the exit code: the user named something unusable
/// (exit 2), or the system failed on a path that was usable when checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FilesErrorKind {
    /// The input is wrong: a missing directory, a target that is not a regular file, a path that
    /// leaves the scene's directory, a file over its cap or not UTF-8 (exit 2).
    BadInput,
    /// The system failed while writing or renaming (disk full, I/O error, a file changed under
    /// the run).
    Io,
}

/// A failure of the `files` module. Every variant names the path (`path`) it is about; causes
/// from the system are kept as `cause`.
#[derive(Debug, thiserror::Error)]
pub enum FilesError {
    /// The output path cannot name a file (empty, or ending in `..` or `/`).
    #[error("{}: not a file name: {reason}", shown(path))]
    InvalidPath {
        /// The path as given.
        path: PathBuf,
        /// Why it names no file.
        reason: &'static str,
    },
    /// The output's directory does not exist.
    #[error(
        "{}: cannot write: directory {} does not exist",
        shown(path),
        shown(dir)
    )]
    DirectoryMissing {
        /// The output path.
        path: PathBuf,
        /// Its directory.
        dir: PathBuf,
    },
    /// The output's "directory" is not a directory.
    #[error("{}: cannot write: {} is not a directory", shown(path), shown(dir))]
    NotADirectory {
        /// The output path.
        path: PathBuf,
        /// Its parent, which is not a directory.
        dir: PathBuf,
    },
    /// No file can be created in the output's directory: bad input for permissions or a
    /// read-only file system, an I/O failure for a full disk or `EIO`.
    #[error(
        "{}: cannot write: cannot create a file in {}: {cause}",
        shown(path),
        shown(dir)
    )]
    NotWritable {
        /// The output path.
        path: PathBuf,
        /// Its directory.
        dir: PathBuf,
        /// The system's reason.
        cause: std::io::Error,
    },
    /// The output exists and is not a regular file: it is not replaced.
    #[error(
        "{}: refusing to replace {found} (only a regular file is replaced)",
        shown(path)
    )]
    NotRegular {
        /// The output path.
        path: PathBuf,
        /// What is there: "a symbolic link", "a directory", "a character device", ...
        found: &'static str,
    },
    /// The output exists as a read-only regular file: it is not replaced.
    #[error("{}: refusing to replace a read-only file", shown(path))]
    ReadOnlyTarget {
        /// The output path.
        path: PathBuf,
    },
    /// The output exists as a regular file that this process cannot replace by a rename (another
    /// user's file in a sticky directory, an immutable or append-only file): it is not replaced.
    #[error("{}: refusing to replace it: {reason}", shown(path))]
    NotReplaceable {
        /// The output path.
        path: PathBuf,
        /// Why it cannot be replaced.
        reason: &'static str,
    },
    /// A rename failed after others had succeeded, and every output replaced before it was
    /// restored from its old file kept aside: no output was replaced.
    #[error(
        "{}: cannot replace: {cause}; no output was replaced (the old files were restored)",
        shown(path)
    )]
    RolledBack {
        /// The output whose rename failed.
        path: PathBuf,
        /// The system's reason.
        cause: std::io::Error,
    },
    /// The output's directory was replaced after it was checked (its path, or a component of
    /// it, now leads to another directory: a directory swapped for a symbolic link during the
    /// run): nothing is written, neither there nor in the directory that was checked.
    #[error(
        "{}: cannot write: directory {} was replaced after it was checked (it leads to another directory now); no output was written",
        shown(path),
        shown(dir)
    )]
    DirectoryReplaced {
        /// The output path.
        path: PathBuf,
        /// Its directory, as given.
        dir: PathBuf,
    },
    /// Two outputs of one command name the same file.
    #[error("{}: named twice as an output of one command", shown(path))]
    DuplicateTarget {
        /// The output path (as given the second time).
        path: PathBuf,
    },
    /// Writing, flushing or syncing the temporary file of an output failed; no output was
    /// replaced.
    #[error("{}: cannot write: {cause}", shown(path))]
    Write {
        /// The output path.
        path: PathBuf,
        /// The system's reason.
        cause: std::io::Error,
    },
    /// A rename failed after others had succeeded and putting the old files back failed as well
    /// (the file system itself failing): `committed` hold the new contents (their old ones are
    /// kept under the `.NAME.<random>.bak` names listed in `cause`), `path` and `not_committed`
    /// their old ones (see `docs/files.md`, "Commit").
    #[error(
        "{}: cannot replace: {cause}; already replaced: [{}]; left unchanged: [{}]",
        shown(path),
        list(committed),
        list(not_committed)
    )]
    PartialCommit {
        /// The output whose rename failed (left unchanged).
        path: PathBuf,
        /// The system's reason.
        cause: std::io::Error,
        /// Outputs already replaced by their new contents.
        committed: Vec<PathBuf>,
        /// Outputs after `path`, left unchanged.
        not_committed: Vec<PathBuf>,
    },
    /// A path named in a scene file leaves the scene file's directory.
    #[error(
        "invalid value {} for `{field}`: allowed a relative path inside the scene's directory {} ({reason}; `run --allow-outside-paths` allows it)",
        shown(path),
        shown(scene_dir)
    )]
    OutsideSceneDir {
        /// The scene field that names the path (`task.csv`, ...).
        field: String,
        /// The path as written in the scene.
        path: PathBuf,
        /// The scene file's directory.
        scene_dir: PathBuf,
        /// Why it is outside: absolute, `..`, or a symbolic link leading out.
        reason: &'static str,
    },
    /// An input file cannot be opened or read.
    #[error("{}: cannot read {what}: {cause}", shown(path))]
    Read {
        /// The input path.
        path: PathBuf,
        /// What the file is ("scene file", "--initial file", ...).
        what: String,
        /// The system's reason.
        cause: std::io::Error,
    },
    /// An input file is larger than its cap; reading stopped at the cap.
    #[error(
        "{}: {what} is larger than the limit of {max_bytes} bytes",
        shown(path)
    )]
    TooLarge {
        /// The input path.
        path: PathBuf,
        /// What the file is.
        what: String,
        /// The cap in bytes.
        max_bytes: u64,
    },
    /// An input file is not valid UTF-8.
    #[error(
        "{}: {what} is not valid UTF-8 (first bad byte at offset {offset})",
        shown(path)
    )]
    InvalidUtf8 {
        /// The input path.
        path: PathBuf,
        /// What the file is.
        what: String,
        /// Byte offset of the first invalid byte in the file (counting a stripped BOM).
        offset: usize,
    },
    /// The signal handler that removes temporary files could not be installed.
    #[error("cannot install the SIGINT/SIGTERM handler: {cause}")]
    Signal {
        /// The system's reason.
        cause: std::io::Error,
    },
}

/// `text` with every control character escaped (`\n`, `\r`, `\u{1b}`, ...), for a message or
/// a heading on a terminal: a path or a scene's `description` cannot add a line to stderr, move
/// the cursor or recolour the terminal.
pub fn escape_control(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_debug().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// A path for a message, every control character escaped ([`escape_control`]).
fn shown(path: &std::path::Path) -> String {
    escape_control(&path.display().to_string())
}

fn list(paths: &[PathBuf]) -> String {
    paths
        .iter()
        .map(|p| shown(p))
        .collect::<Vec<_>>()
        .join(", ")
}

impl FilesError {
    /// Bad input (exit 2) or an I/O failure (see [`FilesErrorKind`]).
    ///
    /// A [`FilesError::Read`] is bad input when the file is missing, not readable by the user,
    /// a directory or otherwise unusable as named; an I/O failure otherwise (`EIO`, ...).
    pub fn kind(&self) -> FilesErrorKind {
        use std::io::ErrorKind as K;
        match self {
            FilesError::Write { .. }
            | FilesError::PartialCommit { .. }
            | FilesError::RolledBack { .. }
            | FilesError::Signal { .. } => FilesErrorKind::Io,
            FilesError::Read { cause, .. } => match cause.kind() {
                K::NotFound
                | K::PermissionDenied
                | K::IsADirectory
                | K::InvalidInput
                | K::InvalidData
                | K::NotADirectory => FilesErrorKind::BadInput,
                // EISDIR from read(2) of a directory opened with open(2)
                _ if cause.raw_os_error() == Some(21) => FilesErrorKind::BadInput,
                _ => FilesErrorKind::Io,
            },
            FilesError::NotWritable { cause, .. } => match cause.kind() {
                K::StorageFull | K::QuotaExceeded | K::Other | K::Interrupted => FilesErrorKind::Io,
                _ if cause.raw_os_error() == Some(5) => FilesErrorKind::Io, // EIO
                _ => FilesErrorKind::BadInput,
            },
            _ => FilesErrorKind::BadInput,
        }
    }

    /// The path the error is about (for [`FilesError::Signal`], an empty path).
    pub fn path(&self) -> &std::path::Path {
        match self {
            FilesError::InvalidPath { path, .. }
            | FilesError::DirectoryMissing { path, .. }
            | FilesError::NotADirectory { path, .. }
            | FilesError::DirectoryReplaced { path, .. }
            | FilesError::NotWritable { path, .. }
            | FilesError::NotRegular { path, .. }
            | FilesError::ReadOnlyTarget { path }
            | FilesError::DuplicateTarget { path }
            | FilesError::NotReplaceable { path, .. }
            | FilesError::RolledBack { path, .. }
            | FilesError::Write { path, .. }
            | FilesError::PartialCommit { path, .. }
            | FilesError::OutsideSceneDir { path, .. }
            | FilesError::Read { path, .. }
            | FilesError::TooLarge { path, .. }
            | FilesError::InvalidUtf8 { path, .. } => path,
            FilesError::Signal { .. } => std::path::Path::new(""),
        }
    }
}
