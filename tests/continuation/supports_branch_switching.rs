//! Branch switching at a symmetry breaking of a mirror-symmetric two-site beam (the default
//! beam plus a site at node 2 with gaps 1.5 / 1.5; site 0 has the paper's equal gaps, so
//! `System::is_mirror_symmetric()`), by the one engine's `continuation::run_tree`.
//!
//! The symmetric period-one branch on Sigma_t, continued by pseudo-arclength from 6.0 past its
//! cyclic fold, has a located symmetry breaking on its unstable part; the tree switches onto
//! the asymmetric branch born there. Checked against oracles outside the engine:
//! - symmetry: each asymmetric point, re-solved by Newton (`orbit::solve`), is not its own
//!   mirror image (`Orbit.symmetric` false, and its mirror is another orbit far above Newton's
//!   tolerance), while the mirror image (`orbit::mirror_start`) is a fixed point of the map to
//!   Newton's tolerance without any correction, and the tree's mirror branch is that image;
//! - the pitchfork: at the located point the symmetric orbit's multiplier nearest +1 crosses
//!   +1 (independent Newton solves at `omega_b -+ 1e-5`), and the asymmetric orbits, solved by
//!   Newton at `omega_b + eps`, approach the symmetric ones like `sqrt(eps)`.

use std::sync::OnceLock;
use vibroimpact::continuation::{
    run_tree, Bifurcation, BifurcationKind, BranchOrigin, BranchTree, ContinuationSettings, Param,
    TreeNode,
};
use vibroimpact::integrate::State;
use vibroimpact::model::ModelConfig;
use vibroimpact::orbit::{mirror_start, solve, transient_guess, NewtonSettings, Orbit, ShootInfo};
use vibroimpact::poincare::{PoincareMap, SectionKind};

use crate::support::models;
use models::two_site_beam;

/// The tree of [`tree`], computed once for the tests of this file.
fn shared_tree() -> &'static (ModelConfig, BranchTree) {
    static TREE: OnceLock<(ModelConfig, BranchTree)> = OnceLock::new();
    TREE.get_or_init(|| {
        let cfg = two_site_beam();
        let t = tree(&cfg);
        (cfg, t)
    })
}

fn map_at(cfg: &ModelConfig, omega: f64) -> PoincareMap {
    PoincareMap::new(&cfg.build().unwrap(), omega, SectionKind::Stroboscopic).unwrap()
}

/// Newton (`orbit::solve`, one period) at `omega` from `guess`.
fn orbit_at(cfg: &ModelConfig, omega: f64, guess: &State) -> (Orbit, ShootInfo) {
    solve(
        &mut map_at(cfg, omega),
        guess,
        1,
        &NewtonSettings::default(),
    )
    .unwrap_or_else(|e| panic!("no period-one orbit at omega = {omega}: {e}"))
}

/// The tree of branches from the symmetric attractor at 6.0 (300 periods from rest, as
/// `vibroimpact continue` starts) to 7.0, branch-switching depth 1.
fn tree(cfg: &ModelConfig) -> BranchTree {
    let mut m = map_at(cfg, 6.0);
    let sys = cfg.build().unwrap();
    let g = transient_guess(&mut m, &State::at_rest(&sys), 300).unwrap();
    let (o, _) = orbit_at(cfg, 6.0, &g);
    assert!(o.symmetric && o.stable(), "the symmetric attractor at 6.0");
    let mut s = ContinuationSettings::new(Param::Omega, 6.0, 7.0, 0.01, SectionKind::Stroboscopic);
    s.arclength = true;
    s.switch = 1;
    run_tree(cfg, 6.0, &o.start, &s).unwrap()
}

/// The located symmetry breaking on the start branch and the branches of `origin` born there.
fn born_at_symmetry_breaking(t: &BranchTree, origin: BranchOrigin) -> (Bifurcation, &TreeNode) {
    let root = &t.branches[0];
    let sbs: Vec<(usize, &Bifurcation)> = root
        .branch
        .bifurcations
        .iter()
        .enumerate()
        .filter(|(_, b)| b.kind == BifurcationKind::SymmetryBreaking)
        .collect();
    assert_eq!(sbs.len(), 1, "{:?}", root.branch.bifurcations);
    let (j, sb) = sbs[0];
    assert!(sb.resolved && !sb.from_asymmetric, "{sb:?}");
    let child = t
        .branches
        .iter()
        .find(|n| {
            n.origin == origin
                && n.parent == Some(0)
                && n.born_at.is_some_and(|b| b.bifurcation == j)
        })
        .unwrap_or_else(|| panic!("no {origin:?} branch at the symmetry breaking {}", sb.param));
    (sb.clone(), child)
}

