//! Half-manifolds of the saddles, homoclinic intersections and basins (paper Section 6.2.3,
//! Figs. 19-20), checked against invariants rather than pictures:
//! - the backward s.d.o.f. flow inverts the forward maps on both sections (to 1e-10);
//! - each half-manifold is invariant: the image of its points lies on the computed curve within
//!   the stated resolution;
//! - homoclinic intersections at beta = 51.0997 and 45.0, none at 41.1, where W^u ends on the foci
//!   (the paper's Fig. 19 reading);
//! - at beta = 41.1 the stable manifold is the boundary of the brute-force basins;
//! - the beam's unstable half-manifolds end on the two stable foci (Fig. 20's reading).

use nalgebra::DVector;
use vibroimpact::manifold::basin::distance_to_stable;
use vibroimpact::manifold::{distance_to_polyline, ForwardMap, InverseMap, LiftedMap, Stability};
use vibroimpact::model::{ModelConfig, ModelKind};
use vibroimpact::poincare::{PoincareMap, Section, SectionKind};
use vibroimpact::scene::basin::{run_basin, BasinTask};
use vibroimpact::scene::manifold::{run_manifold, ManifoldReport, ManifoldTask};

fn sdof(beta: f64) -> ModelConfig {
    let mut c = ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    };
    c.sdof.beta = beta;
    c
}

fn task(length: f64) -> ManifoldTask {
    ManifoldTask {
        omega: 4.4,
        section: SectionKind::Impact,
        continue_from: Some(4.8),
        transient: 300,
        length,
        stable: None,
        svg: None,
        csv: None,
        orbit: None,
        starts: 64,
    }
}

#[test]
fn backward_flow_inverts_the_forward_maps() {
    let cfg = sdof(45.0);
    let sys = cfg.build().unwrap();
    for section in [SectionKind::Impact, SectionKind::Stroboscopic] {
        let mut fwd = ForwardMap {
            map: PoincareMap::new(&sys, 4.4, section).unwrap(),
            k: 1,
            periods: 1,
        };
        let mut inv =
            InverseMap::new(&sys, 4.4, Section::of(section, None, &sys).unwrap(), 1, 1).unwrap();
        let tp = std::f64::consts::TAU / 4.4;
        let (mut errs, mut worst_slow, mut tried) = (Vec::new(), 0.0f64, 0);
        // Impacts slower than v = 2 on Sigma: near grazing the impact time is ill-conditioned
        // (d tau / d x ~ 1 / v on a short contact piece), so round-off is amplified there.
        let slow = |u: &DVector<f64>| section == SectionKind::Impact && u[1] < 2.0;
        for i in 0..12 {
            for j in 0..12 {
                let u = match section {
                    SectionKind::Impact => DVector::from_vec(vec![
                        tp * (i as f64 + 0.5) / 12.0,
                        1.0 + 14.0 * j as f64 / 11.0,
                    ]),
                    SectionKind::Stroboscopic => DVector::from_vec(vec![
                        -1.5 + 3.0 * i as f64 / 11.0,
                        -12.0 + 24.0 * j as f64 / 11.0,
                    ]),
                };
                // P(P^-1(u)) = u and P^-1(P(u)) = u.
                if let Some(b) = inv.apply(&u) {
                    let back = fwd.apply(&b).expect("forward image of a backward image");
                    let e = (&back - &u).amax() / u.amax();
                    if slow(&u) {
                        worst_slow = worst_slow.max(e)
                    } else {
                        errs.push(e)
                    }
                    tried += 1;
                }
                if let Some(f) = fwd.apply(&u) {
                    let back = inv.apply(&f).expect("backward image of a forward image");
                    let e = (&back - &u).amax() / u.amax();
                    if slow(&u) {
                        worst_slow = worst_slow.max(e)
                    } else {
                        errs.push(e)
                    }
                    tried += 1;
                }
            }
        }
        errs.sort_by(f64::total_cmp);
        let (median, p90, worst) = (
            errs[errs.len() / 2],
            errs[errs.len() * 9 / 10],
            errs[errs.len() - 1],
        );
        println!("{section:?}: {tried} round trips, relative error median {median:.2e}, 90 % {p90:.2e}, worst {worst:.2e} (slow impacts v < 2: {worst_slow:.2e})");
        assert!(tried > 200, "{section:?}: only {tried} round trips");
        // Measured: median 8e-12 / 2e-11, 90 % 4e-11 / 1.6e-10 (Sigma / Sigma_t). Both directions are closed form with roots
        // refined by Newton; what is left
        // is round-off (1e-13 in the two solutions, exact integrator vs eqs. A.2-A.3) times the
        // local stretching of the map, which reaches 1e3 near grazing (measured: worst 5e-10
        // at v = 3.5 with a flight of several periods).
        assert!(
            median < 1e-10 && p90 < 1e-9,
            "{section:?}: median {median:e}, 90 % {p90:e}"
        );
        assert!(worst < 1e-9, "{section:?}: {worst:e}");
        assert!(
            worst_slow < 1e-8,
            "{section:?}: slow impacts {worst_slow:e}"
        );
    }
}

