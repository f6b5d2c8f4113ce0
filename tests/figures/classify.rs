//! The attractor classification and the two-parameter grid (src/classify), on the
//! s.d.o.f. oscillator at the paper's zeta = 0.005, w^2 = 132.7414 (beta 51.0997 unless said).
//!
//! Oracles: the closed-form linear response (non-impacting cells); the Floquet multipliers of
//! the same orbit solved independently on the other section (Sigma instead of Sigma_t); the
//! mirror symmetry x -> -x, tau -> tau + T/2 integrated directly; the symmetry breaking between
//! omega 4.65 and 4.60 where the continuation test (tests/golden/sdof_orbits.rs) locates it at
//! 4.6215; and for the grid, the unsharded single-thread run as the reference of every sharded,
//! multi-thread and merged run.

use vibroimpact::classify::*;
use vibroimpact::integrate::{exact::ExactIntegrator, run_until, State, Time};
use vibroimpact::model::{ModelConfig, ModelKind};
use vibroimpact::orbit::{mirror_state, solve, NewtonSettings};
use vibroimpact::poincare::{PoincareMap, SectionKind};

fn sdof(beta: f64) -> ModelConfig {
    let mut c = ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    };
    c.sdof.beta = beta;
    c
}

/// Settings with a long transient: from rest the s.d.o.f. at omega 4.8 wanders chaotically for
/// thousands of periods before it settles (tests/golden/sdof_orbits.rs); 10000 periods settle it.
fn long() -> ClassifySettings {
    ClassifySettings {
        transient: 10_000,
        ..ClassifySettings::default()
    }
}

/// Spectral radius of the period-one orbit through `st` solved on the impact section Sigma:
/// the same orbit's nontrivial Floquet multipliers, from an independent Jacobian (projection
/// onto Sigma instead of the stroboscopic state-transition matrix).
fn rho_on_impact_section(cfg: &ModelConfig, omega: f64, st: &State) -> (f64, bool) {
    let sys = cfg.build().unwrap();
    let mut m = PoincareMap::new(&sys, omega, SectionKind::Impact).unwrap();
    let (o, _) = solve(&mut m, st, 1, &NewtonSettings::default()).unwrap();
    (o.spectral_radius(), o.symmetric)
}

/// |mirror(P^{1/2} y) - y|: integrate the stroboscopic point half a period and mirror it.
fn mirror_defect(cfg: &ModelConfig, omega: f64, st: &State) -> f64 {
    let sys = cfg.build().unwrap();
    let mut integ = ExactIntegrator::new(&sys, omega).unwrap();
    let tp = std::f64::consts::TAU / omega;
    let mut s = st.clone();
    s.time = Time::period_start(0);
    let half = Time::period_start(0).add(0.5 * tp, tp);
    run_until(&mut integ, &mut s, half, |_, _| {}).unwrap();
    let m = mirror_state(&sys, &s, tp).expect("the s.d.o.f. is mirror symmetric");
    (&m.y - &st.y).amax()
}

#[test]
fn period_one_symmetric_at_4_8() {
    let cfg = sdof(51.0997);
    let sys = cfg.build().unwrap();
    let (r, st) = classify_cell(&sys, 4.8, None, &long());
    let st = st.unwrap();
    let Attractor::Periodic {
        k,
        rho,
        symmetric,
        distance,
    } = r.attractor
    else {
        panic!("{r:?}")
    };
    assert_eq!(k, 1);
    assert!(symmetric);
    assert!(distance <= 1e-6);
    assert_eq!(r.impacts_per_period, 1.0);
    let (rho_sigma, sym_sigma) = rho_on_impact_section(&cfg, 4.8, &st);
    println!("4.8: rho {rho:.9} on Sigma_t, {rho_sigma:.9} on Sigma");
    // Newton converges both to 1e-9 relative, the multipliers to about its square root
    // relative to their conditioning; 1e-6 leaves a margin of ~100 over the 1e-8 seen.
    assert!((rho - rho_sigma).abs() < 1e-6, "{rho} vs {rho_sigma}");
    assert!(sym_sigma);
    // Symmetric: half a period later the state is the mirror image (to the 1e-6 tolerance of
    // the classification: the point is within it of the orbit).
    assert!(mirror_defect(&cfg, 4.8, &st) < 1e-5);
}

