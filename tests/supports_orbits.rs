//! Poincaré maps and periodic orbits of a rod on several supports (`poincare::multi`,
//! `orbit::multi`, issue 14).
//!
//! - `one_site_orbit_equals_the_one_site_solver`: the default beam as one site
//!   (`Supported::from_system`) at omega 6.505: the period-one orbit (met from the branch that
//!   starts at 6.0, where a transient from rest reaches it, by natural steps of 0.05 of the
//!   one-site solver, as `tests/beam_golden.rs` meets it by continuation), solved from the same
//!   guess by `orbit::solve` and `orbit::multi::solve_on` on Sigma_t and on the impact section
//!   (site 0's positive face = the paper's Sigma): fixed point, Jacobian and multipliers equal
//!   to `1e-10` (the oracle tolerance of the brief; the two are the same operations, measured
//!   difference printed), and the symmetry flag agrees. The guess is the orbit at 6.45, so both
//!   solvers take Newton steps (9 on Sigma_t, 4 on Sigma, measured): the results are bit-identical.
//! - `mirror_needs_a_symmetric_model`: on an unsymmetric model (`gap_neg` changed) the mirror
//!   state is refused with the key `mirror`, on the symmetric one the mirror orbit's start is
//!   a fixed point too (residual at the Newton tolerance).
//! - `bad_section_is_refused`: a section on a site or face that does not exist names `section`.

use nalgebra::DVector;
use vibroimpact::integrate::multi::MultiState;
use vibroimpact::integrate::State;
use vibroimpact::model::supports::{Side, Supported};
use vibroimpact::model::{ContactState, ModelConfig};
use vibroimpact::orbit::multi::{mirror_start, mirror_state, solve_on, solve_with_periods};
use vibroimpact::orbit::{self, transient_guess, NewtonSettings};
use vibroimpact::poincare::multi::{MultiMap, MultiSection};
use vibroimpact::poincare::{PoincareMap, SectionKind};

/// The one-site period-one orbit's start at `omega` on Sigma_t, from the stable orbit at 6.0
/// by natural steps.
fn one_site_guess(omega: f64) -> State {
    let sys = ModelConfig::default().build().unwrap();
    let s = NewtonSettings::default();
    let mut map = PoincareMap::new(&sys, 6.0, SectionKind::Stroboscopic).unwrap();
    let g = transient_guess(&mut map, &State::at_rest(&sys), 600).unwrap();
    let (mut o, _) = orbit::solve(&mut map, &g, 1, &s).unwrap();
    assert!(o.stable() && o.impacts() == 1);
    let mut w = 6.0;
    while w < omega {
        w = (w + 0.05).min(omega);
        let mut map = PoincareMap::new(&sys, w, SectionKind::Stroboscopic).unwrap();
        o = orbit::solve(&mut map, &o.start, 1, &s).unwrap().0;
    }
    o.start
}

fn multi_state(sup: &Supported, s: &State) -> MultiState {
    let n = sup.ndof();
    MultiState::new(sup, s.time, &s.y.as_slice()[..n], &s.y.as_slice()[n..])
}

#[test]
fn one_site_orbit_equals_the_one_site_solver() {
    let omega = 6.505;
    let sys = ModelConfig::default().build().unwrap();
    let sup = Supported::from_system(&sys);
    // The guess is the orbit at 6.45, so that both solvers iterate.
    let guess = one_site_guess(6.45);
    let s = NewtonSettings::default();
    for (kind, section) in [
        (SectionKind::Stroboscopic, MultiSection::Stroboscopic),
        (SectionKind::Impact, MultiSection::PAPER_IMPACT),
    ] {
        let mut map1 = PoincareMap::new(&sys, omega, kind).unwrap();
        let (o1, i1) = orbit::solve(&mut map1, &guess, 1, &s).unwrap();
        let mut map2 = MultiMap::new(&sup, omega, section).unwrap();
        let (o2, i2) = solve_on(&mut map2, &multi_state(&sup, &guess), 1, &s).unwrap();
        let du = (&o1.coords - &o2.coords).amax();
        let dj = (&o1.jacobian - &o2.jacobian).amax() / o1.jacobian.amax();
        let dm = o1
            .multipliers
            .iter()
            .zip(&o2.multipliers)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        println!(
            "{kind:?}: iterations {} / {}, |du| {du:.2e}, |dJ|/|J| {dj:.2e}, |dmu| {dm:.2e}, \
             |mu|max {:.6}, impacts {:?}, symmetric {} / {:?}",
            i1.iterations,
            i2.iterations,
            o1.spectral_radius(),
            o2.impacts,
            o1.symmetric,
            o2.symmetric
        );
        assert_eq!(o1.multipliers.len(), o2.multipliers.len());
        assert!(du <= 1e-10 * o1.coords.amax().max(1.0), "{du:e}");
        assert!(dj <= 1e-10, "{dj:e}");
        assert!(dm <= 1e-10, "{dm:e}");
        assert_eq!(o2.symmetric, Some(o1.symmetric));
        assert_eq!(o1.impacts(), o2.impacts[0][0]);
        assert_eq!(o1.site2_velocities.len(), o2.impacts[0][1]);
        assert_eq!(o1.periods, o2.periods);
        assert!(i1.iterations >= 2, "the solve must iterate");
    }
}

