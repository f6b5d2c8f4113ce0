//! Newmark average-acceleration integrator (`src/integrate/newmark.rs`) against the exact one,
//! and its discrete energy balance.
//!
//! # (a) Second-order convergence of the contact-switch times
//! `beam_switch_times_converge_at_second_order` (default beam, omega = 6.505, 8 periods) and
//! `sdof_switch_times_converge_at_second_order` (s.d.o.f. of Appendix A, omega = 4.4, 5 periods):
//! from rest, Newmark with `dtau = T/64 ... T/1024` (`T = 2 pi / omega`) against
//! [`ExactIntegrator`]. The switches are matched one-to-one in (site, kind) (Newmark is run one
//! period longer so that a switch just past the horizon is not lost), the maximum switch-time
//! error per `dtau` is tabulated with the observed order `log2(e_h / e_{h/2})`, and the order of
//! the two finest refinements must lie in [1.8, 2.2].
//!
//! Why 2: within a contact state the scheme is the trapezoidal rule, second order, with an
//! `O(h^2)` global error; the step that would cross a threshold is replaced by the step of length
//! `theta h` that ends on it (the root of the scheme's own `x_c(theta h)`, to round-off), so
//! locating the switch adds no first-order error, and restarting from the switch state is
//! consistent (the contact force is continuous there). A switch-time error is the `O(h^2)` state
//! error divided by the contact-node velocity.
//!
//! The coarsest level T/64 is outside the asymptotic range on both models and its switch
//! sequence is not required to match (it is printed): on the beam (h = 0.015, the upper modes
//! excited by the impacts have `omega_j h` of 1 to 6) Newmark misses the shallow site-2 contact at
//! tau = 4.44; on the s.d.o.f. it misses the near-grazing release / re-impact at tau = 3.48 / 3.58
//! (|v| = 2.4). From T/128 on the sequences must match. Over longer s.d.o.f. horizons that
//! near-grazing pair makes the later switch times sensitive (at 8 periods the order is still 1.7
//! to 1.9 at T/512 to T/1024), hence 5 periods there.
//!
//! # (b) Discrete energy balance of every step
//! `every_newmark_step_satisfies_the_discrete_energy_balance`: a proptest (64 cases) over random
//! models (s.d.o.f.: zeta in [0, 0.2], w2 in [2, 500], beta in [0.5, 60], set through
//! `scene::apply_set`; beam: c_m and c_k scaled by random factors in [0, 5], contact stiffness
//! scaled by [1e-2, 1e2]), random omega in [0.5, 12], random dtau in `T [5e-4, 0.13]`, random
//! initial state (log-uniform amplitudes); in every one of `ENERGY_STEPS` steps (steps cut at a
//! switch included) `StepEnergy::residual()` must be round-off: see `ENERGY_TOL` for the
//! tolerance and the magnitude it is relative to.

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::cell::{Cell, RefCell};
use vibroimpact::integrate::{
    exact::ExactIntegrator, newmark::NewmarkIntegrator, run_until, Event, Integrator, State, Step,
    Time,
};
use vibroimpact::model::{ModelConfig, ModelKind, System};
use vibroimpact::scene::apply_set;

/// Steps per forcing period of the convergence levels.
const LEVELS: [u32; 5] = [64, 128, 256, 512, 1024];
/// Levels (indices into `LEVELS`) whose switch sequence may differ from the exact one.
const PRE_ASYMPTOTIC: usize = 1;
/// Accepted range of the observed order on the two finest refinements.
const ORDER_RANGE: (f64, f64) = (1.8, 2.2);

