//! The [`TaskMemory`] of each subcommand, from the caps where they are enforced.

use super::*;
use crate::continuation::curve::MAX_CURVE_POINTS;
use crate::continuation::MAX_BRANCH_POINTS;
use crate::files::{DOCUMENT_MAX_BYTES, SCENE_MAX_BYTES};
use crate::manifold::MAX_MANIFOLD_POINTS;
use crate::random::study::{MAX_SAMPLE_WORKERS, MONTECARLO_BYTES};
use crate::random::SAMPLE_LOAD_BYTES;
use crate::simulation::PRODUCTS_BYTES;

fn term(what: String, count: u64, item_bytes: usize) -> Storage {
    Storage {
        what,
        count,
        item_bytes,
    }
}

fn model() -> (String, u64) {
    ("the model and small records".into(), MODEL_BYTES as u64)
}

/// The memory of subcommand `name` (one of [`TASKS`]), `None` for another name.
pub fn task(name: &str) -> Option<TaskMemory> {
    single(name)
        .or_else(|| parallel(name))
        .or_else(|| other(name))
}

/// A task of the model and its storage: `integrators` alive at once.
fn mk(
    task: &'static str,
    grows_with: String,
    integrators: usize,
    storage: Vec<Storage>,
    enforced: &'static str,
) -> TaskMemory {
    TaskMemory {
        task,
        grows_with,
        integrators,
        fixed: vec![model()],
        storage,
        enforced,
    }
}

impl TaskMemory {
    /// The task's integrator takes its frequent switches by transition products
    /// ([`PRODUCTS_BYTES`]): it reads only the switches' events.
    fn with_products(mut self) -> TaskMemory {
        let what = "the transition products of the frequent switches of a many-site rod";
        let bytes = PRODUCTS_BYTES as u64;
        self.fixed.push((what.into(), bytes));
        self
    }
}

fn workers() -> String {
    format!("the worker threads (at most {MAX_WORKERS})")
}

/// The tasks of one integrator (or none).
fn single(name: &str) -> Option<TaskMemory> {
    let ct = count_text;
    let m = mk;
    Some(match name {
        "modes" | "export" => m(
            if name == "modes" { "modes" } else { "export" },
            format!(
                "beam.elements (at most {})",
                crate::model::validate::MAX_ELEMENTS
            ),
            0,
            vec![],
            "ModelConfig::validate (exit 2)",
        ),
        "simulate" => {
            let ev = crate::scene::simulate::MAX_JSON_EVENTS;
            m(
                "simulate",
                format!("the contact states entered and, with --json, the contact switches kept (periods - transient <= {}, at most {} switches; the CSV is streamed)", ct(crate::scene::simulate::MAX_JSON_PERIODS), ct(ev)),
                1,
                vec![term("the kept switches".into(), ev, EVENT_ITEM_BYTES)],
                "SimulateTask::validate and simulate_into (exit 2 naming periods)",
            )
            .with_products()
        }
        "lyapunov" => m(
            "lyapunov",
            "the contact states entered (the iterates are averaged, not kept)".into(),
            1,
            vec![],
            "LyapunovTask::validate (exit 2)",
        ),
        "psd" => {
            let s = crate::scene::psd::MAX_SAMPLES;
            m(
                "psd",
                format!("the samples (periods * samples_per_period <= {})", ct(s)),
                1,
                vec![term("the samples".into(), s, PSD_ITEM_BYTES)],
                "PsdTask::validate (exit 2 naming periods)",
            )
        }
        "random" => TaskMemory {
            task: "random",
            grows_with: format!(
                "the load samples (at most {})",
                ct(crate::random::MAX_LOAD_SAMPLES as u64)
            ),
            integrators: 1,
            fixed: vec![
                model(),
                (
                    "the load and its inverse FFT".into(),
                    SAMPLE_LOAD_BYTES as u64,
                ),
            ],
            storage: vec![],
            enforced: "random::synthesize (exit 2 naming batch_factor)",
        },
        _ => return None,
    })
}

