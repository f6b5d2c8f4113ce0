//! Per-contact-state tables of the exact integrator ([`super::exact`]), built on the state's
//! first entry and kept by the integrator: the first-order matrix `A_s`, its particular solution
//! for the harmonic load (where an undamped resonance of the state is found), the balanced
//! eigendecomposition `A_s = V Lambda V^-1`, and per site the row of `V` at the site's dof (the
//! coefficients of the site's displacement in the piece's sum). The equations are in
//! `exact.rs`'s module docs.
//!
//! # The eigendecompositions are shared
//! `A_s` does not depend on the forcing frequency (time is scaled by `omega0`, the load enters
//! only the particular solution), so a continuation in omega, a bifurcation diagram or a
//! calibration would decompose the same matrix once per omega: in `calibrate` faer's
//! eigendecomposition and the inverse of `V` were ~55 % of the run (perf). [`eigen_of`] keeps
//! the decompositions of the most recently used matrices in a process-wide cache keyed by the
//! exact bits of `A_s`, so a second integrator of the same model at another
//! omega reuses them. The decomposition is a deterministic function of those bits, so a reused
//! one is bit for bit the one that would be computed (`tests::cached_equals_computed`). The
//! cache is bounded by [`EIGEN_CACHE_BYTES`] (least recently used out); a failed decomposition is not
//! kept. [`eigendecompositions_total`] counts the decompositions actually computed.
//!
//! The rows of `V^-1` come from [`super::vinv`]: the complex inverse below 64 state rows (every
//! output of the small models as it was), the real basis of the eigenvectors from there on.

use super::lanes::Lanes;
use super::panel::{modal_start, modal_sum, Panel};
use super::vinv::rep_rows;
use crate::model::{FaceSet, FirstOrderBase, ModelError, System, RESONANCE_LIMIT};
use nalgebra::{Complex, DMatrix, DVector};
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

type C64 = Complex<f64>;

/// Per contact state and omega: the first-order system and its particular solution. Cheap next
/// to the eigendecomposition, and it is where an undamped resonance of the state is found.
#[derive(Debug, Clone)]
pub(crate) struct Forced {
    pub(crate) a: DMatrix<f64>,
    pub(crate) g: DVector<f64>,
    pub(crate) b: DVector<f64>,
    pub(crate) y_const: DVector<f64>,
    pub(crate) y_harm: DVector<C64>,
}

/// Per contact state: the folded eigendecomposition (shared with the process-wide cache), the
/// particular solution, and per site the coefficients of its dof.
#[derive(Debug, Clone)]
pub struct StateTable {
    /// The engaged faces of the state.
    pub faces: FaceSet,
    /// The part that depends only on `A_s`, shared with the process-wide cache and with every
    /// other table of the same `A_s` (the two sides of a site give the same matrix).
    pub(crate) eigen: Arc<Eigen>,
    /// Representative eigenvalues (real ones and those with `Im > 0`; a copy of the shared
    /// decomposition's).
    pub lambda: Vec<C64>,
    /// Constant part of the particular solution, `-A_s^-1 g_s` (2n).
    pub y_const: DVector<f64>,
    /// Harmonic amplitude `Y` of the particular solution (2n).
    pub y_harm: DVector<C64>,
    /// Constant load `g_s` of the first-order system (contact pre-load, 2n).
    pub g: DVector<f64>,
    /// Harmonic load amplitude `b` of the first-order system (`M^-1 f` in the velocity rows).
    pub b: DVector<f64>,
    /// Per site: `|Y_d|`, the amplitude of the harmonic response at the site's dof.
    pub(crate) hmag: Vec<f64>,
    /// Per site: the row of the eigenvectors at the site's dof, `V[d, j]`.
    pub(crate) rows: Vec<Vec<C64>>,
    /// Per site: the same row in the order `Eigen::fast_first`, by real and imaginary parts,
    /// padded with zeros to whole blocks of lanes: what a piece start reads contiguously
    /// (`super::terms::ActiveTerms::start`).
    pub(crate) ff_rows: Vec<[Vec<f64>; 2]>,
    /// The particular solution of a signal load in this state (`super::signal`), when the
    /// integrator has one.
    pub(crate) signal: Option<super::signal::SignalTerms>,
}

impl StateTable {
    /// Weight of each representative: 1 for a real eigenvalue, 2 for a conjugate pair.
    pub fn weight(&self) -> &[f64] {
        &self.eigen.weight
    }

    /// The first-order matrix `A_s` (2n x 2n).
    pub fn a(&self) -> &DMatrix<f64> {
        &self.eigen.a
    }

