//! `vibroimpact._core`: the Rust half of the Python module `vibroimpact` (PyO3).
//!
//! The module drives the library's own API, not the command line: a model is a
//! [`vibroimpact::model::ModelConfig`] built from the scene keys (`--set KEY=VALUE`), a task is a
//! [`vibroimpact::scene::Task`] deserialized from its settings (the scene's `task` object, so the
//! same field names, defaults and `deny_unknown_fields` refusals), and it runs through the one
//! runner [`vibroimpact::scene::run`] with `json: true`, so the report's `--json` document is the
//! CLI's. The document is handed to Python both as its text and converted into Python objects
//! whose numeric arrays are numpy arrays, built from `Vec<f64>` / `Vec<i64>` without one Python
//! object per element ([`convert`]).
//!
//! A task runs on a worker thread (kept for the next task) with the GIL released; the calling
//! thread waits in slices of [`POLL`] and calls `check_signals`, so Ctrl-C raises
//! `KeyboardInterrupt` within a slice: it then requests the library's cancel
//! ([`vibroimpact::cancel`]), waits up to [`CANCEL_WAIT`] for the worker to stop, resets the
//! request and raises. A progress callback is called from the waiting thread, with the GIL, with
//! the progress the library's ticks record ([`vibroimpact::cancel::progress`]).

mod convert;

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::sync::{mpsc, Arc, Mutex, OnceLock};
use std::time::Duration;
use vibroimpact::model::ModelConfig;
use vibroimpact::scene::{self, RunOptions, Scene, SceneError, Task};
use vibroimpact::ErrorKind;

create_exception!(
    vibroimpact,
    BadInput,
    PyValueError,
    "The input is wrong (the CLI's exit code 2): a value out of range, an unknown key or field, \
     a malformed scene. The message is the CLI's and names the key and what is allowed."
);
create_exception!(
    vibroimpact,
    NumericalFailure,
    PyRuntimeError,
    "The input is valid but the computation failed (the CLI's exit code 3): Newton did not \
     converge, no impact within the horizon, a non-finite state. The message is the CLI's."
);

/// How long the calling thread waits for the worker before it checks for signals (Ctrl-C):
/// 50 ms, so that a KeyboardInterrupt is raised well within the second the module promises.
const POLL: Duration = Duration::from_millis(50);

/// How long a Ctrl-C waits for the cancelled worker to return before it raises anyway: 2 s (a
/// cancellation point is passed every forcing period, every map iterate and every sweep point,
/// microseconds to milliseconds apart).
const CANCEL_WAIT: Duration = Duration::from_secs(2);

/// The shortest interval between two calls of a progress callback: 100 ms (at most ten a second).
const PROGRESS_EVERY: Duration = Duration::from_millis(100);

/// Stack of the worker thread: 64 MiB, more than the 8 MiB of a main thread, so that no task
/// runs out of stack on the worker where it would not from the CLI.
const WORKER_STACK: usize = 64 << 20;

/// A crate error as the Python exception of its kind, with the CLI's message.
fn py_err(kind: ErrorKind, message: String) -> PyErr {
    match kind {
        ErrorKind::Numerical => NumericalFailure::new_err(message),
        // I/O is exit code 2 on the CLI too.
        ErrorKind::BadInput | ErrorKind::Io => BadInput::new_err(message),
    }
}

fn scene_err(e: SceneError) -> PyErr {
    py_err(e.kind(), e.to_string())
}

fn files_err(e: vibroimpact::files::FilesError) -> PyErr {
    let kind = match e.kind() {
        vibroimpact::files::FilesErrorKind::BadInput => ErrorKind::BadInput,
        vibroimpact::files::FilesErrorKind::Io => ErrorKind::Io,
    };
    py_err(kind, e.to_string())
}

/// A model: the scene's `model` object (the defaults of Table 1 / Appendix A, changed by scene
/// keys).
#[pyclass(module = "vibroimpact._core", name = "ModelConfig", frozen)]
struct PyModel {
    cfg: ModelConfig,
    /// Whether the model assembles (`scene::check_model` for every task but `modes`), found
    /// once per model: the check assembles the whole system, a cost per call otherwise.
    assembles: OnceLock<Result<(), (ErrorKind, String)>>,
}

impl PyModel {
    fn of(cfg: ModelConfig) -> PyModel {
        PyModel {
            cfg,
            assembles: OnceLock::new(),
        }
    }

    /// `scene::check_model` for `task`, its outcome kept for the next task on this model.
    fn check(&self, task: &Task) -> PyResult<()> {
        if matches!(task, Task::Modes(_)) {
            return Ok(());
        }
        self.assembles
            .get_or_init(|| {
                scene::check_model(&self.cfg, task).map_err(|e| (e.kind(), e.to_string()))
            })
            .clone()
            .map_err(|(kind, msg)| py_err(kind, msg))
    }
}

