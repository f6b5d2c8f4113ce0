//! [`OutputSet`]: the outputs of one command, prepared in temporary files and committed together.

use std::collections::BTreeSet;
use std::fs::{Metadata, Permissions};
use std::io::{BufWriter, Write};
use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::path::{Component, Path, PathBuf};

use tempfile::NamedTempFile;

use super::backup::{self, Backup};
use super::signals;
use super::FilesError;

/// The directory an output is written in: its parent, or `.` for a bare file name.
fn dir_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// What a non-regular file is, for the message of [`FilesError::NotRegular`].
fn describe(meta: &Metadata) -> Option<&'static str> {
    let t = meta.file_type();
    if t.is_file() {
        None
    } else if t.is_symlink() {
        Some("a symbolic link")
    } else if t.is_dir() {
        Some("a directory")
    } else if t.is_char_device() {
        Some("a character device")
    } else if t.is_block_device() {
        Some("a block device")
    } else if t.is_fifo() {
        Some("a FIFO")
    } else if t.is_socket() {
        Some("a socket")
    } else {
        Some("a file that is not a regular file")
    }
}

/// Checks on the name and the directory: the path names a file, whose directory exists. Returns
/// the directory and the existing target's permissions, if there is a target.
fn check_static(path: &Path) -> Result<(PathBuf, Option<Permissions>), FilesError> {
    check_name(path)?;
    let dir = dir_of(path);
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(FilesError::NotADirectory {
                path: path.to_path_buf(),
                dir: dir.to_path_buf(),
            })
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotADirectory => {
            return Err(FilesError::NotADirectory {
                path: path.to_path_buf(),
                dir: dir.to_path_buf(),
            })
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(FilesError::DirectoryMissing {
                path: path.to_path_buf(),
                dir: dir.to_path_buf(),
            })
        }
        Err(e) => {
            return Err(FilesError::NotWritable {
                path: path.to_path_buf(),
                dir: dir.to_path_buf(),
                cause: e,
            })
        }
    }
    let perms = check_existing(path)?;
    Ok((dir.to_path_buf(), perms))
}

/// The path can name an output file: not empty, not ending in `/`, its last component not `.`
/// or `..` (`Path::components` drops a trailing `.`, so `a/.` is caught by its bytes), and no
/// control character anywhere (a newline in `--out` would forge a `wrote PATH` line on stderr;
/// an escape sequence would reach the terminal).
///
/// # Errors
/// [`FilesError::InvalidPath`] saying which.
pub fn check_name(path: impl AsRef<Path>) -> Result<(), FilesError> {
    let path = path.as_ref();
    let invalid = |reason| FilesError::InvalidPath {
        path: path.to_path_buf(),
        reason,
    };
    let bytes = path.as_os_str().as_encoded_bytes();
    if bytes.is_empty() {
        return Err(invalid("the path is empty"));
    }
    if bytes.iter().any(|b| b.is_ascii_control()) {
        return Err(invalid(
            "the path contains a control character (a newline, a tab, an escape, ...)",
        ));
    }
    if bytes.ends_with(b"/") {
        return Err(invalid("the path ends in `/`"));
    }
    if bytes == b"." || bytes.ends_with(b"/.") {
        return Err(invalid("the path ends in `.`, `..` or a root"));
    }
    match path.components().next_back() {
        Some(Component::Normal(_)) => Ok(()),
        _ => Err(invalid("the path ends in `.`, `..` or a root")),
    }
}

/// The target is absent or a writable regular file (not followed if it is a symbolic link).
fn check_existing(path: &Path) -> Result<Option<Permissions>, FilesError> {
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(FilesError::Write {
            path: path.to_path_buf(),
            cause: e,
        }),
        Ok(m) => {
            if let Some(found) = describe(&m) {
                return Err(FilesError::NotRegular {
                    path: path.to_path_buf(),
                    found,
                });
            }
            if m.permissions().readonly() {
                return Err(FilesError::ReadOnlyTarget {
                    path: path.to_path_buf(),
                });
            }
            Ok(Some(m.permissions()))
        }
    }
}

/// `tempfile`'s error without the temporary file's name it appends (`... at path "DIR/.NAME.
/// <random>.tmp"`): the message names the output and its directory already. Its kind is kept.
fn without_temp_path(e: std::io::Error) -> std::io::Error {
    let text = e.to_string();
    match text.rfind(" at path \"") {
        Some(i) if e.raw_os_error().is_none() => std::io::Error::new(e.kind(), &text[..i]),
        _ => e,
    }
}

