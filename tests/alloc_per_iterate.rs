//! Work the map loops skip, counted (skip what a task doesn't need; counters, not timings):
//!
//! - **allocations per map iterate**, by a counting global allocator: the diagram's loop
//!   (`PoincareMap::iterate` without a Jacobian, on Sigma_t and on Sigma), a whole `diagram`
//!   sweep (`sweep::run`, its worker threads included) allocate nothing per iterate, the
//!   Lyapunov loop on Sigma_t nothing of its own: the count over `2k` iterates equals the count over `k` (both after the
//!   same warm-up, which builds the lazy state tables), except one per piece STM product
//!   (nalgebra's `gemm` above 5 x 5 goes to matrixmultiply, which allocates its packing buffer per
//!   call; a product of our own would change the STM's round-off). The basin loop
//!   (`manifold::basin::cell_ends`, every cell captured after exactly `confirm` iterates)
//!   allocates nothing per iterate either (its coordinates go to a buffer,
//!   `PoincareMap::coords_into`; `coords` allocated two per iterate).
//! - **no state-transition matrix** in the tasks that ask for no Jacobian (`simulate`,
//!   `trajectory`, `psd`, `diagram`): the process-wide count of piece STM products
//!   (`exact::STM_PRODUCTS_TOTAL`) does not move over a scene run of each; the `basin` task's
//!   capture loop tracks none (its set-up's Newton and the classification of uncaptured cells
//!   need Jacobians); the `lyapunov` task (which needs one)
//!   moves it.
//!
//! Everything runs in one `#[test]`, so no other test of this binary allocates or integrates
//! meanwhile (the counters are process-wide).

use std::alloc::{GlobalAlloc, Layout, System as SysAlloc};
use std::sync::atomic::{AtomicU64, Ordering};
use vibroimpact::classify::ClassifySettings;
use vibroimpact::integrate::exact::STM_PRODUCTS_TOTAL;
use vibroimpact::integrate::State;
use vibroimpact::manifold::basin::{cell_ends, BasinSettings};
use vibroimpact::model::ModelConfig;
use vibroimpact::poincare::{largest_lyapunov, PoincareMap, SectionKind};
use vibroimpact::scene::task::{run, RunOptions};
use vibroimpact::scene::Scene;

struct Counting;

static ALLOCS: AtomicU64 = AtomicU64::new(0);

