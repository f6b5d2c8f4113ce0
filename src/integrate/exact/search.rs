//! The switch search's probe of the exact integrator: each site's displacement, velocity,
//! curvature bound and scale at a local time of the piece (from its own modal terms, the load's
//! phase once per probe), the switch functions of its watched faces with their safe steps, and
//! the refinement of the limiting one by the split bound. The search itself is the one
//! [`super::super::root::RootFinder`]; the module docs of [`super`] derive the safe step.
//!
//! # Only the sites that are due
//! A site's safe step is a proof that its faces do not cross on `(s_j, s_j + u)` (`s_j` its last
//! probe), whatever happens at the other sites, so a later probe at `s` needs the site's sum only
//! when that proof runs out: its slots keep `until = s_j + u` and enter the search with the safe
//! step `until - s` and no landing. A probe evaluates, in this order:
//! 1. the sites **due**: every site at the piece's first probe, a site with a landing pending
//!    (its Newton step was from `s_j`), a site whose proof has run out (`until <= s`: it limited
//!    the last step);
//! 2. the split bound of the limiting fresh slot ([`ExactIntegrator::refine`]);
//! 3. every other site whose remaining proof `until - s` is shorter than the step the fresh slots
//!    now allow (it would limit the step: a fresh probe may prove a longer one), then the split
//!    bound again.
//!
//! So a remaining proof limits a step only where it is at least the step a fresh probe of the
//! sites due allows, and the search stays one that cannot pass a root (the contract of
//! [`super::super::root`]). On the 80-element rod with 8 sites it evaluates 2.9 site sums per probe
//! instead of 8, full and reduced alike (200 periods from rest) (`docs/performance.md`, "A full-length rod"). The one-site model (the paper's rod)
//! keeps its own path, [`ExactIntegrator::switches_one`], bit for bit; a many-site model's switch
//! times move within their round-off (the landing's Newton step is taken from other probe times).
//! The simultaneous-crossing test of a switch uses each site's scale from its last probe, which
//! is at least the scale now (the terms' magnitudes only decay within a piece), so its tolerance
//! stays at the round-off level.
//!
//! # The slots as arrays
//! A many-site probe keeps its switch functions as arrays ([`Slots`]: which slots hold one and
//! which land as bit masks, an absent slot's safe step infinite), so the minima of the
//! refinement and of the search's decision run over plain numbers; the decision is
//! [`RootFinder`]'s, the same comparisons in the same order (`tests`), and a face's safe step,
//! landing and split bound are the one-site path's helpers. On the reduced 8-site rod the
//! `Option` slots' loops were a third of the run (`docs/performance.md`, "The many-site search
//! on arrays").

use super::super::root::{newton_lands, safe_step, Decision, Found, RootFinder, Switch};
use super::super::terms::{split_safe_step, Sums};
use super::super::IntegrateError;
use super::{ExactIntegrator, C64};
use crate::model::{FaceSet, Side, Site};

/// A site's values at a probe at local time `s`.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Probe {
    pub(super) x: f64,
    pub(super) v: f64,
    /// Bound on `|x_d''|` from `s` onwards.
    pub(super) curv: f64,
    /// Magnitude of the terms of the sum (round-off scale of `x`).
    pub(super) scale: f64,
}

