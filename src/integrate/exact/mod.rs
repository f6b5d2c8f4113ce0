//! The exact integrator: within one contact state (a set of engaged faces) the system
//! `y' = A_s y + g_s + b cos(omega tau) + b_sin sin(omega tau)` is linear with constant
//! coefficients, so
//!
//! ```text
//! y(tau0 + s) = y_p(tau0 + s) + V exp(Lambda s) V^-1 (y(tau0) - y_p(tau0)),
//! y_p(tau)    = -A_s^-1 g_s + Re(Y e^{i omega tau}),   (i omega I - A_s) Y = b - i b_sin,
//! ```
//!
//! with `A_s = V Lambda V^-1` computed once per model and contact state (faer's non-symmetric
//! eigendecomposition, `super::tables`) and the particular solution once per omega and state.
//! Complex-conjugate pairs are folded: only eigenvalues with `Im >= 0` are kept, the pair counted
//! twice through its real part. A state's tables are built on its first entry and kept: of the
//! `3^N` states of N two-sided sites only the visited ones cost anything, and at most
//! [`STATE_TABLES_BYTES`] of them are held by default ([`set_default_table_mib`], the command
//! line's `VIBROIMPACT_TABLE_MIB`; least recently used out, rebuilt on a new entry; `store`).
//!
//! # Contact switches
//! Each face has one threshold: `x_d = +g` (positive face) or `x_d = -g` (negative face), `d` its
//! site's dof. The site's displacement `x_d(s) = c0 + Re(X_h e^{i omega (phase0 + s)}) + sum_j
//! t_j(s)`, `t_j(s) = Re(w_j e^{lambda_j s})`, of a piece is a closed-form sum of exponentials. A
//! switch is a root of `g(s) = sigma (x_d - threshold) >= 0` (`sigma = +-1`, the side of the
//! current state). The search ([`super::root::RootFinder`]) steps from `s` by a length `u` on
//! which a lower bound of every watched face's `g` is proven positive, so no crossing can be
//! missed, however close two crossings lie:
//!
//! - **Global bound**: `g(s + u) >= g + g' u - M u^2 / 2` with `M = omega^2 |X_h| + sum_j |w_j|
//!   |lambda_j|^2 e^{Re lambda_j s}` bounding `|g''|` on `[s, inf)` (every `Re lambda_j <= 0`).
//! - **Split bound**: for any subset `F` of the terms (the "fast" ones), `|t_j(s + u)| <= |w_j|
//!   e^{Re lambda_j s} = m_j` for `u >= 0`, and the rest `g_S = g - sigma sum_F t_j` has `|g_S''|
//!   <= M_S = M - sum_F m_j |lambda_j|^2`. Hence `g(s + u) >= (g - sigma sum_F t_j(s) - sum_F
//!   m_j) + (g' - sigma sum_F t_j'(s)) u - M_S u^2 / 2` for every `u >= 0`, again a quadratic
//!   lower bound; the step is the largest of [`super::root::safe_step`] over the `r + 1` nested subsets "the
//!   `k` fastest terms" (`k = 0` is the global bound, so the split step is never shorter). A stiff
//!   mode of tiny amplitude then costs its amplitude instead of `|lambda|^2` times it. Both sums
//!   are rounded up (a relative `4 eps` on `sum m_j`, `8 eps M` on `M_S`, and the root tolerance
//!   subtracted from the constant), so the bound survives the rounding of its own evaluation.
//!
//! Each site's sum has its own terms, drop list and split bound; every face of every site is
//! watched, except the far face of a non-overlapping site with one face engaged (it cannot be
//! reached first). Landing: once `g` is below the round-off level of its sum (`tol`,
//! [`ExactIntegrator::with_root_tol`]) and decreasing, one Newton step `g / -g'` lands on the
//! root. The Newton step is also taken earlier when the first root is proven to lie within the
//! round-off of the switch phase of it ([`super::root::newton_lands`]: it lies between the roots
//! of `g + g' u -+ M u^2 / 2`, as does the Newton point), which saves the last converging probe
//! of most switches. A landing is taken only if no other threshold's safe step ends before it.
//! `tests/integrate/stress.rs` re-integrates every piece of random models through a dense grid and finds
//! no missed switch (`docs/validation.md`).
//!
//! **Simultaneous crossings.** After the first crossing, every other watched face at its
//! round-off level (`g <= tol`) and moving across is switched at the same instant
//! ([`Integrator::events`] lists them all: the symmetric two-span beam hits both supports at
//! once).
//!
//! An engaged state's damping is `C_s` ([`System::damping_in`]: `C`, plus the dashpots of the
//! engaged faces) in both `A_s` and the particular solution; with a dashpot the vector field
//! jumps at that face's switch and the state-transition matrix takes the saltation jump
//! described at [`ExactIntegrator::track_stm`].
//!
//! For the paper's one-site rod every floating-point operation is that of the one-site
//! integrator this one replaced (the golden snapshots and `validation/regress` are unchanged).

