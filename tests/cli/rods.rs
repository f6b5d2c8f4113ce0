//! The full-length fuel rod of `validation/rods/pwr17x17.json` (pinned ends, six spacer grids
//! with preloaded springs and dimples, gravity; 14 elements) through the binary: `orbit`,
//! `continue`, `random` and `wear` each finish with exit 0 and sane output (finite numbers, the
//! expected fields), and `simulate --json` reports the energies of its end state. A smoke test:
//! the numbers are the subject of no assertion beyond finiteness and signs.

use crate::support::cli::{run, temp_dir, write};
use serde_json::Value;

/// The scene with its task replaced by `task`, as a file in `dir`.
fn scene(dir: &std::path::Path, name: &str, task: &str) -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/validation/rods/pwr17x17.json");
    let mut s: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    s["task"] = serde_json::from_str(task).unwrap();
    write(dir, name, &s.to_string())
}

/// Run `run FILE --json --quiet` and return the document, asserting exit 0 and no NaN / inf.
fn json_of(file: &str) -> Value {
    let out = run(&["run", file, "--json", "--quiet"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{file}: {stderr}");
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        !text.contains("NaN") && !text.contains("inf"),
        "{file}: {text}"
    );
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{file}: {e}: {text}"))
}

#[test]
fn the_fuel_rod_scene_runs_orbit_continuation_random_and_wear() {
    let dir = temp_dir("rods_smoke");
    let orbit = json_of(&scene(
        &dir,
        "orbit.json",
        r#"{"kind": "orbit", "omega": 1.8, "transient": 300, "section": "time"}"#,
    ));
    assert!(
        orbit["multipliers"]
            .as_array()
            .is_some_and(|m| !m.is_empty()),
        "{orbit}"
    );
    let cont = json_of(&scene(
        &dir,
        "continue.json",
        r#"{"kind": "continue", "param": "omega", "from": 1.8, "to": 1.79, "step": 0.005,
            "section": "time", "transient": 300}"#,
    ));
    assert!(
        cont["points"].as_array().is_some_and(|p| p.len() >= 2),
        "{cont}"
    );
    let random = json_of(&scene(
        &dir,
        "random.json",
        r#"{"kind": "random", "spectrum": {"kind": "band", "lo": 0.5, "hi": 2.0, "rms": 0.3},
            "seed": 1, "batch_factor": 5, "points_per_period": 8}"#,
    ));
    let faces = random["faces"].as_array().unwrap();
    assert_eq!(faces.len(), 12, "six grids, two faces each");
    assert!(
        faces.iter().any(|f| f["impacts"].as_u64().unwrap() > 0),
        "{random}"
    );
    let wear = json_of(&scene(
        &dir,
        "wear.json",
        r#"{"kind": "wear", "omega": 1.8, "to_gap": 0.6, "step": 0.05, "transient": 300,
            "face": "1-"}"#,
    ));
    assert!(wear.is_object(), "{wear}");
    let sim = json_of(&scene(
        &dir,
        "simulate.json",
        r#"{"kind": "simulate", "omega": 1.8, "periods": 20}"#,
    ));
    let e = &sim["energy"];
    let total = e["total"].as_f64().unwrap();
    let parts = ["kinetic", "strain", "contact", "load"].map(|k| e[k].as_f64().unwrap());
    assert!(parts[0] >= 0.0 && parts[1] > 0.0 && parts[2] >= 0.0, "{e}");
    // Gravity pulls towards the negative faces: its potential -f_c^T x is negative at the sag.
    assert!(parts[3] < 0.0, "{e}");
    // `total` is the same four-term sum, rounded in JSON's shortest round-trip form: equal to
    // a few ulps.
    assert!((parts.iter().sum::<f64>() - total).abs() <= 1e-12 * total.abs().max(1.0));
    // 28 dofs, less the two pinned deflections.
    assert_eq!(sim["final"]["x"].as_array().unwrap().len(), 28);
}
