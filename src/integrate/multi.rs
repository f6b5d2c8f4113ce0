//! The exact integrator for a rod on several supports ([`Supported`], issue 14): the closed-form
//! pieces of [`super::exact`] with the contact state a [`FaceSet`] (the engaged faces of N
//! sites) instead of the paper's three states.
//!
//! - **Tables.** A state's first-order matrix, particular solution and eigendecomposition are
//!   built on the state's first entry and cached, keyed by the face set (`3^N` states for N
//!   two-sided sites, only the visited ones built). An undamped resonance is therefore found when
//!   the state is first entered (the one-site integrator finds it at construction).
//! - **Switches.** Every face has one threshold: `x_d = +g` (positive face) or `x_d = -g`
//!   (negative face), crossed inwards (engage) or outwards (release). In a state, the watched
//!   thresholds are all faces of all sites, except that a non-overlapping site
//!   ([`crate::model::supports::Site::overlaps`] false) with one face engaged cannot reach its
//!   other face first, which is not watched (as the one-site integrator). The search is the same
//!   [`RootFinder`] with the same safe steps (the split bound per site: each site's contact-dof
//!   sum has its own terms), so the first crossing over all watched faces is found and no
//!   crossing is stepped over.
//! - **Simultaneous crossings.** After the first crossing, every other watched face whose
//!   switch function is at its round-off level (`g <= tol`) and moving across (`g' < 0`) is
//!   switched at the same instant; [`MultiExact::events`] lists all of them (the symmetric
//!   two-span beam hits both supports at once).
//!
//! - **State-transition matrix** (optional, off by default: [`MultiExact::track_stm`]): the
//!   pieces' `Re(V e^{Lambda s} V^-1)` and, at each switch, the one-site saltation per face with
//!   a dashpot (simultaneous switches compose); tested against central differences of the flow
//!   in `tests/supports_stm.rs`.
//!
//! With one two-sided site built by [`Supported::from_system`] every floating-point operation is
//! that of [`super::exact::ExactIntegrator`] with its default bound, so the events and states are
//! bit-identical (`tests/supports_identity.rs`), and so are the STM and the vector field
//! (`tests/supports_stm.rs`).

use super::exact::ROOT_TOL_DEFAULT;
use super::lanes::Lanes;
use super::root::{newton_lands, safe_step, Found, RootFinder, Switch};
use super::tables::{Forced, StateTable};
use super::terms::{split_safe_step, ActiveTerms, Sums};
use super::{check_omega, EventKind, IntegrateError, Time};
use crate::model::supports::{FaceSet, Side, Supported, MAX_SITES};
use crate::model::{ContactState, ModelError, RESONANCE_LIMIT};
use nalgebra::{Complex, DMatrix, DVector};
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};

type C64 = Complex<f64>;

/// Limit on root-search steps within one piece (as [`super::exact`]).
const MAX_STEPS_PER_PIECE: usize = 1_000_000;

/// Slots of the root search: two faces per site.
const SLOTS: usize = 2 * MAX_SITES;

/// Piece state-transition matrices multiplied by every [`MultiExact`] of the process so far
/// (all threads), the multi-site counterpart of [`super::exact::STM_PRODUCTS_TOTAL`]: counted
/// only where an STM is tracked ([`MultiExact::track_stm`]), so a test can prove that a run
/// without Jacobian does no Jacobian work.
pub static MULTI_STM_PRODUCTS_TOTAL: AtomicU64 = AtomicU64::new(0);

/// The integrated state of a [`Supported`] system.
#[derive(Debug, Clone, PartialEq)]
pub struct MultiState {
    /// Current time.
    pub time: Time,
    /// Displacements then velocities (2n), dimensionless.
    pub y: DVector<f64>,
    /// The engaged faces.
    pub faces: FaceSet,
}

impl MultiState {
    /// At rest at tau = 0: `x = v = 0`, the faces engaged at `x = 0` (the preloaded ones).
    pub fn at_rest(sup: &Supported) -> MultiState {
        let n = sup.ndof();
        MultiState {
            time: Time::ZERO,
            y: DVector::zeros(2 * n),
            faces: sup.faces_of(&vec![0.0; n]),
        }
    }

