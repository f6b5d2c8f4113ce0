//! Random loads (`vibroimpact::random`): the synthesis against its defining sum, and the linear
//! (non-impacting) response RMS of a long run against the FE frequency response,
//! `sigma^2 = int |H_c(omega)|^2 S(omega) d omega`, within the run's batch-means interval.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::sync::Arc;
use vibroimpact::integrate::exact::ExactIntegrator;
use vibroimpact::integrate::State;
use vibroimpact::model::{FaceSet, ModelConfig, ModelKind, System};
use vibroimpact::random::stats::{correlation_time, long_run, BATCHES};
use vibroimpact::random::{sample_step, synthesize, Spectrum, POINTS_PER_PERIOD};

use crate::support::models;

#[test]
fn synthesis_is_its_defining_sum() {
    // The first samples recomputed from the definition (module docs of `random`): the same
    // ChaCha8 stream drawn here, the cosine sum evaluated directly (no FFT). Agreement to 1e-12
    // of the RMS: the FFT's round-off over L = 2^12 terms is ~ sqrt(L) eps ~ 1e-14 relative.
    let spec = Spectrum::Band {
        lo: 0.5,
        hi: 4.0,
        rms: 0.7,
    };
    let seed = 20261215;
    let duration = 600.0;
    let sig = synthesize(&spec, seed, duration, POINTS_PER_PERIOD).unwrap();
    let h = sample_step(&spec, POINTS_PER_PERIOD);
    assert_eq!(sig.step(), h);
    let n = sig.samples().len();
    let l = n.next_power_of_two();
    let dw = std::f64::consts::TAU / (l as f64 * h);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let coef: Vec<(f64, f64, f64)> = (1..l / 2)
        .map(|j| {
            let a: f64 = StandardNormal.sample(&mut rng);
            let b: f64 = StandardNormal.sample(&mut rng);
            (j as f64 * dw, a, b)
        })
        .collect();
    for k in 0..16 {
        let t = k as f64 * h;
        let direct: f64 = coef
            .iter()
            .map(|&(w, a, b)| {
                (spec.density(w) * dw).sqrt() * (a * (w * t).cos() + b * (w * t).sin())
            })
            .sum();
        assert!(
            (direct - sig.samples()[k]).abs() < 1e-12 * 0.7,
            "sample {k}: {direct} vs {}",
            sig.samples()[k]
        );
    }
    // Same seed: the same signal; another seed: another one.
    assert_eq!(
        sig,
        synthesize(&spec, seed, duration, POINTS_PER_PERIOD).unwrap()
    );
    assert_ne!(
        sig.samples()[..8],
        synthesize(&spec, seed + 1, duration, POINTS_PER_PERIOD)
            .unwrap()
            .samples()[..8]
    );
}

fn linear_case(sys: &System, spec: &Spectrum, seed: u64, omega_unit: f64) {
    let mut integ = ExactIntegrator::new(sys, omega_unit).unwrap();
    let tau_c = correlation_time(&mut integ).unwrap();
    let batch = 20.0 * tau_c;
    let transient = 5.0 * tau_c;
    let duration = transient + batch * BATCHES as f64 + 1.0;
    let sig = Arc::new(synthesize(spec, seed, duration, POINTS_PER_PERIOD).unwrap());
    let mut integ = integ.with_signal(sig).unwrap();
    let run = long_run(&mut integ, State::at_rest(sys), transient, batch, BATCHES).unwrap();
    assert_eq!(
        run.faces.iter().map(|f| f.impacts).sum::<u64>(),
        0,
        "linear case: no face reached"
    );
    // The RMS at every site's dof (the library watches each site with its own terms).
    for site in &sys.sites {
        let c = site.dof;
        let analytic = oracle_variance(sys, spec, c).sqrt();
        let est = run.rms[c];
        eprintln!(
            "dof {c}: tau_c {tau_c:.1}, rms {:.6e} [{:.6e}, {:.6e}] (half-width {:.2} %, lag1 {:.2}), analytic {analytic:.6e}",
            est.mean,
            est.lo,
            est.hi,
            100.0 * est.relative_half_width(),
            est.lag1
        );
        assert!(est.lo <= analytic && analytic <= est.hi, "dof {c}");
        // The interval has teeth: narrower than 10 % of the value.
        assert!(est.relative_half_width() < 0.1);
    }
}

