//! The s.d.o.f. oscillator's period-one orbits (paper Section 6.2.3, Fig. 19's fixed points):
//! the symmetry breaking of the symmetric orbit near omega = 4.6215, and at omega = 4.4 the
//! unstable symmetric orbit (the saddle S) with the two stable asymmetric ones (the foci x, a
//! mirror pair) for beta = 51.0997, 45.0 and 41.1.
//!
//! The asymmetric orbits are found without any input from the paper: from the symmetric saddle
//! displaced along its unstable eigenvector (both signs), a transient of the impact map, then
//! Newton. The mirror orbit comes from symmetry (`orbit::mirror_start`) and must be the other
//! focus.

use nalgebra::DVector;
use serde_json::json;
use vibroimpact::continuation::{continue_branch, BifurcationKind, ContinuationSettings, Param};
use vibroimpact::integrate::State;
use vibroimpact::model::{ModelConfig, ModelKind};
use vibroimpact::orbit::{
    eigenvalues, mirror_start, solve, transient_guess, NewtonSettings, Orbit,
};
use vibroimpact::poincare::{PoincareMap, SectionKind};

fn sdof(beta: f64) -> ModelConfig {
    let mut c = ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    };
    c.sdof.beta = beta;
    c
}

/// Round to `d` significant digits for golden files (platform-stable, see docs/validation.md).
fn sig(x: f64, d: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = x.abs().log10().floor() as i32;
    let f = 10f64.powi(d - 1 - e);
    (x * f).round() / f
}

/// The stable symmetric orbit at omega = 4.8 as a start state. The transient from rest is
/// chaotic for hundreds of periods and its length depends on round-off (a run that stops at
/// every period start escapes later than one that does not), so the guess is taken from a long
/// transient of the impact map, whose orbit then serves both sections.
fn start_at_4_8(cfg: &ModelConfig) -> State {
    let sys = cfg.build().unwrap();
    let mut m = PoincareMap::new(&sys, 4.8, SectionKind::Impact).unwrap();
    for transient in [3000, 10000, 30000] {
        let g = transient_guess(&mut m, &State::at_rest(&sys), transient).unwrap();
        if let Ok((o, _)) = solve(&mut m, &g, 1, &NewtonSettings::default()) {
            if o.symmetric && o.stable() {
                return o.start;
            }
        }
    }
    panic!("no stable symmetric orbit at omega = 4.8 after 30000 impacts from rest");
}

fn symmetric_branch(cfg: &ModelConfig, section: SectionKind) -> vibroimpact::continuation::Branch {
    let g = start_at_4_8(cfg);
    let mut s = ContinuationSettings::new(Param::Omega, 4.8, 4.4, 0.01, section);
    s.arclength = true;
    continue_branch(cfg, 4.8, &g, &s).unwrap()
}

#[test]
fn symmetry_breaking_near_4_6215_on_both_sections() {
    let mut found = Vec::new();
    for section in [SectionKind::Impact, SectionKind::Stroboscopic] {
        let b = symmetric_branch(&sdof(51.0997), section);
        let sb: Vec<_> = b
            .bifurcations
            .iter()
            .filter(|x| x.kind == BifurcationKind::SymmetryBreaking)
            .collect();
        assert_eq!(sb.len(), 1, "{section:?}: {:?}", b.bifurcations);
        let w = sb[0].param;
        // The critical multiplier is +1 (to the bisection's resolution).
        let m0 = sb[0].multipliers[0];
        assert!((m0[0] - 1.0).abs() < 1e-5 && m0[1] == 0.0, "{m0:?}");
        println!("{section:?}: symmetry breaking at omega = {w:.9}");
        found.push(w);
    }
    // Both sections see the same bifurcation (their multipliers are the same numbers).
    assert!((found[0] - found[1]).abs() < 1e-8, "{found:?}");
    // The paper prints 4.6215: agreement to its last digit.
    assert!((found[0] - 4.6215).abs() < 1e-4, "{}", found[0]);
    insta::with_settings!({ snapshot_path => "../../golden", prepend_module_to_snapshot => false }, {
        insta::assert_json_snapshot!("sdof_symmetry_breaking", json!({
            "quantity": "omega of the s.d.o.f. symmetry breaking (beta 51.0997, zeta 0.005, w2 132.7414)",
            "ours": sig(found[0], 8),
            "paper": 4.6215,
            "deviation": sig(found[0] - 4.6215, 2),
        }));
    });
}

struct Triple {
    saddle: Orbit,
    focus: Orbit,
    mirror: Orbit,
}

