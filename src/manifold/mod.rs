//! One-dimensional stable and unstable half-manifolds of saddle fixed points of the return maps,
//! their homoclinic intersections, and brute-force basins of attraction (paper Section 6.2.3,
//! Figs. 19-20; the paper uses Parker and Chua's algorithm, its ref. \[33\]).
//!
//! # The half-manifolds
//! A saddle `p` of `P^k` with one real multiplier `mu` outside the unit circle has a
//! one-dimensional unstable manifold `W^u`; removing `p` leaves two half-manifolds `W^u_{1/2}`,
//! one on each side of `p` along the unstable eigenvector `e_u`. With `mu_e = mu` (or `mu^2`
//! when `mu < 0`, since then `P` swaps the halves and `P^2` keeps them) the segment
//! `D = {p + delta mu_e^f e_u : f in [0, 1]}` is a fundamental domain (to `O(delta^2)`, the
//! error of the linear approximation), and the half-manifold is the union of the images
//! `P^{j}(D)`, `j = 0, 1, ...` (Parker and Chua, "Practical numerical algorithms for chaotic
//! systems", 1989, Sect. 6.4). A point is labelled by its level `j` and its parameter `f` and is
//! computed from the fundamental domain directly, `q(j, f) = P^j(p + delta mu_e^f e_u)`, so
//! an inserted point carries no interpolation error.
//!
//! Each level starts from the images of the previous level's points and is refined until, with
//! all distances measured in scaled coordinates (`(u_i - p_i) / s_i`, see [`Resolution`]),
//! - neighbours are at most `max_dist` apart,
//! - the angle between consecutive segments is at most `max_angle`, and the product of the
//!   angle and the longer segment at most `max_dist_angle`
//!
//! (the accuracy conditions of Krauskopf and Osinga, "Growing 1D and quasi-2D unstable
//! manifolds of maps", J. Comput. Phys. 146 (1998) 404-419, and of Hobson, J. Comput. Phys. 104
//! (1993) 14-22): where a condition fails, the parameter midpoint is inserted. Refinement stops
//! below `min_dist` or when the parameters of two neighbours are closer than `min_param` (a
//! discontinuity of the map, e.g. at grazing: the curve is then broken there).
//!
//! The stable half-manifolds are the unstable ones of the inverse map (the s.d.o.f. only,
//! [`inverse::SdofBackward`]), grown along the stable eigenvector with `1 / lambda_s`.
//!
//! # Coordinates
//! On Sigma the reduced coordinates are `(phase, y without x_c)`; the phase lives on a circle of
//! length T. The manifolds are computed for the LIFT of the map to the real line: the image's
//! first coordinate is `u_0 + (elapsed time) - n T` with `n` the forcing periods of the fixed
//! point, which keeps the saddle fixed and the curves continuous. A point `(u_0, ...)` of the lift
//! is the point `(u_0 mod T, ...)` of the section; homoclinic intersections are searched between
//! `W^u(p)` and all translates `W^s(p) + m (T, 0)` (each translate is the stable manifold of the
//! same saddle in the lift).

pub mod basin;
pub mod fixed;
pub mod inverse;
pub mod picture;

use crate::model::{Side, System};
use crate::poincare::{PoincareMap, Section, SectionKind};
use nalgebra::DVector;
use serde::Serialize;

