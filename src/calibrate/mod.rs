//! Identification of the paper's unprinted beam configuration from its published bifurcation
//! fingerprint (model updating against measurements; see `docs/reproduction.md`).
//!
//! The paper prints Table 1 but not where the force acts, where exactly the contact node is
//! ("near the other end"), nor how omega0 is defined beyond "the fundamental eigenfrequency".
//! Each candidate configuration is scored on the computable facts of Section 6.1:
//!
//! | item | paper | tolerance (why) |
//! |---|---|---|
//! | `v_6505`: impact velocity of the stable period-one orbit at omega = 6.505 | ~42 | 2 (read off Figs. 2a and 3, "v ~ 42", about 5 %) |
//! | `omega_12`: omega of the 1 -> 2 impacts change on that branch | 6.508 | 0.065 (1 % of omega: the modelling uncertainty of a 4-element beam and of Table 1's rounded values; printed to 3 decimals) |
//! | `omega_loss`: omega where the period-one branch loses stability | 6.5131 | 0.065 (as above) |
//! | `fold_gap`: `omega_loss - omega_12` | 0.0051 | 0.002 (the structure: the fold follows the change closely) |
//! | `kind`: the loss is a cyclic fold (real multiplier through +1) | cyclic fold | a mismatch counts 3 |
//! | `lyapunov_6515`: largest Lyapunov exponent of the map at 6.515 from the last stable branch point | > 0 ("chaotic motion is prevalent at 6.515") | a non-positive or missing exponent counts 3 (the sign is the observable; its size depends on the run length, see `tests/orbits/lyapunov.rs`) |
//!
//! The windows of Fig. 2b, the period-three pair and the period-seven orbit form a second
//! stage ([`windows`]), evaluated by `scene::calibrate` on the best candidates only (it needs a
//! brute-force sweep each).
//!
//! Distance = sqrt(sum ((ours - paper) / tol)^2); a missing item (no stable period-one orbit at
//! 6.505, no change or no loss in the scan range) counts 10, more than any near miss. No item is
//! fitted by a parameter that exists only to fit it: the candidates are placements, the
//! omega0 definition and whether the contact spring carries the Rayleigh damping `c_k k_c`
//! (`contact.damping`), all physical alternatives the paper leaves open; a refinement in the force
//! position (a continuous unknown of the experiment) fits one item (`omega_12`) and leaves the
//! others as predictions.

pub mod shard;
pub mod windows;

use crate::continuation::{continue_branch, BifurcationKind, ContinuationSettings, Param};
use crate::integrate::State;
use crate::model::ModelConfig;
use crate::orbit::{solve, transient_guess, NewtonSettings};
use crate::poincare::{largest_lyapunov, PoincareMap, SectionKind};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// How omega0 (the time scale) is defined: the model's [`crate::model::Omega0`]; a study
/// uses [`Omega0::FeFundamental`] (46.1896 rad/s) and [`Omega0::EquivalentSdof`]
/// (`sqrt(k1 / m)` with `k1 = F / (beta X0) = 939.34 N/m`, 47.07 rad/s).
pub use crate::model::Omega0;

/// One candidate configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// Contact node.
    pub contact_node: usize,
    /// Force position along the beam, m.
    pub force_position_m: f64,
    /// omega0 definition.
    pub omega0: Omega0,
    /// Whether the engaged contact spring carries the stiffness-proportional damper `c_k k_c`
    /// (`contact.damping`; default false, undamped contact).
    #[serde(default)]
    pub contact_damping: bool,
}

impl Candidate {
    /// `base` with this candidate's contact node, contact dashpot, force position and omega0.
    pub fn model(&self, base: &ModelConfig) -> ModelConfig {
        let mut cfg = base.clone();
        cfg.contact.node = self.contact_node;
        cfg.contact.damping = self.contact_damping;
        cfg.force.place_at(self.force_position_m);
        cfg.beam.omega0 = self.omega0;
        cfg
    }
}

/// The fingerprint of one candidate.
#[derive(Debug, Clone, Serialize)]
pub struct Fingerprint {
    /// The candidate.
    pub candidate: Candidate,
    /// omega0 used, rad/s.
    pub omega0_rad_s: f64,
    /// Impact velocity of the period-one orbit at omega = 6.505 (if stable and period one).
    pub v_6505: Option<f64>,
    /// omega of the first 1 -> 2 impacts change on the period-one branch.
    pub omega_12: Option<f64>,
    /// omega of the first loss of stability on the branch after `omega_12`.
    pub omega_loss: Option<f64>,
    /// Kind of that loss.
    pub loss_kind: Option<BifurcationKind>,
    /// Largest Lyapunov exponent of the stroboscopic map at omega = 6.515 (per forcing
    /// period), started on the last stable branch point below 6.515: positive = chaos.
    pub lyapunov_6515: Option<f64>,
    /// Distance to the paper (see the module docs).
    pub distance: f64,
    /// Why an item is missing, if one is.
    pub note: Option<String>,
}

