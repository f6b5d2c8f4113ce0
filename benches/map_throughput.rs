//! `map_throughput`: forced periods per second of the integrators at omega = 6.505, on two cases,
//! each starting on its attractor (after 200 periods from rest):
//!
//! - `period_one`: the uncalibrated beam (force at node 2, FE omega0), the paper's stable
//!   period-one orbit;
//! - `chaotic`: the default (calibrated) beam, whose motion from rest at 6.505 is chaotic.
//!
//! Rows:
//! - `<case>/exact/100_periods`: the exact integrator (event-time error at round-off, ~1e-13).
//!   Until issue 13's figures were in, the old (global) bound of the switch search was timed
//!   beside it; `docs/performance.md` keeps that side-by-side table.
//! - `period_one/newmark/T_over_N/100_periods`: Newmark at dtau = T/N; its event-time error for
//!   each N is printed once before the timing (max over the events of 20 periods, against the
//!   exact integrator), so the cost of reaching a given error can be read off.
//!
//! Before the timings the bench prints, per case, the exact integrator's work counters over the
//! 100 periods ([`vibroimpact::integrate::exact::SearchCounters`]): pieces, probes, probes per
//! piece.
//!
//! Throughput = 100 / (time per iteration) periods/s. Run `cargo bench --bench map_throughput`.
//!
//! # CPU-time table (`VI_MT_PAIRED=ROUNDS`)
//! On a shared machine criterion's wall-clock rows move with the load. With `VI_MT_PAIRED=ROUNDS`
//! the bench first times the exact integrator over 100 periods `ROUNDS` times per case in thread
//! CPU time (`support/cputime.rs`, which leaves out the time the thread waits for a core; a busy
//! sibling hyperthread still shows), and prints the minimum and the median time per period, for
//! the two cases above and for 8, 16, 32 elements
//! (the uncalibrated placement of `work_precision`'s growth table: contact node `3e/4`, force
//! node `e/2`, on the attractor after 200 periods from rest). `VI_MT_PAIRED_ONLY=1` stops after.
//!
//! Issue 13, third session: the contiguous piece ends were timed here against the strided walk
//! they replaced (both in the same rounds, event times asserted bit-identical); the setting was
//! removed once the figures were in `docs/performance.md`. Fourth session: glibc's scalar
//! `exp`/`sin_cos` against the batched lanes of `integrate::lanes` in the same rounds (switch
//! times compared over the first 20 switches, 2.8e-14); removed the same way. A second
//! table (`newmark_upper_state`) times Newmark at 4, 8 and 16 elements right after a faer
//! eigendecomposition, with and without a `vzeroupper` in between: whether it pays the SSE/AVX
//! transition penalty (it did, 1.32x at 8 elements, until `NewmarkIntegrator::step` cleared the
//! state itself; `docs/performance.md`).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use vibroimpact::integrate::{
    exact::ExactIntegrator, newmark::NewmarkIntegrator, run_until, Integrator, State, Time,
};
use vibroimpact::model::{ModelConfig, System};
use vibroimpact::scene::apply_set;

#[path = "support/cputime.rs"]
mod cputime;

const OMEGA: f64 = 6.505;
const PERIODS: u64 = 100;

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

fn run_exact(integ: &mut ExactIntegrator, start: &State) -> f64 {
    let mut st = start.clone();
    let end = Time::period_start(st.time.period + PERIODS);
    run_until(integ, &mut st, end, |_, _| {}).unwrap();
    st.y[0]
}

fn exact(sys: &System) -> ExactIntegrator {
    ExactIntegrator::new(sys, OMEGA).unwrap()
}

fn report_counters(case: &str, sys: &System, start: &State) {
    let mut integ = exact(sys);
    let t = event_times(&mut integ, start, PERIODS);
    let c = integ.counters;
    eprintln!(
        "{case}: exact over {PERIODS} periods: {} switches, {} pieces, {} probes, {:.2} probes per piece \
         (free flight {:.2}, in contact {:.2})",
        t.len(),
        c.pieces,
        c.probes,
        c.probes as f64 / c.pieces as f64,
        (c.probes - c.engaged_probes) as f64 / (c.pieces - c.engaged_pieces).max(1) as f64,
        c.engaged_probes as f64 / c.engaged_pieces.max(1) as f64
    );
}

/// The uncalibrated beam with `e` elements, contact node `3e/4`, force node `e/2` (the
/// placement of `work_precision`'s growth table).
fn model_with_elements(e: usize) -> System {
    let mut cfg = ModelConfig::uncalibrated();
    for kv in [
        format!("beam.elements={e}"),
        format!("contact.node={}", 3 * e / 4),
        format!("force.node={}", e / 2),
    ] {
        apply_set(&mut cfg, &kv).unwrap();
    }
    cfg.build().unwrap()
}

