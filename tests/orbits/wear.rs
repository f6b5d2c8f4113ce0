//! Work-rate (eqs. 8-9) and wear evolution (eq. 13).
//!
//! - Closed form: the undamped, unforced s.d.o.f. in contact is a harmonic oscillation about
//!   `x_eq = 1 - 1/w^2`; entering at `x = 1` with speed `v0` its amplitude is
//!   `A = sqrt(1/w^4 + v0^2/w^2)`, the maximum penetration `d = A - 1/w^2`, and the work of the
//!   contact phase `int d |v| dtau = d^2` (eq. 8). Tolerance 1e-12 relative: the turning point
//!   is found to round-off and the work is `d^2` there.
//! - Independent quadrature: composite Gauss-Legendre (8 points) of `d |v|` over the contact
//!   phase of a damped, forced beam, split at the dense-sampled turning points, converges to the
//!   exact value as the panels are refined (error < 1e-10 at the finest level).
//! - Mirror: a symmetric orbit has `<w>_1 = <w>_2` to round-off; an asymmetric orbit and its
//!   mirror image swap them.
//! - Wear path: RK4 in `x1`, step doubling changes the wear time by less than 1e-6 relative.

use vibroimpact::integrate::{exact::ExactIntegrator, Integrator, State, Step, Time};
use vibroimpact::model::{FaceId, FaceSet, ModelConfig, ModelKind};
use vibroimpact::orbit::{
    mirror_start, solve, switch_to_asymmetric, transient_guess, NewtonSettings,
};
use vibroimpact::poincare::{PoincareMap, SectionKind};
use vibroimpact::wear::{
    lifetime, orbit_work, piece_work, wear_evolution, work_until, ContactSeries, WearSettings,
};

#[test]
fn undamped_contact_phase_work_is_the_squared_penetration() {
    for (w2, v0) in [(132.7414, 8.0), (10.0, 1.0), (500.0, 30.0), (2.0, 0.3)] {
        let mut cfg = ModelConfig {
            model: ModelKind::Sdof,
            ..ModelConfig::default()
        };
        cfg.sdof.zeta = 0.0;
        cfg.sdof.beta = 0.0;
        cfg.sdof.w2 = w2;
        let sys = cfg.build().unwrap();
        // beta = 0: omega only sets the period (away from the free resonance at 1).
        let mut integ = ExactIntegrator::new(&sys, 0.7).unwrap();
        // Enter site 1 at x = 1 with speed v0, then run the contact phase to its end.
        let mut st = State::new(&sys, Time::ZERO, &[1.0], &[v0]);
        st.faces = FaceSet(1);
        // The contact phase is the first piece: from entry to the release event.
        let series = ContactSeries::of_piece(&mut integ, &st, 0).unwrap();
        let step = integ.step(&mut st, Time::period_start(1)).unwrap();
        assert!(
            matches!(step, Step::Contact(e) if e.paper_site() == 1),
            "{step:?}"
        );
        let len = st.time.tau(integ.period());
        let site1 = piece_work(&series, 1.0, len);
        // The same through work_until over that stretch.
        let mut st2 = State::new(&sys, Time::ZERO, &[1.0], &[v0]);
        st2.faces = FaceSet(1);
        let w = work_until(&mut integ, &mut st2, st.time).unwrap();
        assert_eq!(w.faces, [FaceId::PAPER_SITE1, FaceId::PAPER_SITE2]);
        let (w_site1, w_site2) = (w.work[0], w.work[1]);
        assert_eq!(w_site1, site1);
        let a = (1.0 / (w2 * w2) + v0 * v0 / w2).sqrt();
        let d = a - 1.0 / w2;
        let rel = (w_site1 - d * d).abs() / (d * d);
        println!(
            "w2 {w2:>8} v0 {v0:>5}: work {:.15e} closed form {:.15e} rel {rel:.1e}",
            w_site1,
            d * d
        );
        assert!(rel < 1e-12, "w2 {w2} v0 {v0}: {} vs {}", w_site1, d * d);
        assert_eq!(w_site2, 0.0);
    }
}

/// Gauss-Legendre 8-point nodes and weights on [-1, 1].
const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
];

