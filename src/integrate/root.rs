//! The contact-switch search shared by the exact integrator ([`super::exact`]), the backward
//! s.d.o.f. flow ([`crate::manifold::inverse`]) and the turning points of the wear series
//! ([`crate::wear`]): the first root of a few switch functions on `[s0, s_end]`, never stepping
//! over one (the role of diffsol's `RootFinder`).
//!
//! # The contract
//! The caller's probe returns, at a local time `s`, for each switch function `g_i` (>= 0 on the
//! side the search starts on) its value `g_i(s)`, its derivative `d_i = g_i'(s)` and a **safe
//! step** `u_i`: a length such that `g_i > 0` on `(s, s + u_i)` is proven, for example
//! [`safe_step`] of a quadratic lower bound `g + d u - M u^2 / 2 <= g(s + u)`. The search steps
//! by the smallest safe step, so it cannot pass a root however close two roots lie; a function at
//! its round-off level (`g_i <= tol` and decreasing) is landed on by one Newton step
//! `s + g_i / -d_i`, whose error is quadratic in `tol` (`M g^2 / (2 |d|^3)`).
//! Correctness rests entirely on the probe's safe steps being bounds; the search adds only the
//! floor `h_min` (a few ulps of time, taken at an exact tangency where every bound degenerates).

/// Largest `u` such that `g + d u - m u^2 / 2 > 0` on `[0, u)` for `g >= 0` (infinite when the
/// lower bound never reaches zero).
pub fn safe_step(g: f64, d: f64, m: f64) -> f64 {
    let g = g.max(0.0);
    if m <= 0.0 {
        return if d >= 0.0 { f64::INFINITY } else { g / -d };
    }
    let disc = (d * d + 2.0 * m * g).sqrt();
    if d >= 0.0 {
        (d + disc) / m
    } else {
        2.0 * g / (disc - d)
    }
}

/// One switch function sampled by the probe at a local time `s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Switch<T> {
    /// Value `g(s)`, >= 0 on the starting side (up to round-off).
    pub g: f64,
    /// Derivative `g'(s)`.
    pub d: f64,
    /// A proven root-free step from `s` (see the module docs).
    pub safe: f64,
    /// `Some(u)` when the probe has located the function's first root at `s + u` to the
    /// required accuracy (for example `g <= tol` and decreasing, `u = g / -d`); `None` otherwise,
    /// and always right after a recorded root of the same function (where `g` is at its
    /// round-off level with either sign).
    pub land: Option<f64>,
    /// What the caller wants back with the root (the contact state entered, a threshold).
    pub target: T,
}

/// The outcome of one search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Found<T> {
    /// The first root, at local time `s <= s_end`, of the function carrying `target`.
    Root {
        /// Local time of the root.
        s: f64,
        /// The target of the function that has the root.
        target: T,
    },
    /// No root on `[s0, s_end]`.
    End,
    /// `max_steps` probes without reaching a root or `s_end`, the last at local time `s`.
    StepLimit {
        /// The local time reached.
        s: f64,
    },
}

/// Whether the Newton step `u = g / -d` from a point with `g > 0`, `d < 0` lands on the first
/// root to within `tol_t` (time units), `m` a bound on `|g''|` from the point on: the first root
/// lies between the roots of the lower and the upper bound `g + d u -+ m u^2 / 2` (no root
/// before the lower one, `g <= 0` at the upper one), and so does `u`; the width of that
/// bracket is the landing error bound, `~ m g^2 / |d|^3`.
pub fn newton_lands(g: f64, d: f64, m: f64, tol_t: f64) -> bool {
    if !(g > 0.0 && d < 0.0) {
        return false;
    }
    let lo = safe_step(g, d, m);
    let disc = d * d - 2.0 * m * g;
    if disc < 0.0 {
        return false;
    }
    let hi = 2.0 * g / (-d + disc.sqrt());
    hi - lo <= tol_t
}

/// The search settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RootFinder {
    /// Smallest step, taken when every safe step degenerates (exact tangency).
    pub h_min: f64,
    /// Largest step (infinite unless the probe's bounds only hold over a bounded step).
    pub h_max: f64,
    /// Probe limit of one search (reaching it means the state left the physical range).
    pub max_steps: usize,
}

