//! Independent oracle for the exact integrator (`src/integrate/exact.rs`) on the default FE beam.
//!
//! # What is compared
//! The default 4-element beam (10 dof, `ModelConfig::default().build()`) is integrated from rest
//! over `PERIODS` = 24 forcing periods, once by [`ExactIntegrator`] and once by an adaptive
//! Dormand-Prince 5(4) Runge-Kutta integrator written in this file. The RK integrator builds its
//! own first-order system `y' = A_s y + g_s + b cos(omega tau)` of each contact state `s`
//! directly from the fields of [`System`] (`mass`, `damping`, `stiffness`, `force`, `contact`);
//! nothing of the exact integrator (eigendecomposition, particular solution, root search) and
//! none of `System`'s helpers (`first_order_matrix`, `stiffness_in`, `contact_load`) is used.
//! Step control is the standard one (RMS norm of the embedded error estimate against
//! `tol (1 + max(|y_n|, |y_n+1|))` per component, `tol = 1e-12`, factor `0.9 err^-1/5` in
//! `[0.2, 5]`). Contact switches: when an accepted step ends across a threshold, the oracle
//! re-steps from the start of that step with one RK step of length `theta h` and solves
//! `x_c(theta h) = threshold` by the Illinois variant of regula falsi (to `theta h` within 1e-14
//! or `|x_c - threshold|` at round-off), then switches the state and continues. A cubic Hermite
//! interpolant of `x_c` over every accepted step (from `x_c`, `v_c` at both ends), confirmed by a
//! re-step, catches a contact entered and left within one step.
//!
//! # What is asserted
//! - `exact_beam_matches_dormand_prince` (omega = 6.505, 7.3 and 7.8): the event sequences match
//!   one-to-one in (site, kind); every event time agrees to `TOL_TAU = 1e-9` (absolute, tau
//!   units); every contact-node event velocity to `TOL_V = 1e-6`; the state at the end of the
//!   horizon to `TOL_Y = 1e-8` relative to its largest component; and the oracle's own error,
//!   estimated as RK(1e-12) vs RK(1e-13), stays below `TOL_TAU / 10`.
//! - `rk_oracle_first_impact_matches_high_precision_reference`: the first impact time of the
//!   oracle against a 40-digit reference (matrix exponential in mpmath on the same f64
//!   matrices), to 1e-13.
//! - `sensitive_transients_keep_the_event_sequence` (omega = 5.61): sequences match
//!   one-to-one, times only to `TOL_TAU_SENSITIVE = 1e-6` (see below).
//!
//! # Where the tolerance comes from
//! The RK local error per step is held below ~1e-12 (relative and absolute). Over the horizon
//! (~20 tau units, ~1e5 accepted steps) the local errors accumulate, partly cancelling and
//! partly damped, to a global error that shows up as event-time differences between RK(1e-12)
//! and RK(1e-13) of 3e-13 to 8e-13 at omega = 6.505 and 7.8 (printed as `RK self`); an
//! event-time error is the displacement error divided by the contact-node velocity at the switch
//! (|v_c| ~ 3-30 here), plus the 1e-14 root tolerance. The oracle is thus good to ~1e-12 and 1e-9 is the
//! requested bound. The measured exact-vs-RK differences are set by the *exact* integrator's
//! first-impact error (one piece from rest, where the RK oracle agrees with the 40-digit
//! reference to 1e-15) times the amplification of the transient from rest. Before the exact
//! integrator balanced its first-order matrix (`src/integrate/exact.rs`, `StateTable::new`) that
//! first-impact error was 2e-12 to 8e-12 (eigenvector condition ~9e4 of the unbalanced
//! `A_s`, `||A_s||_F ~ 1.3e6`) and the differences 2e-10 to 1e-9 (7.3 had no margin); balanced,
//! it is 2e-14 to 1e-12 and the differences 2e-12 (7.8), 1e-11 (7.3), 2e-11 (6.505). At 5.61 the
//! transient amplifies by ~5e4 and even RK(1e-12) vs RK(1e-13) differ by ~4e-10, so 1e-9 cannot
//! hold there for any double-precision integrator; 5.61 is checked for the event sequence and
//! to 1e-6 only. The velocity tolerance is the time tolerance times the contact-node
//! acceleration at a switch (|a_c| up to ~1e3), the final-state tolerance the time tolerance times
//! `|y'| / |y| ~ 10`.
//!
//! Print the table with `cargo test --release --test beam_vs_rk -- --nocapture`.

