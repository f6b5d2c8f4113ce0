//! The saddle of a picture and what is measured against it (the `manifold` and `basin`
//! tasks, paper Section 6.2.3, Figs. 19-20): the saddle and its foci found once ([`setup`]), the
//! coordinate scales of the distances ([`scales`]), a focus lifted next to the saddle on Sigma
//! ([`lift_near`]), the focus nearest a point ([`nearest_focus`]), the plotted coordinates
//! ([`plot_axes`]), and the unstable and stable half-manifolds grown from the saddle under the
//! power of the map that makes each half invariant ([`map_power`]).

use super::fixed::{self, FixedPoints, SaddleSearch};
use super::{grow, ForwardMap, HalfManifold, InverseMap, Resolution, Stability};
use crate::model::ModelConfig;
use crate::poincare::{reduced_indices, PoincareMap, SectionKind};
use nalgebra::DVector;

/// `u` with its phase (coordinate 0 on Sigma) moved by whole forcing periods `tp` to the one
/// nearest `p`'s; unchanged on Sigma_t.
pub fn lift_near(
    u: &DVector<f64>,
    p: &DVector<f64>,
    section: SectionKind,
    tp: f64,
) -> DVector<f64> {
    let mut v = u.clone();
    if section == SectionKind::Impact {
        v[0] -= ((v[0] - p[0]) / tp).round() * tp;
    }
    v
}

/// Coordinate scales: the period T for the phase on Sigma; for the displacements (and rotations)
/// together the largest modulus among them over the fixed points, and likewise for the
/// velocities (one scale per group, so that a coordinate that is nearly zero at the fixed points
/// does not dominate the distances), floored at 1e-12.
pub fn scales(
    fp: &FixedPoints,
    section: SectionKind,
    tp: f64,
    ndof: usize,
    contact_dof: usize,
) -> Vec<f64> {
    let m = fp.saddle.coords.len();
    // y-index of each coordinate (None for the phase).
    let yidx: Vec<Option<usize>> = match section {
        SectionKind::Stroboscopic => (0..m).map(Some).collect(),
        SectionKind::Impact => std::iter::once(None)
            .chain(reduced_indices(ndof, contact_dof).into_iter().map(Some))
            .collect(),
    };
    let pts: Vec<&DVector<f64>> = std::iter::once(&fp.saddle.coords)
        .chain(fp.foci.iter().map(|f| &f.coords))
        .collect();
    let group_max = |vel: bool| {
        (0..m)
            .filter(|&i| yidx[i].is_some_and(|y| (y >= ndof) == vel))
            .flat_map(|i| pts.iter().map(move |c| c[i].abs()))
            .fold(0.0, f64::max)
            .max(1e-12)
    };
    let (sx, sv) = (group_max(false), group_max(true));
    yidx.iter()
        .map(|y| match y {
            None => tp,
            Some(y) if *y >= ndof => sv,
            Some(_) => sx,
        })
        .collect()
}

/// A period-one saddle of a picture (the `manifold` and `basin` tasks) with what the picture
/// measures against: its fixed points, the section map, the forcing period, the foci lifted next
/// to the saddle (on Sigma the phase of each focus moved by whole periods to the saddle's) and
/// the coordinate scales of the distances ([`scales`]).
#[derive(Debug, Clone)]
pub struct Setup {
    /// The saddle, its multipliers and eigenvectors, and the stable foci.
    pub fp: FixedPoints,
    /// The section map at the saddle's omega.
    pub map: PoincareMap,
    /// The forcing period `T = 2 pi / omega`.
    pub tp: f64,
    /// The foci's coordinates, lifted next to the saddle.
    pub foci: Vec<DVector<f64>>,
    /// The coordinate scales.
    pub scale: Vec<f64>,
}

/// The saddle of `cfg` at `omega` on `section` (found by [`fixed::find`], from rest or by
/// continuation from `continue_from`, after `transient` map iterates) with its foci and scales.
///
/// # Errors
/// No saddle ([`crate::manifold::ManifoldError`]), the model's assembly, the map.
pub fn setup(cfg: &ModelConfig, search: &SaddleSearch) -> Result<Setup, crate::Error> {
    let (omega, section) = (search.omega, search.section);
    let fp = fixed::find(cfg, search)?;
    let sys = cfg.build()?;
    let map = PoincareMap::new(&sys, omega, section)?;
    let tp = map.period();
    let (ndof, cdof) = (sys.ndof(), sys.dof(sys.reference_face()));
    let foci = fp
        .foci
        .iter()
        .map(|f| lift_near(&f.coords, &fp.saddle.coords, section, tp))
        .collect();
    let scale = scales(&fp, section, tp, ndof, cdof);
    Ok(Setup {
        fp,
        map,
        tp,
        foci,
        scale,
    })
}

