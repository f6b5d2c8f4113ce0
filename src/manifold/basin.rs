//! Basins of attraction by brute force (paper Section 6.2.3: "for other situations it is
//! necessary to revert to brute force number crunching"): a grid of initial conditions on a 2-D
//! section, each iterated with the return map until it is captured by one of the known
//! attractors, in parallel (rayon).

use crate::poincare::{PoincareMap, SectionKind};
use nalgebra::DVector;
use rayon::prelude::*;
use serde::Serialize;

/// Label of a cell that lies off the section (`v <= 0` on Sigma).
pub const OFF_SECTION: i32 = -2;
/// Label of a cell not captured within `max_iter` iterates (or whose map failed).
pub const UNDECIDED: i32 = -1;

/// Settings of a basin computation (defaults in brackets).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BasinSettings {
    /// Window `[u0_min, u0_max, u1_min, u1_max]` in section coordinates: `(phase, v)` on Sigma,
    /// `(x, v)` on Sigma_t.
    pub window: [f64; 4],
    /// Cells per axis (the grid is `grid x grid`; 100).
    pub grid: usize,
    /// Most map iterates per cell (3000: the foci contract by `exp(-zeta T)` = 0.993 per impact at
    /// omega = 4.4, so a spiral from the window's edge needs several hundred).
    pub max_iter: usize,
    /// Capture radius around an attractor, scaled coordinates (see `scale`; the `basin` task
    /// takes a quarter of the smallest distance among the saddle and the foci).
    pub capture: f64,
    /// Consecutive iterates within the capture radius needed for a label (10: more than a turn of
    /// the spiral for rotation angles above 0.6 rad per impact).
    pub confirm: usize,
    /// Scale of each coordinate for the capture distance.
    pub scale: [f64; 2],
}

/// A computed basin picture.
#[derive(Debug, Clone, Serialize)]
pub struct Basin {
    /// The window.
    pub window: [f64; 4],
    /// Cells per axis.
    pub grid: usize,
    /// Label per cell, row-major with row `i` at `u1 = u1_min + (i + 1/2) h1` and column `j` at
    /// `u0 = u0_min + (j + 1/2) h0`: the attractor index, [`UNDECIDED`] or [`OFF_SECTION`].
    pub labels: Vec<i32>,
    /// Cells per label, indexed as the attractors, then undecided, then off-section.
    pub counts: Vec<usize>,
    /// Mean iterates to capture of the labelled cells.
    pub mean_iterations: f64,
}

impl Basin {
    /// Centre of cell `(i, j)` (row `i` in `u1`, column `j` in `u0`).
    pub fn center(&self, i: usize, j: usize) -> [f64; 2] {
        let w = self.window;
        let h0 = (w[1] - w[0]) / self.grid as f64;
        let h1 = (w[3] - w[2]) / self.grid as f64;
        [w[0] + (j as f64 + 0.5) * h0, w[2] + (i as f64 + 0.5) * h1]
    }

    /// Cells with a 4-neighbour of a different attractor label (both labels `>= 0`): the
    /// numerical basin boundary.
    pub fn boundary_cells(&self) -> Vec<(usize, usize)> {
        let n = self.grid;
        let mut out = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let l = self.labels[i * n + j];
                if l < 0 {
                    continue;
                }
                let nb = [
                    (i.wrapping_sub(1), j),
                    (i + 1, j),
                    (i, j.wrapping_sub(1)),
                    (i, j + 1),
                ];
                if nb.iter().any(|&(a, b)| {
                    a < n && b < n && self.labels[a * n + b] >= 0 && self.labels[a * n + b] != l
                }) {
                    out.push((i, j));
                }
            }
        }
        out
    }
}

/// Distance in scaled coordinates, with coordinate 0 taken modulo `period` when given.
fn sdist(a: &DVector<f64>, b: &[f64; 2], scale: &[f64; 2], period: Option<f64>) -> f64 {
    let mut d0 = a[0] - b[0];
    if let Some(t) = period {
        d0 -= (d0 / t).round() * t;
    }
    (d0 / scale[0]).hypot((a[1] - b[1]) / scale[1])
}

/// Label every cell of the grid by the attractor (among `attractors`, 2-D section coordinates)
/// that captures it.
///
/// `map` must be a 2-D section map (the s.d.o.f.); it is cloned once per worker thread.
pub fn compute(map: &PoincareMap, attractors: &[[f64; 2]], s: &BasinSettings) -> Basin {
    let n = s.grid;
    let period = (map.kind() == SectionKind::Impact).then(|| map.period());
    let proto = Basin {
        window: s.window,
        grid: n,
        labels: Vec::new(),
        counts: Vec::new(),
        mean_iterations: 0.0,
    };
    let cells: Vec<(i32, usize)> = (0..n * n)
        .into_par_iter()
        .map_init(
            || map.clone(),
            |m, idx| {
                let c = proto.center(idx / n, idx % n);
                let u = DVector::from_vec(vec![c[0], c[1]]);
                let Some(mut st) = m.state_from(&u, 1000) else {
                    return (OFF_SECTION, 0);
                };
                let mut run = 0usize;
                let mut last = UNDECIDED;
                let mut q = DVector::zeros(st.y.len());
                for it in 0..s.max_iter {
                    if m.iterate(&mut st, 1, false, |_| {}).is_err() {
                        return (UNDECIDED, it);
                    }
                    m.coords_into(&st, &mut q);
                    let hit = attractors
                        .iter()
                        .position(|a| sdist(&q, a, &s.scale, period) < s.capture);
                    match hit {
                        Some(k) if k as i32 == last => run += 1,
                        Some(k) => {
                            last = k as i32;
                            run = 1;
                        }
                        None => {
                            last = UNDECIDED;
                            run = 0;
                        }
                    }
                    if run >= s.confirm {
                        return (last, it + 1);
                    }
                }
                (UNDECIDED, s.max_iter)
            },
        )
        .collect();
    let mut counts = vec![0usize; attractors.len() + 2];
    let (mut sum, mut lab) = (0.0, 0usize);
    for &(l, it) in &cells {
        match l {
            UNDECIDED => counts[attractors.len()] += 1,
            OFF_SECTION => counts[attractors.len() + 1] += 1,
            k => {
                counts[k as usize] += 1;
                sum += it as f64;
                lab += 1;
            }
        }
    }
    Basin {
        labels: cells.iter().map(|c| c.0).collect(),
        counts,
        mean_iterations: if lab > 0 { sum / lab as f64 } else { 0.0 },
        ..proto
    }
}

/// Scaled distance of `q` to a curve and (on Sigma) its translates by multiples of T.
pub fn distance_to_stable(
    q: &DVector<f64>,
    curve: &[DVector<f64>],
    scale: &[f64],
    section: SectionKind,
    tp: f64,
) -> f64 {
    if section != SectionKind::Impact {
        return super::distance_to_polyline(q, curve, scale);
    }
    let (lo, hi) = curve
        .iter()
        .filter(|c| c[0].is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |m, c| {
            (m.0.min(c[0]), m.1.max(c[0]))
        });
    if !lo.is_finite() {
        return f64::INFINITY;
    }
    let m0 = ((q[0] - hi) / tp).floor() as i64;
    let m1 = ((q[0] - lo) / tp).ceil() as i64;
    (m0..=m1)
        .map(|m| {
            let mut qq = q.clone();
            qq[0] -= m as f64 * tp;
            super::distance_to_polyline(&qq, curve, scale)
        })
        .fold(f64::INFINITY, f64::min)
}
