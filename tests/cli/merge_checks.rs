//! `merge` refuses every set of part documents that is not one whole study (each point checked
//! against the sweep it claims to belong to), through the binary, for the three shardable document
//! kinds (diagram, map, calibration): parts of two different studies, a missing part, a repeated
//! part, a part whose parameter value was edited and a part whose computed value was edited (caught
//! by the content hash `results_hash`) each exit 2 with a message naming the file and what was
//! expected, and write no output file. The same parts, untouched, merge (exit 0) in either order to
//! the unsharded document byte for byte, so every refusal is caused by the one change made.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn run(args: &[String]) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_vibroimpact"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into(),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> String {
    p.to_str().unwrap().to_string()
}

fn ok(args: Vec<String>) {
    let (rc, _, err) = run(&args);
    assert_eq!(rc, 0, "{args:?}: {err}");
}

/// A copy of the document `from` with `edit` applied, written to `to`.
fn edited(from: &Path, to: &Path, edit: impl Fn(&mut Value)) -> PathBuf {
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(from).unwrap()).unwrap();
    edit(&mut v);
    std::fs::write(to, serde_json::to_string(&v).unwrap()).unwrap();
    to.to_path_buf()
}

/// `merge files --out d/refused.json` exits 2, its message contains every one of `expect`, and
/// no output file is written.
fn refused(d: &Path, what: &str, files: &[&PathBuf], expect: &[&str]) {
    let out = d.join("refused.json");
    let mut args = vec!["merge".to_string()];
    args.extend(files.iter().map(|f| s(f)));
    args.extend(["--out".to_string(), s(&out)]);
    let (rc, stdout, err) = run(&args);
    assert_eq!(rc, 2, "{what}: exit {rc}, expected 2: {err}");
    for e in expect {
        assert!(err.contains(e), "{what}: message lacks `{e}`: {err}");
    }
    assert!(stdout.is_empty(), "{what}: stdout {stdout}");
    assert!(!out.exists(), "{what}: wrote {}", out.display());
}

/// The five refusals and the accepted merges for two parts `p1`, `p2` of one study (whose
/// unsharded document is `whole`) and part 1 `other` of another study. `param` edits a part's
/// parameter value, `value` a computed value.
fn check_kind(
    d: &Path,
    (p1, p2, whole, other): (&PathBuf, &PathBuf, &PathBuf, &PathBuf),
    param: impl Fn(&mut Value),
    value: impl Fn(&mut Value),
    param_msg: &str,
) {
    for (order, files) in [("1 2", [p1, p2]), ("2 1", [p2, p1])] {
        let m = d.join(format!("merged {order}.json"));
        ok(vec![
            "merge".into(),
            s(files[0]),
            s(files[1]),
            "--out".into(),
            s(&m),
        ]);
        assert_eq!(
            std::fs::read(&m).unwrap(),
            std::fs::read(whole).unwrap(),
            "merged ({order}) != unsharded"
        );
    }
    let name2 = p2.file_name().unwrap().to_str().unwrap();
    refused(d, "two studies", &[other, p2], &[name2, "of the same"]);
    refused(d, "missing part", &[p2], &["1 file(s)", "missing 1/2"]);
    refused(
        d,
        "repeated part",
        &[p1, p2, p1],
        &["p1.json", "1/2 only once (also in"],
    );
    let e = edited(p2, &d.join("param-edited.json"), param);
    refused(
        d,
        "edited param",
        &[p1, &e],
        &["param-edited.json", param_msg],
    );
    let e = edited(p2, &d.join("value-edited.json"), value);
    refused(
        d,
        "edited value",
        &[p1, &e],
        &["value-edited.json", "results_hash", "edited"],
    );
}

#[test]
fn diagram_merge_refusals() {
    let d = dir("merge_checks_diagram");
    let sweep = |extra: &[&str], out: &Path| {
        let mut a: Vec<String> =
            "diagram --from 6.2 --to 6.6 --steps 5 --transient 50 --keep 20 --quiet"
                .split(' ')
                .map(String::from)
                .collect();
        a.extend(extra.iter().map(|x| x.to_string()));
        a.extend(["--out".to_string(), s(out)]);
        ok(a);
        out.to_path_buf()
    };
    let whole = sweep(&[], &d.join("whole.json"));
    let p1 = sweep(&["--shard", "1/2"], &d.join("p1.json"));
    let p2 = sweep(&["--shard", "2/2"], &d.join("p2.json"));
    let other = sweep(
        &["--shard", "1/2", "--set", "contact.gap1=1.01"],
        &d.join("other.json"),
    );
    check_kind(
        &d,
        (&p1, &p2, &whole, &other),
        |v| {
            let x = v["points"][0]["param"].as_f64().unwrap();
            v["points"][0]["param"] = (x + 1e-12).into();
        },
        |v| {
            let x = v["points"][0]["v"][3].as_f64().unwrap();
            v["points"][0]["v"][3] = (x * (1.0 + 1e-9)).into();
        },
        "points on the sweep",
    );
}