use vibroimpact::integrate::{exact::ExactIntegrator, run_until, EventKind, State, Time};
use vibroimpact::model::{ModelConfig, System};

/// Forcing periods integrated (at least 20).
const PERIODS: u64 = 24;
/// RK local tolerance (relative and absolute) of the oracle.
const RK_TOL: f64 = 1e-12;
/// The tighter tolerance of the second RK run that estimates the oracle's own error.
const RK_TOL_CHECK: f64 = 1e-13;
/// Event-time tolerance (tau units).
const TOL_TAU: f64 = 1e-9;
/// Event-time tolerance on the sensitive transients (omega = 5.61, 7.3).
const TOL_TAU_SENSITIVE: f64 = 1e-6;
/// Contact-node velocity tolerance at the events (units of X0 omega0).
const TOL_V: f64 = 1e-6;
/// Final-state tolerance, relative to the largest component of the final state.
const TOL_Y: f64 = 1e-8;

/// The three contact states of the oracle (its own enum: it does not rely on the crate's).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cs {
    Free,
    Site1,
    Site2,
}

impl Cs {
    fn idx(self) -> usize {
        match self {
            Cs::Free => 0,
            Cs::Site1 => 1,
            Cs::Site2 => 2,
        }
    }
}

/// An event found by the oracle.
#[derive(Debug, Clone, Copy)]
struct RkEvent {
    tau: f64,
    site: u8,
    kind: EventKind,
    v: f64,
}

/// First-order right-hand side `A_s y + g_s + b cos(omega tau)` of the three contact states,
/// built from the raw matrices of the [`System`].
struct Rhs {
    n2: usize,
    /// Contact dof and the index of its velocity.
    c: usize,
    cv: usize,
    gap1: f64,
    gap2: f64,
    /// `A_s`, row-major 2n x 2n.
    a: [Vec<f64>; 3],
    /// `g_s` (2n).
    g: [Vec<f64>; 3],
    /// `b` (2n).
    b: Vec<f64>,
    omega: f64,
}

impl Rhs {
    fn new(sys: &System, omega: f64) -> Rhs {
        let n = sys.mass.nrows();
        let n2 = 2 * n;
        let c = sys.contact.dof;
        let kc = sys.contact.stiffness;
        let minv = sys.mass.clone().try_inverse().expect("mass matrix invertible");
        let mut a: [Vec<f64>; 3] = [vec![0.0; n2 * n2], vec![0.0; n2 * n2], vec![0.0; n2 * n2]];
        let mut g: [Vec<f64>; 3] = [vec![0.0; n2], vec![0.0; n2], vec![0.0; n2]];
        // Contact force on dof c: Site1: -kc (x_c - gap1) = -kc x_c + kc gap1,
        //                         Site2: -kc (x_c + gap2) = -kc x_c - kc gap2.
        let preload = [0.0, kc * sys.contact.gap1, -kc * sys.contact.gap2];
        for s in 0..3 {
            let mut ks = sys.stiffness.clone();
            if s != 0 {
                ks[(c, c)] += kc;
            }
            let mk = &minv * &ks;
            let mc = &minv * &sys.damping;
            let m = &mut a[s];
            for i in 0..n {
                m[i * n2 + n + i] = 1.0;
                for j in 0..n {
                    m[(n + i) * n2 + j] = -mk[(i, j)];
                    m[(n + i) * n2 + n + j] = -mc[(i, j)];
                }
                g[s][n + i] = minv[(i, c)] * preload[s];
            }
        }
        let mf = &minv * &sys.force;
        let mut b = vec![0.0; n2];
        for i in 0..n {
            b[n + i] = mf[i];
        }
        Rhs {
            n2,
            c,
            cv: n + c,
            gap1: sys.contact.gap1,
            gap2: sys.contact.gap2,
            a,
            g,
            b,
            omega,
        }
    }

