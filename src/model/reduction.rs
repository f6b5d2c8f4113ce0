//! Modal reduction of a [`System`] that keeps every contact site a physical coordinate
//! (Craig-Bampton): the reduced coordinates are the sites' dofs `x_b` themselves, followed by
//! the amplitudes `eta` of the lowest `m` fixed-interface modes,
//!
//! ```text
//! x = T q,   q = (x_b, eta),   T = [[I, 0], [Psi, Phi_m]]   (rows: sites' dofs, other dofs)
//! Psi = -K_ii^-1 K_ib          (static constraint modes: the static shape of a unit x_b)
//! K_ii phi_k = w_k^2 M_ii phi_k (the other dofs' modes with every site held, phi^T M_ii phi = 1)
//! M_r = T^T M T,  C_r = T^T C T,  K_r = T^T K T,  f_r = T^T f,  base_r = T^T (a M r)
//! ```
//!
//! (`i` the dofs that carry no site, `b` the sites' dofs, `K` the stiffness without contact).
//! A face's spring and dashpot act on its site's dof alone, which is coordinate `j` of `q` for
//! site `j`, so the reduced model is again a [`System`] with one coordinate per site: the exact
//! integrator, its switch search, the state-transition matrix and every task on top run on it
//! unchanged, in `2 (N + m)` first-order coordinates instead of `2 n`.
//!
//! # Why Craig-Bampton and not free modes plus static corrections
//! The lowest `m` free-structure modes augmented by the static correction shape of a unit load
//! at each contact dof span the same kind of space (the local flexibility of each face is kept
//! either way, through the static shapes), but the sites' displacements are then sums over all
//! coordinates; a site's threshold would be a linear function of the state, not a coordinate,
//! and the integrator, the section of the Poincare map (`x_d = g`) and the saltation matrices
//! all assume one coordinate per site. Craig-Bampton keeps them as they are. With
//! `m = n - N` (all fixed-interface modes) `T` is square and invertible and the reduced model
//! is the full one in other coordinates (reproduced to round-off: `tests`).
//!
//! The state of a reduced model is `q`; [`Reduction::full_state`] maps it back to the physical
//! `x = T q`, `v = T q'`.
//!
//! # Residual shapes (`reduction.residuals`)
//! Craig-Bampton's error is what the left-out modes `k > m` would have done. Driven far below
//! their frequencies (the forcing, and impacts whose contact frequencies lie under the
//! interior's: the 80-element, 8-site rod's interior starts at `w = 87`, its forcing is 6.5),
//! they answer quasi-statically: `eta_k = phi_k^T r / w_k^2` for an interior load `r`, and
//! summed over `k > m` that is the residual flexibility `(K_ii^-1 - Phi_m W_m^-2 Phi_m^T) r`.
//! The interior's loads are the model's load vectors `f_i` (harmonic, base, constant: their
//! time functions multiply fixed shapes) and the sites' inertia `-(M_ib + M_ii Psi) x_b''`
//! (the coupling of each site's acceleration to the interior, through its constraint mode). So
//! the residual flexibility's response lies in the span of
//!
//! ```text
//! R = (I - Phi_m Phi_m^T M_ii) K_ii^-1 [f_i ..., M_ib + M_ii Psi]   (inner x (loads + N))
//! ```
//!
//! and appending that span to the basis carries it exactly: the error drops to the next order
//! in `(w / w_k)^2` (the modal truncation augmentation of a load, applied to the sites'
//! inertia too). [`residual_shapes`] orthonormalizes `R` in `M_ii` against the kept modes and
//! itself and diagonalizes `K_ii` on it (a Rayleigh-Ritz step), so the reduced interior block
//! stays diagonal. On six unstable orbits of the 80-element, 8-site rod (`docs/performance.md`)
//! the work-rates per face came within 1.0e-4 to 2.3e-4 of the full model's at m = 2 (`N + 2 +
//! 9` coordinates), where plain Craig-Bampton needed m = 20 and 24 for 1e-3. The sites stay
//! one coordinate each, and with every mode kept `R` is round-off and nothing is appended.

