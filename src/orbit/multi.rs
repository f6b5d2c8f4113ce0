//! Periodic orbits of a rod on several supports ([`Supported`], issue 14): fixed points of
//! `P^k` (eq. 5) of a [`MultiMap`] by the one globalized Newton of [`super::newton`], their
//! Floquet multipliers by [`super::eigenvalues`], and mirror orbits where the model is mirror
//! symmetric ([`Supported::is_mirror_symmetric`]).
//!
//! The unknowns are the section's reduced coordinates (see [`crate::poincare::multi`]); the
//! residual is `F(u) = P^k(u) - u`, on an impact section with the time row
//! `tau^ - tau - n T` (eq. 5; `n` the forcing periods the orbit spans), exactly as
//! [`super::solve`]. For one two-sided site built by [`Supported::from_system`] the orbit and
//! its multipliers are the one-site ones (`tests/supports_orbits.rs`).

use super::{eigenvalues, newton, JacobianKind, NewtonSettings, OrbitError, ShootInfo};
use crate::integrate::multi::{FaceEvent, MultiState};
use crate::integrate::{EventKind, IntegrateError, Time};
use crate::model::supports::{Side, Supported};
use crate::poincare::multi::{run_until, MultiMap, MultiSection};
use crate::poincare::PoincareError;
use nalgebra::{Complex, DMatrix, DVector};

/// A periodic orbit of a multi-site model: a fixed point of `P^k` spanning `periods` forcing
/// periods.
#[derive(Debug, Clone)]
pub struct MultiOrbit {
    /// The section it was solved on.
    pub section: MultiSection,
    /// Map iterates `k` of the fixed point (on Sigma_t equal to `periods`).
    pub k: usize,
    /// Forcing periods `n` the orbit spans (its period is `n T`).
    pub periods: u64,
    /// The forcing frequency omega.
    pub omega: f64,
    /// The fixed point as a state on the section.
    pub start: MultiState,
    /// Its reduced coordinates (phase wrapped into `[0, T)` on an impact section).
    pub coords: DVector<f64>,
    /// Jacobian of `P^k` at the fixed point (2n x 2n).
    pub jacobian: DMatrix<f64>,
    /// Floquet multipliers (eigenvalues of the Jacobian), by decreasing modulus.
    pub multipliers: Vec<Complex<f64>>,
    /// The face switches along one period of the orbit, in time order.
    pub events: Vec<FaceEvent>,
    /// Per site, `[pos, neg]`: impacts (engaging switches) on each face per orbit period.
    pub impacts: Vec<[usize; 2]>,
    /// Whether the orbit is its own mirror image (`x -> -x`, `tau -> tau + T/2`); `None` when
    /// the model is not mirror symmetric (the question has no meaning there).
    pub symmetric: Option<bool>,
}

impl MultiOrbit {
    /// Largest multiplier modulus.
    pub fn spectral_radius(&self) -> f64 {
        self.multipliers
            .iter()
            .map(|m| m.norm())
            .fold(0.0, f64::max)
    }

    /// Stable if every multiplier lies inside the unit circle.
    pub fn stable(&self) -> bool {
        self.spectral_radius() < 1.0
    }

    /// The impact velocities (engaging) on face `side` of `site` along one period, in time order.
    pub fn impact_velocities(&self, site: usize, side: Side) -> Vec<f64> {
        self.events
            .iter()
            .filter(|e| e.is_impact_on(site, side))
            .map(|e| e.v)
            .collect()
    }
}

/// Residual evaluation: `F(u)` and optionally `DP^k(u)`; `None` off the section or where the map
/// fails.
struct Residual<'a> {
    map: &'a mut MultiMap,
    k: usize,
    periods: u64,
    base_period: u64,
    fd: bool,
}

