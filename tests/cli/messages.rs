//! Messages of refused input: a number is printed short (`1e-300`, not 300 digits), the
//! unknown-key list names every key pattern, a duplicate key inside any object of a scene's
//! model is refused naming its path, and the calibration merge report has no Rust debug text.

use crate::support::cli;

use cli::{assert_rejected, p, temp_dir};

#[test]
fn numbers_in_messages_are_short() {
    let sim = |extra: &[&str]| {
        let mut a = cli::w("simulate --periods 3");
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            sim(&["--omega", "1e-300"]),
            "invalid value 1e-300 for `omega`",
        ),
        (
            sim(&["--omega", "6.3", "--set", "contact.gap1=1e300"]),
            "invalid value 1e300 for `contact.gap1`",
        ),
        (
            cli::w("wear --omega 9.9 --to-gap 1e-300"),
            "invalid value 1e-300 for `to_gap`",
        ),
        // A count keeps its digits.
        (
            cli::w("diagram --from 6 --to 7 --steps 3 --transient 18446744073709551615"),
            "invalid value 18446744073709551615 for `transient`",
        ),
    ];
    for (a, expect) in &cases {
        assert_rejected(a, &[expect], &[]);
        let err = String::from_utf8_lossy(&cli::run(a).stderr).into_owned();
        assert!(!err.contains("00000000000000000000000"), "{err}");
    }
}

#[test]
fn the_unknown_key_list_names_every_key_pattern() {
    let r = cli::run(&cli::w("simulate --omega 6.3 --periods 3 --set no.such=1"));
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    for k in [
        "contacts.K.node",
        "contacts.K.dashpot_neg",
        "loads.K.position_m",
        "loads.K.phase",
        "base.amplitude",
        "sdof.w2_1",
        "sdof.w2_2",
    ] {
        assert!(err.contains(k), "lacks {k}: {err}");
    }
}

/// A key twice inside `contacts`, `loads`, `base` or `sdof` of a scene is refused as elsewhere,
/// naming its path (serde_json's `Value` would keep the last silently).
#[test]
fn a_duplicate_key_anywhere_in_a_model_is_refused() {
    let d = temp_dir("dup");
    let task = r#""task": {"kind": "simulate", "omega": 6.3, "periods": 3}"#;
    let cases = [
        (
            r#"{"contacts": [{"stiffness": 1e5, "stiffness": 2e5}]}"#,
            "model.contacts[0].stiffness",
        ),
        (
            r#"{"contacts": [{}, {"node": 2, "node": 3}]}"#,
            "model.contacts[1].node",
        ),
        (
            r#"{"loads": [{"node": 2, "amplitude": 1, "amplitude": 3}]}"#,
            "model.loads[0].amplitude",
        ),
        (
            r#"{"base": {"amplitude": 0.1, "amplitude": 0.2}}"#,
            "model.base.amplitude",
        ),
        (
            r#"{"model": "sdof", "sdof": {"beta": 1, "beta": 2}}"#,
            "model.sdof.beta",
        ),
        (
            r#"{"model": "sdof", "sdof": {"beta": 1}, "sdof": {"zeta": 0.1}}"#,
            "model.sdof",
        ),
    ];
    for (i, (model, path)) in cases.iter().enumerate() {
        let f = cli::write(
            &d,
            &format!("dup{i}.json"),
            &format!("{{\"model\": {model}, {task}}}"),
        );
        assert_rejected(
            &["run", &f],
            &[&format!("at `{path}`"), "duplicate field"],
            &[],
        );
    }
}

#[test]
fn the_calibration_merge_report_has_no_debug_text() {
    let d = temp_dir("calmerge");
    let scene = cli::write(
        &d,
        "cal.json",
        r#"{"model": {}, "task": {"kind": "calibrate", "contact_nodes": [2, 3], "positions_m": [0.11], "omega0": ["equivalent_sdof"], "scan": [6.4, 6.6], "second_stage": 0}}"#,
    );
    let part = |k: u32| p(&d.join(format!("p{k}.json")));
    for k in 1..=2 {
        let r = cli::run(&[
            "calibrate",
            "--scene",
            &scene,
            "--quiet",
            "--shard",
            &format!("{k}/2"),
            "--out",
            &part(k),
        ]);
        assert_eq!(
            r.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&r.stderr)
        );
    }
    let r = cli::run(&["merge", &part(1), &part(2), "--out", &p(&d.join("m.json"))]);
    let out = String::from_utf8_lossy(&r.stdout);
    assert_eq!(
        r.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(out.contains("omega0 equivalent_sdof, damping off"), "{out}");
    assert!(out.contains("loss at - (none)"), "{out}");
    for debug in ["Some(", "None", "EquivalentSdof", "false"] {
        assert!(!out.contains(debug), "{debug}: {out}");
    }
}
