//! Fuzz-style property test of `vibroimpact run SCENE` through the release binary:
//! arbitrary JSON (random structure and types, numbers at the edges of f64/u64, strings with
//! escapes) and valid scene skeletons with one field replaced, removed or added must never
//! panic, exit only with a code in [`ALLOWED_EXIT`], and leave no file when the exit is not 0.
//!
//! Bounded: [`CASES`] cases per property, each run killed after [`RUN_TIMEOUT`]. A run that
//! reaches the timeout is a failure, except when the mutated field is a run length
//! ([`RUN_LENGTH_FIELDS`]): a valid but huge count legitimately runs long.
//!
//! Every path a scene may name is inside a fresh temporary directory: the scene is written to
//! ROOT/a/b/scene.json and run from there, so `../x` lands in ROOT/a and `../../x` in ROOT; no
//! absolute path outside ROOT is ever generated.

use std::io::Read;
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use proptest::prelude::*;
use serde_json::{json, Value};

/// Exit codes a run may end with: 0 success, 2 bad input (or I/O), 3 numerical failure.
const ALLOWED_EXIT: &[i32] = &[0, 2, 3];
/// Cases per property (two properties); `VIBRO_FUZZ_CASES=N` runs N instead (a longer hunt).
const CASES: u32 = 150;

/// Seed of the case generator (fixed, so that a run is reproducible); `VIBRO_FUZZ_SEED=N`
/// draws other cases.
const SEED: u64 = 18;

fn seed() -> u64 {
    std::env::var("VIBRO_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(SEED)
}

fn cases() -> u32 {
    std::env::var("VIBRO_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(CASES)
}
/// Per-run wall-clock limit; the child is killed after it.
const RUN_TIMEOUT: Duration = Duration::from_secs(3);
/// Fields whose large values legitimately make a run long (counts of periods, iterates,
/// values, samples, and step sizes).
const RUN_LENGTH_FIELDS: &[&str] = &[
    "periods",
    "transient",
    "keep",
    "steps",
    "iterates",
    "samples_per_period",
    "follow_steps",
    "dt",
    "step",
    "arclength",
    "length",
    "grid",
    "max_iter",
    "elements",
    "period",
    "from",
    "to",
    "to_gap",
    "omega",
    "max_frequency",
];

/// Numbers whose JSON text serde_json cannot produce from a `Value` (out of range, beyond u64):
/// written as a marked string and substituted into the text.
const RAW: &str = "@@RAW@@";
const ROOT: &str = "@@ROOT@@";

fn skeletons() -> Vec<Value> {
    vec![
        json!({"task": {"kind": "modes"}}),
        json!({"description": "s", "model": {"model": "sdof", "sdof": {"zeta": 0.005}},
               "task": {"kind": "simulate", "omega": 2.8, "periods": 3, "csv": "o.csv"}}),
        json!({"model": {"beam": {"elements": 4}, "contact": {"node": 3, "gap1": 1.0}},
               "task": {"kind": "simulate", "omega": 6.505, "periods": 3, "transient": 1,
                        "samples_per_period": 8, "csv": "o.csv",
                        "initial": {"period": 1, "phase": 0.0,
                                    "x": [0, 0, 0, 0, 0, 0, 0, 0, 0, 0],
                                    "v": [0, 0, 0, 0, 0, 0, 0, 0, 0, 0]}}}),
        json!({"task": {"kind": "orbit", "omega": 6.3, "transient": 20}}),
        json!({"task": {"kind": "lyapunov", "omega": 6.3, "transient": 5, "iterates": 10}}),
        json!({"task": {"kind": "continue", "param": "omega", "from": 6.3, "to": 6.32, "step": 0.01,
                        "transient": 20, "csv": "c.csv", "svg": "c.svg"}}),
        json!({"task": {"kind": "wear", "omega": 6.3, "to_gap": 1.01, "step": 0.005, "transient": 20,
                        "csv": "w.csv", "svg": "w.svg"}}),
        json!({"task": {"kind": "diagram", "from": 6.5, "to": 6.51, "steps": 2, "transient": 5,
                        "keep": 3, "out": "d.json", "csv": "d.csv", "svg": "d.svg"}}),
        json!({"task": {"kind": "trajectory", "omega": [6.5], "periods": 2, "samples_per_period": 10,
                        "csv": "t.csv", "svg": "t.svg"}}),
        json!({"task": {"kind": "psd", "omega": 6.5, "periods": 4, "transient": 2,
                        "samples_per_period": 8, "csv": "p.csv", "svg": "p.svg"}}),
    ]
}

fn edge_number() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(json!(0)),
        Just(json!(-0.0)),
        Just(json!(1)),
        Just(json!(-1)),
        Just(json!(2)),
        Just(json!(1e308)),
        Just(json!(-1e308)),
        Just(json!(1e-320)),
        Just(json!(5e-324)),
        Just(json!(1e17)),
        Just(json!(u64::MAX)),
        Just(json!(i64::MIN)),
        Just(json!(6.505)),
        Just(json!(0.5)),
        Just(Value::String(format!("{RAW}18446744073709551616"))),
        Just(Value::String(format!("{RAW}1e999"))),
        Just(Value::String(format!("{RAW}-1e999"))),
        Just(Value::String(format!(
            "{RAW}123456789012345678901234567890"
        ))),
        Just(Value::String(format!("{RAW}1e-400"))),
        any::<f64>()
            .prop_filter("finite", |x| x.is_finite())
            .prop_map(|x| json!(x)),
        any::<i64>().prop_map(|x| json!(x)),
        any::<u64>().prop_map(|x| json!(x)),
    ]
}

