//! Branch switching and the tree of branches (docs/continuation.md, "Branch switching").
//!
//! What is born at a located point, followed by [`run_tree`] to the depth `settings.switch`:
//! - a symmetry breaking on a symmetric branch: the asymmetric branch (Newton from the
//!   located orbit displaced along the real eigenvector of its multiplier nearest +1, at a
//!   parameter `1e-4 .. 1e-3` beside the point, on the side where it converges to an asymmetric
//!   orbit), followed away from the point, and its mirror image (every point mirrored by
//!   `x -> -x, tau -> tau + T/2` and verified by Newton, which starts on it);
//! - a symmetry breaking met from the asymmetric side: the symmetric branch beyond it;
//! - a flip: the period-doubled branch (`P^{2k}`, `2n` periods) from the orbit displaced along
//!   the eigenvector of the multiplier nearest -1, accepted only if it is not the period-one
//!   orbit (`|P^k(u) - u| > 1e-6 max(1, |u|)`);
//! - a fold in sequential continuation: the branch around it by arclength (in arclength mode
//!   the fold is passed on the same branch).
//!
//! Neimark-Sacker, grazing and impact-count changes start no branch.

use super::engine::{follow, start_point, Branch, Solver};
use super::{Bifurcation, BifurcationKind, BranchPoint, ContinuationError, ContinuationSettings};
use crate::integrate::State;
use crate::model::ModelConfig;
use crate::orbit::{mirror_start, real_eigenvector, solve_with_periods};
use serde::Serialize;

/// How a branch of the tree was started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BranchOrigin {
    /// The branch through the user's start.
    Start,
    /// The asymmetric branch born at a symmetry breaking (computed).
    Asymmetric,
    /// Its mirror image (by symmetry).
    Mirror,
    /// The symmetric branch beyond a symmetry breaking met from the asymmetric side.
    Symmetric,
    /// The period-doubled branch born at a flip.
    PeriodDoubled,
    /// The branch around a fold (arclength), after a sequential run stopped there.
    AroundFold,
}

/// Where a branch was born: the parent's located point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BirthPoint {
    /// The kind of the located point.
    pub kind: BifurcationKind,
    /// Its parameter.
    pub param: f64,
    /// Its index in the parent's `bifurcations`.
    pub bifurcation: usize,
}

/// One branch of the tree.
#[derive(Debug, Clone, Serialize)]
pub struct TreeNode {
    /// Index in [`BranchTree::branches`].
    pub id: usize,
    /// The parent branch's id (`None` for the start).
    pub parent: Option<usize>,
    /// The parent's point it was born at.
    pub born_at: Option<BirthPoint>,
    /// How it was started.
    pub origin: BranchOrigin,
    /// Depth in the tree (0 for the start).
    pub depth: usize,
    /// Map iterates `k` and forcing periods `n` of its orbits.
    pub kn: (usize, u64),
    /// The branch.
    pub branch: Branch,
}

/// A located point whose switch found no branch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FailedSwitch {
    /// The branch it is on.
    pub parent: usize,
    /// Its kind and place.
    pub at: BirthPoint,
}

/// The tree of branches of [`run_tree`].
#[derive(Debug, Clone, Serialize)]
pub struct BranchTree {
    /// The parameter name.
    pub param_name: String,
    /// The branches, parents before children.
    pub branches: Vec<TreeNode>,
    /// Located points (of the switched kinds) from which no branch could be started.
    pub failed_switches: Vec<FailedSwitch>,
}

