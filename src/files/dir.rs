//! [`Dir`]: the directory of an output, opened once when it is first checked and used through
//! its descriptor from then on (`openat`, `linkat`, `renameat`, `unlinkat` from `rustix`), so
//! that a component of the path replaced during the run (a directory swapped for a symbolic
//! link to another one) cannot redirect the temporary file, the old file kept aside or the
//! rename (`docs/files.md`, "Directories").
//!
//! The directories checked before the run are kept open in a process-wide table keyed by the
//! directory's path as given ([`pinned`]); an [`super::OutputSet`] takes its directories from
//! there, so the directory it writes in is the one that was checked, and refuses (bad input) if
//! the path names another directory by then. The set releases the entries it used when it is
//! committed or dropped.

use std::collections::BTreeMap;
use std::ffi::{OsStr, OsString};
use std::fs::File;
use std::io;
use std::os::fd::OwnedFd;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use rustix::fs::{self as rfs, AtFlags, FileType, Mode, OFlags};

/// The directories opened by the checks before the run, by their path as given.
static PINNED: Mutex<BTreeMap<PathBuf, Arc<Dir>>> = Mutex::new(BTreeMap::new());

/// What the system says about a file named in a [`Dir`] (not followed if a symbolic link).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Entry {
    /// Its type.
    pub(crate) file_type: FileType,
    /// Its permission bits (`st_mode & 0o7777`).
    pub(crate) mode: u32,
    /// Its owner.
    pub(crate) uid: u32,
}

/// An open directory and the identity (device, inode) it had when opened.
#[derive(Debug)]
pub(crate) struct Dir {
    fd: OwnedFd,
    path: PathBuf,
    absolute: PathBuf,
    id: (u64, u64),
}

impl Dir {
    /// Open `path` as a directory (`O_PATH | O_DIRECTORY`: no read permission is needed, as for
    /// creating a file in it; a symbolic link among its components is followed now, as the
    /// user's own path, and never again).
    pub(crate) fn open(path: &Path) -> io::Result<Dir> {
        let fd = rfs::open(
            path,
            OFlags::PATH | OFlags::DIRECTORY | OFlags::CLOEXEC,
            Mode::empty(),
        )?;
        let st = rfs::fstat(&fd)?;
        let absolute = if path.is_absolute() {
            path.to_path_buf()
        } else {
            std::env::current_dir()?.join(path)
        };
        Ok(Dir {
            fd,
            path: path.to_path_buf(),
            absolute,
            id: identity(&st),
        })
    }

    /// The directory's path as given.
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// The absolute path of `name` in this directory as it was when opened (for the registry of
    /// files a signal removes and for messages).
    pub(crate) fn join(&self, name: &OsStr) -> PathBuf {
        self.absolute.join(name)
    }

    /// True if the directory's path still leads to this directory (not to another one put
    /// there since it was opened).
    pub(crate) fn still_at_path(&self) -> bool {
        rfs::stat(&self.path).is_ok_and(|st| identity(&st) == self.id)
    }

    /// The directory's own permission bits and owner.
    pub(crate) fn own(&self) -> io::Result<Entry> {
        Ok(entry(&rfs::fstat(&self.fd)?))
    }

    /// `name` in this directory, not followed: `None` if there is nothing by that name.
    pub(crate) fn stat(&self, name: &OsStr) -> io::Result<Option<Entry>> {
        match rfs::statat(&self.fd, name, AtFlags::SYMLINK_NOFOLLOW) {
            Ok(st) => Ok(Some(entry(&st))),
            Err(rustix::io::Errno::NOENT) => Ok(None),
            Err(e) => Err(e.into()),
        }
    }

    /// Create `name` exclusively (`O_CREAT | O_EXCL | O_NOFOLLOW`: an existing name, a symbolic
    /// link included, fails with `AlreadyExists`), for writing, with `mode` less the umask.
    pub(crate) fn create_new(&self, name: &OsStr, mode: u32) -> io::Result<File> {
        let flags =
            OFlags::WRONLY | OFlags::CREATE | OFlags::EXCL | OFlags::NOFOLLOW | OFlags::CLOEXEC;
        Ok(rfs::openat(&self.fd, name, flags, Mode::from_raw_mode(mode))?.into())
    }

