//! Several supports on the command line (issue 14), through the binary: a multi-site `simulate`
//! equals `MultiExact` called from the library bit for bit; `contact.gap1=none` gives no event on
//! that face; a preloaded s.d.o.f. at its static equilibrium prints no switch; the tasks that do
//! not run several sites refuse with exit 2 naming the key; bad supports values exit 2 naming the
//! key, with no output file; the rows of docs/bad-input.md's "Supports keys" table hold.

use std::process::Command;
use vibroimpact::integrate::multi::{MultiExact, MultiState, MultiStep};
use vibroimpact::integrate::Time;
use vibroimpact::model::supports_config::SupportsConfig;
use vibroimpact::model::ModelConfig;
use vibroimpact::scene::supported::apply_sets_supported;

/// A fresh scratch directory under the system's temp dir (one per call).
fn tmpdir() -> std::path::PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "vibroimpact-cli-supports-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vibroimpact"))
}

fn run(args: &[&str], dir: &std::path::Path) -> (i32, String, String) {
    let o = bin().args(args).current_dir(dir).output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn sets(keys: &[&str]) -> Vec<String> {
    keys.iter()
        .flat_map(|k| ["--set".to_string(), k.to_string()])
        .collect()
}

const TWO_SPAN: [&str; 5] = [
    "beam.elements=8",
    "contact.node=4",
    "contacts.1.node=8",
    "contacts.1.gap_pos=-0.1",
    "contacts.1.gap_neg=none",
];

#[test]
fn multi_site_simulate_equals_the_library_integrator() {
    let dir = tmpdir();
    let mut args: Vec<String> = ["simulate", "--omega", "6.5", "--periods", "4", "--json"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    args.extend(sets(&TWO_SPAN));
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, out, err) = run(&a, &dir);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    // The library: the same keys, MultiExact from rest to period 4.
    let mut cfg = ModelConfig::default();
    let mut sc = SupportsConfig::default();
    apply_sets_supported(&mut cfg, &mut sc, &TWO_SPAN).unwrap();
    let sup = sc.build(&cfg).unwrap();
    let mut m = MultiExact::new(&sup, 6.5).unwrap();
    let mut st = MultiState::at_rest(&sup);
    let mut lib = Vec::new();
    while m.step(&mut st, Time::period_start(4)).unwrap() == MultiStep::Contact {
        lib.extend(m.events().iter().copied());
    }
    let ev = doc["events"].as_array().unwrap();
    assert!(lib.len() > 10, "{} switches", lib.len());
    assert_eq!(ev.len(), lib.len());
    for (j, l) in ev.iter().zip(&lib) {
        assert_eq!(j["tau"].as_f64().unwrap().to_bits(), l.tau.to_bits());
        assert_eq!(j["v"].as_f64().unwrap().to_bits(), l.v.to_bits());
        assert_eq!(j["site"].as_u64().unwrap() as usize, l.site);
        let side = if j["side"] == "pos" { '+' } else { '-' };
        assert_eq!(j["face"], format!("site {} {side}", l.site));
    }
    let x: Vec<f64> = doc["final"]["x"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let n = sup.ndof();
    for i in 0..n {
        assert_eq!(x[i].to_bits(), st.y[i].to_bits(), "final x[{i}]");
    }
    // Site 1 has no negative face: no event names it.
    assert!(ev.iter().all(|e| e["face"] != "site 1 -"));
    assert!(ev.iter().any(|e| e["face"] == "site 1 +"));
}

#[test]
fn no_stop_on_a_removed_face_and_newmark_runs() {
    let dir = tmpdir();
    for integ in ["exact", "newmark"] {
        let (code, out, err) = run(
            &[
                "simulate",
                "--omega",
                "6.505",
                "--periods",
                "20",
                "--json",
                "--integrator",
                integ,
                "--set",
                "contact.gap1=none",
            ],
            &dir,
        );
        assert_eq!(code, 0, "{err}");
        let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
        let ev = doc["events"].as_array().unwrap();
        assert!(ev.iter().all(|e| e["face"] != "site 0 +"), "{integ}");
        assert!(
            ev.iter().any(|e| e["face"] == "site 0 -"),
            "{integ}: the other face works"
        );
    }
}

#[test]
fn preloaded_sdof_at_its_static_equilibrium_prints_no_switch() {
    // Positive face preloaded by p = 0.2 (gap -0.2), stiffness ratio w^2 = 1.5 (k = 0.5),
    // unforced: equilibrium x* = -k p / (1 + k) inside the preload.
    let dir = tmpdir();
    let (k, p) = (0.5f64, 0.2f64);
    let xs = -k * p / (1.0 + k);
    std::fs::write(
        dir.join("rest.json"),
        format!("{{\"tau\": 0, \"x\": [{xs:e}], \"v\": [0]}}"),
    )
    .unwrap();
    let (code, out, err) = run(
        &[
            "simulate",
            "--model",
            "sdof",
            "--omega",
            "1",
            "--periods",
            "20",
            "--initial",
            "rest.json",
            "--set",
            "sdof.beta=0",
            "--set",
            "sdof.zeta=0",
            "--set",
            "contact.gap1=-0.2",
            "--set",
            "sdof.w2_1=1.5",
            "--set",
            "contact.gap2=none",
        ],
        &dir,
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("\n0 contact switches"), "{out}");
    let x: f64 = out
        .lines()
        .last()
        .unwrap()
        .split('[')
        .nth(1)
        .unwrap()
        .trim_end_matches(']')
        .parse()
        .unwrap();
    // The text prints 6 decimals (round6).
    assert!((x - xs).abs() < 1e-6, "{x} vs {xs}");
}

#[test]
fn other_tasks_refuse_a_multi_site_model_naming_the_key() {
    let dir = tmpdir();
    let s = sets(&["beam.elements=8", "contacts.1.node=8"]);
    let s: Vec<&str> = s.iter().map(String::as_str).collect();
    for task in [
        vec!["diagram", "--from", "6", "--to", "7", "--steps", "3"],
        vec!["lyapunov", "--omega", "6.515"],
    ] {
        let mut a = task.clone();
        a.extend(&s);
        let (code, out, err) = run(&a, &dir);
        assert_eq!(code, 2, "{task:?}: {err}");
        assert!(out.is_empty());
        assert!(err.contains("`contacts.1.node`"), "{task:?}: {err}");
        assert!(err.contains("simulate"), "{err}");
        assert!(err.contains(&format!("`{}`", task[0])), "{err}");
    }
    // contact.damping on the s.d.o.f. makes it multi-site too (the one-site s.d.o.f. ignores it).
    let (code, _, err) = run(
        &[
            "lyapunov",
            "--model",
            "sdof",
            "--omega",
            "4.4",
            "--set",
            "contact.damping=true",
        ],
        &dir,
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("`contact.damping`"), "{err}");
}

#[test]
fn bad_supports_values_exit_2_naming_the_key_and_write_nothing() {
    let dir = tmpdir();
    for (keys, named) in [
        (vec!["contacts.1.node=9"], "contacts.1.node"),
        (vec!["contacts.1.node=3"], "contacts.1.node"),
        (
            vec!["contact.gap1=none", "contact.gap2=none"],
            "contacts.0.gap_pos",
        ),
        (
            vec!["contacts.1.node=2", "contacts.1.gap_pos=nan"],
            "contacts.1.gap_pos",
        ),
        (vec!["contacts.3.node=2"], "contacts.3.node"),
        (vec!["contacts.1.height=2"], "contacts.1.height"),
        (vec!["contacts.1.stiffness=-1"], "contacts.1.stiffness"),
        (vec!["loads.0.amplitude=1"], "loads.0.amplitude"),
        (vec!["base.amplitude=inf"], "base.amplitude"),
        (vec!["model=sdof", "contacts.1.node=0"], "contacts.1.node"),
        (vec!["model=sdof", "sdof.w2_1=0.5"], "sdof.w2_1"),
    ] {
        let mut a = vec![
            "simulate",
            "--omega",
            "6.5",
            "--periods",
            "2",
            "--csv",
            "out.csv",
        ];
        let s = sets(&keys);
        a.extend(s.iter().map(String::as_str));
        let (code, out, err) = run(&a, &dir);
        assert_eq!(code, 2, "{keys:?}: {err}");
        assert!(out.is_empty());
        assert!(err.contains(&format!("`{named}`")), "{keys:?}: {err}");
        assert!(err.contains("allowed"), "{err}");
        assert!(!dir.join("out.csv").exists(), "{keys:?} wrote a file");
    }
}

/// The rows of docs/bad-input.md's "Supports keys (issue 14)" table: command, exit code and the
/// first stderr line as printed.
#[test]
fn the_documented_supports_rows_hold() {
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/bad-input.md")).unwrap();
    let sec = doc
        .split("## Supports keys (issue 14)")
        .nth(1)
        .expect("the section exists");
    let sec = sec.split("\n## ").next().unwrap();
    let dir = tmpdir();
    let mut n = 0;
    for row in sec.lines().filter(|l| l.starts_with("| `vibroimpact ")) {
        let cells: Vec<&str> = row.split(" | ").collect();
        let cmd = cells[0].trim_start_matches("| `").trim_end_matches('`');
        let code: i32 = cells[1].trim().parse().unwrap();
        let want = cells[2]
            .trim_end_matches(" |")
            .trim_start_matches("`` ")
            .trim_end_matches(" ``");
        let args = cmd.split_whitespace().skip(1).collect::<Vec<_>>();
        let (got, _, err) = run(&args, &dir);
        assert_eq!(got, code, "{cmd}: {err}");
        assert_eq!(err.lines().next().unwrap_or(""), want, "{cmd}");
        n += 1;
    }
    assert!(n >= 10, "{n} rows");
}

/// A scene's `model` object takes the supports keys (`contacts`, `loads`, a `"none"` shorthand
/// gap) and gives the run of the same `--set` keys, byte for byte.
#[test]
fn a_scene_with_supports_equals_the_set_keys() {
    let dir = tmpdir();
    std::fs::write(
        dir.join("sites.json"),
        r#"{"model": {"beam": {"elements": 8}, "contact": {"node": 4, "gap2": "none"},
            "contacts": [{}, {"node": 8, "gap_pos": -0.1, "gap_neg": null}],
            "loads": [{"node": 6, "amplitude": 1, "phase": 0.3}]},
            "task": {"kind": "simulate", "omega": 6.5, "periods": 3}}"#,
    )
    .unwrap();
    let (code, scene_out, err) = run(&["run", "sites.json", "--json"], &dir);
    assert_eq!(code, 0, "{err}");
    let mut a = vec!["simulate", "--omega", "6.5", "--periods", "3", "--json"];
    let s = sets(&[
        "beam.elements=8",
        "contact.node=4",
        "contact.gap2=none",
        "contacts.1.node=8",
        "contacts.1.gap_pos=-0.1",
        "contacts.1.gap_neg=none",
        "loads.1.node=6",
        "loads.1.amplitude=1",
        "loads.1.phase=0.3",
    ]);
    a.extend(s.iter().map(String::as_str));
    let (code, set_out, err) = run(&a, &dir);
    assert_eq!(code, 0, "{err}");
    assert_eq!(scene_out, set_out);
    assert!(scene_out.contains("site 1 +") && !scene_out.contains("site 0 -"));
    // A bad site in a scene: exit 2 naming the key.
    std::fs::write(
        dir.join("bad.json"),
        r#"{"model": {"contacts": [{}, {"node": 9}]}, "task": {"kind": "simulate", "omega": 6.5, "periods": 3}}"#,
    )
    .unwrap();
    let (code, _, err) = run(&["run", "bad.json"], &dir);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("`contacts.1.node`"), "{err}");
}

