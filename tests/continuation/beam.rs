//! The default beam's cyclic fold (6.5112) and 1 -> 2 impact-count change (6.5085) followed
//! in `contact.gap1` as the gap at site 1 grows through wear (two-parameter curves).

use vibroimpact::continuation::{
    continue_branch, run_curve, BifurcationKind, ContinuationSettings, CurveKind, CurveSettings,
    Param,
};
use vibroimpact::integrate::State;
use vibroimpact::model::ModelConfig;
use vibroimpact::orbit::{solve, transient_guess, NewtonSettings};
use vibroimpact::poincare::{PoincareMap, SectionKind};

#[test]
fn fold_and_impact_count_change_curves_in_gap1() {
    let cfg = ModelConfig::default();
    let sys = cfg.build().unwrap();
    let mut smap = PoincareMap::new(&sys, 6.0, SectionKind::Stroboscopic).unwrap();
    let g = transient_guess(&mut smap, &State::at_rest(&sys), 600).unwrap();
    let (o, _) = solve(&mut smap, &g, 1, &NewtonSettings::default()).unwrap();
    let mut s = ContinuationSettings::new(Param::Omega, 6.0, 6.6, 0.004, SectionKind::Stroboscopic);
    s.arclength = true;
    let b = continue_branch(&cfg, 6.0, &o.start, &s).unwrap();
    let find = |k: BifurcationKind| b.bifurcations.iter().find(|x| x.kind == k).unwrap().clone();
    let fold = find(BifurcationKind::CyclicFold);
    let change = find(BifurcationKind::ImpactCountChange);
    println!(
        "located: fold {:.9}, impact-count change {:.9}",
        fold.param, change.param
    );
    for (kind, at) in [(CurveKind::Fold, &fold), (CurveKind::Grazing, &change)] {
        let cs = CurveSettings {
            kind,
            param2: Param::parse("contact.gap1").unwrap(),
            from2: 1.0,
            to2: 1.1,
            step2: 0.02,
            section: SectionKind::Stroboscopic,
            ..CurveSettings::default()
        };
        let c = run_curve(&cfg, 6.0, at.point.as_ref().unwrap(), &cs).unwrap();
        println!("{}", serde_json::to_string(&serde_json::json!({
            "kind": c.kind, "param": c.param, "param2": c.param2,
            "points": c.points.iter().map(|p| serde_json::json!({"param": p.param, "param2": p.param2, "stable_side": p.stable_side, "rho": vibroimpact::continuation::spectral_radius(&p.multipliers)})).collect::<Vec<_>>(),
            "events": c.events, "stopped": c.stopped})).unwrap());
        assert!(c.stopped.is_none(), "{kind:?}: {:?}", c.stopped);
        assert!((c.points.last().unwrap().param2 - 1.1).abs() < 1e-12);
        // The curve starts at the one-parameter location (bisection to 1e-9 in omega).
        let d = (c.points[0].param - at.param).abs();
        println!(
            "{kind:?}: curve start {:.10} vs located {:.10}: {d:.2e}",
            c.points[0].param, at.param
        );
        assert!(d < 1e-8, "{d}");
        // And moves continuously (no step of the curve jumps by more than 0.05 in omega).
        assert!(c
            .points
            .windows(2)
            .all(|w| (w[1].param - w[0].param).abs() < 0.05));
    }
}
