//! The figure tasks as a library: sharded sweeps merge to the unsharded sweep bit for bit, the
//! output does not depend on the thread count, the period detector finds the period-one orbit
//! of the default beam, and the PSD against a sum of sines of known frequencies and powers.

use vibroimpact::integrate::State;
use vibroimpact::model::ModelConfig;
use vibroimpact::orbit::{solve, transient_guess, NewtonSettings};
use vibroimpact::poincare::{PoincareMap, SectionKind};
use vibroimpact::scene::diagram::{run_diagram, DiagramDoc, DiagramTask};
use vibroimpact::scene::merge::merge_diagrams;
use vibroimpact::spectrum::psd;
use vibroimpact::sweep::{detect_period, Shard};

fn task(from: f64, to: f64, steps: usize) -> DiagramTask {
    DiagramTask {
        param: "omega".into(),
        from,
        to,
        steps,
        omega: None,
        transient: 100,
        keep: 20,
        section: SectionKind::Impact,
        follow: false,
        initial: None,
        shard: None,
        threads: Some(1),
        out: None,
        csv: None,
        svg: None,
    }
}

fn json(d: &DiagramDoc) -> String {
    serde_json::to_string(d).expect("serialize")
}

/// Shards 1/3, 2/3, 3/3 computed separately, written to JSON and read back (the `merge` path),
/// merge into exactly the document of the whole sweep: same bytes, same f64 bits.
#[test]
fn merged_shards_equal_the_unsharded_sweep_bit_for_bit() {
    let cfg = ModelConfig::default();
    // Both sections; 7 values so that the shards have unequal sizes (3, 2, 2).
    for section in [SectionKind::Impact, SectionKind::Stroboscopic] {
        let mut t = task(6.40, 6.76, 7);
        t.section = section;
        let whole = run_diagram(&cfg, &t, &|| {}).expect("whole sweep");
        let mut parts = Vec::new();
        // Shards in scrambled order: merge sorts by index.
        for k in [3usize, 1, 2] {
            let mut ts = t.clone();
            ts.shard = Some(format!("{k}/3"));
            // A part names its document (the library returns it; the caller writes it).
            ts.out = Some(format!("part{k}.json"));
            let d = run_diagram(&cfg, &ts, &|| {}).expect("shard");
            assert_eq!(d.shard, Shard { k, n: 3 });
            let back: DiagramDoc = serde_json::from_str(&json(&d)).expect("read back");
            parts.push((format!("shard{k}"), back));
        }
        let merged = merge_diagrams(&parts).expect("merge");
        assert_eq!(json(&merged), json(&whole), "section {section:?}");
        for (a, b) in merged.points.iter().zip(&whole.points) {
            assert!(a
                .v
                .iter()
                .zip(&b.v)
                .all(|(x, y)| x.to_bits() == y.to_bits()));
            assert!(a
                .x
                .iter()
                .zip(&b.x)
                .all(|(x, y)| x.to_bits() == y.to_bits()));
        }
        // A missing shard, a duplicated shard and a shard of another sweep are refused.
        assert!(merge_diagrams(&parts[..2]).is_err());
        let mut dup = parts.clone();
        dup[0] = parts[1].clone();
        assert!(merge_diagrams(&dup).is_err());
        let mut other = parts.clone();
        other[0].1.sweep.transient += 1;
        assert!(merge_diagrams(&other).is_err());
        let mut model = parts.clone();
        model[0].1.sweep.model_hash = "0000000000000000".into();
        assert!(merge_diagrams(&model).is_err());
    }
}

/// Rayon over parameter values with 1 and with 2 threads (and the default pool) gives the same
/// document: every value is an independent run from rest, collected in index order.
#[test]
fn diagram_is_identical_for_one_and_two_threads() {
    let cfg = ModelConfig::default();
    let mut t = task(6.0, 8.0, 9);
    let one = run_diagram(&cfg, &t, &|| {}).expect("1 thread");
    t.threads = Some(2);
    let two = run_diagram(&cfg, &t, &|| {}).expect("2 threads");
    t.threads = None;
    let dflt = run_diagram(&cfg, &t, &|| {}).expect("default pool");
    assert_eq!(json(&one), json(&two));
    assert_eq!(json(&one), json(&dflt));
    assert_eq!(one.points.len(), 9);
    assert!(one.points.windows(2).all(|w| w[0].index + 1 == w[1].index));
}

