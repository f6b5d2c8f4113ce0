//! Stops fixed in space under base excitation (`base.fixed_stops`; docs/supports.md, "Stops
//! fixed in space"): the model in absolute coordinates `X = x + r b`, `b = a cos(omega tau)`.
//!
//! - `the_base_load_is_the_consistent_load_of_a_uniform_inertia`: relative to the base, the
//!   inertial load `B` of a rigid translation is the consistent load of the uniform distributed
//!   inertia (the same vector as a uniform weight, `rod::gravity_load`), on a clamped end too.
//! - `fixed_stops_without_contact_are_the_relative_motion_plus_the_base`: where no face
//!   engages, the absolute model's motion is the relative model's plus `r b`, to round-off.
//! - `fixed_stops_match_dormand_prince_with_moving_thresholds`: with impacts, the exact
//!   integrator on the absolute model against the Dormand-Prince oracle of the *relative* model
//!   whose stops move by `-b(tau)` (`tests/support/multi_dopri.rs`): the same switches, at the
//!   same times, and the same final state, on a clamped rod with two sites and on the s.d.o.f.

use crate::support::multi_dopri::{engaged_faces as engaged, Oracle};
use vibroimpact::integrate::exact::ExactIntegrator;
use vibroimpact::integrate::{run_until, Event, Integrator, State, Time};
use vibroimpact::model::rod::{gravity_load, reduce_load};
use vibroimpact::model::{End, ModelConfig, ModelKind, SiteConfig, System};

/// A clamped-free 6-element rod, harmonic 0.1 N at the tip, base amplitude `a`; two sites
/// (tip: gaps 1 and 1.5; node 4: a one-sided stop at gap 0.8).
fn clamped_rod(a: f64, fixed: bool) -> ModelConfig {
    let mut cfg = ModelConfig::default();
    cfg.beam.elements = 6;
    cfg.beam.end0 = End::Clamped;
    cfg.contact.node = 6;
    cfg.contact.gap2 = Some(1.5);
    cfg.force.amplitude = 0.1;
    cfg.force.place_at_node(6);
    cfg.contacts = vec![
        SiteConfig::default(),
        SiteConfig {
            node: Some(4),
            gap_pos: Some(Some(0.8)),
            gap_neg: Some(None),
            ..SiteConfig::default()
        },
    ];
    cfg.base.amplitude = a;
    cfg.base.fixed_stops = fixed;
    cfg
}

/// The rigid lateral translation on the free dofs (1 on deflections, 0 on rotations).
fn translation(cfg: &ModelConfig) -> Vec<f64> {
    if cfg.model == ModelKind::Sdof {
        return vec![1.0];
    }
    let full = 2 * (cfg.beam.elements + 1);
    let r = nalgebra::DVector::from_fn(full, |i, _| if i % 2 == 0 { 1.0 } else { 0.0 });
    reduce_load(&cfg.beam, r).iter().copied().collect()
}

#[test]
fn the_base_load_is_the_consistent_load_of_a_uniform_inertia() {
    for (end0, end1) in [
        (End::Clamped, End::Free),
        (End::Pinned, End::Pinned),
        (End::Springs, End::Free),
    ] {
        let mut cfg = ModelConfig::default();
        cfg.beam.elements = 6;
        cfg.contact.node = 3;
        cfg.base.amplitude = 0.3;
        (cfg.beam.end0, cfg.beam.end1) = (end0, end1);
        let sys = cfg.build().unwrap();
        let b = &cfg.beam;
        let mref = b.density * b.area * b.length;
        // The weight of `rho A` per metre (g = 1) is the consistent load of a unit uniform
        // load: the inertia of a unit rigid acceleration, in N per (m/s^2).
        let q = reduce_load(b, gravity_load(b, 1.0)) * (0.3 / mref);
        let err = (&sys.base - &q).amax() / q.amax();
        // Two assemblies of the same integrals: round-off.
        assert!(err < 1e-13, "{end0:?}: {err:e}");
        // The reduced mass times the reduced translation (the form before) misses the
        // coupling to a fixed dof: visibly off at the node next to a clamped or pinned end.
        let r = nalgebra::DVector::from_vec(translation(&cfg));
        let old = &sys.mass * r * 0.3;
        let off = (&old - &q).amax() / q.amax();
        if end0 == End::Springs {
            assert!(off < 1e-13, "{off:e}");
        } else {
            assert!(off > 1e-2, "{end0:?}: {off:e}");
        }
    }
}

