//! `newton`: Newton solves per second for the period-one orbit of the uncalibrated beam at
//! omega = 6.505 on the impact section Sigma, with the analytic map Jacobian (products of the
//! pieces' state-transition matrices, the default) against central finite differences
//! (`JacobianKind::FiniteDifference`, `2 dim` extra map evaluations per Jacobian).
//!
//! Each solve starts from the converged fixed point with every reduced coordinate perturbed by
//! `1e-4 max(1, |u_j|)` (alternating signs): close enough that both variants converge in a
//! few quadratic steps, far enough that every solve needs Jacobians. Before the timing the bench
//! prints the iterations, residuals and the distance of both solutions from the fixed point,
//! and the ratio of the two solve times measured here (minimum over repeated solves) in one
//! run. `cargo bench --bench newton`.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::time::{Duration, Instant};
use vibroimpact::integrate::State;
use vibroimpact::model::ModelConfig;
use vibroimpact::orbit::{self, JacobianKind, NewtonSettings};
use vibroimpact::poincare::{PoincareMap, SectionKind};

const OMEGA: f64 = 6.505;

/// Minimum wall time of `f` over at least 5 runs or 0.5 s.
fn time_min(mut f: impl FnMut()) -> f64 {
    let start = Instant::now();
    let mut best = f64::INFINITY;
    let mut runs = 0;
    while runs < 5 || (start.elapsed() < Duration::from_millis(500) && runs < 200) {
        let t = Instant::now();
        f();
        best = best.min(t.elapsed().as_secs_f64());
        runs += 1;
    }
    best
}

fn bench(c: &mut Criterion) {
    // The model docs/performance.md was measured on (force at node 2, FE omega0).
    let sys = ModelConfig::uncalibrated().build().unwrap();
    let mut map = PoincareMap::new(&sys, OMEGA, SectionKind::Impact).unwrap();
    let guess = orbit::transient_guess(&mut map, &State::at_rest(&sys), 300).unwrap();
    let (fixed, _) = orbit::solve(&mut map, &guess, 1, &NewtonSettings::default()).unwrap();
    let base = fixed.start.time.period;
    let mut u = fixed.coords.clone();
    for j in 0..u.len() {
        let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
        u[j] += sign * 1e-4 * u[j].abs().max(1.0);
    }
    let start: State = map
        .state_from(&u, base)
        .expect("perturbed point on the section");
    let analytic = NewtonSettings::default();
    let fd = NewtonSettings {
        jacobian: JacobianKind::FiniteDifference,
        ..NewtonSettings::default()
    };

    let mut times = Vec::new();
    for (name, s) in [("analytic", analytic), ("finite_difference", fd)] {
        let (o, info) = orbit::solve_with_periods(&mut map, &start, 1, fixed.periods, &s).unwrap();
        let dist = (&o.coords - &fixed.coords).amax();
        let t = time_min(|| {
            black_box(orbit::solve_with_periods(&mut map, &start, 1, fixed.periods, &s).unwrap());
        });
        eprintln!(
            "newton/{name}: {} iterations, residual {:.2e}, |u - u*|_inf = {dist:.2e}, {:.3} ms per solve, {:.0} solves/s",
            info.iterations,
            info.residual,
            t * 1e3,
            1.0 / t
        );
        times.push(t);
    }
    eprintln!(
        "newton: finite-difference / analytic time per solve = {:.2} (one run)",
        times[1] / times[0]
    );

    let mut g = c.benchmark_group("newton");
    for (name, s) in [("analytic", analytic), ("finite_difference", fd)] {
        g.bench_function(name, |b| {
            b.iter(|| {
                black_box(
                    orbit::solve_with_periods(&mut map, &start, 1, fixed.periods, &s)
                        .unwrap()
                        .1,
                )
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(Duration::from_secs(2)).warm_up_time(Duration::from_millis(500));
    targets = bench
}
criterion_main!(benches);
