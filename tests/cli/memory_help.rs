//! Every subcommand's `--help` ends with its "Memory: ..." paragraph (`scene::memory`), and
//! its figures are the library's constants: the integrator's tables and the cache, the worker
//! cap, and the count caps the task enforces.

use crate::support::cli::bin;
use vibroimpact::integrate::exact::{EIGEN_CACHE_BYTES, STATE_TABLES_BYTES};
use vibroimpact::scene::memory::{
    self, count_text, size, tables_mib_per_integrator, MAX_WORKERS, TASKS, TASK_TABLES_MIB,
};

/// The long help of `task` (`vibroimpact TASK --help`).
fn long_help(task: &str) -> String {
    let out = bin().args([task, "--help"]).output().expect("runs");
    assert!(out.status.success(), "{task} --help");
    String::from_utf8(out.stdout).expect("UTF-8")
}

/// The "Memory:" paragraph of `help` (one line: clap does not wrap `after_long_help`).
fn memory_paragraph(task: &str, help: &str) -> String {
    let lines: Vec<&str> = help.lines().filter(|l| l.starts_with("Memory: ")).collect();
    assert_eq!(
        lines.len(),
        1,
        "{task} --help has one Memory paragraph:\n{help}"
    );
    lines[0].to_string()
}

#[test]
fn every_subcommand_is_one_with_a_stated_bound() {
    let out = bin().arg("--help").output().expect("runs");
    let help = String::from_utf8(out.stdout).expect("UTF-8");
    let listed: Vec<&str> = help
        .split("Commands:")
        .nth(1)
        .expect("a command list")
        .lines()
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .collect();
    let mut listed = listed;
    let mut tasks: Vec<&str> = TASKS.to_vec();
    listed.sort_unstable();
    tasks.sort_unstable();
    assert_eq!(listed, tasks, "memory::TASKS names every subcommand");
}

#[test]
fn every_subcommand_states_its_memory_bound_from_the_constants() {
    let least = size(STATE_TABLES_BYTES as u64);
    let cache = size(EIGEN_CACHE_BYTES as u64);
    let task_tables = size((TASK_TABLES_MIB as u64) << 20);
    assert_eq!(
        (least.as_str(), cache.as_str(), task_tables.as_str()),
        ("256 MiB", "64 MiB", "2 GiB")
    );
    // One integrator takes the task's 2 GiB, two 1 GiB each, 16 the least, 256 MiB each.
    let per = |n| tables_mib_per_integrator(n);
    assert_eq!(
        (per(1), per(2), per(3), per(8), per(16)),
        (2048, 1024, 682, 256, 256)
    );
    for task in TASKS {
        let stated = memory_paragraph(task, &long_help(task));
        let m = memory::task(task).expect("a bound for every task");
        assert_eq!(stated, m.help(), "{task}");
        assert!(
            stated.contains(&format!("At most {} in all", size(m.bound()))),
            "{stated}"
        );
        // The tables and the cache are stated at the worker count that needs the most: one
        // integrator's 2 GiB with a cache of 512 MiB, or 16 of 256 MiB with the least cache.
        let (n, tables, c) = m.tables();
        if m.integrators == 1 {
            assert_eq!((n, tables, c), (1, 2 << 30, 512 << 20));
            assert!(
                stated.contains(&format!("tables ({task_tables})")),
                "{stated}"
            );
            assert!(stated.contains(": 512 MiB)"), "{stated}");
        }
        if m.integrators > 1 {
            assert_eq!(m.integrators, MAX_WORKERS);
            assert_eq!(
                (n, tables, c),
                (MAX_WORKERS, 4 << 30, EIGEN_CACHE_BYTES as u64)
            );
            assert!(stated.contains(&format!("at most {MAX_WORKERS} integrators")));
            assert!(
                stated.contains(&format!(
                    "({task_tables} split among them, at least {least} each: 4 GiB with {MAX_WORKERS})"
                )),
                "{stated}"
            );
            assert!(
                stated.contains(&format!("at least {cache}: {cache})")),
                "{stated}"
            );
        }
        for s in &m.storage {
            assert!(
                stated.contains(&format!("{} x {} B", count_text(s.count), s.item_bytes)),
                "{stated}"
            );
        }
    }
}

