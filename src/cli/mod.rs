//! The `vibroimpact` command line (feature `cli`, on by default): [`main`] parses the arguments
//! (`args`, clap derive: a task's options are its scene settings struct, flattened), resolves
//! the subcommand into a model and a scene [`Task`] (the command line's own forms put into the
//! task by `convert`), runs it through the one runner [`crate::scene::run`], commits the
//! prepared outputs and prints the report. `run SCENE` takes the same path with the scene's
//! model and task. On an error, `error: ...` on stderr and the exit code of its [`ErrorKind`]
//! ([`exit_code`]): 2 for bad input (and I/O), 3 for a numerical failure of a valid input.

mod args;
mod convert;
mod parse;

use crate::model::ModelConfig;
use crate::scene::{merge, set_value, ModesTask, Run, RunOptions, Scene, SceneError, Task};
use crate::ErrorKind;
use args::Command;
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

/// Parse the command line, run it, print the report; on an error the exit code of
/// [`exit_code`] (2 bad input or I/O, 3 numerical failure).
pub fn main() -> ExitCode {
    // First thing: Ctrl-C / SIGTERM at any moment removes the temporary outputs (exit 128 + signo).
    let _ = crate::files::install_signal_cleanup();
    let cli = parse::parse_args();
    let workers = bound_workers();
    if let Err(e) = table_memory() {
        let _ = std::io::Write::write_fmt(&mut std::io::stderr(), format_args!("error: {e}\n"));
        return ExitCode::from(2);
    }
    let aliases = option_aliases(&cli.command);
    let done = execute(cli.command, workers);
    note_table_rebuilds();
    match done {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let code = exit_code(&e);
            let cause = if code == 3 { "numerical failure: " } else { "" };
            // Not `eprintln!`: that panics when stderr is closed.
            let _ = std::io::Write::write_fmt(
                &mut std::io::stderr(),
                format_args!("error: {cause}{}\n", with_options(&e.to_string(), aliases)),
            );
            ExitCode::from(code)
        }
    }
}

/// The scene fields of a subcommand whose option has another name (field, option): a message
/// naming the field names the option too.
fn option_aliases(cmd: &Command) -> &'static [(&'static str, &'static str)] {
    match cmd {
        Command::Modes(_) => &[("beam.elements", "elements")],
        Command::Curve(_) => &[("step2", "step")],
        Command::Random(_) => &[
            ("spectrum.lo", "band"),
            ("spectrum.hi", "band"),
            ("spectrum.rms", "rms"),
        ],
        Command::Montecarlo(_) => &[
            ("spectrum.lo", "band"),
            ("spectrum.hi", "band"),
            ("spectrum.rms", "rms"),
            ("wear_depth", "depth"),
        ],
        _ => &[],
    }
}

/// `message` with `` for `FIELD`: `` read `` for `FIELD` (`--option`): `` for each alias: the
/// message names the scene field, the command line gave the option.
fn with_options(message: &str, aliases: &[(&str, &str)]) -> String {
    let mut m = message.to_string();
    for (field, option) in aliases {
        m = m.replace(
            &format!("for `{field}`:"),
            &format!("for `{field}` (`--{option}`):"),
        );
    }
    m
}

/// Bound rayon's global pool to at most [`crate::scene::memory::MAX_WORKERS`] threads
/// (`RAYON_NUM_THREADS` when set, else one per core): each worker holds its integrator's
/// tables, so the thread count bounds the memory of the parallel tasks (`scene::memory`).
/// Set through `RAYON_NUM_THREADS`, which rayon reads when a task first uses the pool, so a
/// task that runs nothing in parallel starts no thread (and reserves no thread's memory).
fn bound_workers() -> usize {
    let asked = std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|s| s.trim().parse::<usize>().ok())
        .filter(|&n| n > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let n = asked.clamp(1, crate::scene::memory::MAX_WORKERS);
    // Here the process has one thread (the signal handler's thread, if any, reads no
    // environment), so setting the variable races with nothing.
    std::env::set_var("RAYON_NUM_THREADS", n.to_string());
    n
}