use super::root::{Found, RootFinder};
use super::{check_omega, Event, EventKind, IntegrateError, Integrator, State, Step, Time};
use crate::model::{FaceId, FaceSet, FirstOrderBase, ModelError, Side, Site, System};
use nalgebra::{Complex, DMatrix, DVector};
use std::collections::HashMap;
use std::sync::atomic::AtomicU64;

use super::lanes::{Lanes, L};
use super::signal::{Signal, SignalLoad, SignalTerms};
use super::tables::Forced;
pub use super::tables::{
    eigen_cache_bytes, eigen_cache_for, eigendecompositions_total, StateTable, EIGEN_CACHE_BYTES,
};
use super::terms::{ActiveTerms, SharedLanes};

mod products;
mod search;
mod stm;
mod store;
pub use products::PRODUCTS_BYTES;
pub use search::SearchCounters;
use search::{watched, Probe};
pub use store::{
    default_table_bytes, set_default_table_mib, table_rebuilds, STATE_TABLES_BYTES, TABLE_MIB_RANGE,
};

type C64 = Complex<f64>;

/// Default and smallest root tolerance: a site's sum's round-off, `16 eps` of its largest term.
pub const ROOT_TOL_DEFAULT: f64 = 16.0 * f64::EPSILON;
/// Largest root tolerance accepted by [`ExactIntegrator::with_root_tol`].
pub const ROOT_TOL_MAX: f64 = 1e-2;

/// Limit on the number of root-search steps within one piece (far above what any piece needs;
/// reaching it means the state left the physical range, reported as an error).
const MAX_STEPS_PER_PIECE: usize = 1_000_000;

/// No table index yet (the transition cache's empty entry).
const UNKNOWN: usize = usize::MAX;

/// A hasher for [`FaceSet`] keys (one `u64`): a multiplicative hash, far cheaper than SipHash
/// for the state lookup at every piece start. The keys are the integrator's own states, not
/// input an adversary chooses.
#[derive(Default, Clone, Copy)]
struct FaceHasher(u64);

impl std::hash::Hasher for FaceHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0.rotate_left(8) ^ u64::from(*b)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0 ^ i).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

type FaceMap = HashMap<FaceSet, usize, std::hash::BuildHasherDefault<FaceHasher>>;