/// The CPU-time table of the module docs, as Markdown on stderr.
fn paired_table(rounds: usize) {
    let mut cases: Vec<(String, System)> = vec![
        (
            "period_one (uncalibrated, 4 el.)".into(),
            ModelConfig::uncalibrated().build().unwrap(),
        ),
        (
            "chaotic (default, 4 el.)".into(),
            ModelConfig::default().build().unwrap(),
        ),
    ];
    for e in [8usize, 16, 32] {
        cases.push((
            format!("{e} elements (uncalibrated)"),
            model_with_elements(e),
        ));
    }
    eprintln!(
        "\nexact integrator, {rounds} runs of {PERIODS} periods per case, thread CPU time\n\n\
         | case | switches | probes / piece | min us / period | median us / period |\n\
         |---|---|---|---|---|"
    );
    for (name, sys) in &cases {
        let start = on_attractor(sys);
        let mut integ = exact(sys);
        let n = event_times(&mut integ, &start, PERIODS).len();
        let c = integ.counters;
        let mut f = || {
            black_box(run_exact(&mut integ, &start));
        };
        let (min, med, _) = cputime::paired(rounds, &mut [&mut f])[0];
        eprintln!(
            "| {name} | {n} | {:.2} | {:.2} | {:.2} |",
            c.probes as f64 / c.pieces as f64,
            min / PERIODS as f64 * 1e6,
            med / PERIODS as f64 * 1e6,
        );
    }
}

/// `vzeroupper` when the CPU has AVX (the integrator's `clear_upper_vector_state`).
fn zeroupper() {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx")]
        unsafe fn z() {
            std::arch::x86_64::_mm256_zeroupper()
        }
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX.
            unsafe { z() }
        }
    }
}

/// Newmark at `e` elements (dtau = T/256, 10 periods from the attractor) after a faer
/// eigendecomposition of the same size (an exact integrator's first table, as a run that uses
/// both builds one), with and without a `vzeroupper` between the two: whether Newmark pays the
/// SSE/AVX transition penalty the exact integrator paid (`docs/performance.md`).
fn newmark_upper_state(rounds: usize) {
    eprintln!(
        "\nNewmark dtau = T/256, 10 periods, after a faer eigendecomposition, thread CPU time, \
         {rounds} rounds interleaved\n\n\
         | elements | dirty: us / period (min / median) | vzeroupper: us / period (min / median) | clean / dirty (median of per-round ratios) |\n\
         |---|---|---|---|"
    );
    for e in [4usize, 8, 16] {
        let sys = model_with_elements(e);
        let start = on_attractor(&sys);
        let tp = std::f64::consts::TAU / OMEGA;
        let mut nm = NewmarkIntegrator::new(&sys, OMEGA, tp / 256.0).unwrap();
        let mut run = |clear: bool| {
            let mut ex = exact(&sys);
            ex.table(vibroimpact::model::FaceSet::FREE).unwrap();
            if clear {
                zeroupper();
            }
            let t0 = cputime::thread_cpu_s();
            let mut st = start.clone();
            let end = Time::period_start(st.time.period + 10);
            run_until(&mut nm, &mut st, end, |_, _| {}).unwrap();
            black_box(st.y[0]);
            cputime::thread_cpu_s() - t0
        };
        let (mut td, mut tc) = (Vec::new(), Vec::new());
        for r in 0..rounds {
            if r % 2 == 0 {
                td.push(run(false));
                tc.push(run(true));
            } else {
                tc.push(run(true));
                td.push(run(false));
            }
        }
        let mut ratio: Vec<f64> = tc.iter().zip(&td).map(|(c, d)| c / d).collect();
        let stats = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            (v[0] / 10.0 * 1e6, v[v.len() / 2] / 10.0 * 1e6)
        };
        let (dmin, dmed) = stats(&mut td);
        let (cmin, cmed) = stats(&mut tc);
        ratio.sort_by(f64::total_cmp);
        eprintln!(
            "| {e} | {dmin:.1} / {dmed:.1} | {cmin:.1} / {cmed:.1} | {:.3} |",
            ratio[ratio.len() / 2]
        );
    }
}

fn bench(c: &mut Criterion) {
    if let Some(rounds) = std::env::var("VI_MT_PAIRED")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        paired_table(rounds);
        newmark_upper_state(rounds);
        if std::env::var("VI_MT_PAIRED_ONLY").is_ok_and(|v| v == "1") {
            return;
        }
    }
    // The model docs/performance.md was measured on (force at node 2, FE omega0).
    let sys = ModelConfig::uncalibrated().build().unwrap();
    let start = on_attractor(&sys);
    let chaos_sys = ModelConfig::default().build().unwrap();
    let chaos_start = on_attractor(&chaos_sys);
    report_counters("period_one", &sys, &start);
    report_counters("chaotic", &chaos_sys, &chaos_start);
    let tp = std::f64::consts::TAU / OMEGA;
    let reference = event_times(&mut exact(&sys), &start, 20);

    let mut g = c.benchmark_group("map_throughput");
    g.throughput(Throughput::Elements(PERIODS));
    for (case, sys, start) in [
        ("period_one", &sys, &start),
        ("chaotic", &chaos_sys, &chaos_start),
    ] {
        let mut integ = exact(sys);
        g.bench_function(format!("{case}/exact/100_periods"), |b| {
            b.iter(|| black_box(run_exact(&mut integ, start)))
        });
    }
    if std::env::var("VI_MT_EXACT_ONLY").is_ok_and(|v| v == "1") {
        g.finish();
        return;
    }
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
        g.bench_function(format!("period_one/newmark/T_over_{n}/100_periods"), |b| {
            b.iter(|| {
                let mut st = start.clone();
                let end = Time::period_start(st.time.period + PERIODS);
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
