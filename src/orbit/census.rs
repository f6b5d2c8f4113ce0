//! A census of the periodic orbits on a section, found without a start state: multi-start
//! Newton ([`super::solve`], the line-searched Newton of the paper's ref. \[30\]) from three
//! kinds of start, deduplicated, the mirror twins recognised (and added by symmetry where
//! Newton missed one), each with its multipliers and, for an attractor, the share of the window
//! whose motion settles on it.
//!
//! The starts (docs/orbits.md, "Orbits without a start"):
//! - the **trail**: `trail` points spread along a transient of `transient` map iterates from
//!   `from` (rest, or a given state). A chaotic transient visits the neighbourhood of the
//!   saddles embedded in it (the idea of the periodic-orbit searches that start from a chaotic
//!   trajectory), so this finds the unstable orbits a continuation may start on;
//! - the **window**: `starts` points of a Halton sequence in the box the trail spans, widened by
//!   a quarter of its extent on each side (the phase of an impact section over `[0, T)`), so
//!   that attractors the trail never visits are reached too;
//! - the **settled** window points: each window point after `settle` map iterates.
//!
//! Every start is solved for `P^k` for every `k` in `1..=max_k`. A converged orbit is new when
//! its fixed point is farther than `distinct max(1, |c|_inf)` (per coordinate, the phase
//! modulo `T`) from every point of the cycles found for the same `k` (`distinct` 1e-8: the
//! Newton tolerance 1e-11 with three decades for ill-conditioned orbits); a fixed point of
//! `P^k` that is one of `P^d`, `d | k`, `d < k`, is the period-`d` orbit and not counted again.
//! The basin share of an attractor is the fraction of the settled window points the `basin`
//! task's rule labels with it (ten consecutive iterates within a quarter of the smallest
//! distance between census cycle points, the coordinates scaled by the window, within
//! `capture_iterates` iterates); the rest are "unsettled" (attracted to something not in the
//! census, a chaotic set or an orbit of a longer period, or slower than that).

use super::{mirror_start, solve, NewtonSettings, Orbit, OrbitError};
use crate::integrate::State;
use crate::poincare::{PoincareMap, SectionKind};
use nalgebra::DVector;
use rayon::prelude::*;
use serde::Serialize;

/// Settings of a census (defaults in brackets).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CensusSettings {
    /// Largest number of map iterates `k` of an orbit (1).
    pub max_k: usize,
    /// Window starts (64).
    pub starts: usize,
    /// Starts taken along the transient (32).
    pub trail: usize,
    /// Map iterates of the transient from `from` (300).
    pub transient: usize,
    /// Map iterates each window start is settled for (300).
    pub settle: usize,
    /// Newton settings of every solve (the orbit defaults with at most 40 iterations: a start
    /// that has not converged by then is far from any orbit, another start will reach it).
    pub newton: NewtonSettings,
    /// Relative distance below which two fixed points are one (1e-8).
    pub distinct: f64,
    /// Most further map iterates of a settled window start until an attractor captures it
    /// (3000, as the `basin` task: the foci of the s.d.o.f. at omega = 4.4 contract by 0.993
    /// per impact).
    pub capture_iterates: usize,
}

impl Default for CensusSettings {
    fn default() -> Self {
        CensusSettings {
            max_k: 1,
            starts: 64,
            trail: 32,
            transient: 300,
            settle: 300,
            newton: NewtonSettings {
                max_iter: 40,
                ..NewtonSettings::default()
            },
            distinct: 1e-8,
            capture_iterates: 3000,
        }
    }
}

/// Where the first start that converged to an orbit came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Origin {
    /// A point of the transient.
    Trail,
    /// A window point.
    Window,
    /// A window point after `settle` iterates.
    Settled,
    /// The mirror image of another census orbit (no start converged to it).
    Mirror,
}

