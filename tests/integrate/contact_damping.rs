//! The optional contact dashpot (`contact.damping`): an engaged contact spring carries the
//! Rayleigh stiffness-proportional damper `c_k k_c` on the contact dof.
//!
//! 1. `default_is_undamped_and_bit_identical`: off by default; the default model, the model with
//!    `contact.damping=false` set explicitly (by `--set` and in a scene) and the model with the
//!    switch on but `c_k = 0` (dashpot 0: the identity path) give the same bits for 20 forcing
//!    periods of the stroboscopic map with its Jacobian. (The bit-identity with the code before
//!    the option was checked once against the previous binary: `simulate --json`,
//!    `orbit --json` on both sections and Newmark's `simulate --json` gave byte-identical output;
//!    the rest of the suite, goldens included, is the standing check.)
//! 2. `damped_exact_matches_dormand_prince`: the exact integrator against the independent
//!    DP5(4) oracle of `tests/support/dopri.rs` (its own first-order matrices from the raw fields,
//!    the dashpot added there by hand) at omega = 6.505 from rest; see `ORACLE_*` for the
//!    tolerance and where it comes from.
//! 3. `damped_jacobian_matches_finite_differences`: the analytic Jacobian of both Poincaré maps
//!    (state-transition matrices with the saltation jumps) against Richardson-extrapolated central
//!    differences, as in `tests/orbits/jacobian.rs`; see `JAC_TOL`.
//! 4. `damped_newmark_energy_balance_and_convergence`: Newmark's discrete energy balance of every
//!    step with the dashpot in the ledger (`C_s`), and its switch times converging to the exact
//!    ones at second order.
//! 5. `bad_contact_damping_values_exit_2`: `--set contact.damping=maybe` and friends exit with
//!    code 2 and name the key and `true or false`.

use nalgebra::DVector;
use std::process::Command;
use vibroimpact::integrate::{
    exact::ExactIntegrator, newmark::NewmarkIntegrator, run_until, Event, EventKind, Integrator,
    State, Step, Time,
};
use vibroimpact::model::{FaceSet, ModelConfig, System};
use vibroimpact::poincare::{PoincareMap, SectionKind};
use vibroimpact::scene::{apply_set, Scene};

use crate::support::dopri;
use crate::support::oracle;
use dopri::{Rhs, Rk};
use oracle::{exact_run, match_events};

fn damped() -> ModelConfig {
    let mut cfg = ModelConfig::default();
    cfg.contact.damping = true;
    cfg
}

/// The paper's three contact states: free flight, site 1 (face `0+`), site 2 (face `0-`).
const STATES: [FaceSet; 3] = [FaceSet::FREE, FaceSet(1), FaceSet(2)];

/// The dashpots of the rod's two faces (site 1, site 2).
fn face_dashpots(sys: &System) -> [f64; 2] {
    let site = &sys.sites[0];
    [site.pos.unwrap().damping, site.neg.unwrap().damping]
}

fn bits(v: impl IntoIterator<Item = f64>) -> Vec<u64> {
    v.into_iter().map(f64::to_bits).collect()
}

/// 20 periods of the stroboscopic map from rest with the Jacobian: the bits of the final state,
/// of the Jacobian, and of every event.
fn map_bits(sys: &System) -> (Vec<u64>, Vec<u64>, Vec<u64>) {
    let mut map = PoincareMap::new(sys, 6.505, SectionKind::Stroboscopic).expect("map");
    let mut st = State::at_rest(sys);
    let mut ev = Vec::new();
    let j = map
        .iterate(&mut st, 20, true, |e| ev.extend([e.tau, e.v]))
        .expect("iterate")
        .expect("jacobian");
    (
        bits(st.y.iter().copied()),
        bits(j.jacobian.iter().copied()),
        bits(ev),
    )
}

