//! The Monte Carlo study (`vibroimpact::random::montecarlo`, `vibroimpact::random::study`):
//! determinism across shard splits (the merged parts equal the unsharded study, any order),
//! percentiles of the held-rate lifetime against the closed form of a lognormal rate, the
//! held-rate lifetime against the harmonic wear study's linear formula, and the merge's
//! refusals.

use vibroimpact::integrate::State;
use vibroimpact::model::{FaceId, ModelConfig};
use vibroimpact::random::montecarlo::{
    draw, held_lifetime, quantile, Distribution, Summary, Uncertain,
};
use vibroimpact::random::study::{compute_part, merge, summarize, McDoc, McStudy, Outcome};
use vibroimpact::random::Spectrum;
use vibroimpact::scene::montecarlo::{study_of, MonteCarloTask};
use vibroimpact::sweep::Shard;
use vibroimpact::wear::{lifetime, WearPath, WearStep};

fn small_study() -> McStudy {
    // The impacting default beam of docs/random.md, runs of 20 batches of 0.05 tau_c (about 200
    // tau each: the determinism, not the statistics, is tested here).
    let task = MonteCarloTask {
        spectrum: Spectrum::Band {
            lo: 0.2,
            hi: 8.0,
            rms: 0.015,
        },
        seed: 5,
        samples: 11,
        vary: vec![
            Uncertain {
                key: "contact.gap1".into(),
                dist: Distribution::Normal {
                    mean: 1.0,
                    sd: 0.05,
                },
            },
            Uncertain {
                key: "contact.stiffness".into(),
                dist: Distribution::Lognormal {
                    median: ModelConfig::default().contact.stiffness,
                    sigma: 0.2,
                },
            },
        ],
        batch_factor: 0.05,
        transient_factor: 0.5,
        points_per_period: 20,
        wear_depth: 0.1,
        percentiles: vec![5.0, 50.0, 95.0],
        bins: 10,
        shard: None,
        out: None,
        csv: None,
        svg: None,
    };
    task.validate().unwrap();
    study_of(&ModelConfig::default(), &task)
}

fn json(d: &McDoc) -> String {
    serde_json::to_string(d).unwrap()
}

#[test]
fn shard_splits_merge_to_the_unsharded_study_byte_for_byte() {
    let st = small_study();
    let whole = compute_part(&st, Shard::WHOLE, true);
    assert_eq!(whole.samples.len(), 11);
    assert!(whole
        .samples
        .iter()
        .all(|s| matches!(s.outcome, Outcome::Done { .. })));
    for n in [2usize, 3, 5] {
        let mut parts: Vec<(String, McDoc)> = (1..=n)
            .map(|k| {
                (
                    format!("p{k}.json"),
                    compute_part(&st, Shard { k, n }, true),
                )
            })
            .collect();
        parts.reverse();
        // Through the JSON text, as `merge` reads the files.
        let parsed: Vec<(String, McDoc)> = parts
            .iter()
            .map(|(f, d)| (f.clone(), serde_json::from_str(&json(d)).unwrap()))
            .collect();
        let merged = merge(&parsed).unwrap();
        assert_eq!(json(&merged), json(&whole), "{n} parts");
    }
    // Sample i is the same whichever part computes it: its draw is (seed, i) only.
    let d = draw(st.seed, 7, &st.vary);
    assert_eq!(whole.samples[7].load_seed, d.load_seed);
    assert_eq!(whole.samples[7].values, d.values);
}

