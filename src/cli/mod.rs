//! The `vibroimpact` command line (feature `cli`, on by default): [`main`] parses the arguments
//! ([`args`], clap derive), resolves the subcommand into a model and a scene [`Task`] (the
//! `Args -> Settings` step), runs it through the one runner [`crate::scene::run`], commits the
//! prepared outputs and prints the report. `run SCENE` takes the same path with the scene's
//! model and task. Exit code 2 with `error: ...` on stderr for any error.

mod args;

use crate::model::ModelConfig;
use crate::scene::initial::{read_initial, read_orbit_state};
use crate::scene::{
    apply_set, apply_sets, basin::BasinTask, continuation::ContinueTask, diagram::DiagramTask,
    lyapunov::LyapunovTask, manifold::ManifoldTask, merge, orbit::OrbitTask, psd::PsdTask,
    trajectory::TrajectoryTask, wear::WearTask, ModesTask, Run, RunOptions, Scene, SceneError,
    SimulateTask, Task,
};
use args::{Cli, Command};
use clap::Parser;
use std::process::ExitCode;

/// What a command line asks for: a task on a model, or a merge of shard documents.
enum Job {
    Task {
        model: ModelConfig,
        task: Task,
        opts: RunOptions,
        /// The scene's description, printed as `# ...` before a text report (`run` only).
        heading: String,
    },
    Merge(args::MergeArgs),
    Export(ModelConfig),
}

/// Parse the command line, run it, print the report; exit code 2 on any error.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match execute(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Not `eprintln!`: that panics when stderr is closed.
            let _ = std::io::Write::write_fmt(&mut std::io::stderr(), format_args!("error: {e}\n"));
            ExitCode::from(2)
        }
    }
}

/// Write to stdout, an error instead of a panic when stdout is closed (`| head`) or full.
fn say(text: &str) -> Result<(), SceneError> {
    use std::io::Write as _;
    std::io::stdout()
        .lock()
        .write_all(text.as_bytes())
        .map_err(|e| SceneError::Io {
            path: "stdout".into(),
            message: e.to_string(),
        })
}

fn execute(cmd: Command) -> anyhow::Result<()> {
    let json = cmd.json();
    let (run, heading): (Run, String) = match resolve(cmd)? {
        Job::Task {
            model,
            task,
            opts,
            heading,
        } => (crate::scene::run(&model, &task, opts)?, heading),
        Job::Merge(m) => (
            merge::prepare(&m.files, &m.out, m.csv.as_deref(), m.svg.as_deref())?,
            String::new(),
        ),
        Job::Export(model) => (crate::scene::export::prepare(&model)?, String::new()),
    };
    // Compute first, then write, then print: a failing task writes and prints nothing.
    run.outputs.commit()?;
    if json {
        say(&format!("{}\n", run.report.json()?))?;
    } else {
        if !heading.is_empty() {
            say(&format!("# {heading}\n"))?;
        }
        say(&run.report.text())?;
    }
    Ok(())
}

impl Command {
    /// `--json` given (for `export` the output is JSON either way).
    fn json(&self) -> bool {
        match self {
            Command::Modes(a) => a.json,
            Command::Simulate(a) => a.json,
            Command::Orbit(a) => a.json,
            Command::Lyapunov(a) => a.json,
            Command::Continue(a) => a.json,
            Command::Diagram(a) => a.json,
            Command::Merge(a) => a.json,
            Command::Trajectory(a) => a.json,
            Command::Psd(a) => a.json,
            Command::Wear(a) => a.json,
            Command::Calibrate(a) => a.json,
            Command::Manifold(a) => a.json,
            Command::Basin(a) => a.json,
            Command::Export(_) => false,
            Command::Run(a) => a.json,
        }
    }
}

/// A task on the default model with the `--model` / `--set` overrides of `model`.
fn on_model(model: &args::ModelArgs, task: impl FnOnce() -> anyhow::Result<Task>) -> anyhow::Result<Job> {
    let mut cfg = ModelConfig::default();
    model.apply(&mut cfg)?;
    Ok(Job::Task {
        model: cfg,
        task: task()?,
        opts: RunOptions::default(),
        heading: String::new(),
    })
}

fn read(path: &Option<String>) -> anyhow::Result<Option<crate::scene::initial::InitialState>> {
    Ok(path.as_deref().map(read_initial).transpose()?)
}