/// `int |H_c|^2 S` by the trapezoid rule on 400,000 points of the band, `H_c` from a complex LU
/// of `K - omega^2 M + i omega C` (independent of the library's Simpson rule): the resonance
/// half-widths (`~ 2 zeta omega ~ 1e-2`) are resolved by > 500 points.
fn oracle_variance(sys: &System, spec: &Spectrum, dof: usize) -> f64 {
    use nalgebra::{Complex, DMatrix, DVector};
    let (lo, hi) = spec.support();
    let m = 400_000;
    let n = sys.ndof();
    let k = sys.stiffness_in(FaceSet::FREE);
    let f = DVector::from_fn(n, |i, _| Complex::new(sys.force[i], 0.0));
    let dx = (hi - lo) / m as f64;
    (0..=m)
        .map(|i| {
            let w = (lo + dx * i as f64).clamp(lo + 1e-9 * dx, hi - 1e-9 * dx);
            let d = DMatrix::from_fn(n, n, |a, b| {
                Complex::new(
                    k[(a, b)] - w * w * sys.mass[(a, b)],
                    w * sys.damping[(a, b)],
                )
            });
            let x = d.lu().solve(&f).unwrap();
            let wt = if i == 0 || i == m { 0.5 } else { 1.0 };
            wt * x[dof].norm_sqr() * spec.density(w) * dx
        })
        .sum()
}

#[test]
fn sdof_linear_rms_matches_frequency_response() {
    let sys = ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    }
    .build()
    .unwrap();
    let spec = Spectrum::Band {
        lo: 0.2,
        hi: 3.0,
        // The s.d.o.f.'s load amplitude is beta = 51.1 gaps (static): RMS 1e-5 keeps the
        // response RMS at ~1e-2 gaps, no impact in the run.
        rms: 1e-5,
    };
    linear_case(&sys, &spec, 7, 4.4);
}

#[test]
fn beam_linear_rms_matches_frequency_response() {
    let sys = ModelConfig::default().build().unwrap();
    let spec = Spectrum::Band {
        lo: 0.2,
        hi: 8.0,
        rms: 1e-3,
    };
    linear_case(&sys, &spec, 11, 6.505);
}

/// The two-site beam (site 1 at node 2, gaps 1.5) under a load too weak to reach any stop: the
/// one engine's run with two watched sites gives the frequency response's RMS at both sites'
/// dofs (the contact-free `K`, `C` are the paper's beam's: the sites only act when engaged).
#[test]
fn two_site_beam_linear_rms_matches_frequency_response() {
    let sys = models::two_site_beam().build().unwrap();
    assert_eq!(sys.sites.len(), 2);
    let spec = Spectrum::Band {
        lo: 0.2,
        hi: 8.0,
        rms: 1e-3,
    };
    linear_case(&sys, &spec, 13, 6.505);
}

#[test]
fn library_linear_variance_matches_the_oracle() {
    let sys = ModelConfig::default().build().unwrap();
    let spec = Spectrum::Table {
        omega: vec![0.2, 1.0, 8.0],
        density: vec![1e-6, 3e-6, 0.0],
    };
    let c = sys.sites[0].dof;
    let lib = vibroimpact::random::linear_variance(&sys, &spec, c, 200_000).unwrap();
    let oracle = oracle_variance(&sys, &spec, c);
    assert!((lib / oracle - 1.0).abs() < 1e-6, "{lib} vs {oracle}");
}