impl ExactIntegrator {
    /// Site `j`'s displacement, velocity, curvature bound and scale at local time `s` of the
    /// piece with table `ti`; `ph = e^{i omega (phase0 + s)}` is computed with the terms of the
    /// probe's first site (`ph` is `None`: the load's phase in the lane after its last term, one
    /// batch of transcendentals, at the piece's first probe, s = 0, only the load's,
    /// `Lanes::eval_probe`) and reused by the other sites, whose terms follow each in its own
    /// lanes; with `share` (a many-site model) the sites of one probe at `s > 0` share their
    /// terms' transcendentals ([`super::super::terms::ActiveTerms::shared_transcendentals`], the same bits).
    /// Successive calls within a piece must have non-decreasing `s`: a term below the drop
    /// level is dropped for the rest of the piece ([`super::super::terms::ActiveTerms::accumulate`]).
    #[inline(always)]
    fn probe_site(
        &mut self,
        (ti, j): (usize, usize),
        (phase0, s): (f64, f64),
        ph: &mut Option<C64>,
        share: bool,
    ) -> Probe {
        self.counters.site_probes += 1;
        let tab = &self.tables[ti];
        let n = self.sys.ndof();
        let lw = &mut self.lanes;
        let b = &mut self.sites[j];
        let na = b.terms.n;
        let shared = share && s != 0.0;
        let ph = match *ph {
            // The piece's first probe: the terms need no lanes (`accumulate_at_zero` below),
            // the load's phase its own lane.
            Some(p) if s == 0.0 => p,
            None if s == 0.0 => {
                (lw.a[na], lw.b[na]) = (0.0, self.omega * phase0);
                lw.eval_one(na);
                *ph.insert(C64::new(lw.cs[na], lw.sn[na]))
            }
            Some(p) if shared => {
                let sh = &mut self.shared;
                b.terms.shared_transcendentals(s, self.probe_id, lw, sh);
                p
            }
            Some(p) => {
                b.terms.arguments(s, lw);
                lw.eval_probe(na, s, None);
                p
            }
            None => {
                b.terms.arguments(s, lw);
                lw.eval_probe(na, s, Some(self.omega * (phase0 + s)));
                if shared {
                    b.terms.hand_over(self.probe_id, &mut self.shared);
                }
                *ph.insert(C64::new(lw.cs[na], lw.sn[na]))
            }
        };
        let c = self.sys.sites[j].dof;
        let hmag = tab.hmag[j];
        let t = &b.terms;
        let mut acc = Sums {
            x: tab.y_const[c] + (tab.y_harm[c] * ph).re,
            v: (tab.y_harm[n + c] * ph).re,
            curv: self.omega * self.omega * hmag + t.dropped_curv,
            scale: tab.y_const[c].abs() + hmag + t.dropped_x,
        };
        if let Some(sl) = &self.signal {
            // The affine particular part of a signal piece: no curvature (signal.rs docs).
            acc = Sums {
                x: sl.p0[c] + sl.p1[c] * s,
                v: sl.p1[c],
                curv: t.dropped_curv,
                scale: sl.p0[c].abs() + (sl.p1[c] * s).abs() + t.dropped_x,
            };
        }
        let Sums { x, v, curv, scale } = if s == 0.0 {
            b.terms.accumulate_at_zero(acc)
        } else {
            b.terms.accumulate(lw, acc)
        };
        Probe { x, v, curv, scale }
    }

    /// The switch functions of site `j`'s watched faces from its probe `p` into `pair` (its two
    /// slots, `None` for a face that is absent or not watched), each with its safe step.
    #[inline(always)]
    fn site_slots(
        &self,
        st: FaceSet,
        j: usize,
        p: &Probe,
        tol_t: f64,
        pair: &mut [Option<Switch<u8>>],
    ) {
        let site = &self.sys.sites[j];
        for ((side, t), slot) in watched(site, j, st, p.x, p.v).into_iter().zip(pair) {
            *slot = t.map(|(g, d, _)| {
                let (safe, land) = self.face_switch(j, p, tol_t, (g, d));
                Switch {
                    g,
                    d,
                    safe,
                    land,
                    target: (2 * j + side.offset()) as u8,
                }
            });
        }
    }

    /// The safe step of a face of site `j` whose switch function is `g`, `g' = d` at the probe
    /// `p`, and its landing step if it lands (`tol_t` the round-off of the switch's phase).
    #[inline(always)]
    fn face_switch(
        &self,
        j: usize,
        p: &Probe,
        tol_t: f64,
        (g, d): (f64, f64),
    ) -> (f64, Option<f64>) {
        // Root tolerance on g: by default the round-off level, a few ulps (16 eps) of the
        // largest term of the sum; looser when set by `with_root_tol`.
        let tol = self.root_tol * (p.scale + self.gap_scale[j]);
        // Landing on a root: `g` at the tolerance, or the Newton step's error bracket below the
        // round-off of the switch's phase.
        let landed = d < 0.0 && (g <= tol || newton_lands(g, d, p.curv, tol_t));
        (safe_step(g, d, p.curv), landed.then(|| g.max(0.0) / -d))
    }

