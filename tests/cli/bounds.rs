//! Bounds through the binary: what was wrong before and is now refused, bounded or printed
//! faithfully (rows "input, old, new" in docs/bad-input.md, "what now behaves differently").
//!
//! - unbounded counts ran until killed (`orbit --transient u64::MAX`, `wear --step 1e-9`,
//!   `diagram --steps 1e6 --keep 1e5`) or failed without naming the value (`--dt 1e-300`);
//! - `run /dev/zero` read until memory ran out; a scene with a UTF-8 BOM was "malformed";
//! - an initial state at `period` u64::MAX or `tau` 1e300 integrated nothing, exit 0;
//! - the text report printed `x = [inf]` for a finite state;
//! - a scene's `description` reached the terminal with its escape sequences;
//! - a scene could write anywhere (`../x.csv`, absolute paths), nothing said what was written;
//! - several outputs, one unwritable: the others were left behind;
//! - `--omega -inf` was taken for a flag; `run --help` did not list the task kinds.

use crate::support::cli;

use cli::{assert_rejected, run, temp_dir, w, write};

fn out(args: &[String]) -> (Option<i32>, String, String) {
    let o = run(args);
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn unbounded_counts_are_refused_with_their_range() {
    let cases: &[(&str, &[&str])] = &[
        ("orbit --omega 6.3 --transient 18446744073709551615", &["`transient`", "0..=10000000"]),
        (
            "continue --from 6.3 --to 6.32 --step 0.01 --transient 18446744073709551615",
            &["`transient`", "0..=10000000"],
        ),
        ("wear --omega 6.3 --to-gap 1.01 --transient 18446744073709551615", &["`transient`"]),
        ("wear --omega 6.3 --to-gap 1.01 --step 1e-9", &["`step`", "[1e-6, 1]"]),
        (
            "simulate --omega 6.3 --periods 3 --integrator newmark --dt 1e-300",
            &["`dt`", "T / 1e6"],
        ),
        (
            "simulate --omega 6.3 --periods 3 --integrator newmark --dt 1e-9",
            &["`dt`", "T / 1e6"],
        ),
        (
            "diagram --from 6 --to 7 --steps 1000000 --keep 100000 --quiet",
            &["`keep`", "steps * keep <= 10000000"],
        ),
        (
            "simulate --omega 6.3 --periods 1000 --samples-per-period 100000 --csv /tmp/never-written-bounds.csv",
            &["`periods`", "periods * samples_per_period <= 20000000"],
        ),
        ("simulate --omega 6.3 --periods 2000000 --json", &["`periods`", "with --json"]),
    ];
    for (args, expect) in cases {
        let started = std::time::Instant::now();
        assert_rejected(
            &w(args),
            expect,
            &[std::path::Path::new("/tmp/never-written-bounds.csv")],
        );
        // Refused before any work (each of these ran for minutes or until killed before).
        assert!(
            started.elapsed().as_secs() < 20,
            "{args}: took {:?}",
            started.elapsed()
        );
    }
}

#[test]
fn initial_state_far_in_time_is_refused() {
    let dir = temp_dir("initial");
    let z = "[0,0,0,0,0,0,0,0,0,0]";
    for (name, time, key) in [
        (
            "p.json",
            "\"period\": 18446744073709551615",
            "`initial.period`",
        ),
        (
            "p2.json",
            "\"period\": 100000000000000000",
            "`initial.period`",
        ),
        ("t.json", "\"tau\": 1e300", "`initial.tau`"),
    ] {
        let f = write(&dir, name, &format!("{{{time}, \"x\": {z}, \"v\": {z}}}"));
        let mut a = w("simulate --omega 6.3 --periods 3 --initial");
        a.push(f);
        assert_rejected(&a, &[key], &[]);
    }
}

#[test]
fn scene_inputs_are_capped_and_a_bom_is_accepted() {
    let started = std::time::Instant::now();
    assert_rejected(
        &w("run /dev/zero"),
        &["/dev/zero", "larger than the limit of 1048576 bytes"],
        &[],
    );
    assert_rejected(
        &w("simulate --omega 6.3 --periods 3 --initial /dev/zero"),
        &["/dev/zero", "larger than the limit"],
        &[],
    );
    assert!(started.elapsed().as_secs() < 20);
    let dir = temp_dir("bom");
    let f = write(
        &dir,
        "bom.json",
        "\u{feff}{\"task\": {\"kind\": \"modes\"}}",
    );
    let (code, stdout, err) = out(&["run".into(), f]);
    assert_eq!(code, Some(0), "{err}");
    assert!(!stdout.is_empty());
}

#[test]
fn text_report_prints_huge_values_faithfully() {
    // The largest load accepted (`sdof.beta` up to 1e6 times its default; 1e306 is refused,
    // tests/cli/validation.rs).
    let (code, stdout, err) = out(&w(
        "simulate --model sdof --omega 2.8 --periods 3 --set sdof.beta=5.10997e7",
    ));
    assert_eq!(code, Some(0), "{err}");
    assert!(!stdout.contains("inf"), "{stdout}");
    let (_, json, _) = out(&w(
        "simulate --model sdof --omega 2.8 --periods 3 --set sdof.beta=5.10997e7 --json",
    ));
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let x = v["final"]["x"][0].as_f64().unwrap();
    let last = stdout.lines().last().unwrap();
    let printed: f64 = last
        .split('[')
        .nth(1)
        .unwrap()
        .trim_end_matches(']')
        .parse()
        .unwrap();
    // The text rounds to 6 decimals (`round6`); at this magnitude that cannot overflow, so the
    // text is the JSON's value rounded, never `inf`.
    assert!(x.abs() > 1e5, "{x}");
    assert_eq!(printed, (x * 1e6).round() / 1e6, "{last}");
}

#[test]
fn description_control_characters_are_escaped() {
    let dir = temp_dir("desc");
    let f = write(
        &dir,
        "d.json",
        r#"{"description": "\u001b[31mRED\u001b[0m\r\u0007", "task": {"kind": "modes"}}"#,
    );
    let o = run(&["run".to_string(), f]);
    assert_eq!(o.status.code(), Some(0));
    assert!(
        !o.stdout.iter().any(|&b| b == 0x1b || b == b'\r' || b == 7),
        "raw control bytes"
    );
    let first = String::from_utf8_lossy(&o.stdout)
        .lines()
        .next()
        .unwrap()
        .to_string();
    assert_eq!(first, r"# \u{1b}[31mRED\u{1b}[0m\r\u{7}");
}

#[test]
fn scene_paths_stay_next_to_the_scene_and_written_files_are_listed() {
    let dir = temp_dir("paths");
    std::fs::create_dir_all(dir.join("a")).unwrap();
    let up = write(
        &dir.join("a"),
        "up.json",
        r#"{"task": {"kind": "simulate", "omega": 6.3, "periods": 3, "csv": "../x.csv"}}"#,
    );
    assert_rejected(
        &["run".to_string(), up.clone()],
        &["`task.csv`", "--allow-outside-paths"],
        &[&dir.join("x.csv")],
    );
    let abs = write(
        &dir.join("a"),
        "abs.json",
        &format!(
            r#"{{"task": {{"kind": "simulate", "omega": 6.3, "periods": 3, "csv": "{}"}}}}"#,
            dir.join("abs.csv").display()
        ),
    );
    assert_rejected(
        &["run".to_string(), abs],
        &["`task.csv`", "absolute"],
        &[&dir.join("abs.csv")],
    );
    // With the flag it writes there, and says so.
    let (code, _, err) = out(&["run".into(), up, "--allow-outside-paths".into()]);
    assert_eq!(code, Some(0), "{err}");
    assert!(dir.join("x.csv").is_file());
    assert!(err.contains("wrote ") && err.contains("x.csv"), "{err}");
    // A relative path is resolved next to the scene, whatever the working directory.
    let here = write(
        &dir.join("a"),
        "here.json",
        r#"{"task": {"kind": "simulate", "omega": 6.3, "periods": 3, "csv": "h.csv"}}"#,
    );
    let o = cli::bin()
        .args(["run", &here])
        .current_dir("/")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert!(dir.join("a/h.csv").is_file());
    assert_eq!(
        String::from_utf8_lossy(&o.stderr),
        format!("wrote {}\n", dir.join("a/h.csv").display())
    );
}

#[test]
fn one_unwritable_output_leaves_no_other() {
    let dir = temp_dir("allornone");
    let j = dir.join("ok.json");
    let c = dir.join("ok.csv");
    let mut a = w("diagram --from 6.5 --to 6.51 --steps 2 --transient 5 --keep 3 --quiet --out");
    a.push(j.display().to_string());
    a.push("--csv".into());
    a.push(c.display().to_string());
    a.push("--svg".into());
    a.push("/proc/self/x.svg".into());
    assert_rejected(&a, &["/proc/self/x.svg"], &[&j, &c]);
    // An output that is a symbolic link is refused, not replaced.
    let victim = write(&dir, "victim.txt", "keep");
    let link = dir.join("link.csv");
    std::os::unix::fs::symlink(&victim, &link).unwrap();
    let mut a = w("simulate --omega 6.3 --periods 3 --csv");
    a.push(link.display().to_string());
    assert_rejected(&a, &["symbolic link"], &[]);
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
}

#[test]
fn omega_minus_inf_is_a_value_and_run_help_lists_the_kinds() {
    assert_rejected(
        &w("simulate --periods 3 --omega -inf"),
        &["`omega`", "-inf"],
        &[],
    );
    let (code, stdout, _) = out(&w("run --help"));
    assert_eq!(code, Some(0));
    assert!(stdout.contains("--allow-outside-paths"), "{stdout}");
    // The kinds the scene parser knows, from its own message for an unknown kind (so that a new
    // kind missing from the help fails here).
    let dir = temp_dir("kinds");
    let f = write(&dir, "k.json", r#"{"task": {"kind": "dance"}}"#);
    let (_, _, err) = out(&["run".into(), f]);
    let list = err
        .split("expected one of ")
        .nth(1)
        .expect("the kinds")
        .split(" at line")
        .next()
        .unwrap();
    let kinds: Vec<&str> = list.split(", ").map(|k| k.trim_matches('`')).collect();
    assert!(kinds.len() >= 14, "{kinds:?}");
    let listed = stdout
        .split("is one of:")
        .nth(1)
        .expect("the list in run --help");
    let listed = listed.split('.').next().unwrap().replace('\n', " ");
    let listed: Vec<&str> = listed.split(',').map(str::trim).collect();
    for kind in &kinds {
        assert!(listed.contains(kind), "run --help lacks {kind}: {stdout}");
    }
    let (_, help, _) = out(&w("simulate --help"));
    assert!(
        help.contains("[1e-4, 1e4]") && help.contains("T / 1e6"),
        "{help}"
    );
}

#[test]
fn calibrate_scenes_with_empty_lists_or_a_numeric_omega0_are_refused() {
    // Each ran "0 candidates" (or dropped the number) with exit 0.
    let dir = temp_dir("calibrate");
    for (i, (field, key)) in [
        (r#""contact_nodes": []"#, "`contact_nodes`"),
        (r#""positions_m": []"#, "`positions_m`"),
        (r#""omega0": []"#, "`omega0`"),
        (r#""omega0": [3.0]"#, "`omega0`"),
    ]
    .into_iter()
    .enumerate()
    {
        let f = write(
            &dir,
            &format!("c{i}.json"),
            &format!(r#"{{"task": {{"kind": "calibrate", {field}}}}}"#),
        );
        assert_rejected(
            &[
                "calibrate".to_string(),
                "--scene".into(),
                f.clone(),
                "--quiet".into(),
            ],
            &[key],
            &[],
        );
        assert_rejected(&["run".to_string(), f, "--quiet".into()], &[key], &[]);
    }
}

#[test]
fn merge_checks_every_point_against_its_sweep() {
    // A shard whose point `param` was edited by +0.5 was merged with exit 0.
    let dir = temp_dir("merge");
    let shard = |k: &str| {
        let f = dir.join(format!("s{k}.json"));
        let mut a =
            w("diagram --from 6.2 --to 6.6 --steps 5 --transient 50 --keep 20 --quiet --shard");
        a.push(format!("{k}/2"));
        a.push("--out".into());
        a.push(f.display().to_string());
        assert_eq!(run(&a).status.code(), Some(0));
        f
    };
    let (s1, s2) = (shard("1"), shard("2"));
    let m = dir.join("m.json");
    let ok = run(&[
        "merge".to_string(),
        s1.display().to_string(),
        s2.display().to_string(),
        "--out".into(),
        m.display().to_string(),
    ]);
    assert_eq!(ok.status.code(), Some(0));
    let mut d: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&s2).unwrap()).unwrap();
    let p = d["points"][0]["param"].as_f64().unwrap();
    d["points"][0]["param"] = serde_json::json!(p + 0.5);
    let e = dir.join("s2e.json");
    std::fs::write(&e, d.to_string()).unwrap();
    let m2 = dir.join("m2.json");
    assert_rejected(
        &[
            "merge".to_string(),
            s1.display().to_string(),
            e.display().to_string(),
            "--out".into(),
            m2.display().to_string(),
        ],
        &["s2e.json", "points on the sweep"],
        &[&m2],
    );
}

#[test]
fn set_accepts_every_number_rust_parses() {
    // `+1.2`, `.5`, `1.`, `01.5` were refused as "invalid value 1.2 ... allowed a finite number
    // > 0" and `beam.elements=04` as "invalid value 4 ... 1..=256": now they are those numbers,
    // the same run as the JSON spelling.
    for (spelled, json) in [("+1.2", "1.2"), (".5", "0.5"), ("1.", "1"), ("01.5", "1.5")] {
        let a = out(&w(&format!(
            "simulate --omega 6.3 --periods 3 --json --set contact.gap1={spelled}"
        )));
        let b = out(&w(&format!(
            "simulate --omega 6.3 --periods 3 --json --set contact.gap1={json}"
        )));
        assert_eq!(a.0, Some(0), "{spelled}: {}", a.2);
        assert_eq!(a.1, b.1, "{spelled}");
    }
    let a = out(&w("modes --json --set beam.elements=04"));
    let b = out(&w("modes --json --set beam.elements=4"));
    assert_eq!(a.0, Some(0), "{}", a.2);
    assert_eq!(a.1, b.1);
    assert_rejected(
        &w("modes --set beam.elements=4.5"),
        &["`beam.elements`", "4.5"],
        &[],
    );
}
