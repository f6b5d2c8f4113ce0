//! Every numeric model key set to extreme values on a cheap task (`simulate --periods 2
//! --json`, on the beam and on the s.d.o.f.): +-1e300, 1e-300, 0, -0, and one past each end
//! of the key's range where the range is known (`ModelKey::rule`). Each run must end with exit
//! 0, 2 or 3 (never a panic or a signal); on exit 2 the message names the key, on exit 3 it
//! states the cause (`error: numerical failure: CAUSE`), and no fixed extreme exits 3 (each is
//! in range or refused by it, before any integration); on exit 0 the
//! JSON document holds no `null`, and no string `inf` / `NaN`, where a number stands. The
//! fixed values run exhaustively, then proptest draws any finite value for a random key.

use crate::support::cli;

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use serde_json::Value;
use std::process::Stdio;
use std::time::{Duration, Instant};
use vibroimpact::model::{LoadField, ModelConfig, ModelKey, ModelKind, SiteField, ValueKind};

/// The numeric keys: the paper's, the supports model's, and the indexed fields of site 0, of a
/// new site 1 and of a new load 1.
fn numeric_keys() -> Vec<ModelKey> {
    let mut names: Vec<String> = ModelKey::ALL
        .iter()
        .chain(ModelKey::SUPPORTS.iter())
        .map(|k| k.name())
        .collect();
    for f in [
        "node",
        "gap_pos",
        "gap_neg",
        "stiffness",
        "stiffness_pos",
        "stiffness_neg",
        "dashpot_pos",
        "dashpot_neg",
    ] {
        names.push(format!("contacts.0.{f}"));
        names.push(format!("contacts.1.{f}"));
    }
    for f in ["node", "position_m", "amplitude", "phase"] {
        names.push(format!("loads.1.{f}"));
    }
    names
        .iter()
        .map(|n| n.parse::<ModelKey>().expect("a key"))
        .filter(|k| !matches!(k.kind(), ValueKind::Switch | ValueKind::Model))
        .collect()
}

/// The numeric keys of `kind`: the s.d.o.f. has one site (`contacts.1.*` is refused there
/// naming `contacts.1.node`, "no second site").
fn keys_of(kind: ModelKind) -> Vec<ModelKey> {
    numeric_keys()
        .into_iter()
        .filter(|k| kind == ModelKind::Beam || !matches!(k, ModelKey::Site(1, _)))
        .collect()
}

/// The default model of `kind`.
fn model(kind: ModelKind) -> ModelConfig {
    ModelConfig {
        model: kind,
        ..ModelConfig::default()
    }
}

/// The fixed values for `key` on `kind`: the extremes and one past each known end.
fn extremes(key: ModelKey, kind: ModelKind) -> Vec<f64> {
    let mut v = vec![1e300, -1e300, 1e-300, 0.0, -0.0];
    if let Some(rule) = key.rule(&model(kind)) {
        let i = rule.interval();
        let past = |end: f64, closed: bool, down: bool| {
            if !end.is_finite() {
                None
            } else if !closed {
                Some(end)
            } else if rule.is_integer() {
                Some(if down { end - 1.0 } else { end + 1.0 })
            } else {
                let d = (end.abs() * 1e-9).max(1e-12);
                Some(if down { end - d } else { end + d })
            }
        };
        v.extend(past(i.lo, i.lo_closed, true));
        v.extend(past(i.hi, i.hi_closed, false));
    }
    v
}

/// Whether a JSON string spells a non-finite number (`inf`, `NaN`, `-Infinity`, any case): a
/// number the document could not hold as one.
pub(crate) fn non_finite_text(s: &str) -> bool {
    matches!(
        s.to_ascii_lowercase().as_str(),
        "inf" | "-inf" | "+inf" | "nan" | "infinity" | "-infinity"
    )
}

/// Whether `v` holds a `null` or a non-finite string anywhere (the path of the first).
fn non_number(v: &Value, path: &str) -> Option<String> {
    match v {
        Value::Null => Some(path.to_string()),
        Value::String(s) => non_finite_text(s).then(|| format!("{path} = {s}")),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| non_number(x, &format!("{path}[{i}]"))),
        Value::Object(o) => o
            .iter()
            .find_map(|(k, x)| non_number(x, &format!("{path}.{k}"))),
        _ => None,
    }
}

