//! Golden snapshots (insta, `golden/bifurcation_*.snap`) of the bifurcations the paper names in
//! Section 6.1.2 (Fig. 2b windows, Figs. 9, 11) and Fig. 17, each found on the default beam by
//! continuation (`continuation::continue_branch`, pseudo-arclength on Sigma_t) from a stable orbit
//! met by a short transient from rest, located by the bisection of the test functions to
//! `|d omega| <= 1e-9` (docs/continuation.md), and written beside the paper's value with the
//! deviation, the orbit (map iterates = forcing periods on Sigma_t, impacts on Sigma per orbit,
//! symmetry) and the kind. Where the default has no analogue the entry says so (`analogue`,
//! `no_analogue_reason`); the evidence is in docs/reproduction.md ("Section 6.1.2").
//!
//! Oracles (independent of the located number): at a Neimark-Sacker point a complex pair of
//! `DP^k` lies on the unit circle (`| |mu| - 1 | < 1e-6`: the bisection closes to 1e-9 in omega and
//! `d|mu|/d omega` is O(10) here, so 1e-6 leaves two orders of margin) and its argument is the
//! reported angle; at a fold a real multiplier is +1 to 1e-5 (as `tests/golden/beam.rs`); and
//! the orbit solved afresh by Newton at `omega* -+ 1e-5` from the located point is stable on one
//! side and unstable on the other (the loss of stability is real, not a sign change of a test
//! function elsewhere).
//!
//! Rounding: 7 significant digits for located omegas, 4 for multiplier moduli and angles (see
//! `tests/golden/beam.rs`). Regenerate after a deliberate model change with `INSTA_UPDATE=always
//! cargo test --release --test golden bifurcations::` and review the diff. The paper's values are
//! printed, never asserted. The figures of docs/reproduction.md come from the ignored test
//! `window_figures` of `bifurcations_figures.rs` (`cargo test --release --test golden
//! window_figures -- --ignored`).

use num_complex::Complex;
use serde_json::{json, Value};
use vibroimpact::continuation::{
    continue_branch, spectral_radius, Bifurcation, BifurcationKind, Branch, ContinuationSettings,
    Param,
};
use vibroimpact::integrate::State;
use vibroimpact::model::ModelConfig;
use vibroimpact::orbit::{mirror_start, solve, transient_guess, NewtonSettings, Orbit};
use vibroimpact::poincare::{PoincareMap, SectionKind};
use vibroimpact::scene::initial::{initial_state_for, InitialState};

fn sig(x: f64, d: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = x.abs().log10().floor() as i32;
    let f = 10f64.powi(d - 1 - e);
    (x * f).round() / f
}

fn entry(what: &str, ours: f64, paper: f64) -> Value {
    json!({"quantity": what, "ours": sig(ours, 7), "paper": paper, "deviation": sig(ours - paper, 3), "relative": sig((ours - paper) / paper, 3)})
}

fn snap(name: &str, v: Value) {
    insta::with_settings!({ snapshot_path => "../../golden", prepend_module_to_snapshot => false }, {
        insta::assert_json_snapshot!(name, v);
    });
}

/// The stable period-`k` orbit on Sigma_t at `omega`, `transient` periods from rest.
pub(super) fn orbit_from_rest(cfg: &ModelConfig, omega: f64, k: usize, transient: usize) -> Orbit {
    let sys = cfg.build().unwrap();
    let mut m = PoincareMap::new(&sys, omega, SectionKind::Stroboscopic).unwrap();
    let g = transient_guess(&mut m, &State::at_rest(&sys), transient).unwrap();
    let (o, _) = solve(&mut m, &g, k, &NewtonSettings::default()).unwrap();
    assert!(o.stable(), "stable period-{k} orbit at {omega} from rest");
    o
}