    /// `V[i, k]`: row `i` (of 2n) of the eigenvector of representative `k`.
    pub fn vcol(&self, i: usize, k: usize) -> C64 {
        let e = &self.eigen;
        e.vcols.get(k, i)
    }

    /// `V^-1[k, i]`: column `i` (of 2n) of the row of `V^-1` of representative `k`.
    pub fn vinv(&self, k: usize, i: usize) -> C64 {
        let e = &self.eigen;
        e.vinv_t.get(i, k)
    }

    /// The representatives whose eigenvector or row of `V^-1` has an imaginary part, and per
    /// representative its place among them (one pass over each panel): the imaginary halves of
    /// the real forms of `V` and `V^-1`.
    pub(crate) fn complex_reps(&self) -> (Vec<usize>, Vec<Option<usize>>) {
        let mut complex = vec![false; self.lambda.len()];
        self.eigen
            .vcols
            .for_each(|k, _, v| complex[k] |= v.im != 0.0);
        self.eigen
            .vinv_t
            .for_each(|_, k, v| complex[k] |= v.im != 0.0);
        let reps: Vec<usize> = (0..complex.len()).filter(|&k| complex[k]).collect();
        let mut place = vec![None; complex.len()];
        for (q, &k) in reps.iter().enumerate() {
            place[k] = Some(q);
        }
        (reps, place)
    }
}

/// Upper bound on the bytes `eigen_of`'s cache holds, decompositions and their keys (`A_s`)
/// (64 MiB: an entry of the 32-element beam, 2n = 132, r = 66, is ~420 kB, so about 160
/// states; of the 80-element one ~2.5 MB, 26 states; of the 4-element one ~2.6 kB); the least
/// recently used entries are dropped first.
pub const EIGEN_CACHE_BYTES: usize = 64 << 20;

/// The cache's bound in force: a quarter of the per-integrator table bound
/// ([`super::exact::set_default_table_mib`]), at least [`EIGEN_CACHE_BYTES`] (which is the
/// quarter of the default bound, 256 MiB).
static EIGEN_CACHE_BUDGET: AtomicUsize = AtomicUsize::new(EIGEN_CACHE_BYTES);

/// The bound of the process-wide eigendecomposition cache in force (bytes).
pub fn eigen_cache_bytes() -> usize {
    EIGEN_CACHE_BUDGET.load(Ordering::Relaxed)
}

/// Let the cache hold a quarter of one integrator's table bound `table_bytes` (the set bound of
/// a process, `VIBROIMPACT_TABLE_MIB`), at least [`EIGEN_CACHE_BYTES`]: with a large bound the
/// integrators of other omegas and worker threads then find the states one of them decomposed
/// (docs/performance.md, "The cache follows the table bound").
pub(crate) fn follow_table_bound(table_bytes: usize) {
    EIGEN_CACHE_BUDGET.store(eigen_cache_for(table_bytes), Ordering::Relaxed);
}

/// The cache's bound when one integrator's table bound is `table_bytes`: a quarter of it, at
/// least [`EIGEN_CACHE_BYTES`] (what [`super::exact::set_default_table_mib`] sets; the memory
/// each task states, `scene::memory`).
pub fn eigen_cache_for(table_bytes: usize) -> usize {
    (table_bytes / 4).max(EIGEN_CACHE_BYTES)
}

/// The part of a state table that depends only on `A_s`: `A_s` itself (the cache's key) and its
/// folded eigendecomposition. `V` and `V^-1` are held once, by real and imaginary parts in the
/// order the piece's loops read them ([`StateTable::vcol`], [`StateTable::vinv`] give an entry).
#[derive(Debug)]
pub(crate) struct Eigen {
    /// The first-order matrix `A_s` (2n x 2n).
    pub(crate) a: DMatrix<f64>,
    /// Representative eigenvalues (real ones and those with `Im > 0`).
    pub(crate) lambda: Vec<C64>,
    /// Weight of each representative: 1 for a real eigenvalue, 2 for a conjugate pair.
    pub(crate) weight: Vec<f64>,
    /// The weights in the order `fast_first`, padded with zeros to whole blocks of lanes.
    pub(crate) ff_weight: Vec<f64>,
    /// `V^-1` transposed: column `i` (of 2n) holds `V^-1[k, i]` for the representatives `k`;
    /// the modal start of a piece sums over `i` for all `k` at once
    /// ([`super::panel::modal_start`], whose layout it is).
    pub(crate) vinv_t: Panel,
    /// The representatives' eigenvectors: column `k` holds `V[i, k]`, `i < 2n`; the state at a
    /// piece end ([`super::panel::modal_sum`]).
    pub(crate) vcols: Panel,
    /// Representatives ordered by `|lambda|` descending (fastest first), for the split bound.
    pub(crate) fast_first: Vec<usize>,
    /// `Re lambda`, `Im lambda` and `|lambda|^2` in the order `fast_first`, as every site's
    /// terms take them at a piece start (`super::terms::ActiveTerms::start`).
    pub(crate) ff_re: Vec<f64>,
    pub(crate) ff_im: Vec<f64>,
    pub(crate) ff_abs2: Vec<f64>,
}