/// The exact integrator for one [`System`] at one forcing frequency.
///
/// Each visited state's tables are built once (`O(n^3)`, `super::tables`); each
/// [`Integrator::step`] then costs `O(n r)` per piece start and `O(N r)` per root-search step
/// (`r ~ n` representatives, `N` sites), and allocates nothing once its states are built.
#[derive(Debug, Clone)]
pub struct ExactIntegrator {
    sys: System,
    /// `M`'s LU, `M^-1 K`, `M^-1 C`: built on the first state's entry, shared by all.
    first_order: Option<FirstOrderBase>,
    omega: f64,
    t_period: f64,
    /// The tables of the states entered so far, and their index by state.
    tables: Vec<StateTable>,
    index: FaceMap,
    /// `next[t * slots + f]`: the table index of state `t` with face slot `f` toggled, once
    /// known ([`UNKNOWN`] before): a switch finds its new state's table without a lookup.
    next: Vec<usize>,
    /// The state of the current piece and its table index.
    current: Option<(FaceSet, usize)>,
    /// Last use and bytes of each table, for the bound [`ExactIntegrator::with_table_bytes`].
    usage: store::Usage,
    /// The bound on the tables' bytes (default [`default_table_bytes`]).
    table_budget: usize,
    // Work buffers of the current piece.
    z: Vec<C64>,
    /// Real and imaginary parts of `z` as the modal start computes them (and of the terms
    /// `t_k` at a piece end).
    zr: Vec<f64>,
    zi: Vec<f64>,
    /// Per site: the coefficients of its dof's sum and its active terms.
    sites: Vec<SiteBuf>,
    /// Per site: the values of the last probe.
    probes: Vec<Probe>,
    /// Per face slot (`2 site + side`): the switch functions of the last probe (the target is
    /// the slot).
    slots: search::Slots,
    /// Per face slot: the local time of the current piece up to which the face is proven not
    /// to cross (its site's last probe plus its safe step; `-inf` when its site must be probed
    /// at the next probe, `+inf` for a face not watched in the piece). `search`'s module docs.
    until: Vec<f64>,
    /// Probe every site at every probe (off by default; [`ExactIntegrator::probe_every_site`]).
    every_site: bool,
    /// Per site: the larger gap magnitude of its faces (the root tolerance's length scale).
    gap_scale: Vec<f64>,
    yp: DVector<f64>,
    r: DVector<f64>,
    /// Accumulated state-transition matrix `d y(now) / d y(reset)` when tracking is on.
    stm: Option<DMatrix<f64>>,
    /// The STM's storage while tracking is off, reused by the next [`ExactIntegrator::track_stm`]
    /// so that a map iterate with a Jacobian allocates nothing here.
    stm_spare: Option<DMatrix<f64>>,
    stm_piece: DMatrix<f64>,
    stm_tmp: DMatrix<f64>,
    /// A piece STM's terms `e^{lambda_k s} weight_k` (scratch, `stm`).
    stm_terms: Vec<C64>,
    /// Per face slot: `c_f M^-1 e_d` (n), the velocity rows of the saltation matrix's rank-one
    /// term, for a face with a dashpot; `None` for an elastic face (no jump).
    saltation: Vec<Option<DVector<f64>>>,
    /// `M^-1 (force_sin + omega base_sin)` in the velocity rows (2n): the sine part of the load
    /// in the vector field ([`System::sine_load`]); `None` without phased loads.
    b_sin: Option<DVector<f64>>,
    /// Relative root tolerance (see [`ExactIntegrator::with_root_tol`]).
    root_tol: f64,
    /// The load as a sampled signal instead of the harmonic one ([`ExactIntegrator::with_signal`]).
    signal: Option<SignalLoad>,
    /// The batched transcendentals of a probe and of a piece end ([`super::lanes`]), those the
    /// sites of a probe share, and the count of probes that stamps them.
    lanes: Lanes,
    shared: SharedLanes,
    probe_id: u64,
    /// The switches of the last [`Step::Contact`].
    events: Vec<Event>,
    /// Whether a switch's state is read ([`ExactIntegrator::with_switch_states`]), the products
    /// of the switches without it, and the switch left unformed (time, state; its `z` in place).
    switch_states: bool,
    products: products::Products,
    pending: Option<(Time, FaceSet)>,
    /// Number of root-search evaluations so far (diagnostics).
    pub evaluations: u64,
    /// Work counters (diagnostics; see [`SearchCounters`]).
    pub counters: SearchCounters,
}

/// Per site: the search buffers of the current piece.
#[derive(Debug, Clone)]
struct SiteBuf {
    /// The terms of the current piece still above the drop level, and their values at the last
    /// probe ([`super::terms`]).
    terms: ActiveTerms,
}

/// Piece state-transition matrices multiplied by every [`ExactIntegrator`] of the process so
/// far ([`SearchCounters::stm_products`] summed over all integrators, threads included), for
/// tests that prove a whole task (a scene run, whose integrators are internal) does no Jacobian
/// work: `tests/alloc_per_iterate.rs`. Counted only where an STM is tracked, so the count costs
/// nothing when none is.
pub static STM_PRODUCTS_TOTAL: AtomicU64 = AtomicU64::new(0);