    /// A state from `x`, `v` at `time`; the faces follow from `x`.
    pub fn new(sup: &Supported, time: Time, x: &[f64], v: &[f64]) -> MultiState {
        let n = sup.ndof();
        let mut y = DVector::zeros(2 * n);
        for i in 0..n {
            y[i] = x[i];
            y[n + i] = v[i];
        }
        MultiState {
            time,
            y,
            faces: sup.faces_of(x),
        }
    }
}

/// One face switch.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FaceEvent {
    /// Time of the switch.
    #[serde(skip)]
    pub time: Time,
    /// Dimensionless time tau.
    pub tau: f64,
    /// The site (index into [`Supported::sites`]).
    pub site: usize,
    /// The face.
    pub side: Side,
    /// Engage or release.
    pub kind: EventKind,
    /// The site's displacement at the switch (the threshold `+g` or `-g`).
    pub x: f64,
    /// The site's velocity at the switch.
    pub v: f64,
}

impl FaceEvent {
    /// An impact (engaging) on `side` of `site`: a point of that face's impact section.
    pub fn is_impact_on(&self, site: usize, side: Side) -> bool {
        self.site == site && self.side == side && self.kind == EventKind::Enter
    }
}

/// What one [`MultiExact::step`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MultiStep {
    /// One or more simultaneous face switches ([`MultiExact::events`]); the state is at them.
    Contact,
    /// The requested time was reached exactly.
    Reached,
}

/// A state's cached tables: the eager part, the eigendecomposition, and the per-site rows.
#[derive(Debug, Clone)]
struct Entry {
    table: StateTable,
    /// Per site: the site dof's row of the eigenvectors, `V[d, j]`, of the representatives.
    rows: Vec<Vec<C64>>,
    /// Per site: `|Y_d|`, the harmonic amplitude at the site's dof.
    hmag: Vec<f64>,
}

/// Per site: the search buffers of the current piece (those of [`super::exact`], per site).
#[derive(Debug, Clone)]
struct SiteBuf {
    w: Vec<C64>,
    wmag: Vec<f64>,
    terms: ActiveTerms,
}

/// The site values of a probe.
#[derive(Debug, Clone, Copy, Default)]
struct Probe {
    x: f64,
    v: f64,
    curv: f64,
    scale: f64,
}

/// The exact integrator of a [`Supported`] system at one forcing frequency.
#[derive(Debug, Clone)]
pub struct MultiExact {
    sup: Supported,
    omega: f64,
    t_period: f64,
    tables: HashMap<FaceSet, Entry>,
    z: Vec<C64>,
    /// Real and imaginary parts of `z` as the modal start computes them (and of the terms at a
    /// piece end), as in [`super::exact`].
    zr: Vec<f64>,
    zi: Vec<f64>,
    sites: Vec<SiteBuf>,
    probes: Vec<Probe>,
    yp: DVector<f64>,
    r: DVector<f64>,
    root_tol: f64,
    events: Vec<FaceEvent>,
    /// The accumulated state-transition matrix `d y(now) / d y(start)` when tracking is on.
    stm: Option<DMatrix<f64>>,
    stm_piece: DMatrix<f64>,
    stm_tmp: DMatrix<f64>,
    /// The batched transcendentals of a probe and of a piece end ([`super::lanes`]).
    lanes: Lanes,
    /// Per site and side (`[pos, neg]`): `c_f M^-1 e_d` (n), the velocity rows of the face's
    /// saltation term, for a face with a dashpot; `None` for an elastic face (no jump).
    saltation: Vec<[Option<DVector<f64>>; 2]>,
    /// `M^-1 force_sin` in the velocity rows (2n): the sine part of the load in the vector
    /// field; `None` without phased loads.
    b_sin: Option<DVector<f64>>,
    /// Root-search probes so far (diagnostics).
    pub evaluations: u64,
    /// Piece STMs multiplied into the accumulated one so far (zero unless tracking is on).
    pub stm_products: u64,
}