/// Errors of the fixed-point search a manifold or basin needs ([`fixed::find`]).
///
/// The failures to find the saddle keep the wording they had as invalid values of `omega` or
/// `continue_from` (`invalid value 4.8 for `omega`: allowed an omega where ...`), so the
/// command line prints the same text; they are numerical outcomes at a valid input, not bad
/// input ([`crate::ErrorKind::Numerical`]).
#[derive(Debug, thiserror::Error)]
pub enum ManifoldError {
    /// The model could not be built.
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
    /// A return map failed.
    #[error(transparent)]
    Map(#[from] crate::poincare::PoincareError),
    /// An orbit solve or eigen-decomposition failed.
    #[error(transparent)]
    Orbit(#[from] crate::orbit::OrbitError),
    /// No stable period-one orbit is reached from rest at `continue_from` (3000, 10000 and
    /// 30000 impacts of transient).
    #[error("invalid value {continue_from} for `continue_from`: allowed an omega with a stable period-one orbit reached from rest")]
    NoStableStart {
        /// The start frequency.
        continue_from: f64,
    },
    /// The continuation from `continue_from` towards `omega` failed.
    #[error("invalid value {continue_from} for `continue_from`: allowed an omega whose orbit can be continued to omega = {omega} ({source})")]
    Continuation {
        /// The start frequency.
        continue_from: f64,
        /// The saddle's frequency.
        omega: f64,
        /// Why the continuation failed.
        source: Box<crate::continuation::ContinuationError>,
    },
    /// The branch from `continue_from` ended before `omega`.
    #[error("invalid value {continue_from} for `continue_from`: allowed an omega whose branch reaches omega = {omega}")]
    BranchShort {
        /// The start frequency.
        continue_from: f64,
        /// The saddle's frequency.
        omega: f64,
    },
    /// Newton found no period-one orbit at `omega`.
    #[error(
        "invalid value {omega} for `omega`: allowed an omega with a period-one orbit ({source})"
    )]
    NoOrbit {
        /// The frequency.
        omega: f64,
        /// Why Newton failed.
        source: crate::orbit::OrbitError,
    },
    /// The period-one orbit at `omega` is not a saddle with exactly one real unstable
    /// multiplier.
    #[error("invalid value {omega} for `omega`: allowed an omega where the period-one orbit found is a saddle with one real unstable multiplier (found {outside} outside the unit circle, largest |mu| = {spectral_radius:.6})")]
    NotASaddle {
        /// The frequency.
        omega: f64,
        /// Multipliers outside the unit circle.
        outside: usize,
        /// Largest multiplier modulus.
        spectral_radius: f64,
    },
    /// The unstable eigenvector of the saddle could not be computed.
    #[error("invalid value {omega} for `omega`: allowed a saddle with a computable eigenvector")]
    NoEigenvector {
        /// The frequency.
        omega: f64,
    },
    /// The saddle has no stable focus next to it (the basin picture needs an attractor to
    /// capture the cells).
    #[error("invalid value {omega} for `omega`: allowed an omega where stable foci are found next to the saddle")]
    NoFoci {
        /// The frequency.
        omega: f64,
    },
    /// The census asked for (`orbit`) has no such entry.
    #[error("invalid value {entry} for `orbit`: allowed an entry of the census at omega = {omega} ({count} orbit(s){}; `orbit --search` lists them)", if *count > 0 { format!(": 0..={}", count - 1) } else { String::new() })]
    NoCensusEntry {
        /// The entry asked for.
        entry: usize,
        /// Orbits in the census.
        count: usize,
        /// The frequency.
        omega: f64,
    },
}

/// Base forcing period of the states the lifted forward map starts from: phases down to
/// `-BASE_PERIOD T` are representable (`Time` counts periods as `u64`), while the integrator's
/// minimum step `8 eps (1 + tau)` stays below 1e-11.
const BASE_PERIOD: u64 = 1000;

/// A map on the lifted section coordinates (see the module docs), `None` where it fails (no
/// impact, a point off the section, an integration failure).
pub trait LiftedMap {
    /// Apply the map once.
    fn apply(&mut self, u: &DVector<f64>) -> Option<DVector<f64>>;
}

/// The lifted forward map `P^k` of a section.
#[derive(Debug, Clone)]
pub struct ForwardMap {
    /// The return map.
    pub map: PoincareMap,
    /// Map iterates `k` per application.
    pub k: usize,
    /// Forcing periods `n` spanned by `k` iterates at the fixed point (the lift subtracts `n T`).
    pub periods: u64,
}