    fn eval(&self, s: Cs, tau: f64, y: &[f64], out: &mut [f64]) {
        let a = &self.a[s.idx()];
        let g = &self.g[s.idx()];
        let cw = (self.omega * tau).cos();
        let n2 = self.n2;
        for i in 0..n2 {
            let row = &a[i * n2..(i + 1) * n2];
            let mut acc = g[i] + self.b[i] * cw;
            for j in 0..n2 {
                acc += row[j] * y[j];
            }
            out[i] = acc;
        }
    }
}

// Dormand-Prince 5(4) tableau.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error coefficients: 5th-order weights minus the embedded 4th-order ones.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// The adaptive DP5(4) integrator with contact-switch location.
struct Rk {
    f: Rhs,
    /// Local tolerance (relative and absolute).
    tol: f64,
    k: [Vec<f64>; 7],
    tmp: Vec<f64>,
    /// Accepted and rejected step counts.
    accepted: usize,
    rejected: usize,
}

impl Rk {
    fn new(f: Rhs, tol: f64) -> Rk {
        let n2 = f.n2;
        Rk {
            k: std::array::from_fn(|_| vec![0.0; n2]),
            tmp: vec![0.0; n2],
            f,
            tol,
            accepted: 0,
            rejected: 0,
        }
    }

    /// One DP5 step of length `h` from `(tau, y)` in state `s`: the 5th-order solution into
    /// `out`, returns the RMS error norm relative to `tol * (1 + max(|y|, |out|))`.
    fn step(&mut self, s: Cs, tau: f64, y: &[f64], h: f64, out: &mut [f64]) -> f64 {
        let n2 = self.f.n2;
        let (k, tmp, f, tol) = (&mut self.k, &mut self.tmp, &self.f, self.tol);
        f.eval(s, tau, y, &mut k[0]);
        for i in 0..n2 {
            tmp[i] = y[i] + h * A21 * k[0][i];
        }
        f.eval(s, tau + C2 * h, tmp, &mut k[1]);
        for i in 0..n2 {
            tmp[i] = y[i] + h * (A31 * k[0][i] + A32 * k[1][i]);
        }
        f.eval(s, tau + C3 * h, tmp, &mut k[2]);
        for i in 0..n2 {
            tmp[i] = y[i] + h * (A41 * k[0][i] + A42 * k[1][i] + A43 * k[2][i]);
        }
        f.eval(s, tau + C4 * h, tmp, &mut k[3]);
        for i in 0..n2 {
            tmp[i] = y[i] + h * (A51 * k[0][i] + A52 * k[1][i] + A53 * k[2][i] + A54 * k[3][i]);
        }
        f.eval(s, tau + C5 * h, tmp, &mut k[4]);
        for i in 0..n2 {
            tmp[i] = y[i] + h * (A61 * k[0][i] + A62 * k[1][i] + A63 * k[2][i] + A64 * k[3][i] + A65 * k[4][i]);
        }
        f.eval(s, tau + h, tmp, &mut k[5]);
        for i in 0..n2 {
            out[i] = y[i] + h * (B1 * k[0][i] + B3 * k[2][i] + B4 * k[3][i] + B5 * k[4][i] + B6 * k[5][i]);
        }
        f.eval(s, tau + h, out, &mut k[6]);
        let mut sum = 0.0;
        for i in 0..n2 {
            let e = h * (E1 * k[0][i] + E3 * k[2][i] + E4 * k[3][i] + E5 * k[4][i] + E6 * k[5][i] + E7 * k[6][i]);
            let sc = tol * (1.0 + y[i].abs().max(out[i].abs()));
            sum += (e / sc) * (e / sc);
        }
        (sum / n2 as f64).sqrt()
    }