impl ExactIntegrator {
    /// Prepare the integrator of `sys` at forcing frequency `omega` (dimensionless). The state
    /// tables are built on each state's first entry.
    ///
    /// # Errors
    /// [`IntegrateError::InvalidParameter`] for `omega` out of range or non-finite;
    /// [`IntegrateError::Model`] for bad sites ([`System::check`]) or a singular mass matrix.
    pub fn new(sys: &System, omega: f64) -> Result<ExactIntegrator, IntegrateError> {
        check_omega(omega)?;
        sys.check()?;
        let n = sys.ndof();
        // At most 2n representatives per state (all eigenvalues real).
        let rmax = 2 * n;
        let lu = sys.mass.clone().lu();
        let singular = || ModelError::Linalg("mass matrix is singular".into());
        let nslots = 2 * sys.sites.len();
        let mut saltation = vec![None; nslots];
        for (j, site) in sys.sites.iter().enumerate() {
            for side in [Side::Pos, Side::Neg] {
                let Some(f) = site.face(side) else { continue };
                if f.damping != 0.0 {
                    // M^-1 (c_f e_d): the velocity rows of the face's saltation term.
                    let mut e = DVector::zeros(n);
                    e[site.dof] = f.damping;
                    saltation[2 * j + side.offset()] = Some(lu.solve(&e).ok_or_else(singular)?);
                }
            }
        }
        let sine = sys.sine_load(omega);
        let b_sin = if sine.iter().any(|f| *f != 0.0) {
            let m = lu.solve(&sine).ok_or_else(singular)?;
            let mut b = DVector::zeros(2 * n);
            b.rows_mut(n, n).copy_from(&m);
            Some(b)
        } else {
            None
        };
        let buf = SiteBuf {
            terms: ActiveTerms::new(rmax),
        };
        Ok(ExactIntegrator {
            sys: sys.clone(),
            first_order: None,
            omega,
            t_period: std::f64::consts::TAU / omega,
            tables: Vec::new(),
            index: FaceMap::default(),
            next: Vec::new(),
            current: None,
            usage: store::Usage::default(),
            table_budget: default_table_bytes(),
            z: vec![C64::new(0.0, 0.0); rmax],
            zr: vec![0.0; rmax.div_ceil(L) * L],
            zi: vec![0.0; rmax.div_ceil(L) * L],
            sites: vec![buf; sys.sites.len()],
            probes: vec![Probe::default(); sys.sites.len()],
            slots: search::Slots::new(nslots),
            until: vec![f64::NEG_INFINITY; nslots],
            every_site: false,
            switch_states: true,
            products: products::Products::default(),
            pending: None,
            gap_scale: sys.sites.iter().map(Site::gap_scale).collect(),
            yp: DVector::zeros(2 * n),
            r: DVector::zeros(2 * n),
            stm: None,
            stm_spare: None,
            stm_piece: DMatrix::zeros(2 * n, 2 * n),
            stm_tmp: DMatrix::zeros(2 * n, 2 * n),
            stm_terms: Vec::new(),
            saltation,
            b_sin,
            root_tol: ROOT_TOL_DEFAULT,
            signal: None,
            lanes: Lanes::new(rmax + 1),
            shared: SharedLanes::new(rmax),
            probe_id: 0,
            events: Vec::new(),
            evaluations: 0,
            counters: SearchCounters::default(),
        })
    }

    /// Set the relative root tolerance `rtol` of the contact-switch search (default
    /// [`ROOT_TOL_DEFAULT`] = `16 eps`, the round-off level: switch times exact to round-off).
    ///
    /// The search stops approaching a root once the distance to the threshold satisfies
    /// `g <= rtol (S + max gap)`, `S` the magnitude of the terms of the site's sum, and then
    /// lands on the root by one Newton step `g / |g'|`. That step's time error is at most
    /// `M g^2 / (2 |g'|^3)` (`M` the bound on `|x_d''|`), quadratic in `rtol`; a looser `rtol`
    /// saves the last few converging steps of each switch. Used by the work-precision benchmark
    /// (`benches/work_precision.rs`, `docs/performance.md`).
    ///
    /// # Errors
    /// [`IntegrateError::InvalidParameter`] (key `root_tol`) unless
    /// `ROOT_TOL_DEFAULT <= rtol <= ROOT_TOL_MAX`: below the round-off level the test could never
    /// pass, above `1e-2` the Newton landing step is no longer a small correction.
    pub fn with_root_tol(mut self, rtol: f64) -> Result<ExactIntegrator, IntegrateError> {
        if !(rtol.is_finite() && (ROOT_TOL_DEFAULT..=ROOT_TOL_MAX).contains(&rtol)) {
            return Err(IntegrateError::InvalidParameter {
                key: "root_tol".into(),
                value: rtol.to_string(),
                allowed: format!("a number in [{ROOT_TOL_DEFAULT:e}, {ROOT_TOL_MAX:e}]"),
            });
        }
        self.root_tol = rtol;
        Ok(self)
    }

    /// Probe every site at every probe of the switch search (`on`), instead of only the sites
    /// whose proven root-free step has run out (the default, `search`'s module docs): the
    /// search before that economy, kept as its oracle (`tests/integrate/search_counters.rs`)
    /// and for same-run timings (`benches/sites_scaling.rs`). Both find every switch; their
    /// switch times agree to round-off. A one-site model is unaffected.
    pub fn probe_every_site(mut self, on: bool) -> ExactIntegrator {
        self.every_site = on;
        self
    }

    /// The relative root tolerance in use (default [`ROOT_TOL_DEFAULT`]).
    pub fn root_tol(&self) -> f64 {
        self.root_tol
    }

    /// Build (once) the tables of state `s`; its index.
    ///
    /// # Errors
    /// [`IntegrateError::Model`] if the state cannot be prepared: an undamped resonance of `s`
    /// ([`ModelError::Resonance`]), a failed decomposition.
    fn entry(&mut self, s: FaceSet) -> Result<usize, IntegrateError> {
        if let Some(&i) = self.index.get(&s) {
            self.usage.touch(i);
            return Ok(i);
        }
        let base = match self.first_order.take() {
            Some(b) => b,
            None => self.sys.first_order_base()?,
        };
        let f = Forced::with_base(&self.sys, &base, s, self.omega);
        self.first_order = Some(base);
        let mut t = StateTable::new(&self.sys, s, f?)?;
        if let Some(sl) = &self.signal {
            t.signal = Some(SignalTerms::new(&self.sys, s, sl)?);
        }
        let bytes = store::table_bytes(&t, self.slots.len);
        Ok(self.keep(t, bytes, self.table_budget))
    }