/// Continue the branch through `guess` and, to the depth `settings.switch`, every branch born
/// at a located point.
///
/// # Errors
/// As [`super::continue_branch`].
pub fn run_tree(
    cfg: &ModelConfig,
    omega: f64,
    guess: &State,
    settings: &ContinuationSettings,
) -> Result<BranchTree, ContinuationError> {
    settings.validate()?;
    let sv = Solver {
        cfg,
        omega,
        s: settings,
    };
    let first = start_point(&sv, guess)?;
    let kn = first.kn;
    let root = follow(&sv, first, None);
    let mut tree = BranchTree {
        param_name: settings.param.name().to_string(),
        branches: vec![TreeNode {
            id: 0,
            parent: None,
            born_at: None,
            origin: BranchOrigin::Start,
            depth: 0,
            kn,
            branch: root,
        }],
        failed_switches: Vec::new(),
    };
    let (lo, hi) = (
        settings.from.min(settings.to),
        settings.from.max(settings.to),
    );
    let mut next = 0;
    while next < tree.branches.len() {
        let node = tree.branches[next].clone();
        next += 1;
        if node.depth >= settings.switch || node.origin == BranchOrigin::Mirror {
            continue;
        }
        for (j, bf) in node.branch.bifurcations.iter().enumerate() {
            let at = BirthPoint {
                kind: bf.kind,
                param: bf.param,
                bifurcation: j,
            };
            let born = born_at(&sv, &node, bf, (lo, hi));
            if born.is_empty()
                && matches!(
                    bf.kind,
                    BifurcationKind::SymmetryBreaking | BifurcationKind::Flip
                )
            {
                tree.failed_switches.push(FailedSwitch {
                    parent: node.id,
                    at,
                });
            }
            for (origin, branch) in born {
                let id = tree.branches.len();
                let kn = branch.points.first().map_or(node.kn, |p| p.kn);
                tree.branches.push(TreeNode {
                    id,
                    parent: Some(node.id),
                    born_at: Some(at),
                    origin,
                    depth: node.depth + 1,
                    kn,
                    branch,
                });
            }
        }
    }
    Ok(tree)
}

/// The settings of a child branch from `from` towards `to`.
fn child_settings(s: &ContinuationSettings, from: f64, to: f64) -> ContinuationSettings {
    let mut c = s.clone();
    c.from = from;
    c.to = to;
    c
}

fn born_at(
    sv: &Solver,
    node: &TreeNode,
    bf: &Bifurcation,
    (lo, hi): (f64, f64),
) -> Vec<(BranchOrigin, Branch)> {
    let Some(pt) = bf.point.as_ref() else {
        return Vec::new();
    };
    let s = sv.s;
    let bound = |p: f64| if p >= bf.param { hi } else { lo };
    let pts = &node.branch.points;
    let after = pts
        .get(bf.segment + 1)
        .map_or(1.0, |q| (q.param - bf.param).signum());
    let after = if after == 0.0 { 1.0 } else { after };
    match bf.kind {
        BifurcationKind::SymmetryBreaking if !bf.from_asymmetric => {
            let Some(a) = displaced(sv, pt, after, bf.param, 1.0, pt.kn, |o| {
                !o.symmetric && o.tests.defect.as_ref().is_some_and(|d| d.norm() > 1e-6)
            }) else {
                return Vec::new();
            };
            let cs = child_settings(s, a.param, bound(a.param));
            if (cs.to - cs.from).abs() < 1e-12 {
                return Vec::new();
            }
            let csv = Solver {
                cfg: sv.cfg,
                omega: sv.omega,
                s: &cs,
            };
            let b = follow(&csv, a, None);
            let m = mirror_branch(&csv, &b);
            vec![(BranchOrigin::Asymmetric, b), (BranchOrigin::Mirror, m)]
        }
        BifurcationKind::SymmetryBreaking => {
            // Beyond the point, in the direction the parent was heading.
            let prev = &node.branch.points[bf.segment.min(node.branch.points.len() - 1)];
            let d = (bf.param - prev.param).signum();
            let to = if d > 0.0 { hi } else { lo };
            if (to - bf.param).abs() < 1e-12 {
                return Vec::new();
            }
            let cs = child_settings(s, bf.param, to);
            let csv = Solver {
                cfg: sv.cfg,
                omega: sv.omega,
                s: &cs,
            };
            vec![(BranchOrigin::Symmetric, follow(&csv, pt.clone(), None))]
        }
        BifurcationKind::Flip => {
            let kn2 = (2 * pt.kn.0, 2 * pt.kn.1);
            let (k, scale) = (pt.kn.0, pt.coords.amax().max(1.0));
            let Some(a) = displaced(sv, pt, after, bf.param, -1.0, kn2, |o| {
                // Not the period-one orbit counted twice.
                let Ok(mut map) = sv.map_at(o.param) else {
                    return false;
                };
                let Some(mut st) = o.start.clone() else {
                    return false;
                };
                map.iterate(&mut st, k, false, |_| {}).is_ok()
                    && (map.coords(&st) - &o.coords).amax() > 1e-6 * scale
            }) else {
                return Vec::new();
            };
            let cs = child_settings(s, a.param, bound(a.param));
            if (cs.to - cs.from).abs() < 1e-12 {
                return Vec::new();
            }
            let csv = Solver {
                cfg: sv.cfg,
                omega: sv.omega,
                s: &cs,
            };
            vec![(BranchOrigin::PeriodDoubled, follow(&csv, a, None))]
        }
        BifurcationKind::CyclicFold if !s.arclength => {
            let a = node.branch.points[bf.segment.min(node.branch.points.len() - 1)].clone();
            let mut cs = child_settings(s, s.from, s.to);
            cs.arclength = true;
            let csv = Solver {
                cfg: sv.cfg,
                omega: sv.omega,
                s: &cs,
            };
            let b = follow(&csv, a, Some(pt.clone()));
            vec![(BranchOrigin::AroundFold, b)]
        }
        _ => Vec::new(),
    }
}