impl MultiExact {
    /// Prepare the integrator of `sup` at `omega`; state tables are built on first entry.
    ///
    /// # Errors
    /// [`IntegrateError::InvalidParameter`] for a bad omega; [`IntegrateError::Model`] for bad
    /// sites ([`Supported::check`]).
    pub fn new(sup: &Supported, omega: f64) -> Result<MultiExact, IntegrateError> {
        check_omega(omega)?;
        sup.check()?;
        let rmax = 2 * sup.ndof();
        let buf = SiteBuf {
            w: vec![C64::new(0.0, 0.0); rmax],
            wmag: vec![0.0; rmax],
            terms: ActiveTerms::new(rmax),
        };
        let n = sup.ndof();
        let lu = sup.sys.mass.clone().lu();
        let singular = || ModelError::Linalg("mass matrix is singular".into());
        let mut saltation = Vec::with_capacity(sup.sites.len());
        for site in &sup.sites {
            let mut pair = [None, None];
            for side in [Side::Pos, Side::Neg] {
                let Some(f) = site.face(side) else { continue };
                if f.damping != 0.0 {
                    // The operations of the one-site `ExactIntegrator::new`: M^-1 (c_d e_d).
                    let mut e = DVector::zeros(n);
                    e[site.dof] = f.damping;
                    pair[side.offset()] = Some(lu.solve(&e).ok_or_else(singular)?);
                }
            }
            saltation.push(pair);
        }
        let b_sin = if sup.force_sin.iter().any(|f| *f != 0.0) {
            let m = lu.solve(&sup.force_sin).ok_or_else(singular)?;
            let mut b = DVector::zeros(2 * n);
            b.rows_mut(n, n).copy_from(&m);
            Some(b)
        } else {
            None
        };
        Ok(MultiExact {
            sup: sup.clone(),
            omega,
            t_period: std::f64::consts::TAU / omega,
            tables: HashMap::new(),
            z: vec![C64::new(0.0, 0.0); rmax],
            zr: vec![0.0; rmax],
            zi: vec![0.0; rmax],
            sites: vec![buf; sup.sites.len()],
            probes: vec![Probe::default(); sup.sites.len()],
            yp: DVector::zeros(rmax),
            r: DVector::zeros(rmax),
            root_tol: ROOT_TOL_DEFAULT,
            events: Vec::new(),
            stm: None,
            stm_piece: DMatrix::zeros(rmax, rmax),
            stm_tmp: DMatrix::zeros(rmax, rmax),
            lanes: Lanes::new(rmax + 1),
            saltation,
            b_sin,
            evaluations: 0,
            stm_products: 0,
        })
    }

    /// The system integrated.
    pub fn system(&self) -> &Supported {
        &self.sup
    }

    /// The forcing frequency.
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// The forcing period `2 pi / omega`.
    pub fn period(&self) -> f64 {
        self.t_period
    }

    /// The switches of the last [`MultiStep::Contact`], in the order applied (the first
    /// crossing first, then the simultaneous ones by site and side).
    pub fn events(&self) -> &[FaceEvent] {
        &self.events
    }

    /// How many states have been entered (and so had their tables built).
    pub fn decomposed_states(&self) -> usize {
        self.tables.len()
    }

    /// The table of state `s` (first-order matrix, particular solution, eigendecomposition),
    /// built on first use and cached (the series of a piece, [`crate::wear::multi`]).
    ///
    /// # Errors
    /// [`IntegrateError::Model`] when the state cannot be prepared (undamped resonance of `s`,
    /// failed decomposition).
    pub fn table(&mut self, s: FaceSet) -> Result<&StateTable, IntegrateError> {
        self.ensure(s)?;
        Ok(&self.tables[&s].table)
    }

    /// Start (or stop) accumulating the state-transition matrix `Phi = d y(now) / d y(start)`
    /// over the following steps; starting resets it to the identity. Off by default: no
    /// Jacobian work is done unless asked ([`MultiExact::stm_products`],
    /// [`MULTI_STM_PRODUCTS_TOTAL`]).
    ///
    /// Within a piece `Phi(s) = Re(V e^{Lambda s} V^-1)` (the piece's closed form). At a switch
    /// of face `f` (site dof `d`, dashpot `c_f`) `Phi` is multiplied by the saltation matrix
    /// `S = I + (f+ - f-) n^T / (n^T f-)` with `n = (e_d, 0)`, `n^T f- = v_d`, the one-site rule
    /// of [`super::exact::ExactIntegrator::track_stm`] per face: the face's elastic force
    /// vanishes on its threshold, so an elastic face (`c_f = 0`) has `S = I` (nothing is
    /// computed); a dashpot face's force jumps by `-+ c_f v_d e_d` (engaging / releasing), so
    /// `S = I -+ c_f (0, M^-1 e_d) (e_d, 0)^T`. Simultaneous switches compose: the rank-one terms
    /// have zero displacement rows, so the product of the faces' `S` is `I` plus the sum of their
    /// terms, whatever the order. The jump is applied at every switch, the last one included
    /// (`Phi` is the Jacobian of the state just after it), as in the one-site integrator.
    pub fn track_stm(&mut self, on: bool) {
        if on {
            let n2 = 2 * self.sup.ndof();
            let mut m = self.stm.take().unwrap_or_else(|| DMatrix::zeros(n2, n2));
            m.fill_with_identity();
            self.stm = Some(m);
        } else {
            self.stm = None;
        }
    }

