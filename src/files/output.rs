//! [`OutputSet`]: the outputs of one command, prepared in temporary files and committed together.

use std::collections::BTreeSet;
use std::ffi::{OsStr, OsString};
use std::fs::{File, Permissions};
use std::io::{BufWriter, Write};
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

use rustix::fs::FileType;

use super::backup::{self, Backup};
use super::dir::{self, Dir};
use super::signals;
use super::FilesError;

/// The directory an output is written in: its parent, or `.` for a bare file name.
fn dir_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// The file name of an output (checked by [`check_name`] to be a normal component).
fn name_of(path: &Path) -> &OsStr {
    path.file_name().unwrap_or_default()
}

/// What a non-regular file is, for the message of [`FilesError::NotRegular`].
fn describe(t: FileType) -> Option<&'static str> {
    match t {
        FileType::RegularFile => None,
        FileType::Symlink => Some("a symbolic link"),
        FileType::Directory => Some("a directory"),
        FileType::CharacterDevice => Some("a character device"),
        FileType::BlockDevice => Some("a block device"),
        FileType::Fifo => Some("a FIFO"),
        FileType::Socket => Some("a socket"),
        _ => Some("a file that is not a regular file"),
    }
}

/// Checks on the name and the directory: the path names a file, whose directory exists. Returns
/// the directory, open ([`dir::pinned`]: the one a check before the run opened, if any, kept
/// for later if `pin`), and the existing target's permission bits, if there is a target.
fn check_static(path: &Path, pin: bool) -> Result<(Arc<Dir>, Option<u32>), FilesError> {
    check_name(path)?;
    let dir = dir_of(path);
    let d = match dir::pinned(dir, pin) {
        Ok(d) => d,
        Err(None) => {
            return Err(FilesError::DirectoryReplaced {
                path: path.to_path_buf(),
                dir: dir.to_path_buf(),
            })
        }
        Err(Some(e)) => {
            let (path, dir) = (path.to_path_buf(), dir.to_path_buf());
            return Err(match e.kind() {
                std::io::ErrorKind::NotADirectory => FilesError::NotADirectory { path, dir },
                std::io::ErrorKind::NotFound => FilesError::DirectoryMissing { path, dir },
                _ => FilesError::NotWritable {
                    path,
                    dir,
                    cause: e,
                },
            });
        }
    };
    let mode = check_existing(path, &d)?;
    Ok((d, mode))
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
/// Returns its permission bits if it exists.
fn check_existing(path: &Path, d: &Dir) -> Result<Option<u32>, FilesError> {
    match d.stat(name_of(path)) {
        Err(e) => Err(FilesError::Write {
            path: path.to_path_buf(),
            cause: e,
        }),
        Ok(None) => Ok(None),
        Ok(Some(m)) => {
            if let Some(found) = describe(m.file_type) {
                return Err(FilesError::NotRegular {
                    path: path.to_path_buf(),
                    found,
                });
            }
            if m.mode & 0o222 == 0 {
                return Err(FilesError::ReadOnlyTarget {
                    path: path.to_path_buf(),
                });
            }
            Ok(Some(m.mode))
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

/// A temporary file of an output: its name in its directory (kept open) and its absolute path
/// (in the registry of files a signal removes).
#[derive(Debug)]
struct Temp {
    dir: Arc<Dir>,
    name: OsString,
    path: PathBuf,
}

impl Temp {
    /// Remove the file through its directory and its registry entry (`live`: the registry,
    /// locked by the caller).
    fn remove_locked(&self, live: &mut BTreeSet<PathBuf>) {
        let _ = self.dir.unlink(&self.name);
        live.remove(&self.path);
    }

    /// [`Temp::remove_locked`], taking the registry lock.
    fn remove(&self) {
        self.remove_locked(&mut signals::lock());
    }
}

/// Create a temporary file for `target` in `d`, registered for removal on a signal. The name
/// is `.NAME.<six random characters>.tmp`, created through the directory's descriptor with
/// `O_CREAT | O_EXCL | O_NOFOLLOW`, so an existing file or symbolic link at that name is never
/// opened or followed (another name is drawn). Mode: the target's (`mode`), or `0o666` less the
/// umask for a new file.
fn create_temp(target: &Path, d: &Arc<Dir>, mode: Option<u32>) -> Result<(File, Temp), FilesError> {
    let mut file = None;
    let mut live = signals::lock();
    let name = d
        .exclusive_name(name_of(target), ".tmp", |n| {
            file = Some(d.create_new(n, 0o666)?);
            Ok(())
        })
        .map_err(|e| FilesError::NotWritable {
            path: target.to_path_buf(),
            dir: d.path().to_path_buf(),
            cause: without_temp_path(e),
        })?;
    let temp = Temp {
        dir: Arc::clone(d),
        path: d.join(&name),
        name,
    };
    live.insert(temp.path.clone());
    drop(live);
    let Some(file) = file else {
        temp.remove();
        return Err(FilesError::Write {
            path: target.to_path_buf(),
            cause: std::io::Error::other("the temporary file was not created"),
        });
    };
    if let Some(m) = mode {
        // The open(2) mode went through the umask; an existing target's mode is kept exactly.
        if let Err(e) = file.set_permissions(Permissions::from_mode(m & 0o7777)) {
            temp.remove();
            return Err(FilesError::Write {
                path: target.to_path_buf(),
                cause: e,
            });
        }
    }
    Ok((file, temp))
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
    let (d, mode) = check_static(path, true)?;
    let (probe, temp) = create_temp(path, &d, mode)?;
    let uid = probe.metadata().ok().map(|m| m.uid());
    drop(probe);
    temp.remove();
    check_replaceable(path, &d, uid)
}

/// An existing target can be replaced by a rename by this process (`uid`, the owner of a file
/// it created): not another user's file in a sticky directory, not immutable or append-only
/// ([`backup::not_replaceable`]).
fn check_replaceable(path: &Path, d: &Dir, uid: Option<u32>) -> Result<(), FilesError> {
    let (Some(uid), Ok(Some(entry))) = (uid, d.stat(name_of(path))) else {
        return Ok(());
    };
    let _live = signals::lock(); // the hard-link probe is removed before a signal's cleanup
    match backup::not_replaceable(d, name_of(path), &entry, uid) {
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

enum Stage {
    Writing(BufWriter<File>),
    Done(File),
    Gone,
}

/// One output being prepared: a temporary file next to its target, written through [`Write`]
/// (buffered). Obtained from [`OutputSet::create`]; it stays in the set, which commits or
/// removes it. Dropping the set removes the temporary file.
pub struct PreparedFile {
    target: PathBuf,
    temp: Temp,
    stage: Stage,
}

impl PreparedFile {
    /// The output path this file will replace when committed.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The temporary file written now (`DIR/.NAME.<six random characters>.tmp`, `DIR` made
    /// absolute).
    pub fn temp_path(&self) -> &Path {
        &self.temp.path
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
        let file = match w.into_inner() {
            Ok(f) => f,
            Err(e) => {
                self.temp.remove();
                return Err(err(e.into_error()));
            }
        };
        if let Err(e) = file.sync_all() {
            self.temp.remove();
            return Err(err(e));
        }
        self.stage = Stage::Done(file);
        Ok(())
    }

    /// Close the file; true if its temporary file still exists (not yet renamed or removed).
    fn take(&mut self) -> Option<File> {
        match std::mem::replace(&mut self.stage, Stage::Gone) {
            Stage::Done(f) => Some(f),
            Stage::Writing(w) => Some(w.into_parts().0),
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
        if self.take().is_some() {
            self.temp.remove();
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

impl Drop for OutputSet {
    /// The directories opened by the checks before the run are released once the set that
    /// used them is committed or dropped.
    fn drop(&mut self) {
        for f in &self.files {
            dir::release(dir_of(&f.target));
        }
    }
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
        let (d, mode) = check_static(path, false)?;
        if !self.seen.insert(identity(path)) {
            return Err(FilesError::DuplicateTarget {
                path: path.to_path_buf(),
            });
        }
        let (file, temp) = create_temp(path, &d, mode)?;
        let at = self.files.len();
        self.files.push(PreparedFile {
            target: path.to_path_buf(),
            temp,
            stage: Stage::Writing(BufWriter::with_capacity(1 << 16, file)),
        });
        Ok(&mut self.files[at])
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
            check_existing(&f.target, &f.temp.dir)?;
        }
        // Taken out of the PreparedFiles: from here on, they drop without touching the registry.
        let mut uid = None;
        let mut pending: Vec<(PathBuf, Temp)> = Vec::with_capacity(self.files.len());
        for f in &mut self.files {
            if let Some(file) = f.take() {
                uid = uid.or_else(|| file.metadata().ok().map(|m| m.uid()));
                let temp = Temp {
                    dir: Arc::clone(&f.temp.dir),
                    name: f.temp.name.clone(),
                    path: f.temp.path.clone(),
                };
                pending.push((f.target.clone(), temp));
            }
        }
        let mut live = signals::lock();
        let backups = match keep_aside(&pending, &mut live, uid) {
            Ok(b) => b,
            Err(e) => {
                for (_, temp) in &pending {
                    temp.remove_locked(&mut live);
                }
                return Err(e);
            }
        };
        let mut done: Vec<Backup> = Vec::with_capacity(pending.len());
        let mut iter = pending.into_iter().zip(backups);
        while let Some(((target, temp), backup)) = iter.next() {
            before_rename(&target);
            match temp.dir.rename(&temp.name, name_of(&target)) {
                Ok(()) => {
                    live.remove(&temp.path);
                    done.push(backup);
                }
                Err(e) => {
                    temp.remove_locked(&mut live);
                    forget_aside(&mut live, &backup);
                    let mut not_committed = Vec::new();
                    for ((t, rest), b) in iter {
                        rest.remove_locked(&mut live);
                        forget_aside(&mut live, &b);
                        not_committed.push(t);
                    }
                    return Err(roll_back(&mut live, target, e, done, not_committed));
                }
            }
        }
        let committed: Vec<PathBuf> = done.iter().map(|b| b.target.clone()).collect();
        let mut dirs: Vec<Arc<Dir>> = Vec::new();
        for b in done {
            forget_aside(&mut live, &b);
            if !dirs.iter().any(|d| Arc::ptr_eq(d, b.dir())) {
                dirs.push(Arc::clone(b.dir()));
            }
        }
        drop(live);
        // Durability of the renames: best effort (the contents were fsynced before).
        for d in dirs {
            let _ = d.sync();
        }
        Ok(committed)
    }
}

/// Before the first rename: every target's directory still the one checked (its path not
/// leading to another directory by now: [`FilesError::DirectoryReplaced`]), every target
/// replaceable by this process (`uid`), and every old file kept aside (registered in `live`, so
/// that nothing is left if the process is signalled later).
fn keep_aside(
    pending: &[(PathBuf, Temp)],
    live: &mut BTreeSet<PathBuf>,
    uid: Option<u32>,
) -> Result<Vec<Backup>, FilesError> {
    let mut backups: Vec<Backup> = Vec::with_capacity(pending.len());
    let fail = |live: &mut BTreeSet<PathBuf>, backups: Vec<Backup>, e| {
        for b in &backups {
            forget_aside(live, b);
        }
        Err(e)
    };
    for (target, temp) in pending {
        if !temp.dir.still_at_path() {
            let e = FilesError::DirectoryReplaced {
                path: target.clone(),
                dir: temp.dir.path().to_path_buf(),
            };
            return fail(live, backups, e);
        }
    }
    for (target, temp) in pending {
        let (d, name) = (&temp.dir, name_of(target));
        if let (Some(uid), Ok(Some(entry))) = (uid, d.stat(name)) {
            if let Some(reason) = backup::not_replaceable(d, name, &entry, uid) {
                let e = FilesError::NotReplaceable {
                    path: target.clone(),
                    reason,
                };
                return fail(live, backups, e);
            }
        }
        match Backup::take(target, d, name) {
            Ok(b) => {
                if let Some(p) = b.aside() {
                    live.insert(p);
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
        live.remove(&p);
    }
    b.forget();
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
            live.remove(&p);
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
