//! The exact integrator: within one contact state the system `y' = A_s y + g_s + b cos(omega tau)`
//! is linear with constant coefficients, so
//!
//! ```text
//! y(tau0 + s) = y_p(tau0 + s) + V exp(Lambda s) V^-1 (y(tau0) - y_p(tau0)),
//! y_p(tau)    = -A_s^-1 g_s + Re(Y e^{i omega tau}),   (i omega I - A_s) Y = b,
//! ```
//!
//! with `A_s = V Lambda V^-1` computed once per model, omega and contact state (faer's
//! non-symmetric eigendecomposition). Complex-conjugate pairs are folded: only eigenvalues with
//! `Im >= 0` are kept, the pair counted twice through its real part.
//!
//! # Contact switches
//! The contact-node displacement `x_c(s) = c0 + Re(X_h e^{i omega (phase0 + s)}) + sum_j t_j(s)`,
//! `t_j(s) = Re(w_j e^{lambda_j s})`, of a piece is a closed-form sum of exponentials. A switch
//! is a root of `g(s) = sigma (x_c - threshold) >= 0` (`sigma = +-1`, the side of the current
//! state). The search ([`super::root::RootFinder`]) steps from `s` by a length `u` on which a
//! lower bound of `g` is proven positive, so no crossing can be missed, however close two
//! crossings lie:
//!
//! - **Global bound** (the search before issue 13, cut 0 below): `g(s + u) >= g + g' u - M u^2 / 2`
//!   with `M = omega^2 |X_h| + sum_j |w_j| |lambda_j|^2 e^{Re lambda_j s}` bounding `|g''|` on
//!   `[s, inf)` (every `Re lambda_j <= 0`).
//! - **Split bound** (the search since issue 13): for any subset `F` of the terms (the "fast"
//!   ones), `|t_j(s + u)| <= |w_j| e^{Re lambda_j s} = m_j` for `u >= 0`, and the rest
//!   `g_S = g - sigma sum_F t_j` has `|g_S''| <= M_S = M - sum_F m_j |lambda_j|^2`. Hence
//!   `g(s + u) >= (g - sigma sum_F t_j(s) - sum_F m_j) + (g' - sigma sum_F t_j'(s)) u - M_S u^2 / 2`
//!   for every `u >= 0`, which is again a quadratic lower bound; the step is the largest of
//!   [`safe_step`] over the `r + 1` nested subsets "the `k` fastest terms" (`k = 0` is the global
//!   bound, so the split step is never shorter). A stiff mode of tiny amplitude then costs its
//!   amplitude instead of `|lambda|^2` times it. Both sums are rounded up (a relative `4 eps`
//!   on `sum m_j`, `8 eps M` on `M_S`, and the root tolerance subtracted from the constant), so
//!   the bound survives the rounding of its own evaluation.
//!
//! Landing: once `g` is below the round-off level of its sum (`tol`, [`ExactIntegrator::with_root_tol`])
//! and decreasing, one Newton step `g / -g'` lands on the root. The Newton
//! step is also taken earlier when the first root is proven to lie within the round-off of the
//! switch phase of it ([`super::root::newton_lands`]: it lies between the roots of
//! `g + g' u -+ M u^2 / 2`, as does the Newton point; the bracket is `~ M g^2 / |g'|^3` wide),
//! which saves the last converging probe of most switches. A landing is taken only if no other
//! threshold's safe step ends before it. `tests/stress.rs` re-integrates every piece of random
//! models through a dense grid and finds no missed switch (`docs/validation.md`).
//!
//! An engaged state's damping is `C_s` ([`System::damping_in`]: `C`, plus the contact dashpot
//! when `contact.damping` is on) in both `A_s` and the particular solution; with the dashpot the
//! vector field jumps at a switch and the state-transition matrix takes the saltation jump
//! described at [`ExactIntegrator::track_stm`].

use super::root::{newton_lands, Found, RootFinder, Switch};
use super::{check_omega, Event, IntegrateError, Integrator, State, Step, Time};
use crate::model::{ContactState, ModelError, System};
use nalgebra::{Complex, DMatrix, DVector};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