impl LiftedMap for ForwardMap {
    fn apply(&mut self, u: &DVector<f64>) -> Option<DVector<f64>> {
        if !u.iter().all(|z| z.is_finite()) {
            return None;
        }
        let start = self.map.state_from(u, BASE_PERIOD)?;
        let mut st = start.clone();
        self.map.iterate(&mut st, self.k, false, |_| {}).ok()?;
        let mut out = self.map.coords(&st);
        if self.map.kind() == SectionKind::Impact {
            let tp = self.map.period();
            out[0] = u[0] + start.time.until(st.time, tp) - self.periods as f64 * tp;
        }
        out.iter().all(|z| z.is_finite()).then_some(out)
    }
}

/// The lifted inverse map `P^-k` of the s.d.o.f. oscillator (2-D coordinates `(phase, v)` on
/// an impact section or `(x, v)` on Sigma_t).
#[derive(Debug, Clone)]
pub struct InverseMap {
    /// The backward flow.
    pub back: inverse::SdofBackward,
    /// The section.
    pub section: Section,
    /// The threshold of the section's face (the displacement of every point of the section).
    pub threshold: f64,
    /// Map iterates `k` per application.
    pub k: usize,
    /// Forcing periods `n` of the fixed point (the lift adds `n T`).
    pub periods: u64,
}

impl InverseMap {
    /// The inverse of `P^k` on `section` for the s.d.o.f. system `sys` at `omega`.
    ///
    /// # Errors
    /// As [`inverse::SdofBackward::new`].
    pub fn new(
        sys: &System,
        omega: f64,
        section: Section,
        k: usize,
        periods: u64,
    ) -> Result<InverseMap, inverse::InverseError> {
        let threshold = section.face().map_or(0.0, |f| sys.threshold(f));
        Ok(InverseMap {
            back: inverse::SdofBackward::new(sys, omega)?,
            section,
            threshold,
            k,
            periods,
        })
    }
}

impl LiftedMap for InverseMap {
    fn apply(&mut self, u: &DVector<f64>) -> Option<DVector<f64>> {
        if u.len() != 2 || !u.iter().all(|z| z.is_finite()) {
            return None;
        }
        let tp = self.back.period();
        match self.section {
            Section::Impact(face) => {
                let inward = match face.side {
                    Side::Pos => u[1] > 0.0,
                    Side::Neg => u[1] < 0.0,
                };
                if !inward {
                    return None;
                }
                let mut p = inverse::Point {
                    tau: u[0],
                    x: self.threshold,
                    v: u[1],
                };
                for _ in 0..self.k {
                    p = self.back.previous_impact(p, face).ok()?;
                }
                Some(DVector::from_vec(vec![
                    p.tau + self.periods as f64 * tp,
                    p.v,
                ]))
            }
            Section::Stroboscopic => {
                let p = inverse::Point {
                    tau: 0.0,
                    x: u[0],
                    v: u[1],
                };
                let q = self.back.back_to(p, -(self.k as f64) * tp).ok()?;
                Some(DVector::from_vec(vec![q.x, q.v]))
            }
        }
    }
}

/// Resolution of a computed half-manifold (defaults in brackets). Distances are in scaled
/// coordinates: coordinate `i` divided by `scale[i]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Resolution {
    /// Scale `s_i` of each coordinate (the span of the region of interest; default: chosen by
    /// the task from the fixed points, see `scene::manifolds`).
    pub scale: Vec<f64>,
    /// Distance `delta` of the fundamental domain from the saddle along the eigenvector (1e-6:
    /// the linear approximation's error `O(delta^2)` is then ~1e-12, below `min_dist` even after
    /// the stretching by `max_length / delta` = 1e7).
    pub delta: f64,
    /// Largest distance between neighbours, `Delta_max` (0.005: 0.5 % of the scale).
    pub max_dist: f64,
    /// Largest angle between consecutive segments, `alpha_max` in rad (0.3).
    pub max_angle: f64,
    /// Largest product of angle and segment length, `(Delta alpha)_max` (1e-3).
    pub max_dist_angle: f64,
    /// No refinement of segments shorter than this, `Delta_min` (1e-6).
    pub min_dist: f64,
    /// No refinement of parameter intervals shorter than this (1e-12 of the fundamental domain;
    /// a longer segment that remains is a discontinuity of the map and breaks the curve).
    pub min_param: f64,
    /// Arclength to grow each half-manifold to, scaled units (default 10).
    pub max_length: f64,
    /// Most points per half-manifold (default 20000).
    pub max_points: usize,
    /// Most levels `j` (images of the fundamental domain; default 1000; a level shorter than 1e-3 of the longest level so far also ends the growth: the
    /// curve has converged onto an attractor).
    pub max_levels: usize,
}

