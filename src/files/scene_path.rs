//! [`resolve_scene_path`]: output paths named inside a scene file.

use std::path::{Component, Path, PathBuf};

use super::FilesError;

/// Resolve the output path `value`, written in field `field` (`task.csv`, `task.svg`, ...) of
/// the scene file `scene_file`, relative to the scene file's directory, so that a scene runs the
/// same from any working directory and writes next to itself.
///
/// Unless `allow_outside` is set, the path must stay inside that directory: an absolute path, a
/// path with a `..` component, or one whose existing directories lead out of the scene's
/// directory through a symbolic link is refused. With `allow_outside`, an absolute path is taken
/// as it is and a relative one is still joined to the scene's directory.
///
/// Paths given on the command line (`--csv`, `--out`, ...) are the user's own and are not passed
/// through this function.
///
/// # Errors
/// [`FilesError::OutsideSceneDir`] naming `field` (bad input), [`FilesError::InvalidPath`] for an
/// empty path.
pub fn resolve_scene_path(
    scene_file: impl AsRef<Path>,
    value: impl AsRef<Path>,
    field: &str,
    allow_outside: bool,
) -> Result<PathBuf, FilesError> {
    let value = value.as_ref();
    let base = scene_base(scene_file.as_ref());
    if value.as_os_str().is_empty() {
        return Err(FilesError::InvalidPath {
            path: value.to_path_buf(),
            reason: "the path is empty",
        });
    }
    let outside = |reason| FilesError::OutsideSceneDir {
        field: field.to_string(),
        path: value.to_path_buf(),
        scene_dir: base.clone(),
        reason,
    };
    if allow_outside {
        return Ok(if value.is_absolute() {
            value.to_path_buf()
        } else {
            base.join(value)
        });
    }
    for c in value.components() {
        match c {
            Component::Normal(_) | Component::CurDir => {}
            Component::ParentDir => return Err(outside("it has a `..` component")),
            Component::RootDir | Component::Prefix(_) => return Err(outside("it is absolute")),
        }
    }
    let joined = base.join(value);
    // Symbolic links among the existing directories: the deepest existing ancestor of the
    // output must resolve inside the scene's directory.
    if let Ok(root) = std::fs::canonicalize(&base) {
        let mut anc = joined.parent();
        while let Some(a) = anc {
            if let Ok(real) = std::fs::canonicalize(a) {
                if !real.starts_with(&root) {
                    return Err(outside("a symbolic link on the way leads out of it"));
                }
                break;
            }
            anc = a.parent();
        }
    }
    Ok(joined)
}

/// The directory a scene's relative output paths are resolved in: the scene file's own
/// directory; for a scene named by a descriptor (`/dev/stdin`, `/dev/fd/N`, `/proc/self/fd/N`)
/// on a regular file, that file's directory; for a scene that is not a regular
/// file (`/dev/stdin` on a pipe or a terminal, a FIFO, a device), which has no directory of its
/// own, the working directory (`run /dev/stdin` with `"csv": "x.csv"` wrote `/dev/x.csv`).
fn scene_base(scene_file: &Path) -> PathBuf {
    let parent = |p: &Path| match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    match std::fs::metadata(scene_file) {
        Ok(m) if !m.is_file() => PathBuf::from("."),
        Ok(_) if scene_file.starts_with("/dev") || scene_file.starts_with("/proc") => {
            std::fs::canonicalize(scene_file).map_or_else(|_| parent(scene_file), |c| parent(&c))
        }
        _ => parent(scene_file),
    }
}
