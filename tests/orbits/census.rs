//! The census of orbits without a start state: at the s.d.o.f.'s omega = 4.4 (the paper's
//! Section 6 oscillator, beta 51.0997), where the motion from rest is chaotic for thousands of
//! periods, it finds the two stable foci as a mirror pair, the focus the scenes start on (its
//! impact velocity from a 4000-iterate transient, `validation/states/sdof_focus_4_4.json`), and
//! the symmetric saddle the manifold task reaches by continuation from 4.8.

use vibroimpact::integrate::State;
use vibroimpact::manifold::fixed::{find, SaddleSearch};
use vibroimpact::model::{ModelConfig, ModelKind};
use vibroimpact::orbit::{census, CensusSettings};
use vibroimpact::poincare::{PoincareMap, SectionKind};

fn sdof() -> ModelConfig {
    ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    }
}

#[test]
fn the_census_at_4_4_finds_both_foci_their_mirror_relation_and_the_saddle() {
    let cfg = sdof();
    let sys = cfg.build().unwrap();
    let mut map = PoincareMap::new(&sys, 4.4, SectionKind::Impact).unwrap();
    let c = census(&mut map, &State::at_rest(&sys), &CensusSettings::default()).unwrap();
    let stable: Vec<usize> = (0..c.orbits.len())
        .filter(|&i| c.orbits[i].orbit.stable())
        .collect();
    assert_eq!(stable.len(), 2, "two foci");
    let (a, b) = (stable[0], stable[1]);
    assert_eq!(c.orbits[a].mirror, Some(b));
    assert_eq!(c.orbits[b].mirror, Some(a));
    assert!(!c.orbits[a].orbit.symmetric && !c.orbits[b].orbit.symmetric);
    // The focus of the scenes: its impact velocity on Sigma from a 4000-iterate transient that
    // happened to settle on it (validation/states/sdof_focus_4_4.json). 1e-8: both are Newton
    // solutions to 1e-11 of an orbit whose multipliers are 0.993 in modulus.
    let focus_v = 8.358110377586481;
    assert!(
        stable.iter().any(|&i| {
            let v = &c.orbits[i].orbit.section_velocities;
            v.len() == 1 && (v[0] - focus_v).abs() < 1e-8 * focus_v
        }),
        "the scenes' focus is in the census"
    );
    // The saddle of the manifold task (fig19a: continued from the stable orbit at 4.8).
    let fp = find(
        &cfg,
        &SaddleSearch {
            omega: 4.4,
            section: SectionKind::Impact,
            continue_from: Some(4.8),
            transient: 300,
            orbit: None,
            starts: 64,
        },
    )
    .unwrap();
    let saddle = c
        .orbits
        .iter()
        .find(|e| {
            let d = &e.orbit.coords - &fp.saddle.coords;
            d.amax() <= 1e-8 * fp.saddle.coords.amax().max(1.0)
        })
        .expect("the manifold task's saddle is in the census");
    assert!(saddle.orbit.symmetric && !saddle.orbit.stable());
    let outside = saddle
        .orbit
        .multipliers
        .iter()
        .filter(|m| m.norm() > 1.0)
        .count();
    assert_eq!(
        outside, 1,
        "a saddle: one multiplier outside the unit circle"
    );
    // Attractor shares are shares of the window, the rest unsettled; they add up to one.
    let shares: f64 = c.orbits.iter().filter_map(|e| e.basin_share).sum();
    assert!((shares + c.unsettled - 1.0).abs() < 1e-12);
}

#[test]
fn the_census_does_not_depend_on_the_thread_count() {
    let cfg = sdof();
    let sys = cfg.build().unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut map = PoincareMap::new(&sys, 4.2, SectionKind::Stroboscopic).unwrap();
            let s = CensusSettings {
                max_k: 2,
                starts: 16,
                ..CensusSettings::default()
            };
            let c = census(&mut map, &State::at_rest(&sys), &s).unwrap();
            c.orbits
                .iter()
                .map(|e| {
                    (
                        e.orbit.k,
                        e.orbit.coords.as_slice().to_vec(),
                        e.mirror,
                        e.hits,
                    )
                })
                .collect::<Vec<_>>()
        })
    };
    let one = run(1);
    assert!(one.iter().any(|o| o.0 == 2), "a period-two orbit at 4.2");
    assert_eq!(one, run(2));
}
