//! Adaptive Dormand-Prince 5(4) oracle for a rod on several supports, independent of the exact
//! integrator: it builds the vector field from the raw fields of [`System`] (mass, damping,
//! stiffness, loads, base, the constant load, and each face's gap, stiffness and dashpot), with `M^-1` from
//! nalgebra's inverse, and none of `System`'s helpers (`stiffness_in`, `contact_load`,
//! `first_order_matrix`, `harmonic_load`) nor anything of `integrate` but the `EventKind` label.
//!
//! Step control as `tests/support/dopri.rs`: RMS of the embedded error against
//! `tol (1 + max(|y_n|, |y_n+1|))`, factor `0.9 err^-1/5` in `[0.2, 5]`, `h <= 0.02`. A switch:
//! when an accepted step ends with some face across its threshold (or a cubic Hermite
//! interpolant of a site's displacement crosses one inside the step, confirmed by a re-step),
//! the oracle bisects the step fraction `theta` (RK steps from the step start) down to
//! `theta h < 1e-14` for the first `theta` at which any face has crossed, switches every face
//! crossed there (simultaneous crossings) with its displacement pinned on the threshold, and
//! continues. Its own error is estimated by a second run at another tolerance.
//!
//! [`Oracle::with_stops_moving_by`] moves every stop by `-b(tau)`, `b = a cos(omega tau)`: the
//! relative model of a base excitation whose stops are fixed in space (a face engaged while
//! `x_d + b -+ g` is past zero, its force `-(k (x_d + b -+ g) + c (v_d + b'))`), written from
//! the equations of motion without the exact integrator's change to absolute coordinates.
#![allow(dead_code)]

use nalgebra::DMatrix;
use vibroimpact::integrate::{EventKind, State};
use vibroimpact::model::{Side, System};

/// The engaged flags of `st`, one per face in the oracle's order (by site, positive face
/// first): the `eng0` of [`Oracle::run`] and the comparison of its end state.
pub fn engaged_faces(sys: &System, st: &State) -> Vec<bool> {
    let mut v = Vec::new();
    for (j, s) in sys.sites.iter().enumerate() {
        for side in [Side::Pos, Side::Neg] {
            if s.face(side).is_some() {
                v.push(st.faces.engaged(j, side));
            }
        }
    }
    v
}

/// A switch found by the oracle.
#[derive(Debug, Clone, Copy)]
pub struct OEvent {
    pub tau: f64,
    pub site: usize,
    pub side: Side,
    pub kind: EventKind,
    pub v: f64,
}

/// The oracle.
pub struct Oracle {
    n: usize,
    minv: DMatrix<f64>,
    k: DMatrix<f64>,
    c: DMatrix<f64>,
    fc: Vec<f64>,
    fs: Vec<f64>,
    /// The constant load (gravity, static loads; zero without), from `System::constant`.
    f0: Vec<f64>,
    /// (site, side, dof, gap, stiffness, dashpot) of every face.
    faces: Vec<(usize, Side, usize, f64, f64, f64)>,
    omega: f64,
    /// The amplitude `a` of the stops' motion `-a cos(omega tau)` (0: fixed stops).
    stops_a: f64,
    tol: f64,
    kbuf: [Vec<f64>; 7],
    tmp: Vec<f64>,
    force: Vec<f64>,
}

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A: [[f64; 5]; 5] = [
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
    ],
];
const B: [f64; 6] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

impl Oracle {
    pub fn new(s: &System, omega: f64, tol: f64) -> Oracle {
        let n = s.mass.nrows();
        let minv = s
            .mass
            .clone()
            .try_inverse()
            .expect("mass matrix invertible");
        let w2 = omega * omega;
        let fc = (0..n).map(|i| s.force[i] + w2 * s.base[i]).collect();
        let fs = (0..n).map(|i| s.force_sin[i]).collect();
        let f0 = (0..n)
            .map(|i| s.constant.as_ref().map_or(0.0, |c| c.load[i]))
            .collect();
        let mut faces = Vec::new();
        for (j, site) in s.sites.iter().enumerate() {
            if let Some(f) = site.pos {
                faces.push((j, Side::Pos, site.dof, f.gap, f.stiffness, f.damping));
            }
            if let Some(f) = site.neg {
                faces.push((j, Side::Neg, site.dof, f.gap, f.stiffness, f.damping));
            }
        }
        Oracle {
            n,
            minv,
            k: s.stiffness.clone(),
            c: s.damping.clone(),
            fc,
            fs,
            f0,
            faces,
            omega,
            stops_a: 0.0,
            tol,
            kbuf: std::array::from_fn(|_| vec![0.0; 2 * n]),
            tmp: vec![0.0; 2 * n],
            force: vec![0.0; n],
        }
    }

