//! Work the exact integrator skips, proven by its counters (`SearchCounters`,
//! `ExactIntegrator::decomposed_states`), not by timings (skip what a task doesn't need):
//!
//! - no state-transition matrix unless a Jacobian is asked for: `PoincareMap::iterate` without
//!   a Jacobian multiplies no piece STM (`stm_products == 0`), with one it multiplies one per
//!   piece;
//! - no eigendecomposition of a contact state the run never enters: a new integrator has none,
//!   a run in free flight before the first impact has one (Free), a run through impacts on both
//!   stops has three;
//! - the split bound of the switch search takes fewer probes per piece on the period-one orbit
//!   than the global bound it replaced (9.90 per piece on this run, measured beside it before the
//!   global bound was removed, `docs/performance.md`; the split bound measured 7.14, and the
//!   switch times of the two agreed to 5.1e-13);
//! - on that orbit a contact piece takes about twice the probes of a free-flight one.

use vibroimpact::integrate::exact::ExactIntegrator;
use vibroimpact::integrate::{run_until, State, Time};
use vibroimpact::model::{ModelConfig, System};
use vibroimpact::poincare::{PoincareMap, SectionKind};

const OMEGA: f64 = 6.505;

/// The beam of `elements` elements with a two-sided site (both gaps `gap`) at each of `nodes`.
fn beam_with_sites(elements: usize, nodes: impl Iterator<Item = usize>, gap: f64) -> System {
    let mut cfg = ModelConfig::default();
    let mut sets = vec![format!("beam.elements={elements}")];
    for (k, node) in nodes.enumerate() {
        sets.push(format!("contacts.{k}.node={node}"));
        sets.push(format!("contacts.{k}.gap_pos={gap}"));
        sets.push(format!("contacts.{k}.gap_neg={gap}"));
    }
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    vibroimpact::scene::apply_sets(&mut cfg, &sets).unwrap();
    cfg.build().unwrap()
}

#[test]
fn no_stm_without_jacobian() {
    let sys = ModelConfig::uncalibrated().build().unwrap();
    let mut map = PoincareMap::new(&sys, OMEGA, SectionKind::Stroboscopic).unwrap();
    let mut st = State::at_rest(&sys);
    map.iterate(&mut st, 20, false, |_| {}).unwrap();
    let c = map.integrator().counters;
    assert!(c.pieces > 20, "pieces {}", c.pieces);
    assert_eq!(c.stm_products, 0, "STM products without a Jacobian");
    let before = c.pieces;
    map.iterate(&mut st, 1, true, |_| {}).unwrap();
    let c = map.integrator().counters;
    assert_eq!(
        c.stm_products,
        c.pieces - before,
        "one STM product per piece with a Jacobian"
    );
}

#[test]
fn states_are_decomposed_on_first_entry_only() {
    let sys = ModelConfig::uncalibrated().build().unwrap();
    let mut integ = ExactIntegrator::new(&sys, OMEGA).unwrap();
    assert_eq!(
        integ.decomposed_states(),
        0,
        "nothing decomposed at construction"
    );
    let mut st = State::at_rest(&sys);
    // From rest the first impact comes after several tenths of a period; 0.01 T is free flight.
    let tp = std::f64::consts::TAU / OMEGA;
    let mut events = 0;
    run_until(
        &mut integ,
        &mut st,
        Time::ZERO.add(0.01 * tp, tp),
        |_, _| events += 1,
    )
    .unwrap();
    assert_eq!(events, 0);
    assert_eq!(integ.decomposed_states(), 1, "only the free state entered");
    let mut sites = [false; 2];
    run_until(&mut integ, &mut st, Time::period_start(50), |e, _| {
        sites[e.paper_site() as usize - 1] = true
    })
    .unwrap();
    assert_eq!(sites, [true, true], "the orbit impacts both stops");
    assert_eq!(integ.decomposed_states(), 3);
}

#[test]
fn split_bound_takes_fewer_probes_than_the_global_one_did() {
    /// Probes per piece of the removed global bound on this run (`docs/performance.md`).
    const GLOBAL_PROBES_PER_PIECE: f64 = 9.90;
    let sys = ModelConfig::uncalibrated().build().unwrap();
    let mut integ = ExactIntegrator::new(&sys, OMEGA).unwrap();
    let mut st = State::at_rest(&sys);
    let mut n = 0;
    run_until(&mut integ, &mut st, Time::period_start(300), |_, _| n += 1).unwrap();
    let c = integ.counters;
    let ps = c.probes as f64 / c.pieces as f64;
    println!("{n} switches; probes per piece {ps:.2} (global bound: {GLOBAL_PROBES_PER_PIECE})");
    assert_eq!(
        c.pieces,
        n + 1,
        "one modal start per piece, one piece per switch"
    );
    assert!(
        ps < 0.8 * GLOBAL_PROBES_PER_PIECE,
        "split bound: {ps} probes per piece"
    );
}

