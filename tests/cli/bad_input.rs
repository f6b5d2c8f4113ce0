//! The command line on bad input: every rejected input exits with code 2, prints `error:` and
//! the offending key (with its allowed range) on stderr, never panics, and leaves no output file
//! and nothing on stdout. Plus positive controls for `simulate --json --csv` and `modes --json`.
//!
//! The messages quoted here are tabulated in `docs/bad-input.md`.

use crate::support::cli;

use cli::{bin, run, s, temp_dir, write};
use std::path::{Path, PathBuf};

/// One rejected input: the arguments, substrings stderr must contain (the key first, then the
/// allowed range or the reason), and the `--csv` path that must not exist afterwards.
struct Case {
    args: Vec<String>,
    expect: Vec<String>,
    out: Option<PathBuf>,
}

/// The bad `simulate` options, one each, and the substrings stderr must contain: run after
/// `simulate` and the defaults `--omega 6.505 --periods 3` (where the case gives no value of its
/// own), with a `--csv` that must not appear.
const SIMULATE: &[(&[&str], &[&str])] = &[
    (&["--omega", "0"], &["`omega`", "a finite number > 0"]),
    (&["--omega", "-1"], &["`omega`", "a finite number > 0"]),
    (&["--omega", "nan"], &["`omega`", "a finite number > 0"]),
    (&["--omega", "inf"], &["`omega`", "a finite number > 0"]),
    (&["--periods", "0"], &["`periods`", "an integer >= 1"]),
    (
        &["--periods", "-1"],
        &["`--periods`", "allowed an integer in"],
    ),
    // A zero or negative gap is a preload: every gap, the shorthand's too, in [-1e6, 1e6] or
    // none, named as given.
    (
        &["--set", "contact.gap1=-2e6"],
        &["`contact.gap1`", "[-1e6, 1e6]"],
    ),
    (
        &["--set", "contacts.0.gap_pos=-2e6"],
        &["`contacts.0.gap_pos`", "[-1e6, 1e6]"],
    ),
    (
        &["--set", "contact.gap2=NaN"],
        &["`contact.gap2`", "a finite number in [-1e6, 1e6]"],
    ),
    (
        &["--set", "contact.gap2=inf"],
        &["`contact.gap2`", "a finite number in [-1e6, 1e6]"],
    ),
    (
        &["--set", "beam.length=0"],
        &["`beam.length`", "a finite number > 0"],
    ),
    (
        &["--set", "beam.density=-5"],
        &["`beam.density`", "a finite number > 0"],
    ),
    (
        &["--set", "beam.area=1e999"],
        &["`beam.area`", "a finite number > 0"],
    ),
    (
        &["--set", "beam.flexural_rigidity=0"],
        &["`beam.flexural_rigidity`", "a finite number > 0"],
    ),
    (
        &["--set", "beam.c_m=-1"],
        &["`beam.c_m`", "a finite number >= 0"],
    ),
    (
        &["--set", "beam.k_tra=-1"],
        &["`beam.k_tra`", "a finite number > 0"],
    ),
    (
        &["--set", "beam.k_rot=0"],
        &["`beam.k_rot`", "a finite number > 0"],
    ),
    (
        &["--set", "beam.omega0=0"],
        &["`beam.omega0`", "a finite number > 0"],
    ),
    (
        &["--set", "beam.elements=0"],
        &["`beam.elements`", "an integer in 1..=256"],
    ),
    (
        &["--set", "beam.elements=1.5"],
        &["`beam.elements`", "expected usize"],
    ),
    (
        &["--set", "contact.stiffness=0"],
        &["`contact.stiffness`", "a finite number > 0"],
    ),
    (
        &["--set", "contact.gap_m=0"],
        &["`contact.gap_m`", "a finite number > 0"],
    ),
    (
        &["--set", "contact.node=9"],
        &["`contact.node`", "a node in 0..=4"],
    ),
    (
        &["--set", "contact.node=-1"],
        &["`contact.node`", "expected usize"],
    ),
    (
        &["--set", "force.node=5"],
        &["`force.node`", "a node in 0..=4"],
    ),
    (
        &["--set", "beam.omega0=fast"],
        &[
            "`beam.omega0`",
            "a number in rad/s, \"fe_fundamental\" or \"equivalent_sdof\"",
        ],
    ),
    (
        &["--set", "beam.k1_equivalent=-1"],
        &["`beam.k1_equivalent`", "a finite number > 0"],
    ),
    (
        &["--set", "force.position_m=0.7"],
        &["`force.position_m`", "a position in [0, 0.64] m"],
    ),
    (
        &["--set", "force.amplitude=inf"],
        &["`force.amplitude`", "a finite number"],
    ),
    (
        &["--set", "model=foo"],
        &["`model`", "expected `beam` or `sdof`"],
    ),
    (
        &["--set", "no.such.key=1"],
        &["unknown key `no.such.key`", "valid keys:"],
    ),
    (
        &["--set", "contact.gap1"],
        &["`--set`", "`contact.gap1`", "KEY=VALUE"],
    ),
    (
        &["--set", "sdof.w2=0.5", "--model", "sdof"],
        &["`sdof.w2`", "a finite number > 1"],
    ),
    (
        &["--set", "sdof.zeta=1.5", "--model", "sdof"],
        &["`sdof.zeta`", "0 <= zeta < 1"],
    ),
    (
        &["--set", "sdof.beta=nan", "--model", "sdof"],
        &["`sdof.beta`", "a finite number"],
    ),
    (
        &["--dt", "0", "--integrator", "newmark"],
        &["`dt`", "a finite number > 0"],
    ),
    (
        &["--dt", "nan", "--integrator", "newmark"],
        &["`dt`", "a finite number > 0"],
    ),
    (
        &["--transient", "5", "--periods", "5"],
        &["`transient`", "an integer < periods (5)"],
    ),
    (
        &["--samples-per-period", "0"],
        &["`samples_per_period`", "an integer in 1..=100000"],
    ),
];

