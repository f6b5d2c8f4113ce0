//! The `reduction.modes` and `reduction.residuals` keys: the Craig-Bampton reduced beam reached
//! through the model keys (scene, `--set`, Python) is the library's `model::reduction::reduce`
//! bit for bit, its range is named when refused, and the per-face work-rates of the reduced
//! model converge to the full model's as the modes grow, faster with the residual shapes
//! (docs/supports.md, "Modal reduction").

use vibroimpact::integrate::exact::ExactIntegrator;
use vibroimpact::integrate::{State, Time};
use vibroimpact::model::reduction::{interior_dofs, reduce};
use vibroimpact::model::{ModelConfig, System};
use vibroimpact::scene::apply_sets;
use vibroimpact::wear::work_until;

use crate::support::work_rates::rate_error;

/// A 16-element beam with three two-sided sites (nodes 16, 6, 11; gaps 1).
fn three_sites() -> ModelConfig {
    let mut cfg = ModelConfig::default();
    apply_sets(
        &mut cfg,
        &[
            "beam.elements=16",
            "contact.node=16",
            "contacts.1.node=6",
            "contacts.2.node=11",
        ],
    )
    .expect("valid keys");
    cfg
}

fn with_modes(cfg: &ModelConfig, m: usize) -> ModelConfig {
    let mut c = cfg.clone();
    apply_sets(&mut c, &[format!("reduction.modes={m}")]).expect("in range");
    c
}

#[test]
fn the_key_builds_the_library_reduction_bit_for_bit() {
    let cfg = three_sites();
    let full = cfg.build().unwrap();
    let red = with_modes(&cfg, 8);
    assert_eq!(red.reduction.modes, 8);
    let sys = red.build().unwrap();
    let lib = reduce(&full, 8, false).unwrap().system;
    assert_eq!(sys.ndof(), 3 + 8);
    assert_eq!(sys.mass, lib.mass);
    assert_eq!(sys.damping, lib.damping);
    assert_eq!(sys.stiffness, lib.stiffness);
    assert_eq!(sys.force, lib.force);
    assert_eq!(sys.base, lib.base);
    let dofs: Vec<usize> = sys.sites.iter().map(|s| s.dof).collect();
    assert_eq!(dofs, vec![0, 1, 2], "site j is coordinate j");
    // The scene's `"reduction": {"modes": 8}` is the same model; without a reduction the key is
    // left out of the serialized model (so the paper's model and its hash are unchanged).
    let json = serde_json::to_value(&red).unwrap();
    assert_eq!(json["reduction"]["modes"], 8);
    let back: ModelConfig = serde_json::from_value(json).unwrap();
    assert_eq!(back, red);
    assert!(serde_json::to_value(&cfg)
        .unwrap()
        .get("reduction")
        .is_none());
    assert!(serde_json::to_value(ModelConfig::default())
        .unwrap()
        .get("reduction")
        .is_none());
}

/// `reduction.residuals` from `--set` is the library's `reduce(.., true)` bit for bit, a scene's
/// `"reduction": {"modes": 2, "residuals": true}` is the same model, and without it the key is
/// left out of the serialized model (so every plain reduced model keeps its hash). With
/// `reduction.modes` 0 it alone makes the reduction: the sites and the shapes (the force's and
/// the three sites').
#[test]
fn the_residuals_key_builds_the_library_reduction_bit_for_bit() {
    let cfg = three_sites();
    let full = cfg.build().unwrap();
    for m in [0, 2] {
        let mut c = with_modes(&cfg, m);
        apply_sets(&mut c, &["reduction.residuals=true"]).unwrap();
        let sys = c.build().unwrap();
        let lib = reduce(&full, m, true).unwrap();
        assert_eq!(sys.ndof(), 3 + m + 4);
        assert_eq!(lib.residual_omega2.len(), 4);
        assert_eq!(sys.mass, lib.system.mass);
        assert_eq!(sys.damping, lib.system.damping);
        assert_eq!(sys.stiffness, lib.system.stiffness);
        assert_eq!(sys.force, lib.system.force);
        let json = serde_json::to_value(&c).unwrap();
        assert_eq!(json["reduction"]["residuals"], true);
        let back: ModelConfig = serde_json::from_value(json).unwrap();
        assert_eq!(back, c);
    }
    let plain = serde_json::to_value(with_modes(&cfg, 2)).unwrap();
    assert!(plain["reduction"].get("residuals").is_none(), "{plain}");
}

