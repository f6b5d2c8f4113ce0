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

use super::super::root::{newton_lands, safe_step, Switch};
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
    /// lanes. Successive calls within a piece must have
    /// non-decreasing `s`: a term below the drop level is dropped for the rest of the piece
    /// ([`ActiveTerms::accumulate`]).
    #[inline(always)]
    fn probe_site(
        &mut self,
        ti: usize,
        j: usize,
        phase0: f64,
        s: f64,
        ph: &mut Option<C64>,
    ) -> Probe {
        self.counters.site_probes += 1;
        let tab = &self.tables[ti];
        let n = self.sys.ndof();
        let lw = &mut self.lanes;
        let b = &mut self.sites[j];
        let na = b.terms.n;
        b.terms.arguments(s, lw);
        let ph = match *ph {
            Some(p) => {
                lw.eval_probe(na, s, None);
                p
            }
            None => {
                lw.eval_probe(na, s, Some(self.omega * (phase0 + s)));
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
        let Sums { x, v, curv, scale } = b.terms.accumulate(lw, acc);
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
        // Root tolerance on g: by default the round-off level, a few ulps (16 eps) of the
        // largest term of the sum; looser when set by `with_root_tol`.
        let tol = self.root_tol * (p.scale + self.gap_scale[j]);
        let site = &self.sys.sites[j];
        for ((side, t), slot) in watched(site, j, st, p.x, p.v).into_iter().zip(pair) {
            *slot = t.map(|(g, d, _)| {
                // Landing on a root: `g` at the tolerance, or the Newton step's error bracket
                // below the round-off of the switch's phase.
                let landed = d < 0.0 && (g <= tol || newton_lands(g, d, p.curv, tol_t));
                Switch {
                    g,
                    d,
                    safe: safe_step(g, d, p.curv),
                    land: landed.then(|| g.max(0.0) / -d),
                    target: (2 * j + side.offset()) as u8,
                }
            });
        }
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
            let j = i / 2;
            let p = probe(j);
            let tol = self.root_tol * (p.scale + self.gap_scale[j]);
            // sigma: +1 where g = x - threshold (an engaged positive face, a free negative one).
            let engaged = st.0 & (1 << i) != 0;
            let sigma = if engaged == (i % 2 == 0) { 1.0 } else { -1.0 };
            w.safe = split_safe_step(w.g, w.d, sigma, p.curv, tol, &self.sites[j].terms);
        }
    }

    /// Count a probe.
    #[inline(always)]
    fn count_probe(&mut self, st: FaceSet) {
        self.evaluations += 1;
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
        let p = self.probe_site(ti, 0, phase0, s, &mut None);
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
        out: &mut [Option<Switch<u8>>],
    ) -> Result<(), IntegrateError> {
        let st = self.tables[ti].faces;
        let p = self.probe_site(ti, j, phase0, s, ph);
        if !(p.x.is_finite() && p.v.is_finite()) {
            return Err(IntegrateError::NonFinite { tau: tau0 + s });
        }
        self.probes[j] = p;
        self.site_slots(st, j, &p, tol_t, &mut out[2 * j..2 * j + 2]);
        Ok(())
    }

    /// The switch functions at local time `s` of every site into `out` (one slot per face):
    /// fresh for the sites due, from their remaining proof for the others (module docs).
    pub(super) fn switches_many(
        &mut self,
        ti: usize,
        (phase0, s, s_end, tau0): (f64, f64, f64, f64),
        out: &mut [Option<Switch<u8>>],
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
                    if let Some(w) = out[i].as_mut() {
                        w.safe = self.until[i] - s;
                        w.land = None;
                    }
                }
            }
        }
        let mut refined = 0u64;
        let probes = std::mem::take(&mut self.probes);
        self.refine(st, (s, s_end), out, (fresh, &mut refined), |j| probes[j]);
        self.probes = probes;
        // The step the fresh slots allow; a remaining proof shorter than it is renewed.
        let h = (0..out.len())
            .filter(|i| fresh & (1 << i) != 0)
            .filter_map(|i| out[i].map(|w| w.safe))
            .fold(f64::INFINITY, f64::min);
        let mut more = false;
        for j in 0..nsites {
            if fresh & (0b11 << (2 * j)) == 0 && self.remaining(j, s) < h {
                self.probe_into((ti, j), at, &mut ph, out)?;
                fresh |= 0b11 << (2 * j);
                more = true;
            }
        }
        if more {
            let probes = std::mem::take(&mut self.probes);
            self.refine(st, (s, s_end), out, (fresh, &mut refined), |j| probes[j]);
            self.probes = probes;
        }
        // The fresh slots' proofs; a pending landing makes its site due at the next probe.
        for (i, w) in out.iter().enumerate() {
            if fresh & (1 << i) != 0 {
                self.until[i] = match w {
                    None => f64::INFINITY,
                    Some(w) if w.land.is_some() => f64::NEG_INFINITY,
                    Some(w) => s + w.safe,
                };
            }
        }
        Ok(())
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
}