/// One orbit of a census.
#[derive(Debug, Clone)]
pub struct CensusOrbit {
    /// The orbit (its fixed point, multipliers, events).
    pub orbit: Orbit,
    /// The section coordinates of its `k` cycle points, from its fixed point on.
    pub cycle: Vec<DVector<f64>>,
    /// Starts whose Newton converged to it.
    pub hits: usize,
    /// Where the first of them came from.
    pub origin: Origin,
    /// Index of its mirror twin in the census (`None` for a symmetric orbit or a model that is
    /// not mirror symmetric).
    pub mirror: Option<usize>,
    /// Share of the window starts that settle on it (attractors only).
    pub basin_share: Option<f64>,
}

/// The census: the orbits in order (by `k`; attractors first, by decreasing basin share; then
/// the unstable ones by increasing spectral radius; a mirror twin right after its partner).
#[derive(Debug, Clone)]
pub struct Census {
    /// The orbits.
    pub orbits: Vec<CensusOrbit>,
    /// The window `[lo, hi]` per section coordinate.
    pub window: Vec<[f64; 2]>,
    /// Window starts on the section (Halton points off it are skipped).
    pub starts: usize,
    /// Newton solves run.
    pub solves: usize,
    /// Solves that converged (to a census orbit or to one of a lower period).
    pub converged: usize,
    /// Share of the window starts captured by no census attractor.
    pub unsettled: f64,
}

/// The `i`-th point (from 1) of the van der Corput sequence in base `b`.
fn radical_inverse(mut i: u64, b: u64) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

/// The first `n` primes (bases of the Halton sequence).
fn primes(n: usize) -> Vec<u64> {
    let mut p: Vec<u64> = Vec::with_capacity(n);
    let mut c = 2u64;
    while p.len() < n {
        if p.iter().take_while(|&&q| q * q <= c).all(|&q| c % q != 0) {
            p.push(c);
        }
        c += 1;
    }
    p
}

/// The relative distance `max_i |a_i - b_i| / max(1, |b|_inf)`, the phase (coordinate 0 of an
/// impact section) modulo `period`.
fn rel_dist(a: &DVector<f64>, b: &DVector<f64>, period: Option<f64>) -> f64 {
    let mut d = a - b;
    if let Some(p) = period {
        d[0] -= (d[0] / p).round() * p;
    }
    d.amax() / b.amax().max(1.0)
}

/// The section coordinates of the `k` cycle points of `o`.
fn cycle_of(map: &mut PoincareMap, o: &Orbit) -> Result<Vec<DVector<f64>>, OrbitError> {
    let mut st = o.start.clone();
    let mut c = vec![map.coords(&st)];
    for _ in 1..o.k {
        map.iterate(&mut st, 1, false, |_| {})?;
        c.push(map.coords(&st));
    }
    Ok(c)
}

/// The transient from `from`: the section coordinates of every iterate (for the window) and
/// `trail` states spread along it, its end among them, as starts; the map's failure when
/// `from` cannot even reach the section.
fn trail(
    map: &mut PoincareMap,
    from: &State,
    s: &CensusSettings,
) -> Result<(Vec<DVector<f64>>, Vec<State>), OrbitError> {
    let mut st = from.clone();
    map.to_section(&mut st)?;
    let n = s.transient;
    let take = s.trail.clamp(1, n + 1);
    // Iterates n, n - n/take, ...: evenly spread, the end first.
    let picked: Vec<usize> = (0..take).map(|j| n - j * n / take).collect();
    let mut coords = vec![map.coords(&st)];
    let mut states = Vec::with_capacity(take);
    for i in 0..=n {
        if i > 0 {
            if map.iterate(&mut st, 1, false, |_| {}).is_err() {
                break;
            }
            coords.push(map.coords(&st));
        }
        if picked.contains(&i) {
            states.push(st.clone());
        }
    }
    if states.is_empty() {
        states.push(st);
    }
    Ok((coords, states))
}

/// The window: the box of the trail's coordinates widened by a quarter of its extent each side
/// (at least 1e-3 of the coordinate's scale), the phase of an impact section over `[0, T)`.
fn window(coords: &[DVector<f64>], period: Option<f64>) -> Vec<[f64; 2]> {
    let dim = coords[0].len();
    (0..dim)
        .map(|i| {
            if i == 0 {
                if let Some(p) = period {
                    return [0.0, p];
                }
            }
            let lo = coords.iter().map(|c| c[i]).fold(f64::INFINITY, f64::min);
            let hi = coords
                .iter()
                .map(|c| c[i])
                .fold(f64::NEG_INFINITY, f64::max);
            let w = (0.25 * (hi - lo)).max(1e-3 * lo.abs().max(hi.abs()).max(1.0));
            [lo - w, hi + w]
        })
        .collect()
}

