//! Every task of the command line accepts every model (the one engine: `docs/architecture.md`,
//! "Tasks"), through the binary.
//!
//! The models, beyond the paper's rod: a two-site beam (a second site at node 2 with equal gaps
//! 1.5: mirror symmetric), a one-sided s.d.o.f. (no site-2 stop), a preloaded s.d.o.f. face
//! (gap -0.2, its own stiffness ratio 40), base excitation of the beam, and a phased second load
//! on the beam. Loads and base excitation change sign under the half-period shift, so the base
//! and phased beams are mirror symmetric too; the two s.d.o.f. models are not (a site's two faces
//! differ).
//!
//! Every task runs on every model with small-cost arguments: each run exits 0, or 3 (a numerical
//! failure) with its cause on stderr; never 2 (a refused input) nor a panic. The documented
//! refusals are checked as refusals: an option that needs mirror symmetry (`orbit --mirror`,
//! `continue --asymmetric`, `trajectory --mirror`, `wear --asymmetric`, `wear --mirror`) on an
//! asymmetric model exits 2 naming the option and saying that the model is not mirror symmetric;
//! `calibrate` (which varies a beam's contact node and force position) on an s.d.o.f. exits 2
//! naming `model`. On a symmetric model those options are accepted, and where the model has an
//! asymmetric orbit or a mirror image to draw they give it (checked against the plain run in
//! `every_model_mirror.rs`).
//!
//! Every run is made in a fresh temporary directory (the working directory of the binary), and
//! every figure goes there.

use crate::support::cli;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};
use vibroimpact::model::{ModelConfig, ModelKind};

/// A model of the matrix: its command-line flags, the same model as a scene's `model` object
/// (for `calibrate`, which takes its model from a scene only), whether it is the s.d.o.f., and
/// whether it is mirror symmetric.
pub(super) struct Model {
    name: &'static str,
    pub(super) flags: &'static [&'static str],
    scene: &'static str,
    sdof: bool,
    symmetric: bool,
    /// A forcing frequency with a period-one saddle (one real unstable multiplier), where
    /// `manifold` computes (found by scanning `manifold --omega W --length 1`: 0.05 steps on
    /// 4..7.5 for the beams, 0.5..5 for the s.d.o.f.).
    saddle: f64,
}

pub(super) const MODELS: [Model; 5] = [
    Model {
        name: "two-site beam",
        flags: &[
            "--set",
            "contacts.1.node=2",
            "--set",
            "contacts.1.gap_pos=1.5",
            "--set",
            "contacts.1.gap_neg=1.5",
        ],
        scene: r#"{"contacts": [{"node": 3}, {"node": 2, "gap_pos": 1.5, "gap_neg": 1.5}]}"#,
        sdof: false,
        symmetric: true,
        saddle: 5.3,
    },
    Model {
        name: "one-sided sdof",
        flags: &["--model", "sdof", "--set", "contact.gap2=none"],
        scene: r#"{"model": "sdof", "contact": {"gap2": "none"}}"#,
        sdof: true,
        symmetric: false,
        saddle: 2.95,
    },
    Model {
        name: "preloaded sdof",
        flags: &[
            "--model",
            "sdof",
            "--set",
            "contact.gap1=-0.2",
            "--set",
            "sdof.w2_1=40",
        ],
        scene: r#"{"model": "sdof", "contact": {"gap1": -0.2}, "sdof": {"w2_1": 40}}"#,
        sdof: true,
        symmetric: false,
        saddle: 0.95,
    },
    Model {
        name: "base excitation",
        flags: &["--set", "base.amplitude=0.05"],
        scene: r#"{"base": {"amplitude": 0.05}}"#,
        sdof: false,
        symmetric: true,
        saddle: 5.0,
    },
    Model {
        name: "phased load",
        flags: &[
            "--set",
            "loads.1.node=4",
            "--set",
            "loads.1.amplitude=2",
            "--set",
            "loads.1.phase=0.5",
        ],
        scene: r#"{"loads": [{"node": 4, "amplitude": 2, "phase": 0.5}]}"#,
        sdof: false,
        symmetric: true,
        saddle: 5.25,
    },
];