    /// The split bound's safe step of face slot `i` (site `i / 2`, probe `p`) in state `st`
    /// from its `g`, `g' = d`.
    #[inline(always)]
    fn split_step(&self, st: FaceSet, i: usize, p: &Probe, (g, d): (f64, f64)) -> f64 {
        let j = i / 2;
        let tol = self.root_tol * (p.scale + self.gap_scale[j]);
        // sigma: +1 where g = x - threshold (an engaged positive face, a free negative one).
        let engaged = st.0 & (1 << i) != 0;
        let sigma = if engaged == (i % 2 == 0) { 1.0 } else { -1.0 };
        split_safe_step(g, d, sigma, p.curv, tol, &self.sites[j].terms)
    }

    /// Refine by the split bound only the slot that limits the step, and another only if the
    /// refined step passes its global one, and none once the step reaches `s_end` or is limited
    /// by a slot not in `fresh` (bit `i`: slot `i` was probed at `s`); `probe(j)` gives site
    /// `j`'s probe, `refined` the slots refined at this probe so far.
    #[inline(always)]
    fn refine(
        &self,
        st: FaceSet,
        (s, s_end): (f64, f64),
        out: &mut [Option<Switch<u8>>],
        (fresh, refined): (u64, &mut u64),
        probe: impl Fn(usize) -> Probe,
    ) {
        loop {
            let mut lim: Option<(usize, f64)> = None;
            for (i, w) in out.iter().enumerate() {
                if let Some(w) = w {
                    if lim.is_none_or(|(_, h)| w.safe < h) {
                        lim = Some((i, w.safe));
                    }
                }
            }
            let Some((i, h)) = lim else { break };
            let Some(w) = out[i].as_mut() else { break };
            if fresh & (1 << i) == 0
                || *refined & (1 << i) != 0
                || w.land.is_some()
                || s + h >= s_end
            {
                break;
            }
            *refined |= 1 << i;
            w.safe = self.split_step(st, i, &probe(i / 2), (w.g, w.d));
        }
    }

    /// Count a probe.
    #[inline(always)]
    fn count_probe(&mut self, st: FaceSet) {
        self.evaluations += 1;
        self.probe_id += 1;
        self.counters.probes += 1;
        self.counters.engaged_probes += u64::from(!st.is_free());
    }

    /// The switch functions at local time `s` of a one-site model (the paper's rod): the two
    /// slots of site 0 by value.
    #[inline(always)]
    pub(super) fn switches_one(
        &mut self,
        ti: usize,
        phase0: f64,
        s: f64,
        s_end: f64,
        tau0: f64,
    ) -> Result<[Option<Switch<u8>>; 2], IntegrateError> {
        let st = self.tables[ti].faces;
        self.count_probe(st);
        let p = self.probe_site((ti, 0), (phase0, s), &mut None, false);
        if !(p.x.is_finite() && p.v.is_finite()) {
            return Err(IntegrateError::NonFinite { tau: tau0 + s });
        }
        let tol_t = f64::EPSILON * (phase0 + s).max(1.0);
        let mut out = [None; 2];
        self.site_slots(st, 0, &p, tol_t, &mut out);
        self.refine(st, (s, s_end), &mut out, (0b11, &mut 0), |_| p);
        Ok(out)
    }

    /// The smallest remaining proof `until - s` of site `j`'s faces (module docs).
    #[inline(always)]
    fn remaining(&self, j: usize, s: f64) -> f64 {
        (self.until[2 * j] - s).min(self.until[2 * j + 1] - s)
    }