/// The window's Halton starts on the section (up to `4 starts` points tried).
fn window_starts(map: &PoincareMap, win: &[[f64; 2]], period: u64, starts: usize) -> Vec<State> {
    let bases = primes(win.len());
    let mut out = Vec::with_capacity(starts);
    for i in 1..=(4 * starts as u64) {
        if out.len() >= starts {
            break;
        }
        let u = DVector::from_fn(win.len(), |j, _| {
            win[j][0] + radical_inverse(i, bases[j]) * (win[j][1] - win[j][0])
        });
        if let Some(st) = map.state_from(&u, period) {
            out.push(st);
        }
    }
    out
}

/// What one start gave: its orbits (one per `k` that converged) and the solves run.
struct StartResult {
    orbits: Vec<Orbit>,
    solves: usize,
}

/// Newton from `st` for every `k` in `1..=max_k`.
fn solve_all(map: &mut PoincareMap, st: &State, s: &CensusSettings) -> StartResult {
    let mut orbits = Vec::new();
    for k in 1..=s.max_k {
        if let Ok((o, _)) = solve(map, st, k, &s.newton) {
            if o.coords.iter().all(|x| x.is_finite()) {
                orbits.push(o);
            }
        }
    }
    StartResult {
        orbits,
        solves: s.max_k,
    }
}

/// Run a census of the periodic orbits of `map` (see the module doc), the transient from
/// `from`. Reports the fraction of the starts done to [`crate::files::progress::report`].
/// The result does not depend on the thread count.
///
/// # Errors
/// [`OrbitError::Map`] when `from` never reaches the section (e.g. no impact at all).
pub fn census(
    map: &mut PoincareMap,
    from: &State,
    s: &CensusSettings,
) -> Result<Census, OrbitError> {
    let period = (map.kind() == SectionKind::Impact).then(|| map.period());
    let (coords, trail_states) = trail(map, from, s)?;
    let win = window(&coords, period);
    let p0 = trail_states[0].time.period;
    let window_states = window_starts(map, &win, p0, s.starts);
    // The settled window points (None where the map failed on the way).
    let settled: Vec<Option<State>> = window_states
        .par_iter()
        .map_init(
            || map.clone(),
            |m, st| {
                let mut st = st.clone();
                m.iterate(&mut st, s.settle, false, |_| {}).ok()?;
                Some(st)
            },
        )
        .collect();
    let mut starts: Vec<(Origin, &State)> = Vec::new();
    starts.extend(trail_states.iter().map(|st| (Origin::Trail, st)));
    starts.extend(window_states.iter().map(|st| (Origin::Window, st)));
    starts.extend(settled.iter().flatten().map(|st| (Origin::Settled, st)));
    let total = starts.len().max(1);
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<StartResult> = starts
        .par_iter()
        .map_init(
            || map.clone(),
            |m, (_, st)| {
                let r = solve_all(m, st, s);
                let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                crate::files::progress::report(d as f64 / total as f64);
                r
            },
        )
        .collect();
    let mut out = Census {
        orbits: Vec::new(),
        window: win,
        starts: window_states.len(),
        solves: 0,
        converged: 0,
        unsettled: 0.0,
    };
    for ((origin, _), r) in starts.iter().zip(results) {
        out.solves += r.solves;
        out.converged += r.orbits.len();
        for o in r.orbits {
            admit(map, &mut out.orbits, o, *origin, s, period)?;
        }
    }
    pair_mirrors(map, &mut out.orbits, s, period);
    out.unsettled = basin_shares(map, &mut out.orbits, &settled, &out.window, s, period);
    order(&mut out.orbits);
    Ok(out)
}

