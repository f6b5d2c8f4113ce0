//! Property test: on random s.d.o.f. oscillators (zeta, w^2, beta, gaps) the grazing curve of
//! the non-impacting orbit, started anywhere in the search window on either side of the
//! resonance and followed up or down in beta, is the closed form beta = gap1 sqrt((1 -
//! omega^2)^2 + (2 zeta omega)^2) (the steady-state amplitude at the gap) to 1e-9 at every one
//! of at least 16 points. Cases: `VI_PROPTEST_CASES` (default 6).

use proptest::prelude::*;
use vibroimpact::model::{ModelConfig, ModelKey, ModelKind};
use vibroimpact::scene::curve::{run_curve_task, CurveTask};

fn cases() -> u32 {
    std::env::var("VI_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(6)
}

fn seed() -> proptest::test_runner::RngSeed {
    proptest::test_runner::RngSeed::Fixed(
        std::env::var("VI_PROPTEST_SEED")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(28),
    )
}

/// The grazing frequency of amplitude ratio `r = beta / gap` below (`above = false`) or above
/// the resonance: `u = omega^2` solves `u^2 - (2 - 4 zeta^2) u + 1 - r^2 = 0`.
fn grazing_omega(zeta: f64, r: f64, above: bool) -> f64 {
    let b = 1.0 - 2.0 * zeta * zeta;
    let d = (b * b - (1.0 - r * r)).sqrt();
    (if above { b + d } else { b - d }).sqrt()
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases(),
        rng_seed: seed(),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]
    #[test]
    fn the_grazing_curve_is_the_closed_form_from_any_start_in_the_window(
        zeta in 0.002..0.05f64,
        w2 in 20.0..400.0f64,
        gap1 in 0.5..2.0f64,
        gap2_extra in 0.0..1.0f64,
        r in 0.25..0.75f64,
        above in any::<bool>(),
        offset in -0.8..0.8f64,
        down in any::<bool>(),
    ) {
        let mut cfg = ModelConfig { model: ModelKind::Sdof, ..ModelConfig::default() };
        let beta0 = r * gap1;
        for (k, v) in [
            ("sdof.zeta", zeta),
            ("sdof.w2", w2),
            ("contact.gap1", gap1),
            ("contact.gap2", gap1 + gap2_extra),
            ("sdof.beta", beta0),
        ] {
            k.parse::<ModelKey>().unwrap().set_f64(&mut cfg, v).unwrap();
        }
        let w0 = grazing_omega(zeta, r, above);
        let search = 0.1 * w0;
        let start = w0 + offset * search;
        let beta1 = gap1 * if down { 0.6 * r } else { (1.3 * r).min(0.95) };
        let task: CurveTask = serde_json::from_value(serde_json::json!({
            "curve": "grazing", "param": "omega", "param2": "sdof.beta",
            "from2": beta0, "to2": beta1, "start": start, "search": search, "steps": 15
        }))
        .unwrap();
        let r = run_curve_task(&cfg, &task).unwrap();
        prop_assert!(r.curve.stopped.is_none(), "{:?}", r.curve.stopped);
        prop_assert!(r.curve.points.len() >= 16, "{} points", r.curve.points.len());
        // 1e-9: the curve's roots are closed to 4 eps in omega; the closed form evaluated here
        // is a different formula for the same amplitude.
        prop_assert!((r.located.param - w0).abs() <= 1e-9 * w0, "located {} vs {w0}", r.located.param);
        for p in &r.curve.points {
            let (w, b) = (p.param, p.param2);
            let closed = gap1 * ((1.0 - w * w).powi(2) + (2.0 * zeta * w).powi(2)).sqrt();
            prop_assert!((b - closed).abs() <= 1e-9 * b, "beta {b} vs closed form {closed} at omega {w}");
        }
        prop_assert!((r.curve.points.last().unwrap().param2 - beta1).abs() <= 1e-12 * beta1);
    }
}
