//! Locating on an accepted segment of a branch: the sign changes of the test functions
//! (fold, flip, Neimark-Sacker, symmetry breaking, symmetry defect), the impact-count change and
//! grazing, each bisected to 1e-9 in the parameter (docs/continuation.md); the symmetric
//! orbit's own equation `G(y) = y` near a symmetry breaking.

use super::engine::{dist, point, Solver};
use super::testfn;
use super::{Bifurcation, BifurcationKind, BranchPoint};
use crate::orbit::{solve_with_periods, NewtonSettings};
use nalgebra::DVector;

/// Sign of a value with 0 counted as its own class.
fn sgn(x: f64) -> i8 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

/// Locate every event on the accepted segment `a -> b` (index `i` of `a`) into `out`. Returns
/// false if the impacts per period changed and the change could not be followed continuously
/// (the bisection's bracket did not close: the two points are on different branches).
pub(crate) fn accept_segment(
    sv: &Solver,
    a: &BranchPoint,
    b: &BranchPoint,
    i: usize,
    w: f64,
    out: &mut Vec<Bifurcation>,
) -> bool {
    if !sv.s.locate {
        return true;
    }
    let ta = &a.tests;
    let tb = &b.tests;
    let sym = a.symmetric && b.symmetric;
    // Fold: on a symmetric branch det(DP - I) = det(DG - I) det(DG + I); the symmetric fold is
    // the first factor.
    let fold = match (sym, ta.symmetric_fold, tb.symmetric_fold) {
        (true, Some(x), Some(y)) => sgn(x) != sgn(y),
        _ => sgn(ta.fold) != sgn(tb.fold),
    };
    if fold {
        let sa = if sym {
            ta.symmetric_fold.map(sgn)
        } else {
            None
        };
        let sa_plain = sgn(ta.fold);
        let pred = move |p: &BranchPoint| match sa {
            Some(s0) => p.tests.symmetric_fold.map(sgn) == Some(s0),
            None => sgn(p.tests.fold) == sa_plain,
        };
        if let Some(bf) = locate(sv, a, b, i, &pred, BifurcationKind::CyclicFold) {
            out.push(bf);
        }
    }
    if sgn(ta.flip) != sgn(tb.flip) {
        let s0 = sgn(ta.flip);
        let pred = move |p: &BranchPoint| sgn(p.tests.flip) == s0;
        if let Some(bf) = locate(sv, a, b, i, &pred, BifurcationKind::Flip) {
            out.push(bf);
        }
    }
    if sgn(ta.neimark_sacker) != sgn(tb.neimark_sacker) {
        let s0 = sgn(ta.neimark_sacker);
        let pred = move |p: &BranchPoint| sgn(p.tests.neimark_sacker) == s0;
        if let Some(mut bf) = locate(sv, a, b, i, &pred, BifurcationKind::NeimarkSacker) {
            // Keep it only if a complex pair sits on the unit circle (a real pair mu, 1/mu
            // zeroes the bialternate product too: a neutral saddle, no bifurcation).
            let on_circle = bf
                .multipliers
                .iter()
                .any(|z| z[1] != 0.0 && (z[0].hypot(z[1]) - 1.0).abs() < 1e-5);
            if on_circle {
                bf.angle = testfn::critical_angle(&bf.multipliers);
                out.push(bf);
            }
        }
    }
    if sym {
        if let (Some(x), Some(y)) = (ta.symmetry_breaking, tb.symmetry_breaking) {
            if sgn(x) != sgn(y) {
                if let Some(bf) = sb_on_symmetric(sv, a, b, i) {
                    out.push(bf);
                }
            }
        }
    }
    if let (Some(da), Some(db)) = (&ta.defect, &tb.defect) {
        if da.dot(db) < 0.0 {
            // The branch passed through a symmetric orbit onto the mirror: the symmetry
            // breaking is at the turning point of the parameter, beyond both points (above the
            // larger parameter or below the smaller one; both are tried).
            let (pmax, pmin) = if b.param >= a.param { (b, a) } else { (a, b) };
            let reach = 2.0 * dist(a, b, w) + 1e-6;
            if let Some(bf) =
                sb_ahead(sv, pmax, i, 1.0, reach).or_else(|| sb_ahead(sv, pmin, i, -1.0, reach))
            {
                out.push(bf);
            }
        }
    }
    if a.signature() != b.signature() {
        let na = a.signature();
        let pred = move |p: &BranchPoint| p.signature() == na;
        let Some((lo, hi)) = bisect_segment(sv, a, b, &pred) else {
            return false;
        };
        if !closed(&lo, &hi, w) {
            return false;
        }
        let outside0 = |p: &BranchPoint| {
            p.multipliers
                .iter()
                .filter(|z| z[0].hypot(z[1]) >= 1.0)
                .count()
        };
        // The paper's rod reports site 1's impacts; a model with more faces the face that
        // changed.
        let (impacts, face) = match a.changed_face(b) {
            Some(f) if !a.paper_faces() => {
                let count =
                    |p: &BranchPoint| p.face_impacts.iter().find(|x| x.0 == f).map_or(0, |x| x.1);
                ((count(a), count(b)), Some(f))
            }
            _ => ((a.impacts, b.impacts), None),
        };
        let kind = if outside0(&lo) == outside0(&hi) {
            BifurcationKind::ImpactCountChange
        } else {
            BifurcationKind::Grazing
        };
        out.push(Bifurcation {
            kind,
            resolved: true,
            param: 0.5 * (lo.param + hi.param),
            multipliers: hi.multipliers.clone(),
            angle: None,
            impacts: Some(impacts),
            face,
            segment: i,
            from_asymmetric: false,
            point: Some(hi),
        });
    }
    true
}