/// Add `o` to `orbits` unless it is one already there (one more hit) or of a lower period.
fn admit(
    map: &mut PoincareMap,
    orbits: &mut Vec<CensusOrbit>,
    o: Orbit,
    origin: Origin,
    s: &CensusSettings,
    period: Option<f64>,
) -> Result<(), OrbitError> {
    let tol = s.distinct;
    if let Some(known) = orbits.iter_mut().find(|c| {
        c.orbit.k == o.k
            && c.cycle
                .iter()
                .any(|p| rel_dist(&o.coords, p, period) <= tol)
    }) {
        known.hits += 1;
        return Ok(());
    }
    let Ok(cycle) = cycle_of(map, &o) else {
        return Ok(());
    };
    // A fixed point of P^k that is one of P^d, d | k, d < k: the period-d orbit.
    let lower = (1..o.k).any(|d| o.k % d == 0 && rel_dist(&cycle[d], &cycle[0], period) <= tol);
    if lower {
        return Ok(());
    }
    orbits.push(CensusOrbit {
        orbit: o,
        cycle,
        hits: 1,
        origin,
        mirror: None,
        basin_share: None,
    });
    Ok(())
}

/// The index of the census orbit with `k` map iterates one of whose cycle points is `u`.
fn find(
    orbits: &[CensusOrbit],
    k: usize,
    u: &DVector<f64>,
    tol: f64,
    period: Option<f64>,
) -> Option<usize> {
    orbits
        .iter()
        .position(|c| c.orbit.k == k && c.cycle.iter().any(|p| rel_dist(u, p, period) <= tol))
}

/// Recognise mirror twins (on a mirror-symmetric model): the image of each asymmetric orbit's
/// fixed point is looked up among the cycles; one not found is solved from the image (Newton
/// converges at once there) and added with origin [`Origin::Mirror`].
fn pair_mirrors(
    map: &mut PoincareMap,
    orbits: &mut Vec<CensusOrbit>,
    s: &CensusSettings,
    period: Option<f64>,
) {
    if !map.system().is_mirror_symmetric() {
        return;
    }
    // The mirror image is integrated half a period and moved to the section: its distance to
    // the twin's cycle is round-off of that, far below the census' own `distinct`, which is
    // the tolerance used (with a decade of room).
    let tol = 10.0 * s.distinct;
    let mut i = 0;
    while i < orbits.len() {
        if orbits[i].orbit.symmetric || orbits[i].mirror.is_some() {
            i += 1;
            continue;
        }
        let k = orbits[i].orbit.k;
        let Ok(m) = mirror_start(map, &orbits[i].orbit) else {
            i += 1;
            continue;
        };
        let u = map.coords(&m);
        let twin = match find(orbits, k, &u, tol, period) {
            Some(j) => Some(j),
            None => solve(map, &m, k, &s.newton).ok().and_then(|(o, _)| {
                let cycle = cycle_of(map, &o).ok()?;
                orbits.push(CensusOrbit {
                    orbit: o,
                    cycle,
                    hits: 0,
                    origin: Origin::Mirror,
                    mirror: None,
                    basin_share: None,
                });
                Some(orbits.len() - 1)
            }),
        };
        if let Some(j) = twin.filter(|&j| j != i) {
            orbits[i].mirror = Some(j);
            orbits[j].mirror = Some(i);
        }
        i += 1;
    }
}

/// The distance of `a` from `b` scaled by the window's extent per coordinate, the phase of an
/// impact section modulo `period`.
fn win_dist(a: &DVector<f64>, b: &DVector<f64>, win: &[[f64; 2]], period: Option<f64>) -> f64 {
    let mut d = a - b;
    if let Some(p) = period {
        d[0] -= (d[0] / p).round() * p;
    }
    d.iter()
        .zip(win)
        .map(|(x, w)| x.abs() / (w[1] - w[0]).max(f64::MIN_POSITIVE))
        .fold(0.0, f64::max)
}