/// Where the probes go on the period-one orbit (one impact on each stop per period, so half
/// the pieces are in contact): a free-flight piece takes 5 probes, a contact piece 9 (this
/// test prints 5.00 and 8.96 for periods 300-400, `docs/performance.md`, fifth session). The engaged counters
/// are a part of the totals; the split is the figure the next bound must improve on.
#[test]
fn contact_pieces_take_the_most_probes() {
    let sys = ModelConfig::uncalibrated().build().unwrap();
    let mut integ = ExactIntegrator::new(&sys, OMEGA).unwrap();
    let mut st = State::at_rest(&sys);
    run_until(&mut integ, &mut st, Time::period_start(300), |_, _| {}).unwrap();
    let before = integ.counters;
    let mut n = 0;
    run_until(&mut integ, &mut st, Time::period_start(400), |_, _| n += 1).unwrap();
    let c = integ.counters;
    let pieces = c.pieces - before.pieces;
    let engaged = c.engaged_pieces - before.engaged_pieces;
    let free_probes = (c.probes - c.engaged_probes) - (before.probes - before.engaged_probes);
    let engaged_probes = c.engaged_probes - before.engaged_probes;
    assert!(engaged <= pieces && engaged_probes <= c.probes - before.probes);
    // On the orbit: 4 switches per period, every other piece in contact (one per stop); the
    // run's first piece starts where the transient's last one was cut, so it is counted twice.
    assert_eq!(n, 400, "switches of 100 periods on the orbit");
    assert_eq!(pieces, n + 1, "one piece per switch, and the first");
    assert!(
        engaged == n / 2 || engaged == n / 2 + 1,
        "{engaged} contact pieces of {pieces}"
    );
    let (pf, pe) = (
        free_probes as f64 / (pieces - engaged) as f64,
        engaged_probes as f64 / engaged as f64,
    );
    println!("probes per piece: free flight {pf:.2}, in contact {pe:.2}");
    assert!(
        (4.5..5.5).contains(&pf),
        "free flight: {pf} probes per piece"
    );
    assert!(
        (8.5..9.5).contains(&pe),
        "in contact: {pe} probes per piece"
    );
}

