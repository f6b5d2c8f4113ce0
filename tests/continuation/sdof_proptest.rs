//! Property test: on random s.d.o.f. oscillators near the paper's (zeta, w^2, beta) whose
//! symmetric period-one branch has a symmetry breaking (established by a fine arclength run),
//! sequential continuation across it from either side at any step up to 0.05 reports it, and
//! the values agree to 1e-8. Cases: `VI_PROPTEST_CASES` (default 6, about 10 s).

use proptest::prelude::*;
use vibroimpact::continuation::{
    continue_branch, run_tree, BifurcationKind, BranchOrigin, ContinuationSettings, Param,
};
use vibroimpact::integrate::State;
use vibroimpact::model::{ModelConfig, ModelKind};
use vibroimpact::orbit::{solve, transient_guess, NewtonSettings};
use vibroimpact::poincare::{PoincareMap, SectionKind};

fn paper_symmetric_start() -> State {
    let cfg = ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    };
    let sys = cfg.build().unwrap();
    let mut m = PoincareMap::new(&sys, 4.8, SectionKind::Impact).unwrap();
    let g = transient_guess(&mut m, &State::at_rest(&sys), 3000).unwrap();
    solve(&mut m, &g, 1, &NewtonSettings::default())
        .unwrap()
        .0
        .start
}

fn seed() -> proptest::test_runner::RngSeed {
    proptest::test_runner::RngSeed::Fixed(
        std::env::var("VI_PROPTEST_SEED")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(12),
    )
}

fn cases() -> u32 {
    std::env::var("VI_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(6)
}

proptest! {
    // A fixed seed (`VI_PROPTEST_SEED` to vary it): CI must not depend on the draw. Drawn at
    // random, 40 cases found two failure modes, kept in docs/continuation.md ("Known weakness"):
    // the same symmetry breaking reported twice going up (fixed: reported once), and at
    // w^2 = 110.4, beta = 54.9, zeta = 0.0055 no asymmetric branch switched onto (open).
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, rng_seed: seed(), ..ProptestConfig::default() })]
    #[test]
    fn symmetry_breaking_is_found_from_both_sides(
        zeta in 0.003f64..0.008,
        w2 in 110.0f64..150.0,
        beta in 46.0f64..56.0,
        step_down in 0.002f64..0.05,
        step_up in 0.002f64..0.05,
    ) {
        let mut cfg = ModelConfig { model: ModelKind::Sdof, ..ModelConfig::default() };
        cfg.sdof.zeta = zeta;
        cfg.sdof.w2 = w2;
        cfg.sdof.beta = beta;
        let sys = cfg.build().unwrap();
        let mut m = PoincareMap::new(&sys, 4.8, SectionKind::Impact).unwrap();
        let o = solve(&mut m, &paper_symmetric_start(), 1, &NewtonSettings::default());
        prop_assume!(o.as_ref().is_ok_and(|(o, _)| o.symmetric));
        let start = o.unwrap().0.start;
        // Reference: fine arclength run down the symmetric branch, with switching onto the
        // asymmetric branch (whose last point starts the upward runs).
        let mut s = ContinuationSettings::new(Param::Omega, 4.8, 4.2, 0.002, SectionKind::Impact);
        s.arclength = true;
        s.switch = 1;
        let t = run_tree(&cfg, 4.8, &start, &s).unwrap();
        let refs: Vec<f64> = t.branches[0].branch.bifurcations.iter().filter(|b| b.kind == BifurcationKind::SymmetryBreaking).map(|b| b.param).collect();
        prop_assume!(refs.len() == 1);
        let w_ref = refs[0];
        let asym = t.branches.iter().find(|n| n.origin == BranchOrigin::Asymmetric);
        prop_assert!(asym.is_some(), "no asymmetric branch switched onto at {w_ref}");
        let asym = asym.unwrap();
        // A start on the asymmetric branch well below the point.
        let a0 = asym.branch.points.iter().rfind(|p| p.param < w_ref - 0.1)
            .or(asym.branch.points.last()).unwrap();
        let mut down = ContinuationSettings::new(Param::Omega, 4.8, 4.2, step_down, SectionKind::Impact);
        down.k = 1;
        let bd = continue_branch(&cfg, 4.8, &start, &down).unwrap();
        let mut up = ContinuationSettings::new(Param::Omega, a0.param, 4.8, step_up, SectionKind::Impact);
        up.k = a0.kn.0;
        let bu = continue_branch(&cfg, a0.param, a0.start.as_ref().unwrap(), &up).unwrap();
        let f = |b: &vibroimpact::continuation::Branch| b.bifurcations.iter().filter(|x| x.kind == BifurcationKind::SymmetryBreaking).map(|x| x.param).collect::<Vec<_>>();
        let (fd, fu) = (f(&bd), f(&bu));
        prop_assert!(fd.len() == 1, "down, step {step_down}: {fd:?} (ref {w_ref})");
        prop_assert!(fu.len() == 1, "up from {}, step {step_up}: {fu:?} (ref {w_ref}), stopped {:?}", a0.param, bu.stopped);
        prop_assert!((fd[0] - w_ref).abs() < 1e-8 && (fu[0] - w_ref).abs() < 1e-8, "{fd:?} {fu:?} {w_ref}");
    }
}
