//! The largest Lyapunov exponent of the stroboscopic map (`poincare::lyapunov`), against the
//! Floquet multipliers as the oracle on a stable orbit, the paper's chaos at 6.515, and, on the
//! chaotic attractor of the one-sided s.d.o.f. (no site-2 stop), against an independent
//! closed-form integrator written here: the separation growth of nearby trajectories
//! (statistical) and finite differences along the library's own orbit (deterministic).

use vibroimpact::integrate::State;
use vibroimpact::model::ModelConfig;
use vibroimpact::orbit::{solve, transient_guess, NewtonSettings};
use vibroimpact::poincare::{largest_lyapunov, PoincareMap, SectionKind};

/// On a stable period-one orbit the exponent is `ln |mu_max|` per forcing period. The tangent
/// vector aligns with the leading Floquet direction at the rate `|mu_2 / mu_1|^k` and the mean
/// carries the transient's `O(1 / N)` bias: 0.01 absolute on 400 iterates (measured 1.5e-3;
/// 3.3e-3 on the first 200).
#[test]
fn exponent_of_a_stable_orbit_is_the_log_of_its_largest_multiplier() {
    let sys = ModelConfig::default().build().unwrap();
    let mut map = PoincareMap::new(&sys, 6.3, SectionKind::Stroboscopic).unwrap();
    let g = transient_guess(&mut map, &State::at_rest(&sys), 600).unwrap();
    let (o, _) = solve(&mut map, &g, 1, &NewtonSettings::default()).unwrap();
    assert!(o.stable());
    let l = largest_lyapunov(&mut map, &o.start, 0, 400).unwrap();
    let expect = o.spectral_radius().ln();
    println!(
        "6.3: exponent {:.6}, ln|mu| {expect:.6}, first half {:.6}",
        l.exponent, l.first_half
    );
    assert!(l.exponent < 0.0);
    assert!(
        (l.exponent - expect).abs() < 0.01,
        "{} vs {expect}",
        l.exponent
    );
}

/// Just above the cyclic fold (6.5112) the default beam's motion is chaotic (paper: "chaotic
/// motion is prevalent at omega = 6.515", Section 6.1): started on the last period-one orbit
/// before the fold (the branch reached from rest at 6.0, as in `tests/golden/beam.rs`), the
/// exponent is positive, well above the estimate's spread between its two halves.
#[test]
fn motion_at_6_515_is_chaotic() {
    let sys = ModelConfig::default().build().unwrap();
    let mut m6 = PoincareMap::new(&sys, 6.0, SectionKind::Stroboscopic).unwrap();
    let g = transient_guess(&mut m6, &State::at_rest(&sys), 600).unwrap();
    let mut start = g;
    // Follow the period-one orbit up to 6.51 in steps (the sweep the paper's diagram makes).
    let mut w = 6.0;
    while w < 6.51 - 1e-9 {
        w = (w + 0.01f64).min(6.51);
        let mut m = PoincareMap::new(&sys, w, SectionKind::Stroboscopic).unwrap();
        let (o, _) = solve(&mut m, &start, 1, &NewtonSettings::default()).unwrap();
        // One impact up to 6.5085, two from there to the fold at 6.5112.
        assert!(o.stable(), "stable period one at {w}");
        start = o.start;
    }
    let mut map = PoincareMap::new(&sys, 6.515, SectionKind::Stroboscopic).unwrap();
    let l = largest_lyapunov(&mut map, &start, 300, 3000).unwrap();
    println!(
        "6.515: exponent {:.4} per forcing period (first half {:.4})",
        l.exponent, l.first_half
    );
    assert!(l.exponent > 0.05, "{}", l.exponent);
    assert!((l.exponent - l.first_half).abs() < 0.5 * l.exponent);
}