/// Distance on Sigma_t relative to the orbit's size, `|a - b|_inf / max(1, |a|_inf)`: the
/// scale of Newton's acceptance test.
fn rel_dist(a: &Orbit, b: &nalgebra::DVector<f64>) -> f64 {
    (&a.coords - b).amax() / a.coords.amax().max(1.0)
}

#[test]
fn asymmetric_branch_is_not_mirror_symmetric_and_its_mirror_image_is_an_orbit() {
    let (cfg, t) = shared_tree();
    let sys = cfg.build().unwrap();
    assert_eq!(sys.sites.len(), 2);
    assert!(sys.is_mirror_symmetric(), "{:?}", sys.sites);
    assert!(
        t.branches[0].branch.points.iter().all(|p| p.symmetric),
        "the start branch is symmetric"
    );
    let (sb, asym) = born_at_symmetry_breaking(t, BranchOrigin::Asymmetric);
    let (_, mirror) = born_at_symmetry_breaking(t, BranchOrigin::Mirror);
    let pts = &asym.branch.points;
    println!(
        "symmetry breaking at {:.10}; asymmetric branch: {} points in [{:.6}, {:.6}], stopped {:?}; mirror branch {} points",
        sb.param,
        pts.len(),
        pts.first().unwrap().param,
        pts.last().unwrap().param,
        asym.branch.stopped,
        mirror.branch.points.len()
    );
    assert!(pts.len() >= 10, "a branch, not a point");
    assert_eq!(
        mirror.branch.points.len(),
        pts.len(),
        "every point has its mirror"
    );
    let (mut min_mirror_dist, mut max_mirror_res, mut max_tree_mirror) = (f64::MAX, 0.0f64, 0.0f64);
    for (p, q) in pts.iter().zip(&mirror.branch.points) {
        assert!(!p.symmetric, "engine: symmetric point at {}", p.param);
        let (o, _) = orbit_at(cfg, p.param, p.start.as_ref().unwrap());
        assert!(!o.symmetric, "Newton's orbit at {} is symmetric", p.param);
        // The mirror image x -> -x, tau -> tau + T/2, moved to the next period start.
        let mut m = map_at(cfg, p.param);
        let image = mirror_start(&mut m, &o).unwrap();
        let mut after = image.clone();
        m.iterate(&mut after, 1, false, |_| {}).unwrap();
        let res = (&after.y - &image.y).amax() / image.y.amax().max(1.0);
        let (om, info) = orbit_at(cfg, p.param, &image);
        let moved = rel_dist(&om, &image.y);
        let dist = rel_dist(&o, &om.coords);
        // The tree's mirror branch at the same parameter is this image.
        assert_eq!(q.param, p.param);
        let tree_mirror = rel_dist(&om, &q.coords);
        min_mirror_dist = min_mirror_dist.min(dist);
        max_mirror_res = max_mirror_res.max(res.max(moved));
        max_tree_mirror = max_tree_mirror.max(tree_mirror);
        println!(
            "  omega {:.9}: |P(image) - image| {res:.1e}, Newton from the image {} iterations (moved {moved:.1e}), orbit-to-mirror distance {dist:.3e}, tree's mirror {tree_mirror:.1e}",
            p.param, info.iterations
        );
    }
    println!(
        "smallest orbit-to-mirror distance {min_mirror_dist:.3e}; largest mirror residual {max_mirror_res:.1e}; tree's mirror branch off by {max_tree_mirror:.1e} (relative to max(1, |u|))"
    );
    // The image is a fixed point of P as closely as Newton accepts the orbit itself
    // (|P(u) - u| <= 1e-11 max(1, |u|)): it is produced by the symmetry, and the half-period
    // shift adds only the round-off of one more period's integration (~1e-14). So it needs no
    // correction (measured: residual <= 1.9e-12 relative, the largest at the branch's last
    // point; 0 Newton iterations everywhere). The tree's mirror branch is the same Newton
    // from the same image (measured: identical).
    assert!(max_mirror_res <= 1e-11, "{max_mirror_res:e}");
    assert!(max_tree_mirror <= 1e-11, "{max_tree_mirror:e}");
    // Not the same orbit: 1e-6 relative is 1e5 times Newton's tolerance and ten times the
    // library's own symmetry threshold (1e-7); the asymmetric orbits are O(sqrt(omega -
    // omega_b)) from their mirrors (measured: from 9.6e-3 at the first point, 6.6e-5 above
    // omega_b, up to 0.58).
    assert!(min_mirror_dist >= 1e-6, "{min_mirror_dist:e}");
}