#[test]
fn signal_work_rate_converges_to_the_harmonic_work() {
    // The work per face of `long_run` (turning points of the signal piece's closed form) under
    // the harmonic load given as a sampled signal, h = T / m, against `wear::work_until` under
    // the closed-form harmonic load, over the same 20 periods after a 20-period transient
    // (default beam at omega = 6.505, impacting on both faces). Only the load's interpolation
    // error (second order in h) separates them: measured relative differences 6.5e-5 and
    // 6.5e-5 at m = 4096, 2.6e-6 and 3.9e-6 at m = 16384 (ratios 25 and 17; 16 expected).
    // Asserted: a ratio above 10 and the fine difference below 1e-5.
    use vibroimpact::integrate::signal::Signal;
    use vibroimpact::integrate::{run_until, Integrator, Time};
    let sys = ModelConfig::default().build().unwrap();
    let omega = 6.505;
    let mut harm = ExactIntegrator::new(&sys, omega).unwrap();
    let t = harm.period();
    let mut st = State::at_rest(&sys);
    run_until(&mut harm, &mut st, Time::period_start(20), |_, _| {}).unwrap();
    let w = vibroimpact::wear::work_until(&mut harm, &mut st, Time::period_start(40)).unwrap();
    assert_eq!(
        w.faces,
        [
            vibroimpact::model::FaceId::PAPER_SITE1,
            vibroimpact::model::FaceId::PAPER_SITE2
        ]
    );
    let (w_site1, w_site2) = (w.work[0], w.work[1]);
    assert!(w_site1 > 0.0 && w_site2 > 0.0);
    let diffs: Vec<[f64; 2]> = [4096, 16384]
        .iter()
        .map(|&m| {
            let sig = Signal::sampled(t / m as f64, m * 41 + 2, |tau| (omega * tau).cos()).unwrap();
            let mut integ = ExactIntegrator::new(&sys, omega)
                .unwrap()
                .with_signal(Arc::new(sig))
                .unwrap();
            // 20 batches of one period each.
            let run = long_run(&mut integ, State::at_rest(&sys), 20.0 * t, t, BATCHES).unwrap();
            eprintln!(
                "impacts {} {} vs contacts {:?}",
                run.faces[0].impacts, run.faces[1].impacts, w.contacts
            );
            let total = |i: usize| run.faces[i].work_rate.mean * t * BATCHES as f64;
            let d = [
                (total(0) / w_site1 - 1.0).abs(),
                (total(1) / w_site2 - 1.0).abs(),
            ];
            eprintln!(
                "m = {m}: relative work differences {:.2e}, {:.2e}",
                d[0], d[1]
            );
            d
        })
        .collect();
    for i in 0..2 {
        assert!(diffs[0][i] / diffs[1][i] > 10.0, "{diffs:?}");
        assert!(diffs[1][i] < 1e-5, "{diffs:?}");
    }
}

#[test]
fn interval_shrinks_as_one_over_sqrt_run_length_on_the_impacting_beam() {
    // The impacting case of docs/random.md (default beam, band [0.2, 8], rms 0.015, seed 3) at
    // batch lengths B = 1, 4, 16 tau_c (20 batches each): the 95 % half-width is t sd_b /
    // sqrt(20), sd_b the batch values' standard deviation, which scales as 1 / sqrt(B) for
    // batches longer than the correlation time, so ln(h_1 / h_16) / ln 16 = 1/2. Tolerance:
    // the half-width is estimated from 20 batches, so ln h has the standard error
    // 1 / sqrt(2 * 19) = 0.162 (the sample standard deviation of 19 degrees of freedom); the
    // slope from two independent runs has sqrt(2) * 0.162 / ln 16 = 0.083, asserted within 3
    // of them (0.25). That excludes no shrinking (slope 0) and 1 / run length (slope 1).
    // The run of the `random` task (`sample_run`) below the task's shortest batch (5 tau_c, for
    // the interval's level): the scaling holds at any batch length.
    use vibroimpact::random::run::sample_run;
    let spectrum = Spectrum::Band {
        lo: 0.2,
        hi: 8.0,
        rms: 0.015,
    };
    let cfg = ModelConfig::default();
    let runs: Vec<_> = [1.0, 4.0, 16.0]
        .iter()
        .map(|&b| {
            let r = sample_run(&cfg, &spectrum, 3, b, 5.0, POINTS_PER_PERIOD, false).unwrap();
            let c = r.sys.sites[0].dof;
            (r.run, c)
        })
        .collect();
    let se = std::f64::consts::SQRT_2 / (2.0 * 19.0f64).sqrt() / 16f64.ln();
    for site in 0..2 {
        let h: Vec<f64> = runs
            .iter()
            .map(|(r, _)| {
                r.faces[site].work_rate.relative_half_width() * r.faces[site].work_rate.mean
            })
            .collect();
        let slope = (h[0] / h[2]).ln() / 16f64.ln();
        eprintln!(
            "site {}: half-widths {:?} (relative {:?}), slope {slope:.3} +- {se:.3}",
            site + 1,
            h,
            runs.iter()
                .map(|(r, _)| r.faces[site].work_rate.relative_half_width())
                .collect::<Vec<_>>()
        );
        assert!(
            (slope - 0.5).abs() < 3.0 * se,
            "site {}: slope {slope}",
            site + 1
        );
    }
    let hr: Vec<f64> = runs
        .iter()
        .map(|(r, c)| r.rms[*c].hi - r.rms[*c].lo)
        .collect();
    let slope = (hr[0] / hr[2]).ln() / 16f64.ln();
    eprintln!("contact RMS: widths {hr:?}, slope {slope:.3}");
    assert!((slope - 0.5).abs() < 3.0 * se, "RMS: slope {slope}");
}