/// The `lyapunov` command: the same estimate as the library on Sigma_t at 6.3, as JSON; bad
/// input (`--iterates 1`, `--omega 0`) exits 2 naming the option, with nothing on stdout.
#[test]
fn lyapunov_command() {
    let bin = env!("CARGO_BIN_EXE_vibroimpact");
    let o = std::process::Command::new(bin)
        .args([
            "lyapunov",
            "--omega",
            "6.3",
            "--iterates",
            "400",
            "--transient",
            "600",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let cli = v["estimate"]["exponent"].as_f64().unwrap();
    let sys = ModelConfig::default().build().unwrap();
    let mut map = PoincareMap::new(&sys, 6.3, SectionKind::Stroboscopic).unwrap();
    let mut st = State::at_rest(&sys);
    map.to_section(&mut st).unwrap();
    let lib = largest_lyapunov(&mut map, &st, 600, 400).unwrap().exponent;
    assert_eq!(cli, lib, "CLI and library differ");
    for (args, key) in [
        (
            &["lyapunov", "--omega", "6.3", "--iterates", "1"][..],
            "`iterates`",
        ),
        (&["lyapunov", "--omega", "0"][..], "`omega`"),
    ] {
        let o = std::process::Command::new(bin).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(key) && o.stdout.is_empty(), "{args:?}: {err}");
    }
}

/// The slowest modal decay `max Re lambda` of the free state of `sys`, from the eigenvalues of
/// the first-order matrix `[[0, I], [-M^-1 K, -M^-1 C]]` built here from the FE matrices (not
/// from the integrator's tables), and the Frobenius norm of that matrix (the scale of the
/// eigenvalues' round-off, `eps |A|`).
fn slowest_decay(sys: &vibroimpact::model::System) -> (f64, f64) {
    let n = sys.ndof();
    let rest = sys.faces_of(&vec![0.0; n]);
    let minv = sys.mass.clone().try_inverse().unwrap();
    let (mk, mc) = (&minv * sys.stiffness_in(rest), &minv * sys.damping_in(rest));
    let a = nalgebra::DMatrix::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => 0.0,
        (true, false) => f64::from(u8::from(j - n == i)),
        (false, true) => -mk[(i - n, j)],
        (false, false) => -mc[(i - n, j - n)],
    });
    let top = a
        .complex_eigenvalues()
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max);
    (top, a.norm())
}

/// The exponent over `iterates` periods from `st`, the tangent vector pushed through the STMs
/// of `parts` equal sub-intervals of each period and renormalized after each: the same product
/// as the library's, grouped differently.
fn exponent_in_parts(map: &mut PoincareMap, st: &State, iterates: u64, parts: u64) -> f64 {
    use vibroimpact::integrate::{run_until, Time};
    let t = map.period();
    let mut st = st.clone();
    let dim = st.y.len();
    let mut u = nalgebra::DVector::from_fn(dim, |i, _| 1.0 + 0.37 * i as f64);
    u /= u.norm();
    let mut sum = 0.0;
    for _ in 0..iterates {
        let start = st.time;
        for k in 1..=parts {
            let end = if k == parts {
                Time::period_start(start.period + 1)
            } else {
                start.add(t * k as f64 / parts as f64, t)
            };
            let integ = map.integrator();
            integ.track_stm(true);
            run_until(integ, &mut st, end, |_, _| {}).unwrap();
            u = integ.stm().unwrap() * &u;
            integ.track_stm(false);
            let g = u.norm();
            sum += g.ln();
            u /= g;
        }
    }
    sum / iterates as f64
}