#[test]
fn the_stated_caps_are_the_enforced_constants() {
    use vibroimpact::scene::{basin, diagram, map, montecarlo, psd, simulate, trajectory};
    let has = |task: &str, figure: String| {
        let stated = memory_paragraph(task, &long_help(task));
        assert!(stated.contains(&figure), "{task}: {figure} in {stated}");
    };
    has(
        "diagram",
        format!("steps * keep <= {}", count_text(diagram::MAX_POINTS as u64)),
    );
    has("diagram", format!("--threads, at most {MAX_WORKERS}"));
    has(
        "map",
        format!("steps * steps2 <= {}", count_text(map::MAX_CELLS as u64)),
    );
    has(
        "trajectory",
        format!("<= {}", count_text(trajectory::MAX_SAMPLES)),
    );
    has("psd", format!("<= {}", count_text(psd::MAX_SAMPLES)));
    has(
        "simulate",
        format!("at most {} switches", count_text(simulate::MAX_JSON_EVENTS)),
    );
    has("basin", format!("grid <= {}", basin::MAX_GRID));
    has(
        "montecarlo",
        format!(
            "--samples <= {}",
            count_text(montecarlo::MAX_SAMPLES as u64)
        ),
    );
    has(
        "montecarlo",
        size(vibroimpact::random::study::MONTECARLO_BYTES as u64),
    );
    has(
        "random",
        size(vibroimpact::random::SAMPLE_LOAD_BYTES as u64),
    );
    has("merge", size(vibroimpact::files::DOCUMENT_MAX_BYTES));
    has("merge", size(memory::MERGE_INPUT_BYTES));
    has(
        "calibrate",
        format!("at most {}", vibroimpact::scene::calibrate::MAX_CANDIDATES),
    );
    // The figures in the docs table are the stated ones.
    let docs = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/bad-input.md"))
        .expect("docs/bad-input.md");
    for task in TASKS {
        let bound = size(memory::task(task).expect("bound").bound());
        let row = format!("| `{task}` |");
        let line = docs
            .lines()
            .find(|l| l.starts_with(&row))
            .unwrap_or_else(|| panic!("docs/bad-input.md has a row {row}"));
        assert!(line.contains(&bound), "{line} states {bound}");
    }
}

/// The integrators a task runs at once, whose share of the task's tables each takes: one for a
/// task of one integrator whatever the pool, `--threads` when a task has its own pool, Monte
/// Carlo's samples at once at most 8, the pool's threads (clamped to 16) otherwise.
#[test]
fn each_task_splits_its_tables_among_the_integrators_it_runs_at_once() {
    use memory::integrators_at_once as at_once;
    for single in ["simulate", "lyapunov", "psd", "random"] {
        assert_eq!(at_once(single, 16, None), 1, "{single}");
    }
    assert_eq!(at_once("diagram", 2, Some(5)), 5);
    assert_eq!(at_once("map", 16, Some(1)), 1);
    assert_eq!(at_once("diagram", 2, None), 2);
    assert_eq!(at_once("orbit", 2, None), 2);
    assert_eq!(at_once("continue", 40, None), MAX_WORKERS);
    assert_eq!(at_once("montecarlo", 16, None), 8);
    assert_eq!(at_once("montecarlo", 2, None), 2);
}

/// `Task::name`, by which a task takes its share of the tables, is the scene's `kind` (and a
/// subcommand of `memory::TASKS`) for every scene under validation/.
#[test]
fn a_task_is_named_by_its_kind() {
    fn scenes(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).expect("a directory").flatten() {
            let p = e.path();
            if p.is_dir() {
                scenes(&p, out);
            } else if p.extension().is_some_and(|x| x == "json") {
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    scenes(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("validation"),
        &mut files,
    );
    let mut kinds = std::collections::BTreeSet::new();
    for f in files {
        let Ok(scene) = vibroimpact::scene::Scene::from_file(&f.to_string_lossy()) else {
            continue;
        };
        let text = std::fs::read_to_string(&f).expect("readable");
        let doc: serde_json::Value = serde_json::from_str(&text).expect("JSON");
        let kind = doc["task"]["kind"].as_str().expect("a task kind");
        assert_eq!(scene.task.name(), kind, "{}", f.display());
        assert!(TASKS.contains(&kind), "{kind}");
        kinds.insert(kind.to_string());
    }
    // The kinds no scene there has, from their smallest settings.
    for (kind, json) in [
        ("lyapunov", r#"{"kind": "lyapunov", "omega": 6.5}"#),
        (
            "random",
            r#"{"kind": "random", "spectrum": {"kind": "band", "lo": 0.2, "hi": 8.0, "rms": 0.015}}"#,
        ),
    ] {
        let t: vibroimpact::scene::Task =
            vibroimpact::scene::parse_json(json, "task").expect("a task");
        assert_eq!(t.name(), kind);
        kinds.insert(kind.to_string());
    }
    assert_eq!(kinds.len(), 16, "every task kind: {kinds:?}");
}