    /// The contact transition out of `s` if `x_c` lies across a threshold, as
    /// (threshold, new state, site, kind).
    fn crossing(&self, s: Cs, xc: f64) -> Option<(f64, Cs, u8, EventKind)> {
        let (g1, g2) = (self.f.gap1, self.f.gap2);
        match s {
            Cs::Free if xc > g1 => Some((g1, Cs::Site1, 1, EventKind::Enter)),
            Cs::Free if xc < -g2 => Some((-g2, Cs::Site2, 2, EventKind::Enter)),
            Cs::Site1 if xc <= g1 => Some((g1, Cs::Free, 1, EventKind::Leave)),
            Cs::Site2 if xc >= -g2 => Some((-g2, Cs::Free, 2, EventKind::Leave)),
            _ => None,
        }
    }

    /// Integrate from rest at tau = 0 to `tau_end`; returns the events and the final state.
    fn run(&mut self, tau_end: f64) -> (Vec<RkEvent>, Vec<f64>) {
        let n2 = self.f.n2;
        let (c, cv) = (self.f.c, self.f.cv);
        let mut y = vec![0.0; n2];
        let mut y1 = vec![0.0; n2];
        let mut ye = vec![0.0; n2];
        let mut tau = 0.0f64;
        let mut s = Cs::Free;
        let mut h = 1e-4;
        let h_max = 0.05;
        let mut events = Vec::new();
        while tau < tau_end {
            let last = tau + h >= tau_end;
            let hs = if last { tau_end - tau } else { h };
            let err = self.step(s, tau, &y, hs, &mut y1);
            assert!(err.is_finite(), "RK state became non-finite at tau = {tau}");
            if err > 1.0 {
                self.rejected += 1;
                h = hs * (0.9 * err.powf(-0.2)).max(0.2);
                continue;
            }
            self.accepted += 1;
            let grow = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            // Bracket [0, theta_hi] of the first contact switch within the step, if any.
            let mut found = self.crossing(s, y1[c]).map(|x| (1.0, y1[c], x));
            if found.is_none() {
                // A contact entered and left within one step: look at a cubic Hermite
                // interpolant of x_c, confirm by re-stepping to the suspicious point.
                let (x0, x1, d0, d1) = (y[c], y1[c], hs * y[cv], hs * y1[cv]);
                for j in 1..32 {
                    let t = j as f64 / 32.0;
                    let (t2, t3) = (t * t, t * t * t);
                    let p = (2.0 * t3 - 3.0 * t2 + 1.0) * x0
                        + (t3 - 2.0 * t2 + t) * d0
                        + (-2.0 * t3 + 3.0 * t2) * x1
                        + (t3 - t2) * d1;
                    if self.crossing(s, p).is_some() {
                        self.step(s, tau, &y, t * hs, &mut ye);
                        if let Some(x) = self.crossing(s, ye[c]) {
                            found = Some((t, ye[c], x));
                        }
                        break;
                    }
                }
            }
            if let Some((theta_hi, xc_hi, (thr, to, site, kind))) = found {
                // Illinois regula falsi on g(theta) = x_c(theta h) - thr over [0, theta_hi].
                let (mut a, mut b) = (0.0f64, theta_hi);
                let (mut ga, mut gb) = (y[c] - thr, xc_hi - thr);
                let mut side = 0i8;
                let mut theta = b;
                for _ in 0..200 {
                    if (b - a) * hs < 1e-14 {
                        break;
                    }
                    let mut t = (a * gb - b * ga) / (gb - ga);
                    if !(t > a && t < b) {
                        t = 0.5 * (a + b);
                    }
                    self.step(s, tau, &y, t * hs, &mut ye);
                    let gt = ye[c] - thr;
                    theta = t;
                    if gt == 0.0 || gt.abs() <= 2.0 * f64::EPSILON * thr.abs() {
                        break;
                    }
                    if gt.signum() == gb.signum() {
                        b = t;
                        gb = gt;
                        if side == 1 {
                            ga *= 0.5;
                        }
                        side = 1;
                    } else {
                        a = t;
                        ga = gt;
                        if side == -1 {
                            gb *= 0.5;
                        }
                        side = -1;
                    }
                    theta = b;
                }
                // The state at the switch: one step of theta h (theta on the far side of the
                // threshold or on it, to round-off).
                self.step(s, tau, &y, theta * hs, &mut ye);
                ye[c] = thr;
                tau += theta * hs;
                y.copy_from_slice(&ye);
                events.push(RkEvent {
                    tau,
                    site,
                    kind,
                    v: y[cv],
                });
                s = to;
                h = hs.min(h_max);
                continue;
            }
            y.copy_from_slice(&y1);
            tau = if last { tau_end } else { tau + hs };
            h = (hs * grow).min(h_max);
        }
        (events, y)
    }
}

