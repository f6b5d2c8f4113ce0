//! The command line's own forms into the task's: an args struct holds its scene task (its
//! fields are the options) and the options whose form differs from the scene's (`--initial
//! FILE` read into the task's start state, `--window` and `--vary` parsed, the load spectrum
//! of `--band`/`--spectrum-file`, integers read signed so that a negative one gets the task's
//! range); here they are put into the task. Nothing else is copied.

use super::args;
use crate::random::montecarlo::{Distribution, Uncertain};
use crate::random::Spectrum;
use crate::scene::initial::{read_initial, read_orbit_state, InitialState};
use crate::scene::{SceneError, Task};

/// The start state of an `--initial` file, if given.
fn read(path: &Option<String>) -> anyhow::Result<Option<InitialState>> {
    Ok(path.as_deref().map(read_initial).transpose()?)
}

impl args::SimulateArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        let initial = read(&self.initial)?;
        Ok(Task::Simulate(crate::scene::SimulateTask {
            initial,
            ..self.task.clone()
        }))
    }
}

impl args::OrbitArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        let initial = read(&self.initial)?;
        Ok(Task::Orbit(crate::scene::orbit::OrbitTask {
            initial,
            ..self.task.clone()
        }))
    }
}

impl args::LyapunovArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        let initial = read(&self.initial)?;
        Ok(Task::Lyapunov(crate::scene::lyapunov::LyapunovTask {
            initial,
            ..self.task.clone()
        }))
    }
}

impl args::ContinueArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        let initial = read(&self.initial)?;
        Ok(Task::Continue(crate::scene::continuation::ContinueTask {
            initial,
            ..self.task.clone()
        }))
    }
}

impl args::CurveArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        let initial = read(&self.initial)?;
        Ok(Task::Curve(crate::scene::curve::CurveTask {
            initial,
            ..self.task.clone()
        }))
    }
}

impl args::DiagramArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        let initial = read(&self.initial)?;
        Ok(Task::Diagram(crate::scene::diagram::DiagramTask {
            initial,
            ..self.task.clone()
        }))
    }
}

impl args::WearArgs {
    /// `--from-orbit` starts on the orbit of the file: no transient.
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        let initial = self
            .from_orbit
            .as_deref()
            .map(read_orbit_state)
            .transpose()?;
        let transient = if initial.is_some() {
            0
        } else {
            self.task.transient
        };
        Ok(Task::Wear(crate::scene::wear::WearTask {
            transient,
            initial,
            ..self.task.clone()
        }))
    }
}

impl args::ManifoldArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        Ok(Task::Manifold(crate::scene::manifold::ManifoldTask {
            stable: if self.no_stable { Some(false) } else { None },
            ..self.task.clone()
        }))
    }
}

/// A signed `--grid`-like option as the task's count, refused with the task's range when
/// negative.
fn count(key: &str, v: i64, allowed: &str) -> Result<usize, SceneError> {
    usize::try_from(v).map_err(|_| SceneError::invalid(key, v, allowed))
}

impl args::BasinArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        let window = self.window.as_deref().map(parse_window).transpose()?;
        Ok(Task::Basin(crate::scene::basin::BasinTask {
            grid: count("grid", self.grid, "an integer in 2..=2000")?,
            window,
            max_iter: count("max_iter", self.max_iter, "an integer in 1..=1000000")?,
            ..self.task.clone()
        }))
    }
}

impl args::TrajectoryArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        let window = self.window.as_deref().map(parse_window).transpose()?;
        Ok(Task::Trajectory(crate::scene::trajectory::TrajectoryTask {
            window,
            ..self.task.clone()
        }))
    }
}

impl args::PsdArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        Ok(Task::Psd(self.task.clone()))
    }
}

impl args::MapArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        Ok(Task::Map(self.task.clone()))
    }
}

impl args::RandomArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        let spectrum = self.load.spectrum()?;
        Ok(Task::Random(crate::scene::random::RandomTask {
            spectrum,
            ..self.task.clone()
        }))
    }
}