/// Create a temporary file for `target` in `dir`, registered for removal on a signal. The name
/// is `.NAME.<six random characters>.tmp` with six random characters; `tempfile` opens it with
/// `O_CREAT | O_EXCL`, so an existing file or symbolic link at that name is never opened or
/// followed (another name is drawn). Mode: the target's, or `0o666` less the umask for a new file.
fn create_temp(
    target: &Path,
    dir: &Path,
    perms: Option<&Permissions>,
) -> Result<NamedTempFile, FilesError> {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let prefix = format!(".{name}.");
    let mut b = tempfile::Builder::new();
    b.prefix(&prefix).suffix(".tmp").rand_bytes(6);
    let new_mode = Permissions::from_mode(0o666);
    b.permissions(new_mode);
    let mut live = signals::lock();
    let tmp = b.tempfile_in(dir).map_err(|e| FilesError::NotWritable {
        path: target.to_path_buf(),
        dir: dir.to_path_buf(),
        cause: without_temp_path(e),
    })?;
    live.insert(tmp.path().to_path_buf());
    drop(live);
    if let Some(p) = perms {
        // The open(2) mode went through the umask; an existing target's mode is kept exactly.
        let keep = Permissions::from_mode(p.mode() & 0o7777);
        if let Err(e) = tmp.as_file().set_permissions(keep) {
            remove_registered(tmp);
            return Err(FilesError::Write {
                path: target.to_path_buf(),
                cause: e,
            });
        }
    }
    Ok(tmp)
}

/// Remove a temporary file and its registry entry (takes the registry lock).
fn remove_registered(tmp: NamedTempFile) {
    let mut live = signals::lock();
    let p = tmp.path().to_path_buf();
    drop(tmp);
    live.remove(&p);
}

/// Check one output target up front, before any work: the path names a file, its directory
/// exists and a file can be created there (probed with a temporary file, removed at once), and
/// the target is absent or a regular file that is not read-only. A symbolic link, a directory,
/// a device node, a FIFO or a socket at the target is refused, not followed or replaced.
///
/// # Errors
/// [`FilesError::InvalidPath`], [`FilesError::DirectoryMissing`], [`FilesError::NotADirectory`],
/// [`FilesError::NotWritable`], [`FilesError::NotRegular`], [`FilesError::ReadOnlyTarget`].
pub fn check_target(path: impl AsRef<Path>) -> Result<(), FilesError> {
    let path = path.as_ref();
    let (dir, perms) = check_static(path)?;
    let probe = create_temp(path, &dir, perms.as_ref())?;
    let uid = owner(&probe);
    remove_registered(probe);
    check_replaceable(path, &dir, uid)
}

/// The owner of a file this process created: its file-system uid (root is 0).
fn owner(tmp: &NamedTempFile) -> Option<u32> {
    use std::os::unix::fs::MetadataExt;
    tmp.as_file().metadata().ok().map(|m| m.uid())
}

/// An existing target can be replaced by a rename by this process (`uid`): not another user's
/// file in a sticky directory, not immutable or append-only ([`backup::not_replaceable`]).
fn check_replaceable(path: &Path, dir: &Path, uid: Option<u32>) -> Result<(), FilesError> {
    let (Some(uid), Ok(meta)) = (uid, std::fs::symlink_metadata(path)) else {
        return Ok(());
    };
    let _live = signals::lock(); // the hard-link probe is removed before a signal's cleanup
    match backup::not_replaceable(path, dir, &meta, uid) {
        Some(reason) => Err(FilesError::NotReplaceable {
            path: path.to_path_buf(),
            reason,
        }),
        None => Ok(()),
    }
}

/// The identity of a target for the duplicate check: its directory made canonical, joined with
/// its file name.
fn identity(path: &Path) -> PathBuf {
    let dir = dir_of(path);
    let dir = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    match path.file_name() {
        Some(n) => dir.join(n),
        None => dir,
    }
}

/// [`check_target`] for every path, and no file named twice (`a.csv` and `./a.csv` are the
/// same file). Call it before the run so that a command with an unusable output fails before
/// any work; [`OutputSet`] checks again when it creates each file and when it commits.
///
/// # Errors
/// The first failing path's error, or [`FilesError::DuplicateTarget`].
pub fn check_targets<P: AsRef<Path>>(paths: &[P]) -> Result<(), FilesError> {
    let mut seen = BTreeSet::new();
    for p in paths {
        let p = p.as_ref();
        check_target(p)?;
        if !seen.insert(identity(p)) {
            return Err(FilesError::DuplicateTarget {
                path: p.to_path_buf(),
            });
        }
    }
    Ok(())
}