impl Eigen {
    /// The bytes it holds, `A_s` (the key) included: `(2n)^2` words of `A_s` and, of `V` and
    /// `V^-1`, `4 (2n)` per complex representative and `2 (2n)` per real one (real chunks,
    /// [`Panel`]; 2.5 MB at 80 elements, `2n = 324`).
    pub(crate) fn bytes(&self) -> usize {
        std::mem::size_of::<f64>() * (self.a.len() + self.vinv_t.len() + self.vcols.len())
            + 64 * self.lambda.len()
            + std::mem::size_of::<Eigen>()
    }

    /// Whether `a` is bit for bit this entry's `A_s`.
    fn is_of(&self, a: &DMatrix<f64>) -> bool {
        self.a.shape() == a.shape()
            && self
                .a
                .iter()
                .zip(a.iter())
                .all(|(x, y)| x.to_bits() == y.to_bits())
    }
}

/// Cache key: a hash of the bits of `A_s`; an entry is taken only if its own `A_s` is bit for
/// bit the one asked for ([`Eigen::is_of`]), so a collision costs a decomposition, never a
/// wrong one.
fn key_of(a: &DMatrix<f64>) -> u64 {
    use std::hash::Hasher;
    let mut h = std::collections::hash_map::DefaultHasher::new();
    h.write_usize(a.nrows());
    for x in a.iter() {
        h.write_u64(x.to_bits());
    }
    h.finish()
}

/// The process-wide cache of decompositions, least recently used out.
#[derive(Default)]
struct EigenCache {
    /// Per key: the entries of that hash and the clock of their last use.
    map: HashMap<u64, Vec<(Arc<Eigen>, u64)>>,
    clock: u64,
    bytes: usize,
    entries: usize,
}

impl EigenCache {
    /// The entry of `a`, marked as used now.
    fn get(&mut self, key: u64, a: &DMatrix<f64>) -> Option<Arc<Eigen>> {
        self.clock += 1;
        let clock = self.clock;
        let (e, last) = self
            .map
            .get_mut(&key)?
            .iter_mut()
            .find(|(e, _)| e.is_of(a))?;
        *last = clock;
        Some(Arc::clone(e))
    }

    /// Keep `e` under `key` (unless present), then drop the least recently used entries while
    /// the held bytes exceed `budget` (never the newest: one entry larger than the budget stays
    /// alone).
    fn insert(&mut self, key: u64, e: &Arc<Eigen>, budget: usize) {
        if self.get(key, &e.a).is_some() {
            return;
        }
        self.bytes += e.bytes();
        self.entries += 1;
        let clock = self.clock;
        self.map
            .entry(key)
            .or_default()
            .push((Arc::clone(e), clock));
        while self.bytes > budget && self.entries > 1 {
            let Some((k, j)) = self
                .map
                .iter()
                .flat_map(|(k, v)| v.iter().enumerate().map(move |(j, (_, t))| (*t, *k, j)))
                .min()
                .map(|(_, k, j)| (k, j))
            else {
                break;
            };
            let Some(v) = self.map.get_mut(&k) else { break };
            let (old, _) = v.swap_remove(j);
            if v.is_empty() {
                self.map.remove(&k);
            }
            self.bytes -= old.bytes();
            self.entries -= 1;
        }
    }
}

fn eigen_cache() -> &'static Mutex<EigenCache> {
    static CACHE: std::sync::OnceLock<Mutex<EigenCache>> = std::sync::OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(EigenCache::default()))
}

static EIGEN_DECOMPOSITIONS_TOTAL: AtomicU64 = AtomicU64::new(0);

/// Eigendecompositions computed so far in this process (cache misses of `eigen_of`).
pub fn eigendecompositions_total() -> u64 {
    EIGEN_DECOMPOSITIONS_TOTAL.load(Ordering::Relaxed)
}

