//! A load given as a sampled signal (`integrate::signal`, first-order hold) against the same
//! load given in closed form: the harmonic load `f cos(omega tau)` sampled at `h = T / m`.
//!
//! Oracle: the harmonic run of the exact integrator (closed-form pieces of `cos`). The signal run
//! integrates the interpolated load exactly, so its only error is the interpolation's,
//! `|s - cos| <= omega^2 h^2 / 8`: the switch times and the state must converge at second order
//! in `h` (the measured order is asserted within 0.2 of 2, the spread of the ratio between
//! successive halvings measured below), and at `m = 2^15` the switch times agree to 1e-9.

use std::sync::Arc;
use vibroimpact::integrate::newmark::NewmarkIntegrator;
use vibroimpact::integrate::signal::Signal;
use vibroimpact::integrate::{exact::ExactIntegrator, run_until, Integrator, State, Time};
use vibroimpact::model::{ModelConfig, ModelKind, System};

struct Run {
    taus: Vec<f64>,
    y: Vec<f64>,
}

fn run(integ: &mut dyn Integrator, sys: &System, periods: u64) -> Run {
    let mut st = State::at_rest(sys);
    let mut taus = Vec::new();
    run_until(integ, &mut st, Time::period_start(periods), |e, _| {
        taus.push(e.tau)
    })
    .unwrap();
    Run {
        taus,
        y: st.y.iter().copied().collect(),
    }
}

fn harmonic_signal(omega: f64, m: usize, periods: u64) -> Arc<Signal> {
    let t = std::f64::consts::TAU / omega;
    let h = t / m as f64;
    let count = m * periods as usize + 2;
    Arc::new(Signal::sampled(h, count, |tau| (omega * tau).cos()).unwrap())
}

/// Largest switch-time and state difference (the runs must have the same switch sequence).
fn diff(a: &Run, b: &Run) -> (f64, f64) {
    assert_eq!(a.taus.len(), b.taus.len(), "same number of switches");
    let dt = a
        .taus
        .iter()
        .zip(&b.taus)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let dy =
        a.y.iter()
            .zip(&b.y)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
    (dt, dy)
}

fn sdof() -> System {
    ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    }
    .build()
    .unwrap()
}

fn orders(sys: &System, omega: f64, periods: u64, ms: &[usize]) -> Vec<(usize, f64, f64)> {
    let reference = run(&mut ExactIntegrator::new(sys, omega).unwrap(), sys, periods);
    assert!(reference.taus.len() > 4, "the case impacts");
    ms.iter()
        .map(|&m| {
            let mut integ = ExactIntegrator::new(sys, omega)
                .unwrap()
                .with_signal(harmonic_signal(omega, m, periods))
                .unwrap();
            let r = run(&mut integ, sys, periods);
            let (dt, dy) = diff(&reference, &r);
            eprintln!(
                "m = {m}: switches {}, dtau {dt:.3e}, dy {dy:.3e}",
                r.taus.len()
            );
            (m, dt, dy)
        })
        .collect()
}

/// The measured orders between successive halvings of `h` (all but the last entry, which is the
/// fine-step run) are within 0.2 of 2, and the fine run's switch times agree to 1e-9.
fn assert_second_order(res: &[(usize, f64, f64)]) {
    let (coarse, fine) = res.split_at(res.len() - 1);
    for w in coarse.windows(2) {
        let p_t = (w[0].1 / w[1].1).log2();
        let p_y = (w[0].2 / w[1].2).log2();
        eprintln!(
            "m {} -> {}: order of switch times {p_t:.3}, state {p_y:.3}",
            w[0].0, w[1].0
        );
        assert!(
            (p_t - 2.0).abs() < 0.2 && (p_y - 2.0).abs() < 0.2,
            "{p_t} {p_y}"
        );
    }
    assert!(
        fine[0].1 < 1e-9,
        "switch times at m = {}: {:e}",
        fine[0].0,
        fine[0].1
    );
}