fn triple(beta: f64) -> Triple {
    let cfg = sdof(beta);
    let sys = cfg.build().unwrap();
    let mut map = PoincareMap::new(&sys, 4.4, SectionKind::Impact).unwrap();
    // The symmetric orbit at 4.4: follow it from 4.8 (where it is stable) in omega.
    let g8 = start_at_4_8(&cfg);
    let mut s = ContinuationSettings::new(Param::Omega, 4.8, 4.4, 0.01, SectionKind::Impact);
    s.arclength = true;
    s.locate = false;
    let b = continue_branch(&cfg, 4.8, &g8, &s).unwrap();
    let last = b.points.last().unwrap();
    assert!(
        (last.param - 4.4).abs() < 1e-9 && last.symmetric,
        "beta {beta}: the symmetric branch must reach 4.4: {} {}",
        last.param,
        last.symmetric
    );
    let (saddle, _) = solve(
        &mut map,
        last.start.as_ref().unwrap(),
        1,
        &NewtonSettings::default(),
    )
    .unwrap();
    assert!((saddle.start.time.phase - 0.0).is_finite());
    // Unstable eigenvector of the saddle, in the impact section's coordinates.
    let j = &saddle.jacobian;
    let mu = eigenvalues(j).unwrap()[0].re;
    let mut v = DVector::from_element(2, 1.0);
    for _ in 0..200 {
        v = j * &v;
        v /= v.norm();
    }
    let _ = mu;
    // Branch switching: Newton from the saddle displaced along its unstable eigenvector by a
    // ladder of distances (both signs); the first stable asymmetric fixed point found is a focus.
    let mut foci = Vec::new();
    'search: for d in [1e-2, 3e-2, 1e-1, 3e-1, 1.0, 3.0] {
        for sign in [1.0, -1.0] {
            let u = &saddle.coords + &v * (d * sign);
            let Some(g) = map.state_from(&u, 0) else {
                continue;
            };
            if let Ok((o, _)) = solve(&mut map, &g, 1, &NewtonSettings::default()) {
                if o.stable() && !o.symmetric {
                    foci.push(o);
                    break 'search;
                }
            }
        }
    }
    assert!(
        !foci.is_empty(),
        "beta {beta}: no focus found by branch switching"
    );
    let focus = foci.remove(0);
    let m = mirror_start(&mut map, &focus).unwrap();
    let (mirror, _) = solve(&mut map, &m, 1, &NewtonSettings::default()).unwrap();
    Triple {
        saddle,
        focus,
        mirror,
    }
}

#[test]
fn saddle_and_two_foci_at_omega_4_4() {
    let mut snap = Vec::new();
    for beta in [51.0997, 45.0, 41.1] {
        let t = triple(beta);
        println!(
            "beta {beta}: saddle v = {:?} |mu| = {:?}; focus v = {:?} |mu| = {:.6}; mirror v = {:?}",
            t.saddle.section_velocities,
            t.saddle.multipliers.iter().map(|m| m.norm()).collect::<Vec<_>>(),
            t.focus.section_velocities,
            t.focus.spectral_radius(),
            t.mirror.section_velocities
        );
        assert!(
            t.saddle.symmetric && !t.saddle.stable(),
            "beta {beta}: the symmetric orbit is a saddle"
        );
        // One unstable real multiplier (a saddle of the 2-D map).
        let outside: Vec<_> = t
            .saddle
            .multipliers
            .iter()
            .filter(|m| m.norm() > 1.0)
            .collect();
        assert_eq!(outside.len(), 1, "beta {beta}: {:?}", t.saddle.multipliers);
        assert!(outside[0].im == 0.0 && outside[0].re > 1.0);
        assert!(
            !t.focus.symmetric && t.focus.stable(),
            "beta {beta}: the asymmetric orbit is a stable focus"
        );
        assert!(
            t.focus.multipliers[0].im != 0.0,
            "a focus has a complex pair"
        );
        assert!(t.mirror.stable() && !t.mirror.symmetric);
        // The mirror orbit has the focus's site-2 impacts on site 1 and vice versa.
        assert!((t.mirror.section_velocities[0] + t.focus.mirror_velocities[0]).abs() < 1e-8);
        assert!((t.mirror.mirror_velocities[0] + t.focus.section_velocities[0]).abs() < 1e-8);
        // Liouville: the map of a linear-damped 2-D flow over one forcing period T has Jacobian
        // determinant exp(-2 zeta T) whatever the contact state (the trace of A_s is -2 zeta
        // in every state), so the product of the multipliers is known in closed form; a focus
        // has |mu| = exp(-zeta T).
        let det = (-2.0 * 0.005 * std::f64::consts::TAU / 4.4f64).exp();
        let prod = t.saddle.multipliers[0] * t.saddle.multipliers[1];
        assert!(
            (prod.re - det).abs() < 1e-9 * det && prod.im.abs() < 1e-12,
            "beta {beta}: {prod} vs {det}"
        );
        assert!(
            (t.focus.spectral_radius() - det.sqrt()).abs() < 1e-9,
            "beta {beta}"
        );
        // The same multipliers (the mirror map conjugates the two).
        assert!((t.mirror.spectral_radius() - t.focus.spectral_radius()).abs() < 1e-9);
        snap.push(json!({
            "beta": beta,
            "saddle": {"v_site1": sig(t.saddle.section_velocities[0], 6), "multipliers_abs": t.saddle.multipliers.iter().map(|m| sig(m.norm(), 4)).collect::<Vec<_>>()},
            "focus": {"v_site1": sig(t.focus.section_velocities[0], 6), "v_site2": sig(t.focus.mirror_velocities[0], 6), "multiplier_abs": sig(t.focus.spectral_radius(), 4)},
            "paper": "two stable foci and one saddle (Fig. 19); velocities not printed",
        }));
    }
    insta::with_settings!({ snapshot_path => "../../golden", prepend_module_to_snapshot => false }, {
        insta::assert_json_snapshot!("sdof_fixed_points_omega_4_4", snap);
    });
}