// SAFETY: forwards to the system allocator; the counter is an atomic.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        SysAlloc.alloc(l)
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        SysAlloc.alloc_zeroed(l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        SysAlloc.realloc(p, l, n)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        SysAlloc.dealloc(p, l)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocs(f: impl FnOnce()) -> u64 {
    let a = ALLOCS.load(Ordering::SeqCst);
    f();
    ALLOCS.load(Ordering::SeqCst) - a
}

/// The fewest of three counts: the test harness's own thread may allocate at any time (seen
/// once: 4 allocations in a count of an allocation-free loop), which only ever adds.
fn fewest(mut f: impl FnMut() -> u64) -> u64 {
    (0..3).map(|_| f()).min().expect("three counts")
}

/// Allocations of `k` map iterates without a Jacobian, each iterate its own call (the diagram's
/// kept loop), from a fresh map warmed up by 30 iterates.
fn map_allocs(kind: SectionKind, k: usize) -> u64 {
    let sys = ModelConfig::default().build().unwrap();
    let mut map = PoincareMap::new(&sys, 6.505, kind).unwrap();
    let mut st = State::at_rest(&sys);
    map.to_section(&mut st).unwrap();
    map.iterate(&mut st, 30, false, |_| {}).unwrap();
    let mut v = Vec::with_capacity(k);
    allocs(|| {
        for _ in 0..k {
            map.iterate(&mut st, 1, false, |_| {}).unwrap();
            v.push(st.y[0]);
        }
    })
}

/// Allocations of the Lyapunov loop over `iterates` on Sigma_t, and the piece STM products it
/// did.
fn lyapunov_allocs(iterates: usize) -> (u64, u64) {
    let sys = ModelConfig::default().build().unwrap();
    let mut map = PoincareMap::new(&sys, 6.515, SectionKind::Stroboscopic).unwrap();
    let mut st = State::at_rest(&sys);
    map.iterate(&mut st, 30, true, |_| {}).unwrap();
    let before = map.integrator().counters.stm_products;
    let a = allocs(|| {
        largest_lyapunov(&mut map, &st, 0, iterates).unwrap();
    });
    (a, map.integrator().counters.stm_products - before)
}

fn scene(text: &str) -> Scene {
    Scene::from_json(text, "test").unwrap()
}

fn run_scene(text: &str) -> u64 {
    let s = scene(text);
    let before = STM_PRODUCTS_TOTAL.load(Ordering::SeqCst);
    run(
        &s.model,
        &s.task,
        RunOptions {
            quiet: true,
            json: true,
        },
    )
    .unwrap();
    STM_PRODUCTS_TOTAL.load(Ordering::SeqCst) - before
}

#[test]
fn map_loops_allocate_nothing_per_iterate_and_tasks_track_no_stm() {
    // The diagram's loop on both sections.
    for kind in [SectionKind::Stroboscopic, SectionKind::Impact] {
        let a = fewest(|| map_allocs(kind, 50));
        let b = fewest(|| map_allocs(kind, 100));
        assert_eq!(a, b, "{kind:?}: allocations over 50 vs 100 iterates");
    }
    // A whole diagram sweep (threads, per-value set-up): only the transient differs.
    let sweep = |transient: usize| {
        format!(
            r#"{{"model": {{}}, "task": {{"kind": "diagram", "param": "omega", "from": 6.5,
            "to": 6.6, "steps": 4, "transient": {transient}, "keep": 20, "threads": 2}}}}"#
        )
    };
    let (s1, s2) = (scene(&sweep(50)), scene(&sweep(100)));
    let opts = RunOptions {
        quiet: true,
        json: false,
    };
    // Warm-up (the thread pool, lazy statics), then the two counts.
    run(&s1.model, &s1.task, opts).unwrap();
    let a = fewest(|| {
        allocs(|| {
            run(&s1.model, &s1.task, opts).unwrap();
        })
    });
    let b = fewest(|| {
        allocs(|| {
            run(&s2.model, &s2.task, opts).unwrap();
        })
    });
    // One allocation per iterate would add 4 values x 50 iterates = 200. The output stage
    // (the document's JSON and its `results_hash`) grows its strings by amounts that depend on
    // the printed digits, a few reallocations either way: allowed up to 4 (one per value).
    assert!(
        a.abs_diff(b) <= 4,
        "diagram: allocations with 50 vs 100 transient iterates per value: {a} vs {b}"
    );
    // The Lyapunov loop on Sigma_t: its only allocations are those of nalgebra's matrix
    // product (matrixmultiply's packing buffer, one per `mul_to` above 5 x 5), one per piece
    // STM product; the loop itself (the STM, its copy, J u) allocates nothing.
    let ((a, pa), (b, pb)) = (lyapunov_allocs(50), lyapunov_allocs(100));
    let (a, b) = (
        a.min(lyapunov_allocs(50).0).min(lyapunov_allocs(50).0),
        b.min(lyapunov_allocs(100).0).min(lyapunov_allocs(100).0),
    );
    assert!(pb > pa, "STM products {pa} -> {pb}");
    assert_eq!(
        b - a,
        pb - pa,
        "lyapunov: allocations beyond one per STM product"
    );
    // The basin loop (s.d.o.f., Sigma): an infinite capture radius, so that every iterate of
    // every cell is "near" the one attractor and each cell runs exactly `confirm` iterates and
    // is captured. (A cell not captured is classified afterwards, and the classification's
    // allocations depend on where the cell ends, so capture radius 0 cannot isolate the loop.)
    let cfg: ModelConfig =
        serde_json::from_str(r#"{"model": "sdof", "sdof": {"beta": 41.1}}"#).expect("sdof config");
    let sys = cfg.build().unwrap();
    let map = PoincareMap::new(&sys, 4.4, SectionKind::Impact).unwrap();
    let settings = |confirm: usize| BasinSettings {
        window: [0.1, 0.5, 5.0, 15.0],
        grid: 2,
        max_iter: 1000,
        capture: f64::INFINITY,
        confirm,
        scale: [1.0, 1.0],
        classify: ClassifySettings::default(),
    };
    let cells: Vec<usize> = (0..4).collect();
    cell_ends(&map, 4.4, &[[0.3, 10.0]], &settings(5), &cells);
    let a = fewest(|| {
        allocs(|| {
            cell_ends(&map, 4.4, &[[0.3, 10.0]], &settings(100), &cells);
        })
    });
    let b = fewest(|| {
        allocs(|| {
            cell_ends(&map, 4.4, &[[0.3, 10.0]], &settings(200), &cells);
        })
    });
    assert_eq!(a, b, "basin: allocations with 100 vs 200 iterates per cell");

    // No STM in the tasks that ask for no Jacobian.
    let model = r#""model": {}"#;
    for task in [
        r#"{"kind": "simulate", "omega": 6.505, "periods": 20}"#,
        r#"{"kind": "trajectory", "omega": [6.505], "periods": 2, "transient": 10}"#,
        r#"{"kind": "psd", "omega": 6.515, "periods": 64, "transient": 10, "samples_per_period": 16}"#,
        r#"{"kind": "diagram", "param": "omega", "from": 6.5, "to": 6.6, "steps": 3, "transient": 10, "keep": 10}"#,
    ] {
        let n = run_scene(&format!("{{{model}, \"task\": {task}}}"));
        assert_eq!(n, 0, "STM products in {task}");
    }
    // The basin task locates its saddle and foci by Newton (Jacobians) and classifies a cell
    // no focus captures with the multiplier test of `classify` (which needs Jacobians by design);
    // the capture loop itself tracks none.
    let before = STM_PRODUCTS_TOTAL.load(Ordering::SeqCst);
    cell_ends(&map, 4.4, &[[0.3, 10.0]], &settings(100), &cells);
    assert_eq!(
        STM_PRODUCTS_TOTAL.load(Ordering::SeqCst) - before,
        0,
        "basin: STM products in the capture loop"
    );
    let n = run_scene(&format!(
        "{{{model}, \"task\": {{\"kind\": \"lyapunov\", \"omega\": 6.515, \"transient\": 5, \"iterates\": 10}}}}"
    ));
    assert!(n > 0, "the lyapunov task tracks an STM");
}