#[test]
fn merge_refuses_missing_repeated_foreign_and_edited_parts() {
    let st = small_study();
    let mut st2 = st.clone();
    st2.samples = 4;
    let p = |k, n, s: &McStudy| compute_part(s, Shard { k, n }, true);
    let (a, b) = (p(1, 2, &st2), p(2, 2, &st2));
    let e = merge(&[("a".into(), a.clone())]).unwrap_err();
    assert!(e.1.contains("all 2 parts (missing 2/2)"), "{e:?}");
    let e = merge(&[("a".into(), a.clone()), ("a2".into(), a.clone())]).unwrap_err();
    assert!(e.1.contains("part 1/2 only once (also in a)"), "{e:?}");
    let mut other = st2.clone();
    other.seed = 6;
    let e = merge(&[("a".into(), a.clone()), ("f".into(), p(2, 2, &other))]).unwrap_err();
    assert_eq!(e.0, "f");
    assert!(e.1.contains("a part of the same study as a"), "{e:?}");
    // An edited draw is not the draw of (seed, index); an edited outcome breaks the hash.
    let mut edited = b.clone();
    edited.samples[0].values[0] += 1e-3;
    let e = merge(&[("a".into(), a.clone()), ("e".into(), edited)]).unwrap_err();
    assert!(e.1.contains("sample 1's values and load_seed"), "{e:?}");
    let mut edited = b.clone();
    edited.samples[0].load_seed ^= 1;
    let e = merge(&[("a".into(), a.clone()), ("e".into(), edited)]).unwrap_err();
    assert!(e.1.contains("sample 1's values and load_seed"), "{e:?}");
    let mut edited = b.clone();
    if let Outcome::Done { rms_contact, .. } = &mut edited.samples[0].outcome {
        *rms_contact += 1e-3;
    } else {
        panic!("sample 1 finished");
    }
    let e = merge(&[("a".into(), a.clone()), ("e".into(), edited)]).unwrap_err();
    assert!(e.1.contains("results_hash"), "{e:?}");
    let mut short = b.clone();
    short.samples.pop();
    short.results_hash = vibroimpact::sweep::parts::results_hash(short.shard, &short.samples);
    let e = merge(&[("a".into(), a.clone()), ("s".into(), short)]).unwrap_err();
    assert!(e.1.contains("samples of part 2/2 in index order"), "{e:?}");
    assert!(merge(&[("b".into(), b), ("a".into(), a)]).is_ok());
}