    /// Probe site `j` at `s` into its two slots of `out` and its `probes` entry.
    #[inline(always)]
    fn probe_into(
        &mut self,
        (ti, j): (usize, usize),
        (phase0, s, tau0, tol_t): (f64, f64, f64, f64),
        ph: &mut Option<C64>,
        out: &mut Slots,
    ) -> Result<(), IntegrateError> {
        let st = self.tables[ti].faces;
        let p = self.probe_site((ti, j), (phase0, s), ph, true);
        if !(p.x.is_finite() && p.v.is_finite()) {
            return Err(IntegrateError::NonFinite { tau: tau0 + s });
        }
        self.probes[j] = p;
        // The two slots as `site_slots` forms them.
        let site = &self.sys.sites[j];
        for (side, t) in watched(site, j, st, p.x, p.v) {
            let i = 2 * j + side.offset();
            let bit = 1u64 << i;
            match t {
                Some((g, d, _)) => {
                    let (safe, land) = self.face_switch(j, &p, tol_t, (g, d));
                    out.present |= bit;
                    (out.g[i], out.d[i], out.safe[i]) = (g, d, safe);
                    match land {
                        Some(u) => {
                            out.landing |= bit;
                            out.land[i] = u;
                        }
                        None => out.landing &= !bit,
                    }
                }
                None => {
                    out.present &= !bit;
                    out.landing &= !bit;
                    out.safe[i] = f64::INFINITY;
                }
            }
        }
        Ok(())
    }

    /// [`ExactIntegrator::refine`] on the slots of a many-site probe: the split bound of the
    /// slot that limits the step (the first of the smallest safe steps), again while the
    /// refined one was limiting, fresh, unrefined, not landing and short of `s_end`.
    #[inline(always)]
    fn refine_slots(
        &self,
        st: FaceSet,
        (s, s_end): (f64, f64),
        out: &mut Slots,
        (fresh, refined): (u64, &mut u64),
    ) {
        loop {
            // An absent slot's safe step is infinite, and a limiting infinite step ends the
            // loop as `s + h >= s_end` does in `refine`.
            let (mut i, mut h) = (usize::MAX, f64::INFINITY);
            for (k, &u) in out.safe[..out.len].iter().enumerate() {
                if u < h {
                    (i, h) = (k, u);
                }
            }
            if i == usize::MAX {
                break;
            }
            let bit = 1u64 << i;
            if fresh & bit == 0 || *refined & bit != 0 || out.landing & bit != 0 || s + h >= s_end {
                break;
            }
            *refined |= bit;
            out.safe[i] = self.split_step(st, i, &self.probes[i / 2], (out.g[i], out.d[i]));
        }
    }

    /// The switch functions at local time `s` of every site into `out` (one slot per face):
    /// fresh for the sites due, from their remaining proof for the others (module docs).
    pub(super) fn switches_many(
        &mut self,
        ti: usize,
        (phase0, s, s_end, tau0): (f64, f64, f64, f64),
        out: &mut Slots,
    ) -> Result<(), IntegrateError> {
        let st = self.tables[ti].faces;
        self.count_probe(st);
        let mut ph = None;
        let tol_t = f64::EPSILON * (phase0 + s).max(1.0);
        let at = (phase0, s, tau0, tol_t);
        let nsites = self.sys.sites.len();
        let mut fresh = 0u64;
        for j in 0..nsites {
            if self.every_site || self.remaining(j, s) <= 0.0 {
                self.probe_into((ti, j), at, &mut ph, out)?;
                fresh |= 0b11 << (2 * j);
            } else {
                for i in [2 * j, 2 * j + 1] {
                    if out.present & (1 << i) != 0 {
                        out.safe[i] = self.until[i] - s;
                    }
                }
                out.landing &= !(0b11 << (2 * j));
            }
        }
        let mut refined = 0u64;
        self.refine_slots(st, (s, s_end), out, (fresh, &mut refined));
        // The step the fresh slots allow; a remaining proof shorter than it is renewed.
        let mut h = f64::INFINITY;
        for i in 0..out.len {
            if fresh & out.present & (1 << i) != 0 {
                h = h.min(out.safe[i]);
            }
        }
        let mut more = false;
        for j in 0..nsites {
            if fresh & (0b11 << (2 * j)) == 0 && self.remaining(j, s) < h {
                self.probe_into((ti, j), at, &mut ph, out)?;
                fresh |= 0b11 << (2 * j);
                more = true;
            }
        }
        if more {
            self.refine_slots(st, (s, s_end), out, (fresh, &mut refined));
        }
        // The fresh slots' proofs; a pending landing makes its site due at the next probe.
        for i in 0..out.len {
            let bit = 1u64 << i;
            if fresh & bit != 0 {
                self.until[i] = if out.present & bit == 0 {
                    f64::INFINITY
                } else if out.landing & bit != 0 {
                    f64::NEG_INFINITY
                } else {
                    s + out.safe[i]
                };
            }
        }
        Ok(())
    }