/// Run `sys` at `omega` from `(x, v)` to period `periods`, collecting the switches.
fn run(sys: &System, omega: f64, x: &[f64], v: &[f64], periods: u64) -> (State, Vec<Event>) {
    let mut ex = ExactIntegrator::new(sys, omega).unwrap();
    let mut st = State::new(sys, Time::ZERO, x, v);
    let mut events = Vec::new();
    run_until(&mut ex, &mut st, Time::period_start(periods), |e, _| {
        events.push(*e)
    })
    .unwrap();
    assert_eq!(ex.period(), std::f64::consts::TAU / omega);
    (st, events)
}

#[test]
fn fixed_stops_without_contact_are_the_relative_motion_plus_the_base() {
    for end0 in [End::Clamped, End::Springs] {
        let (a, omega, periods) = (0.4, 0.8, 3);
        let far = |fixed: bool| {
            let mut cfg = clamped_rod(a, fixed);
            cfg.beam.end0 = end0;
            cfg.contact.gap1 = Some(1e5);
            cfg.contact.gap2 = Some(1e5);
            cfg.contacts[1].gap_pos = Some(Some(1e5));
            cfg
        };
        let (abs_cfg, rel_cfg) = (far(true), far(false));
        let (abs_sys, rel_sys) = (abs_cfg.build().unwrap(), rel_cfg.build().unwrap());
        let n = abs_sys.ndof();
        let r = translation(&abs_cfg);
        // X(0) = 0.2 r_f-shaped offset, V(0) = 0; x(0) = X(0) - r a, v(0) = V(0).
        let x_abs: Vec<f64> = (0..n).map(|i| 0.2 * i as f64).collect();
        let x_rel: Vec<f64> = (0..n).map(|i| x_abs[i] - r[i] * a).collect();
        let zero = vec![0.0; n];
        let (sa, ea) = run(&abs_sys, omega, &x_abs, &zero, periods);
        let (sr, er) = run(&rel_sys, omega, &x_rel, &zero, periods);
        assert!(ea.is_empty() && er.is_empty(), "no face engages");
        // At a period's end b = a, b' = 0.
        let top = sa.y.amax();
        let dx = (0..n)
            .map(|i| (sa.y[i] - sr.y[i] - r[i] * a).abs())
            .fold(0.0, f64::max);
        let dv = (0..n)
            .map(|i| (sa.y[n + i] - sr.y[n + i]).abs())
            .fold(0.0, f64::max);
        // Two exact solutions of one motion in two coordinates: round-off of the modal sums,
        // eps times the eigenvectors' condition (~1e4 on this rod) over three periods.
        assert!(
            dx < 1e-10 * top && dv < 1e-10 * top,
            "{end0:?}: dx {dx:e}, dv {dv:e}, |y| {top:e}"
        );
        // The strain energy is the springs' and fixed ends' stretch from the moving base: at a
        // period's end (b = a, b' = 0) the absolute model's energies are the relative one's.
        let tau = periods as f64 * std::f64::consts::TAU / omega;
        let (xa, va) = (sa.y.rows(0, n).into_owned(), sa.y.rows(n, n).into_owned());
        let (xr, vr) = (sr.y.rows(0, n).into_owned(), sr.y.rows(n, n).into_owned());
        let (ea, er) = (
            abs_sys.energies_at(&xa, &va, omega, tau),
            rel_sys.energies(&xr, &vr),
        );
        let scale = er.kinetic + er.strain;
        assert!(
            (ea.strain - er.strain).abs() < 1e-9 * scale
                && (ea.kinetic - er.kinetic).abs() < 1e-9 * scale,
            "{end0:?}: {ea:?} vs {er:?}"
        );
        // Without the base's share the strain at X is another number (the test can fail).
        let plain = abs_sys.energies(&xa, &va);
        assert!((plain.strain - er.strain).abs() > 1e-6 * scale, "{plain:?}");
    }
}