    /// Open `name` for reading, not following a symbolic link.
    pub(crate) fn open_read(&self, name: &OsStr) -> io::Result<File> {
        let flags = OFlags::RDONLY | OFlags::NOFOLLOW | OFlags::CLOEXEC;
        Ok(rfs::openat(&self.fd, name, flags, Mode::empty())?.into())
    }

    /// A hard link `to` of `from`, both in this directory (`linkat`, `to` must not exist).
    pub(crate) fn link(&self, from: &OsStr, to: &OsStr) -> io::Result<()> {
        Ok(rfs::linkat(&self.fd, from, &self.fd, to, AtFlags::empty())?)
    }

    /// Rename `from` onto `to`, both in this directory (`renameat`).
    pub(crate) fn rename(&self, from: &OsStr, to: &OsStr) -> io::Result<()> {
        Ok(rfs::renameat(&self.fd, from, &self.fd, to)?)
    }

    /// Remove `name` from this directory (`unlinkat`).
    pub(crate) fn unlink(&self, name: &OsStr) -> io::Result<()> {
        Ok(rfs::unlinkat(&self.fd, name, AtFlags::empty())?)
    }

    /// `fsync` the directory (the durability of renames in it), through a readable descriptor
    /// of it opened relative to this one (an `O_PATH` descriptor cannot be synced).
    pub(crate) fn sync(&self) -> io::Result<()> {
        let flags = OFlags::RDONLY | OFlags::DIRECTORY | OFlags::CLOEXEC;
        let fd = rfs::openat(&self.fd, ".", flags, Mode::empty())?;
        Ok(rfs::fsync(&fd)?)
    }

    /// A new name `.TARGET.<six random characters>SUFFIX` made by `make` (which must fail with
    /// `AlreadyExists` on an existing name: another name is then drawn). `tempfile` draws the
    /// names; `make` creates the file through this directory's descriptor.
    pub(crate) fn exclusive_name<F>(
        &self,
        target: &OsStr,
        suffix: &str,
        mut make: F,
    ) -> io::Result<OsString>
    where
        F: FnMut(&OsStr) -> io::Result<()>,
    {
        let prefix = format!(".{}.", target.to_string_lossy());
        let made = tempfile::Builder::new()
            .prefix(&prefix)
            .suffix(suffix)
            .rand_bytes(6)
            .disable_cleanup(true)
            .make_in(&self.absolute, |p| make(p.file_name().unwrap_or_default()))?;
        let path = made.into_temp_path();
        Ok(path.file_name().unwrap_or_default().to_os_string())
    }
}

/// A directory's (device, inode).
#[allow(clippy::useless_conversion)] // `st_dev` / `st_ino` are not `u64` on every target
fn identity(st: &rfs::Stat) -> (u64, u64) {
    (u64::from(st.st_dev), u64::from(st.st_ino))
}

fn entry(st: &rfs::Stat) -> Entry {
    Entry {
        file_type: FileType::from_raw_mode(st.st_mode),
        mode: st.st_mode & 0o7777,
        uid: st.st_uid,
    }
}

/// The directory `path`: the one opened by an earlier check if there is one (refused if the
/// path leads elsewhere by now: `Err(None)`), else opened now and, if `pin`, kept for later.
pub(crate) fn pinned(path: &Path, pin: bool) -> Result<Arc<Dir>, Option<io::Error>> {
    let mut table = PINNED.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(d) = table.get(path) {
        return if d.still_at_path() {
            Ok(Arc::clone(d))
        } else {
            Err(None)
        };
    }
    let d = Arc::new(Dir::open(path).map_err(Some)?);
    if pin {
        table.insert(path.to_path_buf(), Arc::clone(&d));
    }
    Ok(d)
}

/// Forget the directory `path` opened by a check (once the set that used it is done).
pub(crate) fn release(path: &Path) {
    PINNED
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .remove(path);
}
