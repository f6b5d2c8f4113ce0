//! Switches without their state: the transition products `P = V_B^-1 V_A` of the frequent
//! switches of a large many-site model, for the tasks that read only the switches' events
//! ([`ExactIntegrator::with_switch_states`]).
//!
//! A switch from state `A` to state `B` at local time `s_e` of a piece forms the state
//! `y = y_pA(s_e) + Re(V_A t)` (`t_k = z_k e^{lambda_k s_e}`, one product with `V_A`) and the
//! new piece's modal coordinates `z_B = V_B^-1 (y - y_pB(s_e))` (one with `V_B^-1`). On the
//! 80-element rod with 8 sites the two read 1.7 MB a switch from memory (~400 states visited,
//! 0.9 GB of tables), which is what its switch costs. When the task does not read the state at
//! a switch, the two products are one:
//!
//! ```text
//! z_B = P t + V_B^-1 (y_cA - y_cB) + V_B^-1 Re((Y_A - Y_B) e^{i theta}) + (g - x_d) V_B^-1 e_d,
//! ```
//!
//! with `P = V_B^-1 V_A` in the real form of both bases (per representative its real part, and
//! its imaginary part where the eigenvector is complex: `2n` numbers either side), the
//! particular solutions' constant and harmonic parts, and the pin of the switching site on its
//! threshold `g` (`x_d` the site's displacement from `t`, as the full switch pins `y[d]`). The
//! event's velocity and the simultaneous-crossing test take every site's `x`, `v` from `t` and
//! the product's rows of `V_A` at the sites. The result is the full switch's up to rounding
//! (the sums are taken in another order).
//!
//! A product costs `O((2n)^3)` and its bytes (`8 (2n)^2`, 840 kB at 80 elements) to keep, so
//! it is built only for a transition taken [`ADMIT`] times, and the products held are bounded
//! by [`PRODUCTS_BYTES`] (a fixed figure, [`ExactIntegrator::with_products_bytes`] for another;
//! a product not used for [`RETIRE_AFTER`] switches out).

use super::super::{Event, EventKind, IntegrateError, State};
use super::{ExactIntegrator, Forced, StateTable, C64};
use crate::integrate::terms::DROP;
use crate::model::{FaceId, FaceSet, Side};
use nalgebra::{DMatrix, DVector};
use std::collections::HashMap;

/// A transition's uses (since its product was last retired) before its product is built: a
/// product costs about as much as 50 switches of the 80-element 8-site rod (6.4 ms) and saves
/// about a third of one, so only a frequent transition pays for it (measured on that rod: 16,
/// 64 and 256 gave 4.2, 4.1 and 4.5 ms a period, docs/performance.md).
pub(super) const ADMIT: u32 = 64;

/// The bytes of transition products one integrator holds at most (512 MiB: ~600 products of
/// the 80-element rod, 60 of the largest beam). A fixed figure, not a share of the table bound,
/// so that which switches take a product depends on the run alone: the table bound changes
/// time and memory, never an output.
pub const PRODUCTS_BYTES: usize = 512 << 20;

/// A product not used in this many product-eligible switches is dropped (its transition
/// counted again from zero), so that the frequent transitions of the run's later stretches
/// find room under [`PRODUCTS_BYTES`].
pub(super) const RETIRE_AFTER: u64 = 1 << 14;

/// Distinct transitions counted at most (24 MiB of counters); a transition first seen beyond
/// it is never given a product.
const MAX_COUNTED: usize = 1 << 20;

/// Smallest first-order dimension `2n` that gets products: below it the tables stay in cache
/// and the two products of a switch cost less than the bookkeeping.
pub(super) const MIN_DIM: usize = 128;