use super::{ModelError, System};
use nalgebra::{DMatrix, DVector};

/// A reduced model: the reduced [`System`] and the basis `T` that maps its coordinates back.
#[derive(Debug, Clone)]
pub struct Reduction {
    /// The reduced system (coordinates `q = (x_b, eta)`: site `j`'s dof is coordinate `j`).
    pub system: System,
    /// The basis `T` (n x (N + m)): `x = T q`.
    pub basis: DMatrix<f64>,
    /// The fixed-interface modes kept, `m`.
    pub modes: usize,
    /// The fixed-interface eigenvalues `w_k^2` of the modes kept (dimensionless, ascending).
    pub omega2: Vec<f64>,
    /// The Rayleigh-Ritz `w^2` of the residual shapes appended after the modes
    /// ([`residual_shapes`]; empty without them), ascending: their count is the basis's
    /// columns less `N + m`.
    pub residual_omega2: Vec<f64>,
}

/// The number of fixed-interface modes `sys` has: its dofs less its sites' (the largest `m` of
/// [`reduce`]).
pub fn interior_dofs(sys: &System) -> usize {
    sys.ndof() - sys.sites.len()
}

/// The fixed-interface decomposition of a [`System`]: the static constraint modes and every
/// fixed-interface mode, from which [`assemble`] builds the reduction for any `m`.
#[derive(Debug, Clone)]
pub struct InterfaceModes {
    /// The sites' dofs `b`.
    boundary: Vec<usize>,
    /// The other dofs `i`.
    inner: Vec<usize>,
    /// `Psi = -K_ii^-1 K_ib` (inner x sites).
    psi: DMatrix<f64>,
    /// Every fixed-interface mode `phi_k` (inner x n_i, columns by ascending `w_k`,
    /// `phi^T M_ii phi = 1`).
    phi: DMatrix<f64>,
    /// `w_k^2`, ascending; a mode of `mu <= 0` (not positive definite) is NaN.
    omega2: Vec<f64>,
    /// `M_ii`, `K_ii` (inner x inner), for the residual shapes' Gram matrices.
    m_ii: DMatrix<f64>,
    k_ii: DMatrix<f64>,
    /// The static responses with every site held (inner x (loads + sites)): `K_ii^-1 f_i` of
    /// each of the model's load vectors ([`load_vectors`]), then `K_ii^-1 (M_ib + M_ii Psi)`,
    /// the response to each site's unit acceleration; [`residual_shapes`] keeps what the kept
    /// modes miss of them.
    statics: DMatrix<f64>,
}

/// The model's load vectors, every one that is not zero: the harmonic load's cosine and sine
/// parts, the base excitation's two, the loads a signal drives and the constant load.
fn load_vectors(sys: &System) -> Vec<&DVector<f64>> {
    let mut out = vec![&sys.force, &sys.force_sin, &sys.base, &sys.base_sin];
    if let Some(b) = &sys.base_strain {
        out.push(&b.force);
    }
    if let Some(c) = &sys.constant {
        out.push(&c.load);
    }
    out.retain(|v| v.iter().any(|&x| x != 0.0));
    out
}

