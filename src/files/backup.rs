//! The old files of a commit kept aside until every rename succeeded: each existing target is
//! hard-linked (or, where the file system has no hard links, copied) to
//! `DIR/.NAME.<six random characters>.bak` before the first rename, renamed back if a later
//! rename fails, and removed once all renames succeeded (`docs/files.md`, "Commit"). Every
//! operation goes through the descriptor of the target's directory ([`Dir`]).

use std::ffi::{OsStr, OsString};
use std::io::ErrorKind;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::dir::{Dir, Entry};
use super::FilesError;

/// `link(2)`'s `EPERM`: the old file is immutable or append-only (`chattr +i` / `+a`), or (for
/// a user who owns neither it nor has `CAP_FOWNER`) hard links to it are protected.
const EPERM: i32 = 1;
/// `link(2)`'s `EXDEV` / `EMLINK` / `ENOTSUP`-like failures: the file system cannot link.
fn cannot_link_here(e: &std::io::Error) -> bool {
    matches!(e.raw_os_error(), Some(18 | 31 | 95))
}

/// Why an existing target `name` in `dir` cannot be replaced by a rename, found before any
/// rename: `None` if it can. `my_uid` is the owner of a file this process just created (its
/// file-system uid).
///
/// - in a sticky directory (`/tmp`), only the target's owner, the directory's owner and root may
///   rename over it;
/// - an immutable or append-only file (`chattr +i` / `+a`) cannot be replaced by anyone: a hard
///   link to it fails with `EPERM` for its owner and for root, which is how it is recognised.
pub(crate) fn not_replaceable(
    dir: &Dir,
    name: &OsStr,
    target: &Entry,
    my_uid: u32,
) -> Option<&'static str> {
    if my_uid != 0 && target.uid != my_uid {
        if let Ok(d) = dir.own() {
            if d.mode & 0o1000 != 0 && d.uid != my_uid {
                return Some(
                    "it belongs to another user in a sticky directory (only its owner may replace it)",
                );
            }
        }
    }
    if my_uid == 0 || target.uid == my_uid {
        match link_aside(dir, name) {
            Ok(probe) => {
                let _ = dir.unlink(&probe);
            }
            Err(e) if e.raw_os_error() == Some(EPERM) => {
                return Some("it is immutable or append-only (lsattr shows `i` or `a`)")
            }
            Err(_) => {}
        }
    }
    None
}

/// A hard link to `name` under a new exclusive name in `dir`.
fn link_aside(dir: &Dir, name: &OsStr) -> std::io::Result<OsString> {
    dir.exclusive_name(name, ".bak", |p| dir.link(name, p))
}

/// A copy of `name` (contents and mode) under a new exclusive name in `dir`, created with
/// `O_CREAT | O_EXCL | O_NOFOLLOW` so that nothing planted at the name is followed.
fn copy_aside(dir: &Dir, name: &OsStr) -> std::io::Result<OsString> {
    let mode = dir
        .stat(name)?
        .ok_or_else(|| std::io::Error::from(ErrorKind::NotFound))?
        .mode;
    dir.exclusive_name(name, ".bak", |p| {
        let mut src = dir.open_read(name)?;
        let mut dst = dir.create_new(p, 0o600)?;
        let copied = std::io::copy(&mut src, &mut dst).and_then(|_| {
            use std::os::unix::fs::PermissionsExt;
            dst.set_permissions(std::fs::Permissions::from_mode(mode))?;
            dst.sync_all()
        });
        if let Err(e) = copied {
            let _ = dir.unlink(p);
            // Not `AlreadyExists`: that would make tempfile draw another name.
            return Err(std::io::Error::new(
                if e.kind() == ErrorKind::AlreadyExists {
                    ErrorKind::Other
                } else {
                    e.kind()
                },
                e,
            ));
        }
        Ok(())
    })
}

/// The old file of one target kept aside during a commit (`old` is `None`: there was no old
/// file).
pub(crate) struct Backup {
    /// The target.
    pub(crate) target: PathBuf,
    dir: Arc<Dir>,
    name: OsString,
    old: Option<OsString>,
}

impl Backup {
    /// Keep the old file `name` of `target` in `dir` aside (a hard link, else a copy), if there
    /// is one.
    ///
    /// # Errors
    /// [`FilesError::Write`] naming the target if neither can be made.
    pub(crate) fn take(target: &Path, dir: &Arc<Dir>, name: &OsStr) -> Result<Backup, FilesError> {
        let err = |cause| FilesError::Write {
            path: target.to_path_buf(),
            cause: std::io::Error::other(format!(
                "cannot keep the old file aside before replacing it: {cause}"
            )),
        };
        let old = match dir.stat(name) {
            Err(e) => return Err(err(e)),
            Ok(None) => None,
            Ok(Some(_)) => Some(match link_aside(dir, name) {
                Ok(p) => p,
                Err(e) if e.raw_os_error() == Some(EPERM) || cannot_link_here(&e) => {
                    copy_aside(dir, name).map_err(err)?
                }
                Err(e) => return Err(err(e)),
            }),
        };
        Ok(Backup {
            target: target.to_path_buf(),
            dir: Arc::clone(dir),
            name: name.to_os_string(),
            old,
        })
    }

    /// The aside file's absolute path, if there is an old file (for the registry of files a
    /// signal removes).
    pub(crate) fn aside(&self) -> Option<PathBuf> {
        self.old.as_deref().map(|n| self.dir.join(n))
    }

    /// The directory of the target.
    pub(crate) fn dir(&self) -> &Arc<Dir> {
        &self.dir
    }

    /// Remove the old file kept aside (the target holds the file or its successor).
    pub(crate) fn forget(&self) {
        if let Some(n) = &self.old {
            let _ = self.dir.unlink(n);
        }
    }

    /// Put the old file back (or remove the new one if there was none).
    ///
    /// # Errors
    /// The system's error, naming the aside file, which is then left in place so that the old
    /// contents survive.
    pub(crate) fn restore(self) -> std::io::Result<()> {
        match &self.old {
            Some(n) => self.dir.rename(n, &self.name).map_err(|e| {
                std::io::Error::new(
                    e.kind(),
                    format!(
                        "{}: cannot put the old file back (kept as {}): {e}",
                        self.target.display(),
                        self.dir.join(n).display()
                    ),
                )
            }),
            None => match self.dir.unlink(&self.name) {
                Err(e) if e.kind() != ErrorKind::NotFound => Err(e),
                _ => Ok(()),
            },
        }
    }
}