#[test]
fn sdof_sampled_harmonic_converges_at_second_order() {
    // The paper's s.d.o.f. at omega = 4.4 from rest, 4 periods (21 switches); later switches
    // of this motion amplify a perturbation ~1e4-fold (10 periods: 0.16 at m = 256).
    let res = orders(&sdof(), 4.4, 4, &[512, 1024, 2048, 4096, 1 << 18]);
    assert_second_order(&res);
}

#[test]
fn beam_sampled_harmonic_converges_at_second_order() {
    // The default beam at omega = 6.505 from rest, 4 periods (9 switches).
    let sys = ModelConfig::default().build().unwrap();
    let res = orders(&sys, 6.505, 4, &[512, 1024, 2048, 4096, 1 << 16]);
    assert_second_order(&res);
}

#[test]
fn newmark_takes_the_same_signal() {
    // Newmark on the sampled load converges at second order in its own step to the exact
    // integrator on the same sampled load (signal fixed at m = 256; Newmark steps T/2048 ..
    // T/8192, each a divisor of the sample step, so every step sees one affine piece of load).
    let sys = sdof();
    let omega = 4.4;
    let t = std::f64::consts::TAU / omega;
    let sig = harmonic_signal(omega, 256, 3);
    let mut exact = ExactIntegrator::new(&sys, omega)
        .unwrap()
        .with_signal(sig.clone())
        .unwrap();
    let reference = run(&mut exact, &sys, 3);
    let errs: Vec<f64> = [2048, 4096, 8192]
        .iter()
        .map(|&m| {
            let mut nm = NewmarkIntegrator::new(&sys, omega, t / m as f64)
                .unwrap()
                .with_signal(sig.clone())
                .unwrap();
            let (dt, dy) = diff(&reference, &run(&mut nm, &sys, 3));
            eprintln!("newmark T/{m}: dtau {dt:.3e}, dy {dy:.3e}");
            dt.max(dy)
        })
        .collect();
    for w in errs.windows(2) {
        let p = (w[0] / w[1]).log2();
        assert!((p - 2.0).abs() < 0.2, "Newmark order {p}");
    }
}

#[test]
fn signal_steps_are_internal_events_and_keep_the_jacobian() {
    // The STM accumulated across sample times (no saltation: the load is continuous) against
    // central differences of the signal run's final state. Step 1e-5: at 1e-7 the difference
    // stalls at ~1.6e-6 (round-off of states of size ~1e3 divided by the step), at 1e-5 it is
    // below 1e-6 of the column's scale, asserted.
    let sys = ModelConfig::default().build().unwrap();
    let omega = 6.505;
    let sig = harmonic_signal(omega, 64, 2);
    let mk = || {
        ExactIntegrator::new(&sys, omega)
            .unwrap()
            .with_signal(sig.clone())
            .unwrap()
    };
    let n2 = 2 * sys.ndof();
    let mut start = State::at_rest(&sys);
    start.y[sys.ndof()] = 0.3;
    let mut integ = mk();
    integ.track_stm(true);
    let mut st = start.clone();
    let mut internal = 0;
    let until = Time::period_start(2);
    loop {
        match integ.step(&mut st, until).unwrap() {
            vibroimpact::integrate::Step::Reached => break,
            vibroimpact::integrate::Step::Internal => internal += 1,
            vibroimpact::integrate::Step::Contact(_) => {}
        }
    }
    assert_eq!(
        internal,
        2 * 64 - 1,
        "one internal event per sample time inside the run"
    );
    let stm = integ.stm().unwrap().clone();
    let eps = 1e-5;
    for j in [0, sys.ndof()] {
        let mut col = Vec::new();
        for sgn in [1.0, -1.0] {
            let mut s = start.clone();
            s.y[j] += sgn * eps;
            run_until(&mut mk(), &mut s, until, |_, _| {}).unwrap();
            col.push(s.y);
        }
        let fd = (&col[0] - &col[1]) / (2.0 * eps);
        let scale = fd.amax().max(1.0);
        let worst = (0..n2)
            .map(|i| (fd[i] - stm[(i, j)]).abs())
            .fold(0.0, f64::max);
        eprintln!("column {j}: max |fd - Phi| = {worst:.3e} (scale {scale:.3e})");
        for i in 0..n2 {
            assert!(
                (fd[i] - stm[(i, j)]).abs() < 1e-6 * scale,
                "Phi[{i},{j}] = {} vs fd {}",
                stm[(i, j)],
                fd[i]
            );
        }
    }
}