    /// Build (once) the tables of state `s` (see [`ExactIntegrator::table_of`]).
    ///
    /// # Errors
    /// [`IntegrateError::Model`] when the state cannot be prepared (an undamped resonance of
    /// `s`, a failed decomposition).
    pub fn prepare(&mut self, s: FaceSet) -> Result<(), IntegrateError> {
        self.entry(s).map(|_| ())
    }

    /// The table of state `s` (first-order matrix, particular solution, eigendecomposition),
    /// built on first use and kept (the series of a piece, [`crate::wear`]).
    ///
    /// # Errors
    /// As [`ExactIntegrator::prepare`].
    pub fn table(&mut self, s: FaceSet) -> Result<&StateTable, IntegrateError> {
        let i = self.entry(s)?;
        Ok(&self.tables[i])
    }

    /// The table of state `s` if it has been built ([`ExactIntegrator::prepare`]).
    pub fn table_of(&self, s: FaceSet) -> Option<&StateTable> {
        self.index.get(&s).map(|&i| &self.tables[i])
    }

    /// The modal coordinates `z = V^-1 (y - y_p)` with which the last [`Integrator::step`]
    /// started its piece (the first `reps` representatives of that piece's table, as
    /// `StateTable::modal_start_of` forms them from the same `y - y_p`), so a caller that needs
    /// the same piece's series does not form them again (`wear::work_until`). Meaningful only
    /// when that step started a piece (`counters.pieces` grew by one) under the harmonic load
    /// (no signal: a signal piece subtracts the signal's particular solution).
    pub(crate) fn last_piece_start(&self, reps: usize) -> &[Complex<f64>] {
        &self.z[..reps]
    }

    /// How many contact state tables have been built: a state the run never enters is never
    /// decomposed; a state whose table was dropped by the bound
    /// ([`ExactIntegrator::with_table_bytes`]) and entered again counts again.
    pub fn decomposed_states(&self) -> usize {
        self.usage.built
    }

    /// Start (or stop) accumulating the state-transition matrix `Phi = d y(now) / d y(start)`
    /// over the following steps; starting resets it to the identity. Off by default: no
    /// Jacobian work is done unless asked.
    ///
    /// Within a piece `Phi(s) = Re(V e^{Lambda s} V^-1)` (the piece's closed form). Across a
    /// switch of face `f` (site dof `d`) `Phi` is multiplied by the saltation matrix
    /// `S = I + (f+ - f-) n^T / (n^T f-)` (`f-`, `f+` the vector fields before and after the
    /// switch, `n = (e_d, 0)` the normal of the threshold, `n^T f- = v_d`):
    /// - an elastic face (the default): its force vanishes on the threshold, so `f+ = f-`,
    ///   `S = I`, and `Phi` is continued without a jump (nothing is computed);
    /// - a face with a dashpot `c_f` ([`crate::model::Face::damping`]): the force jumps by
    ///   `-c_f v_d e_d` on engaging and by `+c_f v_d e_d` on releasing, so
    ///   `f+ - f- = -+ c_f v_d (0, M^-1 e_d)` and `S = I -+ c_f (0, M^-1 e_d) (e_d, 0)^T`
    ///   (minus on engaging, plus on releasing; `v_d` cancels, so `S` stays bounded at grazing):
    ///   the velocity rows of `Phi` change by `-+ c_f M^-1 e_d` times its row `d`.
    ///
    /// Simultaneous switches compose: the rank-one terms have zero displacement rows, so the
    /// product of the faces' `S` is `I` plus the sum of their terms, whatever the order. The jump
    /// is applied at every switch, the last one included, so that `Phi` is the Jacobian of the
    /// state just after the final switch: projected along `f+` (the field of the new state) onto
    /// the section it equals the projection along `f-` without that jump, as
    /// [`crate::poincare`] uses it.
    pub fn track_stm(&mut self, on: bool) {
        let n2 = 2 * self.sys.ndof();
        let spare = self.stm.take().or_else(|| self.stm_spare.take());
        if on {
            let mut m = spare.unwrap_or_else(|| DMatrix::zeros(n2, n2));
            m.fill_with_identity();
            self.stm = Some(m);
        } else {
            self.stm_spare = spare;
        }
    }