/// The bisection bracket closed onto one point of one branch (`|dp| <= 1e-9`, and the states
/// within `1e-6` in the metric: two branches stay apart by far more).
fn closed(lo: &BranchPoint, hi: &BranchPoint, w: f64) -> bool {
    (hi.param - lo.param).abs() <= 1e-9 && dist(lo, hi, w) <= 1e-6
}

fn locate(
    sv: &Solver,
    a: &BranchPoint,
    b: &BranchPoint,
    i: usize,
    pred: &dyn Fn(&BranchPoint) -> bool,
    kind: BifurcationKind,
) -> Option<Bifurcation> {
    let (lo, hi) = bisect_segment(sv, a, b, pred).unwrap_or((a.clone(), b.clone()));
    let w = 1.0 / a.coords.norm_squared().max(1.0);
    Some(Bifurcation {
        kind,
        resolved: closed(&lo, &hi, w),
        param: 0.5 * (lo.param + hi.param),
        multipliers: hi.multipliers.clone(),
        angle: None,
        impacts: None,
        face: None,
        segment: i,
        from_asymmetric: false,
        point: Some(hi),
    })
}

/// Bisection along the segment between two branch points on the predicate `pred` (true at
/// `a`): each midpoint is corrected onto the branch by the arclength corrector with the segment
/// as tangent, so the bisection also works across a fold. Stops at `|dp| <= 1e-9` and `|dz|`
/// small, or after 60 halvings.
pub(crate) fn bisect_segment(
    sv: &Solver,
    a: &BranchPoint,
    b: &BranchPoint,
    pred: &dyn Fn(&BranchPoint) -> bool,
) -> Option<(BranchPoint, BranchPoint)> {
    let (mut lo, mut hi) = (a.clone(), b.clone());
    let w = 1.0 / a.coords.norm_squared().max(1.0);
    for _ in 0..60 {
        let du = &hi.coords - &lo.coords;
        let dp = hi.param - lo.param;
        let norm = (w * du.norm_squared() + dp * dp).sqrt();
        if dp.abs() <= 1e-9 && norm <= 1e-7 {
            break;
        }
        let um = (&lo.coords + &hi.coords) * 0.5;
        let pm = 0.5 * (lo.param + hi.param);
        let tu = &du / norm;
        let tp = dp / norm;
        let m = sv
            .correct_arclength((&um, pm), (&tu, tp), lo.kn, w)
            .and_then(|(u, p)| {
                sv.correct(p, &u, lo.kn)
                    .or_else(|| sv.correct(p, &u, hi.kn))
            })
            .or_else(|| sv.correct(pm, &um, lo.kn))
            .or_else(|| sv.correct(pm, &lo.coords, lo.kn))
            .or_else(|| sv.correct(pm, &hi.coords, hi.kn))?;
        if pred(&m) {
            lo = m;
        } else {
            hi = m;
        }
    }
    Some((lo, hi))
}