/// The eigendecomposition of `a` (state `s`), from the cache or computed and kept. The lock is
/// not held while computing: two threads may compute the same one, with the same result.
fn eigen_of(a: DMatrix<f64>, s: FaceSet) -> Result<Arc<Eigen>, ModelError> {
    let key = key_of(&a);
    if let Some(e) = eigen_cache()
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .get(key, &a)
    {
        return Ok(e);
    }
    let e = Arc::new(compute_eigen(a, s)?);
    EIGEN_DECOMPOSITIONS_TOTAL.fetch_add(1, Ordering::Relaxed);
    eigen_cache()
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .insert(key, &e, eigen_cache_bytes());
    Ok(e)
}

/// The balanced eigendecomposition of `a` (faer's, `O(n^3)`): `V` (2n x 2n, in the unbalanced
/// coordinates `y`), all eigenvalues, the representatives (real eigenvalues and those with
/// `Im > 0`, the columns of `V` kept) and their weights (1 real, 2 a pair).
pub(super) struct Eigenvectors {
    pub(super) v: DMatrix<C64>,
    pub(super) lambda: Vec<C64>,
    pub(super) reps: Vec<usize>,
    pub(super) weight: Vec<f64>,
}

/// [`Eigenvectors`] of `a`.
pub(super) fn eigenvectors(a: &DMatrix<f64>) -> Result<Eigenvectors, ModelError> {
    let n = a.nrows() / 2;
    // Balance before the eigendecomposition: with y = D yh, D = diag(I, sigma I),
    // D^-1 A D = [[0, sigma I], [-M^-1 K / sigma, -M^-1 C]]. sigma = sqrt(|M^-1 K|_F) puts
    // both off-diagonal blocks at the same scale; unbalanced, |A| ~ 1e6 for the Table 1 beam
    // and the eigenvector condition ~1e5, which cost 4-5 digits in the fundamental
    // eigenvalue (a first-impact time off by 8e-12; measured with tests/integrate/beam_vs_rk.rs).
    // From REAL_BASIS_FROM state rows on, every row and column is balanced as well (nalgebra's
    // Parlett-Reinsch, P = diag of powers of 2, so P^-1 (D^-1 A D) P is exact): one scale for
    // the velocity block leaves a fine mesh's A_s far from normal (rotations against
    // deflections, the stiff near-end dofs), and faer's eigensolver then lost the fundamental
    // eigenvalue to 6.7e-3 at 80 elements, 9e-5 at 48, 1e-6 at 24 (against the symmetric
    // problem of (K, M), tests/integrate/large_rod_accuracy.rs); balanced, 3.8e-7, 1.4e-8,
    // 2e-10, each below 0.15 eps (w_max / w_1)^2. Below REAL_BASIS_FROM (P = I) every small
    // model keeps its bits; its error there is at most 2.3 eps (w_max / w_1)^2 (12 elements).
    let kblock = a.view((n, 0), (n, n)).norm();
    let sigma = if kblock > 0.0 { kblock.sqrt() } else { 1.0 };
    let d = |k: usize| if k < n { 1.0 } else { sigma };
    let mut ab = DMatrix::<f64>::from_fn(2 * n, 2 * n, |i, j| a[(i, j)] * d(j) / d(i));
    let p = if 2 * n >= super::vinv::REAL_BASIS_FROM {
        nalgebra::linalg::balancing::balance_parlett_reinsch(&mut ab)
    } else {
        DVector::from_element(2 * n, 1.0)
    };
    let af = faer::Mat::<f64>::from_fn(2 * n, 2 * n, |i, j| ab[(i, j)]);
    let eig = faer::linalg::solvers::Eigen::new_from_real(af.as_ref())
        .map_err(|e| ModelError::Linalg(format!("eigendecomposition failed: {e:?}")))?;
    let u = eig.U();
    let sd = eig.S().column_vector();
    // Back to y: V = D P Vh (P = I below REAL_BASIS_FROM: the bits of `z * d`).
    let v = DMatrix::<C64>::from_fn(2 * n, 2 * n, |i, j| {
        let z = u[(i, j)];
        let s = d(i) * p[i];
        C64::new(z.re * s, z.im * s)
    });
    let lambda: Vec<C64> = (0..2 * n).map(|j| C64::new(sd[j].re, sd[j].im)).collect();
    let mut reps = Vec::new();
    let mut weight = Vec::new();
    for (j, l) in lambda.iter().enumerate() {
        if l.im == 0.0 {
            reps.push(j);
            weight.push(1.0);
        } else if l.im > 0.0 {
            reps.push(j);
            weight.push(2.0);
        }
    }
    Ok(Eigenvectors {
        v,
        lambda,
        reps,
        weight,
    })
}