#[test]
fn asymmetric_foci_at_4_4_followed_from_4_8() {
    // A row in omega from 4.8 down to 4.4 (step 0.05), each cell from the previous one.
    let cfg = sdof(51.0997);
    let study = Study {
        p1: Axis {
            name: "omega".into(),
            from: 4.8,
            to: 4.4,
            steps: 9,
        },
        p2: Axis {
            name: "sdof.beta".into(),
            from: 51.0997,
            to: 51.0997,
            steps: 1,
        },
        omega: None,
        follow: true,
        settings: long(),
        model: cfg.clone(),
    };
    let doc = run_grid(&study, Part::WHOLE, ShardBy::Rows, None, &cell_sdof, &|| {}).unwrap();
    let mut sym = Vec::new();
    for c in &doc.cells {
        println!("{:.3}: {:?}", c.p1, c.result.attractor);
        match &c.result.attractor {
            Attractor::Periodic {
                k: 1, symmetric, ..
            } => sym.push(*symmetric),
            a => panic!("omega {}: {a:?}", c.p1),
        }
    }
    // The symmetric orbit loses stability at omega = 4.6215 (tests/golden/sdof_orbits.rs, by
    // continuation and bisection): symmetric down to 4.65, asymmetric from 4.60 on.
    assert_eq!(
        sym,
        [true, true, true, true, false, false, false, false, false]
    );

    // The mirror pair of foci at 4.4: the mirror image of the focus reached is classified as a
    // distinct stable period-one orbit with the same multipliers.
    let sys = cfg.build().unwrap();
    let s = ClassifySettings::default();
    // The focus reached by following the row above cell by cell (the row's own steps: a jump
    // from 4.6 straight to 4.4 may fall into a long chaotic transient instead).
    let mut st = None;
    let mut a = None;
    for i in 0..9 {
        let w = 4.8 + (4.4 - 4.8) * f64::from(i) / 8.0;
        let (r, next) = classify_cell(&sys, w, st, &long());
        st = next;
        a = Some(r);
    }
    let (a, fa) = (a.unwrap(), st.unwrap());
    let tp = std::f64::consts::TAU / 4.4;
    let mut mir = mirror_state(&sys, &fa, tp).expect("the s.d.o.f. is mirror symmetric");
    let mut integ = ExactIntegrator::new(&sys, 4.4).unwrap();
    let next = Time::period_start(mir.time.period + 1);
    run_until(&mut integ, &mut mir, next, |_, _| {}).unwrap();
    let (b, fb) = classify_cell(&sys, 4.4, Some(mir), &s);
    let fb = fb.unwrap();
    let (
        Attractor::Periodic {
            rho: ra,
            symmetric: false,
            ..
        },
        Attractor::Periodic {
            rho: rb,
            symmetric: false,
            ..
        },
    ) = (&a.attractor, &b.attractor)
    else {
        panic!("{a:?} / {b:?}")
    };
    println!(
        "4.4 foci: rho {ra:.9} / {rb:.9}, |x_a - x_b| = {}",
        (&fa.y - &fb.y).amax()
    );
    assert!((ra - rb).abs() < 1e-6);
    assert!((&fa.y - &fb.y).amax() > 0.1, "the two foci are distinct");
    // A focus: complex multipliers of modulus near 1 (slow convergence); the multiplier on
    // Sigma agrees (independent Jacobian).
    let (rs, _) = rho_on_impact_section(&cfg, 4.4, &fa);
    assert!((ra - rs).abs() < 1e-6, "{ra} vs {rs}");
}

fn cell_sdof(w: f64, b: f64) -> Result<(ModelConfig, f64), vibroimpact::model::ModelError> {
    if b.is_nan() || b <= 0.0 {
        return Err(vibroimpact::model::ModelError::InvalidParameter(
            vibroimpact::model::InvalidValue::new("sdof.beta", b, "> 0"),
        ));
    }
    Ok((sdof(b), w))
}