/// One transition's product and the vectors of its switch (module docs), all in the real forms
/// of the two bases.
#[derive(Debug, Clone)]
pub(super) struct Product {
    /// `P = V_B^-1 V_A` (`2n x 2n`, column-major).
    p: DMatrix<f64>,
    /// `V_B^-1 (y_cA - y_cB)`, `V_B^-1 Re(Y_A - Y_B)`, `-V_B^-1 Im(Y_A - Y_B)` and the column
    /// `V_B^-1 e_d` of the switching site's dof.
    c_const: Vec<f64>,
    c_cos: Vec<f64>,
    c_sin: Vec<f64>,
    pin: Vec<f64>,
    /// Per site `j`: rows `2 j` and `2 j + 1` (row-major, `2n` each) hold the rows of `V_A` at
    /// its dof and at its velocity (real form of `A`).
    site_rows: Vec<f64>,
    /// `max_i |V_A[i, c]|` per column `c` of the real form: a term `u_c` moves the state at the
    /// switch by at most `|u_c|` times it (the terms left out, [`kept_columns`]).
    col_norm: Vec<f64>,
    /// The representatives of `A` and of `B` whose eigenvectors are complex (their imaginary
    /// parts follow the real parts of all representatives in the real forms).
    im_a: Vec<usize>,
    im_b: Vec<usize>,
    /// The representatives of `B`.
    rb: usize,
}

/// An upper bound on [`Product::bytes`] for `2n = n2` and `sites` sites (every
/// representative's eigenvector taken complex), known before the product is built, so that a
/// product that would not fit under [`PRODUCTS_BYTES`] is not built only to be dropped.
fn bytes_bound(n2: usize, sites: usize) -> usize {
    8 * (n2 * n2 + 5 * n2 + 2 * sites * n2)
        + std::mem::size_of::<usize>() * 2 * n2
        + std::mem::size_of::<Product>()
}

impl Product {
    /// The bytes it holds.
    fn bytes(&self) -> usize {
        8 * (self.p.len() + 5 * self.pin.len() + self.site_rows.len())
            + std::mem::size_of::<usize>() * (self.im_a.len() + self.im_b.len())
            + std::mem::size_of::<Product>()
    }
}

/// The product of the switch from `a` to `b` of the face at dof `dof` (`n` dofs, the sites'
/// dofs `site_dofs`); `None` when a real form is not `2n` numbers (an eigenvector basis the
/// real form does not hold).
fn build(
    a: &StateTable,
    b: &StateTable,
    dof: usize,
    n: usize,
    site_dofs: &[usize],
) -> Option<Product> {
    let n2 = 2 * n;
    let ((im_a, place_a), (im_b, place_b)) = (a.complex_reps(), b.complex_reps());
    let (ra, rb) = (a.lambda.len(), b.lambda.len());
    if ra + im_a.len() != n2 || rb + im_b.len() != n2 {
        return None;
    }
    // V_A in real form: column k the real part of eigenvector k, column ra + q minus the
    // imaginary part of eigenvector im_a[q] (`Re(V t) = Re V Re t - Im V Im t`).
    let mut va = DMatrix::zeros(n2, n2);
    a.eigen.vcols.for_each(|k, i, v| {
        va[(i, k)] = v.re;
        if let Some(q) = place_a[k] {
            va[(i, ra + q)] = -v.im;
        }
    });
    // V_B^-1 in real form: row k the real part of row k, row rb + q the imaginary part of row
    // im_b[q] (`z = V^-1 b` for a real `b`).
    let mut wb = DMatrix::zeros(n2, n2);
    b.eigen.vinv_t.for_each(|i, k, v| {
        wb[(k, i)] = v.re;
        if let Some(q) = place_b[k] {
            wb[(rb + q, i)] = v.im;
        }
    });
    let p = &wb * &va;
    let apply = |v: &dyn Fn(usize) -> f64| -> Vec<f64> {
        (0..n2)
            .map(|c| (0..n2).map(|i| wb[(c, i)] * v(i)).sum())
            .collect()
    };
    let c_const = apply(&|i| a.y_const[i] - b.y_const[i]);
    let c_cos = apply(&|i| (a.y_harm[i] - b.y_harm[i]).re);
    let c_sin = apply(&|i| -(a.y_harm[i] - b.y_harm[i]).im);
    let pin = (0..n2).map(|c| wb[(c, dof)]).collect();
    let col_norm = (0..n2).map(|c| va.column(c).amax()).collect();
    // Row-major: per site its displacement row, then its velocity row.
    let site_rows = site_dofs
        .iter()
        .flat_map(|&d| [d, n + d])
        .flat_map(|i| (0..n2).map(move |c| (i, c)))
        .map(|(i, c)| va[(i, c)])
        .collect();
    Some(Product {
        p,
        c_const,
        c_cos,
        c_sin,
        pin,
        site_rows,
        col_norm,
        im_a,
        im_b,
        rb,
    })
}