/// What a run must do.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Expect {
    /// Exit 0, or 3 with the cause of the numerical failure.
    Runs,
    /// As `Runs` on a mirror-symmetric model; on any other exit 2 naming the option (its scene
    /// key) and saying the model is not mirror symmetric.
    NeedsMirror(&'static str),
    /// As `Runs` on a beam; on an s.d.o.f. exit 2 naming `model`.
    BeamOnly,
}

/// One cell of the matrix.
struct Cell {
    model: &'static str,
    task: &'static str,
    args: Vec<String>,
    expect: Expect,
    symmetric: bool,
    sdof: bool,
    /// Files an exit 0 must have written.
    files: Vec<PathBuf>,
}

/// The result of one run: exit code (`None`: killed by a signal or by the timeout), stdout,
/// stderr, wall time.
pub(super) struct Ran {
    pub(super) code: Option<i32>,
    pub(super) stdout: String,
    pub(super) stderr: String,
    secs: f64,
}

/// Longest a single run may take: every cell takes well under 10 s in release (the slowest,
/// `calibrate`, 2.4-4.1 s measured); a run past this is hung and counted as a failure.
const RUN_TIMEOUT: Duration = Duration::from_secs(120);

/// Run the binary with `args` in `dir`, killing it (by its handle) after [`RUN_TIMEOUT`].
pub(super) fn run_in(dir: &Path, args: &[String]) -> Ran {
    use std::io::Read;
    let t0 = Instant::now();
    let mut child = cli::bin()
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn vibroimpact");
    // Drain both pipes on their own threads so a large output cannot block the child.
    let mut out_pipe = child.stdout.take().unwrap();
    let mut err_pipe = child.stderr.take().unwrap();
    let out_t = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = out_pipe.read_to_end(&mut s);
        s
    });
    let err_t = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = err_pipe.read_to_end(&mut s);
        s
    });
    let status = loop {
        if let Some(st) = child.try_wait().expect("wait for vibroimpact") {
            break Some(st);
        }
        if t0.elapsed() > RUN_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let stdout = String::from_utf8_lossy(&out_t.join().unwrap()).into_owned();
    let stderr = String::from_utf8_lossy(&err_t.join().unwrap()).into_owned();
    Ran {
        code: status.and_then(|s| s.code()),
        stdout,
        stderr,
        secs: t0.elapsed().as_secs_f64(),
    }
}

/// Run every argument list in `dir` on `workers` threads; the results in input order.
fn run_all(dir: &Path, jobs: &[Vec<String>], workers: usize) -> Vec<Ran> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Ran>>> = Mutex::new((0..jobs.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                if i >= jobs.len() {
                    break;
                }
                let r = run_in(dir, &jobs[i]);
                results.lock().unwrap()[i] = Some(r);
            });
        }
    });
    results
        .into_inner()
        .unwrap()
        .into_iter()
        .map(|r| r.expect("every job ran"))
        .collect()
}

/// Owned arguments: `line` split at whitespace, then `extra`.
pub(super) fn args(line: &str, extra: &[&str]) -> Vec<String> {
    let mut a = cli::w(line);
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

/// One model's row of the matrix as it is built: the model, its small-cost parameters, where its
/// outputs go, and the cells so far.
struct Row<'a> {
    dir: &'a Path,
    mi: usize,
    m: &'a Model,
    /// Forcing frequencies with impacts: the beam's 6.3 (the paper's Fig. 2 range), the
    /// s.d.o.f.'s 2.0.
    w: f64,
    w2: f64,
    /// A second parameter the model uses, and two values of it: the s.d.o.f.'s load is
    /// `sdof.beta` (it ignores the beam's `force.amplitude`).
    p2: &'static str,
    a2: f64,
    b2: f64,
    cells: Vec<Cell>,
}

impl<'a> Row<'a> {
    fn new(dir: &'a Path, mi: usize, m: &'a Model) -> Self {
        let (w, w2) = if m.sdof { (2.0, 2.2) } else { (6.3, 6.35) };
        let (p2, a2, b2) = if m.sdof {
            ("sdof.beta", 50.0, 51.0)
        } else {
            ("force.amplitude", 5.0, 6.0)
        };
        Row {
            dir,
            mi,
            m,
            w,
            w2,
            p2,
            a2,
            b2,
            cells: Vec::new(),
        }
    }