/// The tasks with a worker pool (their census, values, cells or candidates).
fn parallel(name: &str) -> Option<TaskMemory> {
    let ct = count_text;
    let w = MAX_WORKERS;
    let m = mk;
    let workers = workers();
    Some(match name {
        "orbit" => m(
            "orbit",
            format!("the contact states entered and {workers} of a census"),
            w,
            vec![],
            "census::check_census_of (exit 2 naming starts)",
        ),
        "continue" => m(
            "continue",
            format!(
                "the branch points (at most {}) and {workers} of a census",
                ct(MAX_BRANCH_POINTS as u64)
            ),
            w,
            vec![term(
                "the branch points".into(),
                MAX_BRANCH_POINTS as u64,
                BRANCH_ITEM_BYTES,
            )],
            "the branch's end at continuation::MAX_BRANCH_POINTS",
        ),
        "curve" => m(
            "curve",
            format!(
                "the curve points (at most {}) and {workers} of a census",
                MAX_CURVE_POINTS
            ),
            w,
            vec![term(
                "the curve points".into(),
                MAX_CURVE_POINTS as u64,
                BRANCH_ITEM_BYTES,
            )],
            "the curve's end at continuation::curve::MAX_CURVE_POINTS",
        ),
        "diagram" => {
            let p = crate::scene::diagram::MAX_POINTS as u64;
            m(
                "diagram",
                format!("the kept points (steps * keep <= {}) and the worker threads (--threads, at most {w})", ct(p)),
                w,
                vec![term("the kept points".into(), p, DIAGRAM_ITEM_BYTES)],
                "DiagramTask::validate (exit 2 naming keep, threads)",
            )
        }
        "trajectory" => {
            let s = crate::scene::trajectory::MAX_SAMPLES;
            m(
                "trajectory",
                format!("the samples of all curves (curves * periods * samples_per_period <= {}) and one worker per curve (at most {w})", ct(s)),
                w,
                vec![term("the samples".into(), s, TRAJECTORY_ITEM_BYTES)],
                "TrajectoryTask::validate (exit 2 naming periods)",
            )
        }
        "wear" => {
            let s = crate::scene::checks::MAX_WEAR_STEPS as u64;
            m(
                "wear",
                format!(
                    "the steps of the gap path (to_gap / step <= {}) and {workers} of a census",
                    ct(s)
                ),
                w,
                vec![term("the path's steps".into(), s, WEAR_ITEM_BYTES)],
                "WearTask::validate (exit 2 naming step)",
            )
        }
        "calibrate" => {
            let c = crate::scene::calibrate::MAX_CANDIDATES as u64;
            m(
                "calibrate",
                format!(
                    "the candidates (at most {c}, {} in the second stage) and {workers}",
                    crate::scene::calibrate::MAX_SECOND_STAGE
                ),
                w,
                vec![term(
                    "the candidates' results".into(),
                    c,
                    CANDIDATE_ITEM_BYTES,
                )],
                "CalibrateTask::validate (exit 2 naming the list or second_stage)",
            )
        }
        "manifold" => m(
            "manifold",
            format!(
                "the points of the four half-manifolds (at most {} each) and {workers} of a census",
                ct(MAX_MANIFOLD_POINTS as u64)
            ),
            w,
            vec![term(
                "the half-manifolds' points".into(),
                4 * MAX_MANIFOLD_POINTS as u64,
                MANIFOLD_ITEM_BYTES,
            )],
            "the growth's end at manifold::MAX_MANIFOLD_POINTS",
        ),
        "basin" => {
            let g = crate::scene::basin::MAX_GRID as u64;
            m(
                "basin",
                format!("the cells (grid <= {g}: {} cells) and {workers}", ct(g * g)),
                w,
                vec![term("the cells".into(), g * g, BASIN_ITEM_BYTES)],
                "BasinTask::validate (exit 2 naming grid)",
            )
        }
        "map" => {
            let c = crate::scene::map::MAX_CELLS as u64;
            m(
                "map",
                format!("the cells (steps * steps2 <= {}) and the worker threads (--threads, at most {w})", ct(c)),
                w,
                vec![term("the cells".into(), c, MAP_ITEM_BYTES)],
                "MapTask::validate (exit 2 naming steps2, threads)",
            )
        }
        _ => return None,
    })
}

/// The tasks whose memory is their inputs, samples or scene.
fn other(name: &str) -> Option<TaskMemory> {
    let ct = count_text;
    Some(match name {
        "merge" => TaskMemory {
            task: "merge",
            grows_with: format!(
                "the input documents (each at most {}, at most {} in all)",
                size(DOCUMENT_MAX_BYTES),
                size(MERGE_INPUT_BYTES)
            ),
            integrators: 0,
            fixed: vec![(
                format!("{MERGE_FACTOR} x the inputs (texts, parsed, merged, its text)"),
                MERGE_FACTOR as u64 * MERGE_INPUT_BYTES,
            )],
            storage: vec![],
            enforced: "merge::prepare (exit 2 naming the file)",
        },
        "montecarlo" => {
            let s = crate::scene::montecarlo::MAX_SAMPLES as u64;
            TaskMemory {
                task: "montecarlo",
                grows_with: format!("the samples running at once (at most {MAX_SAMPLE_WORKERS}, each its load and tables) and the samples' records (--samples <= {})", ct(s)),
                integrators: 0,
                fixed: vec![
                    model(),
                    (format!("the samples running at once, their loads and tables included, and the eigendecomposition cache ({} + {})", size(MONTECARLO_BYTES as u64), size(EIGEN_CACHE_BYTES as u64)), (MONTECARLO_BYTES + EIGEN_CACHE_BYTES) as u64),
                ],
                storage: vec![term("the samples' records".into(), s, MONTECARLO_ITEM_BYTES)],
                enforced: "MonteCarloTask::validate (exit 2 naming samples) and random::study::sample_workers",
            }
        }
        "run" => {
            let worst = TASKS
                .iter()
                .filter(|t| **t != "run")
                .filter_map(|t| task(t))
                .max_by_key(TaskMemory::bound)?;
            TaskMemory {
                task: "run",
                grows_with: format!(
                    "the scene's task (the bound in its subcommand's --help; the largest is {}'s)",
                    worst.task
                ),
                integrators: 0,
                fixed: vec![
                    (
                        format!("the largest task's bound ({})", worst.task),
                        worst.bound(),
                    ),
                    ("the scene file".into(), SCENE_MAX_BYTES),
                ],
                storage: vec![],
                enforced: "Scene::from_file (exit 2 over 1 MiB) and the task's checks",
            }
        }

        _ => return None,
    })
}
