//! A process-wide cancellation request for a long computation, and the progress it has made,
//! for an embedding (the Python module) that runs a task on a worker thread and waits for it.
//!
//! The long loops call [`point`] where they already report progress: every forcing period of
//! [`crate::simulation::run`], every tick of [`crate::files::progress`] (the continuation, the
//! wear integration, the census and the random batches report there), and every point of the
//! parallel sweeps (`sweep`, `classify`, `calibrate`, the census, the basin, the random study,
//! the trajectory bundle). [`point`] is one relaxed atomic load when no cancel is requested;
//! when one is, it unwinds the computation with the payload [`Interrupted`] (by
//! `std::panic::resume_unwind`, which runs no panic hook and prints nothing; rayon carries it
//! from its worker threads to the caller), and [`catch`] around the task turns that into
//! [`crate::Error::Interrupted`]. The command line never requests a cancel (it exits 130 on
//! SIGINT through its own handler), so nothing here changes what it computes or prints.
//!
//! The progress ticks also store the units done and the units in all
//! ([`progress`]), read by the waiting thread of an embedding to call its own progress
//! callback.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);
static DONE: AtomicU64 = AtomicU64::new(0);
static TOTAL: AtomicU64 = AtomicU64::new(0);

/// The computation was cancelled by [`request`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("interrupted: the computation was cancelled")]
pub struct Interrupted;

/// Ask the running computation to stop at its next [`point`] (from any thread).
pub fn request() {
    REQUESTED.store(true, Ordering::Relaxed);
}

/// Whether a cancel is requested and not yet [`reset`].
pub fn is_requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// Withdraw the request, and zero the progress, so that the next computation runs to its end.
pub fn reset() {
    REQUESTED.store(false, Ordering::Relaxed);
    DONE.store(0, Ordering::Relaxed);
    TOTAL.store(0, Ordering::Relaxed);
}

/// Resets the request when made and when dropped: a task run under a guard is not cancelled
/// by a request made before it began, and leaves none behind.
#[must_use = "the request is reset when the guard is dropped"]
pub struct Guard(());

impl Guard {
    /// [`reset`] now and when dropped.
    pub fn new() -> Guard {
        reset();
        Guard(())
    }
}

impl Default for Guard {
    fn default() -> Guard {
        Guard::new()
    }
}

impl Drop for Guard {
    fn drop(&mut self) {
        reset();
    }
}

/// A cancellation point: returns at once unless a cancel is requested, then unwinds with the
/// payload [`Interrupted`] (caught by [`catch`]).
#[inline]
pub fn point() {
    if is_requested() {
        std::panic::resume_unwind(Box::new(Interrupted));
    }
}

/// Run `f`; a cancel ([`point`] unwinding) becomes `Err(Interrupted)`. Any other panic goes on
/// unwinding.
///
/// # Errors
/// [`Interrupted`] when the computation was cancelled.
pub fn catch<T>(f: impl FnOnce() -> T) -> Result<T, Interrupted> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(v) => Ok(v),
        Err(p) if p.is::<Interrupted>() => Err(Interrupted),
        Err(p) => std::panic::resume_unwind(p),
    }
}

/// Record the progress of the running computation: `done` units of `total` (a progress tick;
/// [`point`] too).
pub fn tick(done: u64, total: u64) {
    DONE.store(done, Ordering::Relaxed);
    TOTAL.store(total, Ordering::Relaxed);
    point();
}

/// The last recorded progress `(done, total)`; `(0, 0)` before the first tick after a
/// [`reset`].
pub fn progress() -> (u64, u64) {
    (DONE.load(Ordering::Relaxed), TOTAL.load(Ordering::Relaxed))
}