/// One exact-vs-RK comparison at one omega.
struct Comparison {
    omega: f64,
    events: usize,
    impacts: usize,
    max_dtau: f64,
    max_dv: f64,
    max_dy_rel: f64,
    /// Max event-time difference RK(RK_TOL) vs RK(RK_TOL_CHECK): the oracle's own error.
    rk_self: f64,
    rk_steps: usize,
    rk_rejected: usize,
}

fn exact_events(sys: &System, omega: f64, periods: u64) -> (Vec<vibroimpact::integrate::Event>, State) {
    let mut exact = ExactIntegrator::new(sys, omega).expect("exact integrator");
    let mut state = State::at_rest(sys);
    let mut ev = Vec::new();
    run_until(&mut exact, &mut state, Time::period_start(periods), |e, _| ev.push(*e)).expect("exact integration");
    (ev, state)
}

/// Integrate both ways; assert the one-to-one (site, kind) match and the given tolerances.
fn compare(sys: &System, omega: f64, tol_tau: f64, tol_v: f64, tol_y: f64) -> Comparison {
    let tau_end = PERIODS as f64 * std::f64::consts::TAU / omega;
    let (ex_events, state) = exact_events(sys, omega, PERIODS);
    let mut rk = Rk::new(Rhs::new(sys, omega), RK_TOL);
    let (rk_events, y_rk) = rk.run(tau_end);
    let (rk_fine, _) = Rk::new(Rhs::new(sys, omega), RK_TOL_CHECK).run(tau_end);

    let seq = |v: &mut dyn Iterator<Item = (u8, EventKind)>| v.collect::<Vec<_>>();
    assert!(
        !ex_events.is_empty(),
        "omega = {omega}: no contact at all, the comparison is vacuous"
    );
    assert_eq!(
        ex_events.len(),
        rk_events.len(),
        "omega = {omega}: event counts differ (exact {}, RK {});\nexact {:?}\nRK    {:?}",
        ex_events.len(),
        rk_events.len(),
        seq(&mut ex_events.iter().map(|e| (e.site, e.kind))),
        seq(&mut rk_events.iter().map(|e| (e.site, e.kind))),
    );
    assert_eq!(
        rk_events.len(),
        rk_fine.len(),
        "omega = {omega}: RK event count depends on the RK tolerance"
    );
    let (mut max_dtau, mut max_dv, mut rk_self) = (0.0f64, 0.0f64, 0.0f64);
    for (i, ((e, r), q)) in ex_events.iter().zip(&rk_events).zip(&rk_fine).enumerate() {
        assert_eq!(
            (e.site, e.kind),
            (r.site, r.kind),
            "omega = {omega}: event {i} differs: exact {e:?}, RK {r:?}"
        );
        assert_eq!(
            (q.site, q.kind),
            (r.site, r.kind),
            "omega = {omega}: RK event {i} depends on the RK tolerance"
        );
        let dtau = (e.tau - r.tau).abs();
        let dv = (e.v - r.v).abs();
        assert!(
            dtau <= tol_tau,
            "omega = {omega}: event {i} time differs by {dtau:e} > {tol_tau:e}: exact {e:?}, RK {r:?}"
        );
        assert!(
            dv <= tol_v,
            "omega = {omega}: event {i} velocity differs by {dv:e} > {tol_v:e}: exact {e:?}, RK {r:?}"
        );
        max_dtau = max_dtau.max(dtau);
        max_dv = max_dv.max(dv);
        rk_self = rk_self.max((q.tau - r.tau).abs());
    }
    let ymax = state.y.iter().fold(0.0f64, |m, z| m.max(z.abs()));
    let dy = state.y.iter().zip(&y_rk).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    let max_dy_rel = dy / ymax;
    assert!(
        max_dy_rel <= tol_y,
        "omega = {omega}: final states differ by {max_dy_rel:e} (relative) > {tol_y:e}"
    );
    Comparison {
        omega,
        events: ex_events.len(),
        impacts: ex_events.iter().filter(|e| e.kind == EventKind::Enter).count(),
        max_dtau,
        max_dv,
        max_dy_rel,
        rk_self,
        rk_steps: rk.accepted,
        rk_rejected: rk.rejected,
    }
}

