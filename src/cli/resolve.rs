//! The `Args -> Settings` step: each subcommand's options into its scene task (the fields of
//! the task struct from the args struct; `--initial` files read, `--window` parsed, the
//! basin's integer options range-checked).

use super::args;
use crate::scene::initial::{read_initial, read_orbit_state, InitialState};
use crate::scene::{
    basin::BasinTask, continuation::ContinueTask, diagram::DiagramTask, lyapunov::LyapunovTask,
    manifold::ManifoldTask, orbit::OrbitTask, psd::PsdTask, trajectory::TrajectoryTask,
    wear::WearTask, SceneError, SimulateTask, Task,
};

fn read(path: &Option<String>) -> anyhow::Result<Option<InitialState>> {
    Ok(path.as_deref().map(read_initial).transpose()?)
}

impl args::SimulateArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        Ok(Task::Simulate(SimulateTask {
            omega: self.omega,
            periods: self.periods,
            integrator: self.integrator,
            dt: self.dt,
            transient: self.transient,
            initial: read(&self.initial)?,
            samples_per_period: self.samples_per_period,
            csv: self.csv.clone(),
        }))
    }
}

impl args::OrbitArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        Ok(Task::Orbit(OrbitTask {
            omega: self.omega,
            section: self.section,
            period: self.period,
            transient: self.transient,
            initial: read(&self.initial)?,
            mirror: self.mirror,
            face: self.face.clone(),
        }))
    }
}

impl args::LyapunovArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        Ok(Task::Lyapunov(LyapunovTask {
            omega: self.omega,
            section: self.section,
            transient: self.transient,
            iterates: self.iterates,
            initial: read(&self.initial)?,
        }))
    }
}

impl args::ContinueArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        Ok(Task::Continue(ContinueTask {
            param: self.param.clone(),
            from: self.from,
            to: self.to,
            step: self.step,
            omega: self.omega,
            section: self.section,
            face: self.face.clone(),
            period: self.period,
            arclength: self.arclength,
            transient: self.transient,
            initial: read(&self.initial)?,
            locate: !self.no_locate,
            svg: self.svg.clone(),
            csv: self.csv.clone(),
            work_rate: self.work_rate,
            asymmetric: self.asymmetric,
            switch: self.switch,
        }))
    }
}

impl args::CurveArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        Ok(Task::Curve(crate::scene::curve::CurveTask {
            curve_kind: self.kind,
            param: self.param.clone(),
            param2: self.param2.clone(),
            from2: self.from2,
            to2: self.to2,
            start: self.start,
            search: self.search,
            search_step: self.search_step,
            steps: self.steps,
            step2: self.step,
            site: self.site,
            face: self.face.clone(),
            transient: self.transient,
            initial: read(&self.initial)?,
            svg: self.svg.clone(),
        }))
    }
}

impl args::WearArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        let initial = self
            .from_orbit
            .as_deref()
            .map(read_orbit_state)
            .transpose()?;
        let transient = if initial.is_some() { 0 } else { self.transient };
        Ok(Task::Wear(WearTask {
            omega: self.omega,
            to_gap: self.to_gap,
            step: self.step,
            transient,
            initial,
            asymmetric: self.asymmetric,
            mirror: self.mirror,
            orbits_at: self.orbits_at.clone(),
            targets: self.targets.clone(),
            follow_unstable: self.follow_unstable,
            svg: self.svg.clone(),
            csv: self.csv.clone(),
            face: self.face.clone(),
        }))
    }
}

impl args::ManifoldArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        Ok(Task::Manifold(ManifoldTask {
            omega: self.omega,
            section: self.section,
            continue_from: self.continue_from,
            transient: self.transient,
            length: self.length,
            stable: if self.no_stable { Some(false) } else { None },
            svg: self.svg.clone(),
            csv: self.csv.clone(),
        }))
    }
}

impl args::BasinArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        let window = self.window.as_deref().map(parse_window).transpose()?;
        let int = |key: &str, v: i64, allowed: &str| {
            usize::try_from(v).map_err(|_| SceneError::invalid(key, v, allowed))
        };
        Ok(Task::Basin(BasinTask {
            omega: self.omega,
            section: self.section,
            continue_from: self.continue_from,
            transient: self.transient,
            grid: int("grid", self.grid, "an integer in 2..=2000")?,
            window,
            max_iter: int("max_iter", self.max_iter, "an integer in 1..=1000000")?,
            length: self.length,
            svg: self.svg.clone(),
            shard: self.shard.clone(),
            out: self.out.clone(),
        }))
    }
}