/// Newton at `p* +- delta` (`delta` in `1e-5, 1e-4, 1e-3` times `max(1, |p*|)`, first on the side
/// `after` the parent went on to, where a supercritical branch is born) from the located
/// orbit displaced by `eps max(1, |u|)` (`eps` in `1e-3 .. 0.3`, both signs) along the real
/// eigenvector of its multiplier nearest `mu`, for the orbit `kn`; the first converged point
/// with `accept` is returned.
fn displaced(
    sv: &Solver,
    pt: &BranchPoint,
    after: f64,
    p_star: f64,
    mu: f64,
    kn: (usize, u64),
    accept: impl Fn(&BranchPoint) -> bool,
) -> Option<BranchPoint> {
    let mut map = sv.map_at(p_star).ok()?;
    let st = pt.start.clone()?;
    // At the point itself Newton may stall on the singular direction: then there is no
    // direction to displace along, and no switch from this point.
    let (o, _) = solve_with_periods(&mut map, &st, pt.kn.0, pt.kn.1, &sv.s.newton).ok()?;
    let m = o
        .multipliers
        .iter()
        .filter(|z| z.im == 0.0)
        .min_by(|a, b| (a.re - mu).abs().total_cmp(&(b.re - mu).abs()))?
        .re;
    let v = real_eigenvector(&o.jacobian, m)?;
    let scale = o.coords.amax().max(1.0);
    let ps = p_star.abs().max(1.0);
    for delta in [1e-5, 1e-4, 1e-3] {
        for side in [after, -after] {
            let p = p_star + side * delta * ps;
            for eps in [1e-3, 1e-2, 3e-2, 0.1, 0.3] {
                for sign in [1.0, -1.0] {
                    let u = &o.coords + &v * (sign * eps * scale);
                    if let Some(b) = sv.correct(p, &u, kn) {
                        if accept(&b) {
                            return Some(b);
                        }
                    }
                }
            }
        }
    }
    None
}

/// The mirror image of a branch: each point's orbit mirrored (`x -> -x`, `tau -> tau + T/2`)
/// and verified by Newton from it (which starts on the root).
fn mirror_branch(sv: &Solver, b: &Branch) -> Branch {
    let mut points = Vec::with_capacity(b.points.len());
    for p in &b.points {
        let Ok(mut map) = sv.map_at(p.param) else {
            continue;
        };
        let Some(st) = p.start.as_ref() else {
            continue;
        };
        let Ok(n) = crate::orbit::solve_with_periods(&mut map, st, p.kn.0, p.kn.1, &sv.s.newton)
        else {
            continue;
        };
        let Ok(m) = mirror_start(&mut map, &n.0) else {
            continue;
        };
        // On Sigma the mirror orbit's impacts on site 1 are the original's on site 2.
        let kn = match sv.s.section {
            crate::poincare::SectionKind::Impact => (p.site2_velocities.len(), p.kn.1),
            crate::poincare::SectionKind::Stroboscopic => p.kn,
        };
        if kn.0 == 0 {
            continue;
        }
        if let Some(q) = sv.correct_state(p.param, &m, kn) {
            points.push(q);
        }
    }
    let bifurcations = b
        .bifurcations
        .iter()
        .map(|x| Bifurcation {
            point: None,
            ..x.clone()
        })
        .collect();
    Branch {
        param_name: b.param_name.clone(),
        points,
        bifurcations,
        stopped: b.stopped.clone(),
        rejected_steps: 0,
    }
}