impl RootFinder {
    /// Search `[s0, s_end]` for the first root. `probe(s)` returns the switch functions at `s`
    /// (`None` for one that cannot cross in this piece), or an error, which is passed through.
    ///
    /// # Errors
    /// The probe's errors.
    pub fn first_root<T: Copy, E, const K: usize>(
        &self,
        s0: f64,
        s_end: f64,
        mut probe: impl FnMut(f64) -> Result<[Option<Switch<T>>; K], E>,
    ) -> Result<Found<T>, E> {
        let mut s = s0;
        for _ in 0..self.max_steps {
            let switches = probe(s)?;
            match self.decide(&switches, s, s_end) {
                Decision::Done(f) => return Ok(f),
                Decision::Advance(h) => s += h,
            }
        }
        Ok(Found::StepLimit { s })
    }

    /// [`RootFinder::first_root`] with the switch functions written by `probe(s, slots)` into
    /// the caller's buffer `slots` (one slot per function, `None` for one that cannot cross):
    /// for a number of functions known only at run time (the faces of a model), without an
    /// allocation per probe.
    ///
    /// # Errors
    /// The probe's errors.
    pub fn first_root_in<T: Copy, E>(
        &self,
        s0: f64,
        s_end: f64,
        slots: &mut [Option<Switch<T>>],
        mut probe: impl FnMut(f64, &mut [Option<Switch<T>>]) -> Result<(), E>,
    ) -> Result<Found<T>, E> {
        let mut s = s0;
        for _ in 0..self.max_steps {
            probe(s, slots)?;
            match self.decide(slots, s, s_end) {
                Decision::Done(f) => return Ok(f),
                Decision::Advance(h) => s += h,
            }
        }
        Ok(Found::StepLimit { s })
    }

    /// One step of the search at `s` from the switch functions there: the earliest landing if
    /// no other function can cross before it, the end if the interval is proven free, else the
    /// step to take (the smallest safe step, at least `h_min`).
    #[inline(always)]
    pub(crate) fn decide<T: Copy>(
        &self,
        switches: &[Option<Switch<T>>],
        s: f64,
        s_end: f64,
    ) -> Decision<T> {
        // The earliest landing, and the smallest safe step of the other functions: a landing
        // is taken only if no other function can cross before it.
        let mut hit: Option<(f64, usize, T)> = None;
        for (i, sw) in switches.iter().enumerate() {
            let Some(sw) = sw else { continue };
            if let Some(u) = sw.land {
                if hit.is_none_or(|(sh, _, _)| s + u < sh) {
                    hit = Some((s + u, i, sw.target));
                }
            }
        }
        let mut h = self.h_max;
        let mut h_other = self.h_max;
        for (i, sw) in switches.iter().enumerate() {
            let Some(sw) = sw else { continue };
            h = h.min(sw.safe);
            if hit.is_none_or(|(_, j, _)| j != i) {
                h_other = h_other.min(sw.safe);
            }
        }
        self.conclude(hit.map(|(se, _, t)| (se, t)), (h, h_other), s, s_end)
    }

    /// The end of [`RootFinder::decide`], shared with the exact integrator's many-site slots:
    /// from the earliest landing `hit` (`(s + u, target)`), the smallest safe step `h` of all
    /// functions and `h_other` of the others than the landing one (each at most `h_max`).
    #[inline(always)]
    pub(crate) fn conclude<T: Copy>(
        &self,
        hit: Option<(f64, T)>,
        (h, h_other): (f64, f64),
        s: f64,
        s_end: f64,
    ) -> Decision<T> {
        if let Some((se, target)) = hit {
            if se <= s_end && se <= s + h_other {
                return Decision::Done(Found::Root { s: se, target });
            }
            if se > s_end && s + h_other >= s_end {
                return Decision::Done(Found::End);
            }
        }
        let h = h.max(self.h_min);
        if s + h >= s_end {
            return Decision::Done(Found::End);
        }
        Decision::Advance(h)
    }
}

/// What one step of the search decided.
pub(crate) enum Decision<T> {
    /// The search is over.
    Done(Found<T>),
    /// Step on by this length.
    Advance(f64),
}
