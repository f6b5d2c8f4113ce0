//! The full-length rod's model terms beyond the paper's cantilever: the **end conditions**
//! (`beam.end0`, `beam.end1`: [`End`]), **intermediate springs** (`supports.K.*`:
//! [`SpringConfig`]) and the **constant loads** (`gravity`, `loads.K.static`: [`ConstantLoad`]),
//! with their validation ([`validate_rod`]) and the static equilibrium they set
//! ([`static_equilibrium`]). Equations and choices: `docs/supports.md` ("Ends, springs and
//! constant loads"); keys: `docs/scenes.md`.
//!
//! A clamped or pinned end is an exact constraint: its constrained dofs (the deflection, and for
//! a clamp the rotation) are removed from `M`, `K`, `C` and every load ([`free_dofs`]), so the
//! [`super::System`] has `2 (n + 1) - c` dofs, `c` the number of constrained ones, listed in
//! the order of the full vector (node 0's deflection and rotation, node 1's, ...). A node's
//! deflection is then at [`deflection_dof`], not `2 node`.

use super::config::{BeamConfig, ModelConfig, ModelKind};
use super::supports::Side;
use super::validate::SPAN;
use super::{invalid, ModelError, System};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// The condition at one end of the beam.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum End {
    /// Deflection and rotation fixed (both dofs removed).
    Clamped,
    /// Deflection fixed, rotation free (the deflection dof removed).
    Pinned,
    /// No support.
    Free,
    /// The lateral spring `beam.k_tra` (N/m) and the torsion spring `beam.k_rot` (N m/rad) of
    /// the paper's rod (Table 1), at this end.
    Springs,
}

impl End {
    /// The allowed values, as an error message lists them.
    pub const ALLOWED: &'static str = "one of clamped, pinned, free, springs";

    /// Whether this is [`End::Springs`] (`beam.end0`'s default, left out of the serialized model).
    pub fn is_springs(&self) -> bool {
        *self == End::Springs
    }

    /// Whether this is [`End::Free`] (`beam.end1`'s default, left out of the serialized model).
    pub fn is_free(&self) -> bool {
        *self == End::Free
    }

    /// Whether the end fixes the deflection and the rotation.
    pub fn fixes(self) -> (bool, bool) {
        match self {
            End::Clamped => (true, true),
            End::Pinned => (true, false),
            End::Free | End::Springs => (false, false),
        }
    }

    /// The name, as in a scene.
    pub fn name(self) -> &'static str {
        match self {
            End::Clamped => "clamped",
            End::Pinned => "pinned",
            End::Free => "free",
            End::Springs => "springs",
        }
    }
}

/// One intermediate (or end) spring support `supports.K.*` (K from 0): a lateral spring and a
/// torsion spring to ground at a beam node, added to `K` (and so to the Rayleigh damping
/// `c_k K`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpringConfig {
    /// The beam node, `0..=beam.elements` (required).
    pub node: Option<usize>,
    /// The lateral spring in N/m, in `[0, 1.48e11]` (1e6 times Table 1's `beam.k_tra`).
    pub k_tra: f64,
    /// The torsion spring in N m/rad, in `[0, 5.35e8]` (1e6 times Table 1's `beam.k_rot`).
    pub k_rot: f64,
}

/// The largest gravity magnitude in m/s^2 (1e3: a hundred g; beyond it no rod stays linear).
pub const GRAVITY_MAX: f64 = 1e3;

/// The largest static point load magnitude in N (1e6 times Table 1's 6 N, as `force.amplitude`).
pub const STATIC_MAX: f64 = 6e6;

/// The full-vector indices of the free dofs of beam `b` (all `2 (n + 1)` but those a clamped
/// or pinned end fixes), ascending.
pub fn free_dofs(b: &BeamConfig) -> Vec<usize> {
    let n = b.elements;
    let (w0, t0) = b.end0.fixes();
    let (w1, t1) = b.end1.fixes();
    (0..2 * (n + 1))
        .filter(|&i| {
            !((i == 0 && w0) || (i == 1 && t0) || (i == 2 * n && w1) || (i == 2 * n + 1 && t1))
        })
        .collect()
}

/// Whether beam `b` has a constrained dof (then the [`super::System`] is reduced).
pub fn constrained(b: &BeamConfig) -> bool {
    b.end0.fixes() != (false, false) || b.end1.fixes() != (false, false)
}

/// The [`super::System`] index of node `node`'s deflection: `2 node` less the constrained dofs
/// before it; `None` when an end condition fixes it (or the node is past the tip).
pub fn deflection_dof(b: &BeamConfig, node: usize) -> Option<usize> {
    if node > b.elements {
        return None;
    }
    free_dofs(b).iter().position(|&i| i == 2 * node)
}