/// A temporary file written through its `File`: the system's error as it is, without the
/// temporary file's path that `NamedTempFile`'s own `Write` appends (`... at path
/// "DIR/.NAME.<random>.tmp"`), so that the message of a failed write names the output once,
/// where it is reported.
struct Raw(NamedTempFile);

impl Write for Raw {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.as_file_mut().write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.0.as_file_mut().flush()
    }
}

enum Stage {
    Writing(BufWriter<Raw>),
    Done(NamedTempFile),
    Gone,
}

/// One output being prepared: a temporary file next to its target, written through [`Write`]
/// (buffered). Obtained from [`OutputSet::create`]; it stays in the set, which commits or
/// removes it. Dropping the set removes the temporary file.
pub struct PreparedFile {
    target: PathBuf,
    temp: PathBuf,
    stage: Stage,
}

impl PreparedFile {
    /// The output path this file will replace when committed.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The temporary file written now (`DIR/.NAME.<six random characters>.tmp`).
    pub fn temp_path(&self) -> &Path {
        &self.temp
    }

    /// Flush and fsync the contents: after this, only the rename is left.
    fn finish(&mut self) -> Result<(), FilesError> {
        let w = match std::mem::replace(&mut self.stage, Stage::Gone) {
            Stage::Writing(w) => w,
            other => {
                self.stage = other;
                return Ok(());
            }
        };
        let err = |cause| FilesError::Write {
            path: self.target.clone(),
            cause,
        };
        let tmp = match w.into_inner() {
            Ok(t) => t.0,
            Err(e) => {
                let (cause, w) = e.into_parts();
                let (w, _) = w.into_parts();
                remove_registered(w.0);
                return Err(err(cause));
            }
        };
        if let Err(e) = tmp.as_file().sync_all() {
            remove_registered(tmp);
            return Err(err(e));
        }
        self.stage = Stage::Done(tmp);
        Ok(())
    }

    fn take(&mut self) -> Option<NamedTempFile> {
        match std::mem::replace(&mut self.stage, Stage::Gone) {
            Stage::Done(t) => Some(t),
            Stage::Writing(w) => Some(w.into_parts().0 .0),
            Stage::Gone => None,
        }
    }
}

impl Write for PreparedFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match &mut self.stage {
            Stage::Writing(w) => w.write(buf),
            _ => Err(std::io::Error::other("the file was already finished")),
        }
    }

    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        match &mut self.stage {
            Stage::Writing(w) => w.write_all(buf),
            _ => Err(std::io::Error::other("the file was already finished")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.stage {
            Stage::Writing(w) => w.flush(),
            _ => Ok(()),
        }
    }
}

impl Drop for PreparedFile {
    fn drop(&mut self) {
        if let Some(t) = self.take() {
            remove_registered(t);
        }
    }
}

impl std::fmt::Debug for PreparedFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PreparedFile")
            .field("target", &self.target)
            .field("temp", &self.temp)
            .finish()
    }
}

/// The outputs of one command: each is written to a temporary file in its target's directory,
/// and [`OutputSet::commit`] renames them all into place, or (on any failure before the renames,
/// or when the set is dropped uncommitted) removes every temporary file and leaves every old
/// file as it was. The guarantees, including a rename that fails midway, are in `docs/files.md`.
#[derive(Debug, Default)]
pub struct OutputSet {
    files: Vec<PreparedFile>,
    seen: BTreeSet<PathBuf>,
}

impl OutputSet {
    /// An empty set. Installs the signal cleanup ([`super::install_signal_cleanup`]) so that a
    /// SIGINT, SIGTERM or SIGHUP during the run removes the temporary files.
    ///
    /// # Errors
    /// [`FilesError::Signal`] if the handler cannot be installed.
    pub fn new() -> Result<OutputSet, FilesError> {
        super::install_signal_cleanup()?;
        Ok(OutputSet::default())
    }

