//! Poincaré maps and periodic orbits of the one model, on the paper's rod and on several
//! supports (`poincare`, `orbit`, `wear`, `continuation`).
//!
//! - `site_list_orbit_equals_the_shorthand_orbit`: the default beam at omega 6.505, the
//!   period-one orbit (met from the branch that starts at 6.0, where a transient from rest
//!   reaches it, by natural steps of 0.05, as `tests/golden/beam.rs` meets it by continuation),
//!   solved from the same guess on the shorthand model (`PoincareMap::new`, the default impact
//!   section) and on the same rod stated as a site list (`contacts.0.*` keys, `PoincareMap::on`
//!   with the paper's section `0+`), on Sigma_t and on the impact section: the two models are one
//!   [`System`], so the fixed point, Jacobian, multipliers, impact velocities and symmetry flag
//!   are bit-identical (the old bound 1e-10 between the former one-site and multi-site solvers
//!   is kept as a check of the printed difference). The guess is the orbit at 6.45, so the solver
//!   takes Newton steps (9 on Sigma_t, 4 on Sigma, measured). The orbit's face bookkeeping agrees
//!   with the paper's: impacts on the reference face `0+` are the section velocities, those on
//!   `0-` the mirror velocities.
//! - `mirror_needs_a_symmetric_model`: on an unsymmetric model (`gap_neg` changed) the mirror
//!   state is refused with the key `mirror`, on the symmetric one the mirror orbit's start is
//!   a fixed point too (residual at the Newton tolerance).
//! - `bad_section_is_refused`: a section on a site or face that does not exist names `face`.
//! - `site_list_work_rates_equal_the_shorthand_wear`: eq. 9 per face on that orbit: the same on
//!   Sigma_t and on the impact section (two different fixed points of one orbit, each converged
//!   to the Newton tolerance: 1e-10 relative), and bit-identical on the site-list model; a short
//!   gap evolution is bit-identical on both models.
//! - `base_excited_branch_equals_the_equivalent_force`: a continuation in omega of the
//!   base-excited s.d.o.f. against the equivalent force (see there).

use vibroimpact::integrate::State;
use vibroimpact::model::{FaceId, FaceSet, ModelConfig, ModelKind, System};
use vibroimpact::orbit::{
    self, mirror_start, mirror_state, solve_with_periods, transient_guess, NewtonSettings,
};
use vibroimpact::poincare::{PoincareMap, Section, SectionKind};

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