    /// The accumulated state-transition matrix, if tracking is on.
    pub fn stm(&self) -> Option<&DMatrix<f64>> {
        self.stm.as_ref()
    }

    /// The vector field `y' = A_s y + g_s + b cos(omega tau) + b_sin sin(omega tau)` at `state`
    /// (eq. 1, first order, with the engaged faces' forces); `b s(tau)` with a signal load
    /// ([`ExactIntegrator::with_signal`]).
    ///
    /// # Errors
    /// As [`ExactIntegrator::prepare`] for the state's faces.
    pub fn vector_field(&mut self, state: &State) -> Result<DVector<f64>, IntegrateError> {
        let ti = self.entry(state.faces)?;
        let tab = &self.tables[ti];
        if let Some(sl) = &self.signal {
            let tau = state.time.tau(self.t_period);
            let load = sl.vector_at(tau, self.t_period, state.time);
            return Ok(tab.a() * &state.y + &tab.g + load);
        }
        let ph = self.omega * state.time.phase;
        let mut f = tab.a() * &state.y + &tab.g + &tab.b * ph.cos();
        if let Some(bs) = &self.b_sin {
            f += bs * ph.sin();
        }
        Ok(f)
    }

    /// Replace the harmonic load by `f s(tau)`, `s` a sampled signal with first-order hold and
    /// `f` the model's load vector (`super::signal`, where the exact ramp piece is derived and
    /// `f` defined). Each sample time becomes an internal event ([`Step::Internal`]); `omega`
    /// keeps only its role of setting the period `T` of [`Time`] (the stroboscopic section).
    ///
    /// # Errors
    /// [`IntegrateError::Model`] if the mass matrix is singular;
    /// [`IntegrateError::InvalidParameter`] for a model with the stops fixed in space and a base
    /// amplitude, whose base needs its displacement ([`ExactIntegrator::with_signal_and_base`]).
    pub fn with_signal(self, signal: std::sync::Arc<Signal>) -> Result<Self, IntegrateError> {
        self.with_signal_and_base(signal, None)
    }

    /// [`ExactIntegrator::with_signal`] with, for a model with the stops fixed in space
    /// (`base.fixed_stops`) and a base amplitude `a`, the base displacement `b = a d(tau)`
    /// sampled on the grid of `signal` with `d'' = -s` (`crate::random::synthesize_base`): in
    /// absolute coordinates it loads the rod by `a K r d + a C r d'` (`super::signal`, "A
    /// moving base with the stops fixed in space").
    ///
    /// # Errors
    /// As [`ExactIntegrator::with_signal`]; [`IntegrateError::InvalidParameter`] for a `base`
    /// off the grid of `signal`, or one the model has no use for.
    pub fn with_signal_and_base(
        mut self,
        signal: std::sync::Arc<Signal>,
        base: Option<std::sync::Arc<Signal>>,
    ) -> Result<Self, IntegrateError> {
        self.signal = Some(SignalLoad::new(&self.sys, signal, base)?);
        // The tables built so far lack the signal's particular solution: build them anew.
        self.tables.clear();
        self.index.clear();
        self.next.clear();
        self.current = None;
        self.usage = store::Usage::default();
        Ok(self)
    }

    /// The signal load, if one replaces the harmonic load.
    pub(crate) fn signal_load(&self) -> Option<&SignalLoad> {
        self.signal.as_ref()
    }

    /// The end of the current signal piece's sample interval.
    fn sample_end(&self, state: &State) -> Option<Time> {
        let sl = self.signal.as_ref()?;
        let sig = &sl.signal;
        let k = sig.interval_of(state.time, self.t_period);
        (k + 1 < sig.samples().len()).then(|| sig.time_of(k + 1, self.t_period))
    }