#[pymethods]
impl PyModel {
    /// The default model with the `KEY=VALUE` assignments applied in order and validated once
    /// (the CLI's `--set`; `model=sdof` chooses the s.d.o.f.).
    #[new]
    fn new(assignments: Vec<String>) -> PyResult<PyModel> {
        let mut cfg = ModelConfig::default();
        scene::apply_sets(&mut cfg, &assignments).map_err(scene_err)?;
        Ok(PyModel::of(cfg))
    }

    /// This model with more assignments (as the constructor).
    fn with_sets(&self, assignments: Vec<String>) -> PyResult<PyModel> {
        let mut cfg = self.cfg.clone();
        scene::apply_sets(&mut cfg, &assignments).map_err(scene_err)?;
        Ok(PyModel::of(cfg))
    }

    /// The model as the JSON of a scene's `model` object (every value, defaults included).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.cfg).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// The model kind, `"beam"` or `"sdof"`.
    #[getter]
    fn kind(&self) -> String {
        match self.cfg.model {
            vibroimpact::model::ModelKind::Beam => "beam".into(),
            vibroimpact::model::ModelKind::Sdof => "sdof".into(),
        }
    }
}

/// Read a scene file: its model, its task (as the JSON of the scene's `task` object, output
/// paths resolved against the scene's directory) and its description.
#[pyfunction]
fn read_scene(path: &str) -> PyResult<(PyModel, String, String)> {
    let mut sc = Scene::from_file(path).map_err(scene_err)?;
    sc.task
        .resolve_scene_paths(path, false)
        .map_err(files_err)?;
    let task =
        serde_json::to_string(&sc.task).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok((PyModel::of(sc.model), task, sc.description))
}

/// The task settings with the output paths (`svg`, `csv`, `out`) removed: nothing is written,
/// and `simulate` streams no CSV.
fn without_outputs(task: &Task) -> Result<Task, SceneError> {
    let mut v = serde_json::to_value(task).map_err(|e| SceneError::Malformed {
        source_name: "task".into(),
        message: e.to_string(),
    })?;
    if let Some(o) = v.as_object_mut() {
        for k in ["svg", "csv", "out"] {
            o.remove(k);
        }
    }
    serde_json::from_value(v).map_err(|e| SceneError::Malformed {
        source_name: "task".into(),
        message: e.to_string(),
    })
}

/// What the worker hands back: the `--json` document and the written paths.
type Outcome = Result<(String, Vec<String>), (ErrorKind, String)>;