/// Basin shares of the attractors from the settled window starts; returns the share captured
/// by none. As the `basin` task captures a cell: within a radius of a quarter of the smallest
/// distance between two cycle points of the census (window-scaled, at most 0.05) for
/// [`CAPTURE_CONFIRM`] consecutive iterates, within `capture_iterates` more iterates.
fn basin_shares(
    map: &PoincareMap,
    orbits: &mut [CensusOrbit],
    settled: &[Option<State>],
    win: &[[f64; 2]],
    s: &CensusSettings,
    period: Option<f64>,
) -> f64 {
    if settled.is_empty() {
        return 0.0;
    }
    let points: Vec<&DVector<f64>> = orbits.iter().flat_map(|c| c.cycle.iter()).collect();
    let mut radius: f64 = 0.05;
    for (i, a) in points.iter().enumerate() {
        for b in &points[i + 1..] {
            radius = radius.min(0.25 * win_dist(a, b, win, period));
        }
    }
    let attractors: Vec<(usize, &Vec<DVector<f64>>)> = orbits
        .iter()
        .enumerate()
        .filter(|(_, c)| c.orbit.stable())
        .map(|(i, c)| (i, &c.cycle))
        .collect();
    if attractors.is_empty() {
        return 1.0;
    }
    let near = |u: &DVector<f64>| {
        attractors
            .iter()
            .find(|(_, cyc)| cyc.iter().any(|p| win_dist(u, p, win, period) < radius))
            .map(|(i, _)| *i)
    };
    let ends: Vec<Option<usize>> = settled
        .par_iter()
        .map_init(
            || map.clone(),
            |m, st| {
                let mut st = st.clone()?;
                let (mut last, mut run) = (None, 0);
                for _ in 0..=s.capture_iterates {
                    let hit = near(&m.coords(&st));
                    run = if hit.is_some() && hit == last {
                        run + 1
                    } else {
                        1
                    };
                    last = hit;
                    if last.is_some() && run >= CAPTURE_CONFIRM {
                        return last;
                    }
                    m.iterate(&mut st, 1, false, |_| {}).ok()?;
                }
                None
            },
        )
        .collect();
    let n = settled.len() as f64;
    for (i, c) in orbits.iter_mut().enumerate() {
        if c.orbit.stable() {
            c.basin_share = Some(ends.iter().filter(|e| **e == Some(i)).count() as f64 / n);
        }
    }
    ends.iter().filter(|e| e.is_none()).count() as f64 / n
}

/// Consecutive iterates within the capture radius that label a start (10, as the `basin`
/// task: more than a turn of a focus' spiral for rotation angles above 0.6 rad per iterate).
pub const CAPTURE_CONFIRM: usize = 10;

/// Put the census in its order (see [`Census`]) and renumber the mirror links.
fn order(orbits: &mut Vec<CensusOrbit>) {
    let mut idx: Vec<usize> = (0..orbits.len()).collect();
    idx.sort_by(|&a, &b| {
        let (x, y) = (&orbits[a], &orbits[b]);
        x.orbit
            .k
            .cmp(&y.orbit.k)
            .then(y.orbit.stable().cmp(&x.orbit.stable()))
            .then(
                y.basin_share
                    .unwrap_or(0.0)
                    .total_cmp(&x.basin_share.unwrap_or(0.0)),
            )
            .then(
                x.orbit
                    .spectral_radius()
                    .total_cmp(&y.orbit.spectral_radius()),
            )
            .then_with(|| {
                x.orbit
                    .coords
                    .iter()
                    .zip(y.orbit.coords.iter())
                    .map(|(p, q)| p.total_cmp(q))
                    .find(|o| o.is_ne())
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
    });
    // A mirror twin right after its partner.
    let mut seq = Vec::with_capacity(idx.len());
    let mut placed = vec![false; orbits.len()];
    for &i in &idx {
        if placed[i] {
            continue;
        }
        seq.push(i);
        placed[i] = true;
        if let Some(j) = orbits[i].mirror.filter(|&j| !placed[j]) {
            seq.push(j);
            placed[j] = true;
        }
    }
    let mut new_of = vec![0; orbits.len()];
    for (n, &i) in seq.iter().enumerate() {
        new_of[i] = n;
    }
    let mut old: Vec<Option<CensusOrbit>> = std::mem::take(orbits).into_iter().map(Some).collect();
    for &i in &seq {
        if let Some(mut c) = old[i].take() {
            c.mirror = c.mirror.map(|j| new_of[j]);
            orbits.push(c);
        }
    }
}
