//! `work_precision`: run time against error for the integrators of the default beam, and the cost
//! growth with the number of elements. The table and figure of `docs/performance.md`.
//!
//! # Work-precision (one table per case, all rows measured in one run)
//! Cases, each integrated from rest (the state of `State::at_rest`):
//! - `omega = 6.505`, 100 forcing periods: the paper's stable period-one orbit;
//! - `omega = 5.0`, 10 forcing periods: a chaotic motion of the default model (irregular impact
//!   velocities after a 300-period transient; the period-one orbit is stable only above ~6.5 and
//!   up to ~6.747). 10 periods keep the error meaningful: differences grow ~e-fold per period.
//!
//! Methods: the exact integrator at root tolerances `16 eps` (the reference, also timed),
//! 1e-13, 1e-10, 1e-7, 1e-4 ([`ExactIntegrator::with_root_tol`]); Newmark at `dtau = T/N`,
//! N = 64, 256, 1024, 4096; the Dormand-Prince 5(4) oracle of `tests/support/dopri.rs` at local
//! tolerances 1e-6, 1e-8, 1e-10, 1e-12.
//!
//! Errors against the reference (the exact integrator at its default tolerance, whose event
//! times agree with a 40-digit reference and the RK oracle to ~1e-11, see `docs/validation.md`):
//! `err_tau` = max over the contact switches of |tau - tau_ref|, `err_v` = max over the impacts
//! on Sigma (site 1, enter) of |v - v_ref|. When the switch sequence differs from the reference
//! (a coarse Newmark step misses or adds a short contact) the row says from which switch on, and
//! the errors are over the common prefix.
//!
//! Time: the minimum over repeated runs (at least 3 runs or 0.3 s) of the whole horizon, measured
//! here with `Instant` for the table, and again by criterion for each row (`work_precision/...`).
//!
//! # Cost growth with elements
//! Time per forcing period for 4, 8, 16, 32 elements (contact node at `3/4 L` = node `3 e / 4`,
//! force node at `L / 2` = node `e / 2`, the uncalibrated placement), omega = 6.505, 50 periods
//! from rest, exact integrator (with its probes per piece) and Newmark at `T/1024`;
//! `VI_WP_SCALING_ONLY=1` prints this table alone. (Until issue 13's figures were in, the old
//! global bound of the switch search was timed beside the exact integrator;
//! `docs/performance.md` keeps that table.)
//!
//! # Output
//! The tables go to stderr as Markdown. With `VI_WP_OUT=DIR` the bench also writes
//! `DIR/work_precision.svg` (log10 time against log10 err_tau) and `DIR/work_precision.md`.
//! `cargo bench --bench work_precision` (full), `-- --quick` for the CI smoke run, which also
//! checks the orders of magnitude (see `check`).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::time::{Duration, Instant};
use vibroimpact::integrate::{
    exact::ExactIntegrator, newmark::NewmarkIntegrator, run_until, EventKind, Integrator, State,
    Time,
};
use vibroimpact::model::{ModelConfig, System};
use vibroimpact::plot::{render_svg, Figure, Series, Style};
use vibroimpact::scene::apply_set;

#[path = "../tests/support/dopri.rs"]
mod dopri;

/// An event reduced to what is compared.
#[derive(Debug, Clone, Copy)]
struct Ev {
    tau: f64,
    site: u8,
    kind: EventKind,
    v: f64,
}

#[derive(Debug, Clone, Copy)]
enum Method {
    Exact(f64),
    Newmark(u32),
    Rk(f64),
}

impl Method {
    fn label(&self) -> String {
        match self {
            Method::Exact(t) if *t == vibroimpact::integrate::exact::ROOT_TOL_DEFAULT => {
                "exact, root_tol 16 eps (reference)".into()
            }
            Method::Exact(t) => format!("exact, root_tol {t:.0e}"),
            Method::Newmark(n) => format!("Newmark, dtau = T/{n}"),
            Method::Rk(t) => format!("Dormand-Prince 5(4), tol {t:.0e}"),
        }
    }