    /// The first switch of the piece with table `ti` on `[0, s_end]` of a many-site model: the
    /// search of [`RootFinder::first_root_in`] over the slots of [`ExactIntegrator::switches_many`],
    /// its decision on their arrays (the same comparisons in the same order, so the same
    /// result).
    pub(super) fn first_switch_many(
        &mut self,
        finder: &RootFinder,
        ti: usize,
        (phase0, s_end, tau0): (f64, f64, f64),
        out: &mut Slots,
    ) -> Result<Found<u8>, IntegrateError> {
        let mut s = 0.0;
        for _ in 0..finder.max_steps {
            self.switches_many(ti, (phase0, s, s_end, tau0), out)?;
            match out.decide(finder, s, s_end) {
                Decision::Done(found) => return Ok(found),
                Decision::Advance(h) => s += h,
            }
        }
        Ok(Found::StepLimit { s })
    }
}

/// The switch functions of a many-site probe, one slot per face (`2 site + side`, which is also
/// the target), as arrays, so that the search's minima run over plain numbers; at most 64
/// slots (`MAX_SITES` is 16).
#[derive(Debug, Clone, Default)]
pub(super) struct Slots {
    /// Slots in use (`2 N`).
    pub(super) len: usize,
    /// Bit `i`: slot `i` holds a switch function (its face was watched at its site's last probe).
    pub(super) present: u64,
    /// Bit `i`: slot `i` lands on its root ([`Switch::land`]).
    pub(super) landing: u64,
    /// `g`, `g'` of the site's last probe.
    g: Vec<f64>,
    d: Vec<f64>,
    /// The safe step; infinite for an absent slot.
    safe: Vec<f64>,
    /// The landing step where `landing` has the bit.
    land: Vec<f64>,
}

// Every face slot has a bit of the masks: two per site.
const _: () = assert!(2 * crate::model::MAX_SITES <= 64);

impl Slots {
    /// `n` empty slots (`n <= 2 MAX_SITES`, which the masks' 64 bits hold).
    pub(super) fn new(n: usize) -> Slots {
        Slots {
            len: n,
            present: 0,
            landing: 0,
            g: vec![0.0; n],
            d: vec![0.0; n],
            safe: vec![f64::INFINITY; n],
            land: vec![0.0; n],
        }
    }

    /// One step of the search at `s`: [`RootFinder`]'s decision on these slots (the earliest
    /// landing, the first of equal ones; the smallest safe steps; an absent slot's is infinite
    /// and leaves them as they are).
    #[inline(always)]
    fn decide(&self, finder: &RootFinder, s: f64, s_end: f64) -> Decision<u8> {
        let mut hit: Option<(f64, usize)> = None;
        let mut bits = self.landing & self.present;
        while bits != 0 {
            let i = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let se = s + self.land[i];
            if hit.is_none_or(|(sh, _)| se < sh) {
                hit = Some((se, i));
            }
        }
        let mut h = finder.h_max;
        let mut h_other = finder.h_max;
        for (i, &u) in self.safe[..self.len].iter().enumerate() {
            h = h.min(u);
            if hit.is_none_or(|(_, j)| j != i) {
                h_other = h_other.min(u);
            }
        }
        finder.conclude(hit.map(|(se, i)| (se, i as u8)), (h, h_other), s, s_end)
    }
}

/// A watched threshold `(g, g', sigma)`, or `None` when it is not watched ([`watched`]).
type Watch = Option<(f64, f64, f64)>;

/// The thresholds of site `j` watched in state `st` at the site's `x`, `v`: per side
/// `(g, g', sigma)` with `g = sigma x + const >= 0` on the current side, `None` when the face
/// is absent or cannot be reached first (a non-overlapping site with its other face engaged).
#[inline]
pub(super) fn watched(site: &Site, j: usize, st: FaceSet, x: f64, v: f64) -> [(Side, Watch); 2] {
    let pe = st.engaged(j, Side::Pos);
    let ne = st.engaged(j, Side::Neg);
    let free_watch = site.overlaps();
    let pos = site.pos.and_then(|f| {
        if pe {
            Some((x - f.gap, v, 1.0))
        } else if ne && !free_watch {
            None
        } else {
            Some((f.gap - x, -v, -1.0))
        }
    });
    let neg = site.neg.and_then(|f| {
        if ne {
            Some((-f.gap - x, -v, -1.0))
        } else if pe && !free_watch {
            None
        } else {
            Some((x + f.gap, v, 1.0))
        }
    });
    [(Side::Pos, pos), (Side::Neg, neg)]
}

