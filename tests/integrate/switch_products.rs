//! Switches without their state (`integrate::exact`'s `products`, `Integrator::set_switch_states`):
//! the transition products `V_B^-1 V_A` of a large many-site model's frequent switches give the
//! full switches' motion to round-off, leave the state unformed only at a switch, and do not
//! depend on the table bound.

use vibroimpact::integrate::exact::ExactIntegrator;
use vibroimpact::integrate::{run_until, Integrator, State, Step, Time};
use vibroimpact::model::{ModelConfig, System};
use vibroimpact::scene::apply_sets;

/// The paper's beam on 32 elements with two-sided sites (gaps 1) at nodes 8, 16, 24 and 32:
/// `2n = 132`, large enough for products (`products::MIN_DIM` = 128).
fn rod() -> System {
    let sets: Vec<String> = [
        "beam.elements=32",
        "contact.node=32",
        "contacts.1.node=8",
        "contacts.2.node=16",
        "contacts.3.node=24",
    ]
    .map(String::from)
    .to_vec();
    let mut cfg = ModelConfig::default();
    apply_sets(&mut cfg, &sets).expect("valid keys");
    cfg.build().expect("builds")
}

const OMEGA: f64 = 6.5;

/// From rest to period `warm` with the products on (so the frequent transitions have theirs),
/// then period by period beside a copy that forms every switch's state: the states at the
/// period starts and every switch agree to round-off. Measured: 1.6e-12 in the first period
/// (the event velocities, relative; the products and the full switch sum in other orders, and
/// the model's eigenvectors amplify that, `eps (w_max / w_1)^2` = 9e-8 here), growing with the
/// chaotic motion about 10x in 3 periods (2.5e-12 by the fifth, 2.3e-10 by the tenth). Over 5
/// periods the bound 1e-9 is 400 times the difference measured, and 1e-6 of what a wrong term
/// of a product gives (without the harmonic particular part the next period is 0.19 off).
#[test]
fn switches_by_product_follow_the_full_switches_to_round_off() {
    let sys = rod();
    let mut lazy = ExactIntegrator::new(&sys, OMEGA)
        .unwrap()
        .with_switch_states(false);
    let mut st = State::at_rest(&sys);
    let warm = 150;
    run_until(&mut lazy, &mut st, Time::period_start(warm), |_, _| {}).unwrap();
    assert!(lazy.counters.products_built > 0, "no product built");
    let mut full = lazy.clone();
    full.set_switch_states(true);
    let mut sf = st.clone();
    let used0 = lazy.counters.product_switches;
    let (mut worst_ev, mut worst_y, mut switches) = (0.0f64, 0.0f64, 0usize);
    for k in warm + 1..=warm + 5 {
        let until = Time::period_start(k);
        let (mut el, mut ef) = (Vec::new(), Vec::new());
        loop {
            match lazy.step(&mut st, until).unwrap() {
                Step::Reached => break,
                Step::Contact(e) => {
                    el.push(e);
                    // A switch by a product leaves the state unformed, a full one forms it.
                    let by_product = st.y.iter().all(|v| v.is_nan());
                    assert!(by_product || st.y.iter().all(|v| v.is_finite()));
                }
                Step::Internal => {}
            }
        }
        run_until(&mut full, &mut sf, until, |e, _| ef.push(*e)).unwrap();
        assert_eq!(el.len(), ef.len(), "switch count of period {k}");
        for (a, b) in el.iter().zip(&ef) {
            assert_eq!((a.face, a.kind), (b.face, b.kind));
            worst_ev = worst_ev.max((a.tau - b.tau).abs());
            worst_ev = worst_ev.max((a.v - b.v).abs() / b.v.abs().max(1.0));
        }
        let scale = sf.y.amax().max(1.0);
        worst_y = worst_y.max((&st.y - &sf.y).amax() / scale);
        println!(
            "period {k}: {} switches, worst {worst_ev:.2e}, state {worst_y:.2e}",
            el.len()
        );
        switches += el.len();
    }
    let used = lazy.counters.product_switches - used0;
    println!(
        "{switches} switches, {used} by product: worst event difference {worst_ev:.2e}, state {worst_y:.2e}"
    );
    // Measured 43 % of them (the rest: transitions not yet taken 64 times).
    assert!(
        3 * used as usize >= switches,
        "{used} of {switches} by product"
    );
    assert!(
        worst_ev <= 1e-9 && worst_y <= 1e-9,
        "{worst_ev:e} {worst_y:e}"
    );
}