impl args::MonteCarloArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        let spectrum = self.load.spectrum()?;
        let vary = self
            .vary
            .iter()
            .map(|v| parse_vary(v))
            .collect::<Result<Vec<_>, _>>()?;
        let percentiles = self
            .percentiles
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<Vec<_>, _>>()
            .map_err(|_| {
                SceneError::invalid(
                    "--percentiles",
                    format!("`{}`", self.percentiles),
                    "comma-separated numbers in [0, 100]",
                )
            })?;
        Ok(Task::Montecarlo(crate::scene::montecarlo::MonteCarloTask {
            spectrum,
            samples: count("samples", self.samples, "an integer in 1..=1000000")?,
            vary,
            percentiles,
            ..self.task.clone()
        }))
    }
}

/// `--window h0,h1,v0,v1`.
fn parse_window(s: &str) -> Result<[f64; 4], SceneError> {
    let err = || {
        SceneError::invalid(
            "--window",
            format!("`{s}`"),
            "four finite numbers h0,h1,v0,v1 with h0 < h1 and v0 < v1",
        )
    };
    let v: Vec<f64> = s
        .split(',')
        .map(|z| z.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| err())?;
    match v.as_slice() {
        &[a, b, c, d] if [a, b, c, d].iter().all(|z| z.is_finite()) && b > a && d > c => {
            Ok([a, b, c, d])
        }
        _ => Err(err()),
    }
}

impl args::LoadArgs {
    /// The load spectrum of `--band LO,HI` with `--rms`, or of `--spectrum-file PATH`.
    fn spectrum(&self) -> anyhow::Result<Spectrum> {
        let bad = |k: &str, v: &str, a: &str| SceneError::invalid(k, v, a);
        Ok(match (&self.band, &self.spectrum_file) {
            (Some(b), None) => {
                let parts: Vec<Option<f64>> = b.split(',').map(|x| x.trim().parse().ok()).collect();
                let [Some(lo), Some(hi)] = parts[..] else {
                    return Err(bad("--band", b, "two numbers LO,HI").into());
                };
                let Some(rms) = self.rms else {
                    return Err(bad("--rms", "missing", "a number > 0 with --band").into());
                };
                Spectrum::Band { lo, hi, rms }
            }
            (None, Some(path)) => {
                let text = crate::files::read_capped(path, 1 << 26, "--spectrum-file")
                    .map_err(crate::scene::report::files_error)?;
                Spectrum::parse_table(&text).map_err(|e| match e {
                    crate::random::RandomError::Invalid(v) => SceneError::InvalidValue(v),
                    other => bad("--spectrum-file", path, &other.to_string()),
                })?
            }
            _ => {
                return Err(bad(
                    "--band",
                    "missing",
                    "one of --band LO,HI (with --rms) or --spectrum-file PATH",
                )
                .into())
            }
        })
    }
}

/// `--vary KEY=DIST:A,B` into an uncertain value (the distribution's parameters are checked by
/// the task).
fn parse_vary(s: &str) -> Result<Uncertain, SceneError> {
    let err = || {
        SceneError::invalid(
            "--vary",
            format!("`{s}`"),
            "KEY=normal:MEAN,SD, KEY=uniform:LO,HI or KEY=lognormal:MEDIAN,SIGMA",
        )
    };
    let (key, rest) = s.split_once('=').ok_or_else(err)?;
    let (dist, params) = rest.split_once(':').ok_or_else(err)?;
    let v: Vec<f64> = params
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| err())?;
    let [a, b] = v[..] else { return Err(err()) };
    let dist = match dist.trim() {
        "normal" => Distribution::Normal { mean: a, sd: b },
        "uniform" => Distribution::Uniform { lo: a, hi: b },
        "lognormal" => Distribution::Lognormal {
            median: a,
            sigma: b,
        },
        _ => return Err(err()),
    };
    Ok(Uncertain {
        key: key.trim().to_string(),
        dist,
    })
}
