//! Progress of a long run on stderr: an indicatif bar with the elapsed time and an
//! estimate of the time left, drawn only when stderr is a terminal and `--quiet` is not given.
//!
//! A command that knows its own loop (`simulate`: forcing periods) sets the position of its
//! [`Progress`] directly. An engine that runs inside the library (the continuation's branch
//! follower, the wear integration) reports the fraction of its range done with [`report`]; that
//! is a no-op (one uncontended mutex) unless a [`Progress`] made by [`Progress::fraction`] is
//! live, so the engines do not depend on the command line. The bar never touches stdout, and
//! nothing it does changes a computed value.

use std::io::IsTerminal;
use std::sync::{Arc, Mutex, OnceLock};

use indicatif::{ProgressBar, ProgressStyle};

type Sink = Arc<dyn Fn(f64) + Send + Sync>;

fn sink() -> &'static Mutex<Option<Sink>> {
    static SINK: OnceLock<Mutex<Option<Sink>>> = OnceLock::new();
    SINK.get_or_init(|| Mutex::new(None))
}

/// Report that the fraction `done` (in `[0, 1]`; clamped) of the range of the running engine is
/// done. Records it for [`crate::cancel::progress`] (per mille) and is a cancellation point
/// ([`crate::cancel::point`]); otherwise a no-op unless a [`Progress::fraction`] bar is live.
pub fn report(done: f64) {
    let d = if done.is_finite() {
        done.clamp(0.0, 1.0)
    } else {
        0.0
    };
    crate::cancel::tick((d * FRACTION_LEN as f64).round() as u64, FRACTION_LEN);
    let f = sink().lock().ok().and_then(|g| g.clone());
    if let Some(f) = f {
        f(done);
    }
}

/// Whether a progress bar is drawn: stderr is a terminal and not `quiet`.
pub fn shown(quiet: bool) -> bool {
    !quiet && std::io::stderr().is_terminal()
}

/// A progress bar on stderr (hidden off a terminal or with `quiet`), cleared when dropped.
pub struct Progress {
    bar: ProgressBar,
    sink: bool,
    /// The units in all (for [`crate::cancel::tick`]).
    len: u64,
}

/// The redraw interval of a drawn bar (its elapsed time moves while no unit is done).
const TICK: std::time::Duration = std::time::Duration::from_secs(1);

/// Units of a bar over a fraction of a range: per mille.
const FRACTION_LEN: u64 = 1000;

/// The bar `make` gives, styled by `template` (with `chars` for a bar's fill), drawn from the
/// start and redrawn each second: a first unit that takes long (a transient of 1e7 iterates)
/// shows the elapsed time, not a blank line. A hidden bar when not shown.
fn drawn(
    quiet: bool,
    make: impl FnOnce() -> ProgressBar,
    template: &str,
    chars: Option<&str>,
) -> ProgressBar {
    if !shown(quiet) {
        return ProgressBar::hidden();
    }
    let pb = make();
    if let Ok(style) = ProgressStyle::with_template(template) {
        pb.set_style(match chars {
            Some(c) => style.progress_chars(c),
            None => style,
        });
    }
    pb.enable_steady_tick(TICK);
    pb
}

impl Progress {
    /// A bar over `len` units named `unit` (`"periods"`), with an estimate of the time left.
    pub fn new(len: u64, unit: &str, quiet: bool) -> Progress {
        let bar = drawn(
            quiet,
            || ProgressBar::new(len),
            &format!("{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {unit}, eta {{eta}}"),
            Some("=> "),
        );
        Progress {
            bar,
            sink: false,
            len,
        }
    }

    /// A bar over the range `what` (`"omega 6 -> 7"`) of an engine that calls [`report`]; the
    /// bar shows the per-mille done and the estimate. Only one such bar is live at a time (a
    /// later one takes over [`report`]).
    pub fn fraction(what: &str, quiet: bool) -> Progress {
        let bar = if shown(quiet) {
            let pb = ProgressBar::new(FRACTION_LEN);
            if let Ok(style) = ProgressStyle::with_template(&format!(
                "{{elapsed_precise}} [{{bar:40}}] {{percent}}% of {what}, eta {{eta}}"
            )) {
                pb.set_style(style.progress_chars("=> "));
            }
            pb.enable_steady_tick(TICK);
            pb
        } else {
            ProgressBar::hidden()
        };
        let pb = bar.clone();
        let f: Sink = Arc::new(move |done: f64| {
            let d = if done.is_finite() {
                done.clamp(0.0, 1.0)
            } else {
                0.0
            };
            pb.set_position((d * FRACTION_LEN as f64).round() as u64);
        });
        if let Ok(mut g) = sink().lock() {
            *g = Some(f);
        }
        Progress {
            bar,
            sink: true,
            len: FRACTION_LEN,
        }
    }

    /// A line with the elapsed time of a task that has no measure of its progress (`what`:
    /// `"orbit at omega = 6.3"`), redrawn each second, for the tasks without a bar of their
    /// own: a long run (a transient of 1e7 iterates) is seen to be running.
    pub fn ticker(what: &str, quiet: bool) -> Progress {
        let bar = drawn(
            quiet,
            ProgressBar::new_spinner,
            &format!("{{elapsed_precise}} {{spinner}} {what}"),
            None,
        );
        Progress {
            bar,
            sink: false,
            len: FRACTION_LEN,
        }
    }

    /// Set the position (units done); recorded for [`crate::cancel::progress`], and a
    /// cancellation point ([`crate::cancel::point`]).
    pub fn set(&self, pos: u64) {
        crate::cancel::tick(pos, self.len);
        self.bar.set_position(pos);
    }

    /// Whether the bar is drawn.
    pub fn is_shown(&self) -> bool {
        !self.bar.is_hidden()
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if self.sink {
            if let Ok(mut g) = sink().lock() {
                *g = None;
            }
        }
        self.bar.finish_and_clear();
    }
}