/// Why node `node`'s deflection is no dof: the end condition that fixes it (for messages).
pub fn fixed_by(b: &BeamConfig, node: usize) -> Option<String> {
    let end = if node == 0 {
        ("beam.end0", b.end0)
    } else if node == b.elements {
        ("beam.end1", b.end1)
    } else {
        return None;
    };
    end.1
        .fixes()
        .0
        .then(|| format!("node {node} is {} by {}", end.1.name(), end.0))
}

/// The rows and columns `keep` of `m`.
pub fn reduce_matrix(m: &DMatrix<f64>, keep: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(keep.len(), keep.len(), |i, j| m[(keep[i], keep[j])])
}

/// The entries `keep` of `v`.
pub fn reduce_vector(v: &DVector<f64>, keep: &[usize]) -> DVector<f64> {
    DVector::from_fn(keep.len(), |i, _| v[keep[i]])
}

/// Add the end springs (an end of [`End::Springs`]) and the intermediate springs to the full
/// stiffness `k` (N/m units, dofs `2 node`, `2 node + 1`).
pub fn add_springs(b: &BeamConfig, supports: &[SpringConfig], k: &mut DMatrix<f64>) {
    let n = b.elements;
    if b.end1.is_springs() {
        k[(2 * n, 2 * n)] += b.k_tra;
        k[(2 * n + 1, 2 * n + 1)] += b.k_rot;
    }
    for s in supports {
        if let Some(node) = s.node.filter(|&node| node <= n) {
            k[(2 * node, 2 * node)] += s.k_tra;
            k[(2 * node + 1, 2 * node + 1)] += s.k_rot;
        }
    }
}

/// The dimensional `(M, K)` (kg, N/m) of the beam of `b` with its end springs and the spring
/// supports, reduced to the free dofs ([`free_dofs`]; the full matrices when no end is clamped
/// or pinned).
pub fn assemble(b: &BeamConfig, supports: &[SpringConfig]) -> (DMatrix<f64>, DMatrix<f64>) {
    let (m, mut k) = super::beam::assemble(b);
    add_springs(b, supports, &mut k);
    if !constrained(b) {
        return (m, k);
    }
    let keep = free_dofs(b);
    (reduce_matrix(&m, &keep), reduce_matrix(&k, &keep))
}

/// The full load vector `v` (N) on the free dofs ([`free_dofs`]; `v` itself without a
/// constraint).
pub fn reduce_load(b: &BeamConfig, v: DVector<f64>) -> DVector<f64> {
    if constrained(b) {
        reduce_vector(&v, &free_dofs(b))
    } else {
        v
    }
}

/// The consistent load (N, full vector) of the beam's own weight: `q = rho A g` N/m on every
/// element, `q l [1/2, l/12, 1/2, -l/12]`; cubic Hermite elements reproduce the static
/// deflection of a uniform load exactly at the nodes.
pub fn gravity_load(b: &BeamConfig, g: f64) -> DVector<f64> {
    let n = b.elements;
    let l = b.length / n as f64;
    let q = b.density * b.area * g;
    let mut f = DVector::zeros(2 * (n + 1));
    for e in 0..n {
        let o = 2 * e;
        f[o] += q * l / 2.0;
        f[o + 1] += q * l * l / 12.0;
        f[o + 2] += q * l / 2.0;
        f[o + 3] -= q * l * l / 12.0;
    }
    f
}

/// The constant load of a model and the static equilibrium it sets (dimensionless, System
/// dofs): `K_s x_rest = load + sum of the engaged faces' k g` with `s` the faces engaged at
/// `x_rest` ([`static_equilibrium`]). "Rest" starts are at `x_rest`.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstantLoad {
    /// The constant load `f_c / (m omega0^2 X0)` (n).
    pub load: DVector<f64>,
    /// The static equilibrium under it (n), relative to the undeformed axis (units of X0).
    pub rest: DVector<f64>,
}

/// The most face-set updates of [`static_equilibrium`] (each a linear solve): the semismooth
/// Newton iteration of a convex piecewise-quadratic energy ends after a few, one per face whose
/// state the first guess gets wrong in the usual case.
pub const STATIC_ITERATIONS: usize = 200;

