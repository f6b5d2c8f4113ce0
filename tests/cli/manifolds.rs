//! The `manifold` and `basin` commands on bad input: exit code 2, `error:` and the offending
//! option (with its allowed range) on stderr, nothing on stdout, and no SVG/CSV file. Plus a
//! positive control: `manifold --json --svg --csv` at beta = 41.1 reports no homoclinic
//! intersection and writes both files.

use crate::support::cli;

use cli::{bin, temp_dir};

/// The rejected `manifold` and `basin` command lines (each run with `--model sdof`, `--svg` and,
/// for `manifold`, `--csv`) and the substrings stderr must contain.
const CASES: &[(&[&str], &[&str])] = &[
    (
        &["manifold", "--omega", "0"],
        &["`omega`", "a finite number > 0"],
    ),
    (
        &["manifold", "--omega", "-4.4"],
        &["`omega`", "a finite number > 0"],
    ),
    (
        &["manifold", "--omega", "nan"],
        &["`omega`", "a finite number > 0"],
    ),
    (
        &["manifold", "--omega", "4.4", "--length", "0"],
        &["`length`", "(0, 1000]"],
    ),
    (
        &["manifold", "--omega", "4.4", "--length", "-1"],
        &["`length`", "(0, 1000]"],
    ),
    (
        &["manifold", "--omega", "4.4", "--length", "inf"],
        &["`length`", "(0, 1000]"],
    ),
    (
        &["manifold", "--omega", "4.4", "--continue-from", "-1"],
        &["`continue_from`", "a finite number > 0"],
    ),
    (
        &["manifold", "--omega", "4.4", "--continue-from", "4.4"],
        &["`continue_from`", "other than omega"],
    ),
    (
        &["manifold", "--omega", "4.4", "--section", "space"],
        &["--section", "invalid value"],
    ),
    // A stable symmetric orbit is no saddle.
    (
        &["manifold", "--omega", "4.8", "--transient", "3000"],
        &["`omega`", "a saddle with one real unstable multiplier"],
    ),
    (
        &["manifold", "--omega", "4.4", "--set", "sdof.beta=nan"],
        &["`sdof.beta`", "a finite number"],
    ),
    (
        &["basin", "--omega", "4.4", "--grid", "1"],
        &["`grid`", "2..=2000"],
    ),
    (
        &["basin", "--omega", "4.4", "--grid", "-5"],
        &["`grid`", "2..=2000"],
    ),
    (
        &["basin", "--omega", "4.4", "--grid", "5000"],
        &["`grid`", "2..=2000"],
    ),
    (
        &["basin", "--omega", "4.4", "--max-iter", "0"],
        &["`max_iter`", "1..=1000000"],
    ),
    (
        &["basin", "--omega", "4.4", "--window", "1,2,3"],
        &["`--window`", "four finite numbers"],
    ),
    (
        &["basin", "--omega", "4.4", "--window", "2,1,0,1"],
        &["`--window`", "h0 < h1"],
    ),
    (
        &["basin", "--omega", "4.4", "--window", "0,1,a,2"],
        &["`--window`", "four finite numbers"],
    ),
    (
        &["basin", "--omega", "4.4", "--window", "0,1,0,inf"],
        &["`--window`", "four finite numbers"],
    ),
    (
        &["basin", "--omega", "4.4", "--length", "-1"],
        &["`length`", "[0, 1000]"],
    ),
    (
        &["basin", "--omega", "0"],
        &["`omega`", "a finite number > 0"],
    ),
];

#[test]
fn bad_input_to_manifold_and_basin_exits_2_naming_the_option() {
    let dir = temp_dir("bad");
    let sdof = ["--model", "sdof"];
    for (i, &(args, expect)) in CASES.iter().enumerate() {
        let svg = dir.join(format!("case{i}.svg"));
        let csv = dir.join(format!("case{i}.csv"));
        let mut cmd = bin();
        cmd.args(args);
        if !args.contains(&"--set") {
            cmd.args(sdof);
        } else {
            cmd.args(["--model", "sdof"]);
        }
        cmd.args(["--svg", &svg.to_string_lossy()]);
        if args[0] == "manifold" {
            cmd.args(["--csv", &csv.to_string_lossy()]);
        }
        let out = cmd.output().expect("run vibroimpact");
        let err = String::from_utf8_lossy(&out.stderr);
        // "Not a saddle there" is a numerical finding on a valid input: exit 3 (numerical failure).
        let want = if expect.iter().any(|e| e.contains("saddle")) {
            3
        } else {
            2
        };
        assert_eq!(
            out.status.code(),
            Some(want),
            "case {i} {args:?}: exit code; stderr: {err}"
        );
        assert!(out.stdout.is_empty(), "case {i} {args:?}: stdout not empty");
        for e in expect {
            assert!(
                err.contains(e),
                "case {i} {args:?}: stderr lacks {e:?}: {err}"
            );
        }
        assert!(!err.contains("panicked"), "case {i}: {err}");
        assert!(
            !svg.exists() && !csv.exists(),
            "case {i} {args:?}: output file written"
        );
    }
    // The beam: its basin picture is a plane through the saddle, without a W^s overlay (no
    // inverse map for the beam, and a 1-D W^s half-manifold is not the cut of a hypersurface).
    let svg = dir.join("beam.svg");
    let out = bin()
        .args([
            "basin",
            "--omega",
            "5.407",
            "--length",
            "1",
            "--svg",
            &svg.to_string_lossy(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("`length`") && err.contains("0 on a beam"),
        "{err}"
    );
    assert!(!svg.exists());
    let bad_scene = dir.join("scene.json");
    std::fs::write(
        &bad_scene,
        r#"{"task": {"kind": "manifold", "omega": 5.407, "stable": true, "svg": "never.svg"}}"#,
    )
    .unwrap();
    let out = bin()
        .args(["run", &bad_scene.to_string_lossy()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("`stable`") && err.contains("model = beam"),
        "{err}"
    );
    let bad_scene2 = dir.join("scene2.json");
    std::fs::write(
        &bad_scene2,
        r#"{"model": {"model": "sdof"}, "task": {"kind": "basin", "omega": 4.4, "grid": 0}}"#,
    )
    .unwrap();
    let out = bin()
        .args(["run", &bad_scene2.to_string_lossy()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("`grid`"), "{err}");
}

#[test]
fn manifold_json_svg_csv_at_beta_41_1() {
    let dir = temp_dir("ok");
    let svg = dir.join("m.svg");
    let csv = dir.join("m.csv");
    let out = bin()
        .args([
            "manifold",
            "--model",
            "sdof",
            "--set",
            "sdof.beta=41.1",
            "--omega",
            "4.4",
            "--continue-from",
            "4.8",
            "--length",
            "3",
            "--json",
        ])
        .args([
            "--svg",
            &svg.to_string_lossy(),
            "--csv",
            &csv.to_string_lossy(),
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["homoclinic"]["found"], false);
    assert_eq!(v["curves"].as_array().unwrap().len(), 4);
    assert_eq!(v["foci"].as_array().unwrap().len(), 2);
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("curve,index,level,coords") && text.contains("Ws-,"));
}
