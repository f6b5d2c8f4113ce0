//! The documented scenes that start from a pasted `initial` state reach the same points from
//! a census entry instead (`orbit: N`, the entry of `orbit --search` that is the pasted state's
//! orbit), with no state given: the s.d.o.f.'s continuation up from the focus at 4.4 through
//! its symmetry breaking, and the beam's fold and impact-count change curves in contact.gap1.

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vibroimpact"))
}

fn run_json(args: &[&str]) -> serde_json::Value {
    let out = bin().args(args).arg("--json").output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The scene `path` run as it is, and with its `initial` replaced by the census entry whose
/// orbit is the one the pasted state is on (found by its fixed point, to 1e-8 relative).
fn both(
    path: &str,
    section: &str,
    omega: f64,
    dir: &std::path::Path,
) -> (serde_json::Value, serde_json::Value) {
    let scene: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let task = &scene["task"];
    let state = dir.join("state.json");
    std::fs::write(&state, task["initial"].to_string()).unwrap();
    let model = scene["model"]["model"].as_str().unwrap_or("beam");
    let w = omega.to_string();
    let transient = task["transient"].as_u64().unwrap().to_string();
    let pasted = run_json(&[
        "orbit",
        "--model",
        model,
        "--omega",
        &w,
        "--section",
        section,
        "--transient",
        &transient,
        "--initial",
        state.to_str().unwrap(),
    ]);
    let census = run_json(&[
        "orbit",
        "--model",
        model,
        "--omega",
        &w,
        "--section",
        section,
        "--search",
    ]);
    let close = |a: &serde_json::Value, b: &serde_json::Value| {
        let v = |s: &serde_json::Value| -> Vec<f64> {
            s["x"]
                .as_array()
                .unwrap()
                .iter()
                .chain(s["v"].as_array().unwrap())
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        let (a, b) = (v(a), v(b));
        let scale = a.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        a.iter().zip(&b).all(|(p, q)| (p - q).abs() <= 1e-8 * scale)
    };
    // The same orbit: the fixed points on the section agree (the census' entries are on the
    // same section, one point per orbit).
    let entry = census["orbits"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| close(&e["state"], &pasted["state"]))
        .unwrap_or_else(|| panic!("{path}: the pasted state's orbit is not in the census"))
        ["index"]
        .as_u64()
        .unwrap();
    let mut edited = scene.clone();
    let t = edited["task"].as_object_mut().unwrap();
    t.remove("initial");
    t.insert("orbit".into(), entry.into());
    let edited_path = dir.join("scene.json");
    std::fs::write(&edited_path, edited.to_string()).unwrap();
    let a = run_json(&["run", path]);
    let b = run_json(&["run", edited_path.to_str().unwrap()]);
    assert!(a.get("census_start").is_none());
    assert_eq!(b["census_start"]["census_entry"], entry);
    assert_eq!(b["census_start"]["asked"], true);
    (a, b)
}

fn num(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap()
}

#[test]
fn the_symmetry_breaking_branch_from_a_census_entry_is_the_pasted_states() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = both(
        "validation/continuation/sdof_symmetry_breaking_up.json",
        "impact",
        4.4,
        dir.path(),
    );
    let bif = |d: &serde_json::Value| -> Vec<(String, f64)> {
        d["bifurcations"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| (x["kind"].as_str().unwrap().to_string(), num(&x["param"])))
            .collect()
    };
    let (ba, bb) = (bif(&a), bif(&b));
    assert!(!ba.is_empty());
    assert_eq!(ba.len(), bb.len());
    for ((ka, pa), (kb, pb)) in ba.iter().zip(&bb) {
        assert_eq!(ka, kb);
        // The locator's own tolerance (1e-9 in omega).
        assert!((pa - pb).abs() <= 1e-9, "{ka}: {pa} vs {pb}");
    }
}

#[test]
fn the_beam_curves_from_a_census_entry_are_the_pasted_states() {
    for scene in [
        "validation/continuation/beam_fold_gap1.json",
        "validation/continuation/beam_impact_change_gap1.json",
    ] {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = both(scene, "time", 6.504, dir.path());
        assert!((num(&a["located"]["param"]) - num(&b["located"]["param"])).abs() <= 1e-9);
        let (pa, pb) = (
            a["points"].as_array().unwrap(),
            b["points"].as_array().unwrap(),
        );
        assert_eq!(pa.len(), pb.len(), "{scene}");
        for (p, q) in pa.iter().zip(pb) {
            assert_eq!(p["param2"], q["param2"]);
            // Each curve point is its own Newton solve to 1e-11, started from points that
            // differ by the start's round-off: 1e-9 in omega with room.
            assert!(
                (num(&p["param"]) - num(&q["param"])).abs() <= 1e-9,
                "{scene}: {p} vs {q}"
            );
        }
    }
}