/// The static equilibrium of `sys` under the constant load `load`: the minimiser of the strictly
/// convex energy `x^T K x / 2 + sum_faces k (x_d -+ g)_+^2 / 2 - load^T x` (unique: `K` positive
/// definite, every face's term convex), found by iterating on the face set: from the faces
/// engaged at `x = 0` (the preloaded ones), solve `K_s x = load + g_s`, take the faces engaged at
/// that `x`, until the set repeats.
///
/// # Errors
/// [`ModelError::Linalg`] if a `K_s` is singular; [`ModelError::InvalidParameter`] naming
/// `gravity` if the face sets cycle (no set is consistent within [`STATIC_ITERATIONS`]).
pub fn static_equilibrium(sys: &System, load: &DVector<f64>) -> Result<DVector<f64>, ModelError> {
    let n = sys.ndof();
    let mut s = sys.faces_of(&vec![0.0; n]);
    let mut seen = Vec::new();
    for _ in 0..STATIC_ITERATIONS {
        let mut rhs = load.clone();
        for (i, side, f) in sys.engaged(s) {
            let d = sys.sites[i].dof;
            rhs[d] += match side {
                Side::Pos => f.stiffness * f.gap,
                Side::Neg => -f.stiffness * f.gap,
            };
        }
        let x = sys
            .stiffness_in(s)
            .cholesky()
            .ok_or_else(|| ModelError::Linalg("stiffness matrix is not positive definite".into()))?
            .solve(&rhs);
        let next = sys.faces_of(x.as_slice());
        if next == s {
            return Ok(x);
        }
        if seen.contains(&next) {
            break;
        }
        seen.push(s);
        s = next;
    }
    Err(invalid(
        "gravity",
        "the constant loads",
        format!(
            "constant loads with a static equilibrium found within {STATIC_ITERATIONS} face-set \
             updates (the face sets cycled; move a gap off the static deflection)"
        ),
    ))
}

/// Check the rod's keys of `cfg`: `beam.end0` / `beam.end1` (a beam that the ends and springs
/// hold: at least one clamp, two pins or one end spring / intermediate support), every
/// `supports.K.*`, `gravity` and every `loads.K.static`.
///
/// # Errors
/// [`ModelError::InvalidParameter`] naming the first offending key and its range.
pub fn validate_rod(cfg: &ModelConfig) -> Result<(), ModelError> {
    let b = &cfg.beam;
    let sdof = cfg.model == ModelKind::Sdof;
    let n = b.elements;
    if !sdof && n == 1 && b.end0 == End::Clamped && b.end1 == End::Clamped {
        return Err(invalid(
            "beam.end1",
            "clamped",
            "not clamped at both ends of a one-element beam (no dof would remain)",
        ));
    }
    for (k, s) in cfg.supports.iter().enumerate() {
        let key = |f: &str| format!("supports.{k}.{f}");
        match s.node {
            None => {
                return Err(invalid(
                    &key("node"),
                    "unset",
                    format!("a beam node in 0..={n}"),
                ))
            }
            Some(node) if node > n => {
                return Err(invalid(
                    &key("node"),
                    node,
                    format!("a beam node in 0..={n} (beam.elements = {n})"),
                ))
            }
            _ => {}
        }
        for (f, v, max, unit) in [
            ("k_tra", s.k_tra, 1.48e5 * SPAN, "N/m"),
            ("k_rot", s.k_rot, 5.35e2 * SPAN, "N m/rad"),
        ] {
            if !(v.is_finite() && (0.0..=max).contains(&v)) {
                return Err(invalid(
                    &key(f),
                    v,
                    format!("a number in [0, {max:e}] {unit}"),
                ));
            }
        }
    }
    if sdof && !cfg.supports.is_empty() {
        return Err(invalid(
            "supports.0.node",
            "set",
            "no spring support on the s.d.o.f. (beam only)",
        ));
    }
    let g = cfg.gravity;
    if !(g.is_finite() && g.abs() <= GRAVITY_MAX) {
        return Err(invalid(
            "gravity",
            g,
            format!("a number in [-{GRAVITY_MAX}, {GRAVITY_MAX}] m/s^2"),
        ));
    }
    if sdof && g != 0.0 {
        return Err(invalid(
            "gravity",
            g,
            "0 on the s.d.o.f. (its static load is loads.K.static, in units of beta)",
        ));
    }
    for (i, l) in cfg.loads.iter().enumerate() {
        let v = l.static_n;
        if !(v.is_finite() && v.abs() <= STATIC_MAX) {
            return Err(invalid(
                &format!("loads.{}.static", i + 1),
                v,
                format!("a number in [-{STATIC_MAX:e}, {STATIC_MAX:e}] N"),
            ));
        }
    }
    if !sdof && !supported(cfg) {
        return Err(invalid(
            "beam.end0",
            b.end0.name(),
            format!(
                "ends and supports that hold the beam (beam.end1 = {}, {} spring supports): a \
                 clamped end, two pinned ones, or springs at an end or a support",
                b.end1.name(),
                cfg.supports.len()
            ),
        ));
    }
    Ok(())
}

/// Whether the ends and spring supports can hold the beam without a rigid-body motion (a
/// necessary condition; a singular `K` left is reported by the assembly).
fn supported(cfg: &ModelConfig) -> bool {
    let b = &cfg.beam;
    let fixed = [b.end0, b.end1].iter().filter(|e| e.fixes().0).count();
    let clamp = b.end0 == End::Clamped || b.end1 == End::Clamped;
    let springs = b.end0.is_springs() || b.end1.is_springs();
    clamp || fixed == 2 || springs || !cfg.supports.is_empty()
}