/// Which switches take a product depends on the run alone, not on the table bound: with a
/// bound of 16 MiB (the tables of ~40 of the rod's states, so they are dropped and rebuilt)
/// and of 1 GiB the events are the same to the bit.
#[test]
fn the_products_do_not_depend_on_the_table_bound() {
    let sys = rod();
    let run = |bytes: usize| {
        let mut integ = ExactIntegrator::new(&sys, OMEGA)
            .unwrap()
            .with_table_bytes(bytes)
            .with_switch_states(false);
        let mut st = State::at_rest(&sys);
        let mut ev = Vec::new();
        run_until(&mut integ, &mut st, Time::period_start(300), |e, _| {
            ev.push((e.face, e.tau.to_bits(), e.v.to_bits()))
        })
        .unwrap();
        let bits: Vec<u64> = st.y.iter().map(|v| v.to_bits()).collect();
        (
            ev,
            bits,
            integ.counters.product_switches,
            integ.decomposed_states(),
        )
    };
    let (small, big) = (run(16 << 20), run(1 << 30));
    println!(
        "{} switches, {} by product; tables built {} and {}",
        big.0.len(),
        big.2,
        small.3,
        big.3
    );
    assert!(big.2 > 0, "no switch by product");
    assert!(small.3 > big.3, "the small bound rebuilt no table");
    assert_eq!(small.0, big.0);
    assert_eq!(small.1, big.1);
    assert_eq!(small.2, big.2);
}

/// A step of zero length after a switch by product (a switch found at the very end of a step,
/// so that the next step starts at its `until`) forms the state the product left unformed: the
/// same state, to round-off, as the copy that forms every switch's state.
#[test]
fn a_step_of_zero_length_forms_a_switch_left_unformed() {
    let sys = rod();
    let mut lazy = ExactIntegrator::new(&sys, OMEGA)
        .unwrap()
        .with_switch_states(false);
    let mut st = State::at_rest(&sys);
    run_until(&mut lazy, &mut st, Time::period_start(150), |_, _| {}).unwrap();
    let mut full = lazy.clone();
    full.set_switch_states(true);
    let mut sf = st.clone();
    let until = Time::period_start(160);
    // Step both until the lazy one switches by a product.
    let mut found = false;
    for _ in 0..2000 {
        let a = lazy.step(&mut st, until).unwrap();
        let b = full.step(&mut sf, until).unwrap();
        assert_eq!(matches!(a, Step::Contact(_)), matches!(b, Step::Contact(_)));
        if st.y.iter().all(|v| v.is_nan()) {
            found = true;
            break;
        }
    }
    assert!(found, "no switch by product in 10 periods");
    // The switch's time as the step's end: a step of zero length.
    let at = st.time;
    assert_eq!(lazy.step(&mut st, at).unwrap(), Step::Reached);
    assert!(st.y.iter().all(|v| v.is_finite()), "the state is formed");
    let scale = sf.y.amax().max(1.0);
    let diff = (&st.y - &sf.y).amax() / scale;
    assert!(diff <= 1e-9, "{diff:e}");
}

/// The products' bound holds and is checked before a product is built: with room for one
/// product (its bytes bound, `8 (2n)^2` and its vectors) exactly one is built over 300 periods
/// (the first transition taken 64 times; every later one would not fit, and no transition is
/// built twice), and with a bound of 0 none is, and the run is the full switches' to the bit.
#[test]
fn the_products_bound_is_checked_before_a_build() {
    let sys = rod();
    let n2 = 2 * sys.ndof();
    let sites = sys.sites.len();
    let run = |bytes: Option<usize>| {
        let mut integ = ExactIntegrator::new(&sys, OMEGA).unwrap();
        integ = match bytes {
            Some(b) => integ.with_switch_states(false).with_products_bytes(b),
            None => integ,
        };
        let mut st = State::at_rest(&sys);
        let mut ev = Vec::new();
        run_until(&mut integ, &mut st, Time::period_start(300), |e, _| {
            ev.push((e.face, e.tau.to_bits(), e.v.to_bits()))
        })
        .unwrap();
        (ev, integ.counters)
    };
    // One product's bytes at most: `8 (2n^2 + 5 (2n) + 2 sites (2n))` and its index vectors,
    // with a margin below a second product's.
    let one = 8 * (n2 * n2 + 5 * n2 + 2 * sites * n2) + 16 * n2 + 4096;
    let (ev_one, c_one) = run(Some(one));
    println!(
        "room for one: {} built, {} switches by product",
        c_one.products_built, c_one.product_switches
    );
    assert_eq!(c_one.products_built, 1);
    assert!(c_one.product_switches > 0);
    let (ev_none, c_none) = run(Some(0));
    let (ev_full, _) = run(None);
    assert_eq!((c_none.products_built, c_none.product_switches), (0, 0));
    assert_eq!(ev_none, ev_full);
    assert!(ev_one.len() > 1000, "{} switches", ev_one.len());
}
