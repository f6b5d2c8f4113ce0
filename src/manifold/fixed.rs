//! The fixed points a manifold or basin computation needs: a saddle with one real unstable
//! multiplier and the stable asymmetric orbits (the foci of Figs. 19-20) found from it by branch
//! switching along its unstable eigenvector, plus their mirror images (built by symmetry).

use super::ManifoldError;
use crate::continuation::{continue_branch, ContinuationSettings, Param};
use crate::integrate::State;
use crate::model::ModelConfig;
use crate::orbit::{
    census, eigenvalues, mirror_start, solve, transient_guess, CensusSettings, NewtonSettings,
    Orbit,
};
use crate::poincare::{PoincareMap, SectionKind};
use nalgebra::DVector;

/// Map iterates of the fallback focus search along `W^u` (3000: several e-folding times of the
/// slowest contraction, exp(-zeta T) per period for the s.d.o.f.).
const SETTLE_FOCI: usize = 3000;

/// How the saddle is found (defaults in brackets).
#[derive(Debug, Clone, PartialEq)]
pub struct SaddleSearch {
    /// Forcing frequency omega of the saddle.
    pub omega: f64,
    /// Section.
    pub section: SectionKind,
    /// If set, find a stable orbit at this omega from a long transient from rest (3000, 10000,
    /// then 30000 impacts; the s.d.o.f. transient from rest is chaotic for hundreds of periods)
    /// and follow it by pseudo-arclength continuation (step 0.01) to `omega`: the way the
    /// unstable symmetric orbit at omega = 4.4 is reached from the stable one at 4.8 (None).
    pub continue_from: Option<f64>,
    /// Map iterates of the transient from rest when `continue_from` is not set (300).
    pub transient: usize,
    /// The saddle is entry N of the census at `omega` on the section (`orbit --search`;
    /// `None`: from `continue_from` or the transient, and when the transient's end gives no
    /// saddle, the first saddle of the census).
    pub orbit: Option<usize>,
    /// Window starts of the census (64).
    pub starts: usize,
}

/// A saddle with exactly one real multiplier outside the unit circle.
fn is_saddle(o: &Orbit) -> bool {
    let mut out = o.multipliers.iter().filter(|m| m.norm() > 1.0);
    matches!((out.next(), out.next()), (Some(m), None) if m.im == 0.0)
}

/// The saddle, its eigen-directions, and the stable fixed points.
#[derive(Debug, Clone)]
pub struct FixedPoints {
    /// The saddle orbit.
    pub saddle: Orbit,
    /// Its unstable multiplier (real, `|mu| > 1`).
    pub mu: f64,
    /// Unstable eigenvector (unit 2-norm, reduced coordinates).
    pub e_u: DVector<f64>,
    /// The stable multiplier of smallest modulus and its eigenvector, if real (2-D maps).
    pub stable: Option<(f64, DVector<f64>)>,
    /// Stable orbits found by branch switching (a focus and its mirror), possibly empty.
    pub foci: Vec<Orbit>,
}

/// Find the saddle and the foci.
///
/// # Errors
/// [`ManifoldError`]: no orbit found at `omega` (or from `continue_from`), an orbit that is not
/// a saddle with exactly one real unstable multiplier, model and map failures.
pub fn find(cfg: &ModelConfig, s: &SaddleSearch) -> Result<FixedPoints, ManifoldError> {
    let sys = cfg.build()?;
    let mut map = PoincareMap::new(&sys, s.omega, s.section)?;
    let newton = NewtonSettings::default();
    if let Some(n) = s.orbit {
        let c = census(&mut map, &State::at_rest(&sys), &census_settings(s))?;
        let count = c.orbits.len();
        let e = c
            .orbits
            .into_iter()
            .nth(n)
            .ok_or(ManifoldError::NoCensusEntry {
                entry: n,
                count,
                omega: s.omega,
            })?;
        return around(&mut map, s, e.orbit);
    }
    let guess = match s.continue_from {
        Some(w0) => {
            let mut m0 = PoincareMap::new(&sys, w0, SectionKind::Impact)?;
            let mut start = None;
            for transient in [3000, 10000, 30000] {
                let g = transient_guess(&mut m0, &State::at_rest(&sys), transient)?;
                if let Ok((o, _)) = solve(&mut m0, &g, 1, &newton) {
                    if o.stable() {
                        start = Some(o.start);
                        break;
                    }
                }
            }
            let start = start.ok_or(ManifoldError::NoStableStart { continue_from: w0 })?;
            let step = 0.01f64.min((w0 - s.omega).abs() / 4.0).max(1e-6);
            let mut cs = ContinuationSettings::new(Param::Omega, w0, s.omega, step, s.section);
            cs.arclength = true;
            cs.locate = false;
            let b =
                continue_branch(cfg, w0, &start, &cs).map_err(|e| ManifoldError::Continuation {
                    continue_from: w0,
                    omega: s.omega,
                    source: Box::new(e),
                })?;
            let last = b
                .points
                .last()
                .filter(|p| (p.param - s.omega).abs() < 1e-9)
                .and_then(|p| p.start.clone());
            last.ok_or(ManifoldError::BranchShort {
                continue_from: w0,
                omega: s.omega,
            })?
        }
        None => transient_guess(&mut map, &State::at_rest(&sys), s.transient)?,
    };
    let solved = solve(&mut map, &guess, 1, &newton).map_err(|e| ManifoldError::NoOrbit {
        omega: s.omega,
        source: e,
    });
    let saddle = match solved {
        Ok((o, _)) if is_saddle(&o) || s.continue_from.is_some() => o,
        // The transient's end gives no saddle: the first saddle of a census, else the failure.
        other => {
            let c = census(&mut map, &State::at_rest(&sys), &census_settings(s))?;
            match c.orbits.into_iter().find(|e| is_saddle(&e.orbit)) {
                Some(e) => e.orbit,
                None => other?.0,
            }
        }
    };
    around(&mut map, s, saddle)
}