    fn key(&self) -> String {
        match self {
            Method::Exact(t) if *t == vibroimpact::integrate::exact::ROOT_TOL_DEFAULT => {
                "exact/rtol_16eps".into()
            }
            Method::Exact(t) => format!("exact/rtol_{t:.0e}"),
            Method::Newmark(n) => format!("newmark/T_over_{n}"),
            Method::Rk(t) => format!("rk45/tol_{t:.0e}"),
        }
    }
}

fn methods() -> Vec<Method> {
    use vibroimpact::integrate::exact::ROOT_TOL_DEFAULT;
    vec![
        Method::Exact(ROOT_TOL_DEFAULT),
        Method::Exact(1e-13),
        Method::Exact(1e-10),
        Method::Exact(1e-7),
        Method::Exact(1e-4),
        Method::Newmark(64),
        Method::Newmark(256),
        Method::Newmark(1024),
        Method::Newmark(4096),
        Method::Rk(1e-6),
        Method::Rk(1e-8),
        Method::Rk(1e-10),
        Method::Rk(1e-12),
    ]
}

fn run_integrator<I: Integrator>(integ: &mut I, sys: &System, periods: u64) -> Vec<Ev> {
    let mut st = State::at_rest(sys);
    let mut out = Vec::new();
    run_until(integ, &mut st, Time::period_start(periods), |e, _| {
        out.push(Ev {
            tau: e.tau,
            site: e.paper_site(),
            kind: e.kind,
            v: e.v,
        })
    })
    .expect("integration");
    out
}

/// Integrate `sys` at `omega` over `periods` from rest with method `m`: the events.
fn run(m: Method, sys: &System, omega: f64, periods: u64) -> Vec<Ev> {
    let tp = std::f64::consts::TAU / omega;
    match m {
        Method::Exact(rtol) => {
            let mut integ = ExactIntegrator::new(sys, omega)
                .unwrap()
                .with_root_tol(rtol)
                .unwrap();
            run_integrator(&mut integ, sys, periods)
        }
        Method::Newmark(n) => {
            let mut integ = NewmarkIntegrator::new(sys, omega, tp / n as f64).unwrap();
            run_integrator(&mut integ, sys, periods)
        }
        Method::Rk(tol) => {
            let (ev, _) = dopri::Rk::new(dopri::Rhs::new(sys, omega), tol).run(periods as f64 * tp);
            ev.iter()
                .map(|e| Ev {
                    tau: e.tau,
                    site: e.site,
                    kind: e.kind,
                    v: e.v,
                })
                .collect()
        }
    }
}

/// Errors of `ev` against `reference`: (err_tau, err_v, first differing switch if any).
fn errors(ev: &[Ev], reference: &[Ev]) -> (f64, f64, Option<usize>) {
    let mut first_diff = None;
    let (mut et, mut evel) = (0.0f64, 0.0f64);
    for (i, (a, b)) in ev.iter().zip(reference).enumerate() {
        if a.site != b.site || a.kind != b.kind {
            first_diff = Some(i);
            break;
        }
        et = et.max((a.tau - b.tau).abs());
        if a.site == 1 && a.kind == EventKind::Enter {
            evel = evel.max((a.v - b.v).abs());
        }
    }
    if first_diff.is_none() && ev.len() != reference.len() {
        first_diff = Some(ev.len().min(reference.len()));
    }
    (et, evel, first_diff)
}

/// Minimum wall time of `f` over at least 3 runs or 0.3 s (at most 50 runs).
fn time_min(mut f: impl FnMut()) -> f64 {
    let start = Instant::now();
    let mut best = f64::INFINITY;
    let mut runs = 0;
    while runs < 3 || (start.elapsed() < Duration::from_millis(300) && runs < 50) {
        let t = Instant::now();
        f();
        best = best.min(t.elapsed().as_secs_f64());
        runs += 1;
    }
    best
}