    /// An output file of this model in `dir`.
    fn file(&self, name: &str) -> PathBuf {
        self.dir.join(format!("m{}-{name}", self.mi))
    }

    /// A cell of `task` run with `a`, then the model's flags.
    fn add(&mut self, task: &'static str, mut a: Vec<String>, expect: Expect, files: Vec<PathBuf>) {
        a.extend(self.m.flags.iter().map(|s| s.to_string()));
        self.push(task, a, expect, files);
    }

    /// A cell of `task` run with `args` as they are.
    fn push(&mut self, task: &'static str, args: Vec<String>, expect: Expect, files: Vec<PathBuf>) {
        self.cells.push(Cell {
            model: self.m.name,
            task,
            args,
            expect,
            symmetric: self.m.symmetric,
            sdof: self.m.sdof,
            files,
        });
    }
}

/// `modes`, `simulate`, `orbit` (plain, `--mirror` and the census `--search`) and `lyapunov`.
fn orbit_cells(r: &mut Row) {
    use Expect::*;
    let w = r.w;
    r.add("modes", args("modes", &[]), Runs, vec![]);
    r.add(
        "simulate",
        args(&format!("simulate --omega {w} --periods 5"), &[]),
        Runs,
        vec![],
    );
    r.add(
        "orbit",
        args(&format!("orbit --omega {w} --section time"), &[]),
        Runs,
        vec![],
    );
    r.add(
        "orbit --mirror",
        args(&format!("orbit --omega {w} --section time --mirror"), &[]),
        NeedsMirror("mirror"),
        vec![],
    );
    r.add(
        "orbit --search",
        args(
            &format!("orbit --omega {w} --search --period 2 --starts 8 --transient 50"),
            &[],
        ),
        Runs,
        vec![],
    );
    r.add(
        "lyapunov",
        args(
            &format!("lyapunov --omega {w} --iterates 100 --transient 50"),
            &[],
        ),
        Runs,
        vec![],
    );
}

/// `continue` (pseudo-arclength with a figure and work-rates, branch switching, `--asymmetric`)
/// and `curve` (grazing, symmetry breaking).
fn continuation_cells(r: &mut Row) {
    use Expect::*;
    let (w, w2, p2, b2) = (r.w, r.w2, r.p2, r.b2);
    let cont = format!("continue --from {w} --to {w2} --step 0.02 --section time");
    let cont_svg = r.file("continue.svg");
    r.add(
        "continue --arclength --svg --work-rate",
        args(
            &format!("{cont} --arclength --work-rate --svg"),
            &[&cli::p(&cont_svg)],
        ),
        Runs,
        vec![cont_svg.clone()],
    );
    r.add(
        "continue --switch",
        args(&format!("{cont} --switch 1"), &[]),
        Runs,
        vec![],
    );
    r.add(
        "continue --asymmetric",
        args(&format!("{cont} --asymmetric"), &[]),
        NeedsMirror("asymmetric"),
        vec![],
    );
    r.add(
        "curve",
        args(
            &format!(
                "curve --kind grazing --param2 {p2} --from2 {b2} --to2 {} --start {w} \
                 --search 0.2 --steps 3",
                b2 + 0.1
            ),
            &[],
        ),
        Runs,
        vec![],
    );
    r.add(
        "curve --kind symmetry_breaking",
        args(
            &format!(
                "curve --kind symmetry_breaking --param2 {p2} --from2 {b2} --to2 {} \
                 --start {w} --search 0.2 --steps 3",
                b2 + 0.1
            ),
            &[],
        ),
        NeedsMirror("kind"),
        vec![],
    );
}

