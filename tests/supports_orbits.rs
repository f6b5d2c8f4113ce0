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