/// The `Args -> Settings` step: each subcommand's options into a model and a task.
fn resolve(cmd: Command) -> anyhow::Result<Job> {
    match cmd {
        Command::Modes(a) => {
            let mut cfg = ModelConfig::default();
            a.model.apply(&mut cfg)?;
            if let Some(n) = a.elements {
                apply_set(&mut cfg, &format!("beam.elements={n}"))?;
            }
            on_model_cfg(cfg, Task::Modes(ModesTask {}))
        }
        Command::Simulate(a) => on_model(&a.model, || {
            Ok(Task::Simulate(SimulateTask {
                omega: a.omega,
                periods: a.periods,
                integrator: a.integrator,
                dt: a.dt,
                transient: a.transient,
                initial: read(&a.initial)?,
                samples_per_period: a.samples_per_period,
                csv: a.csv.clone(),
            }))
        }),
        Command::Orbit(a) => on_model(&a.model, || {
            Ok(Task::Orbit(OrbitTask {
                omega: a.omega,
                section: a.section,
                period: a.period,
                transient: a.transient,
                initial: read(&a.initial)?,
                mirror: a.mirror,
            }))
        }),
        Command::Lyapunov(a) => on_model(&a.model, || {
            Ok(Task::Lyapunov(LyapunovTask {
                omega: a.omega,
                section: a.section,
                transient: a.transient,
                iterates: a.iterates,
                initial: read(&a.initial)?,
            }))
        }),
        Command::Continue(a) => on_model(&a.model, || {
            Ok(Task::Continue(ContinueTask {
                param: a.param.clone(),
                from: a.from,
                to: a.to,
                step: a.step,
                omega: a.omega,
                section: a.section,
                period: a.period,
                arclength: a.arclength,
                transient: a.transient,
                initial: read(&a.initial)?,
                locate: !a.no_locate,
                svg: a.svg.clone(),
                csv: a.csv.clone(),
                work_rate: a.work_rate,
                asymmetric: a.asymmetric,
            }))
        }),
        Command::Wear(a) => on_model(&a.model, || {
            let initial = a.from_orbit.as_deref().map(read_orbit_state).transpose()?;
            let transient = if initial.is_some() { 0 } else { a.transient };
            Ok(Task::Wear(WearTask {
                omega: a.omega,
                to_gap: a.to_gap,
                step: a.step,
                transient,
                initial,
                asymmetric: a.asymmetric,
                mirror: a.mirror,
                orbits_at: a.orbits_at.clone(),
                targets: a.targets.clone(),
                follow_unstable: a.follow_unstable,
                svg: a.svg.clone(),
                csv: a.csv.clone(),
            }))
        }),
        Command::Calibrate(a) => {
            let sc = Scene::from_file(&a.scene)?;
            let Task::Calibrate(mut t) = sc.task.clone() else {
                return Err(SceneError::invalid(
                    "task.kind",
                    "not calibrate",
                    "a scene of kind `calibrate`",
                )
                .into());
            };
            if a.svg.is_some() {
                t.svg = a.svg;
            }
            Ok(Job::Task {
                model: sc.model,
                task: Task::Calibrate(t),
                opts: RunOptions { quiet: a.quiet },
                heading: String::new(),
            })
        }
        Command::Manifold(a) => on_model(&a.model, || {
            Ok(Task::Manifold(ManifoldTask {
                omega: a.omega,
                section: a.section,
                continue_from: a.continue_from,
                transient: a.transient,
                length: a.length,
                stable: if a.no_stable { Some(false) } else { None },
                svg: a.svg.clone(),
                csv: a.csv.clone(),
            }))
        }),
        Command::Basin(a) => on_model(&a.model, || {
            let window = a.window.as_deref().map(parse_window).transpose()?;
            let int = |key: &str, v: i64, allowed: &str| {
                usize::try_from(v).map_err(|_| SceneError::invalid(key, v, allowed))
            };
            Ok(Task::Basin(BasinTask {
                omega: a.omega,
                section: a.section,
                continue_from: a.continue_from,
                transient: a.transient,
                grid: int("grid", a.grid, "an integer in 2..=2000")?,
                window,
                max_iter: int("max_iter", a.max_iter, "an integer in 1..=1000000")?,
                length: a.length,
                svg: a.svg.clone(),
            }))
        }),
        Command::Diagram(a) => {
            let quiet = a.quiet;
            let mut job = on_model(&a.model, || {
                Ok(Task::Diagram(DiagramTask {
                    param: a.param.clone(),
                    from: a.from,
                    to: a.to,
                    steps: a.steps,
                    omega: a.omega,
                    transient: a.transient,
                    keep: a.keep,
                    section: a.section,
                    follow: a.follow,
                    initial: read(&a.initial)?,
                    shard: a.shard.clone(),
                    threads: a.threads,
                    out: a.out.clone(),
                    csv: a.csv.clone(),
                    svg: a.svg.clone(),
                }))
            })?;
            if let Job::Task { opts, .. } = &mut job {
                opts.quiet = quiet;
            }
            Ok(job)
        }
        Command::Merge(a) => Ok(Job::Merge(a)),
        Command::Trajectory(a) => on_model(&a.model, || {
            let window = a.window.as_deref().map(parse_window).transpose()?;
            Ok(Task::Trajectory(TrajectoryTask {
                omega: a.omega.clone(),
                param: a.param.clone(),
                values: a.values.clone(),
                periods: a.periods,
                transient: a.transient,
                samples_per_period: a.samples_per_period,
                strobe: a.strobe,
                plot: a.plot,
                window,
                follow_from: a.follow_from,
                follow_steps: a.follow_steps,
                mirror: a.mirror,
                csv: a.csv.clone(),
                svg: a.svg.clone(),
            }))
        }),
        Command::Psd(a) => on_model(&a.model, || {
            Ok(Task::Psd(PsdTask {
                omega: a.omega,
                periods: a.periods,
                transient: a.transient,
                samples_per_period: a.samples_per_period,
                max_frequency: a.max_frequency,
                csv: a.csv.clone(),
                svg: a.svg.clone(),
            }))
        }),
        Command::Export(a) => {
            let mut cfg = ModelConfig::default();
            a.model.apply(&mut cfg)?;
            Ok(Job::Export(cfg))
        }
        Command::Run(a) => {
            let mut sc = Scene::from_file(&a.scene)?;
            apply_sets(&mut sc.model, &a.set)?;
            sc.task.override_outputs(a.svg, a.csv, a.out)?;
            Ok(Job::Task {
                model: sc.model,
                task: sc.task,
                opts: RunOptions { quiet: a.quiet },
                heading: sc.description,
            })
        }
    }
}

fn on_model_cfg(model: ModelConfig, task: Task) -> anyhow::Result<Job> {
    Ok(Job::Task {
        model,
        task,
        opts: RunOptions::default(),
        heading: String::new(),
    })
}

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
