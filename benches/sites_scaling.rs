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
//! 200), `VI_SS_MODES="m,m,..."`: also the Craig-Bampton reduced model with `m` fixed-interface
//! modes (`model::reduction`), each row with its errors against the full model over the
//! switches both have before their face sequences part: max |tau - tau_full|, max |v -
//! v_full| (`v` the site's velocity at the switch, the impact velocity on entering), and the
//! number of switches that agree. `VI_SS_SEARCH="due,every"` (default `due`): the switch
//! searches to run, each a row: `due` probes only the sites whose proven root-free step ran out
//! (the integrator's default), `every` probes every site at every probe
//! (`ExactIntegrator::probe_every_site`, the eager search it replaced); the column "site sums /
//! probe" counts the sites evaluated per probe. `VI_SS_FULL=0`: no full-model row (the
//! reduced rows' error columns then read `-`), for long reduced runs of a large rod.
//! `VI_SS_RESIDUALS=1`: the reduced models carry the residual shapes (`reduction.residuals`,
//! `model::reduction::residual_shapes`).
//! `VI_SS_TABLE_MIB`: the integrator's bound on its state tables in MiB (default
//! `STATE_TABLES_BYTES`, `ExactIntegrator::with_table_bytes`). `VI_SS_PRODUCTS=1`: after the
//! full row, the full model again with the frequent switches by transition products, as
//! `simulate` runs it (`ExactIntegrator::with_switch_states(false)`; model "full, products",
//! its error columns against the full row up to where the chaotic motions part).
//! Run `cargo bench --bench sites_scaling`.

use std::collections::HashSet;
use std::time::Instant;
use vibroimpact::integrate::exact::{eigendecompositions_total, ExactIntegrator};
use vibroimpact::integrate::{run_until, State, Time};
use vibroimpact::model::reduction::reduce;
use vibroimpact::model::{FaceSet, System};

#[path = "support/site_rod.rs"]
mod site_rod;
use site_rod::site_rod;

const OMEGA: f64 = 6.5;

fn main() {
    let cases = std::env::var("VI_SS_CASES").unwrap_or_else(|_| "80:1,80:8".into());
    let residuals = std::env::var("VI_SS_RESIDUALS").is_ok_and(|v| v == "1");
    let periods: u64 = std::env::var("VI_SS_PERIODS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    let extra: Vec<String> = std::env::var("VI_SS_SETS")
        .map(|s| s.split_whitespace().map(String::from).collect())
        .unwrap_or_default();
    let modes: Vec<usize> = std::env::var("VI_SS_MODES")
        .map(|s| s.split(',').filter_map(|m| m.parse().ok()).collect())
        .unwrap_or_default();
    let searches: Vec<bool> = std::env::var("VI_SS_SEARCH")
        .unwrap_or_else(|_| "due".into())
        .split(',')
        .map(|s| match s {
            "due" => false,
            "every" => true,
            other => panic!("VI_SS_SEARCH: `{other}` is not `due` or `every`"),
        })
        .collect();
    let with_full = std::env::var("VI_SS_FULL").map_or(true, |v| v != "0");
    let products = std::env::var("VI_SS_PRODUCTS").is_ok_and(|v| v == "1");
    println!("| elements | sites | model | search | periods | switches / period | site sums / probe | states entered | tables built | eigendecompositions | set-up + run (s) | ms / period | us / switch | err tau | err v | switches agreeing |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for case in cases.split(',') {
        let (e, s) = case.split_once(':').expect("e:s");
        let (e, s): (usize, usize) = (e.parse().unwrap(), s.parse().unwrap());
        for &every in &searches {
            let t0 = Instant::now();
            let sys = site_rod(e, s, &extra);
            let full = with_full.then(|| row(&sys, (e, s, every), "full", periods, t0, None));
            if products && with_full {
                let (t0, label) = (Instant::now(), "full, products");
                row(&sys, (e, s, every), label, periods, t0, full.as_deref());
            }
            for &m in &modes {
                let t0 = Instant::now();
                let r = reduce(&sys, m, residuals).unwrap();
                let name = match r.residual_omega2.len() {
                    0 => format!("reduced m = {m}"),
                    a => format!("reduced m = {m} + {a} residuals"),
                };
                row(
                    &r.system,
                    (e, s, every),
                    &name,
                    periods,
                    t0,
                    full.as_deref(),
                );
            }
        }
    }
}

/// Integrate, print the row; the switches (face slot, tau, v). `case`: elements, sites, and
/// whether the search probes every site.
fn row(
    sys: &System,
    (e, s, every): (usize, usize, bool),
    label: &str,
    periods: u64,
    t0: Instant,
    reference: Option<&[(usize, f64, f64)]>,
) -> Vec<(usize, f64, f64)> {
    let eig0 = eigendecompositions_total();
    let mut integ = ExactIntegrator::new(sys, OMEGA)
        .unwrap()
        .probe_every_site(every)
        .with_switch_states(label != "full, products");
    if let Some(mib) = std::env::var("VI_SS_TABLE_MIB")
        .ok()
        .and_then(|m| m.parse::<usize>().ok())
    {
        integ = integ.with_table_bytes(mib << 20);
    }
    let mut st = State::at_rest(sys);
    let mut states: HashSet<FaceSet> = HashSet::new();
    states.insert(st.faces);
    let mut sw = Vec::new();
    run_until(&mut integ, &mut st, Time::period_start(periods), |ev, s| {
        sw.push((ev.face.slot(), ev.tau, ev.v));
        states.insert(s.faces);
    })
    .unwrap();
    let dt = t0.elapsed().as_secs_f64();
    let n = sw.len().max(1) as f64;
    let errs = reference.map_or("- | - | -".to_string(), |r| {
        let agree = r.iter().zip(&sw).take_while(|(a, b)| a.0 == b.0).count();
        let (mut et, mut ev) = (0.0f64, 0.0f64);
        for (a, b) in r.iter().zip(&sw).take(agree) {
            et = et.max((a.1 - b.1).abs());
            ev = ev.max((a.2 - b.2).abs());
        }
        format!("{et:.2e} | {ev:.2e} | {agree} of {}", r.len())
    });
    println!(
        "| {e} | {s} | {label} | {} | {periods} | {:.1} | {:.2} | {} | {} | {} | {:.3} | {:.3} | {:.1} | {errs} |",
        if every { "every" } else { "due" },
        n / periods as f64,
        integ.counters.site_probes as f64 / integ.counters.probes.max(1) as f64,
        states.len(),
        integ.decomposed_states(),
        eigendecompositions_total() - eig0,
        dt,
        1e3 * dt / periods as f64,
        1e6 * dt / n,
    );
    sw
}
