//! Adaptive Dormand-Prince 5(4) oracle for the piecewise-linear beam (eq. 1), shared by
//! `tests/integrate/beam_vs_rk.rs` (the exact-integrator oracle) and `benches/work_precision.rs`
//! (the RK row of the work-precision table); a module of the `support` of the test crates that use
//! it (`#[path = "../support"]` in their `main.rs`) and included by `#[path]` in the bench, so each
//! user compiles its own copy.
//!
//! It builds its own first-order system `y' = A_s y + g_s + b cos(omega tau)` of each contact state
//! from the raw fields of [`System`] (the one site `sites[0]` and its two faces' gap, stiffness
//! and dashpot; an engaged face's dashpot added to `C` here, not through `System::damping_in`)
//! and nothing of the exact integrator.
//! See the header of `tests/integrate/beam_vs_rk.rs` for the step control, the switch location and
//! the measured accuracy.
#![allow(dead_code)] // each includer uses a subset (the bench reads no step counts)

use vibroimpact::integrate::EventKind;
use vibroimpact::model::System;

/// The three contact states of the oracle (its own enum: it does not rely on the crate's).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cs {
    Free,
    Site1,
    Site2,
}

impl Cs {
    pub fn idx(self) -> usize {
        match self {
            Cs::Free => 0,
            Cs::Site1 => 1,
            Cs::Site2 => 2,
        }
    }
}

/// An event found by the oracle.
#[derive(Debug, Clone, Copy)]
pub struct RkEvent {
    pub tau: f64,
    pub site: u8,
    pub kind: EventKind,
    pub v: f64,
}

/// First-order right-hand side `A_s y + g_s + b cos(omega tau)` of the three contact states,
/// built from the raw matrices of the [`System`].
pub struct Rhs {
    pub n2: usize,
    /// Contact dof and the index of its velocity.
    pub c: usize,
    pub cv: usize,
    pub gap1: f64,
    pub gap2: f64,
    /// `A_s`, row-major 2n x 2n.
    pub a: [Vec<f64>; 3],
    /// `g_s` (2n).
    pub g: [Vec<f64>; 3],
    /// `b` (2n).
    pub b: Vec<f64>,
    pub omega: f64,
}

impl Rhs {
    pub fn new(sys: &System, omega: f64) -> Rhs {
        let n = sys.mass.nrows();
        let n2 = 2 * n;
        let site = &sys.sites[0];
        let c = site.dof;
        let pos = site.pos.expect("the oracle's site has a positive face");
        let neg = site.neg.expect("the oracle's site has a negative face");
        // Stiffness and dashpot of the engaged face of each state (the dashpot 0 unless
        // `contact.damping` is on).
        let kc = [0.0, pos.stiffness, neg.stiffness];
        let cd = [0.0, pos.damping, neg.damping];
        let minv = sys
            .mass
            .clone()
            .try_inverse()
            .expect("mass matrix invertible");
        let mut a: [Vec<f64>; 3] = [vec![0.0; n2 * n2], vec![0.0; n2 * n2], vec![0.0; n2 * n2]];
        let mut g: [Vec<f64>; 3] = [vec![0.0; n2], vec![0.0; n2], vec![0.0; n2]];
        // Contact force on dof c: Site1: -kc (x_c - gap1) - cd v_c = -kc x_c + kc gap1 - cd v_c,
        //                         Site2: -kc (x_c + gap2) - cd v_c = -kc x_c - kc gap2 - cd v_c.
        let preload = [0.0, kc[1] * pos.gap, -kc[2] * neg.gap];
        for s in 0..3 {
            let mut ks = sys.stiffness.clone();
            let mut cs = sys.damping.clone();
            if s != 0 {
                ks[(c, c)] += kc[s];
                if cd[s] != 0.0 {
                    cs[(c, c)] += cd[s];
                }
            }
            let mk = &minv * &ks;
            let mc = &minv * &cs;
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
            gap1: pos.gap,
            gap2: neg.gap,
            a,
            g,
            b,
            omega,
        }
    }

    pub fn eval(&self, s: Cs, tau: f64, y: &[f64], out: &mut [f64]) {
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
pub struct Rk {
    pub f: Rhs,
    /// Local tolerance (relative and absolute).
    pub tol: f64,
    pub k: [Vec<f64>; 7],
    pub tmp: Vec<f64>,
    /// Accepted and rejected step counts.
    pub accepted: usize,
    pub rejected: usize,
}

impl Rk {
    pub fn new(f: Rhs, tol: f64) -> Rk {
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
    pub fn step(&mut self, s: Cs, tau: f64, y: &[f64], h: f64, out: &mut [f64]) -> f64 {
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
            tmp[i] = y[i]
                + h * (A61 * k[0][i]
                    + A62 * k[1][i]
                    + A63 * k[2][i]
                    + A64 * k[3][i]
                    + A65 * k[4][i]);
        }
        f.eval(s, tau + h, tmp, &mut k[5]);
        for i in 0..n2 {
            out[i] = y[i]
                + h * (B1 * k[0][i] + B3 * k[2][i] + B4 * k[3][i] + B5 * k[4][i] + B6 * k[5][i]);
        }
        f.eval(s, tau + h, out, &mut k[6]);
        let mut sum = 0.0;
        for i in 0..n2 {
            let e = h
                * (E1 * k[0][i]
                    + E3 * k[2][i]
                    + E4 * k[3][i]
                    + E5 * k[4][i]
                    + E6 * k[5][i]
                    + E7 * k[6][i]);
            let sc = tol * (1.0 + y[i].abs().max(out[i].abs()));
            sum += (e / sc) * (e / sc);
        }
        (sum / n2 as f64).sqrt()
    }

    /// The contact transition out of `s` if `x_c` lies across a threshold, as
    /// (threshold, new state, site, kind).
    pub fn crossing(&self, s: Cs, xc: f64) -> Option<(f64, Cs, u8, EventKind)> {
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
    pub fn run(&mut self, tau_end: f64) -> (Vec<RkEvent>, Vec<f64>) {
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