/// `simulate` with one bad option each ([`SIMULATE`]), a CSV into a missing directory, and `modes`
/// with a bad beam.
fn simulate_and_modes_cases(dir: &Path) -> Vec<Case> {
    let mut cases: Vec<Case> = Vec::new();
    for (i, (extra, expect)) in SIMULATE.iter().enumerate() {
        let out = dir.join(format!("simulate{i}.csv"));
        let mut args = s(&["simulate"]);
        // Defaults first so that the case's own --omega / --periods is the one that counts.
        if !extra.contains(&"--omega") {
            args.extend(s(&["--omega", "6.505"]));
        }
        if !extra.contains(&"--periods") {
            args.extend(s(&["--periods", "3"]));
        }
        args.extend(s(extra));
        args.extend(s(&["--csv", &out.to_string_lossy()]));
        cases.push(Case {
            args,
            expect: s(expect),
            out: Some(out),
        });
    }

    // A CSV into a directory that does not exist: the write itself fails.
    let nodir = dir.join("no-such-dir").join("x.csv");
    cases.push(Case {
        args: s(&[
            "simulate",
            "--omega",
            "6.505",
            "--periods",
            "2",
            "--csv",
            &nodir.to_string_lossy(),
        ]),
        expect: s(&[&nodir.to_string_lossy(), "cannot write"]),
        out: Some(nodir.clone()),
    });

    // `modes` with a bad beam.
    cases.push(Case {
        args: s(&["modes", "--elements", "0"]),
        expect: s(&["`beam.elements`", "1..=256"]),
        out: None,
    });
    cases.push(Case {
        args: s(&["modes", "--set", "beam.length=0"]),
        expect: s(&["`beam.length`", "> 0"]),
        out: None,
    });
    cases
}

