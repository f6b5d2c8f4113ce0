//! A random base motion with the stops fixed in space (`base.fixed_stops`): the model in
//! absolute coordinates, loaded by the base's displacement `a d(tau)` (`d'' = -s`,
//! `random::synthesize_base`) through its springs and dampers (`integrate::signal`, "A moving
//! base with the stops fixed in space").
//!
//! Oracle, independent of that construction: in a linear run the absolute motion is the
//! relative model's plus the base's, `X_c = x_c + a d`, so line by line `H_abs(omega) =
//! H_rel(omega) + a / omega^2`, `H_rel` the frequency response of the relative model (stops
//! moving with the base) to its inertial load `B = a M r`; `sigma^2 = int |H_abs|^2 S d omega`.

use std::sync::Arc;
use vibroimpact::integrate::exact::ExactIntegrator;
use vibroimpact::integrate::State;
use vibroimpact::model::{FaceSet, ModelConfig, System};
use vibroimpact::random::stats::{correlation_time, long_run, BATCHES};
use vibroimpact::random::{
    linear_variance, synthesize, synthesize_base, Spectrum, POINTS_PER_PERIOD,
};

/// The paper's rod under a base amplitude `a` and no force, the stops fixed or moving.
fn based(a: f64, fixed: bool) -> System {
    let mut cfg = ModelConfig::default();
    cfg.force.amplitude = 0.0;
    cfg.base.amplitude = a;
    cfg.base.fixed_stops = fixed;
    cfg.build().unwrap()
}

/// `int |H_rel,c + a / omega^2|^2 S` by the trapezoid rule on 400,000 points of the band
/// (`H_rel` from a complex LU of the relative model's dynamic stiffness).
fn oracle_variance(rel: &System, a: f64, spec: &Spectrum, dof: usize) -> f64 {
    use nalgebra::{Complex, DMatrix, DVector};
    let (lo, hi) = spec.support();
    let m = 400_000;
    let n = rel.ndof();
    let k = rel.stiffness_in(FaceSet::FREE);
    let f = DVector::from_fn(n, |i, _| Complex::new(rel.base[i], 0.0));
    let dx = (hi - lo) / m as f64;
    (0..=m)
        .map(|i| {
            let w = (lo + dx * i as f64).clamp(lo + 1e-9 * dx, hi - 1e-9 * dx);
            let d = DMatrix::from_fn(n, n, |p, q| {
                Complex::new(
                    k[(p, q)] - w * w * rel.mass[(p, q)],
                    w * rel.damping[(p, q)],
                )
            });
            let x = d.lu().solve(&f).unwrap();
            let wt = if i == 0 || i == m { 0.5 } else { 1.0 };
            wt * (x[dof] + a / (w * w)).norm_sqr() * spec.density(w) * dx
        })
        .sum()
}

/// A run too weak to reach a stop: the RMS of the contact node's absolute deflection inside
/// the run's batch-means interval around the oracle's, the interval narrower than 10 %; and
/// the library's `linear_variance` (its own formula, `f + (a K r + i omega a C r) / omega^2`)
/// within 1e-6 of the oracle.
#[test]
fn a_random_base_with_fixed_stops_has_the_linear_rms_of_the_relative_motion_plus_the_base() {
    let a = 1e-3;
    let spec = Spectrum::Band {
        lo: 1.0,
        hi: 8.0,
        rms: 1.0,
    };
    let (abs, rel) = (based(a, true), based(a, false));
    let c = abs.sites[0].dof;
    let oracle = oracle_variance(&rel, a, &spec, c);
    let lib = linear_variance(&abs, &spec, c, 200_000).unwrap();
    eprintln!("linear variance: library {lib:.6e}, oracle {oracle:.6e}");
    assert!((lib / oracle - 1.0).abs() < 1e-6, "{lib} vs {oracle}");

    let mut integ = ExactIntegrator::new(&abs, 6.505).unwrap();
    let tau_c = correlation_time(&mut integ).unwrap();
    let (batch, transient) = (20.0 * tau_c, 5.0 * tau_c);
    let duration = transient + batch * BATCHES as f64 + 1.0;
    let seed = 17;
    let s = Arc::new(synthesize(&spec, seed, duration, POINTS_PER_PERIOD).unwrap());
    let d = Arc::new(synthesize_base(&spec, seed, duration, POINTS_PER_PERIOD).unwrap());
    let mut integ = integ.with_signal_and_base(s, Some(d)).unwrap();
    let run = long_run(&mut integ, State::at_rest(&abs), transient, batch, BATCHES).unwrap();
    let impacts: u64 = run.faces.iter().map(|f| f.impacts).sum();
    assert_eq!(impacts, 0, "linear case: no face reached");
    let est = run.rms[c];
    let analytic = oracle.sqrt();
    eprintln!(
        "rms {:.6e} [{:.6e}, {:.6e}] (half-width {:.2} %), oracle {analytic:.6e}",
        est.mean,
        est.lo,
        est.hi,
        100.0 * est.relative_half_width()
    );
    assert!(est.lo <= analytic && analytic <= est.hi);
    assert!(est.relative_half_width() < 0.1);
}

/// The base's displacement history is the load's, line by line over `-omega^2`: its second
/// difference over `h^2` is `-s` up to the interpolation's `O(h^2)`; and a spectrum reaching
/// `omega = 0` is refused, naming its key.
#[test]
fn the_base_displacement_is_the_double_integral_of_the_load() {
    let spec = Spectrum::Band {
        lo: 1.0,
        hi: 4.0,
        rms: 1.0,
    };
    let (s, d) = (
        synthesize(&spec, 5, 400.0, POINTS_PER_PERIOD).unwrap(),
        synthesize_base(&spec, 5, 400.0, POINTS_PER_PERIOD).unwrap(),
    );
    let h = s.step();
    let (ss, dd) = (s.samples(), d.samples());
    let rms = |v: &mut dyn Iterator<Item = f64>| {
        let (sum, n) = v.fold((0.0, 0usize), |(a, n), x| (a + x * x, n + 1));
        (sum / n as f64).sqrt()
    };
    let err = rms(
        &mut (1..ss.len() - 1).map(|k| (dd[k + 1] - 2.0 * dd[k] + dd[k - 1]) / (h * h) + ss[k])
    );
    let size = rms(&mut ss.iter().copied());
    // Line by line the second difference of `cos(w t)` is `-w^2 (1 - w^2 h^2 / 12 + ...)`,
    // so, the lines orthogonal over the run, the RMS of the difference is below `(w_max
    // h)^2 / 12` of the RMS of `s`, `w_max h = 2 pi / POINTS_PER_PERIOD`.
    let bound = (std::f64::consts::TAU / POINTS_PER_PERIOD as f64).powi(2) / 12.0;
    eprintln!(
        "second difference + s: rms {:.3e} of {size:.3e} (bound {bound:.3e})",
        err
    );
    assert!(err <= bound * size, "{err:e}");
    let from_zero = Spectrum::Band {
        lo: 0.0,
        hi: 4.0,
        rms: 1.0,
    };
    let err = synthesize_base(&from_zero, 5, 400.0, POINTS_PER_PERIOD).unwrap_err();
    assert!(err.to_string().contains("spectrum.lo"), "{err}");
}