#[test]
fn modes_past_the_interior_dofs_are_refused_naming_the_key_and_range() {
    let cfg = three_sites();
    let full = cfg.build().unwrap();
    let max = interior_dofs(&full);
    assert_eq!(max, full.ndof() - 3);
    assert_eq!(with_modes(&cfg, max).build().unwrap().ndof(), full.ndof());
    let mut c = cfg.clone();
    c.reduction.modes = max + 1;
    let e = c.build().unwrap_err().to_string();
    assert!(
        e.contains("reduction.modes") && e.contains(&format!("0..={max}")),
        "{e}"
    );
    let mut sdof = ModelConfig::default();
    apply_sets(&mut sdof, &["model=sdof"]).unwrap();
    sdof.reduction.modes = 1;
    let e = sdof.build().unwrap_err().to_string();
    assert!(
        e.contains("reduction.modes") && e.contains("0 (the full model"),
        "{e}"
    );
}

/// Per-face work-rates over `periods` periods after `transient` periods from rest.
fn work_rates(sys: &System, omega: f64, transient: u64, periods: u64) -> Vec<f64> {
    let mut integ = ExactIntegrator::new(sys, omega).unwrap();
    let mut st = State::at_rest(sys);
    work_until(&mut integ, &mut st, Time::period_start(transient)).unwrap();
    work_until(&mut integ, &mut st, Time::period_start(transient + periods))
        .unwrap()
        .rates()
}

/// A 16-element beam with its one site at the tip (node 16): at omega = 4 its motion from rest
/// settles on a periodic orbit (the work-rates over periods 300-320 and 340-360 agree to
/// 1.4e-7), so the reduced models' rates converge to the full model's instead of scattering
/// as the chaotic motions of the three-site beam do (their rates over two windows of one run
/// differ by 20-50 % at every omega tried, 1.5 to 8).
fn tip_site() -> ModelConfig {
    let mut cfg = ModelConfig::default();
    apply_sets(&mut cfg, &["beam.elements=16", "contact.node=16"]).expect("valid keys");
    cfg
}

#[test]
fn per_face_work_rates_converge_to_the_full_models_as_modes_grow() {
    let cfg = tip_site();
    let full = cfg.build().unwrap();
    let (omega, transient, periods) = (4.0, 400, 20);
    let reference = work_rates(&full, omega, transient, periods);
    let mut table = Vec::new();
    // m = 1 and 2 settle on another orbit (rates 2.3x and 2.5x the full model's); from 4 on
    // the reduced orbit is the full one's. Measured: 6.8e-1, 8.7e-3, 2.8e-4, 1.5e-11.
    for m in [4, 8, 16, interior_dofs(&full)] {
        let sys = with_modes(&cfg, m).build().unwrap();
        let rates = work_rates(&sys, omega, transient, periods);
        table.push((m, rate_error(&reference, &rates), rates));
    }
    let list = |r: &[f64]| {
        let v: Vec<String> = r.iter().map(|x| format!("{x:.6e}")).collect();
        v.join(" ")
    };
    let shown: Vec<String> = table
        .iter()
        .map(|(m, e, r)| format!("m {m}: err {e:.2e} rates {}", list(r)))
        .collect();
    let shown = format!("full rates {}\n{}", list(&reference), shown.join("\n"));
    println!("{shown}");
    for w in table.windows(2) {
        assert!(w[1].1 < w[0].1, "not monotone:\n{shown}");
    }
    // Every mode kept: the full model in other coordinates, so the difference is the exact
    // integrator's own error level kappa = eps (w_max / w_1)^2 (the eigenvector conditioning
    // of the model) in either basis: measured 1.5e-11 (2.3e-8 = 3.7 kappa before every row
    // of A_s was balanced, integrate::tables), asserted below 10 kappa.
    let w = vibroimpact::model::modes::eigenfrequencies(&full.mass, &full.stiffness).unwrap();
    let kappa = f64::EPSILON * (w[w.len() - 1] / w[0]).powi(2);
    assert!(table[0].1 > 0.1, "4 modes are visibly off:\n{shown}");
    assert!(
        table.last().unwrap().1 < 10.0 * kappa,
        "kappa {kappa:e}\n{shown}"
    );
}