impl Residual<'_> {
    fn eval(
        &mut self,
        u: &DVector<f64>,
        jac: bool,
    ) -> Option<(DVector<f64>, Option<DMatrix<f64>>)> {
        if jac && self.fd {
            let (f, _) = self.eval_map(u, false)?;
            let dim = u.len();
            let mut j = DMatrix::zeros(dim, dim);
            for c in 0..dim {
                // The step of the one-site solver's finite-difference Jacobian.
                let h = 1e-7 * u[c].abs().max(1.0);
                let mut up = u.clone();
                up[c] += h;
                let mut um = u.clone();
                um[c] -= h;
                let (fp, _) = self.eval_map(&up, false)?;
                let (fm, _) = self.eval_map(&um, false)?;
                let col = (fp - fm) / (2.0 * h);
                for r in 0..dim {
                    j[(r, c)] = col[r] + if r == c { 1.0 } else { 0.0 };
                }
            }
            return Some((f, Some(j)));
        }
        self.eval_map(u, jac)
    }

    fn eval_map(
        &mut self,
        u: &DVector<f64>,
        jac: bool,
    ) -> Option<(DVector<f64>, Option<DMatrix<f64>>)> {
        let start = self.map.state_from(u, self.base_period)?;
        let mut st = start.clone();
        let j = self.map.iterate(&mut st, self.k, jac, |_| {}).ok()?;
        let mut f = self.map.coords(&st) - u;
        if self.map.section() != MultiSection::Stroboscopic {
            let tp = self.map.period();
            f[0] = start.time.until(st.time, tp) - self.periods as f64 * tp;
        }
        if !f.iter().all(|z| z.is_finite()) {
            return None;
        }
        Some((f, j))
    }
}

/// Solve `P^k(u) = u` on `section` of `sup` at `omega` from `guess` (any state: it is first
/// moved onto the section). On Sigma_t `k` is the orbit's number of forcing periods; on an
/// impact section the number of impacts on the face per orbit period, the number of periods
/// `n` taken from the guess (`round((tau^ - tau) / T)` after `k` iterates), as [`super::solve`].
///
/// # Errors
/// As [`solve_on`], and the map's construction errors ([`MultiMap::new`]).
pub fn solve(
    sup: &Supported,
    omega: f64,
    section: MultiSection,
    k: usize,
    guess: &MultiState,
    settings: &NewtonSettings,
) -> Result<(MultiOrbit, ShootInfo), OrbitError> {
    let mut map = MultiMap::new(sup, omega, section)?;
    solve_on(&mut map, guess, k, settings)
}

/// [`solve`] on a prepared map.
///
/// # Errors
/// [`OrbitError::NewtonDiverged`], [`OrbitError::Singular`], [`OrbitError::Map`],
/// [`OrbitError::Eigen`].
pub fn solve_on(
    map: &mut MultiMap,
    guess: &MultiState,
    k: usize,
    settings: &NewtonSettings,
) -> Result<(MultiOrbit, ShootInfo), OrbitError> {
    let mut g = guess.clone();
    map.to_section(&mut g)?;
    let k = k.max(1);
    let tp = map.period();
    let periods = match map.section() {
        MultiSection::Stroboscopic => k as u64,
        MultiSection::Impact { .. } => {
            let mut st = g.clone();
            map.iterate(&mut st, k, false, |_| {})?;
            (g.time.until(st.time, tp) / tp).round().max(1.0) as u64
        }
    };
    solve_with_periods(map, &g, k, periods, settings)
}

/// As [`solve_on`] with the number of forcing periods `n` given and the guess on the section
/// (continuation keeps `n` fixed along a branch).
///
/// # Errors
/// As [`solve_on`].
pub fn solve_with_periods(
    map: &mut MultiMap,
    guess_on_section: &MultiState,
    k: usize,
    periods: u64,
    settings: &NewtonSettings,
) -> Result<(MultiOrbit, ShootInfo), OrbitError> {
    let base_period = guess_on_section.time.period;
    let u0 = map.coords(guess_on_section);
    let mut res = Residual {
        map,
        k,
        periods,
        base_period,
        fd: settings.jacobian == JacobianKind::FiniteDifference,
    };
    let root = newton(
        |u, jac| res.eval(u, jac),
        |j, dim| j.unwrap_or_else(|| DMatrix::identity(dim, dim)) - DMatrix::identity(dim, dim),
        u0,
        settings,
    )?;
    let residual = root.f.amax();
    let iterations = root.iterations;
    let dim = root.u.len();
    let jacobian = root.jac.unwrap_or_else(|| DMatrix::identity(dim, dim));
    let map = res.map;
    let start = map
        .state_from(&root.u, base_period)
        .ok_or(OrbitError::NewtonDiverged {
            iterations,
            residual,
        })?;
    let orbit = finish(map, start, jacobian, k, periods)?;
    Ok((
        orbit,
        ShootInfo {
            iterations,
            residual,
        },
    ))
}