impl args::TrajectoryArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        let window = self.window.as_deref().map(parse_window).transpose()?;
        Ok(Task::Trajectory(TrajectoryTask {
            omega: self.omega.clone(),
            param: self.param.clone(),
            values: self.values.clone(),
            periods: self.periods,
            transient: self.transient,
            samples_per_period: self.samples_per_period,
            strobe: self.strobe,
            plot: self.plot,
            window,
            follow_from: self.follow_from,
            follow_steps: self.follow_steps,
            mirror: self.mirror,
            csv: self.csv.clone(),
            svg: self.svg.clone(),
            node: self.node,
        }))
    }
}

impl args::PsdArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        Ok(Task::Psd(PsdTask {
            omega: self.omega,
            periods: self.periods,
            transient: self.transient,
            samples_per_period: self.samples_per_period,
            max_frequency: self.max_frequency,
            csv: self.csv.clone(),
            svg: self.svg.clone(),
            node: self.node,
        }))
    }
}

impl args::DiagramArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        Ok(Task::Diagram(DiagramTask {
            param: self.param.clone(),
            from: self.from,
            to: self.to,
            steps: self.steps,
            omega: self.omega,
            transient: self.transient,
            keep: self.keep,
            section: self.section,
            follow: self.follow,
            initial: read(&self.initial)?,
            shard: self.shard.clone(),
            threads: self.threads,
            out: self.out.clone(),
            csv: self.csv.clone(),
            svg: self.svg.clone(),
        }))
    }
}

impl args::MapArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        Ok(Task::Map(crate::scene::map::MapTask {
            param: self.param.clone(),
            from: self.from,
            to: self.to,
            steps: self.steps,
            param2: self.param2.clone(),
            from2: self.from2,
            to2: self.to2,
            steps2: self.steps2,
            omega: self.omega,
            measure: self.measure,
            transient: self.transient,
            iterates: self.iterates,
            settings: Default::default(),
            follow: self.follow,
            shard: self.shard.clone(),
            by: Default::default(),
            threads: self.threads,
            curves: Vec::new(),
            out: self.out.clone(),
            csv: self.csv.clone(),
            svg: self.svg.clone(),
        }))
    }
}

pub(super) fn parse_window(s: &str) -> Result<[f64; 4], SceneError> {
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

/// The load spectrum of `--band LO,HI` with `--rms`, or of `--spectrum-file PATH`.
fn spectrum_of(
    band: &Option<String>,
    rms: Option<f64>,
    file: &Option<String>,
) -> anyhow::Result<crate::random::Spectrum> {
    use crate::random::Spectrum;
    let bad = |k: &str, v: &str, a: &str| SceneError::invalid(k, v, a);
    Ok(match (band, file) {
        (Some(b), None) => {
            let parts: Vec<Option<f64>> = b.split(',').map(|x| x.trim().parse().ok()).collect();
            let [Some(lo), Some(hi)] = parts[..] else {
                return Err(bad("--band", b, "two numbers LO,HI").into());
            };
            let Some(rms) = rms else {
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

impl args::RandomArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        let spectrum = spectrum_of(&self.band, self.rms, &self.spectrum_file)?;
        Ok(Task::Random(crate::scene::random::RandomTask {
            spectrum,
            seed: self.seed,
            batch_factor: self.batch_factor,
            transient_factor: self.transient_factor,
            points_per_period: self.points_per_period,
            bins: self.bins,
            csv: self.csv.clone(),
            svg: self.svg.clone(),
        }))
    }
}

/// `--vary KEY=DIST:A,B` into an uncertain value (the distribution's parameters are checked by
/// the task).
fn parse_vary(s: &str) -> Result<crate::random::montecarlo::Uncertain, SceneError> {
    use crate::random::montecarlo::{Distribution, Uncertain};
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

impl args::MonteCarloArgs {
    pub(super) fn task(&self) -> anyhow::Result<Task> {
        let spectrum = spectrum_of(&self.band, self.rms, &self.spectrum_file)?;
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
        let samples = usize::try_from(self.samples).map_err(|_| {
            SceneError::invalid("samples", self.samples, "an integer in 1..=1000000")
        })?;
        Ok(Task::Montecarlo(crate::scene::montecarlo::MonteCarloTask {
            spectrum,
            seed: self.seed,
            samples,
            vary,
            batch_factor: self.batch_factor,
            transient_factor: self.transient_factor,
            points_per_period: self.points_per_period,
            wear_depth: self.depth,
            percentiles,
            bins: self.bins,
            shard: self.shard.clone(),
            out: self.out.clone(),
            csv: self.csv.clone(),
            svg: self.svg.clone(),
        }))
    }
}