/// The largest relative eigenfrequency error of `red` (a reduction of `full`) below `band`, in
/// the open state and with every site's stiffer face engaged, computed here from the matrices
/// (the oracle of `choose_modes`).
fn eigenfrequency_error(full: &System, red: &System, band: f64) -> f64 {
    use vibroimpact::model::modes::eigenfrequencies;
    let stiffest = |s: &System| {
        let mut k = s.stiffness.clone();
        for site in &s.sites {
            let kf = [site.pos, site.neg]
                .iter()
                .flatten()
                .map(|f| f.stiffness)
                .fold(0.0, f64::max);
            k[(site.dof, site.dof)] += kf;
        }
        k
    };
    let mut worst = 0.0f64;
    for (kf, kr) in [
        (full.stiffness.clone(), red.stiffness.clone()),
        (stiffest(full), stiffest(red)),
    ] {
        let wf = eigenfrequencies(&full.mass, &kf).unwrap();
        let wr = eigenfrequencies(&red.mass, &kr).unwrap();
        for (j, w) in wf.iter().take_while(|&&w| w <= band).enumerate() {
            worst = worst.max(wr.get(j).map_or(f64::INFINITY, |r| r / w - 1.0));
        }
    }
    worst
}

/// `reduction.tolerance` with `reduction.band`: on the periodic tip-site beam (omega = 4, band
/// 80: the open and the engaged state's lowest 6 eigenfrequencies each) the modes chosen grow
/// as the tolerance falls; the error reported is the oracle's, within the tolerance, and one
/// mode fewer misses it (the smallest m); the chosen model's per-face work-rates follow the
/// tolerance. Measured (tolerance: m, eigenfrequency error, work-rate error): 1e-1: 5, 9.6e-2,
/// 1.6e-2; 1e-2: 7, 5.2e-3, 2.0e-2; 1e-3: 10, 7.4e-4, 2.7e-3; 1e-4: 15, 8.9e-5, 3.4e-4. The
/// work-rates are asserted within 5 times the tolerance from 1e-2 down (measured 2.0 to 3.4):
/// what this case shows, not a bound the tolerance guarantees (docs/supports.md).
#[test]
fn a_requested_tolerance_chooses_the_modes_and_the_work_rates_follow_it() {
    use vibroimpact::model::reduction::reduce;
    let cfg = tip_site();
    let full = cfg.build().unwrap();
    let (omega, transient, periods, band) = (4.0, 400, 20, 80.0);
    let reference = work_rates(&full, omega, transient, periods);
    let mut rows = Vec::new();
    for tol in [1e-1, 1e-2, 1e-3, 1e-4] {
        let mut c = cfg.clone();
        apply_sets(
            &mut c,
            &[
                format!("reduction.tolerance={tol}"),
                format!("reduction.band={band}"),
            ],
        )
        .unwrap();
        let (red, choice) = c.build_reduction().unwrap().unwrap();
        let choice = choice.unwrap();
        assert_eq!(red.modes, choice.modes);
        let e = eigenfrequency_error(&full, &red.system, band);
        assert!(
            (e - choice.error).abs() <= 1e-9 * e.max(1e-6),
            "{e:e} {choice:?}"
        );
        assert!(choice.error <= tol, "{choice:?}");
        let fewer = reduce(&full, choice.modes - 1, false).unwrap().system;
        assert!(
            eigenfrequency_error(&full, &fewer, band) > tol,
            "{choice:?}"
        );
        let rates = work_rates(&red.system, omega, transient, periods);
        rows.push((
            tol,
            choice.modes,
            choice.error,
            rate_error(&reference, &rates),
        ));
    }
    let shown: Vec<String> = rows
        .iter()
        .map(|(t, m, e, w)| {
            format!("tol {t:e}: m {m}, eigenfrequency error {e:.2e}, work-rate error {w:.2e}")
        })
        .collect();
    let shown = shown.join("\n");
    println!("{shown}");
    for w in rows.windows(2) {
        assert!(w[1].1 > w[0].1, "m grows:\n{shown}");
    }
    for &(tol, _, _, w) in &rows[1..] {
        assert!(w <= 5.0 * tol, "work-rates:\n{shown}");
    }
}