#[test]
fn map_merge_refusals() {
    let d = dir("merge_checks_map");
    let map = |extra: &[&str], out: &Path| {
        let mut a: Vec<String> = "map --model sdof --from 4.4 --to 4.8 --steps 3 --param2 sdof.beta --from2 45 --to2 50 --steps2 2 --transient 100 --iterates 40 --follow --quiet"
            .split(' ')
            .map(String::from)
            .collect();
        a.extend(extra.iter().map(|x| x.to_string()));
        a.extend(["--out".to_string(), s(out)]);
        ok(a);
        out.to_path_buf()
    };
    let whole = map(&[], &d.join("whole.json"));
    let p1 = map(&["--shard", "1/2"], &d.join("p1.json"));
    let p2 = map(&["--shard", "2/2"], &d.join("p2.json"));
    let other = map(
        &["--shard", "1/2", "--set", "sdof.zeta=0.006"],
        &d.join("other.json"),
    );
    check_kind(
        &d,
        (&p1, &p2, &whole, &other),
        |v| {
            let x = v["cells"][1]["p1"].as_f64().unwrap();
            v["cells"][1]["p1"] = (x + 0.5).into();
        },
        |v| {
            let x = v["cells"][0]["result"]["impacts_per_period"]
                .as_f64()
                .unwrap();
            v["cells"][0]["result"]["impacts_per_period"] = (x + 0.025).into();
        },
        "cells on the study's grid",
    );
}

#[test]
fn calibrate_merge_refusals() {
    // One force position x both omega0 definitions: 2 candidates, one per part.
    let d = dir("merge_checks_calibrate");
    let task = |scan: &str| {
        format!(
            r#"{{"description": "t", "model": {{}}, "task": {{"kind": "calibrate", "contact_nodes": [3], "positions_m": [0.11], "second_stage": 0{scan}}}}}"#
        )
    };
    std::fs::write(d.join("small.json"), task("")).unwrap();
    std::fs::write(d.join("small-other.json"), task(r#", "scan": [6.0, 7.0]"#)).unwrap();
    let cal = |scene: &str, extra: &[&str], out: &Path| {
        let mut a = vec!["run".to_string(), s(&d.join(scene)), "--quiet".into()];
        a.extend(extra.iter().map(|x| x.to_string()));
        a.extend(["--out".to_string(), s(out)]);
        ok(a);
        out.to_path_buf()
    };
    let whole = cal("small.json", &[], &d.join("whole.json"));
    let p1 = cal("small.json", &["--shard", "1/2"], &d.join("p1.json"));
    let p2 = cal("small.json", &["--shard", "2/2"], &d.join("p2.json"));
    let other = cal(
        "small-other.json",
        &["--shard", "1/2"],
        &d.join("other.json"),
    );
    check_kind(
        &d,
        (&p1, &p2, &whole, &other),
        |v| {
            let x = v["entries"][0]["candidate"]["force_position_m"]
                .as_f64()
                .unwrap();
            v["entries"][0]["candidate"]["force_position_m"] = (x + 0.01).into();
        },
        |v| {
            let x = v["entries"][0]["distance"].as_f64().unwrap();
            v["entries"][0]["distance"] = (x - 1.0).into();
        },
        "entries on the study's candidates",
    );
}

/// A diagram part's `sweep.model` edited in every part alike (the parts then agree with each
/// other): its `model_hash` recomputed no longer matches, and the merge refuses naming the part
/// and the field.
#[test]
fn diagram_merge_refuses_an_edited_model() {
    let d = dir("merge_checks_diagram_model");
    let part = |k: usize| {
        let out = d.join(format!("p{k}.json"));
        let mut a: Vec<String> =
            "diagram --from 6.2 --to 6.6 --steps 4 --transient 20 --keep 5 --quiet"
                .split(' ')
                .map(String::from)
                .collect();
        a.extend(["--shard".into(), format!("{k}/2"), "--out".into(), s(&out)]);
        ok(a);
        out
    };
    let (p1, p2) = (part(1), part(2));
    let edit = |v: &mut Value| {
        let m = v["sweep"]["model"].as_object_mut().unwrap();
        let gap = m.get("contact").and_then(|c| c.get("gap1")).cloned();
        assert!(gap.is_some(), "the model holds contact.gap1: {m:?}");
        m.get_mut("contact").unwrap()["gap1"] = 1.2.into();
    };
    let e1 = edited(&p1, &d.join("model-edited-1.json"), edit);
    let e2 = edited(&p2, &d.join("model-edited-2.json"), edit);
    refused(
        &d,
        "edited model",
        &[&e1, &e2],
        &["model-edited-1.json", "sweep.model", "edited"],
    );
}

/// A Monte Carlo part whose sample's drawn values or load seed were edited (no longer the draw
/// of (seed, index)) is refused naming the part and the field, before its content hash.
#[test]
fn montecarlo_merge_refuses_an_edited_draw() {
    let d = dir("merge_checks_montecarlo_draw");
    let part = |k: usize| {
        let out = d.join(format!("p{k}.json"));
        let mut a: Vec<String> = "montecarlo --band 0.2,8 --rms 0.015 --seed 4 --samples 2 --vary contact.gap1=normal:1,0.05 --batch-factor 0.05 --transient-factor 0.5 --depth 0.1 --quiet"
            .split(' ')
            .map(String::from)
            .collect();
        a.extend(["--shard".into(), format!("{k}/2"), "--out".into(), s(&out)]);
        ok(a);
        out
    };
    let (p1, p2) = (part(1), part(2));
    let e = edited(&p2, &d.join("seed-edited.json"), |v| {
        let x = v["samples"][0]["load_seed"].as_u64().unwrap();
        v["samples"][0]["load_seed"] = (x ^ 1).into();
    });
    refused(
        &d,
        "edited load seed",
        &[&p1, &e],
        &["seed-edited.json", "load_seed", "sample 1"],
    );
    let e = edited(&p2, &d.join("values-edited.json"), |v| {
        let x = v["samples"][0]["values"][0].as_f64().unwrap();
        v["samples"][0]["values"][0] = (x + 1e-9).into();
    });
    refused(
        &d,
        "edited values",
        &[&p1, &e],
        &["values-edited.json", "values", "sample 1"],
    );
}
