//! `reduction_workrates`: the per-face work-rates (eq. 9) of the many-site rod, full model
//! against its Craig-Bampton reductions (`model::reduction`), as statistics of one long run
//! each: the 80-element, 8-site rod is chaotic at omega = 6.5 (and has no motion of period 8 or
//! less over omega = 2-12 at force amplitudes 1.5, 3 and 6), so a reduced model's run parts from
//! the full one's within a few periods and the two can only agree as means. Each run: `transient` periods from rest, then
//! [`BATCHES`] batches of `batch` periods; per face the mean work-rate with its 95 %
//! batch-means interval (Hall's skewness-corrected one, [`Estimate::of_skewed_batches`], as
//! `random` reports it). Per reduced model and face: the relative difference of the means
//! against the full model's, and the resolution of that comparison, the two intervals' half
//! widths combined (`sqrt(h_full^2 + h_red^2) / mean_full`): a difference below it is not a
//! measured error. `docs/performance.md` ("The reduced model's work-rates on the chaotic
//! 8-site rod") quotes its table.
//!
//! Environment: `VI_RW_CASE="e:s"` (default `80:8`, the rod of `sites_scaling`),
//! `VI_RW_OMEGA` (6.5), `VI_RW_TRANSIENT` (200), `VI_RW_BATCH` (periods per batch, 1000),
//! `VI_RW_MODES` (`"8,16"`), `VI_RW_RESIDUALS` (`1`: the reduced models with the residual
//! shapes, `reduction.residuals`), `VI_RW_SETS` (extra `--set` values, space-separated),
//! `VI_RW_TABLE_MIB` (the full model's table bound, default 4096: the 8-site rod enters ~350
//! states of ~2.5 MB each, `STATE_TABLES_BYTES`). Run `cargo bench --bench reduction_workrates`.

use std::time::Instant;
use vibroimpact::integrate::exact::ExactIntegrator;
use vibroimpact::integrate::{State, Time};
use vibroimpact::model::reduction::reduce;
use vibroimpact::model::System;
use vibroimpact::random::stats::{Estimate, BATCHES};
use vibroimpact::wear::work_until;

#[path = "support/site_rod.rs"]
mod site_rod;
use site_rod::site_rod;

#[path = "support/env.rs"]
mod env;
use env::env_or;

/// The run of one model: per face its estimate, and the run's seconds.
struct Run {
    rates: Vec<Estimate>,
    seconds: f64,
}

fn run(sys: &System, omega: f64, transient: u64, batch: u64, table_mib: usize) -> Run {
    let t0 = Instant::now();
    let mut integ = ExactIntegrator::new(sys, omega)
        .unwrap()
        .with_table_bytes(table_mib << 20);
    let mut st = State::at_rest(sys);
    work_until(&mut integ, &mut st, Time::period_start(transient)).unwrap();
    let mut per_face: Vec<Vec<f64>> = vec![Vec::new(); sys.faces().count()];
    for b in 1..=BATCHES as u64 {
        let w = work_until(
            &mut integ,
            &mut st,
            Time::period_start(transient + b * batch),
        )
        .unwrap();
        for (f, r) in per_face.iter_mut().zip(w.rates()) {
            f.push(r);
        }
    }
    Run {
        rates: per_face
            .iter()
            .map(|b| Estimate::of_skewed_batches(b))
            .collect(),
        seconds: t0.elapsed().as_secs_f64(),
    }
}

fn half(e: &Estimate) -> f64 {
    (e.hi - e.lo) / 2.0
}

fn main() {
    let case = std::env::var("VI_RW_CASE").unwrap_or_else(|_| "80:8".into());
    let (e, s) = case.split_once(':').expect("VI_RW_CASE: e:s");
    let (e, s): (usize, usize) = (e.parse().unwrap(), s.parse().unwrap());
    let omega: f64 = env_or("VI_RW_OMEGA", 6.5);
    let transient: u64 = env_or("VI_RW_TRANSIENT", 200);
    let batch: u64 = env_or("VI_RW_BATCH", 1000);
    let table_mib: usize = env_or("VI_RW_TABLE_MIB", 4096);
    let residuals = std::env::var("VI_RW_RESIDUALS").is_ok_and(|v| v == "1");
    let modes: Vec<usize> = std::env::var("VI_RW_MODES")
        .unwrap_or_else(|_| "8,16".into())
        .split(',')
        .filter_map(|m| m.parse().ok())
        .collect();
    let extra: Vec<String> = std::env::var("VI_RW_SETS")
        .map(|s| s.split_whitespace().map(String::from).collect())
        .unwrap_or_default();
    let sys = site_rod(e, s, &extra);
    let faces: Vec<String> = sys.faces().map(|f| f.to_string()).collect();
    let full = run(&sys, omega, transient, batch, table_mib);
    let reduced: Vec<(usize, Run)> = modes
        .iter()
        .map(|&m| {
            (
                m,
                run(
                    &reduce(&sys, m, residuals).unwrap().system,
                    omega,
                    transient,
                    batch,
                    256,
                ),
            )
        })
        .collect();
    println!(
        "{e} elements, {s} sites, omega {omega}, periods {transient} + {BATCHES} x {batch}, residual shapes {residuals}; seconds: full {:.1}{}",
        full.seconds,
        reduced
            .iter()
            .map(|(m, r)| format!(", m = {m} {:.1}", r.seconds))
            .collect::<String>()
    );
    print!("| face | full: work-rate [95 %] |");
    for (m, _) in &reduced {
        print!(" m = {m}: work-rate | rel. diff | resolution |");
    }
    println!();
    println!("|---|---|{}", "---|---|---|".repeat(reduced.len()));
    let top = full.rates.iter().map(|r| r.mean).fold(0.0, f64::max);
    let mut worst = vec![(0.0f64, 0.0f64); reduced.len()];
    for (i, face) in faces.iter().enumerate() {
        let f = &full.rates[i];
        if f.mean <= 1e-3 * top {
            continue;
        }
        print!("| {face} | {:.4e} [{:.4e}, {:.4e}] |", f.mean, f.lo, f.hi);
        for (k, (_, r)) in reduced.iter().enumerate() {
            let g = &r.rates[i];
            let diff = (g.mean - f.mean) / f.mean;
            let res = half(f).hypot(half(g)) / f.mean;
            worst[k] = (worst[k].0.max(diff.abs()), worst[k].1.max(res));
            print!(" {:.4e} | {diff:+.2e} | {res:.2e} |", g.mean);
        }
        println!();
    }
    for ((m, _), (d, r)) in reduced.iter().zip(&worst) {
        println!("m = {m}: largest |rel. diff| {d:.2e}, largest resolution {r:.2e}");
    }
}