/// `v` padded with zeros to whole blocks of [`super::lanes::L`] lanes.
fn padded(mut v: Vec<f64>) -> Vec<f64> {
    v.resize(v.len().div_ceil(super::lanes::L) * super::lanes::L, 0.0);
    v
}

/// The balanced, folded eigendecomposition of `a` (`O(n^3)`).
fn compute_eigen(a: DMatrix<f64>, s: FaceSet) -> Result<Eigen, ModelError> {
    let n = a.nrows() / 2;
    let Eigenvectors {
        v,
        lambda: all,
        reps,
        weight,
    } = eigenvectors(&a)?;
    let folded: f64 = weight.iter().sum();
    if folded as usize != 2 * n {
        return Err(ModelError::Linalg(format!(
            "eigenvalues of state {} do not come in exact conjugate pairs",
            s.name()
        )));
    }
    let vinv = rep_rows(&v, &reps, &weight).ok_or_else(|| {
        ModelError::Linalg(format!("eigenvectors of state {} are singular", s.name()))
    })?;
    let r = reps.len();
    let lambda: Vec<C64> = reps.iter().map(|&j| all[j]).collect();
    let vinv_at = |k: usize, i: usize| vinv.at(&reps, k, i);
    let vinv_t = Panel::from_fn(2 * n, r, |i, k| vinv_at(k, i));
    let vcols = Panel::from_fn(r, 2 * n, |k, i| v[(i, reps[k])]);
    let lambda_abs2: Vec<f64> = lambda.iter().map(|l| l.norm_sqr()).collect();
    let mut fast_first: Vec<usize> = (0..r).collect();
    fast_first.sort_by(|&a, &b| lambda_abs2[b].total_cmp(&lambda_abs2[a]));
    let ff = |f: &dyn Fn(usize) -> f64| fast_first.iter().map(|&k| f(k)).collect::<Vec<f64>>();
    let (ff_re, ff_im, ff_abs2) = (
        ff(&|k| lambda[k].re),
        ff(&|k| lambda[k].im),
        ff(&|k| lambda_abs2[k]),
    );
    let ff_weight = padded(ff(&|k| weight[k]));
    Ok(Eigen {
        a,
        lambda,
        weight,
        ff_weight,
        vinv_t,
        vcols,
        fast_first,
        ff_re,
        ff_im,
        ff_abs2,
    })
}

impl StateTable {
    /// The table of state `s` of `sys` from its eager part `f`: the eigendecomposition of `A_s`
    /// from [`eigen_of`] (computed, `O(n^3)`, or reused), the particular solution from `f`, the
    /// sites' rows of `V`.
    pub(crate) fn new(sys: &System, s: FaceSet, f: Forced) -> Result<StateTable, ModelError> {
        let e = eigen_of(f.a, s)?;
        let r = e.lambda.len();
        let rows: Vec<Vec<C64>> = sys
            .sites
            .iter()
            .map(|site| (0..r).map(|k| e.vcols.get(k, site.dof)).collect())
            .collect();
        let ff_rows = rows
            .iter()
            .map(|row| {
                let part =
                    |f: fn(&C64) -> f64| padded(e.fast_first.iter().map(|&k| f(&row[k])).collect());
                [part(|c| c.re), part(|c| c.im)]
            })
            .collect();
        let hmag = sys
            .sites
            .iter()
            .map(|site| f.y_harm[site.dof].norm())
            .collect();
        Ok(StateTable {
            faces: s,
            lambda: e.lambda.clone(),
            eigen: e,
            y_const: f.y_const,
            y_harm: f.y_harm,
            g: f.g,
            b: f.b,
            hmag,
            rows,
            ff_rows,
            signal: None,
        })
    }
}

impl Forced {
    /// [`Forced::with_base`] with the model's [`FirstOrderBase`] built for this one state (the
    /// tests' entry; the integrator keeps one base for all its states).
    #[cfg(test)]
    pub(crate) fn new(sys: &System, s: FaceSet, omega: f64) -> Result<Forced, ModelError> {
        Forced::with_base(sys, &sys.first_order_base()?, s, omega)
    }

