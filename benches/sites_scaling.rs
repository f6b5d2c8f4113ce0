//! `sites_scaling`: the cost per forcing period of the exact integrator against the number of
//! elements and of two-sided contact sites (omega = 6.5, from rest), with the work counters that
//! explain it: distinct contact states entered, state tables built (rebuilt ones included),
//! eigendecompositions computed, switches per period. `docs/performance.md` ("A full-length
//! rod") quotes its table.
//!
//! Sites: `s` two-sided sites (gaps 1) at nodes `e k / s`, `k = 1..s` (the site list of
//! `--set contacts.K.node`); the force stays at the default position.
//!
//! Environment: `VI_SS_CASES="e:s,e:s,..."` (default `80:1,80:8`), `VI_SS_PERIODS` (default
//! 200), `VI_SS_MODES` (`reduction.modes`, default 0 = full model).
//! Run `cargo bench --bench sites_scaling`.

use std::collections::HashSet;
use std::time::Instant;
use vibroimpact::integrate::exact::{eigendecompositions_total, ExactIntegrator};
use vibroimpact::integrate::{run_until, State, Time};
use vibroimpact::model::{FaceSet, ModelConfig, System};
use vibroimpact::scene::apply_sets;

const OMEGA: f64 = 6.5;

fn system(elements: usize, sites: usize, extra: &[String]) -> System {
    let mut sets = vec![format!("beam.elements={elements}")];
    for k in 1..=sites {
        let node = elements * k / sites;
        if k == sites {
            sets.push(format!("contact.node={node}"));
        } else {
            sets.push(format!("contacts.{k}.node={node}"));
        }
    }
    sets.extend(extra.iter().cloned());
    let mut cfg = ModelConfig::default();
    apply_sets(&mut cfg, &sets).unwrap();
    cfg.build().unwrap()
}

fn main() {
    let cases = std::env::var("VI_SS_CASES").unwrap_or_else(|_| "80:1,80:8".into());
    let periods: u64 = std::env::var("VI_SS_PERIODS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    let extra: Vec<String> = std::env::var("VI_SS_SETS")
        .map(|s| s.split_whitespace().map(String::from).collect())
        .unwrap_or_default();
    println!("| elements | sites | periods | switches / period | states entered | tables built | eigendecompositions | set-up + run (s) | ms / period | us / switch |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for case in cases.split(',') {
        let (e, s) = case.split_once(':').expect("e:s");
        let (e, s): (usize, usize) = (e.parse().unwrap(), s.parse().unwrap());
        let t0 = Instant::now();
        let sys = system(e, s, &extra);
        let eig0 = eigendecompositions_total();
        let mut integ = ExactIntegrator::new(&sys, OMEGA).unwrap();
        let mut st = State::at_rest(&sys);
        let mut states: HashSet<FaceSet> = HashSet::new();
        states.insert(st.faces);
        let mut switches = 0u64;
        run_until(&mut integ, &mut st, Time::period_start(periods), |_, s| {
            switches += 1;
            states.insert(s.faces);
        })
        .unwrap();
        let dt = t0.elapsed().as_secs_f64();
        println!(
            "| {e} | {s} | {periods} | {:.1} | {} | {} | {} | {:.3} | {:.3} | {:.1} |",
            switches as f64 / periods as f64,
            states.len(),
            integ.decomposed_states(),
            eigendecompositions_total() - eig0,
            dt,
            1e3 * dt / periods as f64,
            1e6 * dt / switches.max(1) as f64,
        );
    }
}