/// The most points of a half-manifold (20000, [`Resolution::max_points`]'s default; the
/// command line does not change it).
pub const MAX_MANIFOLD_POINTS: usize = 20_000;

impl Resolution {
    /// The defaults for coordinate scales `scale`.
    pub fn new(scale: Vec<f64>) -> Resolution {
        Resolution {
            scale,
            delta: 1e-6,
            max_dist: 0.005,
            max_angle: 0.3,
            max_dist_angle: 1e-3,
            min_dist: 1e-6,
            min_param: 1e-12,
            max_length: 10.0,
            max_points: MAX_MANIFOLD_POINTS,
            max_levels: 1000,
        }
    }

    /// Scaled Euclidean distance.
    pub fn dist(&self, a: &DVector<f64>, b: &DVector<f64>) -> f64 {
        a.iter()
            .zip(b.iter())
            .zip(&self.scale)
            .map(|((x, y), s)| ((x - y) / s).powi(2))
            .sum::<f64>()
            .sqrt()
    }
}

/// Stable or unstable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stability {
    /// `W^u`: grown with the forward map.
    Unstable,
    /// `W^s`: grown with the inverse map.
    Stable,
}

/// One computed half-manifold: a polyline in the (lifted) section coordinates.
#[derive(Debug, Clone, Serialize)]
pub struct HalfManifold {
    /// Stable or unstable.
    pub kind: Stability,
    /// Side of the saddle: +1 or -1 times the eigenvector.
    pub side: i8,
    /// The multiplier used for the fundamental domain (`mu`, or `1 / lambda_s` for `W^s`; squared
    /// when negative).
    pub multiplier: f64,
    /// The points in order from the saddle outward; a non-finite point breaks the curve.
    #[serde(skip)]
    pub points: Vec<DVector<f64>>,
    /// Level `j` of each point (`P^j` of the fundamental domain).
    #[serde(skip)]
    pub levels: Vec<u32>,
    /// Levels computed.
    pub level_count: usize,
    /// Arclength reached, scaled units.
    pub arclength: f64,
    /// Number of map applications spent.
    pub evaluations: usize,
    /// Number of breaks (unresolvable gaps: map discontinuities or failures).
    pub breaks: usize,
    /// True when `max_points` or `max_levels` stopped the growth before `max_length`.
    pub truncated: bool,
}

fn nan_vec(n: usize) -> DVector<f64> {
    DVector::from_element(n, f64::NAN)
}

fn finite(v: &DVector<f64>) -> bool {
    v.iter().all(|z| z.is_finite())
}