    /// The eager part of state `s` at `omega`, `A_s` from the model's [`FirstOrderBase`]
    /// ([`System::first_order_matrix_from`]): first-order matrix, loads and particular solution
    /// (`O(n^3)` LU solves). `y' = A_s y + g_s + b cos(omega tau) (+ b_sin sin(omega tau))`:
    /// constant part `K_s x = g_s`, harmonic part `(K_s - omega^2 M + i omega C_s) X = F`,
    /// `Y = (X, i omega X)` with the complex load `F = force + omega^2 base - i force_sin`
    /// ([`System::harmonic_load`]). Without any load the particular solution is zero at any
    /// omega (a free oscillation is no resonance).
    ///
    /// # Errors
    /// [`ModelError::Resonance`] at an undamped resonance of `s` (a singular dynamic stiffness,
    /// or an amplification above [`RESONANCE_LIMIT`]); [`ModelError::Linalg`] for a singular
    /// `M` or `K_s`.
    pub(crate) fn with_base(
        sys: &System,
        base: &FirstOrderBase,
        s: FaceSet,
        omega: f64,
    ) -> Result<Forced, ModelError> {
        let n = sys.ndof();
        let a = sys.first_order_matrix_from(base, s)?;
        let ks = sys.stiffness_in(s);
        let mut y_const = DVector::zeros(2 * n);
        let rhs = sys.contact_load(s);
        let loaded = rhs.iter().any(|g| *g != 0.0);
        let f = sys.harmonic_load(omega);
        // Amplification over the static response K_s^-1 f (see `RESONANCE_LIMIT`), against the
        // real load itself (the cosine load) when it is real, else the magnitudes `|F_i|`.
        let fr = if sys.has_phased_load() {
            DVector::from_fn(n, |i, _| f[i].norm())
        } else {
            sys.force.clone()
        };
        let fmax = fr.amax();
        // One LU of `K_s` for the static response and the amplification bound.
        let ks_lu = (loaded || fmax > 0.0).then(|| ks.clone().lu());
        let ks_solve = |b: &DVector<f64>| {
            ks_lu
                .as_ref()
                .and_then(|lu| lu.solve(b))
                .ok_or_else(|| ModelError::Linalg("stiffness matrix is singular".into()))
        };
        if loaded {
            let x = ks_solve(&rhs)?;
            y_const.rows_mut(0, n).copy_from(&x);
        }
        let cs = sys.damping_in(s);
        let dyn_m = DMatrix::<C64>::from_fn(n, n, |i, j| {
            C64::new(
                ks[(i, j)] - omega * omega * sys.mass[(i, j)],
                omega * cs[(i, j)],
            )
        });
        let resonance = |amplification: f64| ModelError::Resonance {
            omega,
            state: s,
            amplification,
        };
        let unloaded = f.iter().all(|z| z.re == 0.0 && z.im == 0.0);
        let x = if unloaded {
            DVector::zeros(n)
        } else {
            dyn_m
                .lu()
                .solve(&f)
                .ok_or_else(|| resonance(f64::INFINITY))?
        };
        if fmax > 0.0 {
            let xs = ks_solve(&fr)?;
            let xmax = x.iter().fold(0.0f64, |a, z| a.max(z.norm()));
            let amplification = xmax / xs.amax();
            if amplification.is_nan() || amplification > RESONANCE_LIMIT {
                return Err(resonance(amplification));
            }
        }
        let iw = C64::new(0.0, omega);
        let y_harm = DVector::from_fn(2 * n, |i, _| if i < n { x[i] } else { iw * x[i - n] });
        let minv = base.mass_lu();
        let mut g_vec = DVector::zeros(2 * n);
        let mut b_vec = DVector::zeros(2 * n);
        let mg = minv
            .solve(&rhs)
            .ok_or_else(|| ModelError::Linalg("mass matrix is singular".into()))?;
        let mf = minv
            .solve(&sys.cosine_load(omega))
            .ok_or_else(|| ModelError::Linalg("mass matrix is singular".into()))?;
        g_vec.rows_mut(n, n).copy_from(&mg);
        b_vec.rows_mut(n, n).copy_from(&mf);
        Ok(Forced {
            a,
            g: g_vec,
            b: b_vec,
            y_const,
            y_harm,
        })
    }
}

impl StateTable {
    /// The modal coordinates of a piece start, `z = V^-1 r` for the state's representatives
    /// (each sum in index order, [`modal_start`]), into `z` and, by parts, `zr`, `zi`.
    pub(crate) fn modal_coordinates(
        &self,
        r: &[f64],
        zr: &mut [f64],
        zi: &mut [f64],
        z: &mut [C64],
    ) {
        let rc = self.eigen.lambda.len();
        modal_start(&self.eigen.vinv_t, r, &mut zr[..rc], &mut zi[..rc]);
        for k in 0..rc {
            z[k] = C64::new(zr[k], zi[k]);
        }
    }