#[test]
fn default_is_undamped_and_bit_identical() {
    let def = ModelConfig::default();
    assert!(
        !def.contact.damping,
        "contact.damping must default to false"
    );
    let sys = def.build().unwrap();
    assert_eq!(face_dashpots(&sys), [0.0, 0.0]);
    for s in STATES {
        assert_eq!(
            bits(sys.damping_in(s).iter().copied()),
            bits(sys.damping.iter().copied()),
            "damping_in({s:?}) differs from C with the dashpot off"
        );
    }
    let mut set = ModelConfig::default();
    apply_set(&mut set, "contact.damping=false").unwrap();
    let scene = Scene::from_json(
        r#"{"model": {"contact": {"damping": false}}, "task": {"kind": "modes"}}"#,
        "test",
    )
    .unwrap();
    assert_eq!(set, def);
    assert_eq!(scene.model, def);
    // The switch on with c_k = 0: a zero dashpot takes the undamped path.
    let mut on_zero = ModelConfig::default();
    on_zero.beam.c_k = 0.0;
    on_zero.contact.damping = true;
    let mut off_zero = on_zero.clone();
    off_zero.contact.damping = false;
    assert_eq!(face_dashpots(&on_zero.build().unwrap()), [0.0, 0.0]);

    let reference = map_bits(&sys);
    assert_eq!(map_bits(&set.build().unwrap()), reference);
    assert_eq!(map_bits(&scene.model.build().unwrap()), reference);
    assert_eq!(
        map_bits(&on_zero.build().unwrap()),
        map_bits(&off_zero.build().unwrap())
    );
    // And the dashpot does change the motion (the checks above are not vacuous).
    assert_ne!(map_bits(&damped().build().unwrap()).0, reference.0);
}

/// The dimensionless dashpot is `c_k k_c / (m omega0)`, as the damping matrix is scaled.
#[test]
fn dashpot_is_ck_times_kc_in_the_damping_scaling() {
    let cfg = damped();
    let sys = cfg.build().unwrap();
    let b = &cfg.beam;
    let mref = b.density * b.area * b.length;
    let expect = b.c_k * cfg.contact.stiffness / (mref * sys.omega0);
    let site = sys.sites[0];
    let (pos, neg) = (site.pos.unwrap(), site.neg.unwrap());
    // Both faces carry the same dashpot (and the same spring).
    assert_eq!(pos, neg);
    let (kc, cd) = (pos.stiffness, pos.damping);
    assert!((cd - expect).abs() <= 1e-15 * expect);
    // The same scaling as C: c_k k_c / (m omega0) = (c_k omega0) (k_c / (m omega0^2)).
    let alt = b.c_k * sys.omega0 * kc;
    assert!((cd - alt).abs() <= 1e-13 * expect);
    let c = site.dof;
    for s in STATES {
        let d = sys.damping_in(s);
        let add = if s == FaceSet::FREE { 0.0 } else { cd };
        assert_eq!(d[(c, c)], sys.damping[(c, c)] + add);
        let mut rest = d.clone();
        rest[(c, c)] = sys.damping[(c, c)];
        assert_eq!(rest, sys.damping);
    }
    // The contact force: elastic plus the dashpot while engaged, zero in the gap; only on the
    // contact dof.
    let k = kc;
    let n = sys.ndof();
    let at = |xc: f64| {
        let mut x = vec![0.0; n];
        x[c] = xc;
        x
    };
    let force = |xc: f64, vc: f64| {
        let f = sys.contact_force(&at(xc), &at(vc));
        for (i, fi) in f.iter().enumerate() {
            if i != c {
                assert_eq!(*fi, 0.0, "contact force on dof {i} (not the contact dof)");
            }
        }
        f[c]
    };
    assert_eq!(force(0.5, 3.0), 0.0);
    assert_eq!(force(1.25, 3.0), -k * 0.25 - cd * 3.0);
    assert_eq!(force(-1.5, -2.0), -k * -0.5 - cd * -2.0);
    assert_eq!(sys.contact_energy(&at(1.25)), 0.5 * k * 0.25 * 0.25);
    // The s.d.o.f. model: its faces carry the analogue of c_k k_c, `2 zeta k` (its
    // `C = 2 zeta K`); without the switch none.
    let mut sdof = damped();
    apply_set(&mut sdof, "model=sdof").unwrap();
    let sd = sdof.build().unwrap();
    let f = sd.sites[0].pos.unwrap();
    assert_eq!(face_dashpots(&sd), [2.0 * sdof.sdof.zeta * f.stiffness; 2]);
    assert!(f.damping > 0.0);
    sdof.contact.damping = false;
    assert_eq!(face_dashpots(&sdof.build().unwrap()), [0.0, 0.0]);
}