use super::lanes::Lanes;
use super::signal::{Signal, SignalLoad};
use super::tables::Forced;
pub use super::tables::{eigendecompositions_total, StateTable, EIGEN_CACHE_BYTES};
use super::terms::{split_safe_step, ActiveTerms, Sums};

type C64 = Complex<f64>;

/// Default and smallest root tolerance: the round-off level of the contact-node sum, a few ulps
/// of its largest term (`16 eps`).
pub const ROOT_TOL_DEFAULT: f64 = 16.0 * f64::EPSILON;
/// Largest root tolerance accepted by [`ExactIntegrator::with_root_tol`].
pub const ROOT_TOL_MAX: f64 = 1e-2;

/// Limit on the number of root-search steps within one piece (far above what any piece needs;
/// reaching it means the state left the physical range, reported as an error).
const MAX_STEPS_PER_PIECE: usize = 1_000_000;

/// The exact integrator for one [`System`] at one forcing frequency.
///
/// Construction precomputes the three state tables (`O(n^3)`); each [`Integrator::step`] then
/// costs `O(n r)` per piece start and `O(r)` per root-search step (`r ~ n` representatives), and
/// allocates nothing.
#[derive(Debug, Clone)]
pub struct ExactIntegrator {
    sys: System,
    omega: f64,
    t_period: f64,
    /// The eager part of each state's table (see [`Forced`]).
    forced: [Forced; 3],
    /// The eigendecomposition of each state, built on the state's first entry and kept.
    tables: [OnceLock<Result<StateTable, ModelError>>; 3],
    // Work buffers of the current piece.
    z: Vec<C64>,
    /// Real and imaginary parts of `z` as the modal start computes them (and of the terms
    /// `t_k` at a piece end).
    zr: Vec<f64>,
    zi: Vec<f64>,
    w: Vec<C64>,
    /// `|w_k|` of the current piece.
    wmag: Vec<f64>,
    /// The terms of the current piece still above the drop level, and their values at the last
    /// probe ([`super::terms`]).
    terms: ActiveTerms,
    yp: DVector<f64>,
    r: DVector<f64>,
    /// Accumulated state-transition matrix `d y(now) / d y(reset)` when tracking is on.
    stm: Option<DMatrix<f64>>,
    /// The STM's storage while tracking is off, reused by the next [`ExactIntegrator::track_stm`]
    /// so that a map iterate with a Jacobian allocates nothing here.
    stm_spare: Option<DMatrix<f64>>,
    stm_piece: DMatrix<f64>,
    stm_tmp: DMatrix<f64>,
    /// `c_d M^-1 e_c` (n), the velocity rows of the saltation matrix's rank-one term, when the
    /// contact carries a dashpot (`c_d > 0`); `None` for undamped contact (no jump).
    saltation: Option<DVector<f64>>,
    /// Relative root tolerance (see [`ExactIntegrator::with_root_tol`]).
    root_tol: f64,
    /// The load as a sampled signal instead of `cos(omega tau)` ([`ExactIntegrator::with_signal`]).
    signal: Option<SignalLoad>,
    /// The batched transcendentals of a probe and of a piece end ([`super::lanes`]).
    lanes: Lanes,
    /// Number of root-search evaluations so far (diagnostics).
    pub evaluations: u64,
    /// Work counters (diagnostics; see [`SearchCounters`]).
    pub counters: SearchCounters,
}

/// The already built table of a state the current step has entered.
fn built(tables: &[OnceLock<Result<StateTable, ModelError>>; 3], s: ContactState) -> &StateTable {
    match tables[s.index()].get() {
        Some(Ok(t)) => t,
        _ => unreachable!("step() builds the table of a state before using it"),
    }
}