    /// The modal coordinates `z` (index order) by real and imaginary parts in the order
    /// `fast_first` into `zr`, `zi`, zero up to whole blocks of lanes (the piece start's
    /// weights, [`super::terms::ActiveTerms::start`]).
    pub(crate) fn fast_first_parts(&self, z: &[C64], zr: &mut [f64], zi: &mut [f64]) {
        let ff = &self.eigen.fast_first;
        for (i, &k) in ff.iter().enumerate() {
            (zr[i], zi[i]) = (z[k].re, z[k].im);
        }
        let full = ff.len().div_ceil(super::lanes::L) * super::lanes::L;
        zr[ff.len()..full].fill(0.0);
        zi[ff.len()..full].fill(0.0);
    }

    /// `out += sum_k Re(V[., k] t_k)`, `t_k = z_k e^{lambda_k s} weight_k`: the modal part of the
    /// state at local time `s` of a piece started with modal coordinates `z` (the terms by the
    /// lanes, written into the work buffers `zr`, `zi`; the sum over `k` in order,
    /// [`modal_sum`]).
    pub(crate) fn add_modal(
        &self,
        lanes: &mut Lanes,
        z: &[C64],
        s: f64,
        zr: &mut [f64],
        zi: &mut [f64],
        out: &mut [f64],
    ) {
        lanes.modal(&self.eigen.lambda, s);
        let r = self.eigen.lambda.len();
        for k in 0..r {
            let t = z[k] * lanes.term(k) * self.eigen.weight[k];
            (zr[k], zi[k]) = (t.re, t.im);
        }
        modal_sum(&self.eigen.vcols, &zr[..r], &zi[..r], out);
    }

    /// The modal coordinates `z = V^-1 r` of a piece whose state less its particular solution
    /// is `r` (length `2n`), by the integrator's own kernel ([`Self::modal_coordinates`]), so
    /// a task's closed-form series of a piece (`wear::ContactSeries`, `signal::SignalSeries`)
    /// starts from the bits the integrator's piece does: each sum in index order, as the sum
    /// `sum_i V^-1[k, i] r_i` of complex products with a real `r_i` (the scalar loop these
    /// series had, `tests::the_modal_start_of_a_series_is_the_scalar_sum`), at the kernel's
    /// speed (the scalar loop read `V^-1` one entry at a time: on the 80-element 8-site rod it
    /// took 2/3 of a work-rate run, docs/performance.md).
    pub(crate) fn modal_start_of(&self, r: &[f64]) -> Vec<C64> {
        let rc = self.eigen.lambda.len();
        let (mut zr, mut zi) = (vec![0.0; rc], vec![0.0; rc]);
        let mut z = vec![C64::new(0.0, 0.0); rc];
        self.modal_coordinates(r, &mut zr, &mut zi, &mut z);
        z
    }