/// Max and 99th-percentile scaled distance from `P(m)` to the curve, over the midpoints `m` of
/// every 7th segment whose image must lie on the computed part.
fn invariance(r: &ManifoldReport, cfg: &ModelConfig) -> Vec<(String, f64, f64, usize)> {
    let sys = cfg.build().unwrap();
    let mut fwd = ForwardMap {
        map: PoincareMap::new(&sys, 4.4, SectionKind::Impact).unwrap(),
        k: 1,
        periods: 1,
    };
    let scale = &r.resolution.scale;
    let mut out = Vec::new();
    for (c, pts) in r.curves.iter().zip(&r.polylines) {
        let levels = &c.curve.levels;
        let top = *levels.iter().max().unwrap();
        let mut d = Vec::new();
        for (i, q) in pts.iter().enumerate().step_by(7) {
            // W^u: the image of level j lies on level j + 1 (computed up to `top`);
            // W^s: P moves level j >= 1 onto level j - 1 (level 0's image lies between the saddle
            // and the curve's start).
            let ok = match c.curve.kind {
                Stability::Unstable => levels[i] + 1 < top,
                Stability::Stable => levels[i] >= 1,
            };
            if !ok || !q.iter().all(|z| z.is_finite()) {
                continue;
            }
            // Not the stored point (its image IS the next level's point, an echo) but the
            // midpoint of its segment: the polyline between the points is what is claimed.
            let Some(q1) = pts
                .get(i + 1)
                .filter(|q1| q1.iter().all(|z| z.is_finite()) && levels[i + 1] == levels[i])
            else {
                continue;
            };
            let mid = (q + q1) * 0.5;
            if let Some(img) = fwd.apply(&mid) {
                d.push(distance_to_polyline(&img, pts, scale));
            }
        }
        d.sort_by(f64::total_cmp);
        let n = d.len();
        out.push((c.name.clone(), d[n - 1], d[(n * 99) / 100], n));
    }
    out
}

#[test]
fn half_manifolds_are_invariant_and_homoclinic_as_in_the_paper() {
    for (beta, homoclinic) in [(51.0997, true), (45.0, true), (41.1, false)] {
        let cfg = sdof(beta);
        let r = run_manifold(&cfg, &task(4.0)).unwrap();
        assert_eq!(r.curves.len(), 4);
        assert_eq!(r.foci.len(), 2, "beta {beta}: two foci");
        let h = r.homoclinic.as_ref().unwrap();
        println!(
            "beta {beta}: mu = {:.6}, lambda_s = {:?}, homoclinic crossings {}",
            r.mu, r.lambda_s, h.count
        );
        assert_eq!(
            h.found, homoclinic,
            "beta {beta}: homoclinic intersection (paper Fig. 19: yes, yes, no)"
        );
        for (name, max, p99, n) in invariance(&r, &cfg) {
            println!("  {name}: {n} images, distance to the curve max {max:.2e}, 99 % {p99:.2e}");
            // The stated resolution: neighbours within max_dist, angle times length below
            // max_dist_angle, so the chord (the polyline between two points) is within
            // max_dist_angle / 8 of the curve (sagitta). The image of a chord midpoint lies
            // within that distance of the true manifold (the map contracts across W^u), so its
            // distance to the polyline is below 2 max_dist_angle / 8; asked of 99 % (points
            // next to a grazing break map across it), and max_dist_angle of all.
            assert!(
                p99 < r.resolution.max_dist_angle / 8.0,
                "beta {beta} {name}: 99 % {p99:e}"
            );
            assert!(
                max < r.resolution.max_dist_angle,
                "beta {beta} {name}: max {max:e}"
            );
        }
        if !homoclinic {
            // W^u spirals to the foci, one half to each (Fig. 19c).
            let ends: Vec<_> = r
                .curves
                .iter()
                .filter(|c| c.curve.kind == Stability::Unstable)
                .collect();
            for c in &ends {
                assert!(
                    c.tail_min_distance.unwrap() < 1e-4,
                    "{}: {:?}",
                    c.name,
                    c.tail_min_distance
                );
                assert!(c.destination_distances.unwrap()[0] < 1e-6);
            }
            assert_ne!(
                ends[0].destination_focus, ends[1].destination_focus,
                "the two halves go to different foci"
            );
        }
    }
}

