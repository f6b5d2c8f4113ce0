//! A short natural-parameter continuation of a periodic orbit of a rod on several supports
//! ([`Supported`], issue 14), in omega or in a face's gap.
//!
//! Simpler than the one-site engine ([`super::continue_branch`], pseudo-arclength with branch
//! guard, bisected test functions and branch switching), because that engine is written over
//! the one-site [`crate::poincare::PoincareMap`] and [`crate::model::ModelConfig`] keys: here
//! the parameter itself is stepped (no arclength, so a fold ends the branch: the corrector
//! fails past it and the step is halved down to `h_min`), the predictor is the secant through
//! the last two points (`u_pred = u_i + (u_i - u_{i-1}) h / h_prev`), the corrector the orbit
//! Newton of [`crate::orbit::multi`] at the predicted parameter. Step control: a corrector that
//! converges in at most 4 iterations grows the step by 1.5 (up to `h_max`), a failed one halves
//! it (stop below `h_min`). Bifurcations are reported as the interval between two accepted
//! points where the number of multipliers outside the unit circle of one kind changes, not
//! located further (the sign of a test function with parity counting, as the one-site
//! `testfn` does for fold and flip; a product over the pairs, `prod (|mu|^2 - 1)`, was tried
//! for Neimark-Sacker and flipped at every step on the two-span beam, whose 32 multipliers
//! keep turning from real pairs to complex pairs inside the circle):
//! - fold (a multiplier through +1): the count of real multipliers above +1;
//! - flip (through -1): the count of real multipliers below -1;
//! - Neimark-Sacker (a complex pair through the unit circle): the count of complex pairs
//!   outside it. A real pair outside the circle that turns complex outside it changes two
//!   counts at once; the multipliers of the two points (in the branch) tell the cases apart.
//!
//! With base excitation the load `omega^2 a M r` is rebuilt at every omega (a new
//! [`MultiMap`] per point, [`Supported::harmonic_load`]), so the continuation in omega follows
//! the base-excited rod, not a frozen force (`tests/supports_orbits.rs`).

use crate::model::supports::{Side, Supported};
use crate::orbit::multi::{solve_with_periods, MultiOrbit};
use crate::orbit::{NewtonSettings, OrbitError};
use crate::poincare::multi::MultiMap;
use nalgebra::DVector;
use serde::Serialize;

/// The continuation parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MultiParam {
    /// The forcing frequency omega (dimensionless).
    Omega,
    /// The gap of site `site` (units of X0): of face `side`, or of both faces (`None`, which
    /// keeps a symmetric site symmetric).
    Gap {
        /// The site (index into [`Supported::sites`]).
        site: usize,
        /// The face, or both.
        side: Option<Side>,
    },
}

/// Settings of [`continue_orbit`] (defaults in brackets of [`MultiContinuation::new`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultiContinuation {
    /// The parameter.
    pub param: MultiParam,
    /// The parameter's end value (the start is the orbit's).
    pub to: f64,
    /// First step (signed by the direction to `to`).
    pub h0: f64,
    /// Smallest step before the branch is given up (`h0 / 64`).
    pub h_min: f64,
    /// Largest step (`4 h0`).
    pub h_max: f64,
    /// Most points (200).
    pub max_points: usize,
    /// The corrector's Newton settings (the defaults of [`NewtonSettings`]).
    pub newton: NewtonSettings,
}

impl MultiContinuation {
    /// Continue in `param` to `to` with first step `h0`.
    pub fn new(param: MultiParam, to: f64, h0: f64) -> MultiContinuation {
        MultiContinuation {
            param,
            to,
            h0: h0.abs(),
            h_min: h0.abs() / 64.0,
            h_max: 4.0 * h0.abs(),
            max_points: 200,
            newton: NewtonSettings::default(),
        }
    }
}

/// Which multiplier test function changed sign.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MultiBifurcationKind {
    /// A multiplier through +1 (cyclic fold, or a pitchfork / symmetry breaking).
    Fold,
    /// A multiplier through -1 (period doubling).
    Flip,
    /// A complex pair through the unit circle (Neimark-Sacker), see the module docs.
    NeimarkSacker,
    /// The impact counts of the faces changed between the two points.
    ImpactCountChange,
}

/// A bifurcation bracketed between two accepted points.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MultiBifurcation {
    /// What changed sign.
    pub kind: MultiBifurcationKind,
    /// The parameter of the point before.
    pub from: f64,
    /// The parameter of the point after.
    pub to: f64,
}

/// One point of a branch.
#[derive(Debug, Clone)]
pub struct MultiBranchPoint {
    /// The parameter value.
    pub param: f64,
    /// The orbit there.
    pub orbit: MultiOrbit,
}

/// A continued branch.
#[derive(Debug, Clone)]
pub struct MultiBranch {
    /// The parameter.
    pub param: MultiParam,
    /// The accepted points, the start first.
    pub points: Vec<MultiBranchPoint>,
    /// Sign changes of the test functions between consecutive points.
    pub bifurcations: Vec<MultiBifurcation>,
    /// Why the branch ended before `to`, if it did.
    pub stopped: Option<String>,
}