/// The figure tasks: `diagram`, `map`, `trajectory` (plain and `--mirror`) and `psd`.
fn figure_cells(r: &mut Row) {
    use Expect::*;
    let (w, w2, p2, a2, b2) = (r.w, r.w2, r.p2, r.a2, r.b2);
    r.add(
        "diagram",
        args(
            &format!("diagram --from {w} --to {w2} --steps 3 --transient 20 --keep 10"),
            &[],
        ),
        Runs,
        vec![],
    );
    r.add(
        "map",
        args(
            &format!(
                "map --from {w} --to {w2} --steps 2 --param2 {p2} --from2 {a2} --to2 {b2} \
                 --steps2 2 --transient 20 --iterates 40"
            ),
            &[],
        ),
        Runs,
        vec![],
    );
    r.add(
        "trajectory",
        args(
            &format!("trajectory --omega {w} --periods 2 --transient 10"),
            &[],
        ),
        Runs,
        vec![],
    );
    r.add(
        "trajectory --mirror",
        args(
            &format!("trajectory --omega {w} --periods 2 --transient 10 --mirror"),
            &[],
        ),
        NeedsMirror("mirror"),
        vec![],
    );
    r.add(
        "psd",
        args(&format!("psd --omega {w} --periods 16 --transient 10"), &[]),
        Runs,
        vec![],
    );
}

/// `wear` (with figures and phase orbits, `--asymmetric`, `--mirror`) and `calibrate`.
fn wear_and_calibrate_cells(r: &mut Row) {
    use Expect::*;
    let w = r.w;
    let wear = format!("wear --omega {w} --to-gap 1.05 --step 0.025 --transient 100");
    let wear_svg = r.file("wear");
    r.add(
        "wear --svg --orbits-at",
        args(
            &format!("{wear} --orbits-at 1.02 --svg"),
            &[&cli::p(&wear_svg)],
        ),
        Runs,
        vec![r.file("wear-ratio.svg")],
    );
    r.add(
        "wear --asymmetric",
        args(&format!("{wear} --asymmetric"), &[]),
        NeedsMirror("asymmetric"),
        vec![],
    );
    r.add(
        "wear --mirror",
        args(&format!("{wear} --mirror"), &[]),
        NeedsMirror("mirror"),
        vec![],
    );
    let scene = format!(
        r#"{{"model": {}, "task": {{"kind": "calibrate", "contact_nodes": [3], "positions_m": [0.3], "omega0": ["fe_fundamental"], "second_stage": 0}}}}"#,
        r.m.scene
    );
    let scene_path = cli::write(r.dir, &format!("m{}-calibrate.json", r.mi), &scene);
    // `calibrate` takes its model from the scene only (no --model/--set): pushed as is.
    r.push(
        "calibrate",
        args("calibrate --quiet --scene", &[&scene_path]),
        BeamOnly,
        vec![],
    );
}

/// `manifold` (at an impacting frequency and at a saddle), `basin`, `random`, `montecarlo` and
/// `export`.
fn manifold_random_and_export_cells(r: &mut Row) {
    use Expect::*;
    let w = r.w;
    let vary = if r.m.sdof {
        "sdof.zeta=normal:0.005,0.0001"
    } else {
        "contact.stiffness=normal:123750,100"
    };
    r.add(
        "manifold",
        args(&format!("manifold --omega {w} --length 1"), &[]),
        Runs,
        vec![],
    );
    r.add(
        "manifold at a saddle",
        args(&format!("manifold --omega {} --length 1", r.m.saddle), &[]),
        Runs,
        vec![],
    );
    r.add(
        "basin",
        args(
            &format!("basin --omega {w} --grid 4 --max-iter 50 --length 0"),
            &[],
        ),
        Runs,
        vec![],
    );
    r.add(
        "random",
        args(
            "random --band 0.2,8 --rms 0.015 --seed 3 --batch-factor 5 --transient-factor 0.5",
            &[],
        ),
        Runs,
        vec![],
    );
    r.add(
        "montecarlo",
        args(
            "montecarlo --band 0.2,8 --rms 0.015 --seed 4 --samples 2 --batch-factor 0.05 \
             --transient-factor 0.5 --quiet --vary",
            &[vary],
        ),
        Runs,
        vec![],
    );
    r.add("export", args("export", &[]), Runs, vec![]);
}