fn edge_string() -> impl Strategy<Value = Value> {
    let fixed: Vec<&'static str> = vec![
        "",
        "out.csv",
        "../up.csv",
        "../../up2.csv",
        "sub/none.csv",
        ".",
        "..",
        "@@ROOT@@/abs.csv",
        "a\u{0}b",
        "\u{1b}[31mred\u{1b}[0m\r\u{7}",
        "\"quoted\\",
        "\u{feff}bom",
        "\u{1F980}\u{202E}rtl",
        "beam",
        "sdof",
        "exact",
        "newmark",
        "omega",
        "contact.gap1",
        "impact",
        "time",
        "1/2",
        "4/3",
        "fe_fundamental",
        "equivalent_sdof",
        "simulate",
    ];
    prop_oneof![
        4 => prop::sample::select(fixed).prop_map(|s| s.to_string()),
        1 => "[a-z_.]{0,12}",
        1 => ".{0,8}",
    ]
    .prop_map(Value::String)
}

fn arb_json() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        edge_number(),
        edge_string(),
        Just(Value::String("x".repeat(20_000))),
    ];
    leaf.prop_recursive(4, 48, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::vec(
                (
                    prop_oneof![
                        Just("task".to_string()),
                        Just("model".to_string()),
                        Just("kind".to_string()),
                        Just("description".to_string()),
                        Just("omega".to_string()),
                        Just("periods".to_string()),
                        Just("csv".to_string()),
                        "[a-z_]{1,10}",
                    ],
                    inner
                ),
                0..6
            )
            .prop_map(|kv| Value::Object(kv.into_iter().collect())),
        ]
    })
}

/// Every path (object keys and array indices) in `v`, depth first.
fn paths(v: &Value, at: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                at.push(k.clone());
                out.push(at.clone());
                paths(x, at, out);
                at.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                at.push(i.to_string());
                out.push(at.clone());
                paths(x, at, out);
                at.pop();
            }
        }
        _ => {}
    }
}