// ---------------------------------------------------------------------------------------------
// 2. Exact integrator vs the Dormand-Prince oracle.

/// Forcing periods of the comparison (from rest, the transient with 2 impacts per period).
const ORACLE_PERIODS: u64 = 12;
/// Oracle tolerance, and half of it: `RK(tol)` vs `RK(tol / 2)` estimates the oracle's own error.
const RK_TOL: f64 = 1e-12;
const RK_TOL_HALF: f64 = 0.5e-12;
/// Event-time tolerance (tau units) of exact vs `RK(tol / 2)`.
///
/// Where it comes from: the oracle's global error is proportional to its tolerance, so its error
/// at `tol` is about `2 |RK(tol) - RK(tol / 2)|`, measured 4.2e-13 in event time here (2.1e-13
/// between the two runs); it is asserted to stay below `ORACLE_TOL_TAU / 100`, so that a
/// difference above `ORACLE_TOL_TAU` is the exact integrator's. The exact integrator's own error
/// is set by its first-impact error (~1e-14 to 1e-12, `tests/integrate/beam_vs_rk.rs`) amplified by
/// the transient from rest: measured 3.9e-11 damped and the same order undamped over these 12
/// periods (both printed). 1e-9 (as `tests/integrate/beam_vs_rk.rs`) leaves a factor 25 above that
/// and is far below what a wrong dashpot gives: the damped and undamped event times differ by up to
/// 1.0 here, and using `C` instead of `C_s` in the particular solution gave 5.1e-3. Velocities
/// and the final state: the time tolerance times `|a_c|` at a switch (~1e3) and `|y'| / |y|`
/// (~10), as in `tests/integrate/beam_vs_rk.rs`.
const ORACLE_TOL_TAU: f64 = 1e-9;

/// Exact vs oracle on one model: (events, impacts, max |dtau|, max |dv|, final |dy| / |y|,
/// max |dtau| of RK(tol) vs RK(tol / 2), first release time exact and RK).
struct OracleRow {
    events: Vec<Event>,
    impacts: usize,
    dtau: f64,
    dv: f64,
    dy: f64,
    rk_self: f64,
    first_release: (f64, f64),
}

fn against_oracle(sys: &System, omega: f64) -> OracleRow {
    let tau_end = ORACLE_PERIODS as f64 * std::f64::consts::TAU / omega;
    let (ex, state) = exact_run(sys, omega, ORACLE_PERIODS);
    let (rk, _) = Rk::new(Rhs::new(sys, omega), RK_TOL).run(tau_end);
    let (rk2, y_rk2) = Rk::new(Rhs::new(sys, omega), RK_TOL_HALF).run(tau_end);
    let d = match_events(&format!("omega = {omega}"), &ex, &rk2, &rk);
    let (dtau, dv, rk_self) = (d.dtau, d.dv, d.rk_self);
    let i = ex
        .iter()
        .position(|e| e.kind == EventKind::Leave)
        .expect("a release");
    let dy = state
        .y
        .iter()
        .zip(&y_rk2)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / state.y.amax();
    OracleRow {
        impacts: ex.iter().filter(|e| e.kind == EventKind::Enter).count(),
        first_release: (ex[i].tau, rk2[i].tau),
        events: ex,
        dtau,
        dv,
        dy,
        rk_self,
    }
}