/// The cells of the matrix: every task on every model, with small-cost arguments (those of the
/// matrix script the refactor was checked with), outputs in `dir`.
fn cells(dir: &Path) -> Vec<Cell> {
    let mut cells = Vec::new();
    for (mi, m) in MODELS.iter().enumerate() {
        let mut r = Row::new(dir, mi, m);
        orbit_cells(&mut r);
        continuation_cells(&mut r);
        figure_cells(&mut r);
        wear_and_calibrate_cells(&mut r);
        manifold_random_and_export_cells(&mut r);
        cells.extend(r.cells);
    }
    cells
}

/// Whether a failed run's stderr names its cause: `error: numerical failure: <cause>` with a
/// cause of a few words.
fn names_a_cause(stderr: &str) -> bool {
    stderr
        .lines()
        .find_map(|l| l.split_once("numerical failure:"))
        .is_some_and(|(_, cause)| cause.split_whitespace().count() >= 3)
}

/// Check one cell's run against its expectation; `Err` says what is wrong.
fn check(c: &Cell, r: &Ran) -> Result<(), String> {
    if r.stderr.contains("panicked") || r.code == Some(101) {
        return Err(format!("panic: {}", r.stderr));
    }
    let refused_because = match c.expect {
        Expect::NeedsMirror(key) if !c.symmetric => Some((key, "mirror symmetric")),
        Expect::BeamOnly if c.sdof => Some(("model", "beam")),
        _ => None,
    };
    match (refused_because, r.code) {
        (Some((key, why)), Some(2)) => {
            let named = r.stderr.contains(&format!("`{key}`"));
            if !(named && r.stderr.contains(why) && r.stdout.is_empty()) {
                return Err(format!(
                    "refused without naming `{key}` and saying \"{why}\" (or with output): {}",
                    r.stderr
                ));
            }
            Ok(())
        }
        (Some(_), code) => Err(format!(
            "exit {code:?}, expected the refusal (2): {}",
            r.stderr
        )),
        (None, Some(0)) => {
            for f in &c.files {
                if !f.exists() {
                    return Err(format!("exit 0 but {} was not written", f.display()));
                }
            }
            if r.stdout.trim().is_empty() {
                return Err("exit 0 with nothing on stdout".into());
            }
            Ok(())
        }
        (None, Some(3)) if names_a_cause(&r.stderr) => Ok(()),
        (None, Some(3)) => Err(format!("exit 3 without a cause: {}", r.stderr)),
        (None, code) => Err(format!("exit {code:?}: {}", r.stderr)),
    }
}