/// `Phi(z)` by composite Simpson on `[-12, z]` (20,000 panels; error far below 1e-12).
fn phi_cdf(z: f64) -> f64 {
    let (a, n) = (-12.0, 20_000);
    let h = (z - a) / n as f64;
    let f = |x: f64| (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let mut s = f(a) + f(z);
    for i in 1..n {
        s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

/// `z_p` with `Phi(z_p) = p`, by bisection.
fn z_of(p: f64) -> f64 {
    let (mut lo, mut hi) = (-10.0, 10.0);
    for _ in 0..80 {
        let m = 0.5 * (lo + hi);
        if phi_cdf(m) < p {
            lo = m
        } else {
            hi = m
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn lifetime_percentiles_of_a_lognormal_rate_match_the_closed_form() {
    // The rate drawn lognormal (median m, sigma s) through the study's own draw; the held-rate
    // lifetime D / w is then lognormal with median D / m and the same sigma, so its p-quantile
    // is (D / m) exp(s z_p). The sample quantile of n values has the standard error
    // sqrt(p (1 - p) / n) / f(q_p), f(q) = phi(z_p) / (q s) the lognormal density: asserted
    // within 4 of them (a fixed seed, so the test is deterministic; 4 standard errors would be
    // exceeded by chance once in ~16,000 seeds).
    let (m, s, depth, n) = (2.0e-5, 0.4, 0.1, 20_000);
    let vary = [Uncertain {
        key: "contact.stiffness".into(),
        dist: Distribution::Lognormal {
            median: m,
            sigma: s,
        },
    }];
    let life: Vec<f64> = (0..n)
        .map(|i| held_lifetime(depth, draw(99, i, &vary).values[0]).unwrap())
        .collect();
    let ps = [1.0, 5.0, 25.0, 50.0, 75.0, 95.0, 99.0];
    let sum = Summary::of(&life, &ps, 20);
    for q in &sum.percentiles {
        let p = q.p / 100.0;
        let z = z_of(p);
        let exact = depth / m * (s * z).exp();
        let density = (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt() / (exact * s);
        let se = (p * (1.0 - p) / n as f64).sqrt() / density;
        let got = q.value.unwrap();
        assert!(
            (got - exact).abs() < 4.0 * se,
            "p{}: {got} vs {exact} (se {se})",
            q.p
        );
    }
    assert_eq!(sum.count, n);
    assert_eq!(sum.histogram.counts.iter().sum::<u64>(), n as u64);
    // The normal and uniform draws: mean and sd within 4 standard errors of their own.
    let nv = [Uncertain {
        key: "contact.gap1".into(),
        dist: Distribution::Normal {
            mean: 1.0,
            sd: 0.05,
        },
    }];
    let x: Vec<f64> = (0..n).map(|i| draw(3, i, &nv).values[0]).collect();
    let sx = Summary::of(&x, &[50.0], 10);
    assert!((sx.mean.unwrap() - 1.0).abs() < 4.0 * 0.05 / (n as f64).sqrt());
    assert!((sx.sd.unwrap() / 0.05 - 1.0).abs() < 4.0 / (2.0 * n as f64).sqrt());
    let uv = [Uncertain {
        key: "contact.gap1".into(),
        dist: Distribution::Uniform { lo: 0.9, hi: 1.1 },
    }];
    let y: Vec<f64> = (0..n).map(|i| draw(3, i, &uv).values[0]).collect();
    assert!(y.iter().all(|v| (0.9..1.1).contains(v)));
    let sd_u = 0.2 / 12f64.sqrt();
    let su = Summary::of(&y, &[50.0], 10);
    assert!((su.mean.unwrap() - 1.0).abs() < 4.0 * sd_u / (n as f64).sqrt());
}

#[test]
fn held_rate_lifetime_is_the_wear_study_linear_formula() {
    // `wear::lifetime`'s linear estimate `Delta x / <w>_1^0` on a path whose first step has
    // the rate w: the Monte Carlo's held-rate lifetime must be the same number.
    let sys = ModelConfig::default().build().unwrap();
    for (x1, w, depth) in [(1.0, 1.7e-5, 0.1), (0.93, 3.2e-6, 0.25)] {
        // The paper's rod: x1 = the gap of 0+ (the control face), x2 = that of 0-.
        let step = WearStep {
            faces: vec![FaceId::PAPER_SITE1, FaceId::PAPER_SITE2],
            gaps: vec![x1, 1.0],
            rates: vec![w, w],
            impacts: vec![1, 1],
            control: x1,
            t: 0.0,
            stable: true,
            spectral_radius: 0.5,
            start: State::at_rest(&sys),
        };
        let path = WearPath {
            omega: 6.5,
            h: 0.01,
            control: FaceId::PAPER_SITE1,
            steps: vec![step],
            stopped: None,
            impacts_cease_at: None,
        };
        let l = lifetime(&path, x1 + depth);
        // The same depth (the wear study's `target - x1`, which differs from `depth` by the
        // rounding of the sum) gives the same number to the bit.
        assert!((l.wear_depth - depth).abs() <= 1e-15);
        assert_eq!(held_lifetime(l.wear_depth, w), l.linear);
    }
    assert_eq!(held_lifetime(0.1, 0.0), None);
}

#[test]
fn summary_of_a_study_counts_every_sample() {
    let st = small_study();
    let doc = compute_part(&st, Shard::WHOLE, true);
    let s = summarize(&doc);
    assert_eq!(s.samples, 11);
    assert_eq!(s.failed, 0);
    for f in &s.faces {
        assert_eq!(f.work_rate.count, 11);
        // The lifetime percentiles are the held-rate lifetimes' quantiles: the median of D / w
        // is D over the median of w for an odd count (the order reverses, the middle stays).
        let wm = quantile(
            &{
                let mut w: Vec<f64> = doc
                    .samples
                    .iter()
                    .map(|x| match &x.outcome {
                        Outcome::Done { work_rate, .. } => {
                            work_rate[f.tag.site.expect("a face of the paper's rod") as usize - 1]
                                .mean
                        }
                        Outcome::Failed { .. } => unreachable!(),
                    })
                    .collect();
                w.sort_by(f64::total_cmp);
                w
            },
            0.5,
        )
        .unwrap();
        let tm = f.lifetime.percentiles[1].value.unwrap();
        assert!((tm - 0.1 / wm).abs() <= 1e-12 * tm, "{tm} vs {}", 0.1 / wm);
    }
}

/// The Monte Carlo's memory bound is enforced: on a pool of 16 threads (as `RAYON_NUM_THREADS=16`
/// or a 16-core machine gives) at most 8 samples of at most 640 MiB run at once, 5 GiB in all;
/// on 2 threads, 2.
#[test]
fn montecarlo_runs_at_most_eight_samples_at_once() {
    use vibroimpact::random::study::{
        sample_workers, MAX_SAMPLE_WORKERS, MONTECARLO_BYTES, SAMPLE_BYTES,
    };
    assert_eq!(SAMPLE_BYTES, 640 << 20);
    assert_eq!(MAX_SAMPLE_WORKERS, 8);
    assert_eq!(MONTECARLO_BYTES, 5 << 30);
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(sample_workers)
    };
    assert_eq!(on(16), 8);
    assert_eq!(on(2), 2);
}