/// The stable orbit of period `k` from the `initial` state and `transient` of a scene file (its
/// `task.from` the forcing frequency).
fn orbit_from_scene_start(cfg: &ModelConfig, scene: &str, k: usize) -> Orbit {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(scene);
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let task = &doc["task"];
    let omega = task["from"].as_f64().unwrap();
    let init: InitialState = serde_json::from_value(task["initial"].clone()).unwrap();
    let sys = cfg.build().unwrap();
    let start = initial_state_for(cfg, &sys, omega, Some(&init)).unwrap();
    let mut m = PoincareMap::new(&sys, omega, SectionKind::Stroboscopic).unwrap();
    let g = transient_guess(&mut m, &start, task["transient"].as_u64().unwrap() as usize).unwrap();
    let (o, _) = solve(&mut m, &g, k, &NewtonSettings::default()).unwrap();
    assert!(
        o.stable(),
        "stable period-{k} orbit at {omega} from the start of {scene}"
    );
    o
}

/// As [`orbit_from_rest`], for an asymmetric orbit with `impacts` impacts on Sigma: if the
/// transient ends on its mirror image (whose impacts on Sigma are the orbit's on the other
/// site), the orbit is the mirror's mirror (`orbit::mirror_start`, then Newton). Which of the
/// pair a chaotic transient from rest reaches is decided by round-off: the four-lane `exp` and
/// `sincos` of `integrate::lanes` (other last bits of every transcendental) moved the transient
/// at 7.05 from the orbit to its mirror.
pub(super) fn asymmetric_from_rest(
    cfg: &ModelConfig,
    omega: f64,
    k: usize,
    transient: usize,
    impacts: usize,
) -> Orbit {
    let o = orbit_from_rest(cfg, omega, k, transient);
    assert!(!o.symmetric, "asymmetric period-{k} orbit at {omega}");
    if o.impacts() == impacts {
        return o;
    }
    let sys = cfg.build().unwrap();
    let mut m = PoincareMap::new(&sys, omega, SectionKind::Stroboscopic).unwrap();
    let g = mirror_start(&mut m, &o).unwrap();
    let (mo, _) = solve(&mut m, &g, k, &NewtonSettings::default()).unwrap();
    assert!(mo.stable() && !mo.symmetric && mo.impacts() == impacts);
    mo
}

/// Pseudo-arclength continuation on Sigma_t of the period-`k` orbit through `start` at `from`.
pub(super) fn follow(
    cfg: &ModelConfig,
    start: &State,
    k: usize,
    from: f64,
    to: f64,
    step: f64,
) -> Branch {
    let mut s = ContinuationSettings::new(Param::Omega, from, to, step, SectionKind::Stroboscopic);
    s.k = k;
    s.arclength = true;
    continue_branch(cfg, from, start, &s).unwrap()
}