/// The fixed-interface decomposition of `sys` (module docs).
///
/// # Errors
/// [`ModelError::Linalg`] if the stiffness of the dofs without a site is not positive
/// definite (a structure that is free once its sites are held: not a beam of this crate, whose
/// supports hold it).
pub fn interface_modes(sys: &System) -> Result<InterfaceModes, ModelError> {
    let n = sys.ndof();
    let ni = interior_dofs(sys);
    let b: Vec<usize> = sys.sites.iter().map(|s| s.dof).collect();
    let inner: Vec<usize> = (0..n).filter(|d| !b.contains(d)).collect();
    let sub = |m: &DMatrix<f64>, r: &[usize], c: &[usize]| {
        DMatrix::from_fn(r.len(), c.len(), |i, j| m[(r[i], c[j])])
    };
    let k_ii = sub(&sys.stiffness, &inner, &inner);
    let m_ii = sub(&sys.mass, &inner, &inner);
    let k_ib = sub(&sys.stiffness, &inner, &b);
    let chol = k_ii.clone().cholesky().ok_or_else(not_pd)?;
    let psi = -chol.solve(&k_ib);
    let loads = load_vectors(sys);
    let f_i = DMatrix::from_fn(inner.len(), loads.len(), |i, j| loads[j][inner[i]]);
    let mut statics = DMatrix::zeros(inner.len(), loads.len() + b.len());
    statics
        .columns_mut(0, loads.len())
        .copy_from(&chol.solve(&f_i));
    // The interior's inertia load of a unit acceleration of each site, with the constraint
    // modes: (M_ib + M_ii Psi) (the coupling of the sites to the fixed-interface modes).
    let g = sub(&sys.mass, &inner, &b) + &m_ii * &psi;
    statics
        .columns_mut(loads.len(), b.len())
        .copy_from(&chol.solve(&g));
    // Fixed-interface modes as in `super::modes::eigenfrequencies`: with K_ii = L L^T, the
    // symmetric L^-1 M_ii L^-T psi = mu psi, w^2 = 1 / mu, phi = L^-T psi / sqrt(mu) (so that
    // phi^T M_ii phi = 1): the low modes are the largest mu, to relative round-off.
    let l = chol.l();
    let linv = l.clone().try_inverse().ok_or_else(not_pd)?;
    let a = &linv * &m_ii * linv.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let eig = a.symmetric_eigen();
    let mut order: Vec<usize> = (0..ni).collect();
    order.sort_by(|&x, &y| eig.eigenvalues[y].total_cmp(&eig.eigenvalues[x]));
    let lt_inv = linv.transpose();
    let mut phi = DMatrix::zeros(inner.len(), ni);
    let mut omega2 = Vec::with_capacity(ni);
    for (k, &o) in order.iter().enumerate() {
        let mu = eig.eigenvalues[o];
        if !(mu > 0.0) {
            omega2.push(f64::NAN);
            continue;
        }
        omega2.push(1.0 / mu);
        phi.set_column(k, &(&lt_inv * eig.eigenvectors.column(o) / mu.sqrt()));
    }
    Ok(InterfaceModes {
        boundary: b,
        inner,
        psi,
        phi,
        omega2,
        m_ii,
        k_ii,
        statics,
    })
}

fn not_pd() -> ModelError {
    ModelError::Linalg("the stiffness without the sites' dofs is not positive definite".into())
}

/// Reduce `sys` to its sites' dofs and its lowest `modes` fixed-interface modes, with the
/// residual shapes appended if `residuals` (`reduction.modes`, `reduction.residuals`; module
/// docs).
///
/// # Errors
/// [`ModelError::InvalidParameter`] (key `reduction.modes`) if `modes` exceeds
/// [`interior_dofs`]; [`ModelError::Linalg`] as [`interface_modes`].
pub fn reduce(sys: &System, modes: usize, residuals: bool) -> Result<Reduction, ModelError> {
    let ni = interior_dofs(sys);
    if modes > ni {
        return Err(super::invalid(
            "reduction.modes",
            modes,
            format!("an integer in 0..={ni} (the dofs without a site)"),
        ));
    }
    assemble(sys, &interface_modes(sys)?, modes, residuals)
}

/// A residual below this fraction of its static response (both in the `M_ii` norm) is left
/// out: the kept modes and residuals already hold that response to 1e-8, the level at which a
/// direction recovered as the difference of two vectors is mostly their round-off (with every
/// mode kept each residual is ~1e-15 and all are left out).
const RESIDUAL_FLOOR: f64 = 1e-8;

