//! The switch search's probe of the exact integrator: each site's displacement, velocity,
//! curvature bound and scale at a local time of the piece (from its own modal terms, the load's
//! phase once per probe), the switch functions of its watched faces with their safe steps, and
//! the refinement of the limiting one by the split bound. The search itself is the one
//! [`super::super::root::RootFinder`]; the module docs of [`super`] derive the safe step.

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
    /// piece with table `ti`; `ph = e^{i omega (phase0 + s)}` is computed with site 0's terms
    /// (the load's phase in the lane after its last term: one batch of transcendentals, at the
    /// piece's first probe, s = 0, only the load's, `Lanes::eval_probe`) and reused by the other
    /// sites, whose terms follow each in its own lanes. Successive calls within a piece must have
    /// non-decreasing `s`: a term below the drop level is dropped for the rest of the piece
    /// ([`ActiveTerms::accumulate`]).
    #[inline(always)]
    fn probe_site(&mut self, ti: usize, j: usize, phase0: f64, s: f64, ph: &mut C64) -> Probe {
        let tab = &self.tables[ti];
        let n = self.sys.ndof();
        let lw = &mut self.lanes;
        let b = &mut self.sites[j];
        let na = b.terms.n;
        b.terms.arguments(s, lw);
        if j == 0 {
            lw.eval_probe(na, s, Some(self.omega * (phase0 + s)));
            *ph = C64::new(lw.cs[na], lw.sn[na]);
        } else {
            lw.eval_probe(na, s, None);
        }
        let c = self.sys.sites[j].dof;
        let hmag = tab.hmag[j];
        let t = &b.terms;
        let mut acc = Sums {
            x: tab.y_const[c] + (tab.y_harm[c] * *ph).re,
            v: (tab.y_harm[n + c] * *ph).re,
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
    /// refined step passes its global one, and none once the step reaches `s_end`; `probe(j)`
    /// gives site `j`'s probe.
    #[inline(always)]
    fn refine(
        &self,
        st: FaceSet,
        s: f64,
        s_end: f64,
        out: &mut [Option<Switch<u8>>],
        probe: impl Fn(usize) -> Probe,
    ) {
        let mut refined = 0u64;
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
            if refined & (1 << i) != 0 || w.land.is_some() || s + h >= s_end {
                break;
            }
            refined |= 1 << i;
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
        let mut ph = C64::new(0.0, 0.0);
        let p = self.probe_site(ti, 0, phase0, s, &mut ph);
        if !(p.x.is_finite() && p.v.is_finite()) {
            return Err(IntegrateError::NonFinite { tau: tau0 + s });
        }
        let tol_t = f64::EPSILON * (phase0 + s).max(1.0);
        let mut out = [None; 2];
        self.site_slots(st, 0, &p, tol_t, &mut out);
        self.refine(st, s, s_end, &mut out, |_| p);
        Ok(out)
    }

    /// The switch functions at local time `s` of every site into `out` (one slot per face).
    pub(super) fn switches_many(
        &mut self,
        ti: usize,
        (phase0, s, s_end, tau0): (f64, f64, f64, f64),
        out: &mut [Option<Switch<u8>>],
    ) -> Result<(), IntegrateError> {
        let st = self.tables[ti].faces;
        self.count_probe(st);
        let mut ph = C64::new(0.0, 0.0);
        let tol_t = f64::EPSILON * (phase0 + s).max(1.0);
        for j in 0..self.sys.sites.len() {
            let p = self.probe_site(ti, j, phase0, s, &mut ph);
            if !(p.x.is_finite() && p.v.is_finite()) {
                return Err(IntegrateError::NonFinite { tau: tau0 + s });
            }
            self.probes[j] = p;
            self.site_slots(st, j, &p, tol_t, &mut out[2 * j..2 * j + 2]);
        }
        let probes = std::mem::take(&mut self.probes);
        self.refine(st, s, s_end, out, |j| probes[j]);
        self.probes = probes;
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