/// The paper's values.
pub const PAPER: (f64, f64, f64) = (42.0, 6.508, 6.5131);

/// Where the paper finds chaos just above the fold (Section 6.1, Figs. 5b, 6).
pub const CHAOS_OMEGA: f64 = 6.515;

fn distance(f: &Fingerprint) -> f64 {
    let (pv, p12, pfold) = PAPER;
    let mut d2 = 0.0;
    let mut term = |x: Option<f64>, paper: f64, tol: f64| {
        d2 += match x {
            Some(v) => ((v - paper) / tol).powi(2),
            None => 100.0,
        }
    };
    term(f.v_6505, pv, 2.0);
    term(f.omega_12, p12, 0.065);
    term(f.omega_loss, pfold, 0.065);
    term(
        f.omega_12.zip(f.omega_loss).map(|(a, b)| b - a),
        pfold - p12,
        0.002,
    );
    d2 += match f.loss_kind {
        Some(BifurcationKind::CyclicFold) => 0.0,
        Some(_) => 9.0,
        None => 100.0,
    };
    d2 += match f.lyapunov_6515 {
        Some(l) if l > 0.0 => 0.0,
        _ => 9.0,
    };
    d2.sqrt()
}

/// Evaluate one candidate: the period-one orbit at 6.505, and the period-one branch continued
/// on Sigma_t by pseudo-arclength from `scan.0` to `scan.1` (dimensionless omega). `v(6.505)` is
/// the orbit at 6.505 by Newton from the nearest stable one-impact branch point; only when the
/// branch gives none, the orbit Newton finds from a 600-period transient from rest.
pub fn evaluate(base: &ModelConfig, c: Candidate, scan: (f64, f64)) -> Fingerprint {
    let cfg = c.model(base);
    let mut f = Fingerprint {
        candidate: c,
        omega0_rad_s: f64::NAN,
        v_6505: None,
        omega_12: None,
        omega_loss: None,
        loss_kind: None,
        lyapunov_6515: None,
        distance: f64::INFINITY,
        note: None,
    };
    let Ok(sys) = cfg.build() else {
        f.note = Some("model does not build".into());
        return f;
    };
    f.omega0_rad_s = sys.omega0;
    let newton = NewtonSettings::default();
    // v(6.505) from a 600-period transient from rest and Newton: only the fallback of the
    // branch's value below (taken when the branch gives none), so computed only then (what a
    // task does not need is not computed; the fingerprints are those of computing it first).
    let transient_v = || -> Option<f64> {
        let mut map = PoincareMap::new(&sys, 6.505, SectionKind::Stroboscopic).ok()?;
        let g = transient_guess(&mut map, &State::at_rest(&sys), 600).ok()?;
        let (o, _) = solve(&mut map, &g, 1, &newton).ok()?;
        (o.stable() && o.impacts() == 1)
            .then(|| o.section_velocities.first().copied())
            .flatten()
    };
    let start = (|| {
        let mut map = PoincareMap::new(&sys, scan.0, SectionKind::Stroboscopic).ok()?;
        let g = transient_guess(&mut map, &State::at_rest(&sys), 600).ok()?;
        let (o, _) = solve(&mut map, &g, 1, &newton).ok()?;
        (o.stable() && o.impacts() == 1).then_some(o.start)
    })();
    let Some(start) = start else {
        f.v_6505 = transient_v();
        f.note = Some(format!(
            "no stable period-one orbit with one impact at omega = {} from rest",
            scan.0
        ));
        f.distance = distance(&f);
        return f;
    };
    let mut s = ContinuationSettings::new(
        Param::Omega,
        scan.0,
        scan.1,
        0.004,
        SectionKind::Stroboscopic,
    );
    s.arclength = true;
    s.max_points = 2000;
    // Unguarded, as the fingerprint was defined (docs/calibration-run.txt): at this step the
    // branch guard stops 1.5e-4 before the default's cyclic fold (a secant turn > 90 degrees in
    // the tight S between the 1 -> 2 impact change and the fold, docs/continuation.md), where
    // the unguarded arclength passes the fold and locates it.
    s.guard.enabled = false;
    let mut from_branch = false;
    match continue_branch(&cfg, scan.0, &start, &s) {
        Ok(b) => {
            // The velocity at 6.505 on the branch (the transient from rest may reach another
            // attractor): the orbit at 6.505 by Newton from the stable one-impact branch point
            // nearest to it, kept if it is stable with one impact. (Until 2026-12-15 this was a
            // linear interpolation between two consecutive stable one-impact points around
            // 6.505, which depended on where the step control put the points: with the
            // corrector-jump rule the default's branch steps from 6.504205, one impact, to
            // 6.510218, two, and no such pair existed; docs/reproduction.md.)
            if let Some((_, g)) = b
                .points
                .iter()
                .filter(|p| p.stable && p.impacts == 1)
                .filter_map(|p| p.start.as_ref().map(|g| (p.param, g)))
                .min_by(|x, y| (x.0 - 6.505).abs().total_cmp(&(y.0 - 6.505).abs()))
            {
                if let Ok(mut map) = PoincareMap::new(&sys, 6.505, SectionKind::Stroboscopic) {
                    if let Ok((o, _)) = solve(&mut map, g, 1, &newton) {
                        if o.stable() && o.impacts() == 1 {
                            f.v_6505 = o.section_velocities.first().copied();
                            from_branch = true;
                        }
                    }
                }
            }
            let change = b.bifurcations.iter().find(|x| {
                x.kind == BifurcationKind::ImpactCountChange && x.impacts == Some((1, 2))
            });
            f.omega_12 = change.map(|x| x.param);
            let after = change.map(|x| x.param).unwrap_or(scan.0);
            let loss = b.bifurcations.iter().find(|x| {
                x.param >= after
                    && matches!(
                        x.kind,
                        BifurcationKind::CyclicFold
                            | BifurcationKind::Flip
                            | BifurcationKind::NeimarkSacker
                            | BifurcationKind::SymmetryBreaking
                    )
            });
            f.omega_loss = loss.map(|x| x.param);
            f.loss_kind = loss.map(|x| x.kind);
            f.lyapunov_6515 = b
                .points
                .iter()
                .filter(|p| p.stable && p.param <= CHAOS_OMEGA && p.start.is_some())
                .max_by(|x, y| x.param.total_cmp(&y.param))
                .and_then(|p| {
                    let mut map =
                        PoincareMap::new(&sys, CHAOS_OMEGA, SectionKind::Stroboscopic).ok()?;
                    let st = p.start.as_ref()?;
                    largest_lyapunov(&mut map, st, 300, 2000).ok()
                })
                .map(|l| l.exponent);
            if change.is_none() {
                f.note = Some("no 1 -> 2 impact change in the scan range".into());
            }
        }
        Err(e) => f.note = Some(e.to_string()),
    }
    if !from_branch {
        f.v_6505 = transient_v();
    }
    f.distance = distance(&f);
    f
}