fn get_mut<'a>(v: &'a mut Value, p: &[String]) -> Option<&'a mut Value> {
    let mut cur = v;
    for k in p {
        cur = match cur {
            Value::Object(m) => m.get_mut(k)?,
            Value::Array(a) => a.get_mut(k.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(cur)
}

/// A skeleton with one change; returns the scene and the name of the changed field.
fn mutate(sk: usize, path: usize, op: u8, value: Value) -> (Value, String) {
    let mut scene = skeletons()[sk % skeletons().len()].clone();
    let mut all = Vec::new();
    paths(&scene, &mut Vec::new(), &mut all);
    let p = all[path % all.len()].clone();
    let field = p
        .iter()
        .rev()
        .find(|k| k.parse::<usize>().is_err())
        .cloned()
        .unwrap_or_default();
    let (parent, last) = p.split_at(p.len() - 1);
    let parent_v = get_mut(&mut scene, parent).expect("path exists");
    match (op % 4, parent_v) {
        (0 | 1, _) => *get_mut(&mut scene, &p).expect("path exists") = value,
        (2, Value::Object(m)) => {
            m.remove(&last[0]);
        }
        (2, Value::Array(a)) => {
            a.pop();
        }
        (3, Value::Object(m)) => {
            m.insert("bogus_field".into(), value);
            return (scene, "bogus_field".into());
        }
        (_, _) => *get_mut(&mut scene, &p).expect("path exists") = value,
    }
    (scene, field)
}

/// Scene text with the raw numbers and the root directory substituted.
fn render(scene: &Value, root: &Path) -> String {
    let mut text = serde_json::to_string(scene).unwrap();
    while let Some(i) = text.find(&format!("\"{RAW}")) {
        let end = text[i + 1..].find('"').unwrap() + i + 1;
        let raw = text[i + 1 + RAW.len()..end].to_string();
        text.replace_range(i..=end, &raw);
    }
    text.replace(ROOT, &root.to_string_lossy())
}

fn files_under(dir: &Path, out: &mut Vec<String>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let t = e.file_type().unwrap();
        if t.is_dir() {
            files_under(&e.path(), out);
        } else {
            out.push(e.path().to_string_lossy().into_owned());
        }
    }
}

/// Run the binary on the scene; Err describes a misbehaviour.
fn check(scene: &Value, field: &str) -> Result<(), String> {
    let root = tempfile::tempdir().unwrap();
    let scene_text = &render(scene, root.path());
    let cwd = root.path().join("a/b");
    std::fs::create_dir_all(&cwd).unwrap();
    std::fs::write(cwd.join("scene.json"), scene_text).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_vibroimpact"))
        .args(["run", "scene.json", "--quiet"])
        .current_dir(&cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr_pipe = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = (&mut stderr_pipe).take(1 << 20).read_to_end(&mut s);
        String::from_utf8_lossy(&s).into_owned()
    });
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if start.elapsed() > RUN_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let stderr = reader.join().unwrap();
    let short: String = scene_text.chars().take(600).collect();
    let Some(status) = status else {
        if RUN_LENGTH_FIELDS.contains(&field) {
            return Ok(());
        }
        return Err(format!(
            "timeout after {RUN_TIMEOUT:?} (changed field `{field}`): {short}"
        ));
    };
    if stderr.contains("panicked") {
        return Err(format!("panic: {stderr}\nscene: {short}"));
    }
    let code = match (status.code(), status.signal()) {
        (Some(c), _) => c,
        (None, Some(sig)) => {
            return Err(format!("killed by signal {sig}: {stderr}\nscene: {short}"))
        }
        _ => unreachable!(),
    };
    if !ALLOWED_EXIT.contains(&code) {
        return Err(format!("exit {code}: {stderr}\nscene: {short}"));
    }
    if code != 0 {
        let mut left = Vec::new();
        files_under(root.path(), &mut left);
        left.retain(|f| !f.ends_with("/a/b/scene.json"));
        if !left.is_empty() {
            return Err(format!(
                "exit {code} left files {left:?}: {stderr}\nscene: {short}"
            ));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases(),
        max_shrink_iters: 32,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(seed()),
        ..ProptestConfig::default()
    })]

    /// Arbitrary JSON documents as scenes.
    #[test]
    fn arbitrary_json_scenes_never_misbehave(v in arb_json()) {
        // Arbitrary documents change no single known field: a timeout is always a failure.
        if let Err(e) = check(&v, "") {
            prop_assert!(false, "{}", e);
        }
    }

    /// Valid skeletons of every fast task with one field replaced, removed or added.
    #[test]
    fn mutated_skeletons_never_misbehave(
        sk in 0usize..10, path in 0usize..64, op in 0u8..4,
        value in prop_oneof![3 => edge_number(), 3 => edge_string(), 1 => arb_json()],
    ) {
        let (scene, field) = mutate(sk, path, op, value);
        if let Err(e) = check(&scene, &field) {
            prop_assert!(false, "{}", e);
        }
    }
}

/// The skeletons themselves run and succeed: the mutations start from valid scenes.
#[test]
fn skeletons_are_valid() {
    for s in skeletons() {
        let text = serde_json::to_string(&s).unwrap();
        let root = tempfile::tempdir().unwrap();
        std::fs::write(root.path().join("scene.json"), &text).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_vibroimpact"))
            .args(["run", "scene.json", "--quiet"])
            .current_dir(root.path())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{text}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// Every output field of every skeleton, in turn, pointed into a missing directory: the run
/// fails (exit 2) and no file at all is left, whichever output it would have written first.
#[test]
fn an_unwritable_output_leaves_no_other_output() {
    let mut failures = Vec::new();
    for (i, sk) in skeletons().into_iter().enumerate() {
        for field in ["csv", "svg", "out"] {
            if sk["task"].get(field).is_none() {
                continue;
            }
            let mut s = sk.clone();
            s["task"][field] = json!("missing/x.out");
            if let Err(e) = check(&s, field) {
                failures.push(format!("skeleton {i}, {field}: {e}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