fn print_table(title: &str, rows: &[Comparison]) {
    println!("{title}");
    println!(
        "{:>7} {:>7} {:>8} {:>11} {:>11} {:>11} {:>11} {:>9} {:>8}",
        "omega", "events", "impacts", "max|dtau|", "max|dv|", "final dy/y", "RK self", "RK steps", "rejected"
    );
    for r in rows {
        println!(
            "{:>7.3} {:>7} {:>8} {:>11.3e} {:>11.3e} {:>11.3e} {:>11.3e} {:>9} {:>8}",
            r.omega, r.events, r.impacts, r.max_dtau, r.max_dv, r.max_dy_rel, r.rk_self, r.rk_steps, r.rk_rejected
        );
    }
}

#[test]
fn exact_beam_matches_dormand_prince() {
    let sys = ModelConfig::default().build().expect("default beam");
    let rows: Vec<Comparison> = [6.505, 7.3, 7.8]
        .iter()
        .map(|&w| compare(&sys, w, TOL_TAU, TOL_V, TOL_Y))
        .collect();
    print_table(
        &format!(
            "exact beam integrator vs DP5(4) (tol {RK_TOL:e}; `RK self` = RK({RK_TOL:e}) vs RK({RK_TOL_CHECK:e})), \
             {PERIODS} periods from rest, asserted |dtau| <= {TOL_TAU:e}"
        ),
        &rows,
    );
    for r in &rows {
        assert!(
            r.rk_self <= TOL_TAU / 10.0,
            "omega = {}: the oracle's own error {:e} is not small",
            r.omega,
            r.rk_self
        );
    }
}

#[test]
fn sensitive_transients_keep_the_event_sequence() {
    // At 5.61 the transient from rest amplifies the exact integrator's ~8e-13 error at the first
    // impact by ~5e4 over 24 periods: the event sequence is robust, the event times agree only
    // to ~2e-8 (module docs).
    let sys = ModelConfig::default().build().expect("default beam");
    let rows: Vec<Comparison> = [5.61]
        .iter()
        .map(|&w| compare(&sys, w, TOL_TAU_SENSITIVE, 1e3 * TOL_TAU_SENSITIVE, 1e-5))
        .collect();
    print_table(
        &format!("sensitive transients, {PERIODS} periods from rest, asserted |dtau| <= {TOL_TAU_SENSITIVE:e}"),
        &rows,
    );
}