/// Unless [`TABLE_MIB_VAR`] is set: give the exact integrators of `task` their share of the
/// task's table memory (`scene::memory::TASK_TABLES_MIB` split among the integrators it runs at
/// once on `workers` threads, at least 256 MiB each; `--help`, Memory). Time and memory only:
/// the bound changes no output (`integrate::exact::store`).
fn task_table_memory(task: &crate::scene::Task, workers: usize) {
    if std::env::var_os(TABLE_MIB_VAR).is_some() {
        return;
    }
    let mib = crate::scene::memory::task_tables_mib(task, workers);
    // In TABLE_MIB_RANGE by construction (256..=2048 MiB), so never refused.
    let _ = crate::integrate::exact::set_default_table_mib(mib);
}

/// The environment variable setting every exact integrator's table bound, in MiB
/// ([`crate::integrate::exact::set_default_table_mib`]; `--help`'s "Memory" paragraph).
pub(crate) const TABLE_MIB_VAR: &str = "VIBROIMPACT_TABLE_MIB";

/// Rebuilt tables from which the run's note on stderr starts ([`note_table_rebuilds`]): a
/// rebuild costs one eigendecomposition, ~20 ms at 80 elements (`2n = 324`), so a hundred are a
/// second or more of a large model's run.
pub(crate) const REBUILDS_NOTED: u64 = 100;

/// After a task: when its exact integrators built [`REBUILDS_NOTED`] or more contact-state
/// tables again because the table bound had dropped them, one line on stderr with the bound
/// that would have held every state the run entered (the same output in less time; `--help`,
/// Memory). The full 80-element rod with 8 sites over 2000 periods: 249 s under a bound of
/// 256 MiB, 11 s with one that holds its states (docs/performance.md).
fn note_table_rebuilds() {
    use crate::integrate::exact::{default_table_bytes, table_rebuilds, TABLE_MIB_RANGE};
    let (rebuilt, demand) = table_rebuilds();
    if rebuilt < REBUILDS_NOTED {
        return;
    }
    let mib = |b: usize| b.div_ceil(1 << 20);
    let want = mib(demand + demand / 8).max(TABLE_MIB_RANGE.0);
    let advice = if want <= TABLE_MIB_RANGE.1 {
        format!("{TABLE_MIB_VAR}={want} would hold them all")
    } else {
        format!(
            "more than {TABLE_MIB_VAR}={} allows would hold them all",
            TABLE_MIB_RANGE.1
        )
    };
    // Not `eprintln!`: that panics when stderr is closed.
    let _ = std::io::Write::write_fmt(
        &mut std::io::stderr(),
        format_args!(
            "note: {rebuilt} contact-state tables were built again after the bound of {} MiB per \
             integrator had dropped them; the states entered need {} MiB, and {advice} (the same \
             output in less time; --help, Memory)\n",
            mib(default_table_bytes()),
            mib(demand)
        ),
    );
}

/// Apply [`TABLE_MIB_VAR`] when set: the bound of the state tables of every exact integrator
/// of this run (per worker; unset, each task takes its share of 2 GiB, [`task_table_memory`]).
/// Read before any task starts, so no output is begun when the value is refused.
fn table_memory() -> Result<(), String> {
    let Some(v) = std::env::var_os(TABLE_MIB_VAR) else {
        return Ok(());
    };
    let (lo, hi) = crate::integrate::exact::TABLE_MIB_RANGE;
    let text = v.to_string_lossy();
    let refused = || {
        format!(
            "invalid value '{}' for `{TABLE_MIB_VAR}`: allowed an integer number of MiB in {lo}..={hi}",
            crate::files::escape_control(&text)
        )
    };
    let mib: usize = text.trim().parse().map_err(|_| refused())?;
    crate::integrate::exact::set_default_table_mib(mib).map_err(|_| refused())
}

