//! `calibrate --shard K/N --out FILE` + `merge`: 4 parts of a small study (2 force positions x 2
//! omega0 definitions, no second stage), merged in reverse order, give the unsharded document byte
//! for byte and the unsharded run's ranking; a part of another study (another scan range), a
//! missing and a repeated part each exit 2.

use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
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

#[test]
fn calibrate_parts_merge_to_the_unsharded_run_and_ranking() {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("shard_calibrate");
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let p = |n: &str| d.join(n).to_str().unwrap().to_string();
    let task = |scan: &str| {
        format!(
            r#"{{"description": "t", "model": {{}}, "task": {{"kind": "calibrate", "contact_nodes": [3], "positions_m": [0.11, 0.12], "second_stage": 0{scan}}}}}"#
        )
    };
    std::fs::write(p("small.json"), task("")).unwrap();
    std::fs::write(p("other.json"), task(r#", "scan": [6.0, 7.0]"#)).unwrap();
    let (rc, whole_report, err) = run(&[
        "calibrate",
        "--scene",
        &p("small.json"),
        "--out",
        &p("whole.json"),
        "--quiet",
        "--json",
    ]);
    assert_eq!(rc, 0, "{err}");
    for k in 1..=4 {
        let (rc, _, err) = run(&[
            "calibrate",
            "--scene",
            &p("small.json"),
            "--shard",
            &format!("{k}/4"),
            "--out",
            &p(&format!("part-{k}.json")),
            "--quiet",
        ]);
        assert_eq!(rc, 0, "{err}");
    }
    let parts: Vec<String> = (1..=4)
        .rev()
        .map(|k| p(&format!("part-{k}.json")))
        .collect();
    let mut args = vec!["merge".to_string()];
    args.extend(parts.iter().cloned());
    args.extend(["--out".into(), p("merged.json"), "--json".into()]);
    let args: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    let (rc, merged_report, err) = run(&args);
    assert_eq!(rc, 0, "{err}");
    assert_eq!(
        std::fs::read(p("merged.json")).unwrap(),
        std::fs::read(p("whole.json")).unwrap()
    );
    // The same ranking: candidates and distances in the same order as the unsharded report.
    let w: serde_json::Value = serde_json::from_str(&whole_report).unwrap();
    let m: serde_json::Value = serde_json::from_str(&merged_report).unwrap();
    let key = |v: &serde_json::Value| (v["candidate"].to_string(), v["distance"].as_f64().unwrap());
    let wr: Vec<_> = w["ranking"].as_array().unwrap().iter().map(key).collect();
    let mr: Vec<_> = m["ranking"].as_array().unwrap().iter().map(key).collect();
    assert_eq!(wr.len(), 4);
    assert_eq!(wr, mr);

    let x = p("x.json");
    let (rc, _, err) = run(&["merge", &parts[0], &parts[1], &parts[2], "--out", &x]);
    assert_eq!(rc, 2);
    assert!(err.contains("missing 1/4"), "{err}");
    let (rc, _, err) = run(&[
        "merge", &parts[0], &parts[1], &parts[2], &parts[3], &parts[3], "--out", &x,
    ]);
    assert_eq!(rc, 2);
    assert!(err.contains("only once"), "{err}");
    let (rc, _, err) = run(&[
        "calibrate",
        "--scene",
        &p("other.json"),
        "--shard",
        "4/4",
        "--out",
        &p("foreign-4.json"),
        "--quiet",
    ]);
    assert_eq!(rc, 0, "{err}");
    let (rc, _, err) = run(&[
        "merge",
        &p("foreign-4.json"),
        &parts[1],
        &parts[2],
        &parts[3],
        "--out",
        &x,
    ]);
    assert_eq!(rc, 2);
    assert!(err.contains("a part of the same study"), "{err}");
    assert!(!d.join("x.json").exists());
}