#[test]
fn damped_exact_matches_dormand_prince() {
    let omega = 6.505;
    let sys = damped().build().unwrap();
    let d = against_oracle(&sys, omega);
    let u = against_oracle(&ModelConfig::default().build().unwrap(), omega);
    println!(
        "exact vs DP5(4) RK({RK_TOL_HALF:e}), omega = {omega}, {ORACLE_PERIODS} periods from rest"
    );
    println!(
        "{:>9} {:>7} {:>8} {:>11} {:>11} {:>11} {:>11} {:>22}",
        "contact",
        "events",
        "impacts",
        "max|dtau|",
        "max|dv|",
        "final dy/y",
        "RK self",
        "first release (exact)"
    );
    for (name, r) in [("damped", &d), ("undamped", &u)] {
        println!(
            "{name:>9} {:>7} {:>8} {:>11.3e} {:>11.3e} {:>11.3e} {:>11.3e} {:>22.16}",
            r.events.len(),
            r.impacts,
            r.dtau,
            r.dv,
            r.dy,
            r.rk_self,
            r.first_release.0
        );
    }
    // How much the dashpot moves the switches (the comparison is not blind to it).
    let moved = d
        .events
        .iter()
        .zip(&u.events)
        .fold(0.0f64, |m, (a, b)| m.max((a.tau - b.tau).abs()));
    println!(
        "damped vs undamped: first release {:.6} vs {:.6}, event times differ by up to {moved:.3e}",
        d.first_release.0, u.first_release.0
    );
    assert!(
        d.impacts >= 2 * ORACLE_PERIODS as usize - 2,
        "too few impacts ({})",
        d.impacts
    );
    let rk_err = 2.0 * d.rk_self;
    assert!(
        rk_err <= ORACLE_TOL_TAU / 100.0,
        "oracle error {rk_err:e} too large"
    );
    assert!(
        d.dtau <= ORACLE_TOL_TAU,
        "exact vs RK event times differ by {:e}",
        d.dtau
    );
    assert!((d.first_release.0 - d.first_release.1).abs() <= ORACLE_TOL_TAU);
    assert!(
        d.dv <= 1e3 * ORACLE_TOL_TAU,
        "exact vs RK event velocities differ by {:e}",
        d.dv
    );
    assert!(
        d.dy <= 10.0 * ORACLE_TOL_TAU,
        "exact vs RK final states differ by {:e}",
        d.dy
    );
    assert!(
        (d.first_release.0 - u.first_release.0).abs() > 1e3 * ORACLE_TOL_TAU,
        "the dashpot does not move the first release"
    );
}

// ---------------------------------------------------------------------------------------------
// 3. Analytic Jacobian of the Poincaré maps with the dashpot.

/// Relative tolerance on the Jacobian (as tests/orbits/jacobian.rs).
const JAC_TOL: f64 = 1e-6;

use crate::support::map_fd;

#[test]
fn damped_jacobian_matches_finite_differences() {
    let mut checked = [0usize; 2];
    let mut worst_all = 0.0f64;
    println!(
        "{:>6} {:>5} {:>7} {:>8} {:>10} {:>10}",
        "omega", "c_k x", "section", "switches", "|J|max", "rel err"
    );
    for (omega, ck_factor) in [
        (6.505, 1.0),
        (6.505, 10.0),
        (7.8, 1.0),
        (5.61, 3.0),
        // (At 9.9 the default beam from rest does not impact.)
        (7.3, 1.0),
    ] {
        let mut cfg = damped();
        cfg.beam.c_k *= ck_factor;
        let sys = cfg.build().unwrap();
        for (ki, kind) in [SectionKind::Impact, SectionKind::Stroboscopic]
            .into_iter()
            .enumerate()
        {
            // Transient points from rest after 5, 12 and 40 periods (the last near the
            // attractor; the default beam's first impact from rest comes after 1-3 periods).
            for p in [5u64, 12, 40] {
                let mut st = State::at_rest(&sys);
                let mut ex = ExactIntegrator::new(&sys, omega).unwrap();
                run_until(
                    &mut ex,
                    &mut st,
                    Time {
                        period: p,
                        phase: 0.37,
                    },
                    |_, _| {},
                )
                .unwrap();
                let Some((err, scale, switches)) =
                    map_fd::jacobian_error(&sys, omega, kind, st).ok()
                else {
                    println!(
                        "{omega:>6} {ck_factor:>5} {:>7} skipped (grazing or no return)",
                        if ki == 0 { "Sigma" } else { "Sigma_t" }
                    );
                    continue;
                };
                println!(
                    "{omega:>6} {ck_factor:>5} {:>7} {switches:>8} {scale:>10.3e} {err:>10.2e}",
                    if ki == 0 { "Sigma" } else { "Sigma_t" }
                );
                assert!(
                    switches >= 1,
                    "omega {omega}: the map crossed no switch: the saltation is not exercised"
                );
                assert!(
                    err < JAC_TOL,
                    "omega {omega}, {kind:?}, after {p} periods: Jacobian error {err:e} (|J| = {scale:e})"
                );
                worst_all = worst_all.max(err);
                checked[ki] += 1;
            }
        }
    }
    println!("max relative error {worst_all:.2e} over {checked:?} (Sigma, Sigma_t) points");
    assert!(
        checked[0] >= 8 && checked[1] >= 8,
        "too few points checked: {checked:?}"
    );
}

