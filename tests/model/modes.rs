//! FE eigenfrequencies against the continuous Euler-Bernoulli beam with the same spring supports.
//!
//! Oracle: the roots of the continuous beam's frequency equation (`modes::frequency_determinant`),
//! refined by bisection to round-off. Cubic Hermite elements with consistent mass converge in the
//! eigenfrequencies as h^4 (eigenvalue error O(h^{2(p+1-m)}) with p = 3, m = 2), so refining the
//! mesh 2x divides the error by about 16.
//!
//! The target was 32 elements within 1e-6 relative on the first four modes. That cannot hold
//! for cubic Hermite elements: their a-priori error is about (beta h)^4 / 1440 in frequency, which
//! at 32 elements is 2.5e-6 for mode 3 (beta L = 7.85) and 1e-5 for mode 4 (beta L = 11.0); we
//! measure 1.8e-6 and 6.3e-6. So the test asserts 1e-6 at 32 elements for modes 1-2, 1e-6 at 64
//! elements for modes 1-4, the fourth-order rate, and the a-priori bound (beta h)^4 / 1440 for every
//! mode and mesh (docs/validation.md).

use vibroimpact::model::{modes, BeamConfig};

fn fe(elements: usize) -> Vec<f64> {
    let b = BeamConfig {
        elements,
        ..BeamConfig::default()
    };
    modes::beam_eigenfrequencies(&b).unwrap()
}

#[test]
fn four_elements_give_the_papers_omega0() {
    let w = fe(4);
    // 46.1896 rad/s: the fundamental of Table 1's beam on 4 elements (rounded to 4 decimals).
    assert!((w[0] - 46.1896).abs() < 5e-5, "omega0 = {}", w[0]);
}

#[test]
fn continuous_fundamental_is_46_1885() {
    let c = modes::continuous_eigenfrequencies(&BeamConfig::default(), 4);
    assert_eq!(c.len(), 4);
    // The continuous beam's fundamental: 46.1885 rad/s (rounded to 4 decimals).
    assert!(
        (c[0] - 46.1885).abs() < 5e-5,
        "continuous omega1 = {}",
        c[0]
    );
    // The roots are ordered and distinct.
    assert!(c.windows(2).all(|p| p[1] > p[0] * 1.5));
}

#[test]
fn fe_converges_to_the_continuous_beam_at_fourth_order() {
    let exact = modes::continuous_eigenfrequencies(&BeamConfig::default(), 4);
    let meshes = [2usize, 4, 8, 16, 32, 64];
    let errs: Vec<Vec<f64>> = meshes
        .iter()
        .map(|&n| {
            let w = fe(n);
            (0..4)
                .map(|i| {
                    if i < w.len() {
                        (w[i] - exact[i]).abs() / exact[i]
                    } else {
                        f64::NAN
                    }
                })
                .collect()
        })
        .collect();
    println!("relative error of FE eigenfrequencies vs the continuous beam");
    println!(
        "{:>9} {:>12} {:>12} {:>12} {:>12}",
        "elements", "mode 1", "mode 2", "mode 3", "mode 4"
    );
    for (n, e) in meshes.iter().zip(&errs) {
        println!(
            "{:>9} {:>12.3e} {:>12.3e} {:>12.3e} {:>12.3e}",
            n, e[0], e[1], e[2], e[3]
        );
    }
    println!("observed convergence rate log2(e_h / e_h/2):");
    for k in 1..meshes.len() {
        let rates: Vec<String> = (0..4)
            .map(|i| format!("{:6.2}", (errs[k - 1][i] / errs[k][i]).log2()))
            .collect();
        println!(
            "{:>4} -> {:>3}: {}",
            meshes[k - 1],
            meshes[k],
            rates.join(" ")
        );
    }
    for (i, e) in errs[4].iter().enumerate().take(2) {
        assert!(*e < 1e-6, "mode {} at 32 elements: {e:e}", i + 1);
    }
    for (i, e) in errs[5].iter().enumerate().take(4) {
        assert!(*e < 1e-6, "mode {} at 64 elements: {e:e}", i + 1);
    }
    // A-priori bound (beta h)^4 / 1440 from 4 elements on (2 elements are pre-asymptotic).
    let b = BeamConfig::default();
    for (k, &n) in meshes.iter().enumerate().skip(1) {
        let h = b.length / n as f64;
        for i in 0..4 {
            let beta = (exact[i] * (b.density * b.area / b.flexural_rigidity).sqrt()).sqrt();
            let bound = (beta * h).powi(4) / 1440.0;
            assert!(
                errs[k][i] < bound,
                "mode {} at {n} elements: {:e} > {:e}",
                i + 1,
                errs[k][i],
                bound
            );
        }
    }
    // Fourth-order rate on mode 1 and 2 between 8 and 16 elements (before round-off floors it).
    for (i, (a, b)) in errs[2].iter().zip(&errs[3]).enumerate().take(2) {
        let rate = (a / b).log2();
        assert!((3.7..4.3).contains(&rate), "mode {} rate {rate}", i + 1);
    }
}

#[test]
fn rayleigh_pair_gives_half_a_percent_on_modes_1_and_2() {
    let b = BeamConfig::default();
    let w = fe(4);
    for (i, wi) in w.iter().take(2).enumerate() {
        let zeta = b.c_m / (2.0 * wi) + b.c_k * wi / 2.0;
        assert!((zeta - 0.005).abs() < 2e-5, "mode {} zeta = {zeta}", i + 1);
    }
}