fn json_of(args: &[&str], dir: &std::path::Path) -> serde_json::Value {
    let (code, out, err) = run(args, dir);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap()
}

/// `orbit --face 0+` on the paper's model runs the multi-site solver and finds the one-site
/// orbit: impact velocity and largest multiplier equal to the one-site `orbit` (the N = 1 bit
/// identity of `MultiExact`, tests/supports_orbits.rs); `--face 0-` finds its mirror half (the
/// impact on the other face of the same symmetric orbit).
#[test]
fn orbit_on_a_face_equals_the_one_site_orbit() {
    let dir = tmpdir();
    let one = json_of(&["orbit", "--omega", "6.3", "--json"], &dir);
    let multi = json_of(&["orbit", "--omega", "6.3", "--face", "0+", "--json"], &dir);
    let v1 = one["section_velocities"][0].as_f64().unwrap();
    let faces = multi["faces"].as_array().unwrap();
    assert_eq!(faces[0]["face"], "site 0 +");
    assert_eq!(faces[0]["impacts"], 1);
    let vm = faces[0]["velocities"][0].as_f64().unwrap();
    assert_eq!(v1, vm, "one-site {v1} vs multi-site {vm}");
    let r1 = one["spectral_radius"].as_f64().unwrap();
    let rm = multi["spectral_radius"].as_f64().unwrap();
    assert!((r1 - rm).abs() <= 1e-12, "{r1} vs {rm}");
    assert_eq!(multi["symmetric"], true);
    let neg = json_of(&["orbit", "--omega", "6.3", "--face", "0-", "--json"], &dir);
    let vn = neg["faces"][1]["velocities"][0].as_f64().unwrap();
    assert!((vn + v1).abs() <= 1e-9 * v1.abs(), "{vn} vs -{v1}");
}

