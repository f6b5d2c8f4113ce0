//! The work-rate's stated 95 % interval is one on the impacting s.d.o.f.: over many seeds, the
//! fraction of the runs' intervals that cover the true mean work-rate is consistent with 95 %.
//!
//! The true value is estimated independently of each run it checks: for run `i`, the mean of
//! the other seeds' estimates (leave-one-out; its own standard error is one run's spread over
//! `sqrt(N - 1)`: 1/14 to 1/20 of it here; docs/random.md, section 3). Setting: the paper's
//! s.d.o.f., band [0.2, 3], load RMS 2e-3 (about 0.08 impacts per unit tau at each face), the
//! `random` task's shortest batch (`BATCH_FACTOR_MIN` = 5 correlation times), where the batch
//! values are the most skewed (mean sample skewness 1.36 over 400 seeds, 2.0 pooled).

use vibroimpact::model::{ModelConfig, ModelKind};
use vibroimpact::random::run::sample_run;
use vibroimpact::random::stats::Estimate;
use vibroimpact::random::{Spectrum, POINTS_PER_PERIOD};
use vibroimpact::scene::random::BATCH_FACTOR_MIN;

/// The work-rate estimate of site 1 for each seed, on two threads.
fn work_rates(seeds: std::ops::Range<u64>) -> Vec<Estimate> {
    let cfg = ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    };
    let spectrum = Spectrum::Band {
        lo: 0.2,
        hi: 3.0,
        rms: 2e-3,
    };
    let one = |seed: u64| {
        let r = sample_run(
            &cfg,
            &spectrum,
            seed,
            BATCH_FACTOR_MIN,
            5.0,
            POINTS_PER_PERIOD,
            false,
        )
        .unwrap();
        r.run.faces[0].work_rate
    };
    let seeds: Vec<u64> = seeds.collect();
    std::thread::scope(|sc| {
        let halves: Vec<_> = seeds
            .chunks(seeds.len().div_ceil(2))
            .map(|c| sc.spawn(move || c.iter().map(|&s| one(s)).collect::<Vec<_>>()))
            .collect();
        halves.into_iter().flat_map(|t| t.join().unwrap()).collect()
    })
}

/// How many of the intervals cover the leave-one-out mean, and how many miss it below / above.
fn coverage(est: &[Estimate]) -> (usize, usize, usize) {
    let n = est.len() as f64;
    let total: f64 = est.iter().map(|e| e.mean).sum();
    let (mut covered, mut below, mut above) = (0, 0, 0);
    for e in est {
        let reference = (total - e.mean) / (n - 1.0);
        if reference < e.lo {
            below += 1;
        } else if reference > e.hi {
            above += 1;
        } else {
            covered += 1;
        }
    }
    (covered, below, above)
}

/// 200 seeds: if the level is right the count covering is `Binomial(200, 0.95)`; asserted at
/// least 185 (`P(X <= 184) = 4.4 %`). Measured: 187 (the symmetric t interval of the same batch
/// values: 184, its misses nearly all with the true value above the interval).
#[test]
fn work_rate_interval_covers_the_true_mean_in_95_percent_of_seeds() {
    let est = work_rates(0..200);
    let (covered, below, above) = coverage(&est);
    eprintln!("work-rate: {covered} of 200 intervals cover ({below} below, {above} above)");
    assert!(
        covered >= 185,
        "{covered} of 200 intervals cover the true mean"
    );
}

/// 400 seeds (about 80 s of one core): asserted at least 370 (`P(X <= 369) = 1.1 %` for
/// `Binomial(400, 0.95)`). Measured: 375 (93.8 %; misses 7 below, 18 above); the symmetric t
/// interval covers 364 (91.0 %, misses 1 below, 35 above) and fails it.
#[test]
#[ignore = "400 long runs; the 200-seed test above runs in CI"]
fn work_rate_interval_covers_the_true_mean_in_95_percent_of_400_seeds() {
    let est = work_rates(0..400);
    let (covered, below, above) = coverage(&est);
    eprintln!("work-rate: {covered} of 400 intervals cover ({below} below, {above} above)");
    assert!(
        covered >= 370,
        "{covered} of 400 intervals cover the true mean"
    );
}