// ---------------------------------------------------------------------------------------------
// 4. Newmark with the dashpot.

/// Energy-balance tolerance relative to the round-off magnitude (as tests/integrate/newmark.rs).
const ENERGY_TOL: f64 = 1e-13;

use crate::support::roundoff;
use roundoff::roundoff_magnitude;

#[test]
fn damped_newmark_energy_balance_and_convergence() {
    // (a) Energy balance of every step, dashpot included in the dissipation.
    let (mut steps, mut engaged, mut worst, mut share) = (0usize, 0usize, 0.0f64, 0.0f64);
    for (omega, ck_factor, frac) in [
        (6.505, 1.0, 1.0 / 256.0),
        (7.8, 10.0, 1.0 / 64.0),
        (9.9, 3.0, 1.0 / 1000.0),
    ] {
        let mut cfg = damped();
        cfg.beam.c_k *= ck_factor;
        let sys = cfg.build().unwrap();
        let n = sys.ndof();
        let c = sys.sites[0].dof;
        let cd = sys.sites[0].pos.unwrap().damping;
        let h = std::f64::consts::TAU / omega * frac;
        let mut integ = NewmarkIntegrator::new(&sys, omega, h).unwrap();
        integ.record_energy(true);
        let mut state = State::at_rest(&sys);
        let until = Time::period_start(6);
        loop {
            let y0: Vec<f64> = state.y.iter().copied().collect();
            let (st, t0) = (state.faces, state.time);
            let step = integ.step(&mut state, until).unwrap();
            let e = integ.last_energy().unwrap();
            let y1: Vec<f64> = state.y.iter().copied().collect();
            let mag = roundoff_magnitude(&sys, e.scale, &y0, &y1);
            assert!(
                e.residual().abs() <= ENERGY_TOL * mag,
                "omega {omega}: residual {:e} > {ENERGY_TOL:e} * {mag:e} ({e:?})",
                e.residual()
            );
            worst = worst.max(e.residual().abs() / mag);
            steps += 1;
            if st != FaceSet::FREE {
                // The ledger's dissipation is hs vbar^T C_s vbar (hs the step taken, cut or not),
                // the dashpot's part hs c_d vbar_c^2.
                let hs = t0.until(state.time, integ.period());
                let vbar = DVector::from_fn(n, |i, _| 0.5 * (y0[n + i] + y1[n + i]));
                let want = hs * vbar.dot(&(&sys.damping_in(st) * &vbar));
                let dash = hs * cd * vbar[c] * vbar[c];
                assert!(
                    (e.dissipation - want).abs() <= 1e-9 * want.abs(),
                    "dissipation {e:?} is not hs vbar^T C_s vbar = {want:e} (dashpot part {dash:e})"
                );
                if want > 0.0 {
                    share = share.max(dash / want);
                }
                engaged += 1;
            }
            if matches!(step, Step::Reached) {
                break;
            }
        }
    }
    println!(
        "Newmark energy balance with the dashpot: {steps} steps ({engaged} engaged), max |residual| / magnitude = {worst:.3e} ({:.1} eps); \
         largest dashpot share of a step's dissipation {share:.3}",
        worst / f64::EPSILON
    );
    assert!(engaged > 100, "too few engaged steps ({engaged})");
    assert!(
        share > 0.1,
        "the dashpot dissipates nothing noticeable ({share})"
    );

    // (b) Switch times converge to the exact ones at second order.
    let sys = damped().build().unwrap();
    let omega = 6.505;
    let periods = 8;
    let (reference, _) = exact_run(&sys, omega, periods);
    let mut errs = Vec::new();
    for n in [256u32, 512, 1024] {
        let h = std::f64::consts::TAU / omega / n as f64;
        let mut nm = NewmarkIntegrator::new(&sys, omega, h).unwrap();
        let mut state = State::at_rest(&sys);
        let mut got = Vec::new();
        run_until(
            &mut nm,
            &mut state,
            Time::period_start(periods + 1),
            |e, _| got.push(*e),
        )
        .unwrap();
        got.truncate(reference.len());
        assert_eq!(got.len(), reference.len());
        let mut err = 0.0f64;
        for (a, b) in got.iter().zip(&reference) {
            assert_eq!(
                (a.face, a.kind),
                (b.face, b.kind),
                "T/{n}: switch sequence differs"
            );
            err = err.max((a.tau - b.tau).abs());
        }
        errs.push(err);
    }
    let order = (errs[1] / errs[2]).log2();
    println!(
        "Newmark vs exact, damped contact, omega = {omega}, {periods} periods: max |dtau| at T/256, T/512, T/1024 = {}, order {order:.3}",
        errs.iter().map(|e| format!("{e:.3e}")).collect::<Vec<_>>().join(", ")
    );
    assert!((1.8..=2.2).contains(&order), "order {order}");
}

