//! Continuation on the paper's s.d.o.f. oscillator (Appendix A; zeta 0.005, w^2 132.7414,
//! beta 51.0997): the symmetry breaking at 4.6215 found from both sides and at large steps.

use vibroimpact::continuation::{
    continue_branch, Bifurcation, BifurcationKind, Branch, ContinuationSettings, Param,
};
use vibroimpact::integrate::State;
use vibroimpact::model::{ModelConfig, ModelKind};
use vibroimpact::orbit::{solve, transient_guess, NewtonSettings};
use vibroimpact::poincare::{PoincareMap, SectionKind};

fn sdof() -> ModelConfig {
    ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    }
}

/// The attractor reached from rest at `omega` (impact map, long transient), solved by Newton.
fn attractor(cfg: &ModelConfig, omega: f64) -> vibroimpact::orbit::Orbit {
    let sys = cfg.build().unwrap();
    let mut m = PoincareMap::new(&sys, omega, SectionKind::Impact).unwrap();
    for transient in [3000, 10000, 30000] {
        let g = transient_guess(&mut m, &State::at_rest(&sys), transient).unwrap();
        if let Ok((o, _)) = solve(&mut m, &g, 1, &NewtonSettings::default()) {
            if o.stable() {
                return o;
            }
        }
    }
    panic!("no stable period-one orbit from rest at {omega}");
}

fn run(cfg: &ModelConfig, start: &State, from: f64, to: f64, step: f64, section: SectionKind, arclength: bool) -> Branch {
    let mut s = ContinuationSettings::new(Param::Omega, from, to, step, section);
    s.arclength = arclength;
    continue_branch(cfg, from, start, &s).unwrap()
}

fn sb(b: &Branch) -> Vec<&Bifurcation> {
    b.bifurcations
        .iter()
        .filter(|x| x.kind == BifurcationKind::SymmetryBreaking)
        .collect()
}

#[test]
fn symmetry_breaking_found_from_both_sides_at_default_and_tenfold_step() {
    let cfg = sdof();
    let focus = attractor(&cfg, 4.4);
    assert!(!focus.symmetric, "the attractor from rest at 4.4 is the asymmetric focus");
    let sym = attractor(&cfg, 4.8);
    assert!(sym.symmetric, "the attractor at 4.8 is the symmetric orbit");
    let mut found = Vec::new();
    // The CLI's default step is |to - from| / 100 = 0.004.
    for section in [SectionKind::Impact, SectionKind::Stroboscopic] {
        for step in [0.004, 0.04] {
            for arclength in [false, true] {
                for (start, from, to) in [(&focus.start, 4.4, 4.8), (&sym.start, 4.8, 4.4)] {
                    let b = run(&cfg, start, from, to, step, section, arclength);
                    let s = sb(&b);
                    println!(
                        "{section:?} step {step} arclength {arclength} from {from}: {} points, {} rejected, stopped {:?}, symmetry breaking {:?}",
                        b.points.len(),
                        b.rejected_steps,
                        b.stopped.map(|s| s.to_string()),
                        s.iter().map(|x| (x.param, x.from_asymmetric)).collect::<Vec<_>>()
                    );
                    assert_eq!(s.len(), 1, "{section:?} step {step} from {from}: {:?}", b.bifurcations);
                    found.push(s[0].param);
                }
            }
        }
    }
    let (mn, mx) = found.iter().fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    println!("symmetry breaking: min {mn:.10} max {mx:.10} spread {:.2e}", mx - mn);
    // Located to 1e-9 each (bisection tolerance), so all agree to 1e-8.
    assert!(mx - mn < 1e-8, "{found:?}");
    assert!((mn - 4.6215).abs() < 1e-4);
}