#[test]
fn stable_manifold_is_the_basin_boundary_at_beta_41_1() {
    let cfg = sdof(41.1);
    let t = BasinTask {
        omega: 4.4,
        section: SectionKind::Impact,
        continue_from: Some(4.8),
        transient: 300,
        grid: 30,
        window: None,
        max_iter: 2000,
        length: Some(10.0),
        svg: None,
        shard: None,
        out: None,
    };
    let r = run_basin(&cfg, &t).unwrap();
    let b = &r.basin;
    println!(
        "counts {:?}, boundary cells {}, near W^s {:?}",
        b.counts, r.boundary_cells, r.boundary_near_stable_manifold
    );
    // Both foci have basins of comparable size in the window.
    assert!(
        b.counts[0] > b.counts.iter().sum::<usize>() / 5
            && b.counts[1] > b.counts.iter().sum::<usize>() / 5,
        "{:?}",
        b.counts
    );
    let near = r.boundary_near_stable_manifold.unwrap();
    assert!(
        near > 0.9,
        "boundary cells within 3 cell diagonals of W^s: {near}"
    );
    // A sharper check, independent of the grid: points just off W^s on either side (1e-4 scaled
    // along the normal) are captured by different foci. W^s is dense in the window at this
    // length, so the grid test alone could pass by proximity.
    let sys = cfg.build().unwrap();
    let mut map = PoincareMap::new(&sys, 4.4, SectionKind::Impact).unwrap();
    let tp = map.period();
    let scale = [tp, r.settings.scale[1]];
    let att = &r.attractors;
    let mut label = |u: &DVector<f64>| -> Option<usize> {
        let mut st = map.state_from(u, 1000)?;
        let mut run = (usize::MAX, 0);
        for _ in 0..4000 {
            map.iterate(&mut st, 1, false, |_| {}).ok()?;
            let q = map.coords(&st);
            let k = att.iter().position(|a| {
                let d0 = (q[0] - a[0]) - ((q[0] - a[0]) / tp).round() * tp;
                (d0 / scale[0]).hypot((q[1] - a[1]) / scale[1]) < r.settings.capture
            });
            run = match k {
                Some(k) if k == run.0 => (k, run.1 + 1),
                Some(k) => (k, 1),
                None => (usize::MAX, 0),
            };
            if run.1 >= 10 {
                return Some(run.0);
            }
        }
        None
    };
    let (mut differ, mut tested) = (0, 0);
    for curve in &r.stable_curves {
        let n = curve.len();
        for i in (n / 10..n - 1).step_by(n / 12) {
            let (a, c) = (&curve[i], &curve[i + 1]);
            if !(a.iter().chain(c.iter()).all(|z| z.is_finite())) {
                continue;
            }
            let t0 = (c[0] - a[0]) / scale[0];
            let t1 = (c[1] - a[1]) / scale[1];
            let nn = t0.hypot(t1);
            let off =
                DVector::from_vec(vec![-t1 / nn * 1e-4 * scale[0], t0 / nn * 1e-4 * scale[1]]);
            let (l1, l2) = (label(&(a + &off)), label(&(a - &off)));
            if let (Some(x), Some(y)) = (l1, l2) {
                tested += 1;
                if x != y {
                    differ += 1;
                }
            }
        }
    }
    println!("points on either side of W^s: {differ} of {tested} pairs go to different foci");
    assert!(
        tested >= 15 && differ as f64 >= 0.9 * tested as f64,
        "{differ} / {tested}"
    );
    // And the stable manifold lies in the window the basins were computed in.
    let w = b.window;
    let centre = DVector::from_vec(vec![0.5 * (w[0] + w[1]), 0.5 * (w[2] + w[3])]);
    assert!(r.stable_curves.iter().any(|c| distance_to_stable(
        &centre,
        c,
        &r.settings.scale,
        SectionKind::Impact,
        tp
    ) < 1.0));
}

#[test]
fn beam_unstable_half_manifolds_end_on_the_two_foci() {
    // The uncalibrated beam (omega0 the FE fundamental) with the force at the free end (node 4):
    // its symmetric period-one orbit is a saddle between the symmetry breakings at omega = 5.358
    // and 5.411 on Sigma_t, with a mirror pair of stable asymmetric orbits near 5.407 (the
    // nearest equivalent of Fig. 20 found, docs/manifolds.md).
    let mut cfg = ModelConfig::uncalibrated();
    cfg.force.place_at_node(4);
    let t = ManifoldTask {
        omega: 5.407,
        section: SectionKind::Stroboscopic,
        continue_from: Some(5.45),
        transient: 300,
        length: 2.0,
        stable: None,
        svg: None,
        csv: None,
        orbit: None,
        starts: 64,
    };
    let r = run_manifold(&cfg, &t).unwrap();
    assert!(r.saddle.symmetric && r.mu > 1.0);
    assert_eq!(r.foci.len(), 2);
    assert_eq!(r.curves.len(), 2, "no stable half-manifolds for the beam");
    let mut went = Vec::new();
    for c in &r.curves {
        println!(
            "{}: {} points, arclength {:.3}, destination focus {:?} at {:?}",
            c.name, c.points, c.curve.arclength, c.destination_focus, c.destination_distances
        );
        assert!(c.destination_distances.unwrap()[0] < 1e-6, "{}", c.name);
        went.push(c.destination_focus.unwrap());
    }
    assert_ne!(went[0], went[1], "one half to each focus (Fig. 20)");
}