/// A multi-site orbit is a fixed point of the flow: the library's `MultiExact`, started at the
/// printed start state, returns to it after the printed number of forcing periods (to the
/// Newton tolerance, 1e-9 relative, times the map's amplification); the faces' impact counts
/// agree; a one-sided model has no mirror twin (`--mirror` exit 2) and no symmetry (`null`).
#[test]
fn multi_site_orbit_is_a_fixed_point_of_the_flow() {
    let dir = tmpdir();
    let keys = ["model=sdof", "contact.gap2=none"];
    // omega = 2: the orbit is the attractor (|mu| 0.98), so the transient from rest reaches it
    // whatever the round-off; at 3.0 it is a saddle found from a chaotic transient, which the
    // lanes of issue 13 (other last bits) left where Newton does not converge.
    let mut a = vec!["orbit", "--omega", "2.0", "--section", "time", "--json"];
    let s = sets(&keys);
    a.extend(s.iter().map(String::as_str));
    let doc = json_of(&a, &dir);
    assert!(doc["symmetric"].is_null());
    let mut cfg = ModelConfig::default();
    let mut sc = SupportsConfig::default();
    apply_sets_supported(&mut cfg, &mut sc, &keys).unwrap();
    let sup = sc.build(&cfg).unwrap();
    let x: Vec<f64> = doc["start"]["x"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let v: Vec<f64> = doc["start"]["v"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let n = doc["period"].as_u64().unwrap();
    let mut m = MultiExact::new(&sup, 2.0).unwrap();
    let mut st = MultiState::new(&sup, Time::period_start(0), &x, &v);
    let mut impacts = 0;
    while m.step(&mut st, Time::period_start(n)).unwrap() == MultiStep::Contact {
        impacts += m
            .events()
            .iter()
            .filter(|e| e.kind == vibroimpact::integrate::EventKind::Enter)
            .count();
    }
    let scale = x.iter().chain(&v).fold(1.0f64, |a, b| a.max(b.abs()));
    for i in 0..x.len() {
        assert!(
            (st.y[i] - x[i]).abs() <= 1e-8 * scale,
            "x[{i}] {} vs {}",
            st.y[i],
            x[i]
        );
        assert!((st.y[x.len() + i] - v[i]).abs() <= 1e-8 * scale, "v[{i}]");
    }
    assert_eq!(impacts as u64, doc["faces"][0]["impacts"].as_u64().unwrap());
    let mut a = vec!["orbit", "--omega", "2.0", "--mirror"];
    a.extend(s.iter().map(String::as_str));
    let (code, out, err) = run(&a, &dir);
    assert_eq!(code, 2, "{err}");
    assert!(
        out.is_empty() && err.contains("`mirror`") && err.contains("not mirror symmetric"),
        "{err}"
    );
}

/// Relative difference `|a - b| / max(|a|, |b|, 1e-300)`.
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// `wear` on the paper's model made multi-site by a key that keeps it equal
/// (`contacts.0.gap_pos=1`, the default gap) runs `wear::multi::gap_evolution` and gives the
/// one-site `wear` (eq. 13): the start work-rates, every step's gaps, work-rates and wear time,
/// and the lifetime to a target on the path, to round-off (1e-12 relative: the same orbit from
/// the N = 1 bit identity of `MultiExact`, tests/supports_orbits.rs, and the same RK4 in x1;
/// measured bit-identical).
#[test]
fn wear_on_an_equal_multi_site_model_equals_the_one_site_wear() {
    let dir = tmpdir();
    let base = [
        "wear",
        "--omega",
        "6.3",
        "--to-gap",
        "1.05",
        "--targets",
        "1.025",
        "--json",
    ];
    let one = json_of(&base, &dir);
    let mut a = base.to_vec();
    a.extend(["--set", "contacts.0.gap_pos=1"]);
    let multi = json_of(&a, &dir);
    assert_eq!(multi["control"], "site 0 +");
    let w0 = one["start_work_rates"].as_array().unwrap();
    let faces = multi["faces"].as_array().unwrap();
    assert_eq!(faces.len(), 2);
    for (w, face) in w0.iter().zip(faces) {
        assert!(rel(f(w), f(&face["work_rate"])) < 1e-12, "{w} vs {face}");
    }
    let (s1, sm) = (
        one["steps"].as_array().unwrap(),
        multi["steps"].as_array().unwrap(),
    );
    assert_eq!(s1.len(), 6);
    assert_eq!(s1.len(), sm.len());
    for (p, q) in s1.iter().zip(sm) {
        for (a, b) in [
            (&p["x1"], &q["gaps"][0][0]),
            (&p["x2"], &q["gaps"][0][1]),
            (&p["w1"], &q["rates"][0][0]),
            (&p["w2"], &q["rates"][0][1]),
            (&p["t"], &q["t"]),
            (&p["spectral_radius"], &q["spectral_radius"]),
        ] {
            assert!(
                rel(f(a), f(b)) < 1e-12 || (f(a) - f(b)).abs() < 1e-15,
                "{p} vs {q}"
            );
        }
    }
    let (l1, lm) = (&one["lifetimes"][0], &multi["lifetimes"][0]);
    assert!(
        rel(f(&l1["incremental"]), f(&lm["incremental"])) < 1e-12,
        "{l1} vs {lm}"
    );
    assert!(
        rel(f(&l1["linear"]), f(&lm["linear"])) < 1e-12,
        "{l1} vs {lm}"
    );
}

/// `continue` in omega on the same equal multi-site model follows the one-site branch: the
/// start point's multipliers to round-off (1e-12, the same orbit), every point the two
/// branches share (6.32, 6.4) has the same stability and largest |multiplier| to 1e-9 (the
/// orbit Newton's tolerance; the two engines predict differently, measured 2.1e-11 at 6.4),
/// and the work-rates there to 1e-9 relative. Continued on to 7, the natural-parameter branch
/// ends (the corrector fails) just past its last point below the grazing that the one-site
/// engine locates as an impact-count change at 6.50854: last point in (6.50, 6.50854].
#[test]
fn continue_on_an_equal_multi_site_model_follows_the_one_site_branch() {
    let dir = tmpdir();
    let base = [
        "continue",
        "--from",
        "6.3",
        "--to",
        "6.4",
        "--step",
        "0.02",
        "--work-rate",
        "--json",
        "--quiet",
    ];
    let one = json_of(&base, &dir);
    let mut a = base.to_vec();
    a.extend(["--set", "contacts.0.gap_pos=1"]);
    let multi = json_of(&a, &dir);
    assert_eq!(multi["section"], "impact:0+");
    assert_eq!(multi["located"], false);
    let (p1, pm) = (
        one["points"].as_array().unwrap(),
        multi["points"].as_array().unwrap(),
    );
    let sr = |p: &serde_json::Value| {
        p["multipliers"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| f(&m[0]).hypot(f(&m[1])))
            .fold(0.0, f64::max)
    };
    assert!(rel(sr(&p1[0]), f(&pm[0]["spectral_radius"])) < 1e-12);
    let mut shared = 0;
    for q in pm {
        assert!(q["stable"].as_bool().unwrap(), "{q}");
        assert_eq!(q["faces"][0]["impacts"], 1);
        let Some(i) = p1
            .iter()
            .position(|p| (f(&p["param"]) - f(&q["param"])).abs() < 1e-9)
        else {
            continue;
        };
        shared += 1;
        assert_eq!(p1[i]["stable"], q["stable"]);
        assert!((sr(&p1[i]) - f(&q["spectral_radius"])).abs() < 1e-9, "{q}");
        for j in 0..2 {
            let w = f(&one["work_rates"][i][j]);
            assert!(rel(w, f(&q["faces"][j]["work_rate"])) < 1e-9, "{w} vs {q}");
        }
    }
    assert_eq!(shared, 3, "6.3, 6.32, 6.4");
    let long = json_of(
        &[
            "continue",
            "--from",
            "6.3",
            "--to",
            "7.0",
            "--step",
            "0.02",
            "--json",
            "--set",
            "contacts.0.gap_pos=1",
        ],
        &dir,
    );
    let one_long = json_of(
        &[
            "continue", "--from", "6.3", "--to", "7.0", "--step", "0.02", "--json", "--quiet",
        ],
        &dir,
    );
    let graze = f(&one_long["bifurcations"][0]["param"]);
    assert_eq!(one_long["bifurcations"][0]["kind"], "impact_count_change");
    let last = f(&long["points"].as_array().unwrap().last().unwrap()["param"]);
    assert!(last > 6.50 && last <= graze, "{last} vs {graze}");
    assert!(long["stopped"]
        .as_str()
        .unwrap()
        .contains("corrector failed"));
}

/// A one-sided s.d.o.f. (`contact.gap2=none`, omega 2: a stable period-one orbit with one
/// impact, complex pair |mu| = 0.984415): `continue`'s first point is `orbit` at the same omega
/// and transient (the same start, transient and Newton: equal to round-off, 1e-12), and `wear`'s
/// start is `orbit --section time` there; the branch and the gap path run to their ends.
#[test]
fn one_sided_sdof_continue_and_wear_start_at_the_orbit() {
    let dir = tmpdir();
    let s = ["--model", "sdof", "--set", "contact.gap2=none"];
    let with = |a: &[&str]| -> serde_json::Value {
        let mut v = a.to_vec();
        v.extend(s);
        json_of(&v, &dir)
    };
    let o = with(&["orbit", "--omega", "2.0", "--transient", "300", "--json"]);
    let c = with(&[
        "continue",
        "--from",
        "2.0",
        "--to",
        "2.3",
        "--step",
        "0.05",
        "--transient",
        "300",
        "--work-rate",
        "--json",
    ]);
    let p = &c["points"][0];
    assert!(rel(f(&o["spectral_radius"]), f(&p["spectral_radius"])) < 1e-12);
    assert_eq!(o["faces"].as_array().unwrap().len(), 1);
    assert_eq!(p["faces"].as_array().unwrap().len(), 1);
    let (of, pf) = (&o["faces"][0], &p["faces"][0]);
    assert_eq!(of["impacts"], pf["impacts"]);
    assert!(rel(f(&of["velocities"][0]), f(&pf["velocities"][0])) < 1e-12);
    assert!(rel(f(&of["work_rate"]), f(&pf["work_rate"])) < 1e-12);
    let last = c["points"].as_array().unwrap().last().unwrap();
    assert!((f(&last["param"]) - 2.3).abs() < 1e-12, "{last}");
    assert!(c["stopped"].is_null());
    let ot = with(&[
        "orbit",
        "--omega",
        "2.0",
        "--section",
        "time",
        "--transient",
        "300",
        "--json",
    ]);
    let w = with(&[
        "wear",
        "--omega",
        "2.0",
        "--to-gap",
        "1.1",
        "--step",
        "0.02",
        "--transient",
        "300",
        "--json",
    ]);
    assert!(
        rel(
            f(&ot["faces"][0]["work_rate"]),
            f(&w["faces"][0]["work_rate"])
        ) < 1e-12
    );
    let steps = w["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 6);
    assert!((f(&steps[5]["gaps"][0][0]) - 1.1).abs() < 1e-12);
    assert!(steps[5]["gaps"][0][1].is_null());
}

/// The keys the multi-site `continue` / `wear` do not do are refused (exit 2, the key named,
/// nothing on stdout, no file written), never ignored.
#[test]
fn multi_site_continue_and_wear_refuse_what_they_do_not_do() {
    let dir = tmpdir();
    let s = ["--model", "sdof", "--set", "contact.gap2=none"];
    for (args, key) in [
        (
            vec!["continue", "--from", "2", "--to", "2.1", "--arclength"],
            "arclength",
        ),
        (
            vec!["continue", "--from", "2", "--to", "2.1", "--switch", "1"],
            "switch",
        ),
        (
            vec!["continue", "--from", "2", "--to", "2.1", "--asymmetric"],
            "asymmetric",
        ),
        (
            vec!["continue", "--from", "2", "--to", "2.1", "--svg", "b.svg"],
            "svg",
        ),
        (
            vec![
                "continue",
                "--param",
                "contacts.0.gap_neg",
                "--omega",
                "2",
                "--from",
                "1",
                "--to",
                "1.1",
            ],
            "param",
        ),
        (
            vec!["wear", "--omega", "2", "--to-gap", "1.1", "--asymmetric"],
            "asymmetric",
        ),
        (
            vec![
                "wear",
                "--omega",
                "2",
                "--to-gap",
                "1.1",
                "--orbits-at",
                "1.05",
            ],
            "orbits_at",
        ),
        (
            vec!["wear", "--omega", "2", "--to-gap", "1.1", "--svg", "w"],
            "svg",
        ),
        (
            vec!["wear", "--omega", "2", "--to-gap", "1.1", "--mirror"],
            "mirror",
        ),
        (vec!["wear", "--omega", "2", "--to-gap", "0.9"], "to_gap"),
    ] {
        let mut a = args.clone();
        a.extend(s);
        let (code, out, err) = run(&a, &dir);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(out.is_empty(), "{out}");
        assert!(err.contains(&format!("`{key}`")), "{args:?}: {err}");
    }
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}