    /// Start a piece at `state` (table `ti`): modal coordinates `z = V^-1 (y - y_p)`, and per
    /// site the weights `w` of its dof's sum (`ActiveTerms::start`).
    fn start_piece(&mut self, ti: usize, state: &State) {
        self.counters.pieces += 1;
        self.counters.engaged_pieces += u64::from(!state.faces.is_free());
        // A switch by its transition product left `z` in place and `y` unformed (`products`).
        let pending = self.take_pending(state);
        let tab = &self.tables[ti];
        if let (Some(sl), Some(terms)) = (self.signal.as_mut(), tab.signal.as_ref()) {
            sl.start(terms, state.time, self.t_period, &tab.y_const);
            self.yp.copy_from(&sl.p0);
        } else {
            tab.particular(self.omega * state.time.phase, &mut self.yp);
        }
        let rcount = tab.lambda.len();
        let e = &tab.eigen;
        // Every site is probed at the piece's first probe.
        self.until.fill(f64::NEG_INFINITY);
        if !pending {
            self.r.copy_from(&state.y);
            self.r -= &self.yp;
            // z = V^-1 r for all terms at once, each sum in index order (`panel::modal_start`).
            tab.modal_coordinates(self.r.as_slice(), &mut self.zr, &mut self.zi, &mut self.z);
        }
        // `z` by parts in the split bound's order for every site's weights.
        tab.fast_first_parts(&self.z[..rcount], &mut self.zr, &mut self.zi);
        let ff = (&e.ff_re[..], &e.ff_im[..], &e.ff_abs2[..]);
        for (b, [rre, rim]) in self.sites.iter_mut().zip(&tab.ff_rows) {
            let z = [&self.zr[..], &self.zi[..]];
            b.terms.start(ff, [rre, rim], z, &e.ff_weight);
        }
    }

    /// Full state at local time `s` of the current piece (table `ti`) into `out`.
    fn eval_state(&mut self, ti: usize, phase0: f64, s: f64, out: &mut DVector<f64>) {
        let tab = &self.tables[ti];
        match &self.signal {
            Some(sl) => sl.particular(s, out),
            None => tab.particular(self.omega * (phase0 + s), out),
        }
        // out += sum_k Re(V[., k] t_k), k in order (`panel::modal_sum`).
        let (z, zr, zi) = (&self.z, &mut self.zr, &mut self.zi);
        tab.add_modal(&mut self.lanes, z, s, zr, zi, out.as_mut_slice());
    }

    /// The table index of `state`'s faces: the current piece's when unchanged, else from the
    /// transition cache or the index.
    fn table_index(&mut self, faces: FaceSet) -> Result<usize, IntegrateError> {
        if let Some((f, i)) = self.current {
            if f == faces {
                self.usage.touch(i);
                return Ok(i);
            }
        }
        let i = self.entry(faces)?;
        self.current = Some((faces, i));
        Ok(i)
    }

    /// Apply the switch of `face` at local time `se` of the piece (table `ti`) and every
    /// simultaneous one; the first event.
    fn apply_switch(
        &mut self,
        state: &mut State,
        ti: usize,
        face: FaceId,
        phase0: f64,
        se: f64,
    ) -> Event {
        let from = state.faces;
        let mut y = std::mem::replace(&mut self.r, DVector::zeros(0));
        self.eval_state(ti, phase0, se, &mut y);
        state.y.copy_from(&y);
        self.r = y;
        self.accumulate_stm(ti, se);
        state.time = state.time.add(se, self.t_period);
        let mut to = from;
        self.switch_face(state, &mut to, face);
        // Simultaneous crossings: the other watched faces at their round-off level, moving
        // across, switch at the same instant.
        let n = self.sys.ndof();
        let mut more = false;
        for j in 0..self.sys.sites.len() {
            let s = self.sys.sites[j];
            let (x, v) = (state.y[s.dof], state.y[n + s.dof]);
            let tol = self.root_tol * (self.probes[j].scale + self.gap_scale[j]);
            for (sd, t) in watched(&s, j, from, x, v) {
                let Some((g, d, _)) = t else { continue };
                if FaceId::new(j, sd) != face && g <= tol && d < 0.0 {
                    self.switch_face(state, &mut to, FaceId::new(j, sd));
                    more = true;
                }
            }
        }
        state.faces = to;
        // The new state's table from the transition cache (one switch) or the index.
        let nslots = self.slots.len;
        let cached = if more {
            self.index.get(&to).copied()
        } else {
            match self.next[ti * nslots + face.slot()] {
                UNKNOWN => self.index.get(&to).copied().inspect(|&i| {
                    self.next[ti * nslots + face.slot()] = i;
                }),
                i => Some(i),
            }
        };
        self.current = cached.map(|i| (to, i));
        self.events[0]
    }

    /// Switch `face` at the state's time: pin its site on the threshold (a round-off change,
    /// so the new piece starts exactly at `g = 0`), apply the face's saltation to the STM,
    /// toggle it in `to`, record the event.
    fn switch_face(&mut self, state: &mut State, to: &mut FaceSet, face: FaceId) {
        let n = self.sys.ndof();
        let s = &self.sys.sites[face.site];
        let gap = s.face(face.side).map_or(f64::NAN, |f| f.gap);
        let thr = match face.side {
            Side::Pos => gap,
            Side::Neg => -gap,
        };
        state.y[s.dof] = thr;
        let kind = if to.contains(face) {
            EventKind::Leave
        } else {
            EventKind::Enter
        };
        if let (Some(acc), Some(m)) = (self.stm.as_mut(), &self.saltation[face.slot()]) {
            // Engaging: S = I - c_f (0, M^-1 e_d) e_d^T; releasing: the opposite sign.
            let sign = if kind == EventKind::Leave { 1.0 } else { -1.0 };
            for col in 0..2 * n {
                let pc = sign * acc[(s.dof, col)];
                for i in 0..n {
                    acc[(n + i, col)] += m[i] * pc;
                }
            }
        }
        *to = to.toggled_face(face);
        self.events.push(Event {
            time: state.time,
            tau: state.time.tau(self.t_period),
            face,
            kind,
            x: thr,
            v: state.y[n + s.dof],
        });
    }
}