/// The residual shapes of `im` with its lowest `modes` modes kept (module docs, "Residual
/// shapes"): the part of each static response of `im` (every load vector's, every site's
/// inertia's) that the kept modes miss, `M_ii`-orthonormal to them and to each other, rotated so
/// that `K_ii` is diagonal on them too (a Rayleigh-Ritz step on their span); with their `w^2 =
/// s^T K_ii s`, ascending (inner x a, `a <=` loads + sites).
pub fn residual_shapes(im: &InterfaceModes, modes: usize) -> (DMatrix<f64>, Vec<f64>) {
    let ni = im.inner.len();
    let phi = im.phi.columns(0, modes);
    let m_norm = |v: &DVector<f64>| v.dot(&(&im.m_ii * v)).max(0.0).sqrt();
    let mut kept: Vec<DVector<f64>> = Vec::new();
    for u in im.statics.column_iter() {
        let u = u.into_owned();
        let size = m_norm(&u);
        let mut r = u;
        // Classical Gram-Schmidt in the M_ii inner product, twice: one pass leaves the
        // residual non-orthogonal by about eps over its relative size (it is the difference of
        // nearly equal vectors), a second brings that to round-off ("twice is enough").
        for _ in 0..2 {
            let mr = &im.m_ii * &r;
            r -= phi * (phi.transpose() * &mr);
            for q in &kept {
                let c = q.dot(&mr);
                r -= q * c;
            }
        }
        let nr = m_norm(&r);
        if size > 0.0 && nr > RESIDUAL_FLOOR * size {
            kept.push(r / nr);
        }
    }
    if kept.is_empty() {
        return (DMatrix::zeros(ni, 0), Vec::new());
    }
    let q = DMatrix::from_columns(&kept);
    let kq = q.transpose() * &im.k_ii * &q;
    let eig = ((&kq + kq.transpose()) * 0.5).symmetric_eigen();
    let mut order: Vec<usize> = (0..kept.len()).collect();
    order.sort_by(|&x, &y| eig.eigenvalues[x].total_cmp(&eig.eigenvalues[y]));
    let mut shapes = DMatrix::zeros(ni, kept.len());
    for (k, &o) in order.iter().enumerate() {
        shapes.set_column(k, &(&q * eig.eigenvectors.column(o)));
    }
    let omega2 = order.iter().map(|&o| eig.eigenvalues[o]).collect();
    (shapes, omega2)
}

/// The basis `T` (n x (N + m + a)) of the lowest `m` modes of `im` and the residual shapes
/// `shapes` (inner x a) (module docs).
fn basis(n: usize, im: &InterfaceModes, modes: usize, shapes: &DMatrix<f64>) -> DMatrix<f64> {
    let nb = im.boundary.len();
    let mut t = DMatrix::zeros(n, nb + modes + shapes.ncols());
    for (j, &d) in im.boundary.iter().enumerate() {
        t[(d, j)] = 1.0;
        for (i, &r) in im.inner.iter().enumerate() {
            t[(r, j)] = im.psi[(i, j)];
        }
    }
    for k in 0..modes {
        for (i, &r) in im.inner.iter().enumerate() {
            t[(r, nb + k)] = im.phi[(i, k)];
        }
    }
    for k in 0..shapes.ncols() {
        for (i, &r) in im.inner.iter().enumerate() {
            t[(r, nb + modes + k)] = shapes[(i, k)];
        }
    }
    t
}