/// `reduction.residuals`: the residual shapes (the part of the load's and the site's inertia's
/// static response the kept modes miss, `model::reduction::residual_shapes`) on the periodic
/// tip-site beam (two shapes: the force's and the site's). Measured (m: with residuals, plain):
/// 0: 2.0 (another orbit), -; 1: 1.7, 1.3 (both another orbit); 2: 1.1e-1, 1.5; 4: 6.0e-2,
/// 6.8e-1; 8: 4.4e-4, 8.7e-3; 16: 4.8e-10, 2.8e-4. The gain grows with m, as the quasi-static
/// argument says it should (the left-out modes' frequencies over the motion's, squared): this
/// beam's interior is one long span, whose lowest fixed-interface modes are not far above the
/// forcing, unlike the short spans of a many-site rod (docs/supports.md). Asserted: monotone
/// from m = 2, and below a fifth of plain Craig-Bampton's error from m = 4 on (on the same
/// orbit; measured 11x, 20x, 6e5x). With every mode kept the residuals are round-off and none
/// is appended: the model is plain Craig-Bampton's bit for bit.
#[test]
fn residual_shapes_bring_the_work_rates_to_the_full_models_with_fewer_modes() {
    let cfg = tip_site();
    let full = cfg.build().unwrap();
    let all = interior_dofs(&full);
    let (omega, transient, periods) = (4.0, 400, 20);
    let reference = work_rates(&full, omega, transient, periods);
    let mut rows = Vec::new();
    for m in [0, 1, 2, 4, 8, 16] {
        let mut c = with_modes(&cfg, m);
        apply_sets(&mut c, &["reduction.residuals=true"]).unwrap();
        let sys = c.build().unwrap();
        let plain = (m > 0).then(|| {
            let p = with_modes(&cfg, m).build().unwrap();
            rate_error(&reference, &work_rates(&p, omega, transient, periods))
        });
        let err = rate_error(&reference, &work_rates(&sys, omega, transient, periods));
        rows.push((m, sys.ndof(), err, plain));
    }
    let shown: Vec<String> = rows
        .iter()
        .map(|(m, n, e, p)| {
            let p = p.map_or("-".to_string(), |p| format!("{p:.2e}"));
            format!("m {m}: {n} coordinates, err {e:.2e}, plain {p}")
        })
        .collect();
    let shown = shown.join("\n");
    println!("{shown}");
    for w in rows[2..].windows(2) {
        assert!(w[1].2 < w[0].2, "not monotone:\n{shown}");
    }
    for &(m, _, e, plain) in &rows[3..] {
        let plain = plain.expect("plain Craig-Bampton at m > 0");
        assert!(e < plain / 5.0, "m {m}:\n{shown}");
    }
    let mut c = with_modes(&cfg, all);
    apply_sets(&mut c, &["reduction.residuals=true"]).unwrap();
    let with_all = c.build().unwrap();
    let plain_all = with_modes(&cfg, all).build().unwrap();
    assert_eq!(with_all.ndof(), full.ndof(), "nothing appended");
    assert_eq!(with_all.mass, plain_all.mass);
    assert_eq!(with_all.stiffness, plain_all.stiffness);
}