/// Steps per proptest case.
const ENERGY_STEPS: usize = 200;
/// Cases of the energy proptest.
const ENERGY_CASES: u32 = 64;
/// Energy-balance tolerance, relative to the round-off magnitude `roundoff_magnitude` of the
/// step.
///
/// In exact arithmetic the residual `after - before - work + dissipation` of a Newmark step is
/// zero (the trapezoidal identity; within one contact state the contact spring is part of `K_s`
/// and its pre-load `g_s` of the contact energy). In floating point it is the round-off of the
/// energy sums (`v^T M v`, `x^T K x`, `dx . f`, `vbar^T C vbar`, each a few ulps of the sum of
/// the magnitudes of its terms) plus the round-off of the stored state entering the identity:
/// `x_{n+1} = x_n + D` is rounded to `eps |x|` while `v_{n+1}` was formed from the unrounded `D`,
/// which leaves `eps |x| (|K x| + |f| + |g_s|)` in the balance. `StepEnergy::scale` used to be
/// only the sum of `|before|, |after|, |work|, |dissipation|`, and with a large force and a small
/// state `residual / scale` grew without bound (`sdof.beta = 60`, `x0 = 1e-5`, `dtau = 1e-6`
/// gave ~3e-11 = 1e5 eps); it now includes the state terms below (src/integrate/newmark.rs), and
/// `energy_balance_with_large_force_and_small_state` prints both ratios. The tolerance is taken
/// relative to
/// `roundoff_magnitude` = `scale` + `|x|^T (|K_s| |x| + |f|)` + `|v|^T |M| |v|` +
/// `k_c (gap1 + gap2) |x_c|` at both ends of the step. Measured over 4 x 20000 random cases of
/// this proptest (1.6e7 steps, 1.4e6 of them cut at a switch): max `|residual| / magnitude` =
/// 1.15e-15 (5.2 eps); against the old `StepEnergy::scale` the same runs reached 1.8e-13. Tolerance:
/// ~100 times the measured maximum.
const ENERGY_TOL: f64 = 1e-13;

fn events<I: Integrator>(integ: &mut I, sys: &System, periods: u64) -> Vec<Event> {
    let mut state = State::at_rest(sys);
    let mut ev = Vec::new();
    run_until(integ, &mut state, Time::period_start(periods), |e, _| {
        ev.push(*e)
    })
    .expect("integration");
    ev
}

/// One convergence level: the max switch-time error, or where the sequence first differs.
enum Level {
    Matched { err: f64, at: usize },
    Differs { first: usize },
}

/// Prints the convergence table of Newmark's switch times against the exact ones and returns
/// the levels.
fn switch_time_convergence(name: &str, sys: &System, omega: f64, periods: u64) -> Vec<Level> {
    let t = std::f64::consts::TAU / omega;
    let reference = events(
        &mut ExactIntegrator::new(sys, omega).expect("exact"),
        sys,
        periods,
    );
    assert!(
        reference.len() >= 10,
        "{name}: too few contact switches ({}) to measure anything",
        reference.len()
    );
    println!(
        "{name}, omega = {omega}, {periods} periods from rest, {} switches",
        reference.len()
    );
    println!(
        "{:>8} {:>11} {:>12} {:>7} {:>7}",
        "dtau", "dtau value", "max|err tau|", "switch", "order"
    );
    let mut levels: Vec<Level> = Vec::new();
    for &n in &LEVELS {
        let h = t / n as f64;
        // One period more than the reference, then the first `reference.len()` switches.
        let mut got = events(
            &mut NewmarkIntegrator::new(sys, omega, h).expect("newmark"),
            sys,
            periods + 1,
        );
        got.truncate(reference.len());
        let first_diff = (0..reference.len()).find(|&i| {
            got.get(i)
                .is_none_or(|a| (a.face, a.kind) != (reference[i].face, reference[i].kind))
        });
        let errs: Vec<f64> = got
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a.tau - b.tau).abs())
            .collect();
        let level = match first_diff {
            None => {
                let (at, err) = errs
                    .iter()
                    .copied()
                    .enumerate()
                    .fold((0, 0.0), |m, (i, e)| if e > m.1 { (i, e) } else { m });
                Level::Matched { err, at }
            }
            Some(first) => Level::Differs { first },
        };
        match (&level, levels.last()) {
            (Level::Matched { err, at }, prev) => {
                let order = match prev {
                    Some(Level::Matched { err: e0, .. }) => format!("{:.3}", (e0 / err).log2()),
                    _ => "-".into(),
                };
                println!("{:>8} {h:>11.4e} {err:>12.4e} {at:>7} {order:>7}", format!("T/{n}"));
            }
            (Level::Differs { first }, _) => println!(
                "{:>8} {h:>11.4e} {:>12} {:>7} {:>7}   switch sequence differs from switch {first} on",
                format!("T/{n}"),
                "-",
                "-",
                "-"
            ),
        }
        levels.push(level);
    }
    levels
}

