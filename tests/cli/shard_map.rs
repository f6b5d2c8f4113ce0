//! `map --shard K/N` and `run SCENE --shard K/N` + `merge`: the merged document is the unsharded
//! run's byte for byte whatever the order of the parts and the thread count; merges of parts of two
//! studies, with a part missing or repeated, exit 2 naming the problem; bounds on the grid are
//! refused with exit 2; the grazing curve drawn on the s.d.o.f. map separates the non-impacting
//! cells from the impacting ones (closed form, Appendix A).

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vibroimpact"))
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run and return (exit code, stdout, stderr).
fn run(args: &[&str]) -> (i32, String, String) {
    let o = bin().args(args).output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into(),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}

const MAP: &[&str] = &[
    "map",
    "--model",
    "sdof",
    "--param",
    "omega",
    "--from",
    "4.2",
    "--to",
    "4.8",
    "--steps",
    "5",
    "--param2",
    "sdof.beta",
    "--from2",
    "40",
    "--to2",
    "55",
    "--steps2",
    "5",
    "--transient",
    "300",
    "--iterates",
    "100",
    "--follow",
    "--quiet",
];

fn map_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v: Vec<&str> = MAP.to_vec();
    v.extend_from_slice(extra);
    v
}

fn s(p: &Path) -> String {
    p.to_str().unwrap().to_string()
}

#[test]
fn map_parts_merge_to_the_unsharded_document_byte_for_byte() {
    let d = dir("shard_map_identity");
    let whole = s(&d.join("whole.json"));
    let (rc, out, err) = run(&map_args(&["--threads", "2", "--out", &whole]));
    assert_eq!(rc, 0, "{err}");
    assert!(out.contains("25 cells"), "{out}");
    let mut parts = Vec::new();
    for k in 1..=3 {
        let p = s(&d.join(format!("part-{k}.json")));
        let shard = format!("{k}/3");
        let (rc, _, err) = run(&map_args(&[
            "--threads",
            "1",
            "--shard",
            &shard,
            "--out",
            &p,
        ]));
        assert_eq!(rc, 0, "{err}");
        parts.push(p);
    }
    let merged = s(&d.join("merged.json"));
    let (rc, out, err) = run(&["merge", &parts[2], &parts[0], &parts[1], "--out", &merged]);
    assert_eq!(rc, 0, "{err}");
    assert!(out.contains("merged 3 part(s): 25 cells"), "{out}");
    assert_eq!(
        std::fs::read(&merged).unwrap(),
        std::fs::read(&whole).unwrap(),
        "merged parts differ from the unsharded run"
    );

    // The refusals, each exit 2 with what is wrong.
    let (rc, _, err) = run(&[
        "merge",
        &parts[0],
        &parts[1],
        "--out",
        &s(&d.join("x.json")),
    ]);
    assert_eq!(rc, 2);
    assert!(err.contains("missing 3/3"), "{err}");
    let (rc, _, err) = run(&[
        "merge",
        &parts[0],
        &parts[1],
        &parts[2],
        &parts[0],
        "--out",
        &s(&d.join("x.json")),
    ]);
    assert_eq!(rc, 2);
    assert!(err.contains("part 1/3 only once"), "{err}");
    let foreign = s(&d.join("foreign-1.json"));
    let (rc, _, err) = run(&map_args(&[
        "--set",
        "sdof.zeta=0.01",
        "--shard",
        "1/3",
        "--out",
        &foreign,
    ]));
    assert_eq!(rc, 0, "{err}");
    let (rc, _, err) = run(&[
        "merge",
        &foreign,
        &parts[1],
        &parts[2],
        "--out",
        &s(&d.join("x.json")),
    ]);
    assert_eq!(rc, 2);
    assert!(err.contains("a part of the same study as"), "{err}");
    assert!(
        !d.join("x.json").exists(),
        "a refused merge wrote its output"
    );

    // A map part and a diagram shard do not merge.
    let diag = s(&d.join("diagram.json"));
    let (rc, _, err) = run(&[
        "diagram",
        "--model",
        "sdof",
        "--from",
        "4",
        "--to",
        "5",
        "--steps",
        "3",
        "--transient",
        "10",
        "--keep",
        "5",
        "--quiet",
        "--out",
        &diag,
    ]);
    assert_eq!(rc, 0, "{err}");
    let (rc, _, err) = run(&["merge", &parts[0], &diag, "--out", &s(&d.join("x.json"))]);
    assert_eq!(rc, 2);
    assert!(err.contains("same format"), "{err}");
}