/// `cfg` (a beam) with site 0 stated as a site list: its node, gaps and per-face stiffness given
/// explicitly as `contacts.0.*` keys, the values of the `contact` shorthand.
fn site_list(cfg: &ModelConfig) -> ModelConfig {
    let gap = |g: Option<f64>| g.map_or("none".to_string(), |g| format!("{g:?}"));
    let k = cfg.contact.stiffness;
    let sets = [
        format!("contacts.0.node={}", cfg.contact.node),
        format!("contacts.0.gap_pos={}", gap(cfg.contact.gap1)),
        format!("contacts.0.gap_neg={}", gap(cfg.contact.gap2)),
        format!("contacts.0.stiffness_pos={k:?}"),
        format!("contacts.0.stiffness_neg={k:?}"),
    ];
    let mut c = cfg.clone();
    vibroimpact::scene::apply_sets(&mut c, &sets).expect("site 0's keys are valid");
    assert_eq!(c.contacts.len(), 1, "site 0 stated by its keys");
    c
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn site_list_orbit_equals_the_shorthand_orbit() {
    let omega = 6.505;
    let cfg = ModelConfig::default();
    let sys = cfg.build().unwrap();
    let listed = site_list(&cfg).build().unwrap();
    // The guess is the orbit at 6.45, so that the solver iterates.
    let guess = one_site_guess(6.45);
    let s = NewtonSettings::default();
    for (kind, section) in [
        (SectionKind::Stroboscopic, Section::Stroboscopic),
        (SectionKind::Impact, Section::PAPER_IMPACT),
    ] {
        let mut map1 = PoincareMap::new(&sys, omega, kind).unwrap();
        assert_eq!(
            map1.section(),
            section,
            "the default section of the paper's rod"
        );
        let (o1, i1) = orbit::solve(&mut map1, &guess, 1, &s).unwrap();
        let mut map2 = PoincareMap::on(&listed, omega, section).unwrap();
        let g2 = State::from_y(&listed, guess.time, guess.y.clone());
        let (o2, i2) = orbit::solve(&mut map2, &g2, 1, &s).unwrap();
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
             |mu|max {:.6}, impacts 0+ {} 0- {}, symmetric {} / {}",
            i1.iterations,
            i2.iterations,
            o1.spectral_radius(),
            o2.impacts_on(FaceId::PAPER_SITE1),
            o2.impacts_on(FaceId::PAPER_SITE2),
            o1.symmetric,
            o2.symmetric
        );
        assert_eq!(o1.multipliers.len(), o2.multipliers.len());
        assert!(du <= 1e-10 * o1.coords.amax().max(1.0), "{du:e}");
        assert!(dj <= 1e-10, "{dj:e}");
        assert!(dm <= 1e-10, "{dm:e}");
        // One system, one guess: the same operations, bit for bit.
        assert_eq!(i1.iterations, i2.iterations);
        assert_eq!(bits(o1.coords.as_slice()), bits(o2.coords.as_slice()));
        assert_eq!(bits(o1.jacobian.as_slice()), bits(o2.jacobian.as_slice()));
        assert_eq!(
            o1.multipliers
                .iter()
                .flat_map(|m| [m.re, m.im])
                .map(f64::to_bits)
                .collect::<Vec<_>>(),
            o2.multipliers
                .iter()
                .flat_map(|m| [m.re, m.im])
                .map(f64::to_bits)
                .collect::<Vec<_>>()
        );
        assert_eq!(bits(&o1.section_velocities), bits(&o2.section_velocities));
        assert_eq!(bits(&o1.mirror_velocities), bits(&o2.mirror_velocities));
        assert_eq!(o1.symmetric, o2.symmetric);
        assert_eq!(o1.periods, o2.periods);
        assert_eq!(o1.section, o2.section);
        // The face bookkeeping is the paper's: the reference face 0+ is site 1, 0- site 2.
        assert_eq!(o2.face, FaceId::PAPER_SITE1);
        assert_eq!(o1.impacts(), o2.impacts_on(FaceId::PAPER_SITE1));
        assert_eq!(
            o1.mirror_velocities.len(),
            o2.impacts_on(FaceId::PAPER_SITE2)
        );
        assert_eq!(
            o1.section_velocities,
            o2.impact_velocities(FaceId::PAPER_SITE1)
        );
        assert!(i1.iterations >= 2, "the solve must iterate");
    }
}

#[test]
fn mirror_needs_a_symmetric_model() {
    let omega = 6.505;
    let sys = ModelConfig::default().build().unwrap();
    let guess = one_site_guess(omega);
    let s = NewtonSettings::default();
    let mut map = PoincareMap::on(&sys, omega, Section::PAPER_IMPACT).unwrap();
    let (o, _) = orbit::solve(&mut map, &guess, 1, &s).unwrap();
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
    let mut bad = sys.clone();
    bad.sites[0].neg.as_mut().unwrap().gap = 1.01;
    assert!(!bad.is_mirror_symmetric());
    let err = mirror_state(&bad, &o.start, map.period()).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("`mirror`") && text.contains("not mirror symmetric"),
        "{text}"
    );
    assert_eq!(err.kind(), vibroimpact::ErrorKind::BadInput);
    let mut bmap = PoincareMap::on(&bad, omega, Section::Stroboscopic).unwrap();
    let mut st = State::from_y(&bad, o.start.time, o.start.y.clone());
    bmap.to_section(&mut st).unwrap();
    let (ob, _) = orbit::solve(&mut bmap, &st, 1, &s).unwrap();
    assert!(
        !ob.symmetric,
        "no symmetric verdict on an unsymmetric model"
    );
    assert!(mirror_start(&mut bmap, &ob).is_err());
}