/// At omega = 6.3 the default beam reaches from rest a stable period-one orbit with one impact
/// on Sigma per period (largest |multiplier| 0.972, so 0.972^1000 ~ 1e-12 after the transient):
/// the diagram keeps the velocity of the orbit Newton finds (an independent path to the same
/// number) and the detector reports period 1 / 1 forcing period.
#[test]
fn period_one_orbit_is_detected_at_6_3() {
    let cfg = ModelConfig::default();
    let sys = cfg.build().unwrap();
    let mut map = PoincareMap::new(&sys, 6.3, SectionKind::Impact).unwrap();
    let g = transient_guess(&mut map, &State::at_rest(&sys), 300).unwrap();
    let (o, _) = solve(&mut map, &g, 1, &NewtonSettings::default()).unwrap();
    assert!(o.stable() && o.impacts() == 1);
    let mut t = task(6.3, 6.3, 1);
    t.transient = 1000;
    let d = run_diagram(&cfg, &t, &|| {}).expect("sweep");
    let p = &d.points[0];
    let per = p.period.expect("periodic");
    assert_eq!((per.iterates, per.forcing_periods), (1, 1));
    // Newton's residual 1e-11 and the transient's 1e-12 contraction, times |v| ~ 30.
    assert!(
        (p.v[19] - o.section_velocities[0]).abs() < 1e-8,
        "v = {} vs Newton {}",
        p.v[19],
        o.section_velocities[0]
    );
}

/// `initial`: a one-value diagram started on the stable period-one orbit at 6.3 (the fixed point
/// Newton finds, given as an `initial` state) keeps that orbit's impact velocity from the first
/// kept iterate on, with no transient; from rest the same sweep is far from it. With `follow`
/// the state starts the sequence, and the state is part of the sweep's identity for `merge`. A
/// state of the wrong length is bad input, not a note.
#[test]
fn diagram_from_an_initial_state_keeps_its_orbit() {
    use vibroimpact::scene::initial::InitialState;
    let cfg = ModelConfig::default();
    let sys = cfg.build().unwrap();
    let mut map = PoincareMap::new(&sys, 6.3, SectionKind::Impact).unwrap();
    let g = transient_guess(&mut map, &State::at_rest(&sys), 300).unwrap();
    let (o, _) = solve(&mut map, &g, 1, &NewtonSettings::default()).unwrap();
    assert!(o.stable() && o.impacts() == 1);
    let n = sys.ndof();
    let init = InitialState {
        period: Some(o.start.time.period),
        phase: Some(o.start.time.phase),
        tau: None,
        x: o.start.y.as_slice()[..n].to_vec(),
        v: o.start.y.as_slice()[n..].to_vec(),
    };
    let v0 = o.section_velocities[0];
    let mut t = task(6.3, 6.3, 1);
    t.transient = 0;
    t.keep = 10;
    let rest = run_diagram(&cfg, &t, &|| {}).expect("from rest");
    assert!(
        (rest.points[0].v[0] - v0).abs() > 1.0,
        "rest {:?}",
        rest.points[0].v
    );
    t.initial = Some(init.clone());
    for follow in [false, true] {
        t.follow = follow;
        let d = run_diagram(&cfg, &t, &|| {}).expect("from the orbit");
        let p = &d.points[0];
        assert!(
            p.v.iter().all(|v| (v - v0).abs() < 1e-8),
            "follow {follow}: {:?} vs Newton {v0}",
            p.v
        );
        assert_eq!(p.period.map(|q| q.iterates), Some(1));
        assert_eq!(d.sweep.initial.as_ref(), Some(&init));
        // Read back: the state round-trips, a sweep from rest is another sweep.
        let back: DiagramDoc = serde_json::from_str(&json(&d)).expect("read back");
        assert_eq!(back, d);
        assert!(merge_diagrams(&[("a".into(), back.clone())]).is_ok());
        let mut other = back;
        other.sweep.initial = None;
        assert_ne!(other.sweep, d.sweep);
    }
    // Without `initial` the document has no such key (older documents read the same).
    assert!(!json(&rest).contains("\"initial\""));
    let mut short = init;
    short.x.pop();
    t.initial = Some(short);
    let e = run_diagram(&cfg, &t, &|| {}).expect_err("wrong length");
    assert!(e.to_string().contains("initial.x"), "{e}");
}