/// Bisection in the parameter of `det(DG + I)` on the symmetric orbit `G(y) = y` between
/// `(p0, y0)` and `(p1, y1)` of opposite signs `s0`: to `|dp| <= 1e-9`. Returns the parameter
/// and the fixed point of `G` there.
fn bisect_symmetric(
    sv: &Solver,
    mut p0: f64,
    mut y0: DVector<f64>,
    s0: i8,
    mut p1: f64,
    n: u64,
) -> (f64, DVector<f64>) {
    for _ in 0..80 {
        if (p1 - p0).abs() <= 1e-9 {
            break;
        }
        let pm = 0.5 * (p0 + p1);
        match sv.symmetric_at(pm, &y0, n) {
            Some((y, d)) if sgn(d) == s0 => {
                p0 = pm;
                y0 = y;
            }
            Some(_) => p1 = pm,
            None => break,
        }
    }
    (0.5 * (p0 + p1), y0)
}

/// The branch point at parameter `p` of the symmetric orbit with stroboscopic point `y`.
fn point_from_strobe(
    sv: &Solver,
    p: f64,
    y: &DVector<f64>,
    kn: (usize, u64),
) -> Option<BranchPoint> {
    let sm = sv.strobe_map_at(p).ok()?;
    let st = sm.state_from(y, 1)?;
    sv.correct_state(p, &st, kn).or_else(|| {
        // At the located point itself DP^k - I is singular (a multiplier at +1): record the
        // orbit from G's root, which is a fixed point of P^k to ~1e-10, with Newton's
        // tolerance relaxed to 1e-8 so that it is taken as it is.
        let mut map = sv.map_at(p).ok()?;
        let mut g = st.clone();
        map.to_section(&mut g).ok()?;
        let relaxed = NewtonSettings {
            tol: 1e-8,
            ..sv.s.newton
        };
        let (o, info) = solve_with_periods(&mut map, &g, kn.0, kn.1, &relaxed).ok()?;
        point(&mut map, p, &o, info.iterations)
    })
}

/// The symmetric orbit at `p` from the symmetric point `a` by Newton on `G(y) = y`.
pub(crate) fn symmetric_step(sv: &Solver, a: &BranchPoint, p: f64) -> Option<BranchPoint> {
    let y = sv.strobe_of(a)?;
    let (y, _) = sv.symmetric_at(p, &y, a.kn.1)?;
    point_from_strobe(sv, p, &y, a.kn).filter(|b| b.symmetric)
}

/// A symmetry breaking between two symmetric points (sign change of `det(DG + I)`).
fn sb_on_symmetric(sv: &Solver, a: &BranchPoint, b: &BranchPoint, i: usize) -> Option<Bifurcation> {
    let n = a.kn.1;
    let ya = sv.strobe_of(a)?;
    let (ya, da) = sv.symmetric_at(a.param, &ya, n)?;
    let (p, y) = bisect_symmetric(sv, a.param, ya, sgn(da), b.param, n);
    let pt = point_from_strobe(sv, p, &y, a.kn).or_else(|| Some(b.clone()))?;
    Some(Bifurcation {
        kind: BifurcationKind::SymmetryBreaking,
        resolved: true,
        param: p,
        multipliers: pt.multipliers.clone(),
        angle: None,
        impacts: None,
        face: None,
        segment: i,
        from_asymmetric: false,
        point: Some(pt),
    })
}

/// From an asymmetric point `a`, the symmetry breaking ahead in direction `d` within `reach`:
/// the symmetric orbit at `a.param` from the symmetrized guess `(y + G(y)) / 2`, then steps of
/// `reach / 8` along the symmetric branch until `det(DG + I)` changes sign, then bisection.
pub(crate) fn sb_ahead(
    sv: &Solver,
    a: &BranchPoint,
    i: usize,
    d: f64,
    reach: f64,
) -> Option<Bifurcation> {
    let n = a.kn.1;
    let y = sv.strobe_of(a)?;
    let g = &y + a.tests.defect.as_ref()?;
    let ys = (&y + &g) * 0.5;
    let (mut y0, d0) = sv.symmetric_at(a.param, &ys, n)?;
    let s0 = sgn(d0);
    let mut p0 = a.param;
    for j in 1..=8 {
        let p1 = a.param + d * reach * j as f64 / 8.0;
        let (y1, d1) = sv.symmetric_at(p1, &y0, n)?;
        if sgn(d1) != s0 {
            let (p, y) = bisect_symmetric(sv, p0, y0, s0, p1, n);
            let pt = point_from_strobe(sv, p, &y, a.kn)?;
            return Some(Bifurcation {
                kind: BifurcationKind::SymmetryBreaking,
                resolved: true,
                param: p,
                multipliers: pt.multipliers.clone(),
                angle: None,
                impacts: None,
                face: None,
                segment: i,
                from_asymmetric: true,
                point: Some(pt),
            });
        }
        p0 = p1;
        y0 = y1;
    }
    None
}
