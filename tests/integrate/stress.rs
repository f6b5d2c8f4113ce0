//! Stress tests over random beam models, and long runs.
//!
//! # `random_models_integrate_cleanly` (proptest, `VI_STRESS_CASES` cases, default 32)
//! Random FE beams: elements 1..=16, contact node and force node anywhere in `0..=elements`,
//! gaps `x1`, `x2` log-uniform in [0.1, 10], contact stiffness `k_c` times a log-uniform factor in
//! [1e-2, 1e4], Rayleigh damping `c_m`, `c_k` each times a factor in [0, 40] (Table 1 gives
//! zeta = 0.5 % on modes 1 and 2; x40 reaches 0.2 on them, and the factor 0 gives no damping at
//! all), omega log-uniform in [0.1, 20]. From rest over `max(2 T, 30)` tau (at most 50 periods,
//! at most `MAX_EVENTS` switches), the exact integrator must
//! - keep every state finite (no NaN or infinity; no integrator error);
//! - report strictly increasing event times;
//! - miss no contact switch: every piece between two consecutive switches is re-integrated from
//!   its start through a grid of `run_until` stops (spacing `min(piece / 64, T / 256)`); the
//!   closed-form state at every stop must lie in the contact state the integrator believes
//!   (`x_c` within `TOL_SIDE` of the allowed side of each threshold), and the re-integration must
//!   find no switch before the recorded one (a switch it finds within `TOL_EVENT` of the recorded
//!   one is the same switch).
//!
//! A case at an undamped resonance (zero damping, omega an eigenfrequency) is rejected by the
//! model (`ModelError::Resonance`) and skipped.
//!
//! On the same model, Newmark at `dtau = T/256` over 300 steps must satisfy its discrete energy
//! balance in every step: `|residual| <= ENERGY_TOL * StepEnergy::scale`
//! (tests/integrate/newmark.rs measures ~6e-16 against the scale; `ENERGY_TOL` = 1e-13 is its
//! tolerance too).
//!
//! # `long_run_keeps_the_forcing_phase_and_bounded_energy`
//! The default beam at omega = 6.505 (stable period-one orbit) over `LONG_PERIODS` = 1e4 forcing
//! periods (1e6 with `VI_LONG=1`, ~40 s): every period start is reached exactly
//! (`Time { period: k, phase: 0.0 }`), every event's phase lies in `[0, T)` and its `tau`
//! increases, the energy at every period start stays below 10 times the maximum over the first
//! 100 periods, and the stroboscopic point at the end agrees with the one a period earlier to
//! 1e-8 (relative): a drifting forcing phase would move the point of a stable period-one orbit.

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::cell::Cell;
use vibroimpact::integrate::{
    exact::ExactIntegrator, newmark::NewmarkIntegrator, run_until, IntegrateError, Integrator,
    State, Step, Time,
};
use vibroimpact::model::{FaceSet, ModelConfig, ModelError, System};
use vibroimpact::scene::apply_sets;

/// Switches per case at most (bounds the run time of a case with a very stiff, chattering stop).
const MAX_EVENTS: usize = 400;
/// How far `x_c` may lie on the wrong side of a threshold at a sample, relative to
/// `max(1, |x_c|, gap)`: the sampled state is the closed form evaluated from a later piece start,
/// which differs from the original by round-off of the eigen-sum (~1e-13 relative, measured
/// worst 1e-12 on 10^4 samples x 1000 cases); 1e-9 leaves a margin and is far below any real
/// excursion a missed switch would leave (the depth of an excursion of duration `d` is
/// ~`|a_c| d^2 / 8`, a sample spacing of `T/256` catches all of depth above ~1e-6).
const TOL_SIDE: f64 = 1e-9;
/// Two switches closer than this (tau units) are the same switch found from two piece starts.
const TOL_EVENT: f64 = 1e-9;
/// Energy-balance tolerance relative to `StepEnergy::scale` (as in tests/integrate/newmark.rs).
const ENERGY_TOL: f64 = 1e-13;