/// Every task on every model (25 per model, 125 runs): exits 0 or 3 with a cause, or the
/// documented refusal (exit 2, saying why), never another 2 nor a panic. The matrix of exit
/// codes is printed. Run on three threads: the runs take ~20 s of CPU in release (measured; the
/// three beam `calibrate` runs ~10 s of it).
#[test]
fn every_task_runs_on_every_model() {
    let dir = cli::temp_dir("every-model");
    let cells = cells(&dir);
    let jobs: Vec<Vec<String>> = cells.iter().map(|c| c.args.clone()).collect();
    let t0 = Instant::now();
    let ran = run_all(&dir, &jobs, 3);
    let mut failures = Vec::new();
    println!(
        "{:<40} {}",
        "task",
        MODELS.map(|m| format!("{:>16}", m.name)).join("")
    );
    let tasks: Vec<&str> = cells
        .iter()
        .filter(|c| c.model == MODELS[0].name)
        .map(|c| c.task)
        .collect();
    for task in &tasks {
        let mut row = format!("{task:<40} ");
        for m in &MODELS {
            let (i, c) = cells
                .iter()
                .enumerate()
                .find(|(_, c)| c.model == m.name && c.task == *task)
                .expect("every model has every task");
            let r = &ran[i];
            let code = r.code.map_or("killed".to_string(), |c| c.to_string());
            row.push_str(&format!("{:>16}", format!("{code} ({:.1} s)", r.secs)));
            if let Err(e) = check(c, r) {
                failures.push(format!(
                    "{} | {}: {e}\n  args: {}",
                    c.model,
                    c.task,
                    c.args.join(" ")
                ));
            }
        }
        println!("{row}");
    }
    println!(
        "{} runs in {:.1} s",
        cells.len(),
        t0.elapsed().as_secs_f64()
    );
    // The matrix is complete: every model has the same tasks.
    assert_eq!(cells.len(), MODELS.len() * tasks.len());
    assert!(
        failures.is_empty(),
        "{} failing cells:\n{}",
        failures.len(),
        failures.join("\n")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The model of a flag list: `--model X` is `model=X`, `--set K=V` is `K=V`, applied in order
/// (as the command line applies them).
fn model_of_flags(flags: &[&str]) -> ModelConfig {
    let sets: Vec<String> = flags
        .chunks(2)
        .map(|f| match f {
            ["--model", kind] => format!("model={kind}"),
            ["--set", kv] => kv.to_string(),
            other => panic!("unexpected flags {other:?}"),
        })
        .collect();
    let mut cfg = ModelConfig::default();
    vibroimpact::scene::apply_sets(&mut cfg, &sets).unwrap();
    cfg.normalize();
    cfg
}

/// The matrix's models are what the matrix takes them for: each model's scene object (the
/// `calibrate` scene) states the same model as its flags, its kind is the one claimed, and the
/// library's `is_mirror_symmetric` agrees with the symmetry stated here from the documented
/// definition (a site's two faces equal; loads and base never break it).
#[test]
fn matrix_models_are_stated_alike_and_classified_as_documented() {
    for m in &MODELS {
        let cfg = model_of_flags(m.flags);
        let mut scene: ModelConfig = serde_json::from_str(m.scene).unwrap();
        scene.normalize();
        assert_eq!(scene, cfg, "{}: scene and flags differ", m.name);
        assert_eq!(cfg.model == ModelKind::Sdof, m.sdof, "{}", m.name);
        let sys = cfg.build().unwrap();
        assert_eq!(sys.is_mirror_symmetric(), m.symmetric, "{}", m.name);
    }
}

/// `basin` at a period-one saddle of every model (each model's `saddle`, where `manifold` exits 0)
/// exits 0 or 3 with the cause (the exit-code table of `docs/bad-input.md`: 3 is "a numerical
/// failure of a valid input: ... no saddle / not a saddle ..."), never 2: a valid `--omega` whose
/// saddle has no stable focus nearby is a property of the dynamics, like the missing saddle that
/// the same task reports with exit 3.
///
/// Fails on the beam models at the time of writing: `basin` refuses the omega with exit 2
/// (`invalid value 5.3 for `omega`: allowed an omega where stable foci are found next to the
/// saddle`, `src/scene/basin.rs`, `resolve`), on the paper's s.d.o.f. too (`basin --model sdof
/// --omega 2.8 --grid 4 --max-iter 50`). The two s.d.o.f. models of the matrix have foci at
/// their saddle and exit 0.
#[test]
fn basin_at_a_saddle_of_every_model_exits_0_or_3() {
    let dir = cli::temp_dir("every-model-basin");
    let jobs: Vec<Vec<String>> = MODELS
        .iter()
        .map(|m| {
            let mut a = args(
                &format!(
                    "basin --omega {} --grid 4 --max-iter 50 --length 0",
                    m.saddle
                ),
                &[],
            );
            a.extend(m.flags.iter().map(|s| s.to_string()));
            a
        })
        .collect();
    let ran = run_all(&dir, &jobs, 3);
    let mut failures = Vec::new();
    for ((m, a), r) in MODELS.iter().zip(&jobs).zip(&ran) {
        let c = Cell {
            model: m.name,
            task: "basin at a saddle",
            args: a.clone(),
            expect: Expect::Runs,
            symmetric: m.symmetric,
            sdof: m.sdof,
            files: vec![],
        };
        println!("{:<16} basin at {}: exit {:?}", m.name, m.saddle, r.code);
        if let Err(e) = check(&c, r) {
            failures.push(format!(
                "{} | {}: {e}\n  args: {}",
                c.model,
                c.task,
                a.join(" ")
            ));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        failures.is_empty(),
        "{} failing:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