/// Run `task_json` (a scene's `task` object, tagged by `kind`; `{"kind": "export"}` for the
/// matrices) on `model`, off the GIL. With `write`, the task's output files are written (all or
/// none, as the CLI); without, output paths are dropped before the run. The `--json` document
/// and the written paths. `progress`, if given, is called as `progress(done, total)` (units of
/// the task's progress line) at most every [`PROGRESS_EVERY`], from the calling thread.
#[pyfunction]
#[pyo3(signature = (model, task_json, write=false, progress=None))]
fn run_task(
    py: Python<'_>,
    model: &PyModel,
    task_json: &str,
    write: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<(String, Vec<String>)> {
    let cfg = model.cfg.clone();
    let is_export = serde_json::from_str::<serde_json::Value>(task_json)
        .ok()
        .and_then(|v| {
            v.get("kind")
                .and_then(|k| k.as_str())
                .map(|k| k == "export")
        })
        .unwrap_or(false);
    let task = if is_export {
        None
    } else {
        let t: Task = scene::parse_json(task_json, "task settings").map_err(scene_err)?;
        t.validate_model(&cfg)
            .map_err(|e| scene_err(SceneError::from(e)))?;
        t.validate().map_err(scene_err)?;
        model.check(&t)?;
        Some(if write {
            t.check_outputs().map_err(files_err)?;
            t
        } else {
            without_outputs(&t).map_err(scene_err)?
        })
    };
    if let Some(t) = &task {
        if !TABLE_MEMORY_SET.load(std::sync::atomic::Ordering::Relaxed) {
            // The task's share of its tables on the process's pool, as the CLI's (in
            // TABLE_MIB_RANGE by construction, so never refused).
            let workers = vibroimpact::scene::memory::pool_workers();
            let mib = vibroimpact::scene::memory::task_tables_mib(t, workers);
            let _ = vibroimpact::integrate::exact::set_default_table_mib(mib);
        }
    }
    // Set by the caller when it gives up (Ctrl-C): the worker then writes nothing.
    let abandoned = Arc::new(Mutex::new(false));
    let flag = abandoned.clone();
    let work = move || -> Outcome {
        let err = |e: vibroimpact::Error| (e.kind(), e.to_string());
        let mut run = match &task {
            None => scene::export::prepare(&cfg).map_err(err)?,
            Some(t) => scene::run(
                &cfg,
                t,
                RunOptions {
                    quiet: true,
                    json: true,
                },
            )
            .map_err(err)?,
        };
        let doc = run
            .report
            .json()
            .map_err(|e| (ErrorKind::Numerical, e.to_string()))?;
        let mut written = Vec::new();
        if write {
            let gone = flag.lock().unwrap_or_else(|e| e.into_inner());
            if !*gone {
                let paths = run.commit().map_err(|e| {
                    let kind = match e.kind() {
                        vibroimpact::files::FilesErrorKind::BadInput => ErrorKind::BadInput,
                        vibroimpact::files::FilesErrorKind::Io => ErrorKind::Io,
                    };
                    (kind, e.to_string())
                })?;
                written = paths.iter().map(|p| p.display().to_string()).collect();
            }
        }
        Ok((doc, written))
    };
    // A request left by an earlier task (one that outlived its CANCEL_WAIT) is withdrawn.
    vibroimpact::cancel::reset();
    wait_for(py, work, &abandoned, progress.as_ref())
}

/// A task for a worker thread.
type Job = Box<dyn FnOnce() + Send>;

/// Idle worker threads, each by the sender of its queue. A worker is kept and reused (its
/// stack pages and its allocator arena stay warm: with a new thread per call, 1,000 `orbit`
/// calls cost 1.22x the CPU time of the same solves in Rust, with a kept worker 1.04x;
/// docs/python.md); one still busy with an abandoned task is not here, so a new call never
/// waits behind it.
static IDLE: Mutex<Vec<mpsc::Sender<Job>>> = Mutex::new(Vec::new());

/// At most this many idle workers are kept; a worker finding the list full ends.
const MAX_IDLE: usize = 2;

/// Hand `job` to an idle worker, or to a new one.
fn submit(job: Job) -> PyResult<()> {
    let idle = IDLE.lock().unwrap_or_else(|e| e.into_inner()).pop();
    let job = match idle {
        Some(tx) => match tx.send(job) {
            Ok(()) => return Ok(()),
            Err(mpsc::SendError(job)) => job,
        },
        None => job,
    };
    let (tx, rx) = mpsc::channel::<Job>();
    let mine = tx.clone();
    std::thread::Builder::new()
        .name("vibroimpact-task".into())
        .stack_size(WORKER_STACK)
        .spawn(move || {
            for job in rx.iter() {
                job();
                let mut idle = IDLE.lock().unwrap_or_else(|e| e.into_inner());
                if idle.len() >= MAX_IDLE {
                    break;
                }
                idle.push(mine.clone());
            }
        })
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start the task's thread: {e}")))?;
    tx.send(job)
        .map_err(|_| PyRuntimeError::new_err("the task's thread ended before its task"))
}

/// Run `work` on a worker thread and wait for it with the GIL released, checking for signals
/// every [`POLL`] and calling `progress` with the recorded progress when it changed (at most
/// every [`PROGRESS_EVERY`]); on a Python exception (KeyboardInterrupt, or one raised by
/// `progress`) mark the work `abandoned`, cancel it ([`cancel`]) and raise the exception.
fn wait_for(
    py: Python<'_>,
    work: impl FnOnce() -> Outcome + Send + 'static,
    abandoned: &Arc<Mutex<bool>>,
    progress: Option<&Py<PyAny>>,
) -> PyResult<(String, Vec<String>)> {
    let (tx, rx) = mpsc::channel::<Outcome>();
    submit(Box::new(move || {
        // A panic is caught here so that the worker lives on; the caller reports it.
        let outcome =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(work)).unwrap_or_else(|p| {
                let why = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                Err((
                    ErrorKind::Numerical,
                    format!("internal error: the task panicked: {why}"),
                ))
            });
        let _ = tx.send(outcome);
    }))?;
    let mut rx = rx;
    let mut shown = (0, 0);
    let mut last = std::time::Instant::now();
    loop {
        // The receiver is moved into the detached closure and back (it is `Send`, not `Sync`).
        let (got, back) = py.detach(move || (rx.recv_timeout(POLL), rx));
        rx = back;
        match got {
            Ok(outcome) => return outcome.map_err(|(kind, msg)| py_err(kind, msg)),
            Err(mpsc::RecvTimeoutError::Timeout) => {
                let mut checked = py.check_signals();
                if let (Ok(()), Some(f)) = (&checked, progress) {
                    let now = vibroimpact::cancel::progress();
                    if now != shown && now.1 > 0 && last.elapsed() >= PROGRESS_EVERY {
                        shown = now;
                        last = std::time::Instant::now();
                        checked = f.call1(py, now).map(|_| ());
                    }
                }
                if let Err(e) = checked {
                    *abandoned.lock().unwrap_or_else(|e| e.into_inner()) = true;
                    cancel(py, rx);
                    return Err(e);
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err(
                    "internal error: the task's thread ended without a result",
                ))
            }
        }
    }
}