fn scene(d: &Path, name: &str, task: &str) -> String {
    let p = d.join(name);
    std::fs::write(
        &p,
        format!(
            "{{\"description\": \"test\", \"model\": {{\"model\": \"sdof\"}}, \"task\": {task}}}"
        ),
    )
    .unwrap();
    s(&p)
}

/// `run SCENE --shard K/N --out FILE` for both tasks that shard, parts merged in reverse order.
#[test]
fn run_scene_shards_merge_to_the_unsharded_run() {
    let d = dir("shard_run_scene");
    let scenes = [
        scene(
            &d,
            "map.json",
            r#"{"kind": "map", "param": "omega", "from": 4.0, "to": 5.0, "steps": 4,
               "param2": "sdof.beta", "from2": 45, "to2": 55, "steps2": 4,
               "transient": 200, "iterates": 64, "follow": true}"#,
        ),
        scene(
            &d,
            "diagram.json",
            r#"{"kind": "diagram", "param": "omega", "from": 3.5, "to": 5.0, "steps": 12,
               "transient": 100, "keep": 20}"#,
        ),
    ];
    for sc in &scenes {
        let whole = s(&d.join("whole.json"));
        let (rc, _, err) = run(&["run", sc, "--quiet", "--out", &whole]);
        assert_eq!(rc, 0, "{sc}: {err}");
        let mut parts = Vec::new();
        for k in (1..=4).rev() {
            let p = s(&d.join(format!("p{k}.json")));
            let (rc, _, err) = run(&[
                "run",
                sc,
                "--quiet",
                "--shard",
                &format!("{k}/4"),
                "--out",
                &p,
            ]);
            assert_eq!(rc, 0, "{sc}: {err}");
            parts.push(p);
        }
        let merged = s(&d.join("merged.json"));
        let mut args = vec!["merge"];
        args.extend(parts.iter().map(|p| p.as_str()));
        args.extend(["--out", &merged]);
        let (rc, _, err) = run(&args);
        assert_eq!(rc, 0, "{sc}: {err}");
        assert_eq!(
            std::fs::read(&merged).unwrap(),
            std::fs::read(&whole).unwrap(),
            "{sc}: merged != unsharded"
        );
    }
    // A task that does not shard refuses --shard.
    let modes = scene(&d, "orbit.json", r#"{"kind": "modes"}"#);
    let (rc, _, err) = run(&["run", &modes, "--shard", "1/2"]);
    assert_eq!(rc, 2);
    assert!(err.contains("--shard"), "{err}");
}