#[test]
fn non_impacting_at_small_beta_is_the_linear_response() {
    // x'' + 2 zeta x' + x = beta cos(omega tau): x = A cos(omega tau - phi),
    // A = beta / sqrt((1 - omega^2)^2 + (2 zeta omega)^2), tan phi = 2 zeta omega / (1 - omega^2).
    let (zeta, omega): (f64, f64) = (0.005, 4.8);
    let amp =
        |beta: f64| beta / ((1.0 - omega * omega).powi(2) + (2.0 * zeta * omega).powi(2)).sqrt();
    let beta = 5.0;
    assert!(amp(beta) < 1.0);
    let sys = sdof(beta).build().unwrap();
    let (r, st) = classify_cell(&sys, omega, None, &ClassifySettings::default());
    assert_eq!(r.attractor, Attractor::NonImpacting, "{r:?}");
    assert_eq!(r.impacts_per_period, 0.0);
    let st = st.unwrap();
    let phi = (2.0 * zeta * omega).atan2(1.0 - omega * omega);
    let (x, v) = (amp(beta) * phi.cos(), amp(beta) * omega * phi.sin());
    // The transient decays like exp(-zeta tau): after 1200 periods, exp(-0.005 * 1571) ~ 4e-4
    // of the start; allow 1e-3 of the amplitude.
    println!("strobe point ({}, {}) vs ({x}, {v})", st.y[0], st.y[1]);
    assert!(
        (st.y[0] - x).abs() < 1e-3 * amp(beta),
        "x {} vs {x}",
        st.y[0]
    );
    assert!(
        (st.y[1] - v).abs() < 1e-3 * amp(beta) * omega,
        "v {} vs {v}",
        st.y[1]
    );
    // Above grazing (A > 1) the same omega impacts.
    let beta = 30.0;
    assert!(amp(beta) > 1.0);
    let (r, _) = classify_cell(
        &sdof(beta).build().unwrap(),
        omega,
        None,
        &ClassifySettings::default(),
    );
    assert_ne!(r.attractor, Attractor::NonImpacting, "{r:?}");
    assert!(r.impacts_per_period > 0.0);
}

#[test]
fn chaotic_cell_has_a_clearly_positive_exponent() {
    // beta 60, omega 3.6: chaotic from rest after 2e4, 5e4 and 1e5 periods (`vibroimpact
    // lyapunov --model sdof --set sdof.beta=60 --omega 3.6 --transient N`: 0.957, 0.966, 0.957),
    // and so with the switch search before the four-lane `exp`/`sincos` of `integrate::lanes`
    // too, whose last bits differ: an attractor, not a long chaotic transient. (beta 35,
    // omega 4.0, chosen first, was one: it ends on a period-one orbit after ~2e4 periods once
    // round-off changes.)
    let sys = sdof(60.0).build().unwrap();
    let s = ClassifySettings {
        transient: 20_000,
        ..ClassifySettings::default()
    };
    let (r, st) = classify_cell(&sys, 3.6, None, &s);
    let Attractor::Chaotic { lyapunov, sigma } = r.attractor else {
        panic!("{r:?}")
    };
    println!("beta 60, omega 3.6: lambda {lyapunov:.4} +- {sigma:.4} per period");
    assert!(lyapunov - 2.0 * sigma > 0.1);
    // A run 10 times longer from the returned state keeps the exponent positive and within
    // 25 % (finite-time exponents of a chaotic attractor scatter by O(1/sqrt(n))).
    let mut map = PoincareMap::new(&sys, 3.6, SectionKind::Stroboscopic).unwrap();
    let e = vibroimpact::poincare::largest_lyapunov(&mut map, &st.unwrap(), 0, 4000).unwrap();
    println!(
        "4000 iterates: {:.4} (first half {:.4})",
        e.exponent, e.first_half
    );
    assert!(e.exponent > 0.1);
    assert!((e.exponent - lyapunov).abs() < 0.25 * lyapunov);
}

/// A small study over (omega, beta) around the paper's region.
fn small_study(follow: bool) -> Study {
    Study {
        p1: Axis {
            name: "omega".into(),
            from: 4.0,
            to: 5.0,
            steps: 6,
        },
        p2: Axis {
            name: "sdof.beta".into(),
            from: 40.0,
            to: 55.0,
            steps: 4,
        },
        omega: None,
        follow,
        settings: ClassifySettings {
            transient: 500,
            iterates: 100,
            lyapunov_iterates: 100,
            extend: 2,
            ..ClassifySettings::default()
        },
        model: sdof(51.0997),
    }
}

fn text(d: &MapDoc) -> String {
    serde_json::to_string(d).unwrap()
}

fn parts(study: &Study, n: usize, by: ShardBy, threads: usize) -> Vec<(String, MapDoc)> {
    (1..=n)
        .map(|k| {
            let d = run_grid(study, Part { k, n }, by, Some(threads), &cell_sdof, &|| {}).unwrap();
            // Through JSON text, as the shard files are.
            let back: MapDoc = serde_json::from_str(&text(&d)).unwrap();
            (format!("shard-{k}.json"), back)
        })
        .collect()
}