/// `run` with bad scene files (the scenes that could run name a CSV that must not appear), a
/// missing one, and a good one with a bad `--set`.
fn scene_cases(dir: &Path) -> Vec<Case> {
    let mut cases: Vec<Case> = Vec::new();
    let scene_csv = |name: &str| dir.join(format!("{name}.csv"));
    let sim = |name: &str| serde_json::json!({"kind": "simulate", "omega": 6.505, "periods": 3, "csv": scene_csv(name).to_string_lossy()});
    let scenes: Vec<(&str, String, Vec<&str>)> = vec![
        ("malformed", "{\"task\": {\"kind\": \"simulate\", \"omega\": 6.505\n".into(), vec!["malformed scene", "EOF while parsing"]),
        ("not_json", "model: beam\n".into(), vec!["malformed scene", "expected value"]),
        (
            "unknown_top",
            serde_json::json!({"task": sim("unknown_top"), "colour": "red"}).to_string(),
            vec!["malformed scene", "at `colour`", "unknown field `colour`", "`description`, `model`, `task`"],
        ),
        (
            "unknown_model",
            serde_json::json!({"model": {"beam": {"lenght": 1.0}}, "task": sim("unknown_model")}).to_string(),
            vec!["malformed scene", "at `model.beam.lenght`", "unknown field `lenght`", "`length`"],
        ),
        (
            "unknown_task",
            serde_json::json!({"task": {"kind": "simulate", "omega": 6.505, "periods": 3, "bogus": 1}}).to_string(),
            vec!["malformed scene", "at `task`", "unknown field `bogus`", "`omega`, `periods`"],
        ),
        ("unknown_kind", r#"{"task": {"kind": "dance"}}"#.into(), vec!["malformed scene", "at `task.kind`", "unknown variant `dance`", "expected one of `modes`, `simulate`"]),
        (
            "wrong_type_model",
            r#"{"model": {"beam": {"elements": "four"}}, "task": {"kind": "modes"}}"#.into(),
            vec!["malformed scene", "at `model.beam.elements`", "expected usize"],
        ),
        (
            "wrong_type_pretty",
            "{\n  \"model\": {\n    \"contact\": {\"node\": 3, \"gap1\": true}\n  },\n  \"task\": {\"kind\": \"modes\"}\n}\n".into(),
            vec!["malformed scene", "at `model.contact.gap1`", "a gap is a number", "line 3"],
        ),
        (
            "wrong_type_task",
            r#"{"task": {"kind": "simulate", "omega": "fast", "periods": 3}}"#.into(),
            vec!["malformed scene", "at `task`", "expected f64"],
        ),
        ("no_task", r#"{"description": "x"}"#.into(), vec!["malformed scene", "missing field `task`"]),
        (
            "negative_gap",
            // A negative gap is a preload, in [-1e6, 1e6].
            serde_json::json!({"model": {"contact": {"gap1": -2e6}}, "task": sim("negative_gap")}).to_string(),
            vec!["`contact.gap1`", "[-1e6, 1e6]"],
        ),
        (
            "zero_stiffness",
            serde_json::json!({"model": {"contact": {"stiffness": 0.0}}, "task": sim("zero_stiffness")}).to_string(),
            vec!["`contact.stiffness`", "a finite number > 0"],
        ),
        (
            "bad_node",
            serde_json::json!({"model": {"contact": {"node": 9}}, "task": sim("bad_node")}).to_string(),
            vec!["`contact.node`", "a node in 0..=4"],
        ),
        (
            "omega_zero",
            serde_json::json!({"task": {"kind": "simulate", "omega": 0.0, "periods": 3}}).to_string(),
            vec!["`omega`", "a finite number > 0"],
        ),
        (
            "omega_overflow",
            r#"{"task": {"kind": "simulate", "omega": 1e999, "periods": 3}}"#.into(),
            vec!["malformed scene", "at `task.omega`", "number out of range"],
        ),
        (
            "periods_zero",
            serde_json::json!({"task": {"kind": "simulate", "omega": 6.505, "periods": 0}}).to_string(),
            vec!["`periods`", "an integer >= 1"],
        ),
        (
            "initial_wrong_length",
            serde_json::json!({"description": "must not be printed", "task": {"kind": "simulate", "omega": 6.505, "periods": 3,
                // Relative: a scene's paths are resolved next to it; the same file
                // as `scene_csv("initial_wrong_length")`.
                "csv": "initial_wrong_length.csv", "initial": {"x": [0.0, 0.0], "v": [0.0, 0.0]}}})
            .to_string(),
            vec!["`initial.x`", "length 10"],
        ),
    ];
    for (name, text, expect) in &scenes {
        let path = write(dir, &format!("{name}.json"), text);
        let mut e = s(expect);
        if e[0] == "malformed scene" {
            e.push(path.clone());
        }
        cases.push(Case {
            args: s(&["run", &path]),
            expect: e,
            out: Some(scene_csv(name)),
        });
    }
    let missing = dir.join("missing.json").to_string_lossy().into_owned();
    cases.push(Case {
        args: s(&["run", &missing]),
        expect: s(&[&missing, "cannot read scene file"]),
        out: None,
    });
    let good_scene = write(dir, "good.json", r#"{"task": {"kind": "modes"}}"#);
    cases.push(Case {
        args: s(&["run", &good_scene, "--set", "beam.density=-5"]),
        expect: s(&["`beam.density`", "a finite number > 0"]),
        out: None,
    });
    cases
}

/// `simulate --initial` with bad files: wrong lengths, malformed, missing.
fn initial_cases(dir: &Path) -> Vec<Case> {
    let mut cases: Vec<Case> = Vec::new();
    let ten = "[0,0,0,0,0,0,0,0,0,0]";
    let initials: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "initial_x",
            format!(r#"{{"x": [0, 0, 0], "v": {ten}}}"#),
            vec!["`initial.x`", "of length 3", "allowed length 10"],
        ),
        (
            "initial_v",
            format!(r#"{{"x": {ten}, "v": [0]}}"#),
            vec!["`initial.v`", "of length 1", "allowed length 10"],
        ),
        (
            "initial_sdof",
            format!(r#"{{"x": {ten}, "v": {ten}}}"#),
            vec![
                "`initial.x`",
                "of length 10",
                "allowed length 1",
                "model = sdof",
            ],
        ),
        (
            "initial_phase",
            format!(r#"{{"period": 2, "phase": 5.0, "x": {ten}, "v": {ten}}}"#),
            vec!["`initial.phase`", "[0, T)"],
        ),
        (
            "initial_tau",
            format!(r#"{{"tau": -1, "x": {ten}, "v": {ten}}}"#),
            vec!["`initial.tau`", ">= 0"],
        ),
        (
            "initial_malformed",
            "{\"x\": [0,".into(),
            vec!["malformed --initial file", "EOF while parsing"],
        ),
        (
            "initial_unknown",
            format!(r#"{{"x": {ten}, "v": {ten}, "y": 1}}"#),
            vec!["malformed --initial file", "unknown field `y`"],
        ),
        (
            "initial_type",
            format!(r#"{{"x": [0, 0, 0, 0, 0, 0, 0, 0, "z", 0], "v": {ten}}}"#),
            vec!["malformed --initial file", "at `x[8]`", "expected f64"],
        ),
        (
            "initial_missing_v",
            r#"{"x": [0]}"#.into(),
            vec!["malformed --initial file", "missing field `v`"],
        ),
        (
            "initial_final",
            r#"{"omega": 6.505, "final": {"x": 1, "v": []}}"#.into(),
            vec![
                "malformed --initial file",
                "at `final.x`",
                "expected a sequence",
            ],
        ),
    ];
    for (name, text, expect) in &initials {
        let path = write(dir, &format!("{name}.json"), text);
        let out = dir.join(format!("{name}.csv"));
        let mut args = s(&[
            "simulate",
            "--omega",
            "6.505",
            "--periods",
            "3",
            "--initial",
            &path,
            "--csv",
            &out.to_string_lossy(),
        ]);
        if *name == "initial_sdof" {
            args.extend(s(&["--model", "sdof"]));
        }
        let mut e = s(expect);
        if !expect[0].starts_with("malformed") {
            e.insert(0, "invalid value".into());
        }
        cases.push(Case {
            args,
            expect: e,
            out: Some(out),
        });
    }
    let missing_init = dir.join("no-initial.json").to_string_lossy().into_owned();
    cases.push(Case {
        args: s(&[
            "simulate",
            "--omega",
            "6.505",
            "--periods",
            "3",
            "--initial",
            &missing_init,
        ]),
        expect: s(&[&missing_init, "cannot read --initial file"]),
        out: None,
    });
    cases
}

/// What is wrong with each case's run (exit code 2, `error:` and every expected substring on
/// stderr, the valid keys listed after an unknown key, no panic, nothing on stdout, no output
/// file): one line per failing case.
fn failures(cases: &[Case]) -> Vec<String> {
    let valid = vibroimpact::scene::valid_keys();
    assert!(valid.len() >= 20, "valid_keys: {valid:?}");
    let mut failures = Vec::new();
    for c in cases {
        let o = run(&c.args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        let stdout = String::from_utf8_lossy(&o.stdout);
        let mut why = Vec::new();
        if o.status.code() != Some(2) {
            why.push(format!("exit code {:?}, want 2", o.status.code()));
        }
        if !stderr.contains("error:") {
            why.push("stderr lacks `error:`".into());
        }
        if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
            why.push("panic".into());
        }
        for e in &c.expect {
            if !stderr.contains(e.as_str()) {
                why.push(format!("stderr lacks {e:?}"));
            }
        }
        if stderr.contains("unknown key") {
            for k in &valid {
                if !stderr.contains(k.as_str()) {
                    why.push(format!("the list of valid keys lacks {k}"));
                }
            }
        }
        if !stdout.is_empty() {
            why.push(format!("stdout not empty: {stdout:?}"));
        }
        if let Some(out) = &c.out {
            if out.exists() {
                why.push(format!("output file {} exists", out.display()));
            }
        }
        if !why.is_empty() {
            failures.push(format!(
                "{:?}\n    {}\n    stderr: {}",
                c.args,
                why.join("; "),
                stderr.trim()
            ));
        }
    }
    failures
}

#[test]
fn bad_input_is_rejected_with_exit_code_2_and_a_named_key() {
    let dir = temp_dir("bad_input");
    let mut cases = simulate_and_modes_cases(&dir);
    cases.extend(scene_cases(&dir));
    cases.extend(initial_cases(&dir));
    let failures = failures(&cases);
    // No temporary file of the atomic writer is left behind either.
    let leftovers: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp") || n.ends_with(".csv"))
        .collect();
    assert!(
        leftovers.is_empty(),
        "files left in {}: {leftovers:?}",
        dir.display()
    );
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

#[test]
fn simulate_json_and_csv() {
    let dir = temp_dir("simulate_json_and_csv");
    let csv = dir.join("out.csv");
    let o = run(&s(&[
        "simulate",
        "--omega",
        "6.505",
        "--periods",
        "3",
        "--json",
        "--csv",
        &csv.to_string_lossy(),
    ]));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "stderr: {stderr}");
    // The one written file is listed on stderr, nothing else.
    assert_eq!(
        stderr,
        format!("wrote {}\n", csv.display()),
        "stderr: {stderr}"
    );
    let v: serde_json::Value =
        serde_json::from_slice(&o.stdout).expect("stdout is one JSON document");
    assert!(v["events"].is_array(), "{v}");
    assert!(v["section_velocities"].is_array(), "{v}");
    let f = &v["final"];
    assert!(f["tau"].as_f64().is_some_and(f64::is_finite), "{f}");
    assert_eq!(f["x"].as_array().map(Vec::len), Some(10), "{f}");
    assert_eq!(f["v"].as_array().map(Vec::len), Some(10), "{f}");
    let period = v["period"].as_f64().unwrap();
    assert!(
        (f["tau"].as_f64().unwrap() - 3.0 * period).abs() < 1e-9,
        "final tau {f} vs 3 T = {}",
        3.0 * period
    );

    let text = std::fs::read_to_string(&csv).expect("the CSV exists");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("tau,x,v"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(
        rows.len(),
        1 + 3 * 64,
        "one row at the start and 64 per period"
    );
    for r in &rows {
        let cols: Vec<f64> = r.split(',').map(|c| c.parse().expect("a number")).collect();
        assert_eq!(cols.len(), 3, "{r}");
        assert!(cols.iter().all(|c| c.is_finite()), "{r}");
    }
    // The "final" object is accepted back by --initial.
    let init = write(&dir, "final.json", &f.to_string());
    let o = run(&s(&[
        "simulate",
        "--omega",
        "6.505",
        "--periods",
        "1",
        "--initial",
        &init,
        "--json",
    ]));
    assert_eq!(
        o.status.code(),
        Some(0),
        "stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn modes_json() {
    let o = run(&s(&["modes", "--json"]));
    assert_eq!(
        o.status.code(),
        Some(0),
        "stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_slice(&o.stdout).expect("stdout is one JSON document");
    // The fundamental (tests/model/modes.rs checks it against the continuous beam) and the default
    // time scale omega0 = sqrt(k1 / m), k1 = F / (beta X0) (Appendix A), recomputed here from
    // Table 1: F = 6 N, beta = 51.0997, X0 = 1.25e-4 m, m = rho A L.
    let w1 = v["fundamental_rad_s"].as_f64().expect("fundamental_rad_s");
    assert!((w1 - 46.1896).abs() < 1e-4, "fundamental = {w1}");
    let w0 = v["omega0_rad_s"].as_f64().expect("omega0_rad_s");
    let k1: f64 = 6.0 / (51.0997 * 1.25e-4);
    let m = 9347.51 * 7.088e-5 * 0.64;
    assert!((w0 - (k1 / m).sqrt()).abs() < 1e-12 * w0, "omega0 = {w0}");
    assert_eq!(v["omega0_definition"], "equivalent_sdof");
    let f = v["frequencies_rad_s"]
        .as_array()
        .expect("frequencies_rad_s");
    let r = v["ratios"].as_array().expect("ratios");
    let d = v["dimensionless"].as_array().expect("dimensionless");
    assert_eq!(f.len(), r.len());
    assert_eq!(f.len(), d.len());
    assert!(!f.is_empty());
    assert!((r[0].as_f64().unwrap() - 1.0).abs() < 1e-12);
    assert!((f[0].as_f64().unwrap() - w1).abs() < 1e-12);
    assert!((d[0].as_f64().unwrap() - w1 / w0).abs() < 1e-12);
}

#[test]
fn paper_scene_fig05a_runs() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/validation/paper/fig05a.json");
    let o = run(&s(&["run", scene, "--json"]));
    assert_eq!(
        o.status.code(),
        Some(0),
        "stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_slice(&o.stdout).expect("stdout is one JSON document");
    assert_eq!(v["omega"].as_f64(), Some(6.505));
    assert!(
        !v["section_velocities"].as_array().unwrap().is_empty(),
        "impacts on Sigma after the transient"
    );
}

#[test]
fn closed_stdout_is_an_error_not_a_panic() {
    // The reader of stdout goes away before the report is printed (as `vibroimpact ... | head -1`).
    for args in [
        s(&["modes", "--json"]),
        s(&["modes"]),
        s(&["simulate", "--omega", "6.505", "--periods", "20", "--json"]),
    ] {
        let mut child = bin()
            .args(&args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("spawn vibroimpact");
        drop(child.stdout.take());
        let o = child.wait_with_output().expect("wait for vibroimpact");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        // 2 with `error: stdout: Broken pipe` when the write came after the close, else 0.
        assert!(
            matches!(o.status.code(), Some(0) | Some(2)),
            "{args:?}: {:?} {stderr}",
            o.status
        );
        if o.status.code() == Some(2) {
            assert!(stderr.contains("error: stdout:"), "{args:?}: {stderr}");
        }
    }
}