/// Clear the upper halves of the vector registers (`vzeroupper`) on x86-64 CPUs with AVX; a
/// no-op elsewhere. Called at the start of every [`Integrator::step`]. Values are unchanged
/// (the low 128 bits, all this crate's scalar code uses, are kept), only the speed: faer's
/// wide SIMD kernels (the eigendecompositions of 8 elements and more) can leave the upper
/// state dirty, and then every later mix of this crate's SSE code with libm's VEX-encoded
/// `exp` and `sincos` pays a transition penalty. Measured (`VI_MT_PAIRED`,
/// `docs/performance.md`): 10x at 8 elements, 5.5x at 32; nothing at 4 (faer's scalar path).
#[inline]
pub(crate) fn clear_upper_vector_state() {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx")]
        unsafe fn zeroupper() {
            std::arch::x86_64::_mm256_zeroupper()
        }
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX, which `vzeroupper` requires.
            unsafe { zeroupper() }
        }
    }
}

impl Integrator for ExactIntegrator {
    fn system(&self) -> &System {
        &self.sys
    }

    fn omega(&self) -> f64 {
        self.omega
    }

    fn events(&self) -> &[Event] {
        &self.events
    }

    fn set_switch_states(&mut self, wanted: bool) {
        self.switch_states = wanted;
    }

    fn step(&mut self, state: &mut State, until: Time) -> Result<Step, IntegrateError> {
        clear_upper_vector_state();
        self.events.clear();
        let mut s_end = state.time.until(until, self.t_period);
        if s_end <= 0.0 {
            return self.form_pending(state).map(|()| Step::Reached);
        }
        let ti = self.table_index(state.faces)?;
        self.start_piece(ti, state);
        // A signal piece ends at the next sample time (an internal event, signal.rs docs).
        let sample_end = self.sample_end(state).filter(|&t| t < until);
        if let Some(t) = sample_end {
            s_end = state.time.until(t, self.t_period);
        }
        let phase0 = state.time.phase;
        // Smallest step taken when the safe step degenerates (exact tangency): a few ulps of tau.
        let h_min = 8.0 * f64::EPSILON * (1.0 + state.time.tau(self.t_period).abs());
        let finder = RootFinder {
            h_min,
            h_max: f64::INFINITY,
            max_steps: MAX_STEPS_PER_PIECE,
        };
        let tau0 = state.time.tau(self.t_period);
        // One site (the paper's rod): the two slots by value, a loop of known length.
        let found = if self.slots.len == 2 {
            finder.first_root(0.0, s_end, |s| {
                self.switches_one(ti, phase0, s, s_end, tau0)
            })
        } else {
            let mut slots = std::mem::take(&mut self.slots);
            let found = self.first_switch_many(&finder, ti, (phase0, s_end, tau0), &mut slots);
            self.slots = slots;
            found
        };
        match found? {
            Found::Root { s: se, target } => {
                let side = if target % 2 == 0 {
                    Side::Pos
                } else {
                    Side::Neg
                };
                let face = FaceId::new(usize::from(target / 2), side);
                if let Some(e) = self.switch_by_product(state, ti, face, phase0, se) {
                    return Ok(Step::Contact(e));
                }
                Ok(Step::Contact(
                    self.apply_switch(state, ti, face, phase0, se),
                ))
            }
            Found::End => {
                // The whole remaining interval is free of crossings: land on `until` exactly.
                let mut y = std::mem::replace(&mut self.r, DVector::zeros(0));
                self.eval_state(ti, phase0, s_end, &mut y);
                state.y.copy_from(&y);
                self.r = y;
                state.time = sample_end.unwrap_or(until);
                self.accumulate_stm(ti, s_end);
                Ok(if sample_end.is_some() {
                    Step::Internal
                } else {
                    Step::Reached
                })
            }
            Found::StepLimit { .. } => Err(IntegrateError::StepLimit {
                tau: tau0,
                steps: MAX_STEPS_PER_PIECE,
            }),
        }
    }
}
