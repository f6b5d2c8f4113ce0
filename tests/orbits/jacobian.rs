//! Analytic Jacobian of the Poincaré maps (both sections) against central finite differences,
//! as a proptest over states and parameters, for the beam and the s.d.o.f. model.
//!
//! Tolerance 1e-6 relative to max(1, |J|_max) (the required one). The reference is the Richardson
//! extrapolation of central differences at h = 1e-5 max(1, |u_j|) and h/4: truncation error
//! O(h^4 |P^(5)|), round-off ~ eps |P| / h ~ 1e-11 |P|; both sit well below 1e-6 where the map is
//! smooth (plain central differences at h = 1e-6 reached 1.8e-6 on a case with |J| ~ 1e3). The map is only C^1 at grazing (an
//! impact appearing or vanishing under the perturbation): such cases are rejected by checking
//! that the two perturbed iterates see the same sequence of contact switches.

use proptest::prelude::*;
use vibroimpact::integrate::{State, Time};
use vibroimpact::model::{ModelConfig, ModelKind};
use vibroimpact::poincare::SectionKind;

fn cases() -> u32 {
    std::env::var("VI_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(24)
}

use crate::support::map_fd;

fn check(
    cfg: ModelConfig,
    omega: f64,
    kind: SectionKind,
    start: State,
) -> Result<(), TestCaseError> {
    let sys = cfg.build().unwrap();
    let r = map_fd::jacobian_error(&sys, omega, kind, start);
    prop_assume!(r.is_ok(), "{:?}", r.err());
    let Ok((worst, scale, _)) = r else {
        unreachable!()
    };
    if std::env::var_os("VI_VERBOSE").is_some() {
        eprintln!("{kind:?} omega {omega:.3}: |J| = {scale:.3e}, max relative error {worst:.2e}");
    }
    prop_assert!(
        worst < 1e-6,
        "max relative error {worst:e} (|J| = {scale:e})"
    );
    Ok(())
}

fn state(sys_n: usize, t: f64, vals: &[f64], amp: f64) -> (Time, Vec<f64>, Vec<f64>) {
    let x = vals[..sys_n].iter().map(|v| v * amp).collect();
    let v = vals[sys_n..2 * sys_n]
        .iter()
        .map(|v| v * amp * 5.0)
        .collect();
    (
        Time {
            period: 0,
            phase: t,
        },
        x,
        v,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn sdof_jacobian(zeta in 0.0f64..0.1, w2 in 5.0f64..300.0, beta in 2.0f64..60.0, omega in 0.5f64..8.0,
                     phase in 0.0f64..1.0, vals in proptest::collection::vec(-1.0f64..1.0, 2), amp in 0.0f64..3.0,
                     strobe in proptest::bool::ANY) {
        let mut cfg = ModelConfig { model: ModelKind::Sdof, ..ModelConfig::default() };
        cfg.sdof.zeta = zeta;
        cfg.sdof.w2 = w2;
        cfg.sdof.beta = beta;
        let sys = cfg.build().unwrap();
        let tp = std::f64::consts::TAU / omega;
        let (t, x, v) = state(1, phase * tp, &vals, amp);
        let kind = if strobe { SectionKind::Stroboscopic } else { SectionKind::Impact };
        check(cfg, omega, kind, State::new(&sys, t, &x, &v))?;
    }

    #[test]
    fn beam_jacobian(omega in 3.0f64..11.0, node in 2usize..=4, force_node in 1usize..=4, phase in 0.0f64..1.0,
                     vals in proptest::collection::vec(-1.0f64..1.0, 20), amp in 0.0f64..2.0, strobe in proptest::bool::ANY,
                     damp in 0.5f64..3.0) {
        let mut cfg = ModelConfig::default();
        cfg.contact.node = node;
        cfg.force.place_at_node(force_node);
        cfg.beam.c_m *= damp;
        cfg.beam.c_k *= damp;
        let sys = cfg.build().unwrap();
        let tp = std::f64::consts::TAU / omega;
        let (t, x, v) = state(10, phase * tp, &vals, amp);
        let kind = if strobe { SectionKind::Stroboscopic } else { SectionKind::Impact };
        check(cfg, omega, kind, State::new(&sys, t, &x, &v))?;
    }
}