#[test]
fn shards_merge_to_the_unsharded_run_byte_for_byte() {
    for follow in [false, true] {
        let study = small_study(follow);
        let whole = run_grid(
            &study,
            Part::WHOLE,
            ShardBy::Rows,
            Some(1),
            &cell_sdof,
            &|| {},
        )
        .unwrap();
        let reference = text(&whole);
        assert_eq!(whole.cells.len(), 24);
        let labels: Vec<String> = whole
            .cells
            .iter()
            .map(|c| c.result.attractor.label())
            .collect();
        println!("follow {follow}: {labels:?}");
        // Thread count does not matter.
        let two = run_grid(
            &study,
            Part::WHOLE,
            ShardBy::Rows,
            Some(2),
            &cell_sdof,
            &|| {},
        )
        .unwrap();
        assert_eq!(text(&two), reference);
        let mut cuts = vec![(3, ShardBy::Rows), (4, ShardBy::Rows)];
        if !follow {
            cuts.push((5, ShardBy::Cells));
        }
        for (n, by) in cuts {
            let mut p = parts(&study, n, by, 2);
            p.reverse(); // any order
            let merged = merge(&p).unwrap();
            assert_eq!(
                text(&merged),
                reference,
                "follow {follow}, {n} parts by {by:?}"
            );
        }
    }
}

#[test]
fn merge_refuses_missing_repeated_and_foreign_parts() {
    let study = small_study(false);
    let p = parts(&study, 3, ShardBy::Rows, 2);
    // Missing.
    let e = merge(&p[..2]).unwrap_err();
    assert!(e.to_string().contains("missing 3/3"), "{e}");
    // Repeated.
    let rep = vec![p[0].clone(), p[1].clone(), p[2].clone(), p[1].clone()];
    let e = merge(&rep).unwrap_err();
    assert!(e.to_string().contains("part 2/3 only once"), "{e}");
    // Another study (another beta in the base model): refused by its hash.
    let mut other = study.clone();
    other.model.sdof.zeta = 0.006;
    let q = parts(&other, 3, ShardBy::Rows, 2);
    let e = merge(&[p[0].clone(), q[1].clone(), p[2].clone()]).unwrap_err();
    assert!(e.to_string().contains("same study"), "{e}");
    // A document edited after writing (the hash no longer matches its study).
    let mut forged = p[1].clone();
    forged.1.study.settings.tol = 1e-3;
    let e = merge(&[p[0].clone(), forged, p[2].clone()]).unwrap_err();
    assert!(e.to_string().contains("matches its study"), "{e}");
    // A part with a cell removed.
    let mut short = p[2].clone();
    short.1.cells.pop();
    let e = merge(&[p[0].clone(), p[1].clone(), short]).unwrap_err();
    assert!(e.to_string().contains("cells of part 3/3"), "{e}");
    // Every refusal is a Merge error (the CLI maps it to exit 2).
    assert!(matches!(
        merge(&p[..1]).unwrap_err(),
        GridError::Merge { .. }
    ));
}

#[test]
fn bad_settings_and_parts_name_the_field() {
    let mut study = small_study(true);
    let e = run_grid(
        &study,
        Part { k: 1, n: 2 },
        ShardBy::Cells,
        None,
        &cell_sdof,
        &|| {},
    )
    .unwrap_err();
    assert!(e.to_string().contains("`by`"), "{e}");
    study.settings.iterates = 3;
    let e = run_grid(&study, Part::WHOLE, ShardBy::Rows, None, &cell_sdof, &|| {}).unwrap_err();
    assert!(e.to_string().contains("`iterates`"), "{e}");
    assert!(parse_part("0/3")
        .unwrap_err()
        .to_string()
        .contains("`shard`"));
    assert!(parse_part("4/3").is_err());
    assert_eq!(parse_part("2/3").unwrap(), Part { k: 2, n: 3 });
    // A cell whose model cannot be made is a failed cell, not an error of the grid.
    let mut s = small_study(false);
    s.p2.from = -1.0;
    s.p2.to = -1.0;
    s.p2.steps = 1;
    let d = run_grid(&s, Part::WHOLE, ShardBy::Rows, None, &cell_sdof, &|| {}).unwrap();
    // The failure keeps its class: the model's value is bad input.
    assert!(d.cells.iter().all(|c| matches!(&c.result.attractor, Attractor::Failed { failure }
        if failure.kind == vibroimpact::ErrorKind::BadInput && failure.message.contains("sdof.beta"))));
}