    /// Start an output at `path`, to be written through the returned [`PreparedFile`] (for a
    /// large CSV that is streamed while the run goes on). The target is checked as by
    /// [`check_target`] and must not already be in the set.
    ///
    /// # Errors
    /// As [`check_target`], or [`FilesError::DuplicateTarget`].
    pub fn create(&mut self, path: impl AsRef<Path>) -> Result<&mut PreparedFile, FilesError> {
        let path = path.as_ref();
        let (dir, perms) = check_static(path)?;
        if !self.seen.insert(identity(path)) {
            return Err(FilesError::DuplicateTarget {
                path: path.to_path_buf(),
            });
        }
        let tmp = create_temp(path, &dir, perms.as_ref())?;
        let temp = tmp.path().to_path_buf();
        self.files.push(PreparedFile {
            target: path.to_path_buf(),
            temp,
            stage: Stage::Writing(BufWriter::with_capacity(1 << 16, Raw(tmp))),
        });
        Ok(self.files.last_mut().expect("just pushed"))
    }

    /// Add an output at `path` with the whole contents `bytes`.
    ///
    /// # Errors
    /// As [`OutputSet::create`], or [`FilesError::Write`] if the bytes cannot be written.
    pub fn add(
        &mut self,
        path: impl AsRef<Path>,
        bytes: impl AsRef<[u8]>,
    ) -> Result<(), FilesError> {
        let f = self.create(path)?;
        f.write_all(bytes.as_ref())
            .map_err(|cause| FilesError::Write {
                path: f.target.clone(),
                cause,
            })
    }

    /// The targets in the set, in the order they were added.
    pub fn targets(&self) -> Vec<&Path> {
        self.files.iter().map(|f| f.target.as_path()).collect()
    }

    /// Number of outputs in the set.
    pub fn len(&self) -> usize {
        self.files.len()
    }

    /// True if the set holds no output.
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    /// Commit every output as one transaction: flush and fsync each temporary file, check each
    /// target again (still absent or a writable regular file that this process can replace by
    /// a rename), keep each old file aside (a hard link `.NAME.<random>.bak` next to it, or a copy
    /// where the file system has no hard links), then rename each temporary file onto its
    /// target in the order added, remove the old files kept aside and fsync each directory.
    /// Returns the written paths in that order (for the "wrote PATH" lines on stderr).
    ///
    /// Before the first rename, any failure removes every temporary file and leaves every target
    /// as it was. If a rename fails after others succeeded (a target replaced by a directory in
    /// the meantime, an I/O error), the targets already replaced get their old files back (or
    /// are removed if they had none): [`FilesError::RolledBack`], no output replaced. The
    /// renames and the rollback run under the registry lock, so a SIGINT/SIGTERM during them
    /// waits until the last one and finds no temporary or aside file. Only if putting an old
    /// file back fails too is the result mixed: [`FilesError::PartialCommit`] lists both groups
    /// and where the old files were kept.
    ///
    /// # Errors
    /// [`FilesError::Write`] (flush, fsync, keeping an old file aside), the errors of
    /// [`check_target`] if a target changed since it was checked, [`FilesError::RolledBack`] or
    /// [`FilesError::PartialCommit`].
    pub fn commit(self) -> Result<Vec<PathBuf>, FilesError> {
        self.commit_observing(|_| {})
    }

    /// [`OutputSet::commit`], calling `before_rename(target)` just before each rename (with the
    /// registry lock held). For tests of the rollback: the hook can make a target unreplaceable
    /// inside the commit, after every check, as another process could.
    ///
    /// # Errors
    /// As [`OutputSet::commit`].
    pub fn commit_observing(
        mut self,
        mut before_rename: impl FnMut(&Path),
    ) -> Result<Vec<PathBuf>, FilesError> {
        for f in &mut self.files {
            f.finish()?;
        }
        for f in &self.files {
            check_existing(&f.target)?;
        }
        // Taken out of the PreparedFiles: from here on, they drop without touching the registry.
        let mut pending: Vec<(PathBuf, NamedTempFile)> = Vec::with_capacity(self.files.len());
        for f in &mut self.files {
            if let Some(t) = f.take() {
                pending.push((f.target.clone(), t));
            }
        }
        let mut live = signals::lock();
        let backups = match keep_aside(&pending, &mut live) {
            Ok(b) => b,
            Err(e) => {
                for (_, tmp) in pending {
                    live.remove(tmp.path());
                }
                return Err(e);
            }
        };
        let mut done: Vec<Backup> = Vec::with_capacity(pending.len());
        let mut iter = pending.into_iter().zip(backups);
        while let Some(((target, tmp), backup)) = iter.next() {
            let temp = tmp.path().to_path_buf();
            before_rename(&target);
            match tmp.persist(&target) {
                Ok(_) => {
                    live.remove(&temp);
                    done.push(backup);
                }
                Err(e) => {
                    drop(e.file);
                    live.remove(&temp);
                    forget_aside(&mut live, &backup);
                    let mut not_committed = Vec::new();
                    for ((t, rest), b) in iter {
                        live.remove(rest.path());
                        forget_aside(&mut live, &b);
                        not_committed.push(t);
                    }
                    return Err(roll_back(&mut live, target, e.error, done, not_committed));
                }
            }
        }
        let committed: Vec<PathBuf> = done.iter().map(|b| b.target.clone()).collect();
        for b in done {
            forget_aside(&mut live, &b);
        }
        drop(live);
        // Durability of the renames: best effort (the contents were fsynced before).
        let dirs: BTreeSet<&Path> = committed.iter().map(|p| dir_of(p)).collect();
        for d in dirs {
            if let Ok(f) = std::fs::File::open(d) {
                let _ = f.sync_all();
            }
        }
        Ok(committed)
    }
}

