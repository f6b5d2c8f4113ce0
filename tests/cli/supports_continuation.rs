//! `continue` and `wear` on several supports, through the binary: on a multi-site model equal to
//! the paper's (`contacts.0.gap_pos=1`) they give the paper's branch and wear path byte for byte;
//! on a one-sided s.d.o.f. they start at the `orbit` there and run to their ends; what a
//! one-sided model cannot have is refused by name, and what the one engine does runs.

use super::supports::{f, json_of, run, tmpdir};

/// Relative difference `|a - b| / max(|a|, |b|, 1e-300)`.
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

/// `wear` on the paper's model with a key that keeps it equal (`contacts.0.gap_pos=1`, the
/// default gap, the same value as `contact.gap1`) is the paper's `wear` (eq. 13): the same model
/// (one engine), so the same document byte for byte; the start work-rates, every step's gaps,
/// work-rates and wear time, and the lifetime to a target on the path agree to round-off (the
/// checks of the former multi-site engine, 1e-12 relative). `--face 0+` (the default control
/// face named) gives it too.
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
    let (code, one_text, err) = run(&base, &dir);
    assert_eq!(code, 0, "{err}");
    let one: serde_json::Value = serde_json::from_str(&one_text).unwrap();
    let mut a = base.to_vec();
    a.extend(["--set", "contacts.0.gap_pos=1"]);
    let (code, multi_text, err) = run(&a, &dir);
    assert_eq!(code, 0, "{err}");
    assert_eq!(one_text, multi_text);
    let mut a = base.to_vec();
    a.extend(["--face", "0+"]);
    let (code, face_text, err) = run(&a, &dir);
    assert_eq!(code, 0, "{err}");
    assert_eq!(one_text, face_text);
    let multi: serde_json::Value = serde_json::from_str(&multi_text).unwrap();
    let w0 = one["start_work_rates"].as_array().unwrap();
    let wm = multi["start_work_rates"].as_array().unwrap();
    assert_eq!(w0.len(), 2);
    assert_eq!(w0.len(), wm.len());
    for (w, v) in w0.iter().zip(wm) {
        assert!(rel(f(w), f(v)) < 1e-12, "{w} vs {v}");
    }
    let (s1, sm) = (
        one["steps"].as_array().unwrap(),
        multi["steps"].as_array().unwrap(),
    );
    assert_eq!(s1.len(), 6);
    assert_eq!(s1.len(), sm.len());
    for (p, q) in s1.iter().zip(sm) {
        for key in ["x1", "x2", "w1", "w2", "t", "spectral_radius"] {
            let (a, b) = (&p[key], &q[key]);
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

/// `continue` in omega on the same equal model (`contacts.0.gap_pos=1`) is the paper's
/// continuation (one engine): the same document byte for byte, so the start point's
/// multipliers to round-off (1e-12), every point the two share (6.3, 6.32, 6.4) with the same
/// stability and largest |multiplier| (1e-9) and the work-rates (1e-9 relative), the checks of
/// the former multi-site engine. Continued on to 7, the branch is the paper's too: it locates
/// the grazing as an impact-count change at 6.50854 (where the former engine's branch ended
/// with its corrector failing) and ends just past it.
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
    let (code, one_text, err) = run(&base, &dir);
    assert_eq!(code, 0, "{err}");
    let mut a = base.to_vec();
    a.extend(["--set", "contacts.0.gap_pos=1"]);
    let (code, multi_text, err) = run(&a, &dir);
    assert_eq!(code, 0, "{err}");
    assert_eq!(one_text, multi_text);
    let one: serde_json::Value = serde_json::from_str(&one_text).unwrap();
    let multi: serde_json::Value = serde_json::from_str(&multi_text).unwrap();
    assert_eq!(multi["section"], "impact");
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
    assert!(rel(sr(&p1[0]), sr(&pm[0])) < 1e-12);
    let mut shared = 0;
    for (k, q) in pm.iter().enumerate() {
        assert!(q["stable"].as_bool().unwrap(), "{q}");
        assert_eq!(q["impacts"], 1);
        let Some(i) = p1
            .iter()
            .position(|p| (f(&p["param"]) - f(&q["param"])).abs() < 1e-9)
        else {
            continue;
        };
        shared += 1;
        assert_eq!(p1[i]["stable"], q["stable"]);
        assert!((sr(&p1[i]) - sr(q)).abs() < 1e-9, "{q}");
        for j in 0..2 {
            let w = f(&one["work_rates"][i][j]);
            assert!(rel(w, f(&multi["work_rates"][k][j])) < 1e-9, "{w} vs {q}");
        }
    }
    assert!(shared >= 3, "6.3, 6.32, 6.4: {shared}");
    let (code, long_text, err) = run(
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
    assert_eq!(code, 0, "{err}");
    let (code, one_long_text, err) = run(
        &[
            "continue", "--from", "6.3", "--to", "7.0", "--step", "0.02", "--json", "--quiet",
        ],
        &dir,
    );
    assert_eq!(code, 0, "{err}");
    assert_eq!(long_text, one_long_text);
    let long: serde_json::Value = serde_json::from_str(&long_text).unwrap();
    let graze = f(&long["bifurcations"][0]["param"]);
    assert_eq!(long["bifurcations"][0]["kind"], "impact_count_change");
    assert!((graze - 6.50854).abs() < 1e-5, "{graze}");
    let last = f(&long["points"].as_array().unwrap().last().unwrap()["param"]);
    assert!(last > graze && last < 6.52, "{last} vs {graze}");
    assert!(!long["stopped"].is_null());
}

/// A one-sided s.d.o.f. (`contact.gap2=none`, omega 2: a stable period-one orbit with one
/// impact, complex pair |mu| = 0.984415): `continue`'s first point is `orbit` at the same omega
/// and transient (the same start, transient and Newton: equal to round-off, 1e-12), and `wear`'s
/// start is `orbit --section time` there; the branch and the gap path run to their ends, the
/// path listing the one face there is.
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
    // A branch point has the paper's fields (multipliers, the section's impacts and
    // velocities; the work-rates per face in `work_rates`).
    let p = &c["points"][0];
    let sr = p["multipliers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| f(&m[0]).hypot(f(&m[1])))
        .fold(0.0, f64::max);
    assert!(rel(f(&o["spectral_radius"]), sr) < 1e-12);
    assert_eq!(o["faces"].as_array().unwrap().len(), 1);
    assert_eq!(c["work_rates"][0].as_array().unwrap().len(), 1);
    let of = &o["faces"][0];
    assert_eq!(of["face"], "site 0 +");
    assert_eq!(of["impacts"], p["impacts"]);
    assert!(rel(f(&of["velocities"][0]), f(&p["section_velocities"][0])) < 1e-12);
    assert!(rel(f(&of["work_rate"]), f(&c["work_rates"][0][0])) < 1e-12);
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
    // The faces of the model: site 0's positive face only (its negative face removed), so
    // each step lists one gap.
    assert_eq!(w["control"], "site 0 +");
    assert_eq!(w["faces"].as_array().unwrap().len(), 1);
    assert_eq!(w["faces"][0]["face"], "site 0 +");
    let steps = w["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 6);
    assert_eq!(steps[5]["gaps"].as_array().unwrap().len(), 1);
    assert!((f(&steps[5]["gaps"][0]) - 1.1).abs() < 1e-12);
}

/// What a one-sided model cannot have is refused (exit 2, the key named, nothing on stdout, no
/// file written), never ignored: a mirror twin (`asymmetric`, `mirror`) and a target gap below
/// the control face's. What the former multi-site engine refused and the one engine does
/// (pseudo-arclength, branch switching, figures, a site key as the parameter, phase orbits
/// along the wear path) runs and gives what was asked.
#[test]
fn multi_site_continue_and_wear_refuse_what_they_do_not_do() {
    let dir = tmpdir();
    let s = ["--model", "sdof", "--set", "contact.gap2=none"];
    for (args, key) in [
        (
            vec!["continue", "--from", "2", "--to", "2.1", "--asymmetric"],
            "asymmetric",
        ),
        (
            vec!["wear", "--omega", "2", "--to-gap", "1.1", "--asymmetric"],
            "asymmetric",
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
    let done = |args: &[&str]| -> serde_json::Value {
        let mut a = args.to_vec();
        a.extend(s);
        a.extend(["--json", "--quiet"]);
        json_of(&a, &dir)
    };
    let last_param =
        |d: &serde_json::Value| f(&d["points"].as_array().unwrap().last().unwrap()["param"]);
    let c = done(&["continue", "--from", "2", "--to", "2.1", "--arclength"]);
    assert!((last_param(&c) - 2.1).abs() < 1e-9, "{}", c["stopped"]);
    let c = done(&["continue", "--from", "2", "--to", "2.1", "--switch", "1"]);
    assert!(!c["tree"]["branches"].as_array().unwrap().is_empty());
    let c = done(&["continue", "--from", "2", "--to", "2.1", "--svg", "b.svg"]);
    assert!(c["stopped"].is_null());
    assert!(dir.join("b.svg").exists());
    let c = done(&[
        "continue",
        "--param",
        "contacts.0.gap_pos",
        "--omega",
        "2",
        "--from",
        "1",
        "--to",
        "1.1",
    ]);
    assert_eq!(c["param_name"], "contacts.0.gap_pos");
    assert!((last_param(&c) - 1.1).abs() < 1e-9, "{}", c["stopped"]);
    let w = done(&[
        "wear",
        "--omega",
        "2",
        "--to-gap",
        "1.1",
        "--orbits-at",
        "1.05",
    ]);
    let orbits = w["phase_orbits"].as_array().unwrap();
    assert_eq!(orbits.len(), 1);
    assert!((f(&orbits[0]["x1"]) - 1.05).abs() < 1e-12);
    assert!(!orbits[0]["points"].as_array().unwrap().is_empty());
    done(&["wear", "--omega", "2", "--to-gap", "1.1", "--svg", "w"]);
    for fig in ["w-ratio.svg", "w-work.svg", "w-gaps.svg"] {
        assert!(dir.join(fig).exists(), "{fig}");
    }
}