/// The fundamental (amplitude of the component at `omega`) of the steady response of degree of
/// freedom 0 of `integ` from rest: the state sampled at `q` points per period over `periods`
/// periods after `skip` periods, projected on `cos` and `sin` (the trapezoid rule, exact for
/// the harmonics below `q - 1`).
fn fundamental(integ: &mut ExactIntegrator, sys: &System, skip: u64, periods: u64) -> f64 {
    let q = 64;
    let t = integ.period();
    let mut st = State::at_rest(sys);
    run_until(integ, &mut st, Time::period_start(skip), |_, _| {}).unwrap();
    let (mut c, mut s) = (0.0, 0.0);
    for k in 0..periods * q {
        let phase = std::f64::consts::TAU * (k % q) as f64 / q as f64;
        let next = Time::period_start(skip).add(t * (k + 1) as f64 / q as f64, t);
        let x = st.y[0];
        c += x * phase.cos();
        s += x * phase.sin();
        run_until(integ, &mut st, next, |_, _| {}).unwrap();
    }
    let n = (periods * q) as f64;
    2.0 * (c * c + s * s).sqrt() / n
}

#[test]
fn first_order_hold_passes_a_line_with_amplitude_sinc_squared() {
    // cos(omega tau) sampled at 4 points per period is 1, 0, -1, 0: its first-order hold is the
    // triangle wave, whose fundamental is exactly 8 / pi^2 = sinc^2(omega h / 2) at omega h / 2 =
    // pi / 4 (linear interpolation = the samples convolved with the triangle of half-width h,
    // whose transform is h sinc^2(omega h / 2)). So a line loses the factor sinc^2 of its
    // amplitude and sinc^4 of its variance (not sinc, sinc^2). Measured through the structure:
    // the s.d.o.f. (beta = 0.05: no contact) at omega = 4 under the held signal against the
    // closed-form harmonic run; the harmonics 3 omega, 5 omega, ... of the triangle are
    // orthogonal to the projection. Tolerance: the transient from rest left after 3000 tau,
    // e^{-zeta 3000} = 3e-7 of the response, and round-off; asserted 1e-5 (sinc instead of
    // sinc^2 would be off by 0.09).
    let mut cfg = ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    };
    cfg.sdof.beta = 0.05;
    let sys = cfg.build().unwrap();
    let omega = 4.0;
    let t = std::f64::consts::TAU / omega;
    let (skip, periods) = ((3000.0 / t) as u64, 50);
    let sig = harmonic_signal(omega, 4, skip + periods + 1);
    let mut held = ExactIntegrator::new(&sys, omega)
        .unwrap()
        .with_signal(sig)
        .unwrap();
    let mut closed = ExactIntegrator::new(&sys, omega).unwrap();
    let a_held = fundamental(&mut held, &sys, skip, periods);
    let a_closed = fundamental(&mut closed, &sys, skip, periods);
    let ratio = a_held / a_closed;
    let x = std::f64::consts::FRAC_PI_4;
    let sinc = x.sin() / x;
    eprintln!(
        "fundamental ratio {ratio:.8} (sinc^2 = {:.8}, sinc = {sinc:.8}); response {a_closed:.4e}",
        sinc * sinc
    );
    assert!(
        a_closed < 0.5,
        "no contact: the response stays inside the gap"
    );
    assert!((ratio - sinc * sinc).abs() < 1e-5, "ratio {ratio}");
    assert!((sinc * sinc - 8.0 / std::f64::consts::PI.powi(2)).abs() < 1e-15);
}