/// The reduction of `sys` with the lowest `modes` (`<= interior_dofs`) modes of `im`, its
/// fixed-interface decomposition, and the residual shapes if `residuals` ([`residual_shapes`]).
///
/// # Errors
/// [`ModelError::Linalg`] for a mode that is not positive (`w^2` NaN), or a constant load
/// whose static equilibrium fails.
pub fn assemble(
    sys: &System,
    im: &InterfaceModes,
    modes: usize,
    residuals: bool,
) -> Result<Reduction, ModelError> {
    let omega2: Vec<f64> = im.omega2[..modes].to_vec();
    if omega2.iter().any(|w| w.is_nan()) {
        return Err(not_pd());
    }
    let (residual_vectors, residual_omega2) = match residuals {
        true => residual_shapes(im, modes),
        false => (DMatrix::zeros(im.inner.len(), 0), Vec::new()),
    };
    let t = basis(sys.ndof(), im, modes, &residual_vectors);
    let project = |m: &DMatrix<f64>| {
        let r = t.transpose() * m * &t;
        (&r + r.transpose()) * 0.5
    };
    let vec = |v: &DVector<f64>| t.transpose() * v;
    let mut sites = sys.sites.clone();
    for (j, s) in sites.iter_mut().enumerate() {
        s.dof = j;
    }
    let mut system = System {
        mass: project(&sys.mass),
        damping: project(&sys.damping),
        stiffness: project(&sys.stiffness),
        force: vec(&sys.force),
        force_sin: vec(&sys.force_sin),
        base: vec(&sys.base),
        base_sin: vec(&sys.base_sin),
        sites,
        omega0: sys.omega0,
        x0: sys.x0,
        constant: None,
        base_strain: sys.base_strain.as_ref().map(|b| super::system::BaseStrain {
            kr: vec(&b.kr),
            force: vec(&b.force),
            rkr: b.rkr,
        }),
    };
    // A constant load is projected as the harmonic ones; its rest state is the reduced
    // model's own static equilibrium (Craig-Bampton's constraint modes make it exact for
    // loads at the sites' dofs, and a Ritz approximation of the full one otherwise).
    if let Some(c) = &sys.constant {
        let load = vec(&c.load);
        let rest = super::rod::static_equilibrium(&system, &load)?;
        system.constant = Some(super::rod::ConstantLoad { load, rest });
    }
    Ok(Reduction {
        system,
        basis: t,
        modes,
        omega2,
        residual_omega2,
    })
}

/// The number of modes [`choose_modes`] picked, and what it measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeChoice {
    /// The fixed-interface modes kept, `m`.
    pub modes: usize,
    /// The largest relative eigenfrequency error at `m` ([`choose_modes`]), `<= tolerance`.
    pub error: f64,
    /// The eigenfrequencies of the full model checked (both states, below the band).
    pub checked: usize,
}

/// The stiffness of `sys` with every site's stiffer face engaged (its stiffest contact state).
fn stiffest(sys: &System) -> DMatrix<f64> {
    let mut k = sys.stiffness.clone();
    for s in &sys.sites {
        let kf = [s.pos, s.neg]
            .iter()
            .flatten()
            .map(|f| f.stiffness)
            .fold(0.0, f64::max);
        k[(s.dof, s.dof)] += kf;
    }
    k
}

