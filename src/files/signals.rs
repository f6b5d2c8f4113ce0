//! The process-wide registry of live temporary files and the SIGINT/SIGTERM/SIGHUP handler that
//! removes them.
//!
//! The handler is a `signal-hook` iterator thread, not code in the signal handler itself:
//! removing files and taking a lock are not async-signal-safe, while the thread may do both.
//! The registry lock orders the thread against the main thread: a temporary file is created and
//! registered under the lock (so a signal sees it, or it does not exist yet), and the renames of a
//! commit run under the lock (so a signal during a commit waits for the last rename, and then the
//! run ends with all new files in place). `ctrlc` was not chosen: its handler is not told which
//! signal arrived, so the exit code could not be 128 + the signal number.

use std::collections::BTreeSet;
use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard, OnceLock};

use super::FilesError;

static LIVE: Mutex<BTreeSet<PathBuf>> = Mutex::new(BTreeSet::new());
static INSTALLED: OnceLock<Result<(), String>> = OnceLock::new();

/// Lock the registry; a poisoned lock (a panic while it was held) is taken as it is, since the
/// set of paths stays meaningful.
pub(crate) fn lock() -> MutexGuard<'static, BTreeSet<PathBuf>> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// The temporary files this process has created and not yet renamed or removed (for tests and
/// diagnostics).
pub fn live_temp_files() -> Vec<PathBuf> {
    lock().iter().cloned().collect()
}

/// Install, once per process, the handler of SIGINT, SIGTERM and SIGHUP: it removes every live
/// temporary file of every [`super::OutputSet`] and exits with status 128 + the signal number
/// (130, 143, 129). Later calls do nothing. [`super::OutputSet::new`] calls it.
///
/// A signal that arrives while a commit renames its files waits for the last rename (all new
/// files are then in place, the status is still 128 + the signal number). SIGKILL cannot be
/// handled: after it, temporary files `.NAME.<six random characters>.tmp` may remain next to the outputs.
///
/// # Errors
/// [`FilesError::Signal`] if the handler cannot be registered.
pub fn install_signal_cleanup() -> Result<(), FilesError> {
    let r = INSTALLED.get_or_init(|| {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])
            .map_err(|e| e.to_string())?;
        std::thread::Builder::new()
            .name("vibroimpact-signals".into())
            .spawn(move || {
                if let Some(sig) = signals.forever().next() {
                    // Held until exit: no temporary file is created or renamed after this point.
                    let live = lock();
                    for p in live.iter() {
                        let _ = std::fs::remove_file(p);
                    }
                    std::process::exit(128 + sig);
                }
            })
            .map(|_| ())
            .map_err(|e| e.to_string())
    });
    r.clone().map_err(|m| FilesError::Signal {
        cause: std::io::Error::other(m),
    })
}
