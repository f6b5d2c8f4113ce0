//! Where Newton starts: the state after a transient on the section ([`transient_guess`]), and
//! what to say when Newton fails from it ([`explain_start`]: how far the start is from closing,
//! and whether the motion there is chaotic).

use super::OrbitError;
use crate::integrate::State;
use crate::poincare::{PoincareMap, SectionKind};

/// A guess for a periodic orbit from a transient: iterate the map `transient` times from
/// `start` (e.g. from rest) and return the point reached on the section.
///
/// # Errors
/// [`OrbitError::Map`].
pub fn transient_guess(
    map: &mut PoincareMap,
    start: &State,
    transient: usize,
) -> Result<State, OrbitError> {
    let mut st = start.clone();
    map.to_section(&mut st)?;
    map.iterate(&mut st, transient, false, |_| {})?;
    Ok(st)
}

/// Map iterates of the Lyapunov estimate [`explain_start`] runs from a start Newton failed from.
pub const LYAPUNOV_PROBE: usize = 400;

/// Newton's failure `cause` from `guess` (the state after `transient` map iterates, from rest
/// or not) explained: how far `guess` is from closing after `k` iterates of `map`, and the
/// largest Lyapunov exponent over [`LYAPUNOV_PROBE`] more iterates where it is positive beyond
/// its uncertainty (the motion from this start is chaotic, so a transient will not settle).
/// Failures other than Newton's, and a start the map cannot iterate, are returned as they are.
pub fn explain_start(
    map: &mut PoincareMap,
    guess: &State,
    k: usize,
    transient: usize,
    from_rest: bool,
    cause: OrbitError,
) -> OrbitError {
    if !matches!(
        cause,
        OrbitError::NewtonDiverged { .. } | OrbitError::Singular { .. }
    ) {
        return cause;
    }
    let x0 = map.coords(guess);
    let mut st = guess.clone();
    if map.iterate(&mut st, k, false, |_| {}).is_err() {
        return cause;
    }
    let x1 = map.coords(&st);
    let mut d = &x1 - &x0;
    if map.kind() == SectionKind::Impact {
        // On Sigma the phase closes modulo the forcing period.
        let p = map.period();
        d[0] -= (d[0] / p).round() * p;
    }
    let closure = d.amax() / x0.amax().max(1.0);
    let lyapunov = crate::poincare::largest_lyapunov(map, guess, 0, LYAPUNOV_PROBE)
        .ok()
        .map(|e| (e.exponent, (e.exponent - e.first_half).abs()))
        .filter(|&(l, sigma)| l.is_finite() && l - 2.0 * sigma > 0.01)
        .map(|(l, _)| l);
    OrbitError::NoOrbitFromStart {
        cause: Box::new(cause),
        transient,
        from_rest,
        k,
        closure,
        lyapunov,
    }
}