/// Counters of the work an [`ExactIntegrator`] did, for tests that prove work is skipped and for
/// the steps-per-piece figures of `docs/performance.md`. All start at zero.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SearchCounters {
    /// Pieces started (one modal start `V^-1 (y - y_p)` each, `O(n r)`).
    pub pieces: u64,
    /// Root-search probes (contact-node sum evaluations, `O(r)` each).
    pub probes: u64,
    /// Piece state-transition matrices multiplied into the accumulated STM (`O(n^2 r + n^3)`).
    pub stm_products: u64,
    /// Of [`SearchCounters::pieces`], those in contact (an engaged state, either stop).
    pub engaged_pieces: u64,
    /// Of [`SearchCounters::probes`], those of the engaged pieces: a contact piece takes about
    /// twice the probes of a free-flight one (9.0 against 5.0 on the period-one orbit at 6.505,
    /// `tests/search_counters.rs`; where they go: `docs/performance.md`, fifth session).
    pub engaged_probes: u64,
}

/// Piece state-transition matrices multiplied by every [`ExactIntegrator`] of the process so
/// far ([`SearchCounters::stm_products`] summed over all integrators, threads included), for
/// tests that prove a whole task (a scene run, whose integrators are internal) does no Jacobian
/// work: `tests/alloc_per_iterate.rs`. Counted only where an STM is tracked, so the count costs
/// nothing when none is.
pub static STM_PRODUCTS_TOTAL: AtomicU64 = AtomicU64::new(0);

/// Contact-node values of a piece at local time `s`.
struct Probe {
    x: f64,
    v: f64,
    /// Bound on `|x_c''|` from `s` onwards.
    curv: f64,
    /// Magnitude of the terms of the sum (round-off scale of `x`).
    scale: f64,
}

impl ExactIntegrator {
    /// Prepare the integrator of `sys` at forcing frequency `omega` (dimensionless).
    ///
    /// # Errors
    /// [`IntegrateError::InvalidParameter`] for `omega <= 0` or non-finite;
    /// [`IntegrateError::Model`] if a state's matrix cannot be decomposed or the dynamic
    /// stiffness is singular (undamped resonance).
    pub fn new(sys: &System, omega: f64) -> Result<ExactIntegrator, IntegrateError> {
        check_omega(omega)?;
        let forced = [
            Forced::forced(sys, ContactState::Free, omega)?,
            Forced::forced(sys, ContactState::Site1, omega)?,
            Forced::forced(sys, ContactState::Site2, omega)?,
        ];
        // At most 2n representatives per state (all eigenvalues real).
        let rmax = 2 * sys.ndof();
        let n2 = 2 * sys.ndof();
        let saltation = if sys.contact.damping != 0.0 {
            let mut e_c = DVector::zeros(sys.ndof());
            e_c[sys.contact.dof] = sys.contact.damping;
            Some(
                sys.mass
                    .clone()
                    .lu()
                    .solve(&e_c)
                    .ok_or_else(|| ModelError::Linalg("mass matrix is singular".into()))?,
            )
        } else {
            None
        };
        Ok(ExactIntegrator {
            sys: sys.clone(),
            omega,
            t_period: std::f64::consts::TAU / omega,
            forced,
            tables: Default::default(),
            z: vec![C64::new(0.0, 0.0); rmax],
            zr: vec![0.0; rmax],
            zi: vec![0.0; rmax],
            w: vec![C64::new(0.0, 0.0); rmax],
            wmag: vec![0.0; rmax],
            terms: ActiveTerms::new(rmax),
            yp: DVector::zeros(n2),
            r: DVector::zeros(n2),
            stm: None,
            stm_spare: None,
            stm_piece: DMatrix::zeros(n2, n2),
            stm_tmp: DMatrix::zeros(n2, n2),
            saltation,
            root_tol: ROOT_TOL_DEFAULT,
            signal: None,
            lanes: Lanes::new(rmax + 1),
            evaluations: 0,
            counters: SearchCounters::default(),
        })
    }