#[test]
fn bad_section_is_refused() {
    let mut sys = ModelConfig::default().build().unwrap();
    for sec in [
        Section::Impact(FaceId::new(1, vibroimpact::model::Side::Pos)),
        Section::Impact(FaceId::PAPER_SITE2),
    ] {
        if sec == Section::Impact(FaceId::PAPER_SITE2) {
            sys.sites[0].neg = None;
        }
        let e = PoincareMap::on(&sys, 6.5, sec).unwrap_err().to_string();
        assert!(e.contains("`face`"), "{e}");
    }
    // The paper's state labels still agree on a one-site start.
    let st = State::at_rest(&sys);
    assert_eq!(st.faces, FaceSet::FREE);
    assert_eq!(st.faces.name(), "Free");
}

/// Eq. 9 per face on the orbit at 6.505: the work-rates of the orbit's fixed point on Sigma_t
/// and on the impact section agree (one orbit, two starts, each to the Newton tolerance:
/// asserted 1e-10 relative, measured difference printed); on the site-list model they are the
/// shorthand's bit for bit; and a short gap evolution (two RK4 steps of 0.01 in the positive
/// face's gap) is bit-identical on both models.
#[test]
fn site_list_work_rates_equal_the_shorthand_wear() {
    use vibroimpact::wear::{orbit_work, wear_evolution, WearSettings};
    let omega = 6.505;
    let cfg = ModelConfig::default();
    let listed_cfg = site_list(&cfg);
    let sys = cfg.build().unwrap();
    let listed = listed_cfg.build().unwrap();
    let guess = one_site_guess(omega);
    let s = NewtonSettings::default();
    let mut map1 = PoincareMap::new(&sys, omega, SectionKind::Stroboscopic).unwrap();
    let (o1, _) = orbit::solve(&mut map1, &guess, 1, &s).unwrap();
    let w1 = orbit_work(&mut map1, &o1).unwrap();
    let (a, b) = w1.paper_rates();
    assert_eq!(w1.rates(), vec![a, b], "the paper's rod: [w1, w2]");
    // The same orbit from its fixed point on the impact section.
    let mut mapi = PoincareMap::new(&sys, omega, SectionKind::Impact).unwrap();
    let (oi, _) = orbit::solve(&mut mapi, &guess, 1, &s).unwrap();
    let (ai, bi) = orbit_work(&mut mapi, &oi).unwrap().paper_rates();
    // The site-list model.
    let mut map2 = PoincareMap::new(&listed, omega, SectionKind::Stroboscopic).unwrap();
    let g2 = State::from_y(&listed, guess.time, guess.y.clone());
    let (o2, _) = orbit::solve(&mut map2, &g2, 1, &s).unwrap();
    let w2 = orbit_work(&mut map2, &o2).unwrap();
    println!(
        "work-rates Sigma_t ({a:.12e}, {b:.12e}), impact section ({ai:.12e}, {bi:.12e}), \
         site list {:?}",
        w2.rates()
    );
    assert!(a > 0.0 && b > 0.0);
    assert!((ai - a).abs() <= 1e-10 * a, "{ai} vs {a}");
    assert!((bi - b).abs() <= 1e-10 * b, "{bi} vs {b}");
    assert_eq!(w1.faces, w2.faces);
    assert_eq!(bits(&w1.rates()), bits(&w2.rates()));
    assert_eq!(w1.contacts, w2.contacts);
    // Gap evolution.
    let ws = WearSettings {
        omega,
        control: FaceId::PAPER_SITE1,
        to: 1.02,
        h: 0.01,
        k: 1,
        stop_unstable: false,
        coeff: Vec::new(),
        newton: s,
    };
    let p1 = wear_evolution(&cfg, &o1.start, &ws).unwrap();
    let p2 = wear_evolution(&listed_cfg, &o2.start, &ws).unwrap();
    assert_eq!(
        p1.steps.len(),
        p2.steps.len(),
        "{:?} / {:?}",
        p1.stopped,
        p2.stopped
    );
    assert!(p1.steps.len() >= 3, "{:?}", p1.stopped);
    let mut worst = 0.0f64;
    for (x, y) in p1.steps.iter().zip(&p2.steps) {
        let (x1, x2) = (x.gap(FaceId::PAPER_SITE1), x.gap(FaceId::PAPER_SITE2));
        assert_eq!(x.control, x1, "x1 is the control gap");
        let dx2 = (x2 - y.gap(FaceId::PAPER_SITE2)).abs();
        let dt = (x.t - y.t).abs() / x.t.abs().max(1.0);
        let dw = (x.rate(FaceId::PAPER_SITE1) - y.rate(FaceId::PAPER_SITE1)).abs()
            / x.rate(FaceId::PAPER_SITE1);
        worst = worst.max(dx2).max(dt).max(dw);
        assert_eq!(bits(&x.gaps), bits(&y.gaps));
        assert_eq!(bits(&x.rates), bits(&y.rates));
        assert_eq!(x.t.to_bits(), y.t.to_bits());
    }
    println!(
        "gap evolution: {} steps, x2 {:.10} vs {:.10}, worst difference {worst:.2e}",
        p1.steps.len(),
        p1.steps.last().unwrap().gap(FaceId::PAPER_SITE2),
        p2.steps.last().unwrap().gap(FaceId::PAPER_SITE2)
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
    use vibroimpact::continuation::{continue_branch, ContinuationSettings, Param};
    let cfg = ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    };
    let beta = cfg.sdof.beta;
    let s = NewtonSettings::default();
    // The s.d.o.f. driven by the base at amplitude `a` only (no force).
    let base_model = |a: f64| {
        let mut c = cfg.clone();
        c.sdof.beta = 0.0;
        c.base.amplitude = a;
        c
    };
    // The s.d.o.f. driven by the force `beta` only (no base).
    let force_model = |beta: f64| {
        let mut c = cfg.clone();
        c.sdof.beta = beta;
        c.base.amplitude = 0.0;
        c
    };
    // The first omega of this list where a transient of 400 periods from rest ends near a
    // period-one orbit that Newton converges to (at 4.4 it does not).
    let mut found = None;
    for w0 in [3.0, 3.5, 5.0, 5.5, 6.0, 2.5] {
        let a = beta / (w0 * w0);
        let bcfg = base_model(a);
        let base: System = bcfg.build().unwrap();
        assert!(base.force.iter().all(|f| *f == 0.0) && base.base[0] == a);
        let mut map = PoincareMap::new(&base, w0, SectionKind::Stroboscopic).unwrap();
        let mut g = State::at_rest(&base);
        map.to_section(&mut g).unwrap();
        map.iterate(&mut g, 400, false, |_| {}).unwrap();
        if let Ok((o, _)) = orbit::solve(&mut map, &g, 1, &s) {
            found = Some((w0, a, bcfg, o));
            break;
        }
    }
    let (w0, a, bcfg, o) = found.expect("a period-one orbit of the base-excited s.d.o.f.");
    let base = bcfg.build().unwrap();
    println!(
        "base-excited s.d.o.f.: period-one orbit at omega {w0}, impacts per face {:?}",
        base.faces()
            .map(|f| (f, o.impacts_on(f)))
            .collect::<Vec<_>>()
    );
    let cs = ContinuationSettings::new(Param::Omega, w0, w0 + 0.2, 0.02, SectionKind::Stroboscopic);
    let b = continue_branch(&bcfg, w0, &o.start, &cs).unwrap();
    assert!(b.stopped.is_none(), "{:?}", b.stopped);
    assert!(b.points.len() >= 5);
    let mut worst = 0.0f64;
    for p in &b.points {
        let fsys = force_model(a * (p.param * p.param)).build().unwrap();
        let mut fmap = PoincareMap::new(&fsys, p.param, SectionKind::Stroboscopic).unwrap();
        let start = p.start.clone().expect("a branch point's fixed point");
        let g = State::from_y(&fsys, start.time, start.y);
        let (of, _) = orbit::solve(&mut fmap, &g, 1, &s).unwrap();
        let d = (&of.coords - &p.coords).amax() / p.coords.amax();
        worst = worst.max(d);
    }
    println!(
        "base-excited branch: {} points to omega {:.3}, worst difference to the equivalent force {worst:.2e}, bifurcations {:?}",
        b.points.len(),
        b.points.last().unwrap().param,
        b.bifurcations.iter().map(|f| (f.kind, f.param)).collect::<Vec<_>>()
    );
    assert!(worst <= 1e-9, "{worst:e}");
}