/// The intervals of one level to bisect (Parker-Chua's resolution rules, `Resolution`): too
/// long a chord, too sharp a turn between neighbouring chords, or a boundary between a mapped
/// and a failed point not yet narrowed to 1e-6 of the fundamental domain.
fn refinement_marks(level: &[(f64, DVector<f64>)], res: &Resolution) -> Vec<bool> {
    let m = level.len();
    let n = level.first().map_or(0, |(_, q)| q.len());
    let mut mark = vec![false; m.saturating_sub(1)];
    for i in 0..m - 1 {
        let (fa, a) = &level[i];
        let (fb, b) = &level[i + 1];
        if fb - fa < res.min_param {
            continue;
        }
        if !(finite(a) && finite(b)) {
            // Narrow down a failure boundary to 1e-6 of the domain, then leave it broken.
            if finite(a) != finite(b) && fb - fa > 1e-6 {
                mark[i] = true;
            }
            continue;
        }
        let d = res.dist(a, b);
        if d > res.max_dist {
            mark[i] = true;
        }
        if i + 2 < m && d > res.min_dist {
            let c = &level[i + 2].1;
            let d2 = res.dist(b, c);
            if finite(c) && d2 > res.min_dist {
                let u1: Vec<f64> = (0..n).map(|k| (b[k] - a[k]) / res.scale[k]).collect();
                let u2: Vec<f64> = (0..n).map(|k| (c[k] - b[k]) / res.scale[k]).collect();
                let dot: f64 = u1.iter().zip(&u2).map(|(x, y)| x * y).sum();
                let ang = (dot / (d * d2)).clamp(-1.0, 1.0).acos();
                if ang > res.max_angle || ang * d.max(d2) > res.max_dist_angle {
                    if level[i + 1].0 - level[i].0 >= res.min_param {
                        mark[i] = true;
                    }
                    if level[i + 2].0 - level[i + 1].0 >= res.min_param {
                        mark[i + 1] = true;
                    }
                }
            }
        }
    }
    mark
}

/// The point `q(j, f)`: the fundamental-domain point `p + dir mu^f` mapped `j` times (NaN once
/// the map fails), counting the map evaluations in `evals`.
fn eval_at<M: LiftedMap>(
    map: &mut M,
    p: &DVector<f64>,
    dir: &DVector<f64>,
    mu: f64,
    j: u32,
    f: f64,
    evals: &mut usize,
) -> DVector<f64> {
    let mut q = p + dir * mu.powf(f);
    for _ in 0..j {
        *evals += 1;
        q = match map.apply(&q) {
            Some(x) => x,
            None => return nan_vec(q.len()),
        };
    }
    q
}