/// The stated 95 % interval is one: over 100 seeds of the s.d.o.f. (band [0.2, 3], rms 1e-5: no
/// contact) at the task's shortest batch (`scene::random::BATCH_FACTOR_MIN` = 5 tau_c), the RMS
/// interval of the contact node covers the linear reference in a fraction consistent with 95 %.
///
/// Reference, independent of the library: `sigma^2 = int |H|^2 S sinc^4(omega h / 2) d omega`,
/// `H = beta / (1 - omega^2 + 2 i zeta omega)` the s.d.o.f.'s frequency response and `sinc^4` the
/// variance the first-order hold passes (docs/random.md, section 2), by Simpson's rule on 400,000
/// panels (the resonance's half-power width 0.01 spans 1,400 of them). Bound: the number of
/// intervals covering is `Binomial(100, 0.95)` if the level is right; asserted >= 89
/// (`P(X <= 88) = 0.43 %`). Measured at 1 tau_c (the old shortest batch): 81 % of 200 seeds, at
/// 2: 90 %, at 5: 93.5 %, at 20: 96 % of 100. The seeds' mean square is asserted within 3 of
/// its standard errors of the reference (the reference is the right one).
#[test]
fn rms_interval_covers_the_linear_reference_in_95_percent_of_seeds() {
    use vibroimpact::random::run::sample_run;
    use vibroimpact::scene::random::BATCH_FACTOR_MIN;
    let cfg = ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    };
    let (lo, hi, rms) = (0.2, 3.0, 1e-5);
    let spectrum = Spectrum::Band { lo, hi, rms };
    let (beta, zeta) = (cfg.sdof.beta, cfg.sdof.zeta);
    let h = sample_step(&spectrum, POINTS_PER_PERIOD);
    let f = |w: f64| {
        let x = 0.5 * w * h;
        let sinc = x.sin() / x;
        let h2 = beta * beta / ((1.0 - w * w).powi(2) + (2.0 * zeta * w).powi(2));
        h2 * rms * rms / (hi - lo) * sinc.powi(4)
    };
    let m = 400_000;
    let dw = (hi - lo) / m as f64;
    let simpson: f64 = (0..=m)
        .map(|i| {
            let wt = if i == 0 || i == m {
                1.0
            } else {
                (2 + 2 * (i % 2)) as f64
            };
            wt * f(lo + dw * i as f64)
        })
        .sum::<f64>()
        * dw
        / 3.0;
    let reference = simpson.sqrt();
    let seeds: Vec<u64> = (0..100).collect();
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
        r.run.rms[r.sys.sites[0].dof]
    };
    let est: Vec<_> = std::thread::scope(|sc| {
        let halves: Vec<_> = seeds
            .chunks(50)
            .map(|c| sc.spawn(move || c.iter().map(|&s| one(s)).collect::<Vec<_>>()))
            .collect();
        halves.into_iter().flat_map(|t| t.join().unwrap()).collect()
    });
    let covered = est
        .iter()
        .filter(|e| e.lo <= reference && reference <= e.hi)
        .count();
    let sq: Vec<f64> = est.iter().map(|e| e.mean * e.mean).collect();
    let n = sq.len() as f64;
    let mean = sq.iter().sum::<f64>() / n;
    let se = (sq.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
    eprintln!(
        "reference RMS {reference:.6e}: covered by {covered} of 100 intervals; mean square of the \
         seeds {mean:.6e} +- {se:.2e} (reference {simpson:.6e})"
    );
    assert!(
        covered >= 89,
        "{covered} of 100 intervals cover the reference"
    );
    assert!((mean - simpson).abs() < 3.0 * se, "{mean} vs {simpson}");
}