// ---------------------------------------------------------------------------------------------
// 5. The command line.

#[test]
fn bad_contact_damping_values_exit_2() {
    let bin = env!("CARGO_BIN_EXE_vibroimpact");
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["--set", "contact.damping=maybe"],
            &["`contact.damping`", "invalid value maybe", "true or false"],
        ),
        (
            &["--set", "contact.damping=1"],
            &["`contact.damping`", "true or false"],
        ),
        (
            &["--set", "contact.damping=True"],
            &["`contact.damping`", "true or false"],
        ),
        (
            &["--set", "contact.damping=nan"],
            &["`contact.damping`", "true or false"],
        ),
        (
            &["--set", "contact.damping=\"true\""],
            &["`contact.damping`", "true or false"],
        ),
        (
            &["--set", "contact.damping="],
            &["`contact.damping`", "true or false"],
        ),
    ];
    let mut failures = Vec::new();
    for (extra, expect) in cases {
        for cmd in [
            &["simulate", "--omega", "6.505", "--periods", "2"][..],
            &["orbit", "--omega", "6.505"][..],
        ] {
            let o = Command::new(bin).args(cmd).args(*extra).output().unwrap();
            let stderr = String::from_utf8_lossy(&o.stderr);
            let mut why = Vec::new();
            if o.status.code() != Some(2) {
                why.push(format!("exit code {:?}", o.status.code()));
            }
            if !stderr.starts_with("error:") || stderr.contains("panicked") {
                why.push("no `error:` or a panic".into());
            }
            for e in *expect {
                if !stderr.contains(e) {
                    why.push(format!("stderr lacks {e:?}"));
                }
            }
            if !o.stdout.is_empty() {
                why.push("stdout not empty".into());
            }
            if !why.is_empty() {
                failures.push(format!(
                    "{cmd:?} {extra:?}: {} (stderr: {stderr})",
                    why.join("; ")
                ));
            }
        }
    }
    // A scene with a non-bool value: serde names the path.
    let dir = std::env::temp_dir().join(format!("vibroimpact-cdamp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("bad.json");
    std::fs::write(
        &scene,
        r#"{"model": {"contact": {"damping": "maybe"}}, "task": {"kind": "modes"}}"#,
    )
    .unwrap();
    let o = Command::new(bin).arg("run").arg(&scene).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    if o.status.code() != Some(2)
        || !stderr.contains("at `model.contact.damping`")
        || !stderr.contains("expected a boolean")
    {
        failures.push(format!(
            "scene with damping \"maybe\": {:?} {stderr}",
            o.status.code()
        ));
    }
    let _ = std::fs::remove_dir_all(&dir);
    // Positive controls: true and false are accepted.
    for v in ["true", "false"] {
        let o = Command::new(bin)
            .args([
                "orbit",
                "--omega",
                "6.3",
                "--set",
                &format!("contact.damping={v}"),
            ])
            .output()
            .unwrap();
        if !o.status.success() {
            failures.push(format!(
                "contact.damping={v}: {:?} {}",
                o.status.code(),
                String::from_utf8_lossy(&o.stderr)
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