/// The census of [`SaddleSearch::orbit`] and of the fallback: period one on the section, the
/// transient's length (at most 1e5) for its trail and settling.
fn census_settings(s: &SaddleSearch) -> CensusSettings {
    CensusSettings {
        max_k: 1,
        starts: s.starts,
        transient: s.transient.min(100_000),
        settle: s.transient.min(100_000),
        ..CensusSettings::default()
    }
}

/// The saddle's unstable multiplier and eigenvector, its stable one where real, and the foci
/// next to it.
fn around(
    map: &mut PoincareMap,
    s: &SaddleSearch,
    saddle: Orbit,
) -> Result<FixedPoints, ManifoldError> {
    let newton = NewtonSettings::default();
    let outside: Vec<_> = saddle
        .multipliers
        .iter()
        .filter(|m| m.norm() > 1.0)
        .collect();
    if outside.len() != 1 || outside[0].im != 0.0 {
        return Err(ManifoldError::NotASaddle {
            omega: s.omega,
            outside: outside.len(),
            spectral_radius: saddle.spectral_radius(),
        });
    }
    let mu = outside[0].re;
    let e_u = crate::orbit::real_eigenvector(&saddle.jacobian, mu)
        .ok_or(ManifoldError::NoEigenvector { omega: s.omega })?;
    let ev = eigenvalues(&saddle.jacobian)?;
    let stable = ev
        .last()
        .filter(|l| l.im == 0.0 && l.norm() > 0.0 && saddle.jacobian.nrows() == 2)
        .and_then(|l| crate::orbit::real_eigenvector(&saddle.jacobian, l.re).map(|v| (l.re, v)));
    // Branch switching, as in tests/golden/sdof_orbits.rs: Newton from the saddle displaced along e_u by
    // a ladder of distances (both signs); the first stable asymmetric fixed point is a focus.
    let mut foci = Vec::new();
    'search: for d in [1e-2, 3e-2, 1e-1, 3e-1, 1.0, 3.0] {
        for sign in [1.0, -1.0] {
            let u = &saddle.coords + &e_u * (d * sign);
            let Some(g) = map.state_from(&u, saddle.start.time.period) else {
                continue;
            };
            if let Ok((o, _)) = solve(map, &g, 1, &newton) {
                if o.stable() && !o.symmetric {
                    foci.push(o);
                    break 'search;
                }
            }
        }
    }
    if foci.is_empty() {
        // Fallback (weak saddles, far foci): follow each side of W^u from 1e-3 along e_u for
        // `SETTLE_FOCI` iterates, then Newton from where it went.
        'settle: for sign in [1.0, -1.0] {
            let u = &saddle.coords + &e_u * (1e-3 * sign * saddle.coords.amax().max(1.0));
            let Some(mut g) = map.state_from(&u, saddle.start.time.period) else {
                continue;
            };
            if map.iterate(&mut g, SETTLE_FOCI, false, |_| {}).is_err() {
                continue;
            }
            if let Ok((o, _)) = solve(map, &g, 1, &newton) {
                if o.stable() && !o.symmetric {
                    foci.push(o);
                    break 'settle;
                }
            }
        }
    }
    if let Some(f) = foci.first().cloned() {
        if let Ok(m) = mirror_start(map, &f) {
            if let Ok((o, _)) = solve(map, &m, 1, &newton) {
                foci.push(o);
            }
        }
    }
    Ok(FixedPoints {
        saddle,
        mu,
        e_u,
        stable,
        foci,
    })
}