    /// The accumulated state-transition matrix, if tracking is on.
    pub fn stm(&self) -> Option<&DMatrix<f64>> {
        self.stm.as_ref()
    }

    /// The vector field at `state` (eq. 1 in first order, with the faces' forces):
    /// `y' = A_s y + g_s + b cos(omega tau) + b_sin sin(omega tau)`, `b = M^-1 (force +
    /// omega^2 base)` and `b_sin = M^-1 force_sin` in the velocity rows. Without phased loads the
    /// operations of the one-site `ExactIntegrator::vector_field`.
    ///
    /// # Errors
    /// As [`MultiExact::table`] for the state's faces.
    pub fn vector_field(&mut self, state: &MultiState) -> Result<DVector<f64>, IntegrateError> {
        self.ensure(state.faces)?;
        let tab = &self.tables[&state.faces].table;
        let ph = self.omega * state.time.phase;
        let mut f = &tab.a * &state.y + &tab.g + &tab.b * ph.cos();
        if let Some(bs) = &self.b_sin {
            f += bs * ph.sin();
        }
        Ok(f)
    }

    /// Multiply the accumulated STM by the piece's `Phi(s) = Re(V e^{Lambda s} V^-1)` (the
    /// operations of the one-site integrator).
    fn accumulate_stm(&mut self, st: FaceSet, s: f64) {
        let Some(acc) = self.stm.as_mut() else { return };
        self.stm_products += 1;
        MULTI_STM_PRODUCTS_TOTAL.fetch_add(1, Ordering::Relaxed);
        let tab = &self.tables[&st].table;
        let n2 = acc.nrows();
        self.stm_piece.fill(0.0);
        self.lanes.modal(&tab.lambda, s);
        for k in 0..tab.lambda.len() {
            let e = self.lanes.term(k) * tab.weight[k];
            for j in 0..n2 {
                let rj = tab.vinv[(k, j)] * e;
                for i in 0..n2 {
                    self.stm_piece[(i, j)] += (tab.vcols[(i, k)] * rj).re;
                }
            }
        }
        self.stm_piece.mul_to(acc, &mut self.stm_tmp);
        std::mem::swap(acc, &mut self.stm_tmp);
    }

    /// Build (once) the tables of state `s`.
    fn ensure(&mut self, s: FaceSet) -> Result<(), IntegrateError> {
        if self.tables.contains_key(&s) {
            return Ok(());
        }
        let f = forced(&self.sup, s, self.omega)?;
        // The eigendecomposition of the one-site tables; its `ContactState` only labels errors.
        let label = s.one_site().unwrap_or(ContactState::Free);
        let table = StateTable::new(&self.sup.sys, label, &f)?;
        let rows = self
            .sup
            .sites
            .iter()
            .map(|site| {
                (0..table.lambda.len())
                    .map(|k| table.vcols[(site.dof, k)])
                    .collect()
            })
            .collect();
        let hmag = self
            .sup
            .sites
            .iter()
            .map(|site| table.y_harm[site.dof].norm())
            .collect();
        self.tables.insert(s, Entry { table, rows, hmag });
        Ok(())
    }

    /// Start a piece: modal coordinates and each site's weights.
    fn start_piece(&mut self, state: &MultiState) {
        let e = &self.tables[&state.faces];
        let tab = &e.table;
        tab.particular(self.omega * state.time.phase, &mut self.yp);
        self.r.copy_from(&state.y);
        self.r -= &self.yp;
        let rcount = tab.lambda.len();
        // z = V^-1 r for all terms at once, each sum in index order (`lanes::modal_start`).
        tab.modal_coordinates(self.r.as_slice(), &mut self.zr, &mut self.zi, &mut self.z);
        for k in 0..rcount {
            let acc = self.z[k];
            for (j, b) in self.sites.iter_mut().enumerate() {
                b.w[k] = e.rows[j][k] * acc * tab.weight[k];
                // As the one-site `start_piece`: sqrt(re^2 + im^2), not `hypot`.
                b.wmag[k] = b.w[k].norm_sqr().sqrt();
            }
        }
        for b in &mut self.sites {
            b.terms.start(
                &tab.fast_first,
                &tab.lambda,
                &tab.lambda_abs2,
                &b.w,
                &b.wmag,
            );
        }
    }