struct Row {
    method: Method,
    time: f64,
    err_tau: f64,
    err_v: f64,
    first_diff: Option<usize>,
    events: usize,
}

fn work_precision_table(sys: &System, omega: f64, periods: u64) -> (Vec<Row>, String) {
    let reference = run(
        Method::Exact(vibroimpact::integrate::exact::ROOT_TOL_DEFAULT),
        sys,
        omega,
        periods,
    );
    let mut rows = Vec::new();
    for m in methods() {
        let ev = run(m, sys, omega, periods);
        let (err_tau, err_v, first_diff) = errors(&ev, &reference);
        let time = time_min(|| {
            black_box(run(m, sys, omega, periods));
        });
        rows.push(Row {
            method: m,
            time,
            err_tau,
            err_v,
            first_diff,
            events: ev.len(),
        });
    }
    let t_ref = rows[0].time;
    let mut md = format!(
        "omega = {omega}, {periods} forcing periods from rest, {} contact switches in the reference\n\n\
         | method | time (ms) | time / exact(16 eps) | err_tau (max) | err_v on Sigma (max) | switch sequence |\n|---|---|---|---|---|---|\n",
        reference.len()
    );
    for r in &rows {
        let seq = match r.first_diff {
            None => "same".to_string(),
            Some(i) => format!(
                "differs from switch {i} on ({} vs {})",
                r.events,
                reference.len()
            ),
        };
        md += &format!(
            "| {} | {:.3} | {:.2} | {:.2e} | {:.2e} | {} |\n",
            r.method.label(),
            r.time * 1e3,
            r.time / t_ref,
            r.err_tau,
            r.err_v,
            seq
        );
    }
    (rows, md)
}

fn model_with_elements(e: usize) -> System {
    // The model docs/performance.md was measured on (force at node 2, FE omega0).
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

fn scaling_table() -> String {
    const OMEGA: f64 = 6.505;
    const PERIODS: u64 = 50;
    let tp = std::f64::consts::TAU / OMEGA;
    let mut md = format!(
        "omega = {OMEGA}, {PERIODS} forcing periods from rest; contact node 3e/4, force node e/2; \
\n\n\
         | elements | dof | pieces / period | exact: us / period | probes / piece | growth | Newmark T/1024: us / period | growth |\n\
         |---|---|---|---|---|---|---|---|\n"
    );
    let mut prev: Option<(f64, f64)> = None;
    for e in [4usize, 8, 16, 32] {
        let sys = model_with_elements(e);
        let mut ex = ExactIntegrator::new(&sys, OMEGA).unwrap();
        run_integrator(&mut ex, &sys, PERIODS);
        let c = ex.counters;
        let ppp = c.probes as f64 / c.pieces as f64;
        let pieces = c.pieces as f64 / PERIODS as f64;
        let te = time_min(|| {
            black_box(run_integrator(&mut ex, &sys, PERIODS));
        }) / PERIODS as f64;
        let mut nm = NewmarkIntegrator::new(&sys, OMEGA, tp / 1024.0).unwrap();
        let tn = time_min(|| {
            black_box(run_integrator(&mut nm, &sys, PERIODS));
        }) / PERIODS as f64;
        let (ge, gn) = prev
            .map(|(a, b)| (format!("{:.2}x", te / a), format!("{:.2}x", tn / b)))
            .unwrap_or(("-".into(), "-".into()));
        md += &format!(
            "| {e} | {} | {pieces:.1} | {:.1} | {ppp:.2} | {ge} | {:.1} | {gn} |\n",
            sys.ndof(),
            te * 1e6,
            tn * 1e6
        );
        prev = Some((te, tn));
    }
    md
}

fn check(rows: &[Row]) {
    let find = |m: &dyn Fn(&Method) -> bool| rows.iter().find(|r| m(&r.method)).expect("row");
    let rk12 = find(&|m| matches!(m, Method::Rk(t) if *t == 1e-12));
    assert!(
        rk12.first_diff.is_none() && rk12.err_tau < 1e-8,
        "RK 1e-12 vs exact: {:e}",
        rk12.err_tau
    );
    let n1 = find(&|m| matches!(m, Method::Newmark(1024)));
    let n4 = find(&|m| matches!(m, Method::Newmark(4096)));
    assert!(n1.first_diff.is_none() && n4.first_diff.is_none());
    assert!(
        n1.err_tau / n4.err_tau > 8.0,
        "Newmark order: {:e} -> {:e}",
        n1.err_tau,
        n4.err_tau
    );
    let rk8 = find(&|m| matches!(m, Method::Rk(t) if *t == 1e-8));
    assert!(
        rows[0].time < rk8.time,
        "exact {} s vs RK 1e-8 {} s",
        rows[0].time,
        rk8.time
    );
}

fn figure(cases: &[(f64, &[Row])]) -> String {
    let mut series = Vec::new();
    for (omega, rows) in cases {
        // One colour per method (black exact, red Newmark, blue DP5(4)), one line style per case.
        for (color, (name, pick)) in [
            (
                "exact",
                (|m: &Method| matches!(m, Method::Exact(_))) as fn(&Method) -> bool,
            ),
            ("Newmark", |m: &Method| matches!(m, Method::Newmark(_))),
            ("DP5(4)", |m: &Method| matches!(m, Method::Rk(_))),
        ]
        .into_iter()
        .enumerate()
        {
            // The reference row has zero error against itself: plot it at 1e-16 (round-off).
            let points: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| pick(&r.method) && r.first_diff.is_none())
                .map(|r| (r.err_tau.max(1e-16).log10(), (r.time * 1e3).log10()))
                .collect();
            series.push(Series {
                points,
                style: if *omega == cases[0].0 {
                    Style::Solid
                } else {
                    Style::Dashed
                },
                color,
                label: format!("{name}, omega = {omega}"),
            });
        }
    }
    let fig = Figure {
        x_range: None,
        y_range: None,
        log_y: false,
        title: "Work-precision, default beam (solid 6.505 / 100 periods, dashed 5.0 / 10 periods)"
            .into(),
        xlabel: "log10 max event-time error (tau units; reference plotted at 1e-16)".into(),
        ylabel: "log10 run time (ms)".into(),
        series,
    };
    render_svg(&fig).expect("svg")
}