#[test]
fn exact_work_matches_refined_quadrature_on_beam_contact_phases() {
    let sys = ModelConfig::default().build().unwrap();
    let mut integ = ExactIntegrator::new(&sys, 5.61).unwrap();
    let mut st = State::at_rest(&sys);
    vibroimpact::integrate::run_until(&mut integ, &mut st, Time::period_start(200), |_, _| {})
        .unwrap();
    let tp = integ.period();
    let mut checked = 0;
    while checked < 4 {
        let s0 = st.clone();
        let series = ContactSeries::of_piece(&mut integ, &s0, 0).unwrap();
        let step = integ.step(&mut st, Time::period_start(400)).unwrap();
        if s0.faces.is_free() {
            continue;
        }
        let len = s0.time.until(st.time, tp);
        let thr = if s0.faces == FaceSet(1) {
            sys.sites[0].pos.unwrap().gap
        } else {
            -sys.sites[0].neg.unwrap().gap
        };
        let exact = piece_work(&series, thr, len);
        // Turning points by dense sampling (independent of the safe-step root search).
        let n = 20_000;
        let mut cuts = vec![0.0];
        let mut prev = series.derivative(0.0, 1);
        for i in 1..n {
            let s = len * i as f64 / n as f64;
            let v = series.derivative(s, 1);
            if v.signum() != prev.signum() {
                let (mut a, mut b) = (len * (i - 1) as f64 / n as f64, s);
                for _ in 0..80 {
                    let m = 0.5 * (a + b);
                    if series.derivative(m, 1).signum() == prev.signum() {
                        a = m
                    } else {
                        b = m
                    }
                }
                cuts.push(0.5 * (a + b));
            }
            prev = v;
        }
        cuts.push(len);
        let integrand =
            |s: f64| (series.derivative(s, 0) - thr).abs() * series.derivative(s, 1).abs();
        let mut errs = Vec::new();
        for panels in [1usize, 2, 4, 8] {
            let mut q = 0.0;
            for w in cuts.windows(2) {
                let h = (w[1] - w[0]) / panels as f64;
                for p in 0..panels {
                    let (a, b) = (w[0] + p as f64 * h, w[0] + (p + 1) as f64 * h);
                    for (x, wt) in GL8 {
                        q += 0.5 * (b - a) * wt * integrand(0.5 * (a + b) + 0.5 * (b - a) * x);
                    }
                }
            }
            errs.push((q - exact).abs() / exact.abs().max(1e-300));
        }
        println!("{:?} phase of length {len:.4}, {} turning points: exact {exact:.12e}; GL8 rel. errors {:?}", s0.faces, cuts.len() - 2, errs.iter().map(|e| format!("{e:.1e}")).collect::<Vec<_>>());
        assert!(errs[3] < 1e-10, "{errs:?}");
        assert!(
            errs.windows(2).all(|e| e[1] <= e[0] * 1.01 || e[1] < 1e-13),
            "quadrature must converge: {errs:?}"
        );
        checked += 1;
        if let Step::Reached = step {
            break;
        }
    }
    assert_eq!(checked, 4);
}

#[test]
fn mirror_symmetry_of_the_work_rates() {
    // The uncalibrated model: it has the stable asymmetric orbit at 5.388 this test needs (the
    // calibrated default has none near 5.61, docs/reproduction.md).
    let sys = ModelConfig::uncalibrated().build().unwrap();
    // Symmetric orbit at 5.61.
    let mut map = PoincareMap::new(&sys, 5.61, SectionKind::Stroboscopic).unwrap();
    let g = transient_guess(&mut map, &State::at_rest(&sys), 2000).unwrap();
    let (o, _) = solve(&mut map, &g, 1, &NewtonSettings::default()).unwrap();
    assert!(o.symmetric);
    let (a, b) = orbit_work(&mut map, &o).unwrap().paper_rates();
    println!("symmetric orbit at 5.61: <w>_1 = {a:.15e}, <w>_2 = {b:.15e}");
    assert!((a - b).abs() < 1e-12 * a, "{a} vs {b}");
    // An asymmetric orbit (branch switching at 5.388) and its mirror.
    let mut map = PoincareMap::new(&sys, 5.388, SectionKind::Stroboscopic).unwrap();
    let mut m54 = PoincareMap::new(&sys, 5.4, SectionKind::Stroboscopic).unwrap();
    let g = transient_guess(&mut m54, &State::at_rest(&sys), 2000).unwrap();
    let g = State {
        time: Time::period_start(0),
        ..g
    };
    let (s, _) = solve(&mut map, &g, 1, &NewtonSettings::default()).unwrap();
    let asym = switch_to_asymmetric(
        &mut map,
        &s,
        &[1e-3, 1e-2, 3e-2, 0.1, 0.3],
        &NewtonSettings::default(),
    )
    .unwrap();
    let m = mirror_start(&mut map, &asym).unwrap();
    let (mir, _) = solve(&mut map, &m, 1, &NewtonSettings::default()).unwrap();
    let (a1, a2) = orbit_work(&mut map, &asym).unwrap().paper_rates();
    let (m1, m2) = orbit_work(&mut map, &mir).unwrap().paper_rates();
    println!("asymmetric orbit at 5.388: ({a1:.12e}, {a2:.12e}); mirror ({m1:.12e}, {m2:.12e})");
    assert!((a1 - m2).abs() < 1e-9 * a1 && (a2 - m1).abs() < 1e-9 * a2);
    assert!(
        (a1 - a2).abs() > 1e-4 * a1,
        "the asymmetric orbit has unequal work-rates"
    );
}

#[test]
fn wear_path_is_fourth_order_in_the_step() {
    let cfg = ModelConfig::default();
    let sys = cfg.build().unwrap();
    let mut map = PoincareMap::new(&sys, 5.61, SectionKind::Stroboscopic).unwrap();
    let g = transient_guess(&mut map, &State::at_rest(&sys), 2000).unwrap();
    let (o, _) = solve(&mut map, &g, 1, &NewtonSettings::default()).unwrap();
    let mut ts = Vec::new();
    for h in [0.1, 0.05, 0.025] {
        let s = WearSettings {
            omega: 5.61,
            control: FaceId::PAPER_SITE1,
            to: 1.5,
            h,
            k: 1,
            stop_unstable: true,
            coeff: Vec::new(),
            newton: NewtonSettings::default(),
        };
        let p = wear_evolution(&cfg, &o.start, &s).unwrap();
        assert!(p.stopped.is_none(), "{:?}", p.stopped);
        ts.push(lifetime(&p, 1.5).incremental.unwrap());
    }
    let (e1, e2) = ((ts[0] - ts[1]).abs(), (ts[1] - ts[2]).abs());
    println!(
        "T(1.5) for h = 0.1, 0.05, 0.025: {ts:?}; differences {e1:.2e}, {e2:.2e}, ratio {:.1}",
        e1 / e2
    );
    assert!(e2 < 1e-6 * ts[2]);
    assert!(
        e1 / e2 > 8.0,
        "fourth order (ratio 16 expected): {}",
        e1 / e2
    );
}