/// Indices of the two plotted coordinates of a picture and their names: `(phase, v_c)` on Sigma, `(x_c, v_c)`
/// on Sigma_t.
pub fn plot_axes(
    cfg: &ModelConfig,
    section: SectionKind,
) -> Result<([usize; 2], [String; 2]), crate::Error> {
    let sys = cfg.build()?;
    let (n, c) = (sys.ndof(), sys.dof(sys.reference_face()));
    Ok(match section {
        SectionKind::Impact => {
            let r = reduced_indices(n, c);
            let iv = r
                .iter()
                .position(|&i| i == n + c)
                .map(|p| p + 1)
                .unwrap_or(1);
            (
                [0, iv],
                [
                    "tau mod T (impact phase, lifted)".into(),
                    "v_c (impact velocity)".into(),
                ],
            )
        }
        SectionKind::Stroboscopic => (
            [c, n + c],
            ["x_c at tau = 0 mod T".into(), "v_c at tau = 0 mod T".into()],
        ),
    })
}

/// The power `m` of the map used to grow a half-manifold with multiplier `mu` (`|mu| > 1`): the
/// smallest even `m` (for `mu < 0`, so that each half is invariant) or any `m` (for `mu > 0`)
/// with `|mu|^m >= 2`, at most 1000. `W^u` of `P^m` is `W^u` of `P`; a weak saddle (`mu` = 1.009
/// for the beam near its symmetry breaking) would otherwise need thousands of short levels.
pub fn map_power(mu: f64) -> usize {
    let a = mu.abs();
    let mut m = if a > 1.0 {
        (2f64.ln() / a.ln()).ceil().max(1.0) as usize
    } else {
        1
    };
    if mu < 0.0 && m % 2 == 1 {
        m += 1;
    }
    m.min(1000)
}

/// The two unstable half-manifolds `Wu+`, `Wu-` of the saddle, grown under `P^m`
/// ([`map_power`] of its unstable multiplier) to the resolution `res`.
pub fn unstable_halves(su: &Setup, res: &Resolution) -> Vec<(String, HalfManifold)> {
    let fp = &su.fp;
    let p = &fp.saddle.coords;
    let k2 = map_power(fp.mu);
    let periods = fp.saddle.periods * k2 as u64;
    let mut fwd = ForwardMap {
        map: su.map.clone(),
        k: k2,
        periods,
    };
    let mu = fp.mu.powi(k2 as i32);
    let mut out = Vec::new();
    for side in [1i8, -1] {
        let h = grow(&mut fwd, p, &fp.e_u, mu, side, Stability::Unstable, res);
        out.push((format!("Wu{}", if side > 0 { "+" } else { "-" }), h));
    }
    out
}

/// The two stable half-manifolds `Ws+`, `Ws-` of the saddle with stable multiplier `lam` and
/// eigenvector `e_s`, grown under the inverse map `inv` (of power [`map_power`]`(1 / lam)`,
/// the s.d.o.f.'s closed form of eq. A.2) to the resolution `res`.
pub fn stable_halves(
    su: &Setup,
    inv: &mut InverseMap,
    lam: f64,
    e_s: &DVector<f64>,
    res: &Resolution,
) -> Vec<(String, HalfManifold)> {
    let p = &su.fp.saddle.coords;
    let m_inv = 1.0 / lam.powi(map_power(1.0 / lam) as i32);
    [1i8, -1]
        .into_iter()
        .map(|side| {
            let h = grow(inv, p, e_s, m_inv, side, Stability::Stable, res);
            (format!("Ws{}", if side > 0 { "+" } else { "-" }), h)
        })
        .collect()
}

/// The focus nearest to `q` (index into `foci`) and its scaled distance, `q` lifted next to each
/// focus on Sigma; `None` without foci.
pub fn nearest_focus(
    q: &DVector<f64>,
    foci: &[DVector<f64>],
    res: &Resolution,
    section: SectionKind,
    tp: f64,
) -> Option<(usize, f64)> {
    foci.iter()
        .enumerate()
        .map(|(i, f)| (i, res.dist(&lift_near(q, f, section, tp), f)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
}