/// The bound on the tables held (`ExactIntegrator::with_table_bytes`): a beam with four
/// two-sided sites enters many states; with room for about two tables it drops and rebuilds
/// them, holds no more than the bound, and switches at the same times, in the same states, to
/// the same final state, bit for bit, as the integrator that keeps every table.
#[test]
fn the_table_bound_drops_and_rebuilds_without_changing_a_bit() {
    let sys = beam_with_sites(8, (0..4).map(|k| 2 * k + 2), 0.05);
    let omega = 6.5;
    let run = |integ: &mut ExactIntegrator| {
        let mut st = State::at_rest(&sys);
        let mut ev = Vec::new();
        run_until(integ, &mut st, Time::period_start(6), |e, s| {
            ev.push((
                e.face,
                e.tau.to_bits(),
                s.faces,
                s.y.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            ))
        })
        .unwrap();
        (ev, st.y.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
    };
    let mut all = ExactIntegrator::new(&sys, omega).unwrap();
    let kept = run(&mut all);
    let one = all.table_bytes_held() / all.decomposed_states();
    let budget = 2 * one + one / 2;
    let mut bounded = ExactIntegrator::new(&sys, omega)
        .unwrap()
        .with_table_bytes(budget);
    let dropped = run(&mut bounded);
    assert!(
        all.decomposed_states() > 3,
        "{} states",
        all.decomposed_states()
    );
    assert!(
        bounded.decomposed_states() > all.decomposed_states(),
        "tables rebuilt: {} against {}",
        bounded.decomposed_states(),
        all.decomposed_states()
    );
    assert!(bounded.table_bytes_held() <= budget);
    assert_eq!(kept, dropped, "the same run to the bit");
}

/// Only the sites that are due are probed (`ExactIntegrator::probe_every_site`, the search's
/// module docs): a 16-element beam with eight two-sided sites, from rest over 4 periods. The
/// economical search evaluates fewer than half of the site sums the search probing every site
/// does (2.8 per probe against 8 here), and finds the same switches: the same faces in the same
/// order, the times within `1e-11` (round-off of the Newton landings, taken from other probe
/// times, grown over the 200 switches of a contact-rich transient; measured 4.8e-13).
#[test]
fn only_the_sites_due_are_probed() {
    let sys = beam_with_sites(16, (0..8).map(|k| 2 * k + 2), 0.5);
    let run = |every: bool| {
        let mut integ = ExactIntegrator::new(&sys, 6.5)
            .unwrap()
            .probe_every_site(every);
        let mut st = State::at_rest(&sys);
        let mut ev = Vec::new();
        run_until(&mut integ, &mut st, Time::period_start(4), |e, _| {
            ev.push((e.face, e.tau))
        })
        .unwrap();
        (ev, integ.counters)
    };
    let (every, ce) = run(true);
    let (due, cd) = run(false);
    assert!(every.len() > 50, "{} switches", every.len());
    assert_eq!(ce.site_probes, 8 * ce.probes, "every site at every probe");
    let per_probe = cd.site_probes as f64 / cd.probes as f64;
    assert!(per_probe < 4.0, "{per_probe:.2} site sums per probe");
    assert_eq!(
        every.iter().map(|e| e.0).collect::<Vec<_>>(),
        due.iter().map(|e| e.0).collect::<Vec<_>>(),
        "the same switches"
    );
    let worst = every
        .iter()
        .zip(&due)
        .map(|(a, b)| (a.1 - b.1).abs())
        .fold(0.0f64, f64::max);
    assert!(worst < 1e-11, "switch times differ by {worst:.2e}");
    eprintln!(
        "{} switches, {per_probe:.2} site sums per probe, probes {} / {}, times within {worst:.2e}",
        every.len(),
        cd.probes,
        ce.probes
    );
}

/// The process-wide default bound (`set_default_table_mib`, the command line's
/// `VIBROIMPACT_TABLE_MIB`) is the bound of the integrators built after it is set: a 32-element
/// beam with eight two-sided sites (gaps 0.05) enters more states in 3 periods than 16 MiB of
/// its tables (~0.45 MB each) hold, so under that default it holds at most 16 MiB and rebuilds,
/// and switches as the unbounded integrator does, bit for bit. Values outside
/// `TABLE_MIB_RANGE` are refused naming the key. The default is restored at the end (tests
/// running meanwhile in this binary may build under it: it changes their time, not a bit).
#[test]
fn the_default_table_bound_applies_to_integrators_built_after_it() {
    use vibroimpact::integrate::exact::{
        default_table_bytes, set_default_table_mib, STATE_TABLES_BYTES, TABLE_MIB_RANGE,
    };
    use vibroimpact::integrate::IntegrateError;
    let sys = beam_with_sites(32, (0..8).map(|k| 4 * k + 4), 0.05);
    let run = |integ: &mut ExactIntegrator| {
        let mut st = State::at_rest(&sys);
        let mut ev = Vec::new();
        run_until(integ, &mut st, Time::period_start(3), |e, _| {
            ev.push((e.face, e.tau.to_bits()))
        })
        .unwrap();
        ev
    };
    for bad in [0, TABLE_MIB_RANGE.0 - 1, TABLE_MIB_RANGE.1 + 1] {
        match set_default_table_mib(bad) {
            Err(IntegrateError::InvalidParameter { key, .. }) => assert_eq!(key, "table_memory"),
            other => panic!("{bad} MiB: {other:?}"),
        }
    }
    assert_eq!(
        default_table_bytes(),
        STATE_TABLES_BYTES,
        "refused values change nothing"
    );
    let mut all = ExactIntegrator::new(&sys, 6.5)
        .unwrap()
        .with_table_bytes(usize::MAX);
    let kept = run(&mut all);
    set_default_table_mib(16).unwrap();
    let mut bounded = ExactIntegrator::new(&sys, 6.5).unwrap();
    set_default_table_mib(STATE_TABLES_BYTES >> 20).unwrap();
    let dropped = run(&mut bounded);
    assert!(
        all.table_bytes_held() > 16 << 20,
        "the unbounded run holds {} bytes",
        all.table_bytes_held()
    );
    assert!(bounded.table_bytes_held() <= 16 << 20);
    assert!(bounded.decomposed_states() > all.decomposed_states());
    assert_eq!(kept, dropped, "the same run to the bit");
    // The process-wide cache follows the bound, a quarter of it, never below its own; at the
    // default bound it is its own.
    use vibroimpact::integrate::exact::{eigen_cache_bytes, EIGEN_CACHE_BYTES};
    set_default_table_mib(16).unwrap();
    assert_eq!(eigen_cache_bytes(), EIGEN_CACHE_BYTES);
    set_default_table_mib(4096).unwrap();
    assert_eq!(eigen_cache_bytes(), 1 << 30);
    set_default_table_mib(STATE_TABLES_BYTES >> 20).unwrap();
    assert_eq!(eigen_cache_bytes(), EIGEN_CACHE_BYTES);
}