/// First impact from rest (site 1, enter), from a 40-digit computation on the f64 matrices of
/// the default beam: `y(tau) = y_p(tau) - expm(A_free tau) y_p(0)`, `(i omega - A) Y = b`,
/// `x_c(tau1) = 1` by mpmath's `findroot` at `mp.dps = 40`. (omega, tau1, v_c(tau1)), rounded to
/// f64; the 20-digit values are
/// 6.505: 0.18386384500140348008, 9.2046655614517453139;
/// 7.8:   0.18818026788361885861, 8.0354436013170953201;
/// 5.61:  0.18172492737967331259, 9.8142082024097421936;
/// 7.3:   0.18630152211420477165, 8.5350070056457797690.
const FIRST_IMPACT_REFERENCE: [(f64, f64, f64); 4] = [
    (6.505, 0.183_863_845_001_403_5, 9.204_665_561_451_746),
    (7.8, 0.188_180_267_883_618_86, 8.035_443_601_317_095),
    (5.61, 0.181_724_927_379_673_3, 9.814_208_202_409_742),
    (7.3, 0.186_301_522_114_204_78, 8.535_007_005_645_78),
];

#[test]
fn rk_oracle_first_impact_matches_high_precision_reference() {
    let sys = ModelConfig::default().build().expect("default beam");
    // The reference belongs to these matrices: sums of |entries| of M, C, K, f and k_c as they
    // were when it was computed. A change of the model defaults makes the reference stale.
    let s = |m: &nalgebra::DMatrix<f64>| m.iter().map(|z| z.abs()).sum::<f64>();
    let fp = [
        s(&sys.mass),
        s(&sys.damping),
        s(&sys.stiffness),
        sys.force.iter().map(|z| z.abs()).sum(),
        sys.contact.stiffness,
    ];
    let fp_ref = [
        1.0290438095238097,
        2.191241163088162,
        1591.6471529818095,
        53.05817517789851,
        136.79060788051962,
    ];
    for (a, b) in fp.iter().zip(&fp_ref) {
        assert!(
            (a - b).abs() <= 1e-12 * b,
            "default beam matrices changed ({fp:?} vs {fp_ref:?}): recompute FIRST_IMPACT_REFERENCE"
        );
    }
    println!("first impact from rest vs 40-digit reference");
    println!(
        "{:>7} {:>20} {:>11} {:>11} {:>11}",
        "omega", "tau1 (reference)", "RK err", "exact err", "exact dv"
    );
    for (omega, tau1, v1) in FIRST_IMPACT_REFERENCE {
        let (rk_ev, _) = Rk::new(Rhs::new(&sys, omega), RK_TOL).run(1.0);
        let (ex_ev, _) = exact_events(&sys, omega, 1);
        let (r, e) = (rk_ev[0], ex_ev[0]);
        assert_eq!((r.site, r.kind), (1, EventKind::Enter));
        assert_eq!((e.site, e.kind), (1, EventKind::Enter));
        println!(
            "{omega:>7.3} {tau1:>20.17} {:>11.2e} {:>11.2e} {:>11.2e}",
            r.tau - tau1,
            e.tau - tau1,
            e.v - v1
        );
        assert!(
            (r.tau - tau1).abs() <= 1e-13,
            "omega = {omega}: RK oracle first impact {} vs reference {tau1}",
            r.tau
        );
        assert!(
            (r.v - v1).abs() <= 1e-11,
            "omega = {omega}: RK oracle impact velocity {} vs reference {v1}",
            r.v
        );
        // The exact integrator is ~1e-11 off here (module docs); a loose bound only.
        assert!(
            (e.tau - tau1).abs() <= 1e-10,
            "omega = {omega}: exact first impact {} vs reference {tau1}",
            e.tau
        );
    }
}
