//! The old files of a commit kept aside until every rename succeeded: each existing target is
//! hard-linked (or, where the file system has no hard links, copied) to
//! `DIR/.NAME.<six random characters>.bak` before the first rename, renamed back if a later
//! rename fails, and removed once all renames succeeded (`docs/files.md`, "Commit").

use std::fs::{Metadata, OpenOptions};
use std::io::ErrorKind;
use std::os::unix::fs::{MetadataExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};

use tempfile::TempPath;

use super::FilesError;

/// `link(2)`'s `EPERM`: the old file is immutable or append-only (`chattr +i` / `+a`), or (for
/// a user who owns neither it nor has `CAP_FOWNER`) hard links to it are protected.
const EPERM: i32 = 1;
/// `link(2)`'s `EXDEV` / `EMLINK` / `ENOTSUP`-like failures: the file system cannot link.
fn cannot_link_here(e: &std::io::Error) -> bool {
    matches!(e.raw_os_error(), Some(18 | 31 | 95))
}

/// Why an existing target cannot be replaced by a rename, found before any rename: `None` if it
/// can. `my_uid` is the owner of a file this process just created (its file-system uid).
///
/// - in a sticky directory (`/tmp`), only the target's owner, the directory's owner and root may
///   rename over it;
/// - an immutable or append-only file (`chattr +i` / `+a`) cannot be replaced by anyone: a hard
///   link to it fails with `EPERM` for its owner and for root, which is how it is recognised.
pub(crate) fn not_replaceable(
    target: &Path,
    dir: &Path,
    target_meta: &Metadata,
    my_uid: u32,
) -> Option<&'static str> {
    if my_uid != 0 && target_meta.uid() != my_uid {
        if let Ok(d) = std::fs::metadata(dir) {
            if d.permissions().mode() & 0o1000 != 0 && d.uid() != my_uid {
                return Some(
                    "it belongs to another user in a sticky directory (only its owner may replace it)",
                );
            }
        }
    }
    if my_uid == 0 || target_meta.uid() == my_uid {
        match link_aside(target, dir) {
            Ok(probe) => drop(probe),
            Err(e) if e.raw_os_error() == Some(EPERM) => {
                return Some("it is immutable or append-only (lsattr shows `i` or `a`)")
            }
            Err(_) => {}
        }
    }
    None
}

/// A new exclusive name `DIR/.NAME.<six random characters>.bak` made by `make` (which must fail
/// with `AlreadyExists` on an existing name: another name is then drawn).
fn aside_name<F>(target: &Path, dir: &Path, make: F) -> std::io::Result<TempPath>
where
    F: FnMut(&Path) -> std::io::Result<()>,
{
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let prefix = format!(".{name}.");
    tempfile::Builder::new()
        .prefix(&prefix)
        .suffix(".bak")
        .rand_bytes(6)
        .make_in(dir, make)
        .map(tempfile::NamedTempFile::into_temp_path)
}

/// A hard link to `target` under a new exclusive name in `dir` (removed when dropped).
fn link_aside(target: &Path, dir: &Path) -> std::io::Result<TempPath> {
    aside_name(target, dir, |p| std::fs::hard_link(target, p))
}

/// A copy of `target` (contents and mode) under a new exclusive name in `dir`, opened with
/// `O_CREAT | O_EXCL` so that nothing planted at the name is followed.
fn copy_aside(target: &Path, dir: &Path) -> std::io::Result<TempPath> {
    let mode = std::fs::symlink_metadata(target)?.permissions().mode() & 0o7777;
    aside_name(target, dir, |p| {
        let mut src = std::fs::File::open(target)?;
        let mut dst = OpenOptions::new()
            .write(true)
            .create_new(true)
            .mode(0o600)
            .open(p)?;
        let copied = std::io::copy(&mut src, &mut dst).and_then(|_| {
            dst.set_permissions(std::fs::Permissions::from_mode(mode))?;
            dst.sync_all()
        });
        if let Err(e) = copied {
            let _ = std::fs::remove_file(p);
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

/// The old file of one target kept aside during a commit (`None`: there was no old file).
pub(crate) struct Backup {
    /// The target.
    pub(crate) target: PathBuf,
    /// Its old file under the aside name, if it had one.
    pub(crate) old: Option<TempPath>,
}

impl Backup {
    /// Keep `target`'s old file aside (a hard link, else a copy), if there is one.
    ///
    /// # Errors
    /// [`FilesError::Write`] naming the target if neither can be made.
    pub(crate) fn take(target: &Path, dir: &Path) -> Result<Backup, FilesError> {
        let err = |cause| FilesError::Write {
            path: target.to_path_buf(),
            cause: std::io::Error::other(format!(
                "cannot keep the old file aside before replacing it: {cause}"
            )),
        };
        let old = match std::fs::symlink_metadata(target) {
            Err(e) if e.kind() == ErrorKind::NotFound => None,
            Err(e) => return Err(err(e)),
            Ok(_) => Some(match link_aside(target, dir) {
                Ok(p) => p,
                Err(e) if e.raw_os_error() == Some(EPERM) || cannot_link_here(&e) => {
                    copy_aside(target, dir).map_err(err)?
                }
                Err(e) => return Err(err(e)),
            }),
        };
        Ok(Backup {
            target: target.to_path_buf(),
            old,
        })
    }

    /// The aside name, if there is an old file (for the registry of files a signal removes).
    pub(crate) fn aside(&self) -> Option<&Path> {
        self.old.as_deref()
    }

    /// Put the old file back (or remove the new one if there was none).
    ///
    /// # Errors
    /// The system's error, naming the aside file, which is then left in place so that the old
    /// contents survive.
    pub(crate) fn restore(self) -> std::io::Result<()> {
        match self.old {
            Some(p) => p.persist(&self.target).map_err(|e| {
                let kept = e
                    .path
                    .keep()
                    .map_or_else(|_| "?".to_string(), |k| k.display().to_string());
                std::io::Error::new(
                    e.error.kind(),
                    format!(
                        "{}: cannot put the old file back (kept as {kept}): {}",
                        self.target.display(),
                        e.error
                    ),
                )
            }),
            None => match std::fs::remove_file(&self.target) {
                Err(e) if e.kind() != ErrorKind::NotFound => Err(e),
                _ => Ok(()),
            },
        }
    }
}