/// Far from the model's time scale, on the beam and the s.d.o.f.: at omega = 1e4 the motion from
/// rest never reaches a stop, so the map is linear and the exponent is exactly `T max Re lambda`
/// (the slowest modal decay, from the FE matrices here; the two eigen-solutions agree to their
/// round-off `eps |A|`, asserted within 100 of it: measured 1.0e-14 on the beam's exponent, 6e-4
/// of the bound), verdict linear (Benettin's 2000-iterate mean was +7.0e-4 on the beam,
/// "chaotic"); at omega = 1e-4 the beam's one-period STM
/// underflowed to 0 (exponent NaN): now finite, negative, attracting, and equal to the exponent
/// of the same product taken in 64 sub-intervals per period to 1e-9 of its size (the sums of
/// logs of the same matrix product in another grouping: round-off only).
#[test]
fn exponent_is_finite_and_the_verdict_right_far_from_the_time_scale() {
    use vibroimpact::model::ModelKind;
    use vibroimpact::poincare::Verdict;
    for kind in [ModelKind::Beam, ModelKind::Sdof] {
        let cfg = ModelConfig {
            model: kind,
            ..ModelConfig::default()
        };
        let sys = cfg.build().unwrap();
        let start = |map: &mut PoincareMap| {
            let mut st = State::at_rest(&sys);
            map.to_section(&mut st).unwrap();
            st
        };
        let omega = 1e4;
        let mut map = PoincareMap::new(&sys, omega, SectionKind::Stroboscopic).unwrap();
        let st = start(&mut map);
        let e = largest_lyapunov(&mut map, &st, 300, 2000).unwrap();
        let (decay, norm) = slowest_decay(&sys);
        let t = std::f64::consts::TAU / omega;
        let (exact, tol) = (decay * t, 100.0 * f64::EPSILON * norm * t);
        println!("{kind:?} omega 1e4: {e:?}, exact {exact:e} (tolerance {tol:.1e})");
        assert_eq!((e.switches, e.verdict()), (0, Verdict::Linear));
        assert!(exact < 0.0 && (e.exponent - exact).abs() < tol, "{exact}");
        let omega = 1e-4;
        let mut map = PoincareMap::new(&sys, omega, SectionKind::Stroboscopic).unwrap();
        let st = start(&mut map);
        let e = largest_lyapunov(&mut map, &st, 2, 20).unwrap();
        let mut map = PoincareMap::new(&sys, omega, SectionKind::Stroboscopic).unwrap();
        let mut st2 = start(&mut map);
        map.iterate(&mut st2, 2, false, |_| {}).unwrap();
        let parts = exponent_in_parts(&mut map, &st2, 20, 64);
        println!("{kind:?} omega 1e-4: {e:?}, in 64 parts a period {parts}");
        assert!(e.exponent.is_finite() && e.exponent < 0.0, "{e:?}");
        assert!(
            e.switches > 0 && e.verdict() == Verdict::Attracting,
            "{e:?}"
        );
        assert!(
            (e.exponent - parts).abs() < 1e-9 * parts.abs(),
            "{e:?} vs {parts}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// The one-sided s.d.o.f. (no stop below) on a chaotic attractor, against an independent
// closed-form integrator written here.
// ---------------------------------------------------------------------------------------------

/// Forcing frequency of the one-sided tests: inside the chaotic band 0.97 <= omega <= 1.05 of the
/// default s.d.o.f. without its site-2 stop (the `lyapunov` command gives 0.53 to 0.60 per period
/// on a 0.01 grid there, and a negative exponent at 0.95 and 1.06), away from its edges.
const OMEGA_ONE_SIDED: f64 = 1.02;

/// The one-sided s.d.o.f. of eq. (A.1) as the oracle reads it from the configuration (not from
/// the built `System`): `x'' + 2 zeta x' + x + k (x - g) H(x - g) = beta cos(omega tau)` with
/// `k = w^2 - 1` and no stop below.
#[derive(Debug, Clone, Copy)]
struct OneSided {
    zeta: f64,
    beta: f64,
    k: f64,
    gap: f64,
    omega: f64,
}

/// The default s.d.o.f. with `contact.gap2=none` (as a library `System`) and the oracle's
/// reading of the same parameters.
fn one_sided() -> (vibroimpact::model::System, OneSided) {
    let mut cfg = ModelConfig {
        model: vibroimpact::model::ModelKind::Sdof,
        ..ModelConfig::default()
    };
    vibroimpact::scene::apply_sets(&mut cfg, &["contact.gap2=none"]).unwrap();
    let sys = cfg.build().unwrap();
    assert!(
        sys.sites.len() == 1 && sys.sites[0].neg.is_none(),
        "one stop only"
    );
    let m = OneSided {
        zeta: cfg.sdof.zeta,
        beta: cfg.sdof.beta,
        k: cfg.sdof.w2_1.unwrap_or(cfg.sdof.w2) - 1.0,
        gap: cfg.contact.gap1.expect("the upper stop"),
        omega: OMEGA_ONE_SIDED,
    };
    (sys, m)
}

/// One closed-form piece of [`OneSided`] from `(x0, v0)` at local time `t0`:
/// `x(t) = exp(-zeta s) (a cos(wd s) + b sin(wd s)) + c cos(omega t) + d sin(omega t) + o`,
/// `s = t - t0`, with `w^2 = 1` and `o = 0` in free flight, `w^2 = 1 + k` and `o = k g / w^2`
/// in contact, `wd^2 = w^2 - zeta^2`, and `(c, d)` the harmonic balance of
/// `x'' + 2 zeta x' + w^2 x = beta cos(omega t)`.
#[derive(Debug, Clone, Copy)]
struct Piece {
    t0: f64,
    zeta: f64,
    omega: f64,
    wd: f64,
    a: f64,
    b: f64,
    c: f64,
    d: f64,
    o: f64,
}

impl Piece {
    fn new(m: &OneSided, contact: bool, t0: f64, x0: f64, v0: f64) -> Piece {
        let (w2, o) = if contact {
            (1.0 + m.k, m.k * m.gap / (1.0 + m.k))
        } else {
            (1.0, 0.0)
        };
        let (om, z) = (m.omega, m.zeta);
        let den = (w2 - om * om).powi(2) + (2.0 * z * om).powi(2);
        let c = m.beta * (w2 - om * om) / den;
        let d = m.beta * 2.0 * z * om / den;
        let wd = (w2 - z * z).sqrt();
        let (ct, st) = ((om * t0).cos(), (om * t0).sin());
        let a = x0 - (c * ct + d * st) - o;
        let b = (v0 - om * (d * ct - c * st) + z * a) / wd;
        Piece {
            t0,
            zeta: z,
            omega: om,
            wd,
            a,
            b,
            c,
            d,
            o,
        }
    }

    /// `(x, v)` at local time `t`.
    fn xv(&self, t: f64) -> (f64, f64) {
        let s = t - self.t0;
        let e = (-self.zeta * s).exp();
        let (cw, sw) = ((self.wd * s).cos(), (self.wd * s).sin());
        let (ct, st) = ((self.omega * t).cos(), (self.omega * t).sin());
        let h = e * (self.a * cw + self.b * sw);
        let hv = e
            * ((self.wd * self.b - self.zeta * self.a) * cw
                - (self.wd * self.a + self.zeta * self.b) * sw);
        (
            h + self.c * ct + self.d * st + self.o,
            hv + self.omega * (self.d * ct - self.c * st),
        )
    }
}

/// Bisection of `[lo, hi]`, `inside(lo)` and not `inside(hi)`, down to adjacent doubles.
fn bisect_flag(mut lo: f64, mut hi: f64, inside: impl Fn(f64) -> bool) -> f64 {
    loop {
        let m = 0.5 * (lo + hi);
        if m <= lo || m >= hi {
            return m;
        }
        if inside(m) {
            lo = m;
        } else {
            hi = m;
        }
    }
}

/// A state of the oracle at a period start: `(x, v)` and whether the stop is engaged.
#[derive(Debug, Clone, Copy)]
struct OracleState {
    x: f64,
    v: f64,
    contact: bool,
}

impl OneSided {
    /// The state `(x, v)`, engaged when past the stop (or on it moving in).
    fn state(&self, x: f64, v: f64) -> OracleState {
        OracleState {
            x,
            v,
            contact: x > self.gap || (x == self.gap && v > 0.0),
        }
    }

    /// One forcing period, local time 0 to T = 2 pi / omega (the forcing is T-periodic, so each
    /// period restarts at t = 0 and the phase `omega t` never grows beyond 2 pi). Each piece is
    /// scanned on a grid of 1/32 of the half period of its fastest component (`pi / max(wd,
    /// omega) / 32`); a cell holds a switch if the distance to the stop changes sign, or if the
    /// velocity changes sign in it and the extremum (by bisection) lies past the stop (a graze
    /// in and out within one cell); the switch is then bisected to adjacent doubles.
    fn period(&self, s: OracleState) -> OracleState {
        let tp = std::f64::consts::TAU / self.omega;
        let OracleState {
            mut x,
            mut v,
            mut contact,
        } = s;
        let mut t0 = 0.0;
        'pieces: loop {
            let p = Piece::new(self, contact, t0, x, v);
            // Distance to the stop, positive inside the current state.
            let dist = |t: f64| {
                let x = p.xv(t).0;
                if contact {
                    x - self.gap
                } else {
                    self.gap - x
                }
            };
            let h = std::f64::consts::PI / p.wd.max(self.omega) / 32.0;
            let mut a = t0;
            while a < tp {
                let b = (a + h).min(tp);
                let mut root = None;
                if dist(b) < 0.0 {
                    root = Some(bisect_flag(a, b, |t| dist(t) >= 0.0));
                } else {
                    let (va, vb) = (p.xv(a).1, p.xv(b).1);
                    if va != 0.0 && va.signum() != vb.signum() {
                        let te = bisect_flag(a, b, |t| p.xv(t).1.signum() == va.signum());
                        if dist(te) < 0.0 {
                            root = Some(bisect_flag(a, te, |t| dist(t) >= 0.0));
                        }
                    }
                }
                if let Some(t) = root {
                    (t0, x, v, contact) = (t, self.gap, p.xv(t).1, !contact);
                    continue 'pieces;
                }
                a = b;
            }
            let (x, v) = p.xv(tp);
            return OracleState { x, v, contact };
        }
    }
}

/// Euclidean distance of two oracle states in `(x, v)` (the library's Sigma_t coordinates).
fn dist_xv(a: &OracleState, b: &OracleState) -> f64 {
    (a.x - b.x).hypot(a.v - b.v)
}

/// Mean and sample standard deviation of `v`.
fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// The one-sided s.d.o.f. at omega = 1.02 (chaotic) from rest, after a 1000-period transient
/// on Sigma_t (the attractor: the exponent over later 5000-period batches scatters by 0.01
/// around 0.59 and does not drift).
fn one_sided_attractor() -> (PoincareMap, State, OneSided) {
    let (sys, m) = one_sided();
    let mut map = PoincareMap::new(&sys, m.omega, SectionKind::Stroboscopic).unwrap();
    let mut st = State::at_rest(&sys);
    map.iterate(&mut st, 1000, false, |_| {}).unwrap();
    (map, st, m)
}

/// The largest Lyapunov exponent of the one-sided s.d.o.f. (the default s.d.o.f. with
/// `contact.gap2=none`) on its chaotic attractor at omega = 1.02 is the growth rate of the
/// separation of two nearby trajectories of an independent integrator (the closed-form piece
/// chain [`OneSided::period`] written here, with its own switch scan and bisection; it reads
/// the parameters from the configuration and shares no code with the library's integrator),
/// over the horizon before the separation saturates.
///
/// The library: `largest_lyapunov` (analytic state-transition matrix, Benettin) in 10
/// consecutive batches of 5000 periods; their mean is `lib`, their spread gives its standard
/// error (measured: mean 0.593, batch sd 0.0074, so 0.0023).
///
/// The oracle: 300 starts on the attractor (the library's orbit, every 30 periods, so the
/// windows below never overlap; lag-one correlation of the window exponents measured 0.06),
/// each with a partner 1e-9 away in a direction turned by the golden angle from start to
/// start. The window exponent is `ln(d_16 / d_4) / 12` (`d_k` the distance in `(x, v)` after
/// k periods): from period 4 on, the separation has forgotten its initial direction to
/// `exp(-(lambda_1 - lambda_2) 4)`, with `lambda_1 + lambda_2 = -2 zeta T` (the flow's
/// divergence is `-2 zeta` in every contact state), i.e. 0.7 %, whose effect on the 12-period
/// exponent (< 1e-3) is far below its statistical error. Measured scatter of the window
/// exponents: sd 0.21, so a standard error 0.012 of their mean (0.604).
///
/// Checks that make the window meaningful: (1) the linear regime: a second partner 1e-8 away
/// in the same direction gives the same window exponent (measured: mean difference 1.8e-6, max
/// 3.5e-3; asserted below a tenth of the standard error of the mean and a tenth of the sd per
/// start; with 1e-10 and 1e-9 the round-off of the states of size ~100, ~1e-12, already shows
/// as 5e-3 sd, and with 1e-8 and 1e-7 the fastest starts leave the linear regime); (2) the
/// separation after 16 periods stays below 1e-2 of the attractor's size (measured 0.11 against
/// a size of ~125).
///
/// The agreement: `|mean - lib| <= 4 sqrt(se_window^2 + se_lib^2)`, four standard errors of the
/// difference of two independent, asymptotically normal means (measured 0.011 against a
/// tolerance of 0.05); the tolerance itself must stay under a tenth of the exponent.
#[test]
fn one_sided_sdof_exponent_matches_the_separation_growth_of_an_independent_integrator() {
    let (mut map, mut st, m) = one_sided_attractor();
    let (batches, batch_len) = (10, 5000);
    let mut lib_batches = Vec::with_capacity(batches);
    for _ in 0..batches {
        lib_batches.push(
            largest_lyapunov(&mut map, &st, 0, batch_len)
                .unwrap()
                .exponent,
        );
        map.iterate(&mut st, batch_len, false, |_| {}).unwrap();
    }
    let (lib, lib_sd) = mean_sd(&lib_batches);
    let lib_se = lib_sd / (batches as f64).sqrt();
    assert!(lib > 0.1, "not chaotic at omega = {}: {lib}", m.omega);

    let (starts, spacing, k0, k1, d0) = (300, 30, 4, 16, 1e-9);
    let tp = std::f64::consts::TAU / m.omega;
    let lambda2 = -2.0 * m.zeta * tp - lib;
    let memory = (-(lib - lambda2) * k0 as f64).exp();
    assert!(
        memory < 0.01,
        "initial direction not forgotten by period {k0}: {memory}"
    );
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let (mut e1, mut e10) = (Vec::new(), Vec::new());
    let (mut max_d, mut size) = (0.0f64, 0.0f64);
    for j in 0..starts {
        map.iterate(&mut st, spacing, false, |_| {}).unwrap();
        let (x, v) = (st.y[0], st.y[1]);
        size = size.max(x.abs()).max(v.abs());
        let (c, s) = ((golden * j as f64).cos(), (golden * j as f64).sin());
        let mut a = m.state(x, v);
        let mut b = m.state(x + d0 * c, v + d0 * s);
        let mut b10 = m.state(x + 10.0 * d0 * c, v + 10.0 * d0 * s);
        let (mut l0, mut l0_10) = (0.0, 0.0);
        for k in 1..=k1 {
            a = m.period(a);
            b = m.period(b);
            b10 = m.period(b10);
            if k == k0 {
                l0 = dist_xv(&a, &b).ln();
                l0_10 = dist_xv(&a, &b10).ln();
            }
        }
        let d = dist_xv(&a, &b);
        max_d = max_d.max(d);
        let w = (k1 - k0) as f64;
        e1.push((d.ln() - l0) / w);
        e10.push((dist_xv(&a, &b10).ln() - l0_10) / w);
    }
    let (mean, sd) = mean_sd(&e1);
    let se = sd / (starts as f64).sqrt();
    let gap: Vec<f64> = e1.iter().zip(&e10).map(|(a, b)| a - b).collect();
    let (gap_mean, _) = mean_sd(&gap);
    let gap_max = gap.iter().fold(0.0f64, |g, x| g.max(x.abs()));
    let tol = 4.0 * (se * se + lib_se * lib_se).sqrt();
    println!(
        "one-sided s.d.o.f., omega {}: library {lib:.4} (batch sd {lib_sd:.4}, se {lib_se:.4}); \
         window {k0}..{k1} exponent over {starts} starts {mean:.4} (sd {sd:.4}, se {se:.4}); \
         |difference| {:.4}, tolerance {tol:.4}; perturbation 1e-9 vs 1e-8: mean {gap_mean:.2e}, \
         max {gap_max:.2e}; largest separation {max_d:.3e} (attractor size {size:.1}); \
         direction memory at period {k0}: {memory:.4}",
        m.omega,
        (mean - lib).abs()
    );
    assert!(
        gap_mean.abs() < 0.1 * se,
        "not linear: mean difference {gap_mean:e}"
    );
    assert!(gap_max < 0.1 * sd, "not linear at some start: {gap_max:e}");
    assert!(
        max_d < 1e-2 * size,
        "saturated: separation {max_d:e}, size {size}"
    );
    assert!(tol < 0.1 * lib, "tolerance {tol} too wide to test {lib}");
    assert!(
        (mean - lib).abs() <= tol,
        "library {lib} vs separation growth {mean} (tolerance {tol})"
    );
}

/// The same exponent along the same orbit, with its derivative by finite differences of the
/// independent closed-form integrator instead of the library's analytic state-transition
/// matrix: a deterministic check, tighter than the statistical one above.
///
/// From 4000 consecutive period starts `y_k` of the library's orbit on the attractor (each
/// confirmed by the oracle: its one-period image of `y_k` is the library's `y_{k+1}` within
/// 1e-10 of `max(1, |y_k|, |y_k+1|)` (sup norms), the tolerance of
/// `tests/integrate/sdof_closed_form.rs` (switches to a few ulps, evaluation round-off ~1e-13 per
/// switch; measured worst 2e-11)), the oracle maps `y_k` and `y_k + d0 u_k` one period, takes the
/// log of the stretch `|delta| / d0` and renormalizes `u_{k+1} = delta / |delta|`, starting from
/// the direction `largest_lyapunov` starts from (its generic `(1, 1.37) / |.|`), so the two sums
/// differ only by the finite-difference error (the directions contract onto the same unstable
/// direction at `exp(-(lambda_1 - lambda_2)) = exp(-1.25)` per period, so the errors do not
/// accumulate). That error is the oracle's round-off over `d0` plus the second-order term of the
/// perturbation: measured on this orbit 2.0e-5, 2.2e-6, 2.5e-7, 4.2e-7, 4.2e-6 at d0 = 1e-8,
/// 1e-7, 1e-6, 1e-5, 1e-4, i.e. about `2e-13 / d0 + 4e-2 d0`. At d0 = 1e-6 the tolerance 5e-6
/// is 20 times the measured 2.5e-7 (3.1e-7 over the first half, `first_half`, checked too).
#[test]
fn one_sided_sdof_exponent_matches_finite_differences_of_an_independent_integrator() {
    let (mut map, mut st, m) = one_sided_attractor();
    let (n, d0, tol) = (4000, 1e-6, 5e-6);
    let lib = largest_lyapunov(&mut map, &st, 0, n).unwrap();
    let norm = 1.0f64.hypot(1.37);
    let mut u = (1.0 / norm, 1.37 / norm);
    let (mut sum, mut half, mut worst) = (0.0, 0.0, 0.0f64);
    for k in 0..n {
        let (x, v) = (st.y[0], st.y[1]);
        let a = m.period(m.state(x, v));
        let b = m.period(m.state(x + d0 * u.0, v + d0 * u.1));
        map.iterate(&mut st, 1, false, |_| {}).unwrap();
        let scale = [1.0, x.abs(), v.abs(), st.y[0].abs(), st.y[1].abs()]
            .into_iter()
            .fold(0.0, f64::max);
        worst = worst.max((a.x - st.y[0]).abs().max((a.v - st.y[1]).abs()) / scale);
        let g = dist_xv(&a, &b);
        sum += (g / d0).ln();
        u = ((b.x - a.x) / g, (b.v - a.v) / g);
        if k + 1 == n / 2 {
            half = sum / (n / 2) as f64;
        }
    }
    let fd = sum / n as f64;
    println!(
        "one-sided s.d.o.f., omega {}: library {:.9} (first half {:.9}), finite differences \
         {fd:.9} (first half {half:.9}): differences {:.2e}, {:.2e}; orbit check worst {worst:.2e}",
        m.omega,
        lib.exponent,
        lib.first_half,
        fd - lib.exponent,
        half - lib.first_half
    );
    assert!(
        worst < 1e-10,
        "the oracle does not follow the library's orbit: {worst:e}"
    );
    assert!((fd - lib.exponent).abs() < tol, "{fd} vs {}", lib.exponent);
    assert!(
        (half - lib.first_half).abs() < tol,
        "{half} vs {}",
        lib.first_half
    );
}