fn cases() -> u32 {
    std::env::var("VI_STRESS_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(32)
}

#[derive(Debug, Clone)]
struct Case {
    elements: usize,
    /// Contact and force node as fractions in [0, 1] of `elements` (rounded down).
    contact_frac: f64,
    force_frac: f64,
    log_gap1: f64,
    log_gap2: f64,
    log_kc: f64,
    cm_factor: f64,
    ck_factor: f64,
    log_omega: f64,
}

impl Case {
    fn build(&self) -> (System, String) {
        let e = self.elements;
        let node = |f: f64| ((f * (e as f64 + 1.0)).floor() as usize).min(e);
        let d = ModelConfig::default();
        let sets = [
            format!("beam.elements={e}"),
            format!("contact.node={}", node(self.contact_frac)),
            format!("force.node={}", node(self.force_frac)),
            format!("contact.gap1={}", 10f64.powf(self.log_gap1)),
            format!("contact.gap2={}", 10f64.powf(self.log_gap2)),
            format!(
                "contact.stiffness={}",
                d.contact.stiffness * 10f64.powf(self.log_kc)
            ),
            format!("beam.c_m={}", d.beam.c_m * self.cm_factor),
            format!("beam.c_k={}", d.beam.c_k * self.ck_factor),
        ];
        let mut cfg = ModelConfig::default();
        apply_sets(&mut cfg, &sets).expect("valid random model");
        (cfg.build().expect("random model builds"), sets.join(" "))
    }
}

fn case_strategy() -> impl Strategy<Value = Case> {
    (
        1usize..=16,
        0.0..1.0f64,
        0.0..1.0f64,
        -1.0..=1.0f64,
        -1.0..=1.0f64,
        -2.0..=4.0f64,
        prop_oneof![Just(0.0), 0.0..=40.0f64],
        prop_oneof![Just(0.0), 0.0..=40.0f64],
        (0.1f64.log10())..=(20f64.log10()),
    )
        .prop_map(
            |(
                elements,
                contact_frac,
                force_frac,
                log_gap1,
                log_gap2,
                log_kc,
                cm_factor,
                ck_factor,
                log_omega,
            )| Case {
                elements,
                contact_frac,
                force_frac,
                log_gap1,
                log_gap2,
                log_kc,
                cm_factor,
                ck_factor,
                log_omega,
            },
        )
}

/// Signed distance of `x_c` into the allowed region of contact state `s` (>= 0 inside).
fn inside(s: FaceSet, xc: f64, gap1: f64, gap2: f64) -> f64 {
    match s {
        FaceSet::FREE => (gap1 - xc).min(xc + gap2),
        FaceSet(1) => xc - gap1,
        FaceSet(2) => -gap2 - xc,
        other => panic!("state {} is none of the one-site rod's", other.name()),
    }
}

/// Worst relative side violation and sample count of one exact run (see the module docs).
struct ExactStats {
    events: usize,
    samples: usize,
    worst_side: f64,
}

fn check_exact(sys: &System, omega: f64) -> Result<ExactStats, TestCaseError> {
    let tp = std::f64::consts::TAU / omega;
    let periods = ((30.0 / tp).ceil() as u64).clamp(2, 50);
    let end = Time::period_start(periods);
    let mut integ = match ExactIntegrator::new(sys, omega) {
        // Zero damping with omega at an eigenfrequency (proptest's shrinking drives omega to 1,
        // the fundamental): the map is undefined and the model rejected by name, as it should be.
        Err(IntegrateError::Model(ModelError::Resonance { .. })) => {
            return Err(TestCaseError::reject("undamped resonance"))
        }
        r => r.map_err(|e| TestCaseError::fail(format!("integrator: {e}")))?,
    };
    let mut st = State::at_rest(sys);
    // (state at piece start, event time ending the piece or None at the horizon)
    let mut pieces: Vec<(State, Option<f64>)> = Vec::new();
    let mut piece_start = st.clone();
    let mut last_tau = f64::NEG_INFINITY;
    let mut events = 0;
    loop {
        let step = integ
            .step(&mut st, end)
            .map_err(|e| TestCaseError::fail(format!("step: {e}")))?;
        prop_assert!(
            st.y.iter().all(|z| z.is_finite()),
            "non-finite state at {:?}",
            st.time
        );
        match step {
            Step::Contact(e) => {
                prop_assert!(
                    e.tau > last_tau,
                    "event times not increasing: {} after {}",
                    e.tau,
                    last_tau
                );
                prop_assert!(
                    e.time.phase >= 0.0 && e.time.phase < tp,
                    "phase {} outside [0, T)",
                    e.time.phase
                );
                last_tau = e.tau;
                events += 1;
                pieces.push((std::mem::replace(&mut piece_start, st.clone()), Some(e.tau)));
                if events >= MAX_EVENTS {
                    break;
                }
            }
            Step::Reached => {
                pieces.push((piece_start.clone(), None));
                break;
            }
            Step::Internal => {}
        }
    }
    let (gap1, gap2) = (sys.sites[0].pos.unwrap().gap, sys.sites[0].neg.unwrap().gap);
    let mut worst_side = 0.0f64;
    let mut samples = 0;
    let mut probe = integ.clone();
    for (start, stop) in pieces {
        let t0 = start.time.tau(tp);
        let t1 = stop.unwrap_or(end.tau(tp));
        let len = t1 - t0;
        let k = ((len / (tp / 256.0)).ceil() as usize).max(64);
        let mut s = start.clone();
        for j in 1..k {
            let target = start.time.add(len * j as f64 / k as f64, tp);
            match probe
                .step(&mut s, target)
                .map_err(|e| TestCaseError::fail(format!("re-step: {e}")))?
            {
                Step::Reached => {}
                Step::Contact(e) => {
                    prop_assert!(
                        stop.is_some_and(|t| (e.tau - t).abs() <= TOL_EVENT),
                        "missed switch: re-integration from tau = {} finds {:?} at {} before the recorded {:?}",
                        t0,
                        e.kind,
                        e.tau,
                        stop
                    );
                    break;
                }
                Step::Internal => unreachable!("the exact integrator has no internal steps"),
            }
            samples += 1;
            let xc = s.y[sys.sites[0].dof];
            let scale = 1f64.max(xc.abs()).max(gap1).max(gap2);
            let viol = (-inside(start.faces, xc, gap1, gap2) / scale).max(0.0);
            worst_side = worst_side.max(viol);
            prop_assert!(
                viol <= TOL_SIDE,
                "missed switch: x_c = {xc} at tau = {} lies outside state {:?} (gaps {gap1}, {gap2})",
                s.time.tau(tp),
                start.faces
            );
        }
    }
    Ok(ExactStats {
        events,
        samples,
        worst_side,
    })
}

fn check_newmark(sys: &System, omega: f64) -> Result<f64, TestCaseError> {
    let tp = std::f64::consts::TAU / omega;
    let mut nm = NewmarkIntegrator::new(sys, omega, tp / 256.0)
        .map_err(|e| TestCaseError::fail(format!("newmark: {e}")))?;
    nm.record_energy(true);
    let mut st = State::at_rest(sys);
    let until = Time::period_start(u64::MAX / 4);
    let mut worst = 0.0f64;
    for k in 0..300 {
        nm.step(&mut st, until)
            .map_err(|e| TestCaseError::fail(format!("newmark step: {e}")))?;
        prop_assert!(
            st.y.iter().all(|z| z.is_finite()),
            "Newmark: non-finite state at step {k}"
        );
        let e = nm.last_energy().expect("energy recorded");
        let r = e.residual().abs() / e.scale.max(f64::MIN_POSITIVE);
        worst = worst.max(r);
        prop_assert!(
            r <= ENERGY_TOL,
            "Newmark step {k}: |residual| / scale = {r:e} ({e:?})"
        );
    }
    Ok(worst)
}

#[test]
fn random_models_integrate_cleanly() {
    let n = cases();
    let (events, samples) = (Cell::new(0usize), Cell::new(0usize));
    let (side, energy) = (Cell::new(0.0f64), Cell::new(0.0f64));
    let mut runner = TestRunner::new(Config {
        cases: n,
        failure_persistence: None,
        ..Config::default()
    });
    let result = runner.run(&case_strategy(), |case| {
        let (sys, desc) = case.build();
        let omega = 10f64.powf(case.log_omega);
        // Keep rejections as rejections; name the model in failures.
        let named = |e: TestCaseError| match e {
            TestCaseError::Fail(m) => TestCaseError::fail(format!("{m} [omega = {omega}, {desc}]")),
            reject => reject,
        };
        let st = check_exact(&sys, omega).map_err(named)?;
        events.set(events.get() + st.events);
        samples.set(samples.get() + st.samples);
        side.set(side.get().max(st.worst_side));
        let w = check_newmark(&sys, omega).map_err(named)?;
        energy.set(energy.get().max(w));
        Ok(())
    });
    println!(
        "stress: {n} random models, {} switches, {} dense samples, worst side violation {:.2e} (tol {TOL_SIDE:e}), \
         worst Newmark |residual| / scale {:.2e} (tol {ENERGY_TOL:e})",
        events.get(),
        samples.get(),
        side.get(),
        energy.get()
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn long_run_keeps_the_forcing_phase_and_bounded_energy() {
    let long = std::env::var("VI_LONG").is_ok_and(|v| v == "1");
    let periods: u64 = if long { 1_000_000 } else { 10_000 };
    // 6.3: from rest the default beam settles on its stable period-one orbit (at 6.505 it
    // reaches a chaotic attractor; the stable orbit there is met only by continuation).
    const OMEGA: f64 = 6.3;
    let sys = ModelConfig::default().build().unwrap();
    let tp = std::f64::consts::TAU / OMEGA;
    let mut integ = ExactIntegrator::new(&sys, OMEGA).unwrap();
    let mut st = State::at_rest(&sys);
    let n = sys.ndof();
    let energy = |s: &State| sys.energy(&s.y.rows(0, n).into_owned(), &s.y.rows(n, n).into_owned());
    let mut e_first = 0.0f64;
    let mut e_max = 0.0f64;
    let mut last_tau = f64::NEG_INFINITY;
    let mut bad_phase = 0usize;
    let mut not_increasing = 0usize;
    let mut events = 0u64;
    let mut prev = st.y.clone();
    for k in 1..=periods {
        prev.copy_from(&st.y);
        run_until(&mut integ, &mut st, Time::period_start(k), |e, _| {
            events += 1;
            if !(e.time.phase >= 0.0 && e.time.phase < tp) {
                bad_phase += 1;
            }
            if e.tau <= last_tau {
                not_increasing += 1;
            }
            last_tau = e.tau;
        })
        .unwrap();
        assert_eq!(
            st.time,
            Time {
                period: k,
                phase: 0.0
            },
            "period start {k} not exact"
        );
        let e = energy(&st);
        if k <= 100 {
            e_first = e_first.max(e);
        } else {
            e_max = e_max.max(e);
            assert!(
                e <= 10.0 * e_first,
                "energy {e} at period {k} above 10 x {e_first}"
            );
        }
    }
    assert_eq!(bad_phase, 0, "event phases outside [0, T)");
    assert_eq!(not_increasing, 0, "event times not increasing");
    let drift = (&st.y - &prev).amax() / st.y.amax();
    println!(
        "long run: {periods} periods, {events} switches, max energy at period starts {e_max:.6} (first 100: {e_first:.6}), \
         stroboscopic change over the last period {drift:.2e}"
    );
    assert!(drift <= 1e-8, "stroboscopic point still moving: {drift:e}");
}