/// The exact integrator on `cfg` with fixed stops against the oracle on its relative model
/// with stops moving by `-a cos(omega tau)`, from rest in absolute coordinates.
fn compare_with_oracle(cfg: &ModelConfig, omega: f64, periods: u64, min_switches: usize) {
    let a = cfg.base.amplitude;
    let abs_sys = cfg.build().unwrap();
    let mut rel_cfg = cfg.clone();
    rel_cfg.base.fixed_stops = false;
    let rel_sys = rel_cfg.build().unwrap();
    let n = abs_sys.ndof();
    let r = translation(cfg);
    let zero = vec![0.0; n];
    let (st, events) = run(&abs_sys, omega, &zero, &zero, periods);
    let tau_end = periods as f64 * std::f64::consts::TAU / omega;
    // Relative start: x = X - r a = -r a, v = V = 0 (b'(0) = 0); the faces engaged at rest.
    let mut y0: Vec<f64> = r.iter().map(|ri| -ri * a).collect();
    y0.extend(std::iter::repeat_n(0.0, n));
    let eng0 = engaged(&abs_sys, &State::new(&abs_sys, Time::ZERO, &zero, &zero));
    let oracle = |tol| {
        Oracle::new(&rel_sys, omega, tol)
            .with_stops_moving_by(a)
            .run(&y0, &eng0, tau_end)
    };
    let (rk, y_rk, eng_rk) = oracle(1e-12);
    let (chk, _, _) = oracle(1e-13);
    assert!(
        events.len() >= min_switches,
        "only {} switches",
        events.len()
    );
    assert_eq!(events.len(), rk.len(), "switch counts");
    // The tolerances of `constant_load.rs` (module docs there): 1e-9 in tau for a crossing
    // speed >= 1 over the first 20 switches, 1e-7 later.
    for (i, ((e, o), q)) in events.iter().zip(&rk).zip(&chk).enumerate() {
        assert_eq!(
            (e.site(), e.side(), e.kind),
            (o.site, o.side, o.kind),
            "switch {i}"
        );
        let cond = 1.0 / o.v.abs().min(1.0);
        let tol = if i < 20 { 1e-9 } else { 1e-7 };
        // The oracle's own error (a second run at 1e-13) within a tenth of what is checked.
        assert!(
            (o.tau - q.tau).abs() < tol / 10.0 * cond,
            "oracle self error at {i}: {:e}, v {}, tau {}",
            o.tau - q.tau,
            o.v,
            o.tau
        );
        let dt = (e.tau - o.tau).abs();
        assert!(dt < tol * cond, "switch {i}: dtau {dt:e}");
        // The crossing velocity is absolute in both (the oracle adds b').
        assert!(
            (e.v - o.v).abs() < 1e-6 * (1.0 + o.v.abs()),
            "switch {i}: v {} vs {}",
            e.v,
            o.v
        );
    }
    assert_eq!(engaged(&abs_sys, &st), eng_rk);
    // At a period's end b = a, b' = 0: X = x + r a.
    let mut y_abs = y_rk.clone();
    for i in 0..n {
        y_abs[i] += r[i] * a;
    }
    let ymax = y_abs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let dy = (0..2 * n)
        .map(|i| (st.y[i] - y_abs[i]).abs() / ymax)
        .fold(0.0, f64::max);
    println!(
        "{} switches over {periods} periods, final state {dy:.2e}",
        events.len()
    );
    let tol_y = if events.len() <= 40 { 1e-7 } else { 1e-5 };
    assert!(dy <= tol_y, "final state differs by {dy:e}");
}