/// The candidate set: the product of the contact nodes, the force positions (every node and
/// every element midpoint, or the given positions), both omega0 definitions and the contact
/// damping switches `contact_damping` (each distinct value once, in the order given; `[false]`
/// is the undamped contact alone).
pub fn candidates(
    base: &ModelConfig,
    contact_nodes: &[usize],
    positions: Option<&[f64]>,
    contact_damping: &[bool],
) -> Vec<Candidate> {
    let n = base.beam.elements;
    let l = base.beam.length / n as f64;
    let mut pos: Vec<f64> = match positions {
        Some(p) => p.to_vec(),
        None => (1..=2 * n).map(|k| k as f64 * 0.5 * l).collect(),
    };
    pos.retain(|p| *p <= base.beam.length + 1e-12 && *p >= 0.0);
    let mut damping: Vec<bool> = Vec::new();
    for &d in contact_damping {
        if !damping.contains(&d) {
            damping.push(d);
        }
    }
    let mut out = Vec::new();
    for &c in contact_nodes {
        for &p in &pos {
            for o in [Omega0::FeFundamental, Omega0::EquivalentSdof] {
                for &d in &damping {
                    out.push(Candidate {
                        contact_node: c,
                        force_position_m: p.min(base.beam.length),
                        omega0: o,
                        contact_damping: d,
                    });
                }
            }
        }
    }
    out
}

/// Evaluate all candidates in parallel (rayon), sorted by distance; `progress` is called after
/// each candidate with (done, total).
pub fn study(
    base: &ModelConfig,
    cands: &[Candidate],
    scan: (f64, f64),
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Vec<Fingerprint> {
    let done = std::sync::atomic::AtomicUsize::new(0);
    let mut out: Vec<Fingerprint> = cands
        .par_iter()
        .map(|&c| {
            crate::cancel::point();
            let f = evaluate(base, c, scan);
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(k, cands.len());
            f
        })
        .collect();
    out.sort_by(|a, b| a.distance.total_cmp(&b.distance));
    out
}
