//! Analytic Jacobian of the Poincaré maps (both sections) against central finite differences,
//! as a proptest over states and parameters, for the beam and the s.d.o.f. model.
//!
//! Tolerance 1e-6 relative to max(1, |J|_max) (the issue's). The reference is the Richardson
//! extrapolation of central differences at h = 1e-5 max(1, |u_j|) and h/4: truncation error
//! O(h^4 |P^(5)|), round-off ~ eps |P| / h ~ 1e-11 |P|; both sit well below 1e-6 where the map is
//! smooth (plain central differences at h = 1e-6 reached 1.8e-6 on a case with |J| ~ 1e3). The map is only C^1 at grazing (an
//! impact appearing or vanishing under the perturbation): such cases are rejected by checking
//! that the two perturbed iterates see the same sequence of contact switches.

use nalgebra::DVector;
use proptest::prelude::*;
use vibroimpact::integrate::{EventKind, State, Time};
use vibroimpact::model::{ModelConfig, ModelKind};
use vibroimpact::poincare::{PoincareMap, SectionKind};

fn cases() -> u32 {
    std::env::var("VI_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(24)
}

/// The switch signature of one map application: (site, kind) of every contact switch.
type Signature = Vec<(u8, EventKind)>;

/// `P(u)` as coordinates (absolute time in the first slot for Sigma) and its switch signature.
fn apply(map: &mut PoincareMap, u: &DVector<f64>) -> Option<(DVector<f64>, Signature)> {
    let mut st = map.state_from(u, 0)?;
    let mut sig = Vec::new();
    map.iterate(&mut st, 1, false, |e| sig.push((e.site, e.kind)))
        .ok()?;
    let mut c = map.coords(&st);
    if map.kind() == SectionKind::Impact {
        c[0] = st.time.tau(map.period());
    }
    Some((c, sig))
}

fn check(
    cfg: ModelConfig,
    omega: f64,
    kind: SectionKind,
    start: State,
) -> Result<(), TestCaseError> {
    let sys = cfg.build().unwrap();
    let mut map = PoincareMap::new(&sys, omega, kind).unwrap();
    map.max_periods = 50;
    let mut st = start;
    prop_assume!(
        map.to_section(&mut st).is_ok(),
        "no impact within 50 periods"
    );
    let u = map.coords(&st);
    let mut s0 = map.state_from(&u, st.time.period).unwrap();
    let it = map.iterate(&mut s0, 1, true, |_| {});
    prop_assume!(matches!(it, Ok(Some(_))), "no return to the section");
    let Ok(Some(j)) = it else { unreachable!() };
    let j = j.jacobian;
    let u0 = {
        let mut u0 = u.clone();
        if kind == SectionKind::Impact {
            // Keep the phase in [0, T) and the period index 0 for the perturbed states.
            u0[0] = st.time.phase;
        }
        u0
    };
    let a0 = apply(&mut map, &u0);
    prop_assume!(a0.is_some());
    let Some((_, sig0)) = a0 else { unreachable!() };
    let scale = j.amax().max(1.0);
    let mut worst: f64 = 0.0;
    for c in 0..u0.len() {
        // Central differences at h and h/4, combined by Richardson extrapolation (error
        // O(h^4)); a large gap between the two signals a point too close to non-smoothness.
        let mut cols = Vec::new();
        for h in [1e-5 * u0[c].abs().max(1.0), 0.25e-5 * u0[c].abs().max(1.0)] {
            let (mut up, mut um) = (u0.clone(), u0.clone());
            up[c] += h;
            um[c] -= h;
            let (ap, am) = (apply(&mut map, &up), apply(&mut map, &um));
            prop_assume!(
                ap.is_some() && am.is_some(),
                "a perturbed point leaves the section"
            );
            let (Some((fp, sp)), Some((fm, sm))) = (ap, am) else {
                unreachable!()
            };
            prop_assume!(sp == sig0 && sm == sig0, "grazing within the perturbation");
            cols.push((fp - fm) / (2.0 * h));
        }
        let rich = (&cols[1] * 16.0 - &cols[0]) / 15.0;
        prop_assume!(
            (&cols[1] - &cols[0]).amax() < 1e-3 * scale,
            "finite differences not converged"
        );
        let err = (&rich - j.column(c)).amax() / scale;
        worst = worst.max(err);
    }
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
