//! `diagram`: Poincaré-map iterates per second of the brute-force diagram (`run_diagram`) on
//! 1 and 2 threads (a rayon `ThreadPool` with `num_threads`, through `DiagramTask::threads`).
//!
//! Workload per iteration: 8 omegas evenly in [5.9, 8.2] (period-one, chaotic and windowed
//! motion, like Fig. 2b), each from rest, 100 + 100 iterates of the impact map: 1600 iterates
//! (the Throughput). The construction of one `ExactIntegrator` per omega (~0.1 ms) is included,
//! as in a real sweep. Run `cargo bench --bench diagram`; criterion prints elements/s = map
//! iterates per second. Results are identical on any thread count (tests/figures/tasks.rs).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use vibroimpact::model::ModelConfig;
use vibroimpact::poincare::SectionKind;
use vibroimpact::scene::diagram::{run_diagram, DiagramTask};

const STEPS: usize = 8;
const TRANSIENT: usize = 100;
const KEEP: usize = 100;

fn bench(c: &mut Criterion) {
    // The model docs/performance.md was measured on (force at node 2, FE omega0).
    let cfg = ModelConfig::uncalibrated();
    let mut g = c.benchmark_group("diagram");
    g.throughput(Throughput::Elements((STEPS * (TRANSIENT + KEEP)) as u64));
    for threads in [1usize, 2] {
        let task = DiagramTask {
            param: "omega".into(),
            from: 5.9,
            to: 8.2,
            steps: STEPS,
            omega: None,
            transient: TRANSIENT,
            keep: KEEP,
            section: SectionKind::Impact,
            follow: false,
            initial: None,
            shard: None,
            threads: Some(threads),
            out: None,
            csv: None,
            svg: None,
        };
        g.bench_function(format!("threads_{threads}"), |b| {
            b.iter(|| {
                black_box(
                    run_diagram(&cfg, &task, &|| {})
                        .expect("sweep")
                        .points
                        .len(),
                )
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(4)).warm_up_time(std::time::Duration::from_secs(1));
    targets = bench
}
criterion_main!(benches);