/// Grow one half-manifold of the fixed point `p` of the lifted map `map` along the eigenvector
/// `e` (any length) with multiplier `mu` (`|mu| > 1` for `map`).
///
/// `map` must already be `P^2` (or its inverse) if the original multiplier was negative; pass
/// `mu` accordingly (positive).
pub fn grow<M: LiftedMap>(
    map: &mut M,
    p: &DVector<f64>,
    e: &DVector<f64>,
    mu: f64,
    side: i8,
    kind: Stability,
    res: &Resolution,
) -> HalfManifold {
    let n = p.len();
    let zero = DVector::zeros(n);
    let en = res.dist(e, &zero);
    let dir = e * (f64::from(side) * res.delta / en);
    let mut evaluations = 0usize;
    const N0: usize = 16;
    let mut level: Vec<(f64, DVector<f64>)> = (0..=N0)
        .map(|i| i as f64 / N0 as f64)
        .map(|f| (f, eval_at(map, p, &dir, mu, 0, f, &mut evaluations)))
        .collect();
    let mut points: Vec<DVector<f64>> = Vec::new();
    let mut levels: Vec<u32> = Vec::new();
    let mut arclength = 0.0;
    let mut truncated = false;
    let mut j: u32 = 0;
    let mut breaks = 0;
    let mut max_len: f64 = 0.0;
    let mut prev: Vec<(f64, DVector<f64>)> = Vec::new();
    'grow: loop {
        // Refine the current level.
        for _pass in 0..64 {
            let m = level.len();
            let mark = refinement_marks(&level, res);
            if !mark.iter().any(|&x| x) {
                break;
            }
            let mut next = Vec::with_capacity(m + mark.iter().filter(|&&x| x).count());
            for i in 0..m {
                next.push(level[i].clone());
                if i < m - 1 && mark[i] {
                    let f = 0.5 * (level[i].0 + level[i + 1].0);
                    let q = match (j, interpolate(&prev, f)) {
                        (0, _) | (_, None) => eval_at(map, p, &dir, mu, j, f, &mut evaluations),
                        (_, Some(pre)) => {
                            evaluations += 1;
                            map.apply(&pre).unwrap_or_else(|| nan_vec(n))
                        }
                    };
                    next.push((f, q));
                }
            }
            level = next;
            if points.len() + level.len() > res.max_points {
                truncated = true;
                break;
            }
        }
        // Append the level (its f = 1 point is the next level's f = 0 point to O(delta^2)).
        let last_level = j as usize + 1 >= res.max_levels || truncated;
        let m = level.len();
        let upto = if last_level { m } else { m - 1 };
        for (_, q) in level.iter().take(upto) {
            if let Some(prev) = points.last() {
                if finite(prev) && finite(q) {
                    let d = res.dist(prev, q);
                    if d > 2.0 * res.max_dist {
                        // Unresolvable gap: a discontinuity of the map.
                        points.push(nan_vec(n));
                        levels.push(j);
                        breaks += 1;
                    } else {
                        arclength += d;
                    }
                } else if !finite(q) && finite(prev) {
                    breaks += 1;
                }
            }
            points.push(q.clone());
            levels.push(j);
            if arclength >= res.max_length {
                break 'grow;
            }
        }
        if last_level {
            truncated = truncated || arclength < res.max_length;
            break;
        }
        let level_len: f64 = level
            .windows(2)
            .filter(|w| finite(&w[0].1) && finite(&w[1].1))
            .map(|w| res.dist(&w[0].1, &w[1].1))
            .sum();
        max_len = max_len.max(level_len);
        if level_len < 1e-3 * max_len {
            break;
        }
        // Next level: the images of this level's points.
        j += 1;
        prev = level.clone();
        level = level
            .into_iter()
            .map(|(f, q)| {
                let img = if finite(&q) {
                    evaluations += 1;
                    map.apply(&q).unwrap_or_else(|| nan_vec(n))
                } else {
                    q
                };
                (f, img)
            })
            .collect();
        if level.iter().all(|(_, q)| !finite(q)) {
            break;
        }
    }
    HalfManifold {
        kind,
        side,
        multiplier: mu,
        points,
        levels,
        level_count: j as usize + 1,
        arclength,
        evaluations,
        breaks,
        truncated,
    }
}

/// The pre-image of parameter `f` on the previous level: quadratic (Lagrange) interpolation in
/// `f` through the three stored points nearest `f`, exact when `f` is stored. `None` near a
/// failed point (the caller then maps from the fundamental domain).
///
/// The interpolation error, at most the sagitta of the resolved previous level
/// (`~ Delta^2 kappa / 8`, below `max_dist_angle / 8` by the refinement conditions, and one
/// order smaller for the quadratic), lies mostly across the curve, where the map contracts (the
/// stable directions of `P` for `W^u`, of `P^-1` for `W^s`), so it does not accumulate over
/// levels (Hobson 1993, Krauskopf and Osinga 1998).
fn interpolate(prev: &[(f64, DVector<f64>)], f: f64) -> Option<DVector<f64>> {
    if prev.len() < 3 {
        return None;
    }
    let i = prev.partition_point(|(g, _)| *g < f);
    if i < prev.len() && prev[i].0 == f {
        return finite(&prev[i].1).then(|| prev[i].1.clone());
    }
    // Three consecutive points around f: prev[i - 1] < f < prev[i], plus the next (or previous).
    if i == 0 || i >= prev.len() {
        return None;
    }
    let lo = (i - 1).min(prev.len() - 3);
    let pts = &prev[lo..lo + 3];
    if !pts.iter().all(|(_, q)| finite(q)) {
        return None;
    }
    let (f0, f1, f2) = (pts[0].0, pts[1].0, pts[2].0);
    let l0 = (f - f1) * (f - f2) / ((f0 - f1) * (f0 - f2));
    let l1 = (f - f0) * (f - f2) / ((f1 - f0) * (f1 - f2));
    let l2 = (f - f0) * (f - f1) / ((f2 - f0) * (f2 - f1));
    Some(&pts[0].1 * l0 + &pts[1].1 * l1 + &pts[2].1 * l2)
}