/// The smallest `m` whose reduction keeps every undamped eigenfrequency of `sys` below `band`
/// (dimensionless omega) within relative `tolerance`, in the open state (no face engaged) and in
/// the stiffest contact state (every site's stiffer face engaged): `max_j (w_r,j / w_j - 1)`
/// over the full model's `w_j <= band` of both states, `w_r,j` the reduced model's `j`-th
/// (`reduction.tolerance`, `reduction.band`; docs/supports.md, "Modal reduction").
///
/// With `residuals` the reductions measured carry the residual shapes ([`residual_shapes`]).
/// The reduced eigenfrequencies are Rayleigh-Ritz values of nested subspaces (the basis for
/// `m + 1` holds the one for `m`; with the residual shapes too, since `span(Phi_m, R_m) =
/// span(Phi_m, K_ii^-1 [f_i, ...])` up to the residuals below 1e-8 of their response left out),
/// so each falls monotonically to the full model's as `m`
/// grows and the smallest `m` is found by bisection.
///
/// # Errors
/// [`ModelError::Linalg`] as [`interface_modes`]; [`ModelError::InvalidParameter`] naming
/// `reduction.tolerance` if even every mode misses it (round-off: the bound is 1e-8).
pub fn choose_modes(
    sys: &System,
    tolerance: f64,
    band: f64,
    residuals: bool,
) -> Result<ModeChoice, ModelError> {
    let im = interface_modes(sys)?;
    let states = [sys.stiffness.clone(), stiffest(sys)];
    let full: Vec<Vec<f64>> = states
        .iter()
        .map(|k| {
            super::modes::eigenfrequencies(&sys.mass, k)
                .map(|w| w.into_iter().filter(|&w| w <= band).collect())
        })
        .collect::<Result<_, _>>()?;
    let checked = full.iter().map(Vec::len).sum();
    let error = |m: usize| -> Result<f64, ModelError> {
        let sv = match residuals {
            true => residual_shapes(&im, m).0,
            false => DMatrix::zeros(im.inner.len(), 0),
        };
        let t = basis(sys.ndof(), &im, m, &sv);
        let mr = t.transpose() * &sys.mass * &t;
        let mut worst = 0.0f64;
        for (k, w) in states.iter().zip(&full) {
            let kr = t.transpose() * k * &t;
            // (`eigenfrequencies` reads `K`'s lower triangle and symmetrizes its own product.)
            let wr = super::modes::eigenfrequencies(&mr, &kr)?;
            if wr.len() < w.len() {
                return Ok(f64::INFINITY);
            }
            for (a, b) in wr.iter().zip(w) {
                worst = worst.max(a / b - 1.0);
            }
        }
        Ok(worst)
    };
    let ni = interior_dofs(sys);
    let top = error(ni)?;
    if top > tolerance {
        return Err(super::invalid(
            "reduction.tolerance",
            tolerance,
            format!("a tolerance this model can meet: with every mode kept the eigenfrequencies below the band differ by {top:e}"),
        ));
    }
    let (mut lo, mut hi, mut at_hi) = (0usize, ni, top);
    let e0 = error(0)?;
    if e0 <= tolerance {
        return Ok(ModeChoice {
            modes: 0,
            error: e0,
            checked,
        });
    }
    // error(lo) > tolerance >= error(hi).
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        let e = error(mid)?;
        if e <= tolerance {
            (hi, at_hi) = (mid, e);
        } else {
            lo = mid;
        }
    }
    Ok(ModeChoice {
        modes: hi,
        error: at_hi,
        checked,
    })
}

impl Reduction {
    /// The physical first-order state `(T q, T q')` (2n) of a reduced state `(q, q')`.
    pub fn full_state(&self, y: &DVector<f64>) -> DVector<f64> {
        let (n, nr) = self.basis.shape();
        let mut out = DVector::zeros(2 * n);
        out.rows_mut(0, n).copy_from(&(&self.basis * y.rows(0, nr)));
        out.rows_mut(n, n)
            .copy_from(&(&self.basis * y.rows(nr, nr)));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::exact::ExactIntegrator;
    use crate::integrate::{run_until, State, Time};
    use crate::model::{ModelConfig, SiteConfig};

    /// A 16-element beam with three two-sided sites (nodes 6, 11, 16).
    fn three_sites() -> System {
        let mut cfg = ModelConfig::default();
        cfg.beam.elements = 16;
        cfg.contact.node = 16;
        let site = |node| SiteConfig {
            node: Some(node),
            ..SiteConfig::default()
        };
        cfg.contacts = vec![SiteConfig::default(), site(6), site(11)];
        cfg.build().unwrap()
    }

    /// The switches of `periods` periods from rest at omega = 6.5: (face slot, tau, v).
    fn switches(sys: &System, periods: u64) -> Vec<(usize, f64, f64)> {
        let mut integ = ExactIntegrator::new(sys, 6.5).unwrap();
        let mut st = State::at_rest(sys);
        let mut out = Vec::new();
        run_until(&mut integ, &mut st, Time::period_start(periods), |e, _| {
            out.push((e.face.slot(), e.tau, e.v))
        })
        .unwrap();
        out
    }

    /// The largest switch-time and impact-velocity differences of `b` against `a` over their
    /// common switches, and whether the face sequences agree.
    fn errors(a: &[(usize, f64, f64)], b: &[(usize, f64, f64)]) -> (f64, f64, bool) {
        let same = a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.0 == y.0);
        let (mut et, mut ev) = (0.0f64, 0.0f64);
        for (x, y) in a.iter().zip(b) {
            if x.0 != y.0 {
                return (f64::INFINITY, f64::INFINITY, false);
            }
            et = et.max((x.1 - y.1).abs());
            ev = ev.max((x.2 - y.2).abs());
        }
        (et, ev, same)
    }