/// The model and frequency at parameter value `p` (the gap set on the chosen faces).
///
/// # Errors
/// [`OrbitError::Map`] (key `param`) for a gap parameter on a site or face that does not exist.
pub fn at_param(
    sup: &Supported,
    omega: f64,
    param: MultiParam,
    p: f64,
) -> Result<(Supported, f64), OrbitError> {
    match param {
        MultiParam::Omega => Ok((sup.clone(), p)),
        MultiParam::Gap { site, side } => {
            let mut s = sup.clone();
            let bad = || {
                OrbitError::Map(crate::poincare::PoincareError::Integrate(
                    crate::integrate::IntegrateError::InvalidParameter {
                        key: "param".into(),
                        value: format!("gap of site {site}"),
                        allowed: "a site and face of the model".into(),
                    },
                ))
            };
            let st = s.sites.get_mut(site).ok_or_else(bad)?;
            let mut any = false;
            for (sd, f) in [(Side::Pos, st.pos.as_mut()), (Side::Neg, st.neg.as_mut())] {
                if let Some(f) = f {
                    if side.is_none() || side == Some(sd) {
                        f.gap = p;
                        any = true;
                    }
                }
            }
            if !any {
                return Err(bad());
            }
            Ok((s, omega))
        }
    }
}

/// The parameter's value in a model (the first chosen face's gap, or omega).
fn param_of(sup: &Supported, omega: f64, param: MultiParam) -> f64 {
    match param {
        MultiParam::Omega => omega,
        MultiParam::Gap { site, side } => {
            let s = &sup.sites[site];
            match side {
                Some(sd) => s.face(sd).map_or(f64::NAN, |f| f.gap),
                None => s.pos.or(s.neg).map_or(f64::NAN, |f| f.gap),
            }
        }
    }
}

/// The three counts (fold, flip, Neimark-Sacker) of an orbit's multipliers outside the unit
/// circle: real ones above +1, real ones below -1, complex pairs (`Im mu > 0`) with `|mu| > 1`.
fn counts(o: &MultiOrbit) -> [usize; 3] {
    let mut c = [0; 3];
    for m in &o.multipliers {
        if m.im == 0.0 {
            if m.re > 1.0 {
                c[0] += 1;
            } else if m.re < -1.0 {
                c[1] += 1;
            }
        } else if m.im > 0.0 && m.norm() > 1.0 {
            c[2] += 1;
        }
    }
    c
}

/// Continue `start` (an orbit of `sup` at `start.omega`, on its section) in `s.param` towards
/// `s.to` (module docs). Never fails: a failure ends the branch with the reason in
/// [`MultiBranch::stopped`].
pub fn continue_orbit(sup: &Supported, start: &MultiOrbit, s: &MultiContinuation) -> MultiBranch {
    let p0 = param_of(sup, start.omega, s.param);
    let dir = (s.to - p0).signum();
    let mut points = vec![MultiBranchPoint {
        param: p0,
        orbit: start.clone(),
    }];
    let mut bifurcations = Vec::new();
    let mut stopped = None;
    let mut h = s.h0;
    let mut h_prev: Option<f64> = None;
    let base_period = start.start.time.period;
    while (s.to - points.last().expect("start").param) * dir > 1e-12 {
        if points.len() >= s.max_points {
            stopped = Some(format!("{} points reached", s.max_points));
            break;
        }
        let last = points.last().expect("start");
        let p = last.param + dir * h.min((s.to - last.param).abs());
        let dp = p - last.param;
        let mut u = last.orbit.coords.clone();
        if let (Some(hp), Some(prev)) = (h_prev, points.len().checked_sub(2)) {
            let du: DVector<f64> = &last.orbit.coords - &points[prev].orbit.coords;
            u += du * (dp.abs() / hp);
        }
        let attempt = at_param(sup, start.omega, s.param, p).and_then(|(m, w)| {
            let mut map = MultiMap::new(&m, w, start.section)?;
            let g = map
                .state_from(&u, base_period)
                .or_else(|| map.state_from(&last.orbit.coords, base_period))
                .ok_or(OrbitError::NewtonDiverged {
                    iterations: 0,
                    residual: f64::INFINITY,
                })?;
            solve_with_periods(&mut map, &g, start.k, start.periods, &s.newton)
        });
        match attempt {
            Ok((o, info)) => {
                let (ta, tb) = (counts(&last.orbit), counts(&o));
                let kinds = [
                    MultiBifurcationKind::Fold,
                    MultiBifurcationKind::Flip,
                    MultiBifurcationKind::NeimarkSacker,
                ];
                for i in 0..3 {
                    if ta[i] != tb[i] {
                        bifurcations.push(MultiBifurcation {
                            kind: kinds[i],
                            from: last.param,
                            to: p,
                        });
                    }
                }
                if o.impacts != last.orbit.impacts {
                    bifurcations.push(MultiBifurcation {
                        kind: MultiBifurcationKind::ImpactCountChange,
                        from: last.param,
                        to: p,
                    });
                }
                h_prev = Some(dp.abs());
                points.push(MultiBranchPoint { param: p, orbit: o });
                if info.iterations <= 4 {
                    h = (1.5 * h).min(s.h_max);
                }
            }
            Err(e) => {
                h *= 0.5;
                if h < s.h_min {
                    stopped = Some(format!(
                        "corrector failed at {p} with the step below h_min = {}: {e}",
                        s.h_min
                    ));
                    break;
                }
            }
        }
    }
    MultiBranch {
        param: s.param,
        points,
        bifurcations,
        stopped,
    }
}