/// A transition's entry: its uses so far, and its product once built.
#[derive(Debug, Clone, Default)]
struct Entry {
    uses: u32,
    last: u64,
    product: Option<Box<Product>>,
    /// Its product could not be built (a real form not of `2n` numbers, a table that failed):
    /// never tried again, so a failure costs one attempt, not one a switch.
    unbuildable: bool,
}

/// The transitions seen and the products held (module docs).
#[derive(Debug, Clone)]
pub(super) struct Products {
    map: HashMap<(FaceSet, usize), Entry>,
    held: usize,
    /// The bytes `held` may reach ([`PRODUCTS_BYTES`] unless set otherwise).
    cap: usize,
    clock: u64,
    /// The columns a switch keeps ([`kept_columns`]; scratch).
    kept: Vec<usize>,
}

impl Default for Products {
    fn default() -> Products {
        Products {
            map: HashMap::new(),
            held: 0,
            cap: PRODUCTS_BYTES,
            clock: 0,
            kept: Vec::new(),
        }
    }
}

impl Products {
    /// Drop the products not used since `clock - RETIRE_AFTER`, every `RETIRE_AFTER` ticks.
    fn retire(&mut self) {
        if self.clock % RETIRE_AFTER != 0 {
            return;
        }
        let since = self.clock.saturating_sub(RETIRE_AFTER);
        let mut freed = 0;
        for e in self.map.values_mut() {
            if e.last < since {
                if let Some(p) = e.product.take() {
                    freed += p.bytes();
                }
                e.uses = 0;
            }
        }
        self.held -= freed;
    }
}

/// The columns `c` of the real form whose term `u_c` can move the state at the switch by more
/// than [`DROP`] of the terms' own bound `sum_c |u_c| col_norm_c` (the relative size below which
/// the piece's sums drop a decayed term, `terms::DROP`): about 130 of the 324 of the 80-element
/// rod with 8 sites, of which ~117 are exactly zero (underflowed) and ~75 more below it.
fn kept_columns(u: &[f64], col_norm: &[f64], kept: &mut Vec<usize>) {
    let scale: f64 = u.iter().zip(col_norm).map(|(a, b)| a.abs() * b).sum();
    kept.clear();
    let floor = DROP * scale;
    kept.extend(
        u.iter()
            .zip(col_norm)
            .enumerate()
            .filter(|(_, (a, b))| **a != 0.0 && a.abs() * **b > floor)
            .map(|(c, _)| c),
    );
}