/// The orbit record at a converged point: multipliers, one pass for its events, the symmetry
/// test.
fn finish(
    map: &mut MultiMap,
    start: MultiState,
    jacobian: DMatrix<f64>,
    k: usize,
    periods: u64,
) -> Result<MultiOrbit, OrbitError> {
    let multipliers = eigenvalues(&jacobian)?;
    let coords = map.coords(&start);
    let mut st = start.clone();
    let mut events = Vec::new();
    map.iterate(&mut st, k, false, |e| events.push(*e))?;
    let mut impacts = vec![[0usize; 2]; map.system().sites.len()];
    for e in events.iter().filter(|e| e.kind == EventKind::Enter) {
        impacts[e.site][e.side.offset()] += 1;
    }
    let symmetric = if map.system().is_mirror_symmetric() {
        Some(is_symmetric(map, &start, periods)?)
    } else {
        None
    };
    Ok(MultiOrbit {
        section: map.section(),
        k,
        periods,
        omega: map.omega(),
        start,
        coords,
        jacobian,
        multipliers,
        events,
        impacts,
        symmetric,
    })
}

/// The error of a mirror operation on a model that is not mirror symmetric.
fn not_symmetric() -> OrbitError {
    OrbitError::Map(PoincareError::Integrate(IntegrateError::InvalidParameter {
        key: "mirror".into(),
        value: "a model whose faces differ".into(),
        allowed: "a mirror-symmetric model (every site's two faces equal in presence, gap, \
                  stiffness and dashpot); the mirror image of an orbit of this model is no \
                  solution"
            .into(),
    }))
}

/// The mirror image of a state: `-y` half a period later, its faces from `-x`.
///
/// # Errors
/// [`OrbitError::Map`] (key `mirror`) when `sup` is not mirror symmetric: then the image is no
/// solution and is not returned.
pub fn mirror_state(
    sup: &Supported,
    s: &MultiState,
    t_period: f64,
) -> Result<MultiState, OrbitError> {
    if !sup.is_mirror_symmetric() {
        return Err(not_symmetric());
    }
    let y = -&s.y;
    Ok(MultiState {
        time: s.time.add(0.5 * t_period, t_period),
        faces: sup.faces_of(&y.as_slice()[..sup.ndof()]),
        y,
    })
}

/// The stroboscopic points of the orbit through `start` over `periods` periods.
fn strobe_points(
    map: &mut MultiMap,
    start: &MultiState,
    periods: u64,
) -> Result<Vec<DVector<f64>>, OrbitError> {
    let mut st = start.clone();
    let integ = map.integrator();
    if st.time.phase != 0.0 {
        let next = Time::period_start(st.time.period + 1);
        run_until(integ, &mut st, next, |_| {}).map_err(PoincareError::from)?;
    }
    let mut pts = Vec::with_capacity(periods as usize);
    for _ in 0..periods {
        pts.push(st.y.clone());
        let next = Time::period_start(st.time.period + 1);
        run_until(integ, &mut st, next, |_| {}).map_err(PoincareError::from)?;
    }
    Ok(pts)
}

/// True if the orbit through `start` is its own mirror image (the model must be symmetric):
/// the mirror image of its first stroboscopic point, run for half a period, meets one of its
/// stroboscopic points to `1e-7` relative (the tolerance and its reason are those of the
/// one-site test in [`super`]).
fn is_symmetric(map: &mut MultiMap, start: &MultiState, periods: u64) -> Result<bool, OrbitError> {
    let sup = map.system().clone();
    let tp = map.period();
    let pts = strobe_points(map, start, periods)?;
    let m0 = MultiState {
        time: Time::period_start(start.time.period + 1),
        faces: sup.faces_of(&pts[0].as_slice()[..sup.ndof()]),
        y: pts[0].clone(),
    };
    let mut mir = mirror_state(&sup, &m0, tp)?;
    let next = Time::period_start(mir.time.period + 1);
    run_until(map.integrator(), &mut mir, next, |_| {}).map_err(PoincareError::from)?;
    let scale = pts.iter().map(|p| p.amax()).fold(1.0, f64::max);
    Ok(pts.iter().any(|p| (p - &mir.y).amax() <= 1e-7 * scale))
}

/// The mirror orbit's fixed point on the same section: the image of `orbit.start` under
/// `x -> -x, tau -> tau + T/2`, moved onto the section. Produced by symmetry, not searched for.
///
/// # Errors
/// [`OrbitError::Map`] (key `mirror`) when the model is not mirror symmetric (the image would be
/// no solution); [`OrbitError::Map`] if the image does not reach the section.
pub fn mirror_start(map: &mut MultiMap, orbit: &MultiOrbit) -> Result<MultiState, OrbitError> {
    let sup = map.system().clone();
    let mut m = mirror_state(&sup, &orbit.start, map.period())?;
    map.to_section(&mut m)?;
    Ok(m)
}