/// Scaled distance of `q` to the polyline `pts` (segments between consecutive finite points).
pub fn distance_to_polyline(q: &DVector<f64>, pts: &[DVector<f64>], scale: &[f64]) -> f64 {
    let n = q.len();
    let mut best = f64::INFINITY;
    for w in pts.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        if !(finite(a) && finite(b)) {
            continue;
        }
        let mut ab2 = 0.0;
        let mut aq_ab = 0.0;
        for k in 0..n {
            let ab = (b[k] - a[k]) / scale[k];
            let aq = (q[k] - a[k]) / scale[k];
            ab2 += ab * ab;
            aq_ab += ab * aq;
        }
        let t = if ab2 > 0.0 {
            (aq_ab / ab2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let d2: f64 = (0..n)
            .map(|k| ((q[k] - a[k] - t * (b[k] - a[k])) / scale[k]).powi(2))
            .sum();
        best = best.min(d2.sqrt());
    }
    best
}

/// A transversal crossing of two polylines in the plane (the first two coordinates).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Crossing {
    /// The crossing point `(u_0, u_1)` (lifted coordinates of the first curve).
    pub point: [f64; 2],
    /// Index of the segment in the first curve.
    pub segment_a: usize,
    /// Index of the segment in the second curve.
    pub segment_b: usize,
    /// Translate `m` of the second curve (by `m` times the period of coordinate 0).
    pub shift: i64,
}

/// `[x_min, x_max, y_min, y_max]` of the finite points of `p` (infinite for none).
fn bounding_box(p: &[[f64; 2]]) -> [f64; 4] {
    p.iter()
        .filter(|q| q[0].is_finite() && q[1].is_finite())
        .fold(
            [
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ],
            |m, q| {
                [
                    m[0].min(q[0]),
                    m[1].max(q[0]),
                    m[2].min(q[1]),
                    m[3].max(q[1]),
                ]
            },
        )
}