/// `out += P u` over the columns `kept` of `P` (column-major, `out.len()` rows), by four
/// columns at a time.
#[inline(always)]
fn add_product_body(p: &[f64], u: &[f64], kept: &[usize], out: &mut [f64]) {
    let m = out.len();
    let col = |c: usize| &p[c * m..(c + 1) * m];
    let mut fours = kept.chunks_exact(4);
    for k in &mut fours {
        let (p0, p1, p2, p3) = (col(k[0]), col(k[1]), col(k[2]), col(k[3]));
        let (u0, u1, u2, u3) = (u[k[0]], u[k[1]], u[k[2]], u[k[3]]);
        for i in 0..m {
            out[i] += p0[i] * u0 + p1[i] * u1 + p2[i] * u2 + p3[i] * u3;
        }
    }
    for &c in fours.remainder() {
        let uc = u[c];
        for (o, &pv) in out.iter_mut().zip(col(c)) {
            *o += pv * uc;
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn add_product_avx2(p: &[f64], u: &[f64], kept: &[usize], out: &mut [f64]) {
    add_product_body(p, u, kept, out)
}

/// [`add_product_body`] by the widest build the CPU runs.
fn add_product(p: &[f64], u: &[f64], kept: &[usize], out: &mut [f64]) {
    debug_assert!(p.len() == u.len() * out.len());
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, the only feature the function is compiled for.
            return unsafe { add_product_avx2(p, u, kept, out) };
        }
    }
    add_product_body(p, u, kept, out)
}

/// A site's `x` and `v` at the switch, from the terms `u` (real form of `A`) of the columns
/// `kept` and the particular solution `yp` at the switch.
fn site_values(
    pr: &Product,
    u: &[f64],
    kept: &[usize],
    j: usize,
    (xp, vp): (f64, f64),
) -> (f64, f64) {
    let n2 = u.len();
    let rows = &pr.site_rows[2 * j * n2..(2 * j + 2) * n2];
    let (rx, rv) = rows.split_at(n2);
    let (mut x, mut v) = (xp, vp);
    for &c in kept {
        x += rx[c] * u[c];
        v += rv[c] * u[c];
    }
    (x, v)
}

impl ExactIntegrator {
    /// Whether the caller reads the state at a contact switch (default `true`;
    /// [`super::super::Integrator::set_switch_states`] as a builder). With `false`, a many-site
    /// model of `2n >= 128` takes its frequent switches by their transition products (the module
    /// docs of `products`): the state at such a [`super::Step::Contact`] is left unformed (every
    /// entry `NaN`) and the next step continues from the integrator's own record of it; the
    /// events, and the states at `until`, are formed as always, the same to round-off
    /// (`tests/integrate/switch_products.rs`). A state the caller changed in between (or any
    /// other state) is taken as given. Memory: at most [`PRODUCTS_BYTES`] of products.
    pub fn with_switch_states(mut self, wanted: bool) -> ExactIntegrator {
        self.switch_states = wanted;
        self
    }

    /// Bound the bytes of transition products held to `bytes` (default [`PRODUCTS_BYTES`]; 0
    /// takes every switch in full). A product whose bytes would not fit is not built; which
    /// switches take a product, and so an output's last bits, depends on this bound.
    pub fn with_products_bytes(mut self, bytes: usize) -> ExactIntegrator {
        self.products.cap = bytes;
        self
    }

    /// Whether `state` is the one a switch by product left unformed (its `z` in place).
    fn is_pending(&self, state: &State) -> bool {
        self.pending == Some((state.time, state.faces)) && state.y[0].is_nan()
    }

    /// [`Self::is_pending`], the record cleared (a piece starts from `state`).
    pub(super) fn take_pending(&mut self, state: &State) -> bool {
        let pending = self.is_pending(state);
        self.pending = None;
        pending
    }

    /// The product of the switch of `face` from the state of table `ti` to `to`, the table of
    /// `to` taken from the index or built aside (the same bits, `super::store`), so that the
    /// products do not depend on the tables the bound holds.
    fn build_product(&mut self, ti: usize, to: FaceSet, face: FaceId) -> Option<Product> {
        let n = self.sys.ndof();
        let dofs: Vec<usize> = self.sys.sites.iter().map(|s| s.dof).collect();
        let dof = self.sys.sites[face.site].dof;
        match self.index.get(&to) {
            Some(&tb) => build(&self.tables[ti], &self.tables[tb], dof, n, &dofs),
            None => {
                let base = self.first_order.as_ref()?;
                let f = Forced::with_base(&self.sys, base, to, self.omega).ok()?;
                let tb = StateTable::new(&self.sys, to, f).ok()?;
                build(&self.tables[ti], &tb, dof, n, &dofs)
            }
        }
    }

    /// Form the state a switch by product left unformed (its `z` in place), when a step of
    /// zero length would otherwise return it so: a switch found at the very end of a step.
    pub(super) fn form_pending(&mut self, state: &mut State) -> Result<(), IntegrateError> {
        if !self.is_pending(state) {
            return Ok(());
        }
        let ti = self.table_index(state.faces)?;
        let mut y = std::mem::replace(&mut self.r, DVector::zeros(0));
        self.eval_state(ti, state.time.phase, 0.0, &mut y);
        state.y.copy_from(&y);
        self.r = y;
        Ok(())
    }

    /// The switch of `face` at local time `se` of the piece with table `ti` without forming the
    /// state ([`super::products`]'s module docs), or `None` (nothing changed) where it does not
    /// apply: states at switches wanted, a tracked STM, a signal load, a small model, a
    /// simultaneous crossing, a transition not yet frequent, the new state's table not held.
    pub(super) fn switch_by_product(
        &mut self,
        state: &mut State,
        ti: usize,
        face: FaceId,
        phase0: f64,
        se: f64,
    ) -> Option<Event> {
        let n = self.sys.ndof();
        if self.switch_states
            || self.slots.len <= 2
            || self.stm.is_some()
            || self.signal.is_some()
            || 2 * n < MIN_DIM
        {
            return None;
        }
        let from = state.faces;
        let to = from.toggled_face(face);
        let key = (from, face.slot());
        self.products.clock += 1;
        self.products.retire();
        let clock = self.products.clock;
        if self.products.map.len() >= MAX_COUNTED && !self.products.map.contains_key(&key) {
            return None;
        }
        let entry = self.products.map.entry(key).or_default();
        entry.uses = entry.uses.saturating_add(1);
        entry.last = clock;
        if entry.product.is_none() {
            let room = self.products.cap.saturating_sub(self.products.held);
            let unwanted = entry.uses < ADMIT || entry.unbuildable;
            if unwanted || bytes_bound(2 * n, self.sys.sites.len()) > room {
                return None;
            }
            self.counters.products_built += 1;
            let Some(pr) = self.build_product(ti, to, face) else {
                self.products.map.entry(key).or_default().unbuildable = true;
                return None;
            };
            let bytes = pr.bytes();
            if bytes > room {
                // Not reached: `bytes_bound` bounds `bytes` (kept so the cap holds regardless,
                // and the transition not built again).
                self.products.map.entry(key).or_default().unbuildable = true;
                return None;
            }
            self.products.held += bytes;
            if let Some(e) = self.products.map.get_mut(&key) {
                e.product = Some(Box::new(pr));
            }
        }
        let pr = self.products.map.get(&key)?.product.as_deref()?;
        // The terms at the switch, in the real form of A.
        let tab = &self.tables[ti];
        let ra = tab.lambda.len();
        let theta = self.omega * (phase0 + se);
        self.lanes.modal(&tab.lambda, se);
        let u = &mut self.zr;
        let parts = u[..ra].iter_mut().zip(&mut self.zi[..ra]);
        for (k, (re, im)) in parts.enumerate() {
            let t = self.z[k] * self.lanes.term(k) * tab.eigen.weight[k];
            *re = t.re;
            *im = t.im;
        }
        for (q, &k) in pr.im_a.iter().enumerate() {
            u[ra + q] = self.zi[k];
        }
        let u = &self.zr[..2 * n];
        let mut kept = std::mem::take(&mut self.products.kept);
        kept_columns(u, &pr.col_norm, &mut kept);
        let kept_cols = &kept[..];
        let ph = C64::from_polar(1.0, theta);
        let yp = |i: usize| tab.y_const[i] + (tab.y_harm[i] * ph).re;
        // Every site's x, v at the switch; a simultaneous crossing takes the full switch.
        let s_face = self.sys.sites[face.site];
        let (xf, vf) = site_values(
            pr,
            u,
            kept_cols,
            face.site,
            (yp(s_face.dof), yp(n + s_face.dof)),
        );
        let simultaneous = self.sys.sites.iter().enumerate().any(|(j, s)| {
            let (x, v) = site_values(pr, u, kept_cols, j, (yp(s.dof), yp(n + s.dof)));
            let tol = self.root_tol * (self.probes[j].scale + self.gap_scale[j]);
            super::search::watched(s, j, from, x, v)
                .into_iter()
                .any(|(sd, t)| {
                    t.is_some_and(|(g, d, _)| FaceId::new(j, sd) != face && g <= tol && d < 0.0)
                })
        });
        if simultaneous {
            self.products.kept = kept;
            return None;
        }
        // z_B = P u + the particular parts + the pin (module docs).
        let thr = match face.side {
            Side::Pos => s_face.face(Side::Pos).map_or(f64::NAN, |f| f.gap),
            Side::Neg => -s_face.face(Side::Neg).map_or(f64::NAN, |f| f.gap),
        };
        let (c, s) = (theta.cos(), theta.sin());
        let out = &mut self.r;
        let delta = thr - xf;
        for i in 0..2 * n {
            out[i] = pr.c_const[i] + pr.c_cos[i] * c + pr.c_sin[i] * s + pr.pin[i] * delta;
        }
        add_product(
            pr.p.as_slice(),
            u,
            kept_cols,
            &mut out.as_mut_slice()[..2 * n],
        );
        self.products.kept = kept;
        let rb = pr.rb;
        for k in 0..rb {
            self.z[k] = C64::new(out[k], 0.0);
        }
        for (q, &k) in pr.im_b.iter().enumerate() {
            self.z[k].im = out[rb + q];
        }
        self.counters.product_switches += 1;
        // The event and the new state, its `y` not formed (NaN).
        state.time = state.time.add(se, self.t_period);
        let kind = if from.contains(face) {
            EventKind::Leave
        } else {
            EventKind::Enter
        };
        self.events.push(Event {
            time: state.time,
            tau: state.time.tau(self.t_period),
            face,
            kind,
            x: thr,
            v: vf,
        });
        state.faces = to;
        state.y.fill(f64::NAN);
        self.pending = Some((state.time, to));
        // The new state's table: `step` finds it (or builds it) from the index.
        self.current = None;
        Some(self.events[0])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A product of `2n = n2` with no complex representative, for the bookkeeping alone.
    fn product(n2: usize) -> Box<Product> {
        Box::new(Product {
            p: DMatrix::zeros(n2, n2),
            c_const: vec![0.0; n2],
            c_cos: vec![0.0; n2],
            c_sin: vec![0.0; n2],
            pin: vec![0.0; n2],
            site_rows: vec![0.0; 2 * n2],
            col_norm: vec![0.0; n2],
            im_a: Vec::new(),
            im_b: Vec::new(),
            rb: n2,
        })
    }

    /// Every [`RETIRE_AFTER`] ticks the products not used in the last `RETIRE_AFTER` are dropped,
    /// their bytes returned and their transitions counted again from zero; a product used since
    /// is kept, and a transition that could not be built stays so.
    #[test]
    fn retire_drops_the_products_unused_for_a_window() {
        let mut pr = Products::default();
        let (old, recent, failed) = ((FaceSet(1), 0), (FaceSet(2), 1), (FaceSet(3), 2));
        for (key, last, built) in [
            (old, 5, true),
            (recent, RETIRE_AFTER + 7, true),
            (failed, 1, false),
        ] {
            let product = built.then(|| product(8));
            pr.held += product.as_ref().map_or(0, |p| p.bytes());
            let entry = Entry {
                uses: 99,
                last,
                product,
                unbuildable: !built,
            };
            pr.map.insert(key, entry);
        }
        assert!(product(8).bytes() <= bytes_bound(8, 1));
        let one = product(8).bytes();
        assert_eq!(pr.held, 2 * one);
        // Not at a multiple of RETIRE_AFTER: nothing happens.
        pr.clock = 2 * RETIRE_AFTER - 1;
        pr.retire();
        assert_eq!(pr.held, 2 * one);
        pr.clock = 2 * RETIRE_AFTER;
        pr.retire();
        assert_eq!(pr.held, one, "the old product's bytes returned");
        let e = &pr.map[&old];
        assert!(e.product.is_none() && e.uses == 0);
        let e = &pr.map[&recent];
        assert!(e.product.is_some() && e.uses == 99);
        assert!(
            pr.map[&failed].unbuildable,
            "a failed build is not tried again"
        );
    }
}