    /// Every site's displacement, velocity, curvature bound and scale at local time `s`
    /// (into `self.probes`), the one-site probe of [`super::exact`] per site.
    fn probe(&mut self, st: FaceSet, phase0: f64, s: f64) {
        self.evaluations += 1;
        let e = &self.tables[&st];
        let tab = &e.table;
        let n = self.sup.ndof();
        // The load's phase and each site's active terms by the batched transcendentals of the
        // one-site probe (`super::lanes`), lane for lane the same values.
        let lw = &mut self.lanes;
        lw.a[0] = 0.0;
        lw.b[0] = self.omega * (phase0 + s);
        lw.eval_one(0);
        let ph = C64::new(lw.cs[0], lw.sn[0]);
        for (j, b) in self.sites.iter_mut().enumerate() {
            let c = self.sup.sites[j].dof;
            let hx = tab.y_harm[c] * ph;
            let hv = tab.y_harm[n + c] * ph;
            let hmag = e.hmag[j];
            let acc = Sums {
                x: tab.y_const[c] + hx.re,
                v: hv.re,
                curv: self.omega * self.omega * hmag + b.terms.dropped_curv,
                scale: tab.y_const[c].abs() + hmag + b.terms.dropped_x,
            };
            b.terms.arguments(s, lw);
            lw.eval_probe(b.terms.n, s, None);
            let Sums { x, v, curv, scale } = b.terms.accumulate(lw, acc);
            self.probes[j] = Probe { x, v, curv, scale };
        }
    }

    /// Full state at local time `s` of the current piece.
    fn eval_state(&mut self, st: FaceSet, phase0: f64, s: f64, out: &mut DVector<f64>) {
        let tab = &self.tables[&st].table;
        tab.particular(self.omega * (phase0 + s), out);
        // out += sum_k Re(V[., k] t_k), k in order (`lanes::modal_sum`).
        let (z, zr, zi) = (&self.z, &mut self.zr, &mut self.zi);
        tab.add_modal(&mut self.lanes, z, s, zr, zi, out.as_mut_slice());
    }

    /// Advance `state` towards `until`: stop at the first face switch (with the simultaneous
    /// ones, [`MultiExact::events`]) or at `until`.
    ///
    /// # Errors
    /// [`IntegrateError::NonFinite`], [`IntegrateError::StepLimit`], or
    /// [`IntegrateError::Model`] when a newly entered state cannot be prepared (undamped
    /// resonance, failed decomposition).
    pub fn step(
        &mut self,
        state: &mut MultiState,
        until: Time,
    ) -> Result<MultiStep, IntegrateError> {
        self.events.clear();
        let s_end = state.time.until(until, self.t_period);
        if s_end <= 0.0 {
            return Ok(MultiStep::Reached);
        }
        self.ensure(state.faces)?;
        self.start_piece(state);
        let st = state.faces;
        let phase0 = state.time.phase;
        let h_min = 8.0 * f64::EPSILON * (1.0 + state.time.tau(self.t_period).abs());
        let finder = RootFinder {
            h_min,
            h_max: f64::INFINITY,
            max_steps: MAX_STEPS_PER_PIECE,
        };
        let tau0 = state.time.tau(self.t_period);
        let found = finder.first_root(0.0, s_end, |s| {
            self.probe(st, phase0, s);
            let mut sw: [Option<Switch<(usize, Side)>>; SLOTS] = [None; SLOTS];
            let mut sigmas = [0.0; SLOTS];
            let tol_t = f64::EPSILON * (phase0 + s).max(1.0);
            for (j, site) in self.sup.sites.iter().enumerate() {
                let p = self.probes[j];
                if !(p.x.is_finite() && p.v.is_finite()) {
                    return Err(IntegrateError::NonFinite { tau: tau0 + s });
                }
                let tol = self.root_tol * (p.scale + site.gap_scale());
                for (side, t) in watched(site, j, st, p.x, p.v) {
                    let Some((g, d, sigma)) = t else { continue };
                    let landed = d < 0.0 && (g <= tol || newton_lands(g, d, p.curv, tol_t));
                    let slot = 2 * j + side.offset();
                    sigmas[slot] = sigma;
                    sw[slot] = Some(Switch {
                        g,
                        d,
                        safe: safe_step(g, d, p.curv),
                        land: landed.then(|| g.max(0.0) / -d),
                        target: (j, side),
                    });
                }
            }
            let mut refined = [false; SLOTS];
            loop {
                let lim = (0..SLOTS)
                    .filter_map(|i| sw[i].map(|w| (i, w.safe)))
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                let Some((i, h)) = lim else { break };
                let Some(w) = sw[i].as_mut() else { break };
                if refined[i] || w.land.is_some() || s + h >= s_end {
                    break;
                }
                refined[i] = true;
                let j = i / 2;
                let (p, b) = (self.probes[j], &self.sites[j]);
                let tol = self.root_tol * (p.scale + self.sup.sites[j].gap_scale());
                w.safe = split_safe_step(w.g, w.d, sigmas[i], p.curv, tol, &b.terms);
            }
            Ok(sw)
        })?;
        match found {
            Found::Root { s: se, target } => {
                self.apply_switch(state, st, target, phase0, se);
                Ok(MultiStep::Contact)
            }
            Found::End => {
                let mut y = std::mem::replace(&mut self.r, DVector::zeros(0));
                self.eval_state(st, phase0, s_end, &mut y);
                state.y.copy_from(&y);
                self.r = y;
                state.time = until;
                self.accumulate_stm(st, s_end);
                Ok(MultiStep::Reached)
            }
            Found::StepLimit { .. } => Err(IntegrateError::StepLimit {
                tau: tau0,
                steps: MAX_STEPS_PER_PIECE,
            }),
        }
    }