fn bench(c: &mut Criterion) {
    if std::env::var("VI_WP_SCALING_ONLY").is_ok_and(|v| v == "1") {
        eprintln!("\n{}", scaling_table());
        return;
    }
    // The model docs/performance.md was measured on (force at node 2, FE omega0).
    let sys = ModelConfig::uncalibrated().build().unwrap();
    let cases: [(f64, u64); 2] = [(6.505, 100), (5.0, 10)];
    let mut all_md = String::new();
    let mut all_rows = Vec::new();
    for (omega, periods) in cases {
        let (rows, md) = work_precision_table(&sys, omega, periods);
        eprintln!("\n{md}");
        all_md += &md;
        all_md += "\n";
        all_rows.push((omega, rows));
    }
    check(&all_rows[0].1);
    let sc = scaling_table();
    eprintln!("\n{sc}");
    all_md += &sc;
    if let Ok(dir) = std::env::var("VI_WP_OUT") {
        let refs: Vec<(f64, &[Row])> = all_rows.iter().map(|(w, r)| (*w, r.as_slice())).collect();
        std::fs::write(format!("{dir}/work_precision.svg"), figure(&refs)).expect("write svg");
        std::fs::write(format!("{dir}/work_precision.md"), &all_md).expect("write md");
    }

    let mut g = c.benchmark_group("work_precision");
    for (omega, periods) in cases {
        for m in methods() {
            g.bench_function(format!("omega_{omega}/{}", m.key()), |b| {
                b.iter(|| black_box(run(m, &sys, omega, periods).len()))
            });
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(Duration::from_secs(2)).warm_up_time(Duration::from_millis(500));
    targets = bench
}
criterion_main!(benches);