    /// Particular solution `y_p` at phase angle `theta = omega tau` into `out`.
    pub(crate) fn particular(&self, theta: f64, out: &mut DVector<f64>) {
        let e = C64::from_polar(1.0, theta);
        for i in 0..out.len() {
            out[i] = self.y_const[i] + (self.y_harm[i] * e).re;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ModelConfig;

    /// The cache holds at most its budget, and drops the least recently used entry first: an
    /// entry read since it was kept outlives older unread ones.
    #[test]
    fn the_cache_holds_at_most_its_budget_least_recently_used_out() {
        let sys = ModelConfig::default().build().unwrap();
        let a0 = Forced::new(&sys, FaceSet::FREE, 6.3).unwrap().a;
        let entry = |i: u64| {
            let mut a = a0.clone();
            a[(0, 0)] = i as f64;
            Arc::new(compute_eigen(a, FaceSet::FREE).unwrap())
        };
        let es: Vec<Arc<Eigen>> = (0..10).map(entry).collect();
        let one = es[0].bytes();
        assert!(one > 8 * a0.len(), "the key's bits (A_s) are counted");
        let budget = 3 * one + one / 2;
        let mut c = EigenCache::default();
        for (i, e) in es.iter().enumerate() {
            c.insert(key_of(&e.a), e, budget);
            let held: usize = c.map.values().flatten().map(|(e, _)| e.bytes()).sum();
            assert_eq!(c.bytes, held, "the count is that of the entries held");
            assert!(c.bytes <= budget);
            if i >= 1 {
                // Entry 0 is read after every insertion: it stays.
                assert!(
                    c.get(key_of(&es[0].a), &es[0].a).is_some(),
                    "used entry kept"
                );
            }
        }
        assert_eq!(c.entries, 3, "three entries fit");
        let held = |c: &EigenCache, i: usize| {
            c.map
                .values()
                .flatten()
                .any(|(e, _)| Arc::ptr_eq(e, &es[i]))
        };
        assert!(
            held(&c, 0) && held(&c, 9) && held(&c, 8) && !held(&c, 7),
            "least recently used out"
        );
        // An entry above the budget stays, alone.
        c.insert(key_of(&es[5].a), &es[5], one / 2);
        assert_eq!(c.entries, 1);
        assert!(held(&c, 5));
    }

    /// A key collision cannot return another matrix's decomposition.
    #[test]
    fn an_entry_is_taken_only_for_its_own_matrix() {
        let sys = ModelConfig::default().build().unwrap();
        let a = Forced::new(&sys, FaceSet::FREE, 6.3).unwrap().a;
        let mut b = a.clone();
        b[(0, 0)] = 1.0;
        let e = Arc::new(compute_eigen(a.clone(), FaceSet::FREE).unwrap());
        let mut c = EigenCache::default();
        c.insert(7, &e, usize::MAX);
        assert!(c.get(7, &a).is_some());
        assert!(c.get(7, &b).is_none(), "same hash, other matrix: no entry");
    }

    #[test]
    fn cached_equals_computed() {
        let sys = ModelConfig::default().build().unwrap();
        for st in [FaceSet(0), FaceSet(1), FaceSet(2)] {
            let f1 = Forced::new(&sys, st, 6.3).unwrap();
            let f2 = Forced::new(&sys, st, 6.9).unwrap();
            assert_eq!(f1.a, f2.a, "A_s does not depend on omega");
            let fresh = compute_eigen(f2.a.clone(), st).unwrap();
            let t1 = StateTable::new(&sys, st, f1).unwrap();
            let t2 = StateTable::new(&sys, st, f2).unwrap();
            let bits = |v: &[C64]| {
                v.iter()
                    .flat_map(|z| [z.re.to_bits(), z.im.to_bits()])
                    .collect::<Vec<_>>()
            };
            let fbits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&t2.lambda), bits(&fresh.lambda));
            assert_eq!(fbits(t2.eigen.vcols.data()), fbits(fresh.vcols.data()));
            assert_eq!(fbits(t2.eigen.vinv_t.data()), fbits(fresh.vinv_t.data()));
            assert_eq!(t2.eigen.fast_first, fresh.fast_first);
            assert_eq!(bits(&t1.lambda), bits(&t2.lambda));
            assert_ne!(t1.y_harm, t2.y_harm, "the particular solution is per omega");
        }
    }

    /// A series' modal start by the kernel is, bit for bit, the scalar sum the series had
    /// (`sum_i V^-1[k, i] r_i` in index order, complex products with a real `r_i`), on a
    /// complex table (the 4-element rod, `2n = 10`) and on real-basis ones (a 32-element rod
    /// with two sites, `2n = 132`, free and engaged), for residuals of every sign and scale.
    #[test]
    fn the_modal_start_of_a_series_is_the_scalar_sum() {
        let small = ModelConfig::default().build().unwrap();
        let mut cfg = ModelConfig::default();
        cfg.beam.elements = 32;
        cfg.contact.node = 32;
        cfg.contacts = vec![
            crate::model::SiteConfig::default(),
            crate::model::SiteConfig {
                node: Some(16),
                ..crate::model::SiteConfig::default()
            },
        ];
        let large = cfg.build().unwrap();
        let mut checked = 0;
        for (sys, states) in [
            (&small, vec![FaceSet(0), FaceSet(1)]),
            (&large, vec![FaceSet(0), FaceSet(1), FaceSet(0b0110)]),
        ] {
            for st in states {
                let tab = StateTable::new(sys, st, Forced::new(sys, st, 6.5).unwrap()).unwrap();
                let n2 = 2 * sys.ndof();
                for seed in 0..4u64 {
                    let r: Vec<f64> = (0..n2)
                        .map(|i| {
                            let h = (i as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ seed;
                            let u = (h >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                            u * 10f64.powi((h % 7) as i32 - 3)
                        })
                        .collect();
                    let z = tab.modal_start_of(&r);
                    for (k, zk) in z.iter().enumerate() {
                        let mut acc = C64::new(0.0, 0.0);
                        for (i, ri) in r.iter().enumerate() {
                            acc += tab.vinv(k, i) * ri;
                        }
                        assert_eq!(
                            (zk.re.to_bits(), zk.im.to_bits()),
                            (acc.re.to_bits(), acc.im.to_bits()),
                            "state {st:?}, term {k}"
                        );
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 500, "{checked}");
    }
}