    /// Set the relative root tolerance `rtol` of the contact-switch search (default
    /// [`ROOT_TOL_DEFAULT`] = `16 eps`, the round-off level: switch times exact to round-off).
    ///
    /// The search stops approaching a root once the distance to the threshold satisfies
    /// `g <= rtol (S + max(x1, x2))`, `S` the magnitude of the terms of the contact-node sum, and
    /// then lands on the root by one Newton step `g / |g'|`. That step's time error is at most
    /// `M g^2 / (2 |g'|^3)` (`M` the bound on `|x_c''|`), quadratic in `rtol`; a looser `rtol`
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

    /// The relative root tolerance in use (default [`ROOT_TOL_DEFAULT`]).
    pub fn root_tol(&self) -> f64 {
        self.root_tol
    }

    /// The state table of contact state `s`, its eigendecomposition built on first use.
    ///
    /// # Errors
    /// [`IntegrateError::Model`] if the state's first-order matrix cannot be decomposed.
    pub fn try_table(&self, s: ContactState) -> Result<&StateTable, IntegrateError> {
        let i = s.index();
        self.tables[i]
            .get_or_init(|| StateTable::new(&self.sys, s, &self.forced[i]))
            .as_ref()
            .map_err(|e| IntegrateError::Model(e.clone()))
    }

    /// The state table of contact state `s`, its eigendecomposition built on first use (see
    /// [`ExactIntegrator::try_table`]).
    ///
    /// # Panics
    /// If the decomposition of `s` fails, which [`Integrator::step`] reports as an error the
    /// first time it enters `s`: call this for states the integrator has entered, or use
    /// [`ExactIntegrator::try_table`].
    pub fn table(&self, s: ContactState) -> &StateTable {
        match self.try_table(s) {
            Ok(t) => t,
            Err(e) => panic!("state table of {s:?}: {e}"),
        }
    }

    /// How many contact states have had their eigendecomposition built (at most 3): a state
    /// the run never enters is never decomposed.
    pub fn decomposed_states(&self) -> usize {
        self.tables.iter().filter(|t| t.get().is_some()).count()
    }

    /// Start (or stop) accumulating the state-transition matrix `Phi = d y(now) / d y(start)`
    /// over the following steps; starting resets it to the identity. Off by default: no
    /// Jacobian work is done unless asked.
    ///
    /// Across a contact switch `Phi` is multiplied by the saltation matrix
    /// `S = I + (f+ - f-) n^T / (n^T f-)` (`f-`, `f+` the vector fields before and after the
    /// switch, `n = (e_c, 0)` the normal of the threshold `x_c = +x1` or `-x2`, `n^T f- = v_c`):
    /// - undamped contact (the default): the elastic contact force vanishes on the threshold, so
    ///   `f+ = f-`, `S = I`, and `Phi` is continued without a jump (nothing is computed);
    /// - with the contact dashpot `c_d` ([`crate::model::Contact::damping`]) the force jumps by
    ///   `-c_d v_c e_c` on engaging and by `+c_d v_c e_c` on releasing, so
    ///   `f+ - f- = -+ c_d v_c (0, M^-1 e_c)` and `S = I -+ c_d (0, M^-1 e_c) (e_c, 0)^T`
    ///   (minus on engaging, plus on releasing; `v_c` cancels, so `S` stays bounded at grazing):
    ///   the velocity rows of `Phi` change by `-+ c_d M^-1 e_c` times its row `c`.
    ///
    /// The jump is applied at every switch, the last one included, so that `Phi` is the
    /// Jacobian of the state just after the final switch: projected along `f+` (the field of the
    /// new state) onto the section it equals the projection along `f-` without that jump, as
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

    /// The vector field `y' = A_s y + g_s + b cos(omega tau)` at `state` (eq. 1, first order);
    /// `b s(tau)` with a signal load ([`ExactIntegrator::with_signal`]).
    pub fn vector_field(&self, state: &State) -> DVector<f64> {
        let tab = &self.forced[state.contact.index()];
        let load = match &self.signal {
            Some(sl) => sl.signal.value(state.time.tau(self.t_period)),
            None => (self.omega * state.time.phase).cos(),
        };
        &tab.a * &state.y + &tab.g + &tab.b * load
    }