fn assert_second_order(name: &str, levels: &[Level]) {
    let errs: Vec<f64> = levels
        .iter()
        .enumerate()
        .map(|(k, l)| match l {
            Level::Matched { err, .. } => *err,
            Level::Differs { first, .. } => {
                assert!(
                    k < PRE_ASYMPTOTIC,
                    "{name}: dtau = T/{}: switch sequence differs from switch {first} on",
                    LEVELS[k]
                );
                f64::NAN
            }
        })
        .collect();
    // The two finest refinements (T/256 -> T/512 -> T/1024) are in the asymptotic range.
    for k in errs.len() - 2..errs.len() {
        let p = (errs[k - 1] / errs[k]).log2();
        assert!(
            (ORDER_RANGE.0..=ORDER_RANGE.1).contains(&p),
            "{name}: observed order {p:.3} between T/{} and T/{} outside {ORDER_RANGE:?} (errors {errs:?})",
            LEVELS[k - 1],
            LEVELS[k]
        );
    }
}

#[test]
fn beam_switch_times_converge_at_second_order() {
    let sys = ModelConfig::default().build().expect("default beam");
    let levels = switch_time_convergence("default beam", &sys, 6.505, 8);
    assert_second_order("default beam", &levels);
}

#[test]
fn sdof_switch_times_converge_at_second_order() {
    let cfg = ModelConfig {
        model: ModelKind::Sdof,
        ..Default::default()
    };
    let sys = cfg.build().expect("s.d.o.f.");
    let levels = switch_time_convergence("s.d.o.f.", &sys, 4.4, 5);
    assert_second_order("s.d.o.f.", &levels);
}

/// A random model of the energy proptest.
#[derive(Debug, Clone)]
enum Model {
    Sdof {
        zeta: f64,
        w2: f64,
        beta: f64,
    },
    Beam {
        cm_factor: f64,
        ck_factor: f64,
        kc_factor: f64,
    },
}

impl Model {
    fn build(&self) -> System {
        let mut cfg = ModelConfig::default();
        match *self {
            Model::Sdof { zeta, w2, beta } => {
                apply_set(&mut cfg, "model=sdof").expect("model=sdof");
                apply_set(&mut cfg, &format!("sdof.zeta={zeta}")).expect("sdof.zeta");
                apply_set(&mut cfg, &format!("sdof.w2={w2}")).expect("sdof.w2");
                apply_set(&mut cfg, &format!("sdof.beta={beta}")).expect("sdof.beta");
            }
            Model::Beam {
                cm_factor,
                ck_factor,
                kc_factor,
            } => {
                cfg.beam.c_m *= cm_factor;
                cfg.beam.c_k *= ck_factor;
                cfg.contact.stiffness *= kc_factor;
            }
        }
        cfg.build().expect("random model")
    }
}

fn model_strategy() -> impl Strategy<Value = Model> {
    prop_oneof![
        (0.0..=0.2f64, 2.0..=500.0f64, 0.5..=60.0f64).prop_map(|(zeta, w2, beta)| Model::Sdof {
            zeta,
            w2,
            beta
        }),
        (0.0..=5.0f64, 0.0..=5.0f64, -2.0..=2.0f64).prop_map(|(cm_factor, ck_factor, lg)| {
            Model::Beam {
                cm_factor,
                ck_factor,
                kc_factor: 10f64.powf(lg),
            }
        }),
    ]
}

#[derive(Debug, Clone)]
struct Case {
    model: Model,
    omega: f64,
    /// dtau = T 10^log_frac.
    log_frac: f64,
    /// Initial x_i = unit[i] 10^log_amp_x, v_i = unit[10 + i] 10^log_amp_v (the first ndof).
    unit: Vec<f64>,
    log_amp_x: f64,
    log_amp_v: f64,
}

fn case_strategy() -> impl Strategy<Value = Case> {
    (
        model_strategy(),
        0.5..=12.0f64,
        -3.3..=-0.9f64,
        prop::collection::vec(-1.0..=1.0f64, 20),
        -3.0..=0.5f64,
        -3.0..=1.3f64,
    )
        .prop_map(
            |(model, omega, log_frac, unit, log_amp_x, log_amp_v)| Case {
                model,
                omega,
                log_frac,
                unit,
                log_amp_x,
                log_amp_v,
            },
        )
}

use crate::support::roundoff;
use roundoff::roundoff_magnitude;