    /// The stops move by `-a cos(omega tau)` (module docs).
    pub fn with_stops_moving_by(mut self, a: f64) -> Oracle {
        self.stops_a = a;
        self
    }

    /// The base displacement `b(tau)` and velocity `b'(tau)` the stops move against.
    fn base(&self, tau: f64) -> (f64, f64) {
        let a = self.stops_a;
        (
            a * (self.omega * tau).cos(),
            -a * self.omega * (self.omega * tau).sin(),
        )
    }

    /// Signed distance of face `i` to its threshold at `tau`, >= 0 on the side of `engaged`.
    fn g(&self, i: usize, engaged: bool, tau: f64, y: &[f64]) -> f64 {
        let (_, side, d, gap, _, _) = self.faces[i];
        let x = y[d] + self.base(tau).0;
        match (side, engaged) {
            (Side::Pos, false) => gap - x,
            (Side::Pos, true) => x - gap,
            (Side::Neg, false) => x + gap,
            (Side::Neg, true) => -gap - x,
        }
    }

    fn eval(&mut self, eng: &[bool], tau: f64, y: &[f64], out: &mut [f64]) {
        let n = self.n;
        let (cw, sw) = ((self.omega * tau).cos(), (self.omega * tau).sin());
        for i in 0..n {
            let mut f = self.fc[i] * cw + self.fs[i] * sw + self.f0[i];
            for j in 0..n {
                f -= self.k[(i, j)] * y[j] + self.c[(i, j)] * y[n + j];
            }
            self.force[i] = f;
        }
        let (b, db) = self.base(tau);
        for (fi, &(_, side, d, gap, k, c)) in self.faces.iter().enumerate() {
            if eng[fi] {
                let shift = match side {
                    Side::Pos => y[d] + b - gap,
                    Side::Neg => y[d] + b + gap,
                };
                self.force[d] -= k * shift + c * (y[n + d] + db);
            }
        }
        for i in 0..n {
            out[i] = y[n + i];
            let mut a = 0.0;
            for j in 0..n {
                a += self.minv[(i, j)] * self.force[j];
            }
            out[n + i] = a;
        }
    }

    fn step(&mut self, eng: &[bool], tau: f64, y: &[f64], h: f64, out: &mut [f64]) -> f64 {
        let n2 = 2 * self.n;
        let cs = [0.0, C2, C3, C4, C5, 1.0];
        let mut kb = std::mem::take(&mut self.kbuf);
        let mut tmp = std::mem::take(&mut self.tmp);
        self.eval(eng, tau, y, &mut kb[0]);
        for st in 1..6 {
            for i in 0..n2 {
                let mut a = 0.0;
                for j in 0..st {
                    a += A[st - 1][j] * kb[j][i];
                }
                tmp[i] = y[i] + h * a;
            }
            let (head, tail) = kb.split_at_mut(st);
            let _ = head;
            self.eval(eng, tau + cs[st] * h, &tmp, &mut tail[0]);
        }
        for i in 0..n2 {
            let mut a = 0.0;
            for j in 0..6 {
                a += B[j] * kb[j][i];
            }
            out[i] = y[i] + h * a;
        }
        let (head, tail) = kb.split_at_mut(6);
        let _ = head;
        self.eval(eng, tau + h, out, &mut tail[0]);
        let mut sum = 0.0;
        for i in 0..n2 {
            let mut e = 0.0;
            for j in 0..7 {
                e += E[j] * kb[j][i];
            }
            let e = h * e;
            let sc = self.tol * (1.0 + y[i].abs().max(out[i].abs()));
            sum += (e / sc) * (e / sc);
        }
        self.kbuf = kb;
        self.tmp = tmp;
        (sum / n2 as f64).sqrt()
    }