    fn apply_switch(
        &mut self,
        state: &mut MultiState,
        from: FaceSet,
        (site, side): (usize, Side),
        phase0: f64,
        se: f64,
    ) {
        let mut y = std::mem::replace(&mut self.r, DVector::zeros(0));
        self.eval_state(from, phase0, se, &mut y);
        state.y.copy_from(&y);
        self.r = y;
        self.accumulate_stm(from, se);
        state.time = state.time.add(se, self.t_period);
        let n = self.sup.ndof();
        let mut to = from;
        let mut switch = |state: &mut MultiState, to: &mut FaceSet, j: usize, side: Side| {
            let s = &self.sup.sites[j];
            let gap = s.face(side).expect("a watched face exists").gap;
            // Pin the dof on the threshold (a round-off change) so the new piece starts at g = 0.
            let thr = match side {
                Side::Pos => gap,
                Side::Neg => -gap,
            };
            state.y[s.dof] = thr;
            let kind = if to.engaged(j, side) {
                EventKind::Leave
            } else {
                EventKind::Enter
            };
            if let (Some(acc), Some(m)) = (self.stm.as_mut(), &self.saltation[j][side.offset()]) {
                // Engaging: S = I - c_f (0, M^-1 e_d) e_d^T; releasing: the opposite sign.
                let sign = if kind == EventKind::Leave { 1.0 } else { -1.0 };
                for col in 0..2 * n {
                    let pc = sign * acc[(s.dof, col)];
                    for i in 0..n {
                        acc[(n + i, col)] += m[i] * pc;
                    }
                }
            }
            *to = to.toggled(j, side);
            self.events.push(FaceEvent {
                time: state.time,
                tau: state.time.tau(self.t_period),
                site: j,
                side,
                kind,
                x: thr,
                v: state.y[n + s.dof],
            });
        };
        switch(state, &mut to, site, side);
        // Simultaneous crossings: the other watched faces at their round-off level, moving
        // across, switch at the same instant.
        for (j, s) in self.sup.sites.iter().enumerate() {
            let (x, v) = (state.y[s.dof], state.y[n + s.dof]);
            let tol = self.root_tol * (self.probes[j].scale + s.gap_scale());
            for (sd, t) in watched(s, j, from, x, v) {
                let Some((g, d, _)) = t else { continue };
                if (j, sd) != (site, side) && g <= tol && d < 0.0 {
                    switch(state, &mut to, j, sd);
                }
            }
        }
        state.faces = to;
    }
}

