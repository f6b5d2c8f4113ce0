//! Mirror symmetry of the two-sided contact: with equal gaps, `x -> -x, tau -> tau + T/2` maps
//! solutions to solutions (the force reverses sign after half a period and the contact law is
//! odd). Integrate from `(tau0, y0)` and from `(tau0 + T/2, -y0)`: the second run must be the
//! mirror image of the first, event by event (site 1 <-> 2, v -> -v, tau -> tau + T/2).
//!
//! Tolerance: both runs locate switches to round-off (~1e-14 in tau); the two runs evaluate the
//! forcing at phases that differ by T/2, so they differ by round-off that chaotic transients
//! amplify exponentially (see `HORIZON`); over tau = 4 the observed difference stays below
//! ~1e-12 relative, and 1e-9 leaves a margin for the worst random cases.

use proptest::prelude::*;
use vibroimpact::integrate::{exact::ExactIntegrator, run_until, Event, State, Time};
use vibroimpact::model::{ModelConfig, ModelKind, System};

fn run(sys: &System, omega: f64, y0: &[f64], t0: Time, horizon: f64) -> (Vec<Event>, State) {
    let n = sys.ndof();
    let mut integ = ExactIntegrator::new(sys, omega).unwrap();
    let mut st = State::new(sys, t0, &y0[..n], &y0[n..]);
    let mut ev = Vec::new();
    let end = t0.add(horizon, std::f64::consts::TAU / omega);
    run_until(&mut integ, &mut st, end, |e, _| ev.push(*e)).unwrap();
    (ev, st)
}

/// Horizon in tau. Transients of the impacting beam are strongly chaotic: a round-off difference
/// of 1e-16 grows tenfold per unit of tau (measured at omega = 10.1, from rest), so the horizon
/// is kept at tau = 4, where the amplification stays below ~1e4.
const HORIZON: f64 = 4.0;

fn check_mirror(
    cfg: ModelConfig,
    omega: f64,
    y0: Vec<f64>,
    phase_frac: f64,
) -> Result<(), TestCaseError> {
    let sys = cfg.build().unwrap();
    let tp = std::f64::consts::TAU / omega;
    let t0 = Time {
        period: 0,
        phase: phase_frac * 0.5 * tp,
    };
    let t1 = Time {
        period: 0,
        phase: t0.phase + 0.5 * tp,
    };
    let ym: Vec<f64> = y0.iter().map(|v| -v).collect();
    let (ea, sa) = run(&sys, omega, &y0, t0, HORIZON);
    let (eb, sb) = run(&sys, omega, &ym, t1, HORIZON);
    prop_assert_eq!(ea.len(), eb.len());
    for (a, b) in ea.iter().zip(&eb) {
        prop_assert_eq!(a.face, b.face.mirror());
        prop_assert_eq!(a.kind, b.kind);
        prop_assert!(
            (a.tau + 0.5 * tp - b.tau).abs() < 1e-9 * (1.0 + a.tau.abs()),
            "tau {} vs {}",
            a.tau,
            b.tau
        );
        prop_assert!(
            (a.v + b.v).abs() < 1e-9 * (1.0 + a.v.abs()),
            "v {} vs {}",
            a.v,
            b.v
        );
    }
    let scale = sa.y.amax().max(1.0);
    for i in 0..sa.y.len() {
        prop_assert!(
            (sa.y[i] + sb.y[i]).abs() < 1e-9 * scale,
            "y[{}] {} vs {}",
            i,
            sa.y[i],
            sb.y[i]
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn sdof_mirror(zeta in 0.0f64..0.1, w2 in 2.0f64..300.0, beta in 0.5f64..60.0,
                   omega in 0.3f64..10.0, gap in 0.2f64..3.0, phase in 0.0f64..1.0,
                   x0 in -3.0f64..3.0, v0 in -20.0f64..20.0) {
        let mut cfg = ModelConfig { model: ModelKind::Sdof, ..ModelConfig::default() };
        cfg.sdof.zeta = zeta;
        cfg.sdof.w2 = w2;
        cfg.sdof.beta = beta;
        cfg.contact.gap1 = Some(gap);
        cfg.contact.gap2 = Some(gap);
        check_mirror(cfg, omega, vec![x0, v0], phase)?;
    }

    #[test]
    fn beam_mirror(omega in 1.0f64..12.0, gap in 0.3f64..3.0, node in 1usize..=4, force_node in 1usize..=4,
                   phase in 0.0f64..1.0, amp in 0.0f64..5.0, seed in proptest::collection::vec(-1.0f64..1.0, 20)) {
        let mut cfg = ModelConfig::default();
        cfg.contact.gap1 = Some(gap);
        cfg.contact.gap2 = Some(gap);
        cfg.contact.node = node;
        cfg.force.place_at_node(force_node);
        let y0: Vec<f64> = seed.iter().map(|s| s * amp).collect();
        check_mirror(cfg, omega, y0, phase)?;
    }
}