#[test]
fn every_newmark_step_satisfies_the_discrete_energy_balance() {
    let worst = Cell::new(0.0f64);
    let worst_vs_scale = Cell::new(0.0f64);
    let worst_case = RefCell::new(String::new());
    let (steps, switches) = (Cell::new(0usize), Cell::new(0usize));
    let mut runner = TestRunner::new(Config {
        cases: ENERGY_CASES,
        failure_persistence: None,
        ..Config::default()
    });
    let result = runner.run(&case_strategy(), |case| {
        let sys = case.model.build();
        let n = sys.mass.nrows();
        let dtau = std::f64::consts::TAU / case.omega * 10f64.powf(case.log_frac);
        let x: Vec<f64> = case.unit[..n]
            .iter()
            .map(|u| u * 10f64.powf(case.log_amp_x))
            .collect();
        let v: Vec<f64> = case.unit[10..10 + n]
            .iter()
            .map(|u| u * 10f64.powf(case.log_amp_v))
            .collect();
        let mut state = State::new(&sys, Time::ZERO, &x, &v);
        let mut integ = NewmarkIntegrator::new(&sys, case.omega, dtau).expect("newmark");
        integ.record_energy(true);
        let until = Time::period_start(u64::MAX / 4);
        for k in 0..ENERGY_STEPS {
            let y0: Vec<f64> = state.y.iter().copied().collect();
            let step = integ.step(&mut state, until).expect("newmark step");
            steps.set(steps.get() + 1);
            if matches!(step, Step::Contact(_)) {
                switches.set(switches.get() + 1);
            }
            let e = integ.last_energy().expect("energy recorded");
            let y1: Vec<f64> = state.y.iter().copied().collect();
            let mag = roundoff_magnitude(&sys, e.scale, &y0, &y1);
            let ratio = e.residual().abs() / mag;
            worst_vs_scale.set(worst_vs_scale.get().max(e.residual().abs() / e.scale));
            if ratio > worst.get() {
                worst.set(ratio);
                *worst_case.borrow_mut() = format!("{case:?}, step {k}: {e:?}, magnitude {mag:e}");
            }
            prop_assert!(
                e.residual().abs() <= ENERGY_TOL * mag,
                "step {k}: residual {:e} > {ENERGY_TOL:e} * magnitude {mag:e} ({e:?})",
                e.residual()
            );
        }
        Ok(())
    });
    println!(
        "energy balance: {ENERGY_CASES} cases, {} steps ({} cut at a switch): max |residual| / magnitude = {:.3e} \
         ({:.1} eps, tolerance {ENERGY_TOL:e}); max |residual| / StepEnergy::scale = {:.3e}",
        steps.get(),
        switches.get(),
        worst.get(),
        worst.get() / f64::EPSILON,
        worst_vs_scale.get()
    );
    println!("worst case: {}", worst_case.borrow());
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn energy_balance_with_large_force_and_small_state() {
    // The regime the random cases rarely reach: a large force (beta = 60) on a small state with a
    // small step, where `residual / StepEnergy::scale` grows like `eps beta / |x|` (see
    // `ENERGY_TOL`). The balance must still hold to round-off of `roundoff_magnitude`.
    let mut cfg = ModelConfig::default();
    for set in ["model=sdof", "sdof.beta=60", "sdof.zeta=0", "sdof.w2=2"] {
        apply_set(&mut cfg, set).expect(set);
    }
    let sys = cfg.build().expect("s.d.o.f.");
    println!(
        "{:>8} {:>8} {:>22} {:>22}",
        "x0", "dtau", "max |res| / magnitude", "max |res| / scale"
    );
    for x0 in [1e-2, 1e-3, 1e-4, 1e-5, 1e-6] {
        let dtau = x0 / 10.0;
        let (mut worst, mut worst_scale) = (0.0f64, 0.0f64);
        for k in 0..50 {
            let x = x0 * (1.0 + 0.013 * k as f64);
            let mut state = State::new(
                &sys,
                Time {
                    period: 0,
                    phase: 0.3,
                },
                &[x],
                &[0.0],
            );
            let y0: Vec<f64> = state.y.iter().copied().collect();
            let mut integ = NewmarkIntegrator::new(&sys, 5.0, dtau).expect("newmark");
            integ.record_energy(true);
            integ
                .step(&mut state, Time::period_start(10))
                .expect("newmark step");
            let e = integ.last_energy().expect("energy recorded");
            let y1: Vec<f64> = state.y.iter().copied().collect();
            let mag = roundoff_magnitude(&sys, e.scale, &y0, &y1);
            assert!(
                e.residual().abs() <= ENERGY_TOL * mag,
                "x0 = {x}, dtau = {dtau}: residual {:e} > {ENERGY_TOL:e} * magnitude {mag:e} ({e:?})",
                e.residual()
            );
            worst = worst.max(e.residual().abs() / mag);
            worst_scale = worst_scale.max(e.residual().abs() / e.scale);
        }
        println!("{x0:>8.0e} {dtau:>8.0e} {worst:>22.3e} {worst_scale:>22.3e}");
    }
}