#[test]
fn mirror_needs_a_symmetric_model() {
    let omega = 6.505;
    let sys = ModelConfig::default().build().unwrap();
    let sup = Supported::from_system(&sys);
    let guess = multi_state(&sup, &one_site_guess(omega));
    let s = NewtonSettings::default();
    let mut map = MultiMap::new(&sup, omega, MultiSection::PAPER_IMPACT).unwrap();
    let (o, _) = solve_on(&mut map, &guess, 1, &s).unwrap();
    let m = mirror_start(&mut map, &o).unwrap();
    // The mirror start is a fixed point: one Newton solve from it does not move it.
    let (om, info) = solve_with_periods(&mut map, &m, 1, o.periods, &s).unwrap();
    let moved = (&om.coords - &map.coords(&m)).amax();
    println!(
        "mirror start: Newton iterations {}, moved {moved:.2e}",
        info.iterations
    );
    assert!(moved <= 1e-9 * om.coords.amax().max(1.0), "{moved:e}");
    // An unsymmetric model: refused, with the key named.
    let mut bad = sup.clone();
    bad.sites[0].neg.as_mut().unwrap().gap = 1.01;
    let err = mirror_state(&bad, &o.start, map.period()).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("`mirror`") && text.contains("mirror-symmetric"),
        "{text}"
    );
    assert_eq!(err.kind(), vibroimpact::ErrorKind::BadInput);
    let mut bmap = MultiMap::new(&bad, omega, MultiSection::Stroboscopic).unwrap();
    let mut st = o.start.clone();
    bmap.to_section(&mut st).unwrap();
    let (ob, _) = solve_on(&mut bmap, &st, 1, &s).unwrap();
    assert_eq!(
        ob.symmetric, None,
        "no symmetry verdict on an unsymmetric model"
    );
    assert!(mirror_start(&mut bmap, &ob).is_err());
}

#[test]
fn bad_section_is_refused() {
    let sys = ModelConfig::default().build().unwrap();
    let mut sup = Supported::from_system(&sys);
    for sec in [
        MultiSection::Impact {
            site: 1,
            side: Side::Pos,
        },
        MultiSection::Impact {
            site: 0,
            side: Side::Neg,
        },
    ] {
        if sec
            == (MultiSection::Impact {
                site: 0,
                side: Side::Neg,
            })
        {
            sup.sites[0].neg = None;
        }
        let e = MultiMap::new(&sup, 6.5, sec).unwrap_err().to_string();
        assert!(e.contains("`section`"), "{e}");
    }
    // The paper's state labels still agree on a one-site start.
    let st = MultiState::at_rest(&sup);
    assert_eq!(st.faces.one_site(), Some(ContactState::Free));
    let _ = DVector::<f64>::zeros(1);
}