    #[test]
    fn all_modes_reproduce_the_full_model_to_round_off() {
        let sys = three_sites();
        let r = reduce(&sys, interior_dofs(&sys), false).unwrap();
        assert_eq!(r.system.ndof(), sys.ndof());
        let full = switches(&sys, 2);
        let red = switches(&r.system, 2);
        assert!(full.len() > 6, "{} switches", full.len());
        let (et, ev, same) = errors(&full, &red);
        assert!(same, "the same switch sequence");
        let w = crate::model::modes::eigenfrequencies(&sys.mass, &sys.stiffness).unwrap();
        let kappa = f64::EPSILON * (w[w.len() - 1] / w[0]).powi(2);
        // Two exact integrations of one model in two bases differ by the integrator's own error
        // level, eps (w_max / w_1)^2 (the eigenvector conditioning of a stiff model, 6.3e-9
        // here), grown over two periods of impacts: measured 1.9e-8 = 3.0 kappa in tau.
        assert!(
            et < 10.0 * kappa && ev < 1e3 * kappa,
            "tau {et:e}, v {ev:e}, kappa {kappa:e}"
        );
        // The physical state comes back: the first switch's dof value is the threshold.
        let mut integ = ExactIntegrator::new(&r.system, 6.5).unwrap();
        let mut st = State::at_rest(&r.system);
        let mut full_at = None;
        run_until(&mut integ, &mut st, Time::period_start(5), |e, s| {
            if full_at.is_none() {
                full_at = Some((e.face, r.full_state(&s.y)));
            }
        })
        .unwrap();
        let (face, y) = full_at.unwrap();
        let d = sys.sites[face.site].dof;
        assert!((y[d] - sys.threshold(face)).abs() < 1e-12, "x_d = {}", y[d]);
    }

    /// The error of the reduced model against the full one falls as `m` grows: the switches of
    /// the first 3 periods from rest at m = 8, 12, 16, 24 and all 31 modes (at m = 2 and 4 the
    /// switch sequence differs). Measured: 2.1e-3, -, 3.5e-5, -, 6.3e-8 in tau.
    #[test]
    fn the_reduced_model_converges_to_the_full_one_as_modes_grow() {
        let sys = three_sites();
        let full = switches(&sys, 3);
        let mut table = Vec::new();
        for m in [8, 12, 16, 24, interior_dofs(&sys)] {
            let r = reduce(&sys, m, false).unwrap();
            let (et, ev, same) = errors(&full, &switches(&r.system, 3));
            table.push((m, et, ev, same));
        }
        let shown: Vec<String> = table
            .iter()
            .map(|(m, et, ev, s)| format!("m {m}: tau {et:.2e}, v {ev:.2e}, same {s}"))
            .collect();
        let shown = shown.join("\n");
        for w in table.windows(2) {
            assert!(w[1].1 < w[0].1 && w[1].2 < w[0].2, "not monotone:\n{shown}");
        }
        let last = table.last().unwrap();
        assert!(last.3 && last.1 < 1e-6, "{shown}");
        assert!(table[0].3, "8 modes keep the switch sequence:\n{shown}");
    }