/// Request the library's cancel, wait up to [`CANCEL_WAIT`] (GIL released) for the worker's
/// outcome on `rx` (dropped: the caller raises), and withdraw the request.
fn cancel(py: Python<'_>, rx: mpsc::Receiver<Outcome>) {
    vibroimpact::cancel::request();
    py.detach(move || {
        let _ = rx.recv_timeout(CANCEL_WAIT);
    });
    vibroimpact::cancel::reset();
}

/// Every valid model key (`--set` keys), sorted.
#[pyfunction]
fn valid_keys() -> Vec<String> {
    scene::valid_keys()
}

/// A JSON document as Python objects: objects as dicts, rectangular arrays of numbers as numpy
/// arrays (int64 when every number is an integer, else float64), anything else as lists.
#[pyfunction]
fn to_python<'py>(py: Python<'py>, doc: &str) -> PyResult<Bound<'py, PyAny>> {
    let v: serde_json::Value =
        serde_json::from_str(doc).map_err(|e| PyValueError::new_err(e.to_string()))?;
    convert::value(py, &v)
}

/// The array of records at the JSON pointer `pointer` (`/events`) of `doc` as columns: a dict
/// of field name -> numpy array (float64, int64, or bool) or list (strings, nested values),
/// one entry per record; a field absent from a record is NaN (float columns) or None.
#[pyfunction]
fn columns<'py>(py: Python<'py>, doc: &str, pointer: &str) -> PyResult<Bound<'py, PyAny>> {
    let v: serde_json::Value =
        serde_json::from_str(doc).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let rows = v
        .pointer(pointer)
        .and_then(|r| r.as_array())
        .ok_or_else(|| PyValueError::new_err(format!("no array of records at `{pointer}`")))?;
    convert::columns(py, rows)
}

/// Whether `set_table_memory` has set the table bound: then every task keeps it; until then
/// each task takes its share of the task's tables, as the CLI (`scene::memory::task_tables_mib`).
static TABLE_MEMORY_SET: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Set the bound of the state tables of every exact integrator built from now on, in MiB
/// (16..=16384): the CLI's `VIBROIMPACT_TABLE_MIB` (`integrate::exact::set_default_table_mib`).
/// Until it is called, and again after `None`, each task takes its share of 2 GiB, as the
/// CLI's. Time and memory change, never a result.
#[pyfunction]
#[pyo3(signature = (mib=None))]
fn set_table_memory(mib: Option<i64>) -> PyResult<()> {
    let Some(mib) = mib else {
        TABLE_MEMORY_SET.store(false, std::sync::atomic::Ordering::Relaxed);
        return Ok(());
    };
    let (lo, hi) = vibroimpact::integrate::exact::TABLE_MIB_RANGE;
    let refused = || {
        BadInput::new_err(format!(
            "invalid value '{mib}' for `table_memory`: allowed an integer number of MiB in {lo}..={hi}"
        ))
    };
    let mib = usize::try_from(mib).map_err(|_| refused())?;
    vibroimpact::integrate::exact::set_default_table_mib(mib).map_err(|_| refused())?;
    TABLE_MEMORY_SET.store(true, std::sync::atomic::Ordering::Relaxed);
    Ok(())
}

/// What the table bounds cost this process so far (`integrate::exact::table_rebuilds`): the
/// tables built again after a bound dropped them, and the MiB (rounded up) one integrator would
/// have held with every state it entered kept.
#[pyfunction]
fn table_rebuilds() -> (u64, usize) {
    let (n, bytes) = vibroimpact::integrate::exact::table_rebuilds();
    (n, bytes.div_ceil(1 << 20))
}

/// The extension module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyModel>()?;
    m.add_function(wrap_pyfunction!(read_scene, m)?)?;
    m.add_function(wrap_pyfunction!(run_task, m)?)?;
    m.add_function(wrap_pyfunction!(valid_keys, m)?)?;
    m.add_function(wrap_pyfunction!(to_python, m)?)?;
    m.add_function(wrap_pyfunction!(columns, m)?)?;
    m.add_function(wrap_pyfunction!(set_table_memory, m)?)?;
    m.add_function(wrap_pyfunction!(table_rebuilds, m)?)?;
    m.add("BadInput", m.py().get_type::<BadInput>())?;
    m.add("NumericalFailure", m.py().get_type::<NumericalFailure>())?;
    Ok(())
}
