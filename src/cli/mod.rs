//! The `vibroimpact` command line (feature `cli`, on by default): [`main`] parses the arguments
//! (`args`, clap derive), resolves the subcommand into a model and a scene [`Task`] (the
//! `Args -> Settings` step), runs it through the one runner [`crate::scene::run`], commits the
//! prepared outputs and prints the report. `run SCENE` takes the same path with the scene's
//! model and task. Exit code 2 with `error: ...` on stderr for any error.

mod args;
mod resolve;

use crate::model::ModelConfig;
use crate::scene::{
    apply_set, apply_sets, merge, ModesTask, Run, RunOptions, Scene, SceneError, Task,
};
use args::{Cli, Command};
use clap::Parser;
use std::process::ExitCode;

/// What a command line asks for: a task on a model, or a merge of shard documents.
// One value per process: the size difference of the variants does not matter.
#[allow(clippy::large_enum_variant)]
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
            Command::Modes(a) => a.common.json,
            Command::Simulate(a) => a.common.json,
            Command::Orbit(a) => a.common.json,
            Command::Lyapunov(a) => a.common.json,
            Command::Continue(a) => a.common.json,
            Command::Curve(a) => a.common.json,
            Command::Diagram(a) => a.json,
            Command::Merge(a) => a.json,
            Command::Trajectory(a) => a.common.json,
            Command::Psd(a) => a.common.json,
            Command::Wear(a) => a.common.json,
            Command::Calibrate(a) => a.json,
            Command::Manifold(a) => a.common.json,
            Command::Basin(a) => a.common.json,
            Command::Export(_) => false,
            Command::Run(a) => a.json,
        }
    }
}

/// A task on the default model with the `--model` / `--set` overrides of `model`.
fn on_model(
    model: &args::ModelArgs,
    task: impl FnOnce() -> anyhow::Result<Task>,
) -> anyhow::Result<Job> {
    let mut cfg = ModelConfig::default();
    model.apply(&mut cfg)?;
    Ok(Job::Task {
        model: cfg,
        task: task()?,
        opts: RunOptions::default(),
        heading: String::new(),
    })
}

/// The `Args -> Settings` step: each subcommand's options into a model and a task.
fn resolve(cmd: Command) -> anyhow::Result<Job> {
    match cmd {
        Command::Modes(a) => {
            let mut cfg = ModelConfig::default();
            a.common.model.apply(&mut cfg)?;
            if let Some(n) = a.elements {
                apply_set(&mut cfg, &format!("beam.elements={n}"))?;
            }
            on_model_cfg(cfg, Task::Modes(ModesTask {}))
        }
        Command::Simulate(a) => on_model(&a.common.model, || a.task()),
        Command::Orbit(a) => on_model(&a.common.model, || a.task()),
        Command::Lyapunov(a) => on_model(&a.common.model, || a.task()),
        Command::Continue(a) => on_model(&a.common.model, || a.task()),
        Command::Curve(a) => on_model(&a.common.model, || a.task()),
        Command::Wear(a) => on_model(&a.common.model, || a.task()),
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
        Command::Manifold(a) => on_model(&a.common.model, || a.task()),
        Command::Basin(a) => on_model(&a.common.model, || a.task()),
        Command::Diagram(a) => {
            let quiet = a.quiet;
            let mut job = on_model(&a.model, || a.task())?;
            if let Job::Task { opts, .. } = &mut job {
                opts.quiet = quiet;
            }
            Ok(job)
        }
        Command::Merge(a) => Ok(Job::Merge(a)),
        Command::Trajectory(a) => on_model(&a.common.model, || a.task()),
        Command::Psd(a) => on_model(&a.common.model, || a.task()),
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