/// The thresholds of site `j` watched in state `st` at the site's `x`, `v`: per side
/// `(g, g', sigma)` with `g = sigma x + const >= 0` on the current side, `None` when the face
/// is absent or cannot be reached first (module docs).
fn watched(
    site: &crate::model::supports::Site,
    j: usize,
    st: FaceSet,
    x: f64,
    v: f64,
) -> [(Side, Option<(f64, f64, f64)>); 2] {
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

/// The eager tables of state `s` (first-order matrix, loads, particular solution), the
/// operations of the one-site `Forced::forced` with the face set's matrices and the complex
/// load; fails at an undamped resonance of `s`.
fn forced(sup: &Supported, s: FaceSet, omega: f64) -> Result<Forced, ModelError> {
    let sys = &sup.sys;
    let n = sys.ndof();
    let a = sup.first_order_matrix(s)?;
    let ks = sup.stiffness_in(s);
    let mut y_const = DVector::zeros(2 * n);
    let rhs = sup.contact_load(s);
    let loaded = rhs.iter().any(|g| *g != 0.0);
    if loaded {
        let x = ks
            .clone()
            .lu()
            .solve(&rhs)
            .ok_or_else(|| ModelError::Linalg("stiffness matrix is singular".into()))?;
        y_const.rows_mut(0, n).copy_from(&x);
    }
    let cs = sup.damping_in(s);
    let dyn_m = DMatrix::<C64>::from_fn(n, n, |i, j| {
        C64::new(
            ks[(i, j)] - omega * omega * sys.mass[(i, j)],
            omega * cs[(i, j)],
        )
    });
    let f = sup.harmonic_load(omega);
    let resonance = |amplification: f64| {
        ModelError::Linalg(format!(
            "undamped resonance: omega = {omega} is an eigenfrequency of contact state {} \
             (harmonic response {amplification:.3e} times the static one); add damping or move omega",
            s.label()
        ))
    };
    // Without load the particular solution is zero at any omega, a resonance included (a free
    // oscillation, `sdof.beta = 0`, at omega = 1 is no resonance).
    let unloaded = f.iter().all(|z| z.re == 0.0 && z.im == 0.0);
    let x = if unloaded {
        DVector::zeros(n)
    } else {
        dyn_m
            .lu()
            .solve(&f)
            .ok_or_else(|| resonance(f64::INFINITY))?
    };
    // The real load the amplification is measured against: `force` itself when the load is
    // real (the one-site operations), else the magnitudes `|F_i|`.
    let real = f.iter().all(|z| z.im == 0.0) && sup.base.iter().all(|b| *b == 0.0);
    let fr = if real {
        sys.force.clone()
    } else {
        DVector::from_fn(n, |i, _| f[i].norm())
    };
    let fmax = fr.amax();
    if fmax > 0.0 {
        let xs = ks
            .clone()
            .lu()
            .solve(&fr)
            .ok_or_else(|| ModelError::Linalg("stiffness matrix is singular".into()))?;
        let xmax = x.iter().fold(0.0f64, |a, z| a.max(z.norm()));
        let amplification = xmax / xs.amax();
        if amplification.is_nan() || amplification > RESONANCE_LIMIT {
            return Err(resonance(amplification));
        }
    }
    let iw = C64::new(0.0, omega);
    let y_harm = DVector::from_fn(2 * n, |i, _| if i < n { x[i] } else { iw * x[i - n] });
    let hmag = sup
        .sites
        .first()
        .map_or(0.0, |site| y_harm[site.dof].norm());
    let minv = sys.mass.clone().lu();
    let mut g_vec = DVector::zeros(2 * n);
    let mut b_vec = DVector::zeros(2 * n);
    let mg = minv
        .solve(&rhs)
        .ok_or_else(|| ModelError::Linalg("mass matrix is singular".into()))?;
    let mf = minv
        .solve(&fr_real_part(&f))
        .ok_or_else(|| ModelError::Linalg("mass matrix is singular".into()))?;
    g_vec.rows_mut(n, n).copy_from(&mg);
    b_vec.rows_mut(n, n).copy_from(&mf);
    Ok(Forced {
        a,
        g: g_vec,
        b: b_vec,
        y_const,
        y_harm,
        hmag,
    })
}

/// The real part of the complex load (the cosine load the tables' `b` carries; the vector
/// field of a phased load is not read from `b` by [`MultiExact`]).
fn fr_real_part(f: &DVector<C64>) -> DVector<f64> {
    DVector::from_fn(f.len(), |i, _| f[i].re)
}