/// Eq. 9 per face for one site equals the one-site work-rates (`wear::orbit_work`) on the
/// orbit at 6.505, and a short gap evolution (two RK4 steps of 0.01 in the positive face's gap)
/// equals the one-site `wear_evolution` (x1 the control): the same orbit solves and the same
/// closed-form turning points, so to round-off (measured difference printed; asserted 1e-10
/// relative).
#[test]
fn one_site_work_rates_equal_the_one_site_wear() {
    use vibroimpact::wear::multi::{gap_evolution, orbit_work_rates, MultiWearSettings};
    use vibroimpact::wear::{orbit_work, wear_evolution, WearSettings};
    let omega = 6.505;
    let cfg = ModelConfig::default();
    let sys = cfg.build().unwrap();
    let sup = Supported::from_system(&sys);
    let guess = one_site_guess(omega);
    let s = NewtonSettings::default();
    let mut map1 = PoincareMap::new(&sys, omega, SectionKind::Stroboscopic).unwrap();
    let (o1, _) = orbit::solve(&mut map1, &guess, 1, &s).unwrap();
    let (a, b) = orbit_work(&mut map1, &o1).unwrap().rates();
    let mut map2 = MultiMap::new(&sup, omega, MultiSection::Stroboscopic).unwrap();
    let (o2, _) = solve_on(&mut map2, &multi_state(&sup, &guess), 1, &s).unwrap();
    let r = orbit_work_rates(&sup, &o2).unwrap();
    println!(
        "work-rates one-site ({a:.12e}, {b:.12e}), per face {:?}",
        r[0]
    );
    assert!(a > 0.0 && b > 0.0);
    assert!((r[0][0] - a).abs() <= 1e-10 * a, "{} vs {a}", r[0][0]);
    assert!((r[0][1] - b).abs() <= 1e-10 * b, "{} vs {b}", r[0][1]);
    // Gap evolution.
    let ws = WearSettings {
        omega,
        x1_to: 1.02,
        h: 0.01,
        k: 1,
        stop_unstable: false,
        newton: s,
    };
    let p1 = wear_evolution(&cfg, &o1.start, &ws).unwrap();
    let ms = MultiWearSettings {
        control: (0, Side::Pos),
        to: 1.02,
        h: 0.01,
        k: 1,
        coeff: Vec::new(),
        newton: s,
    };
    let p2 = gap_evolution(&sup, &o2, &ms).unwrap();
    assert_eq!(
        p1.steps.len(),
        p2.steps.len(),
        "{:?} / {:?}",
        p1.stopped,
        p2.stopped
    );
    let mut worst = 0.0f64;
    for (x, y) in p1.steps.iter().zip(&p2.steps) {
        let dx2 = (x.x2 - y.gaps[0][1].unwrap()).abs();
        let dt = (x.t - y.t).abs() / x.t.abs().max(1.0);
        let dw = (x.w1 - y.rates[0][0]).abs() / x.w1;
        worst = worst.max(dx2).max(dt).max(dw);
    }
    println!(
        "gap evolution: {} steps, x2 {:.10} vs {:.10}, worst difference {worst:.2e}",
        p1.steps.len(),
        p1.steps.last().unwrap().x2,
        p2.steps.last().unwrap().gaps[0][1].unwrap()
    );
    assert!(worst <= 1e-10, "{worst:e}");
}

/// Base excitation in a continuation in omega: the s.d.o.f. with base amplitude `a` (no force,
/// `a omega0^2 m` = the default force at the start omega `w0`) continued `w0 -> w0 + 0.2` on
/// Sigma_t, and at every accepted omega the model with the equivalent
/// force `omega^2 a m` (no base) solved from the branch point: the same orbit to the Newton
/// tolerance (1e-11 relative, so asserted 1e-9). A load frozen at the start omega would differ
/// by `(omega^2 - w0^2) a m`, 13 % of the load at the end for `w0 = 3`.
#[test]
fn base_excited_branch_equals_the_equivalent_force() {
    use vibroimpact::continuation::multi::{continue_orbit, MultiContinuation, MultiParam};
    let mut cfg = ModelConfig::default();
    cfg.model = vibroimpact::model::ModelKind::Sdof;
    let sys = cfg.build().unwrap();
    let s = NewtonSettings::default();
    // The first omega of this list where a transient of 400 periods from rest ends near a
    // period-one orbit that Newton converges to (at 4.4 it does not).
    let mut found = None;
    for w0 in [3.0, 3.5, 5.0, 5.5, 6.0, 2.5] {
        let mut base = Supported::from_system(&sys);
        base.base = &sys.force / (w0 * w0);
        base.sys.force.fill(0.0);
        let mut map = MultiMap::new(&base, w0, MultiSection::Stroboscopic).unwrap();
        let mut g = MultiState::at_rest(&base);
        map.to_section(&mut g).unwrap();
        map.iterate(&mut g, 400, false, |_| {}).unwrap();
        if let Ok((o, _)) = solve_on(&mut map, &g, 1, &s) {
            found = Some((w0, base, o));
            break;
        }
    }
    let (w0, base, o) = found.expect("a period-one orbit of the base-excited s.d.o.f.");
    println!(
        "base-excited s.d.o.f.: period-one orbit at omega {w0}, impacts {:?}",
        o.impacts
    );
    let b = continue_orbit(
        &base,
        &o,
        &MultiContinuation::new(MultiParam::Omega, w0 + 0.2, 0.02),
    );
    assert!(b.stopped.is_none(), "{:?}", b.stopped);
    assert!(b.points.len() >= 5);
    let mut worst = 0.0f64;
    for p in &b.points {
        let mut force = base.clone();
        force.sys.force = &base.base * (p.param * p.param);
        force.base.fill(0.0);
        let mut fmap = MultiMap::new(&force, p.param, MultiSection::Stroboscopic).unwrap();
        let (of, _) = solve_on(&mut fmap, &p.orbit.start, 1, &s).unwrap();
        let d = (&of.coords - &p.orbit.coords).amax() / p.orbit.coords.amax();
        worst = worst.max(d);
    }
    println!(
        "base-excited branch: {} points to omega {:.3}, worst difference to the equivalent force {worst:.2e}, bifurcations {:?}",
        b.points.len(),
        b.points.last().unwrap().param,
        b.bifurcations
    );
    assert!(worst <= 1e-9, "{worst:e}");
}