#[test]
fn period_detector_on_synthetic_sequences() {
    let tp = 1.0;
    let v: Vec<f64> = (0..40).map(|i| [3.0, 1.0, 2.0][i % 3]).collect();
    let taus: Vec<f64> = (0..40).map(|i| i as f64 * 7.0 / 3.0).collect();
    let p = detect_period(&v, &[], &taus, tp, 1e-6).expect("period 3");
    assert_eq!((p.iterates, p.forcing_periods), (3, 7));
    let noisy: Vec<f64> = v
        .iter()
        .enumerate()
        .map(|(i, a)| a + 1e-3 * (i as f64).sin())
        .collect();
    assert!(detect_period(&noisy, &[], &taus, tp, 1e-6).is_none());
}

/// PSD of `x = c + A1 sin(nu1 tau) + A2 cos(nu2 tau + 0.3)` sampled over a whole number of
/// cycles of both (so each sine sits on a bin): peaks at nu1 and nu2 to the bin width, the
/// power in each peak (sum of PSD dnu over the Hann main lobe, +-2 bins) equals A^2 / 2 to
/// round-off, the total equals the mean square (Parseval), and the mean is removed.
#[test]
fn psd_of_a_sum_of_sines() {
    let (a1, a2) = (2.0, 0.5);
    let omega = 3.0;
    let periods = 256.0;
    let spp = 64usize;
    let tp = std::f64::consts::TAU / omega;
    let dtau = tp / spp as f64;
    let n = (periods as usize) * spp;
    // Frequencies on bins: nu = m dnu with dnu = omega / periods.
    let dnu = omega / periods;
    let (nu1, nu2) = (dnu * 256.0, dnu * 1000.0);
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 * dtau;
            1.5 + a1 * (nu1 * t).sin() + a2 * (nu2 * t + 0.3).cos()
        })
        .collect();
    let p = psd(&x, dtau).expect("psd");
    assert!((p.dnu - dnu).abs() < 1e-12 * dnu);
    assert!((p.mean - 1.5).abs() < 1e-12);
    // Parseval, exact by construction of the normalization (round-off of an FFT of 16k points).
    assert!((p.integrated - p.mean_square).abs() < 1e-12 * p.mean_square);
    let k_of = |nu: f64| (nu / p.dnu).round() as usize;
    let peak = (1..p.power.len())
        .max_by(|&i, &j| p.power[i].total_cmp(&p.power[j]))
        .expect("bins");
    assert_eq!(peak, k_of(nu1));
    for (nu, a) in [(nu1, a1), (nu2, a2)] {
        let k = k_of(nu);
        let local = (k - 3..=k + 3)
            .max_by(|&i, &j| p.power[i].total_cmp(&p.power[j]))
            .expect("bins");
        assert!((p.frequency[local] - nu).abs() <= 0.5 * p.dnu);
        let power: f64 = p.power[k - 2..=k + 2].iter().sum::<f64>() * p.dnu;
        assert!(
            (power - a * a / 2.0).abs() < 1e-9 * a * a,
            "power at {nu}: {power} vs {}",
            a * a / 2.0
        );
    }
    // Total power: A1^2/2 + A2^2/2 (the mean is removed).
    assert!((p.mean_square - (a1 * a1 + a2 * a2) / 2.0).abs() < 1e-9);
    assert!(psd(&x[..3], dtau).is_err());
    assert!(psd(&x, 0.0).is_err());
}

/// Every scene in validation/paper/ parses and validates (the figure scenes are rendered by
/// validation/paper/render.sh; running them all is too slow for the suite), and the scenes of
/// the new kinds have a description.
#[test]
fn paper_scenes_parse_and_validate() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("validation/paper");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("validation/paper") {
        let path = entry.expect("entry").path();
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let name = path.to_string_lossy().into_owned();
        let sc =
            vibroimpact::scene::Scene::from_file(&name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(
            sc.description.starts_with("Paper Fig.")
                || sc.description.starts_with("Our equivalent of paper Fig."),
            "{name}"
        );
        n += 1;
    }
    assert!(n >= 25, "{n} scenes");
}