#[test]
fn fixed_stops_match_dormand_prince_with_moving_thresholds() {
    let mut rod = clamped_rod(0.6, true);
    rod.contact.damping = true;
    compare_with_oracle(&rod, 0.8, 4, 6);
    let mut sdof = ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    };
    sdof.base.amplitude = 0.7;
    sdof.base.fixed_stops = true;
    compare_with_oracle(&sdof, 1.3, 3, 6);
}

/// The clamped rod's run with the stops fixed in space, its base `a cos(omega tau)` given as
/// sampled signals (`s = omega^2 cos`, the base acceleration per `-a`; `d = cos`, the
/// displacement per `a`; `h = T / m`), against its harmonic run: the switch times and the final
/// state converge at second order (orders within 0.25 of 2 between halvings of `h`, from `m =
/// 512` on: from 256 to 512 the state's was 2.32, before the asymptotic range; the
/// interpolation error `|s - s_h| <= omega^2 h^2 / 8` is the only one). Without the base's
/// displacement (`d = 0`: its loads `a K r d + a C r d'` missing) the run stays far off.
#[test]
fn a_sampled_base_with_fixed_stops_converges_to_the_harmonic_run() {
    use std::sync::Arc;
    use vibroimpact::integrate::signal::Signal;
    let mut cfg = clamped_rod(0.6, true);
    cfg.contact.damping = true;
    cfg.force.amplitude = 0.0;
    let sys = cfg.build().unwrap();
    let (omega, periods) = (0.8, 4u64);
    let n = sys.ndof();
    let zero = vec![0.0; n];
    let (reference, ref_events) = run(&sys, omega, &zero, &zero, periods);
    assert!(
        ref_events.len() >= 6,
        "the case impacts: {}",
        ref_events.len()
    );
    let t = std::f64::consts::TAU / omega;
    let sampled = |m: usize, base_scale: f64| {
        let h = t / m as f64;
        let count = m * periods as usize + 2;
        let s = Signal::sampled(h, count, |tau| omega * omega * (omega * tau).cos()).unwrap();
        let d = Signal::sampled(h, count, |tau| base_scale * (omega * tau).cos()).unwrap();
        let mut integ = ExactIntegrator::new(&sys, omega)
            .unwrap()
            .with_signal_and_base(Arc::new(s), Some(Arc::new(d)))
            .unwrap();
        let mut st = State::new(&sys, Time::ZERO, &zero, &zero);
        let mut events = Vec::new();
        run_until(&mut integ, &mut st, Time::period_start(periods), |e, _| {
            events.push(*e)
        })
        .unwrap();
        (st, events)
    };
    let mut errs = Vec::new();
    for m in [512usize, 1024, 2048, 4096] {
        let (st, events) = sampled(m, 1.0);
        assert_eq!(events.len(), ref_events.len(), "m = {m}: the same switches");
        let dt = events
            .iter()
            .zip(&ref_events)
            .map(|(a, b)| (a.tau - b.tau).abs())
            .fold(0.0, f64::max);
        let dy = (&st.y - &reference.y).amax();
        eprintln!("m = {m}: dtau {dt:.3e}, dy {dy:.3e}");
        errs.push((dt, dy));
    }
    for w in errs.windows(2) {
        let (pt, py) = ((w[0].0 / w[1].0).log2(), (w[0].1 / w[1].1).log2());
        eprintln!("orders: switch times {pt:.3}, state {py:.3}");
        assert!(
            (pt - 2.0).abs() < 0.25 && (py - 2.0).abs() < 0.25,
            "{pt} {py}"
        );
    }
    let (st, _) = sampled(4096, 0.0);
    let off = (&st.y - &reference.y).amax();
    eprintln!("without the base displacement: dy {off:.3e}");
    assert!(off > 1e3 * errs[3].1, "the base's loads matter: {off:e}");
    // A signal without the base's displacement is refused, naming the key.
    let s = Arc::new(Signal::sampled(t / 64.0, 300, |tau| (omega * tau).cos()).unwrap());
    let err = ExactIntegrator::new(&sys, omega)
        .unwrap()
        .with_signal(s)
        .unwrap_err();
    assert!(err.to_string().contains("base.fixed_stops"), "{err}");
}