    /// Replace the harmonic load `f cos(omega tau)` by `f s(tau)`, `s` a sampled signal with
    /// first-order hold (`super::signal`, where the exact ramp piece is derived). Each sample
    /// time becomes an internal event ([`Step::Internal`]); `omega` keeps only its role of
    /// setting the period `T` of [`Time`] (the stroboscopic section).
    ///
    /// # Errors
    /// [`IntegrateError::Model`] if a state's stiffness matrix is singular.
    pub fn with_signal(mut self, signal: std::sync::Arc<Signal>) -> Result<Self, IntegrateError> {
        self.signal = Some(SignalLoad::new(&self.sys, signal)?);
        Ok(self)
    }

    /// The signal load, if one replaces the harmonic load.
    pub(crate) fn signal_load(&self) -> Option<&SignalLoad> {
        self.signal.as_ref()
    }

    /// The end of the current signal piece's sample interval (after [`Self::start_piece`]).
    fn sample_end(&self, state: &State) -> Option<Time> {
        let sl = self.signal.as_ref()?;
        let sig = &sl.signal;
        let k = sig.interval_of(state.time, self.t_period);
        (k + 1 < sig.samples().len()).then(|| sig.time_of(k + 1, self.t_period))
    }

    /// Multiply the accumulated STM by the piece's `Phi(s) = Re(V e^{Lambda s} V^-1)`.
    fn accumulate_stm(&mut self, st: ContactState, s: f64) {
        let Some(acc) = self.stm.as_mut() else { return };
        self.counters.stm_products += 1;
        STM_PRODUCTS_TOTAL.fetch_add(1, Ordering::Relaxed);
        let tab = built(&self.tables, st);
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

    /// Multiply the accumulated STM by the saltation matrix of a switch into `to` (see
    /// [`ExactIntegrator::track_stm`]); nothing for undamped contact.
    fn apply_saltation(&mut self, to: ContactState) {
        let (Some(acc), Some(m)) = (self.stm.as_mut(), self.saltation.as_ref()) else {
            return;
        };
        let n = m.len();
        let c = self.sys.contact.dof;
        // Engaging: S = I - c_d (0, M^-1 e_c) e_c^T; releasing: the opposite sign.
        let sign = if to == ContactState::Free { 1.0 } else { -1.0 };
        for j in 0..2 * n {
            let pc = sign * acc[(c, j)];
            for i in 0..n {
                acc[(n + i, j)] += m[i] * pc;
            }
        }
    }

    /// Start a piece at `state`: modal coordinates `z = V^-1 (y - y_p)`, contact-row weights `w`.
    fn start_piece(&mut self, state: &State) {
        self.counters.pieces += 1;
        self.counters.engaged_pieces += u64::from(state.contact != ContactState::Free);
        let tab = built(&self.tables, state.contact);
        if let Some(sl) = self.signal.as_mut() {
            sl.start(state.contact, state.time, self.t_period, &tab.y_const);
            self.yp.copy_from(&sl.p0);
        } else {
            tab.particular(self.omega * state.time.phase, &mut self.yp);
        }
        self.r.copy_from(&state.y);
        self.r -= &self.yp;
        let rcount = tab.lambda.len();
        // z = V^-1 r for all terms at once, each sum in index order (`lanes::modal_start`).
        tab.modal_coordinates(self.r.as_slice(), &mut self.zr, &mut self.zi, &mut self.z);
        for k in 0..rcount {
            let acc = self.z[k];
            self.w[k] = tab.xc_row[k] * acc * tab.weight[k];
            // |w_k| as sqrt(re^2 + im^2), not `hypot` (5.7 % of a chaotic run, measured): the
            // 1-2 ulps it may differ by are inside the padding of the bounds (module docs).
            self.wmag[k] = self.w[k].norm_sqr().sqrt();
        }
        self.terms.start(
            &tab.fast_first,
            &tab.lambda,
            &tab.lambda_abs2,
            &self.w,
            &self.wmag,
        );
    }

    /// Contact-node displacement, velocity and curvature bound at local time `s` of the piece
    /// started at phase `phase0` in state `st`. Successive calls within a piece must have
    /// non-decreasing `s`: a term below the drop level is dropped for the rest of the piece
    /// ([`ActiveTerms::accumulate`]).
    fn probe(&mut self, st: ContactState, phase0: f64, s: f64) -> Probe {
        self.evaluations += 1;
        self.counters.probes += 1;
        self.counters.engaged_probes += u64::from(st != ContactState::Free);
        let tab = built(&self.tables, st);
        let c = self.sys.contact.dof;
        let n = self.sys.ndof();
        // The transcendentals of every active term and of the load's phase (the last lane) at
        // once: e^{Re(lambda_k) s} and (sin, cos)(Im(lambda_k) s); at the piece's first probe
        // (s = 0) only the load's phase needs one (`Lanes::eval_probe`).
        let na = self.terms.n;
        let load_phase = self.omega * (phase0 + s);
        let lw = &mut self.lanes;
        self.terms.arguments(s, lw);
        lw.eval_probe(na, s, Some(load_phase));
        let e = C64::new(lw.cs[na], lw.sn[na]);
        let hx = tab.y_harm[c] * e;
        let hv = tab.y_harm[n + c] * e;
        let hmag = tab.hmag;
        let t = &self.terms;
        let mut acc = Sums {
            x: tab.y_const[c] + hx.re,
            v: hv.re,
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
        let Sums { x, v, curv, scale } = self.terms.accumulate(&self.lanes, acc);
        Probe { x, v, curv, scale }
    }

    /// Full state at local time `s` of the current piece into `out`.
    fn eval_state(&mut self, st: ContactState, phase0: f64, s: f64, out: &mut DVector<f64>) {
        let tab = built(&self.tables, st);
        match &self.signal {
            Some(sl) => sl.particular(s, out),
            None => tab.particular(self.omega * (phase0 + s), out),
        }
        // out += sum_k Re(V[., k] t_k), k in order (`lanes::modal_sum`).
        let (z, zr, zi) = (&self.z, &mut self.zr, &mut self.zi);
        tab.add_modal(&mut self.lanes, z, s, zr, zi, out.as_mut_slice());
    }
}

pub(crate) use super::root::safe_step;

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

/// The thresholds a state can cross: (distance g, its derivative, sigma, target state), where
/// `g = sigma x_c + const`.
fn thresholds(
    st: ContactState,
    x: f64,
    v: f64,
    gap1: f64,
    gap2: f64,
) -> [Option<(f64, f64, f64, ContactState)>; 2] {
    match st {
        ContactState::Free => [
            Some((gap1 - x, -v, -1.0, ContactState::Site1)),
            Some((x + gap2, v, 1.0, ContactState::Site2)),
        ],
        ContactState::Site1 => [Some((x - gap1, v, 1.0, ContactState::Free)), None],
        ContactState::Site2 => [Some((-gap2 - x, -v, -1.0, ContactState::Free)), None],
    }
}

impl Integrator for ExactIntegrator {
    fn system(&self) -> &System {
        &self.sys
    }

    fn omega(&self) -> f64 {
        self.omega
    }

    fn step(&mut self, state: &mut State, until: Time) -> Result<Step, IntegrateError> {
        clear_upper_vector_state();
        let mut s_end = state.time.until(until, self.t_period);
        if s_end <= 0.0 {
            return Ok(Step::Reached);
        }
        self.try_table(state.contact)?;
        self.start_piece(state);
        // A signal piece ends at the next sample time (an internal event, signal.rs docs).
        let sample_end = self.sample_end(state).filter(|&t| t < until);
        if let Some(t) = sample_end {
            s_end = state.time.until(t, self.t_period);
        }
        let st = state.contact;
        let phase0 = state.time.phase;
        let (gap1, gap2) = (self.sys.contact.gap1, self.sys.contact.gap2);
        // Smallest step taken when the safe step degenerates (exact tangency): a few ulps of tau.
        let h_min = 8.0 * f64::EPSILON * (1.0 + state.time.tau(self.t_period).abs());
        let finder = RootFinder {
            h_min,
            h_max: f64::INFINITY,
            max_steps: MAX_STEPS_PER_PIECE,
        };
        let tau0 = state.time.tau(self.t_period);
        let found = finder.first_root(0.0, s_end, |s| {
            let p = self.probe(st, phase0, s);
            if !(p.x.is_finite() && p.v.is_finite()) {
                return Err(IntegrateError::NonFinite { tau: tau0 + s });
            }
            // Root tolerance on g: by default the round-off level, a few ulps (16 eps) of the
            // largest term of the sum; looser when set by `with_root_tol`.
            let tol = self.root_tol * (p.scale + gap1.max(gap2));
            // Landing on a root: `g` at the tolerance, or the Newton step's error bracket below
            // the round-off of the switch's phase.
            let tol_t = f64::EPSILON * (phase0 + s).max(1.0);
            let mut sigmas = [0.0; 2];
            let mut sw = [None, None];
            for (i, t) in thresholds(st, p.x, p.v, gap1, gap2).into_iter().enumerate() {
                let Some((g, d, sigma, target)) = t else {
                    continue;
                };
                let landed = d < 0.0 && (g <= tol || newton_lands(g, d, p.curv, tol_t));
                sigmas[i] = sigma;
                sw[i] = Some(Switch {
                    g,
                    d,
                    safe: safe_step(g, d, p.curv),
                    land: landed.then(|| g.max(0.0) / -d),
                    target,
                });
            }
            // Refine (the split bound) only the threshold that limits the step, and another
            // only if the refined step passes its global one; not at all once the step reaches
            // the end of the interval.
            let mut refined = [false; 2];
            loop {
                let lim = (0..2)
                    .filter_map(|i| sw[i].map(|w: Switch<ContactState>| (i, w.safe)))
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                let Some((i, h)) = lim else { break };
                let Some(w) = sw[i].as_mut() else { break };
                if refined[i] || w.land.is_some() || s + h >= s_end {
                    break;
                }
                refined[i] = true;
                w.safe = split_safe_step(w.g, w.d, sigmas[i], p.curv, tol, &self.terms);
            }
            Ok(sw)
        })?;
        match found {
            Found::Root { s: se, target } => Ok(Step::Contact(
                self.apply_switch(state, st, target, phase0, se),
            )),
            Found::End => {
                // The whole remaining interval is free of crossings: land on `until` exactly.
                let mut y = std::mem::replace(&mut self.r, DVector::zeros(0));
                self.eval_state(st, phase0, s_end, &mut y);
                state.y.copy_from(&y);
                self.r = y;
                state.time = sample_end.unwrap_or(until);
                self.accumulate_stm(st, s_end);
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

impl ExactIntegrator {
    fn apply_switch(
        &mut self,
        state: &mut State,
        from: ContactState,
        to: ContactState,
        phase0: f64,
        se: f64,
    ) -> Event {
        let mut y = std::mem::replace(&mut self.r, DVector::zeros(0));
        self.eval_state(from, phase0, se, &mut y);
        state.y.copy_from(&y);
        self.r = y;
        self.accumulate_stm(from, se);
        self.apply_saltation(to);
        let c = self.sys.contact.dof;
        let n = self.sys.ndof();
        // The switch lies on the threshold; pin x_c there (a round-off change) so the new piece
        // starts exactly at g = 0.
        let thr = match (from, to) {
            (ContactState::Site1, _) | (_, ContactState::Site1) => self.sys.contact.gap1,
            _ => -self.sys.contact.gap2,
        };
        state.y[c] = thr;
        state.time = state.time.add(se, self.t_period);
        state.contact = to;
        Event::switch(from, to, state.time, self.t_period, thr, state.y[n + c])
    }
}