/// The first located change of stability along the branch from its start (fold, flip,
/// Neimark-Sacker, symmetry breaking), in the order met.
pub(super) fn first_loss(b: &Branch) -> &Bifurcation {
    b.bifurcations
        .iter()
        .filter(|x| {
            !matches!(
                x.kind,
                BifurcationKind::ImpactCountChange | BifurcationKind::Grazing
            )
        })
        .min_by(|x, y| {
            // Position along the branch: the segment index plus the fraction of the segment
            // (in the parameter) at which the point lies, so that two points located in one
            // segment are ordered as the branch meets them.
            let at = |z: &Bifurcation| {
                let p0 = b.points[z.segment].param;
                let p1 = b.points.get(z.segment + 1).map_or(p0, |q| q.param);
                let frac = if p1 != p0 {
                    ((z.param - p0) / (p1 - p0)).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                z.segment as f64 + frac
            };
            at(x).total_cmp(&at(y))
        })
        .expect("a loss of stability on the branch")
}

/// The orbit solved afresh at `omega` from the located point's state.
pub(super) fn resolve_at(cfg: &ModelConfig, at: &Bifurcation, omega: f64, k: usize) -> Orbit {
    resolve_from(
        cfg,
        at.point.as_ref().unwrap().start.as_ref().unwrap(),
        omega,
        k,
    )
}

/// The orbit solved by Newton at `omega` from `g`.
fn resolve_from(cfg: &ModelConfig, g: &State, omega: f64, k: usize) -> Orbit {
    let sys = cfg.build().unwrap();
    let mut m = PoincareMap::new(&sys, omega, SectionKind::Stroboscopic).unwrap();
    solve(&mut m, g, k, &NewtonSettings::default()).unwrap().0
}

/// The oracle checks of a located loss of stability (module doc) and its snapshot fields; `on`
/// is the branch it was located on (at a fold the orbit exists on one side only: there the
/// check is the multiplier +1 and Newton converging on the branch's side).
fn check_point(cfg: &ModelConfig, b: &Bifurcation, on: &Branch, k: usize) -> Value {
    assert!(b.resolved, "{:?} at {} located to 1e-9", b.kind, b.param);
    let mu: Vec<Complex<f64>> = b
        .multipliers
        .iter()
        .map(|z| Complex::new(z[0], z[1]))
        .collect();
    let mut angle = Value::Null;
    match b.kind {
        BifurcationKind::NeimarkSacker => {
            let a = b.angle.unwrap();
            let pair = mu
                .iter()
                .filter(|z| z.im > 1e-8)
                .min_by(|x, y| (x.norm() - 1.0).abs().total_cmp(&(y.norm() - 1.0).abs()))
                .unwrap();
            assert!(
                (pair.norm() - 1.0).abs() < 1e-6,
                "pair on the unit circle: {pair}"
            );
            assert!(
                (pair.arg() - a.abs()).abs() < 1e-6,
                "angle {a} = arg {pair}"
            );
            angle = json!({"rad": sig(a.abs(), 4), "deg": sig(a.abs().to_degrees(), 4), "rotation_fraction": sig(a.abs() / std::f64::consts::TAU, 4)});
        }
        BifurcationKind::CyclicFold => {
            assert!(
                mu.iter().any(|z| z.im == 0.0 && (z.re - 1.0).abs() < 1e-5),
                "mu = +1: {mu:?}"
            );
        }
        BifurcationKind::Flip => {
            assert!(
                mu.iter().any(|z| z.im == 0.0 && (z.re + 1.0).abs() < 1e-5),
                "mu = -1: {mu:?}"
            );
        }
        _ => {}
    }
    let (lo, hi, stable_side) = if b.kind == BifurcationKind::CyclicFold {
        // Newton is singular at a fold; the orbit is the branch's point before it, solved
        // afresh by Newton there (it exists on that side only).
        let before = &on.points[b.segment];
        let o = resolve_from(cfg, before.start.as_ref().unwrap(), before.param, k);
        let side = if before.param > b.param {
            "above"
        } else {
            "below"
        };
        (o.clone(), o, if before.stable { side } else { "neither" })
    } else {
        let lo = resolve_at(cfg, b, b.param - 1e-5, k);
        let hi = resolve_at(cfg, b, b.param + 1e-5, k);
        assert_ne!(
            lo.stable(),
            hi.stable(),
            "stability changes across {:?} at {}",
            b.kind,
            b.param
        );
        let side = if hi.stable() { "above" } else { "below" };
        (lo, hi, side)
    };
    // The four leading moduli (the rest are 1e-2 and below, down to round-off).
    let mut moduli: Vec<f64> = mu.iter().map(|z| z.norm()).collect();
    moduli.sort_by(|x, y| y.total_cmp(x));
    let moduli: Vec<f64> = moduli.iter().take(4).map(|m| sig(*m, 4)).collect();
    json!({
        "kind": b.kind,
        "omega": sig(b.param, 9),
        "angle": angle,
        "stable_side": stable_side,
        "orbit": {"periods": lo.periods, "impacts": lo.impacts().max(hi.impacts()), "symmetric": lo.symmetric},
        "leading_multipliers_abs": moduli,
    })
}

/// First window of Fig. 2b, [6.68, 6.84]: "the transition to aperiodic motion coincides with a
/// Neimark bifurcation, as the forcing frequency is decreased through omega = 6.68". The
/// default's lowest window of the chaotic range is [6.970, 7.065] (calibration, second stage);
/// its upper part [7.02, 7.065] is the stable asymmetric period-four orbit (5 impacts per 4
/// periods), here followed down from 7.05 to its loss of stability, and up to its other end.
#[test]
fn first_window_neimark_sacker() {
    let cfg = ModelConfig::default();
    // The start of the scenes (a state on the 5-impact orbit, 100 iterates): from rest or from
    // the mirror's image the branch is sampled differently, and with the Neimark-Sacker point
    // 8e-4 above the flip a step can contain both, where the complex pair has turned real at
    // the step's end and the Neimark-Sacker test function shows no sign change (measured: the
    // branch from the mirror image's fixed point located the flip alone).
    let o = orbit_from_scene_start(&cfg, "validation/paper/bif_window1_down.json", 4);
    assert!(!o.symmetric && o.impacts() == 5);
    let down = follow(&cfg, &o.start, 4, 7.05, 6.98, 0.001);
    let up = follow(&cfg, &o.start, 4, 7.05, 7.12, 0.001);
    let lo = first_loss(&down);
    let hi = first_loss(&up);
    let lo_v = check_point(&cfg, lo, &down, 4);
    let hi_v = check_point(&cfg, hi, &up, 4);
    snap(
        "bifurcation_window1_neimark_6_68",
        json!({
            "paper": "first window [6.68, 6.84] of Fig. 2b; Neimark bifurcation as omega decreases through 6.68 (orbit not named)",
            "analogue": "the stable asymmetric period-four orbit (5 impacts per 4 periods) of the default's window [6.970, 7.065]",
            "scene": "validation/paper/bif_window1_down.json, validation/paper/bif_window1_up.json",
            "loss_going_down": entry("omega of the loss of stability as omega decreases", lo.param, 6.68),
            "loss_going_down_point": lo_v,
            "upper_end": entry("omega of the upper end of the stable interval", hi.param, 6.84),
            "upper_end_point": hi_v,
            "stable_interval": [sig(lo.param, 7), sig(hi.param, 7)],
            "paper_window": [6.68, 6.84],
        }),
    );
}

/// Third window [7.258, 7.342] (Fig. 11: an asymmetric period-three orbit and its mirror). The
/// default has none (chaotic at 7.3 from rest); its orbit of the window is the asymmetric
/// period-five orbit (5 impacts) met from rest at 7.33: both ends of its stable interval.
#[test]
fn third_window_period_five() {
    let cfg = ModelConfig::default();
    let o = asymmetric_from_rest(&cfg, 7.33, 5, 300, 5);
    let down = follow(&cfg, &o.start, 5, 7.33, 7.0, 0.004);
    let up = follow(&cfg, &o.start, 5, 7.33, 7.40, 0.002);
    let lo = first_loss(&down);
    let hi = first_loss(&up);
    let lo_v = check_point(&cfg, lo, &down, 5);
    let hi_v = check_point(&cfg, hi, &up, 5);
    snap(
        "bifurcation_window3_period_five",
        json!({
            "paper": "third window [7.258, 7.342] of Fig. 2b: a stable asymmetric period-three orbit (3 impacts) and its four-impact mirror at 7.3 (Fig. 11); the ends of the window are read off the figure, their kinds are not named",
            "analogue": "the stable asymmetric period-five orbit (5 impacts per 5 periods) met from rest at 7.33",
            "no_analogue_reason": "no period-three orbit: at 7.3 the default is chaotic from rest (calibration, second stage); the period-five orbit is the periodic orbit of the default's window [7.325, 7.370]",
            "scene": "validation/paper/bif_window3_down.json, validation/paper/bif_window3_up.json",
            "lower_end": entry("omega of the lower end of the stable interval", lo.param, 7.258),
            "lower_end_point": lo_v,
            "upper_end": entry("omega of the upper end of the stable interval", hi.param, 7.342),
            "upper_end_point": hi_v,
            "stable_interval": [sig(lo.param, 7), sig(hi.param, 7)],
        }),
    );
}

/// Fourth window [7.65, 7.95]: the period-seven orbit with eight section points and its
/// Neimark-Sacker point at 7.72125 as omega decreases (Fig. 9). On the default the (8 impacts,
/// 7 periods) orbit lives in [6.97, 7.01]: followed down from 6.99 to its loss of stability
/// and up to its other end; the multipliers near the point (the Fig. 9 equivalent).
#[test]
fn fourth_window_neimark_sacker_7_72125() {
    let cfg = ModelConfig::default();
    let o = orbit_from_rest(&cfg, 6.99, 7, 800);
    assert!(o.impacts() == 8 && o.periods == 7);
    let down = follow(&cfg, &o.start, 7, 6.99, 6.93, 0.001);
    let up = follow(&cfg, &o.start, 7, 6.99, 7.05, 0.001);
    let lo = first_loss(&down);
    let hi = first_loss(&up);
    assert_eq!(lo.kind, BifurcationKind::NeimarkSacker);
    let lo_v = check_point(&cfg, lo, &down, 7);
    let hi_v = check_point(&cfg, hi, &up, 7);
    // Inside the paper's window: the default's periodic orbit of [7.79, 7.81] (period six,
    // asymmetric, 6 impacts at 7.80), followed down from 7.80 and up.
    let o6 = asymmetric_from_rest(&cfg, 7.80, 6, 800, 6);
    let down6 = follow(&cfg, &o6.start, 6, 7.80, 7.65, 0.001);
    let up6 = follow(&cfg, &o6.start, 6, 7.80, 7.95, 0.001);
    let lo6 = first_loss(&down6);
    let hi6 = first_loss(&up6);
    assert_eq!(lo6.kind, BifurcationKind::NeimarkSacker);
    let lo6_v = check_point(&cfg, lo6, &down6, 6);
    let hi6_v = check_point(&cfg, hi6, &up6, 6);
    let changes: Vec<Value> = down
        .bifurcations
        .iter()
        .chain(up.bifurcations.iter())
        .filter(|x| x.kind == BifurcationKind::ImpactCountChange)
        .map(|x| json!({"omega": sig(x.param, 7), "impacts": x.impacts}))
        .collect();
    let fig9: Vec<Value> = fig9_offsets()
        .iter()
        .map(|d| {
            let orb = resolve_at(&cfg, lo, lo.param + d, 7);
            let mut m: Vec<(f64, f64)> = orb
                .multipliers
                .iter()
                .map(|z| (z.norm(), z.arg()))
                .collect();
            m.sort_by(|x, y| y.0.total_cmp(&x.0));
            json!({"d_omega": d, "stable": orb.stable(), "impacts": orb.impacts(),
                   "leading_pair": {"abs": sig(m[0].0, 4), "arg_rad": sig(m[0].1.abs(), 4)}})
        })
        .collect();
    snap(
        "bifurcation_window4_neimark_7_72125",
        json!({
            "neimark_sacker": entry("omega of the Neimark-Sacker point of the period-seven, eight-impact orbit (omega decreasing)", lo.param, 7.72125),
            "analogue": "the (8 impacts, 7 periods) symmetric orbit of the default in [6.97, 7.01], outside the paper's window",
            "no_analogue_reason": "no period-seven orbit in [7.65, 7.95] on the default (the sweep holds periods 6 and 18 there, calibration second stage); the deviation is to the analogue in another window",
            "scene": "validation/paper/bif_window4_down.json, validation/paper/bif_window4_up.json",
            "neimark_sacker_point": lo_v,
            "upper_end": hi_v,
            "stable_interval": [sig(lo.param, 7), sig(hi.param, 7)],
            "impact_count_changes": changes,
            "fig9_multipliers_near_the_point": fig9,
            "paper_window": [7.65, 7.95],
            "in_window_orbit": {
                "orbit": "the stable asymmetric period-six orbit (6 impacts at 7.80) of the default's window [7.790, 7.810]: not period seven, but inside the paper's window and losing stability the paper's way (a Neimark-Sacker pair as omega decreases)",
                "scene": "validation/paper/bif_window4_period6_down.json, validation/paper/bif_window4_period6_up.json",
                "neimark_sacker": entry("omega of the Neimark-Sacker point of the period-six orbit (omega decreasing)", lo6.param, 7.72125),
                "neimark_sacker_point": lo6_v,
                "upper_end": hi6_v,
                "stable_interval": [sig(lo6.param, 7), sig(hi6.param, 7)],
            },
        }),
    );
}

/// Offsets from the located Neimark-Sacker point of the Fig. 9 equivalent (stable side above;
/// below, the orbit grazes to 7 impacts 2.3e-4 under the point).
pub(super) fn fig9_offsets() -> [f64; 6] {
    [4e-3, 2e-3, 1e-3, 2e-4, -1e-4, -2e-3]
}

/// Fig. 17 at 5.61: the paper's two stable asymmetric branches (5.604-5.631) and their
/// perturbed symmetry breaking. On the default: the symmetric period-one branch through 5.61
/// (from rest at 5.8, as validation/paper/fig17.json), followed down to its cyclic fold and
/// back up on the unstable part to 5.8, then (from the stored unstable orbit at 5.8) on to 5.87.
#[test]
fn fig17_symmetric_branch_5_61() {
    let cfg = ModelConfig::default();
    let o = orbit_from_rest(&cfg, 5.8, 1, 2000);
    assert!(o.symmetric && o.impacts() == 1);
    let b = follow(&cfg, &o.start, 1, 5.8, 5.3, 0.002);
    let fold = first_loss(&b);
    assert_eq!(fold.kind, BifurcationKind::CyclicFold);
    let fold_v = check_point(&cfg, fold, &b, 1);
    let up = follow(&cfg, &o.start, 1, 5.8, 6.0, 0.002);
    assert!(
        up.points.iter().all(|p| p.stable && p.symmetric),
        "stable symmetric on [5.8, 6.0]"
    );
    assert!(
        b.points[..=fold.segment].iter().all(|p| p.stable),
        "stable from 5.8 down to the fold"
    );
    let last = b.points.last().unwrap();
    assert!(!last.stable && last.symmetric && (last.param - 5.8).abs() < 1e-9);
    let ret = follow(&cfg, last.start.as_ref().unwrap(), 1, 5.8, 5.87, 0.001);
    let on_ret: Vec<&Bifurcation> = ret
        .bifurcations
        .iter()
        .filter(|x| x.param <= 5.87)
        .collect();
    let first_ret: Vec<Value> = {
        // Up to the first fold of the unstable part (beyond it the branch turns back).
        let mut v: Vec<&&Bifurcation> = on_ret.iter().collect();
        v.sort_by_key(|x| x.segment);
        let n = v
            .iter()
            .position(|x| x.kind == BifurcationKind::CyclicFold)
            .map_or(v.len(), |i| i + 1);
        v[..n].iter()
            .map(|x| json!({"kind": x.kind, "omega": sig(x.param, 7), "impacts": x.impacts, "largest_abs_mu": sig(spectral_radius(&x.multipliers), 4)}))
            .collect()
    };
    let sb = b
        .bifurcations
        .iter()
        .chain(ret.bifurcations.iter())
        .chain(up.bifurcations.iter())
        .filter(|x| x.kind == BifurcationKind::SymmetryBreaking)
        .count();
    let at_561 = orbit_from_rest(&cfg, 5.61, 1, 2000);
    snap(
        "bifurcation_fig17_5_61",
        json!({
            "paper": "at 5.610 two stable asymmetric branches (5.604-5.631); one ends in a cyclic fold on the unstable symmetric branch, the other turns into the stable symmetric branch as omega increases (a perturbed symmetry breaking, Fig. 17)",
            "analogue": null,
            "no_analogue_reason": "the symmetric period-one branch through 5.61 is stable from its cyclic fold up to 6.0 and no test function of a symmetry breaking (det(DG + I)) changes sign on it, on its unstable part back to 5.8, or on to 5.87: no asymmetric branch is born, so there is none to perturb",
            "scene": "validation/paper/fig17.json, validation/paper/bif_fig17_tree.json",
            "orbit_at_5_61": {"symmetric": at_561.symmetric, "stable": at_561.stable(), "impacts": at_561.impacts(), "largest_abs_mu": sig(at_561.spectral_radius(), 4)},
            "lower_fold": entry("omega of the cyclic fold ending the stable symmetric branch through 5.61 going down (paper: 5.604, the lower end of its stable asymmetric branches; not the same orbit)", fold.param, 5.604),
            "stable_up_to": sig(up.points.last().unwrap().param, 7),
            "lower_fold_point": fold_v,
            "symmetry_breakings_found": sb,
            "unstable_part_events_5_8_to_5_87": first_ret,
        }),
    );
}

/// Every scene of validation/paper/bif_*.json (and fig17.json) run through the binary locates
/// the snapshot's point: the CLI's scene path and the library runs above agree. Tolerance
/// 1e-8: the snapshot rounds omega to 9 significant digits (<= 5e-9 at omega ~ 7) and both are
/// located to 1e-9.
#[test]
fn scenes_reproduce_the_snapshots() {
    let root = env!("CARGO_MANIFEST_DIR");
    let cases = [
        (
            "bif_window1_down",
            "bifurcation_window1_neimark_6_68",
            "/loss_going_down_point/omega",
        ),
        (
            "bif_window1_up",
            "bifurcation_window1_neimark_6_68",
            "/upper_end_point/omega",
        ),
        (
            "bif_window3_down",
            "bifurcation_window3_period_five",
            "/lower_end_point/omega",
        ),
        (
            "bif_window3_up",
            "bifurcation_window3_period_five",
            "/upper_end_point/omega",
        ),
        (
            "bif_window4_down",
            "bifurcation_window4_neimark_7_72125",
            "/neimark_sacker_point/omega",
        ),
        (
            "bif_window4_up",
            "bifurcation_window4_neimark_7_72125",
            "/upper_end/omega",
        ),
        (
            "bif_window4_period6_down",
            "bifurcation_window4_neimark_7_72125",
            "/in_window_orbit/neimark_sacker_point/omega",
        ),
        (
            "bif_window4_period6_up",
            "bifurcation_window4_neimark_7_72125",
            "/in_window_orbit/upper_end/omega",
        ),
        (
            "bif_fig17_tree",
            "bifurcation_fig17_5_61",
            "/lower_fold_point/omega",
        ),
    ];
    for (scene, snap_name, ptr) in cases {
        let text = std::fs::read_to_string(format!("{root}/golden/{snap_name}.snap")).unwrap();
        // The insta header is the first `---`-delimited block.
        let body = text.splitn(3, "---\n").nth(2).unwrap();
        let golden: Value = serde_json::from_str(body).unwrap();
        let want = golden.pointer(ptr).and_then(Value::as_f64).unwrap();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_vibroimpact"))
            .args([
                "run",
                &format!("{root}/validation/paper/{scene}.json"),
                "--json",
            ])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{scene}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
        let got: Vec<f64> = doc["bifurcations"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|b| b["param"].as_f64())
            .collect();
        assert!(
            got.iter().any(|p| (p - want).abs() < 1e-8),
            "{scene}: {want} not among {got:?}"
        );
    }
}