    /// The residual shapes are `M_ii`-orthonormal to the kept modes and to each other and
    /// diagonalize `K_ii`; with them the reduced model's static response to its load is the
    /// full model's (the load's static response lies in the basis), which plain Craig-Bampton's
    /// is not for a load between the sites (the default force, at 11/64 of the length).
    #[test]
    fn residual_shapes_are_orthonormal_and_hold_the_loads_static_response() {
        let sys = three_sites();
        let im = interface_modes(&sys).unwrap();
        let m = 4;
        let (r, w2) = residual_shapes(&im, m);
        assert_eq!(r.ncols(), 1 + 3, "the force's and the three sites' inertia");
        let phi = im.phi.columns(0, m);
        let cross = phi.transpose() * &im.m_ii * &r;
        assert!(cross.amax() < 1e-12, "{cross}");
        let gram = r.transpose() * &im.m_ii * &r - DMatrix::identity(4, 4);
        assert!(gram.amax() < 1e-12, "{gram}");
        let kr = r.transpose() * &im.k_ii * &r;
        for i in 0..4 {
            for j in 0..4 {
                let want = if i == j { w2[i] } else { 0.0 };
                assert!((kr[(i, j)] - want).abs() < 1e-10 * w2[3], "{kr}");
            }
        }
        assert!(w2.windows(2).all(|p| p[0] <= p[1]) && w2[0] > im.omega2[m - 1]);
        // Static response: K^-1 f of the full model against T K_r^-1 f_r.
        let exact = sys.stiffness.clone().cholesky().unwrap().solve(&sys.force);
        let top = exact.amax();
        // Two solves of one static problem in two bases differ by the round-off of K's
        // condition, eps (w_max / w_1)^2 = 6.3e-9 here (measured 8.8e-12).
        let w = crate::model::modes::eigenfrequencies(&sys.mass, &sys.stiffness).unwrap();
        let kappa = f64::EPSILON * (w[w.len() - 1] / w[0]).powi(2);
        for (residuals, bound) in [(true, kappa), (false, f64::INFINITY)] {
            let red = reduce(&sys, m, residuals).unwrap();
            let q = red.system.stiffness.clone().cholesky().unwrap();
            let x = &red.basis * q.solve(&red.system.force);
            let err = (&x - &exact).amax() / top;
            if residuals {
                assert!(err < bound, "with residuals {err:e}");
            } else {
                assert!(
                    err > 1e-4,
                    "plain Craig-Bampton misses the interior load: {err:e}"
                );
            }
        }
    }

    /// Under gravity with preloaded faces (the rest state a static equilibrium with contact,
    /// `rod::static_equilibrium`), the reduced model's rest state with residual shapes is the
    /// full model's sag: the distributed load's static response lies in the basis, the faces
    /// act on site coordinates. Plain Craig-Bampton's sag is off between the sites.
    #[test]
    fn residual_shapes_give_the_full_models_sag_under_gravity() {
        let mut cfg = ModelConfig::default();
        cfg.beam.elements = 16;
        cfg.contact.node = 16;
        cfg.gravity = -9.81;
        let site = |node, gap| SiteConfig {
            node: Some(node),
            gap_pos: Some(Some(gap)),
            ..SiteConfig::default()
        };
        cfg.contacts = vec![SiteConfig::default(), site(6, -0.2), site(11, 0.3)];
        let sys = cfg.build().unwrap();
        let full = sys.constant.as_ref().unwrap().rest.clone();
        let top = full.amax();
        let w = crate::model::modes::eigenfrequencies(&sys.mass, &sys.stiffness).unwrap();
        let kappa = f64::EPSILON * (w[w.len() - 1] / w[0]).powi(2);
        for residuals in [true, false] {
            let red = reduce(&sys, 4, residuals).unwrap();
            let rest = &red.basis * &red.system.constant.as_ref().unwrap().rest;
            let err = (&rest - &full).amax() / top;
            match residuals {
                // Two solves of one static problem in two bases: below eps (w_max / w_1)^2 =
                // 6.3e-9 (measured 7.2e-14; plain Craig-Bampton 5.3e-3).
                true => assert!(err < kappa, "with residuals {err:e}, kappa {kappa:e}"),
                false => assert!(err > 1e-4, "plain Craig-Bampton's sag {err:e}"),
            }
        }
    }

    #[test]
    fn too_many_modes_are_refused_naming_the_key() {
        let sys = three_sites();
        let e = reduce(&sys, interior_dofs(&sys) + 1, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("reduction.modes") && e.contains("0..=31"), "{e}");
    }
}