/// All crossings of polyline `a` with polyline `b` and its translates `b + m (period, 0)` (for
/// the lifted impact section; `period = None`: no translates), in the plane of the first two
/// coordinates, skipping segments with an end closer than `exclude_radius` (scaled) to `center`
/// or its translates (the saddle itself, where `W^u` and `W^s` meet without a homoclinic point).
pub fn crossings(
    a: &[DVector<f64>],
    b: &[DVector<f64>],
    scale: &[f64],
    period: Option<f64>,
    center: &DVector<f64>,
    exclude_radius: f64,
) -> Vec<Crossing> {
    let pa: Vec<[f64; 2]> = a
        .iter()
        .map(|q| [q[0] / scale[0], q[1] / scale[1]])
        .collect();
    let pb: Vec<[f64; 2]> = b
        .iter()
        .map(|q| [q[0] / scale[0], q[1] / scale[1]])
        .collect();
    let c = [center[0] / scale[0], center[1] / scale[1]];
    let (ba, bb) = (bounding_box(&pa), bounding_box(&pb));
    if !ba[0].is_finite() || !bb[0].is_finite() {
        return Vec::new();
    }
    let shifts: Vec<i64> = match period {
        Some(t) if t > 0.0 => {
            let ts = t / scale[0];
            let lo = ((ba[0] - bb[1]) / ts).floor() as i64;
            let hi = ((ba[1] - bb[0]) / ts).ceil() as i64;
            (lo.max(-1000)..=hi.min(1000)).collect()
        }
        _ => vec![0],
    };
    let ts = period.map(|t| t / scale[0]).unwrap_or(0.0);
    let near = |q: [f64; 2], m: f64| {
        // Distance to the nearest translate of the centre.
        let dx = if ts > 0.0 {
            let r = (q[0] - c[0]) - m * ts;
            r - (r / ts).round() * ts
        } else {
            q[0] - c[0]
        };
        dx.hypot(q[1] - c[1]) < exclude_radius
    };
    // Uniform grid of b's segments (cell = 4 median segment lengths), so that the cost is about
    // linear in the number of segments instead of |a| |b|.
    let seg_ok = |p: &[[f64; 2]]| p.iter().all(|q| q[0].is_finite() && q[1].is_finite());
    let mut lens: Vec<f64> = pb
        .windows(2)
        .filter(|w| seg_ok(w))
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .collect();
    if lens.is_empty() {
        return Vec::new();
    }
    lens.sort_by(f64::total_cmp);
    let h = (4.0 * lens[lens.len() / 2]).max(1e-12);
    let cell = |x: f64| (x / h).floor() as i64;
    let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> =
        std::collections::HashMap::new();
    for (jj, w) in pb.windows(2).enumerate() {
        if !seg_ok(w) || near(w[0], 0.0) || near(w[1], 0.0) {
            continue;
        }
        let (cx0, cx1) = (cell(w[0][0].min(w[1][0])), cell(w[0][0].max(w[1][0])));
        let (cy0, cy1) = (cell(w[0][1].min(w[1][1])), cell(w[0][1].max(w[1][1])));
        if (cx1 - cx0 + 1) * (cy1 - cy0 + 1) > 1_000_000 {
            continue;
        }
        for cx in cx0..=cx1 {
            for cy in cy0..=cy1 {
                grid.entry((cx, cy)).or_default().push(jj);
            }
        }
    }
    let mut out = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for &m in &shifts {
        let off = m as f64 * ts;
        for (i, sa) in pa.windows(2).enumerate() {
            if !seg_ok(sa) || near(sa[0], 0.0) || near(sa[1], 0.0) {
                continue;
            }
            // The a-segment moved by -off into b's frame.
            let p1 = [sa[0][0] - off, sa[0][1]];
            let p2 = [sa[1][0] - off, sa[1][1]];
            let (cx0, cx1) = (cell(p1[0].min(p2[0])), cell(p1[0].max(p2[0])));
            let (cy0, cy1) = (cell(p1[1].min(p2[1])), cell(p1[1].max(p2[1])));
            if (cx1 - cx0 + 1) * (cy1 - cy0 + 1) > 1_000_000 {
                continue;
            }
            for cx in cx0..=cx1 {
                for cy in cy0..=cy1 {
                    let Some(list) = grid.get(&(cx, cy)) else {
                        continue;
                    };
                    for &jj in list {
                        if !seen.insert((i, jj, m)) {
                            continue;
                        }
                        let (q1, q2) = (pb[jj], pb[jj + 1]);
                        // Solve p1 + s (p2 - p1) = q1 + t (q2 - q1).
                        let r = [p2[0] - p1[0], p2[1] - p1[1]];
                        let sv = [q2[0] - q1[0], q2[1] - q1[1]];
                        let den = r[0] * sv[1] - r[1] * sv[0];
                        if den == 0.0 {
                            continue;
                        }
                        let w = [q1[0] - p1[0], q1[1] - p1[1]];
                        let s = (w[0] * sv[1] - w[1] * sv[0]) / den;
                        let t = (w[0] * r[1] - w[1] * r[0]) / den;
                        if (0.0..1.0).contains(&s) && (0.0..1.0).contains(&t) {
                            out.push(Crossing {
                                point: [
                                    (sa[0][0] + s * r[0]) * scale[0],
                                    (sa[0][1] + s * r[1]) * scale[1],
                                ],
                                segment_a: i,
                                segment_b: jj,
                                shift: m,
                            });
                        }
                    }
                }
            }
        }
        seen.clear();
    }
    out
}