    fn crossed(&self, eng: &[bool], tau: f64, y: &[f64]) -> bool {
        (0..self.faces.len()).any(|i| self.g(i, eng[i], tau, y) < 0.0)
    }

    /// Integrate from `y0` with engaged faces `eng0` (in the order of the sites' faces) at
    /// tau = 0 to `tau_end`: the switches and the final state.
    pub fn run(
        &mut self,
        y0: &[f64],
        eng0: &[bool],
        tau_end: f64,
    ) -> (Vec<OEvent>, Vec<f64>, Vec<bool>) {
        let n = self.n;
        let n2 = 2 * n;
        let mut y = y0.to_vec();
        let mut eng = eng0.to_vec();
        let (mut y1, mut ye) = (vec![0.0; n2], vec![0.0; n2]);
        let (mut tau, mut h) = (0.0f64, 1e-4);
        let h_max = 0.02;
        let mut events = Vec::new();
        let dofs: Vec<usize> = self.faces.iter().map(|f| f.2).collect();
        while tau < tau_end {
            let last = tau + h >= tau_end;
            let hs = if last { tau_end - tau } else { h };
            let err = self.step(&eng, tau, &y, hs, &mut y1);
            assert!(err.is_finite(), "oracle state non-finite at tau = {tau}");
            if err > 1.0 {
                h = hs * (0.9 * err.powf(-0.2)).max(0.2);
                continue;
            }
            let grow = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            let mut hi = if self.crossed(&eng, tau + hs, &y1) {
                Some(1.0)
            } else {
                None
            };
            if hi.is_none() {
                // Entered and left within the step: a Hermite interpolant of each face's dof.
                'scan: for j in 1..32 {
                    let t = j as f64 / 32.0;
                    let (t2, t3) = (t * t, t * t * t);
                    let mut yi = y.clone();
                    for &d in &dofs {
                        let (x0, x1, d0, d1) = (y[d], y1[d], hs * y[n + d], hs * y1[n + d]);
                        yi[d] = (2.0 * t3 - 3.0 * t2 + 1.0) * x0
                            + (t3 - 2.0 * t2 + t) * d0
                            + (-2.0 * t3 + 3.0 * t2) * x1
                            + (t3 - t2) * d1;
                    }
                    if self.crossed(&eng, tau + t * hs, &yi) {
                        self.step(&eng, tau, &y, t * hs, &mut ye);
                        if self.crossed(&eng, tau + t * hs, &ye) {
                            hi = Some(t);
                        }
                        break 'scan;
                    }
                }
            }
            if let Some(mut b) = hi {
                let mut a = 0.0f64;
                while (b - a) * hs > 1e-14 {
                    let m = 0.5 * (a + b);
                    if m <= a || m >= b {
                        break;
                    }
                    self.step(&eng, tau, &y, m * hs, &mut ye);
                    if self.crossed(&eng, tau + m * hs, &ye) {
                        b = m;
                    } else {
                        a = m;
                    }
                }
                self.step(&eng, tau, &y, b * hs, &mut ye);
                tau += b * hs;
                let mut new = eng.clone();
                let (b_now, db_now) = self.base(tau);
                for i in 0..self.faces.len() {
                    if self.g(i, eng[i], tau, &ye) < 0.0 {
                        let (site, side, d, gap, _, _) = self.faces[i];
                        ye[d] = if side == Side::Pos { gap } else { -gap } - b_now;
                        new[i] = !eng[i];
                        events.push(OEvent {
                            tau,
                            site,
                            side,
                            kind: if eng[i] {
                                EventKind::Leave
                            } else {
                                EventKind::Enter
                            },
                            v: ye[n + d] + db_now,
                        });
                    }
                }
                eng = new;
                y.copy_from_slice(&ye);
                h = hs.min(h_max);
                continue;
            }
            y.copy_from_slice(&y1);
            tau = if last { tau_end } else { tau + hs };
            h = (hs * grow).min(h_max);
        }
        (events, y, eng)
    }
}
