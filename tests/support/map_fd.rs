//! Finite-difference check of the analytic Poincaré-map Jacobian, shared by
//! `tests/orbits/jacobian.rs` (proptest over states and models) and
//! `tests/integrate/contact_damping.rs` (the saltation matrix).
//!
//! The reference is the Richardson extrapolation of central differences at
//! `h = 1e-5 max(1, |u_j|)` and `h/4` (truncation O(h^4), round-off ~1e-11 |P|). A point is
//! unfit, and reported as such rather than compared, when the map does not return, a perturbed
//! iterate sees another sequence of contact switches (grazing: the map is only C^1 there), or the
//! two difference quotients disagree by more than 1e-3 |J|.

use nalgebra::DVector;
use vibroimpact::integrate::{EventKind, State};
use vibroimpact::model::{FaceId, System};
use vibroimpact::poincare::{PoincareMap, SectionKind};

/// The switch signature of one map application: (face, kind) of every contact switch.
pub type Signature = Vec<(FaceId, EventKind)>;

/// `P(u)` as coordinates (absolute time in the first slot for Sigma) and its switch signature.
pub fn apply(map: &mut PoincareMap, u: &DVector<f64>) -> Option<(DVector<f64>, Signature)> {
    let mut st = map.state_from(u, 0)?;
    let mut sig = Vec::new();
    map.iterate(&mut st, 1, false, |e| sig.push((e.face, e.kind)))
        .ok()?;
    let mut c = map.coords(&st);
    if map.kind() == SectionKind::Impact {
        c[0] = st.time.tau(map.period());
    }
    Some((c, sig))
}

/// Max error of the analytic Jacobian of `P` at the section point reached from `start`,
/// relative to `max(1, |J|_max)`, with that scale and the number of switches of one iterate;
/// `Err(reason)` for a point unfit for finite differences (module docs).
pub fn jacobian_error(
    sys: &System,
    omega: f64,
    kind: SectionKind,
    start: State,
) -> Result<(f64, f64, usize), &'static str> {
    let mut map = PoincareMap::new(sys, omega, kind).map_err(|_| "map not built")?;
    map.max_periods = 50;
    let mut st = start;
    map.to_section(&mut st)
        .map_err(|_| "no impact within 50 periods")?;
    let u = map.coords(&st);
    let mut s0 = map
        .state_from(&u, st.time.period)
        .ok_or("not on the section")?;
    let j = map
        .iterate(&mut s0, 1, true, |_| {})
        .ok()
        .flatten()
        .ok_or("no return to the section")?
        .jacobian;
    let mut u0 = u.clone();
    if kind == SectionKind::Impact {
        // Keep the phase in [0, T) and the period index 0 for the perturbed states.
        u0[0] = st.time.phase;
    }
    let (_, sig0) = apply(&mut map, &u0).ok_or("no return to the section")?;
    let scale = j.amax().max(1.0);
    let mut worst = 0.0f64;
    for c in 0..u0.len() {
        let mut cols = Vec::new();
        for h in [1e-5 * u0[c].abs().max(1.0), 0.25e-5 * u0[c].abs().max(1.0)] {
            let (mut up, mut um) = (u0.clone(), u0.clone());
            up[c] += h;
            um[c] -= h;
            let (fp, sp) = apply(&mut map, &up).ok_or("a perturbed point leaves the section")?;
            let (fm, sm) = apply(&mut map, &um).ok_or("a perturbed point leaves the section")?;
            if sp != sig0 || sm != sig0 {
                return Err("grazing within the perturbation");
            }
            cols.push((fp - fm) / (2.0 * h));
        }
        if (&cols[1] - &cols[0]).amax() >= 1e-3 * scale {
            return Err("finite differences not converged");
        }
        let rich = (&cols[1] * 16.0 - &cols[0]) / 15.0;
        worst = worst.max((&rich - j.column(c)).amax() / scale);
    }
    Ok((worst, scale, sig0.len()))
}