#[test]
fn asymmetric_branch_meets_the_symmetric_branch_like_a_pitchfork() {
    let (cfg, t) = shared_tree();
    let (sb, asym) = born_at_symmetry_breaking(t, BranchOrigin::Asymmetric);
    let wb = sb.param;
    let s_start = sb.point.as_ref().unwrap().start.clone().unwrap();
    // The symmetric orbit's real multiplier nearest +1 passes +1 at the located point.
    let crit: Vec<f64> = [-1e-5, 1e-5]
        .iter()
        .map(|d| {
            let (o, _) = orbit_at(cfg, wb + d, &s_start);
            assert!(o.symmetric, "the symmetric orbit at omega_b {d:+e}");
            let mu = o
                .multipliers
                .iter()
                .filter(|m| m.im == 0.0 && m.re > 0.0)
                .min_by(|a, b| (a.re - 1.0).abs().total_cmp(&(b.re - 1.0).abs()))
                .unwrap()
                .re;
            println!(
                "  symmetric orbit at omega_b {d:+.0e}: multiplier nearest +1 is 1 {:+.6e}",
                mu - 1.0
            );
            mu - 1.0
        })
        .collect();
    // 1e-5 away the multiplier is 5.5e-4 from +1 (measured), far above its round-off.
    assert!(crit[0] * crit[1] < 0.0, "{crit:?}");

    // The asymmetric branch lies on the side omega > omega_b (it starts there and its first
    // point is the tree's Newton solve at omega_b + 1e-5 |omega_b|).
    let a0 = &asym.branch.points[0];
    let e0 = a0.param - wb;
    assert!(e0 > 0.0);
    let (s0, _) = orbit_at(cfg, a0.param, &s_start);
    let da0 = &a0.coords - &s0.coords;
    // At omega_b + eps: the symmetric orbit (Newton from the located point), and the asymmetric
    // one (Newton from the pitchfork's predictor: the symmetric orbit plus the first asymmetric
    // point's offset scaled by sqrt(eps / e0)); their distance d(eps).
    let d: Vec<f64> = [1e-5, 4e-5, 1.6e-4]
        .iter()
        .map(|&eps| {
            let w = wb + eps;
            let (s, _) = orbit_at(cfg, w, &s_start);
            assert!(s.symmetric);
            let g = map_at(cfg, w)
                .state_from(&(&s.coords + &da0 * (eps / e0).sqrt()), 1)
                .unwrap();
            let (a, _) = orbit_at(cfg, w, &g);
            assert!(!a.symmetric, "Newton at omega_b + {eps:e} fell onto the symmetric orbit");
            let d = (&a.coords - &s.coords).amax();
            println!(
                "  omega_b + {eps:.1e}: |asymmetric - symmetric| {d:.6e} ({:.2e} of |u|), d / sqrt(eps) {:.4}",
                d / a.coords.amax(),
                d / eps.sqrt()
            );
            d
        })
        .collect();
    let (r1, r2) = (d[1] / d[0], d[2] / d[1]);
    println!("  ratios d(4 eps) / d(eps): {r1:.6} (eps 1e-5), {r2:.6} (eps 4e-5); sqrt scaling: 2");
    // A pitchfork: d = c sqrt(eps) (1 + b sqrt(eps) + O(eps)), the correction being the
    // O(a^2) shift of the symmetric components; so d(4 eps) / d(eps) = 2 (1 + b sqrt(eps) + ..).
    // Measured b = -3.6 (from d / sqrt(eps) over eps 2.5e-6 .. 6.4e-4), i.e. 2 - r1 = 0.023;
    // 0.05 allows twice that, and excludes the alternatives: branches crossing linearly (4) or
    // not meeting (1).
    assert!((r1 - 2.0).abs() <= 0.05, "{r1}");
    // And the deviation from 2 itself scales like sqrt(eps) (doubles when eps quadruples),
    // as the pitchfork's next order says; an O(eps) correction would quadruple it. [1.5, 2.5]
    // separates the two (measured 2.00).
    let growth = (2.0 - r2) / (2.0 - r1);
    println!("  deviation from 2 grows by {growth:.3} when eps quadruples");
    assert!((1.5..=2.5).contains(&growth), "{growth}");
}