/// Counters of the work an [`ExactIntegrator`] did, for tests that prove work is skipped and for
/// the steps-per-piece figures of `docs/performance.md`. All start at zero.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SearchCounters {
    /// Pieces started (one modal start `V^-1 (y - y_p)` each, `O(n r)`).
    pub pieces: u64,
    /// Root-search probes (one search step each: the sums of the sites due, `super::exact`'s
    /// `search` module).
    pub probes: u64,
    /// Site sums evaluated by the probes (`O(r)` each): every site at a piece's first probe,
    /// then only those whose proven root-free step runs out (at most `N` per probe).
    pub site_probes: u64,
    /// Piece state-transition matrices multiplied into the accumulated STM (`O(n^2 r + n^3)`).
    pub stm_products: u64,
    /// Of [`SearchCounters::pieces`], those in contact (any face engaged).
    pub engaged_pieces: u64,
    /// Of [`SearchCounters::probes`], those of the engaged pieces: a contact piece takes about
    /// twice the probes of a free-flight one (9.0 against 5.0 on the period-one orbit at 6.505,
    /// `tests/integrate/search_counters.rs`; where they go: `docs/performance.md`, fifth session).
    pub engaged_probes: u64,
    /// Switches taken by a transition product without forming the state
    /// ([`ExactIntegrator::with_switch_states`], `products`).
    pub product_switches: u64,
    /// Transition products built (each `O((2n)^3)`), those that failed or did not fit under the
    /// bound after all included: a transition is built at most once while it is not retired.
    pub products_built: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The decision on the slot arrays is [`RootFinder`]'s on the same switch functions as
    /// `Option` slots: random slot sets (absent slots, infinite and equal safe steps, several
    /// landings, ties) at random `s`, `s_end`, 20000 cases.
    #[test]
    fn the_slot_arrays_decide_as_the_root_finder() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let finder = RootFinder {
            h_min: 1e-12,
            h_max: f64::INFINITY,
            max_steps: 10,
        };
        let pick = |r: u64| [0.5, 1.0, 1.0, 0.25, 2.0, f64::INFINITY, 1e-13, 3.0][(r % 8) as usize];
        let key = |d: Decision<u8>| match d {
            Decision::Done(Found::Root { s, target }) => (0, s, target),
            Decision::Done(Found::End) => (1, 0.0, 0),
            Decision::Done(Found::StepLimit { s }) => (2, s, 0),
            Decision::Advance(h) => (3, h, 0),
        };
        for _ in 0..20000 {
            let n = 2 * (1 + (next() % 6) as usize);
            let mut slots = Slots::new(n);
            let mut opt: Vec<Option<Switch<u8>>> = vec![None; n];
            for (i, o) in opt.iter_mut().enumerate() {
                let r = next();
                if r % 4 == 0 {
                    continue;
                }
                let safe = pick(r >> 3);
                let land = (r % 3 == 0).then(|| pick(r >> 11));
                slots.present |= 1 << i;
                slots.safe[i] = safe;
                if let Some(u) = land {
                    slots.landing |= 1 << i;
                    slots.land[i] = u;
                }
                *o = Some(Switch {
                    g: 0.0,
                    d: 0.0,
                    safe,
                    land,
                    target: i as u8,
                });
            }
            let s = pick(next()) % 1.5;
            let s_end = s + pick(next()).min(4.0);
            let a = key(finder.decide(&opt, s, s_end));
            let b = key(slots.decide(&finder, s, s_end));
            assert_eq!(a.0, b.0, "{opt:?} s {s} s_end {s_end}");
            assert_eq!(a.1.to_bits(), b.1.to_bits(), "{opt:?} s {s} s_end {s_end}");
            assert_eq!(a.2, b.2, "{opt:?} s {s} s_end {s_end}");
        }
    }
}