/// Before the first rename: every target replaceable by this process, and every old file kept
/// aside (registered in `live`, so that nothing is left if the process is signalled later).
fn keep_aside(
    pending: &[(PathBuf, NamedTempFile)],
    live: &mut BTreeSet<PathBuf>,
) -> Result<Vec<Backup>, FilesError> {
    let uid = pending.first().and_then(|(_, t)| owner(t));
    let mut backups: Vec<Backup> = Vec::with_capacity(pending.len());
    let fail = |live: &mut BTreeSet<PathBuf>, backups: Vec<Backup>, e| {
        for b in &backups {
            forget_aside(live, b);
        }
        Err(e)
    };
    for (target, _) in pending {
        let dir = dir_of(target);
        if let (Some(uid), Ok(meta)) = (uid, std::fs::symlink_metadata(target)) {
            if let Some(reason) = backup::not_replaceable(target, dir, &meta, uid) {
                let e = FilesError::NotReplaceable {
                    path: target.clone(),
                    reason,
                };
                return fail(live, backups, e);
            }
        }
        match Backup::take(target, dir) {
            Ok(b) => {
                if let Some(p) = b.aside() {
                    live.insert(p.to_path_buf());
                }
                backups.push(b);
            }
            Err(e) => return fail(live, backups, e),
        }
    }
    Ok(backups)
}

/// Remove an old file kept aside (dropping its name; the target holds the file or its
/// successor) and its registry entry.
fn forget_aside(live: &mut BTreeSet<PathBuf>, b: &Backup) {
    if let Some(p) = b.aside() {
        live.remove(p);
    }
    if let Some(p) = b.aside() {
        let _ = std::fs::remove_file(p);
    }
}

/// A rename of `failed` failed after the targets of `done` were replaced: put their old files
/// back, last first. [`FilesError::RolledBack`] if every one is restored, else
/// [`FilesError::PartialCommit`] naming those left new.
fn roll_back(
    live: &mut BTreeSet<PathBuf>,
    failed: PathBuf,
    cause: std::io::Error,
    done: Vec<Backup>,
    mut not_committed: Vec<PathBuf>,
) -> FilesError {
    let mut left_new = Vec::new();
    let mut why = Vec::new();
    for b in done.into_iter().rev() {
        let target = b.target.clone();
        if let Some(p) = b.aside() {
            live.remove(p);
        }
        match b.restore() {
            Ok(()) => not_committed.insert(0, target),
            Err(e) => {
                why.push(e.to_string());
                left_new.insert(0, target);
            }
        }
    }
    if left_new.is_empty() {
        return FilesError::RolledBack {
            path: failed,
            cause,
        };
    }
    FilesError::PartialCommit {
        path: failed,
        cause: std::io::Error::new(cause.kind(), format!("{cause}; {}", why.join("; "))),
        committed: left_new,
        not_committed,
    }
}

/// Write every `(path, bytes)` pair as one [`OutputSet`] and commit it: all files or none (as
/// [`OutputSet::commit`]). Returns the written paths in the order given.
///
/// # Errors
/// As [`OutputSet::create`], [`OutputSet::add`] and [`OutputSet::commit`].
pub fn commit_all<I, P, B>(outputs: I) -> Result<Vec<PathBuf>, FilesError>
where
    I: IntoIterator<Item = (P, B)>,
    P: AsRef<Path>,
    B: AsRef<[u8]>,
{
    let mut set = OutputSet::new()?;
    for (p, b) in outputs {
        set.add(p, b)?;
    }
    set.commit()
}