#[test]
fn map_bounds_are_refused_with_the_field_and_range() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["--steps", "0"],
            "`steps`: allowed an integer in 1..=10000",
        ),
        (
            &["--steps", "1001", "--steps2", "1001"],
            "`steps * steps2`: allowed at most 1000000 cells",
        ),
        (
            &["--steps2", "10001"],
            "`steps2`: allowed an integer in 1..=10000",
        ),
        (&["--param2", "omega"], "`param2`"),
        (&["--shard", "5/4"], "`shard`"),
        (&["--iterates", "3"], "`iterates`"),
    ];
    for (over, want) in cases {
        // The later occurrence of a flag wins in clap only for repeated values: build fresh.
        let mut args = vec![
            "map",
            "--model",
            "sdof",
            "--from",
            "4",
            "--to",
            "5",
            "--param2",
            "sdof.beta",
            "--from2",
            "40",
            "--to2",
            "50",
            "--quiet",
        ];
        let has = |f: &str| over.contains(&f);
        if !has("--steps") {
            args.extend(["--steps", "2"]);
        }
        if !has("--steps2") {
            args.extend(["--steps2", "2"]);
        }
        let mut over = over.to_vec();
        if has("--param2") {
            // Replace the default --param2.
            let i = args.iter().position(|a| *a == "--param2").unwrap();
            args[i + 1] = over[1];
            over.clear();
        }
        args.extend(over);
        let (rc, _, err) = run(&args);
        assert_eq!(rc, 2, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
}

/// The grazing curve beta_g(omega) = sqrt((1 - omega^2)^2 + (2 zeta omega)^2) (unit gaps,
/// Appendix A's linear response touching the gap). A row in beta followed from 0.3 beta_g (from
/// rest the free transient at most doubles the amplitude: 0.6 < 1, no impact) up to 1.1 beta_g
/// in steps of 0.05 beta_g (a step starts a free transient of at most 0.05 gap on top of the
/// new response, so up to 0.9 beta_g the motion stays below 0.95 gap): the cells up to
/// 0.9 beta_g stay on the linear response (non-impacting), the cell at 1.1 beta_g, where the
/// linear response itself crosses the gap, impacts. (With steps of 0.2 beta_g the jump from
/// 0.7 to 0.9 beta_g impacts at omega 4 and settles on a period-1 impacting orbit: the two
/// attractors coexist below the grazing curve.)
#[test]
fn grazing_curve_separates_non_impacting_cells() {
    let d = dir("shard_map_grazing");
    for w in [4.0f64, 4.8] {
        let g = ((1.0 - w * w).powi(2) + (2.0 * 0.005 * w).powi(2)).sqrt();
        let (lo, hi) = (format!("{}", 0.3 * g), format!("{}", 1.1 * g));
        let ws = w.to_string();
        let csv = s(&d.join("g.csv"));
        let (rc, _, err) = run(&[
            "map",
            "--model",
            "sdof",
            "--param",
            "sdof.beta",
            "--from",
            &lo,
            "--to",
            &hi,
            "--steps",
            "17",
            "--param2",
            "omega",
            "--from2",
            &ws,
            "--to2",
            &ws,
            "--steps2",
            "1",
            "--transient",
            "500",
            "--follow",
            "--quiet",
            "--csv",
            &csv,
        ]);
        assert_eq!(rc, 0, "{err}");
        let text = std::fs::read_to_string(&csv).unwrap();
        let rows: Vec<Vec<&str>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').collect())
            .collect();
        for r in &rows[..13] {
            assert_eq!(
                r[5], "non_impacting",
                "omega {w}, beta {} <= 0.9 beta_g: {text}",
                r[3]
            );
        }
        assert_ne!(
            rows[16][5], "non_impacting",
            "omega {w}, 1.1 beta_g: {text}"
        );
        assert!(rows[16][10].parse::<f64>().unwrap() > 0.0, "{text}");
    }
}

/// `--measure work_rate`: the mean work-rates of a periodic cell. On the symmetric period-one
/// orbit of the s.d.o.f. at omega 4.8, beta 51.0997 (tests/figures/classify.rs: symmetric, mirror
/// defect < 1e-5) the mirror map exchanges the sites, so `<w>_1 = <w>_2` up to the orbit's
/// Newton tolerance (1e-9 relative on the state; 1e-6 relative allowed for the work). A chaotic
/// cell (beta 35, omega 4.0) has none.
#[test]
fn work_rate_of_the_symmetric_orbit_is_equal_at_both_sites() {
    let d = dir("shard_map_work");
    let csv = s(&d.join("w.csv"));
    let (rc, _, err) = run(&[
        "map",
        "--model",
        "sdof",
        "--param",
        "omega",
        "--from",
        "4.8",
        "--to",
        "4.8",
        "--steps",
        "1",
        "--param2",
        "sdof.beta",
        "--from2",
        "51.0997",
        "--to2",
        "51.0997",
        "--steps2",
        "1",
        "--transient",
        "10000",
        "--measure",
        "work_rate",
        "--quiet",
        "--csv",
        &csv,
        "--svg",
        &s(&d.join("w.svg")),
    ]);
    assert_eq!(rc, 0, "{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let r: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(r[5], "period-1", "{text}");
    let (w1, w2): (f64, f64) = (r[12].parse().unwrap(), r[13].parse().unwrap());
    assert!(w1 > 0.0 && w2 > 0.0, "{text}");
    assert!((w1 / w2 - 1.0).abs() < 1e-6, "w1 {w1} w2 {w2}");
    assert!(std::fs::read_to_string(d.join("w.svg"))
        .unwrap()
        .contains("work-rate"));
}