/// The exit code of an error: the [`ErrorKind`] of the first crate error in its chain
/// ([`ErrorKind::of`]), a [`crate::files::FilesError`] by [`crate::files::FilesError::kind`]
/// (bad input 2, I/O 2); 2 for anything else (a clap or serde error is bad input).
pub fn exit_code(e: &anyhow::Error) -> u8 {
    for cause in e.chain() {
        if let Some(f) = cause.downcast_ref::<crate::files::FilesError>() {
            return match f.kind() {
                crate::files::FilesErrorKind::BadInput => ErrorKind::BadInput.exit_code(),
                crate::files::FilesErrorKind::Io => ErrorKind::Io.exit_code(),
            };
        }
    }
    ErrorKind::of(e.as_ref()).exit_code()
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

fn execute(cmd: Command, workers: usize) -> anyhow::Result<()> {
    let json = cmd.json();
    let (run, heading): (Run, String) = match resolve(cmd)? {
        Job::Task {
            model,
            task,
            mut opts,
            heading,
        } => {
            opts.json = json;
            // Every output checked before any work: a run that could not write one writes none.
            task.check_outputs()?;
            task_table_memory(&task, workers);
            let run = crate::scene::run(&model, &task, opts)?;
            (run, heading)
        }
        Job::Merge(m) => (
            merge::prepare(&m.files, &m.out, m.csv.as_deref(), m.svg.as_deref())?,
            String::new(),
        ),
        Job::Export(model) => (crate::scene::export::prepare(&model)?, String::new()),
    };
    // Compute first, then write (all or none), then print: a failing task writes and prints
    // nothing. The written paths go to stderr only, so the documented stdout (text and
    // `--json`) is unchanged (docs/bad-input.md, "Output files").
    let mut run = run;
    let written = run.commit()?;
    for p in &written {
        let _ = std::io::Write::write_fmt(
            &mut std::io::stderr(),
            format_args!("wrote {}\n", p.display()),
        );
    }
    if json {
        say(&format!("{}\n", run.report.json()?))?;
    } else {
        if !heading.is_empty() {
            say(&format!("# {}\n", crate::files::escape_control(&heading)))?;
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
            Command::Map(a) => a.json,
            Command::Random(a) => a.common.json,
            Command::Montecarlo(a) => a.common.json,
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
    let task = task()?;
    crate::scene::check_model(&cfg, &task)?;
    Ok(Job::Task {
        model: cfg,
        task,
        opts: RunOptions::default(),
        heading: String::new(),
    })
}

/// Each subcommand's options into a model and a task.
fn resolve(cmd: Command) -> anyhow::Result<Job> {
    match cmd {
        Command::Modes(a) => {
            // On the beam only the beam's values are checked: `modes` uses no contact and no
            // load, so `--elements 1` is not refused for the default `contact.node = 3`.
            let mut cfg = ModelConfig::default();
            let mut all = a.common.model.assignments();
            if let Some(n) = a.elements {
                all.push(format!("beam.elements={n}"));
            }
            for s in &all {
                set_value(&mut cfg, s)?;
            }
            Task::Modes(ModesTask {})
                .validate_model(&cfg)
                .map_err(SceneError::from)?;
            on_model_cfg(cfg, Task::Modes(ModesTask {}))
        }
        Command::Simulate(a) => quiet(a.progress.quiet, on_model(&a.common.model, || a.task())),
        Command::Orbit(a) => on_model(&a.common.model, || a.task()),
        Command::Lyapunov(a) => quiet(a.progress.quiet, on_model(&a.common.model, || a.task())),
        Command::Continue(a) => quiet(a.progress.quiet, on_model(&a.common.model, || a.task())),
        Command::Curve(a) => on_model(&a.common.model, || a.task()),
        Command::Wear(a) => quiet(a.progress.quiet, on_model(&a.common.model, || a.task())),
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
            if a.shard.is_some() {
                t.shard = a.shard;
            }
            if a.out.is_some() {
                t.out = a.out;
            }
            Ok(Job::Task {
                model: sc.model,
                task: Task::Calibrate(t),
                opts: RunOptions {
                    quiet: a.quiet,
                    ..RunOptions::default()
                },
                heading: String::new(),
            })
        }
        Command::Manifold(a) => on_model(&a.common.model, || a.task()),
        Command::Basin(a) => on_model(&a.common.model, || a.task()),
        Command::Diagram(a) => quiet(a.progress.quiet, on_model(&a.model, || a.task())),
        Command::Map(a) => quiet(a.progress.quiet, on_model(&a.model, || a.task())),
        Command::Merge(a) => Ok(Job::Merge(a)),
        Command::Trajectory(a) => on_model(&a.common.model, || a.task()),
        Command::Psd(a) => on_model(&a.common.model, || a.task()),
        Command::Random(a) => quiet(a.progress.quiet, on_model(&a.common.model, || a.task())),
        Command::Montecarlo(a) => quiet(a.progress.quiet, on_model(&a.common.model, || a.task())),
        Command::Export(a) => {
            let mut cfg = ModelConfig::default();
            a.model.apply(&mut cfg)?;
            Ok(Job::Export(cfg))
        }
        Command::Run(a) => {
            let mut sc = Scene::from_file(&a.scene)?;
            if matches!(sc.task, Task::Calibrate(_)) {
                refuse_varied_sets(&a.set)?;
            }
            let mut m = sc.model.clone();
            for s in &a.set {
                set_value(&mut m, s)?;
            }
            sc.task.validate_model(&m).map_err(SceneError::from)?;
            crate::scene::check_model(&m, &sc.task)?;
            sc.model = m;
            sc.task
                .resolve_scene_paths(&a.scene, a.allow_outside_paths)?;
            // A part named on the command line is written to a file named there too, not over
            // the whole study's document named in the scene.
            if a.shard.is_some() && a.out.is_none() {
                return Err(SceneError::invalid(
                    "out",
                    "absent",
                    "a file given by --out with --shard (the scene's own `out` is the whole study's document)",
                )
                .into());
            }
            sc.task.override_outputs(a.svg, a.csv, a.out)?;
            sc.task.override_shard(a.shard)?;
            Ok(Job::Task {
                model: sc.model,
                task: sc.task,
                opts: RunOptions {
                    quiet: a.quiet,
                    ..RunOptions::default()
                },
                heading: sc.description,
            })
        }
    }
}

/// The model keys every calibration candidate sets (`calibrate::Candidate::apply`): a `--set`
/// of one of them on a calibrate scene was accepted and then overwritten by every candidate.
const CALIBRATE_VARIES: [&str; 6] = [
    "contact.node",
    "contacts.0.node",
    "force.node",
    "force.position_m",
    "beam.omega0",
    "contact.damping",
];

/// Refuse a `--set` of a key the calibration varies (it would be ignored), naming it and the
/// task field that chooses its values.
fn refuse_varied_sets(sets: &[String]) -> Result<(), SceneError> {
    for s in sets {
        let key = s.split_once('=').map_or(s.as_str(), |(k, _)| k).trim();
        if CALIBRATE_VARIES.contains(&key) {
            return Err(SceneError::invalid(
                "--set",
                format!("`{s}`"),
                "a key the calibration does not vary: each candidate sets contact.node, force.node / force.position_m, beam.omega0 and contact.damping (choose them with the task's contact_nodes, positions_m, omega0 and contact_damping)",
            ));
        }
    }
    Ok(())
}

/// `values` as one comma-separated default of an option (`2,3`): clap's `default_values_t`
/// would show `[default: 2 3]`. Built once per parse (the few bytes are kept for the process).
pub(crate) fn comma_list(values: &[f64]) -> &'static str {
    let text: Vec<String> = values.iter().map(f64::to_string).collect();
    Box::leak(text.join(",").into_boxed_str())
}

/// `job` with `--quiet` (no progress bar) set as given.
fn quiet(quiet: bool, job: anyhow::Result<Job>) -> anyhow::Result<Job> {
    let mut job = job?;
    if let Job::Task { opts, .. } = &mut job {
        opts.quiet = quiet;
    }
    Ok(job)
}

fn on_model_cfg(model: ModelConfig, task: Task) -> anyhow::Result<Job> {
    Ok(Job::Task {
        model,
        task,
        opts: RunOptions::default(),
        heading: String::new(),
    })
}
