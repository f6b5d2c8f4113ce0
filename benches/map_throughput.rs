//! `map_throughput`: forced periods per second of the integrators on the uncalibrated beam (force at node 2, FE omega0) at
//! omega = 6.505 (the paper's period-one orbit), starting on the attractor (after 200 periods).
//!
//! - `exact/100_periods`: the exact integrator (event-time error at round-off, ~1e-13).
//! - `newmark/T_over_N/100_periods`: Newmark at dtau = T/N; its event-time error for each N is
//!   printed once before the timing (max over the events of 20 periods, against the exact
//!   integrator), so the cost of reaching a given error can be read off.
//!
//! Throughput = 100 / (time per iteration) periods/s. Run `cargo bench --bench map_throughput`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use vibroimpact::integrate::{
    exact::ExactIntegrator, newmark::NewmarkIntegrator, run_until, Integrator, State, Time,
};
use vibroimpact::model::{ModelConfig, System};

const OMEGA: f64 = 6.505;

fn on_attractor(sys: &System) -> State {
    let mut integ = ExactIntegrator::new(sys, OMEGA).unwrap();
    let mut st = State::at_rest(sys);
    run_until(&mut integ, &mut st, Time::period_start(200), |_, _| {}).unwrap();
    st
}

fn event_times<I: Integrator>(integ: &mut I, start: &State, periods: u64) -> Vec<f64> {
    let mut st = start.clone();
    let mut out = Vec::new();
    let end = Time::period_start(start.time.period + periods);
    run_until(integ, &mut st, end, |e, _| out.push(e.tau)).unwrap();
    out
}

fn bench(c: &mut Criterion) {
    // The model docs/performance.md was measured on (force at node 2, FE omega0).
    let sys = ModelConfig::uncalibrated().build().unwrap();
    let start = on_attractor(&sys);
    let tp = std::f64::consts::TAU / OMEGA;
    let mut exact = ExactIntegrator::new(&sys, OMEGA).unwrap();
    let reference = event_times(&mut exact, &start, 20);

    let mut g = c.benchmark_group("map_throughput");
    g.throughput(Throughput::Elements(100));
    g.bench_function("exact/100_periods", |b| {
        b.iter(|| {
            let mut st = start.clone();
            let end = Time::period_start(st.time.period + 100);
            run_until(&mut exact, &mut st, end, |_, _| {}).unwrap();
            black_box(st.y[0])
        })
    });
    for n in [64u32, 256, 1024, 4096] {
        let mut nm = NewmarkIntegrator::new(&sys, OMEGA, tp / n as f64).unwrap();
        let times = event_times(&mut nm, &start, 20);
        let err = if times.len() == reference.len() {
            times
                .iter()
                .zip(&reference)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        } else {
            f64::NAN
        };
        eprintln!(
            "newmark dtau = T/{n}: max event-time error over 20 periods = {err:.3e} ({} events)",
            times.len()
        );
        g.bench_function(format!("newmark/T_over_{n}/100_periods"), |b| {
            b.iter(|| {
                let mut st = start.clone();
                let end = Time::period_start(st.time.period + 100);
                run_until(&mut nm, &mut st, end, |_, _| {}).unwrap();
                black_box(st.y[0])
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3)).warm_up_time(std::time::Duration::from_secs(1));
    targets = bench
}
criterion_main!(benches);