/// An exit 3 states its cause: `error: numerical failure: CAUSE`, the cause not empty.
fn states_a_cause(stderr: &str) -> bool {
    stderr
        .lines()
        .filter_map(|l| l.strip_prefix("error: numerical failure: "))
        .any(|cause| cause.trim().len() > 3)
}

/// Run `simulate --periods 2 --json` with `key = x` on `kind`; check the outcome. `Ok(code)`:
/// the exit code of a clean outcome (0, 2 naming the key, 3 stating a cause).
fn check(key: ModelKey, kind: ModelKind, x: f64) -> Result<i32, String> {
    let (m, omega) = match kind {
        ModelKind::Beam => ("beam", "6.3"),
        ModelKind::Sdof => ("sdof", "1.3"),
    };
    // A new site or load of the beam needs its node (else the message names that field).
    let pre = match key {
        ModelKey::Site(1, f) if f != SiteField::Node && kind == ModelKind::Beam => {
            "contacts.1.node=2"
        }
        ModelKey::Load(1, LoadField::Amplitude | LoadField::Phase) if kind == ModelKind::Beam => {
            "loads.1.node=2"
        }
        _ => "contact.damping=false",
    };
    let set = format!("{}={x:e}", key.name());
    let args = [
        "simulate",
        "--omega",
        omega,
        "--periods",
        "2",
        "--json",
        "--model",
        m,
        "--set",
        pre,
        "--set",
        &set,
    ];
    let mut child = cli::bin()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| e.to_string())?;
    let start = Instant::now();
    while child.try_wait().map_err(|e| e.to_string())?.is_none() {
        if start.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            return Err(format!("{args:?}: still running after 30 s"));
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let o = child.wait_with_output().map_err(|e| e.to_string())?;
    let err = String::from_utf8_lossy(&o.stderr);
    let fail = |what: &str| Err(format!("{args:?}: {what}; stderr {err}"));
    if err.contains("panicked") {
        return fail("panicked");
    }
    match o.status.code() {
        Some(0) => {
            let doc: Value = match serde_json::from_slice(&o.stdout) {
                Ok(d) => d,
                Err(e) => return fail(&format!("stdout is not JSON ({e})")),
            };
            match non_number(&doc, "") {
                Some(p) => fail(&format!("a non-number at {p}")),
                None => Ok(0),
            }
        }
        Some(2) if err.contains(&key.name()) => Ok(2),
        Some(2) => fail("exit 2 without naming the key"),
        Some(3) if states_a_cause(&err) => Ok(3),
        Some(3) => fail("exit 3 without `numerical failure: CAUSE`"),
        c => fail(&format!("exit {c:?}")),
    }
}

/// Every numeric key at every fixed extreme, on both models; none of them exits 3: each is in
/// range (exit 0) or refused naming the key (exit 2), as every extreme is a value of a model
/// key, which the model's ranges decide before any integration.
#[test]
fn every_numeric_key_at_its_extremes_exits_cleanly() {
    let mut failures = Vec::new();
    let mut exit3 = Vec::new();
    for kind in [ModelKind::Beam, ModelKind::Sdof] {
        for key in keys_of(kind) {
            for x in extremes(key, kind) {
                match check(key, kind, x) {
                    Err(e) => failures.push(e),
                    Ok(3) => exit3.push(format!("{kind:?} {}={x:e}", key.name())),
                    Ok(_) => {}
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(
        exit3.is_empty(),
        "exit 3 where the range should have refused the value (exit 2):\n{}",
        exit3.join("\n")
    );
}

/// A random numeric key at any finite value (any magnitude), on either model.
#[test]
fn a_random_key_at_any_finite_value_exits_cleanly() {
    let keys = [keys_of(ModelKind::Beam), keys_of(ModelKind::Sdof)];
    let mut runner = TestRunner::new(Config {
        cases: 200,
        failure_persistence: None,
        ..Config::default()
    });
    let strategy = (
        any::<prop::sample::Index>(),
        any::<bool>(),
        prop_oneof![
            (-300i32..=300, -9.0f64..9.0).prop_map(|(e, m)| m * 10f64.powi(e)),
            -10.0f64..10.0,
        ],
    );
    runner
        .run(&strategy, |(i, sdof, x)| {
            let kind = if sdof {
                ModelKind::Sdof
            } else {
                ModelKind::Beam
            };
            let keys = &keys[usize::from(sdof)];
            check(keys[i.index(keys.len())], kind, x)
                .map(|_| ())
                .map_err(TestCaseError::fail)
        })
        .unwrap();
}
