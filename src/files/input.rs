//! [`read_capped`]: input files read with a size cap.

use std::io::Read;
use std::path::Path;

use super::FilesError;

/// Cap of a scene file, 1 MiB. The largest scene in `validation/` is 1.5 KB
/// (`validation/paper/fig07a.json`, with a 10-dof initial state); a scene is a model
/// (at most a few hundred bytes) and one task, whose longest lists (calibration candidates,
/// `omegas`) would need tens of thousands of entries to reach this.
pub const SCENE_MAX_BYTES: u64 = 1 << 20;

/// Cap of an initial-state file (`--initial`, `--from-orbit`, a scene's `initial`), 64 MiB. The
/// state itself is at most 2 x 514 numbers (256 elements, two degrees of freedom per node),
/// about 26 KB; but a whole `simulate --json` document is accepted as initial state, and it holds
/// every contact switch: 346 bytes per forcing period at omega = 6.3 (measured, 1000 periods),
/// so 64 MiB takes the document of about 190 000 periods.
pub const STATE_MAX_BYTES: u64 = 64 << 20;

/// Cap of a data document read back (`merge` shards), 256 MiB: one diagram point is about 25
/// bytes of JSON, so this holds about 10 million points; it must be at least what the diagram
/// command may write with its point cap.
pub const DOCUMENT_MAX_BYTES: u64 = 256 << 20;

const BOM: &[u8] = b"\xEF\xBB\xBF";

/// Read the text file `path`, at most `max_bytes` bytes of it, so that `/dev/zero`,
/// `/dev/urandom` or a huge file cannot take the memory: reading stops at `max_bytes + 1` bytes.
/// A leading UTF-8 byte-order mark is dropped. `what` names the file in messages ("scene file",
/// "--initial file").
///
/// # Errors
/// [`FilesError::Read`] if the file cannot be opened or read (a directory, a missing file),
/// [`FilesError::TooLarge`] past the cap, [`FilesError::InvalidUtf8`] with the offset of the
/// first invalid byte.
pub fn read_capped(
    path: impl AsRef<Path>,
    max_bytes: u64,
    what: &str,
) -> Result<String, FilesError> {
    let path = path.as_ref();
    let read_err = |cause| FilesError::Read {
        path: path.to_path_buf(),
        what: what.to_string(),
        cause,
    };
    let f = std::fs::File::open(path).map_err(read_err)?;
    let mut buf = Vec::new();
    f.take(max_bytes.saturating_add(1))
        .read_to_end(&mut buf)
        .map_err(read_err)?;
    if buf.len() as u64 > max_bytes {
        return Err(FilesError::TooLarge {
            path: path.to_path_buf(),
            what: what.to_string(),
            max_bytes,
        });
    }
    let skip = if buf.starts_with(BOM) { BOM.len() } else { 0 };
    if skip > 0 {
        buf.drain(..skip);
    }
    String::from_utf8(buf).map_err(|e| FilesError::InvalidUtf8 {
        path: path.to_path_buf(),
        what: what.to_string(),
        offset: skip + e.utf8_error().valid_up_to(),
    })
}
