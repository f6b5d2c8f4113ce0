//! The full-length rod's model terms: exact end constraints, spring supports and constant loads.
//!
//! # Frequencies against the Euler-Bernoulli closed forms
//! Oracle: the roots `beta_n L` of the continuous beam's frequency equations, which are
//! mathematical constants (clamped-free `cos b cosh b = -1`: 1.875104068711961, 4.694091132974175,
//! 7.854757438237613, 10.99554073487547; pinned-pinned `sin b = 0`: `n pi`; clamped-pinned
//! `tan b = tanh b`: 3.926602312047919, 7.068582745628732, 10.21017612281303, 13.35176877775662),
//! `omega_n = (beta_n L)^2 / L^2 sqrt(EI / (rho A))`. The FE beam with the constrained dofs
//! removed must match them to 1e-6 relative at 32 elements on the modes the cubic Hermite
//! elements resolve that well (their a-priori error is about `(beta h)^4 / 1440`, 1e-6 at
//! `beta h = 0.19`): clamped-free modes 1-2, pinned-pinned mode 1, clamped-pinned mode 1
//! (their modes 2 have `beta h` = 0.196 and 0.22), every mode from above (a Rayleigh-Ritz
//! bound), and modes 1-4 within 1e-6 at 128 elements. Measured at 32 elements: clamped-free
//! 8.2e-9, 3.2e-7 (modes 1, 2), pinned-pinned 6.5e-8, 1.03e-6, clamped-pinned 1.6e-7, 1.65e-6.
//! The continuous column of `modes` (`modes::continuous_eigenfrequencies` with the same end
//! conditions) must find the same roots to 1e-11: bisection to the round-off of the scaled
//! determinant near its root (measured 2e-12 on clamped-pinned mode 4, `beta L = 13.4`).
//!
//! # Gravity sag against the closed form
//! Cubic Hermite elements with consistent loads reproduce the static deflection of a uniform
//! load exactly at the nodes (the exact deflection is a quartic whose nodal values and slopes
//! the element's consistent load gives back), so the FE sag must equal `q L^4 / (8 EI)` at a
//! cantilever's tip and `5 q L^4 / (384 EI)` at a pinned-pinned beam's mid-span to round-off:
//! 1e-9 relative (the stiffness's condition number at 32 elements, ~1e7, times eps).

use vibroimpact::model::rod::{deflection_dof, free_dofs};
use vibroimpact::model::{modes, BeamConfig, End, ModelConfig, ModelError, SpringConfig};

const CLAMPED_FREE: [f64; 4] = [
    1.875104068711961,
    4.694091132974175,
    7.854757438237613,
    10.99554073487547,
];
const CLAMPED_PINNED: [f64; 4] = [
    3.926602312047919,
    7.068582745628732,
    10.21017612281303,
    13.35176877775662,
];

fn beam(elements: usize, end0: End, end1: End) -> BeamConfig {
    BeamConfig {
        elements,
        end0,
        end1,
        ..BeamConfig::default()
    }
}

fn closed_form(b: &BeamConfig, roots: &[f64]) -> Vec<f64> {
    let c = (b.flexural_rigidity / (b.density * b.area)).sqrt() / (b.length * b.length);
    roots.iter().map(|r| r * r * c).collect()
}

fn cases() -> Vec<(&'static str, End, End, [f64; 4], usize)> {
    let pi = std::f64::consts::PI;
    vec![
        ("clamped-free", End::Clamped, End::Free, CLAMPED_FREE, 2),
        (
            "pinned-pinned",
            End::Pinned,
            End::Pinned,
            [pi, 2.0 * pi, 3.0 * pi, 4.0 * pi],
            1,
        ),
        (
            "clamped-pinned",
            End::Clamped,
            End::Pinned,
            CLAMPED_PINNED,
            1,
        ),
    ]
}

#[test]
fn constrained_beam_frequencies_match_euler_bernoulli_closed_forms() {
    for (name, e0, e1, roots, tight) in cases() {
        let b = beam(32, e0, e1);
        let fe = modes::beam_eigenfrequencies(&b).unwrap();
        let exact = closed_form(&b, &roots);
        for (i, (f, x)) in fe.iter().zip(&exact).enumerate() {
            let rel = (f - x).abs() / x;
            println!(
                "{name} mode {}: FE {f:.9} exact {x:.9} rel {rel:.2e}",
                i + 1
            );
            assert!(f >= x, "{name} mode {}: FE below the exact value", i + 1);
            if i < tight {
                assert!(rel < 1e-6, "{name} mode {} at 32 elements: {rel:e}", i + 1);
            }
        }
        let fine = modes::beam_eigenfrequencies(&beam(128, e0, e1)).unwrap();
        for (i, (f, x)) in fine.iter().zip(&exact).enumerate() {
            assert!(
                (f - x).abs() / x < 1e-6,
                "{name} mode {} at 128 elements",
                i + 1
            );
        }
    }
}

#[test]
fn continuous_roots_with_end_conditions_are_the_closed_forms() {
    for (name, e0, e1, roots, _) in cases() {
        let b = beam(4, e0, e1);
        let c = modes::continuous_eigenfrequencies(&b, 4);
        let exact = closed_form(&b, &roots);
        assert_eq!(c.len(), 4, "{name}");
        for (i, (f, x)) in c.iter().zip(&exact).enumerate() {
            assert!(
                (f - x).abs() / x < 1e-11,
                "{name} mode {}: {f} vs {x}",
                i + 1
            );
        }
    }
}

#[test]
fn constrained_dofs_are_removed_and_nodes_mapped() {
    let b = beam(4, End::Clamped, End::Pinned);
    assert_eq!(free_dofs(&b), vec![2, 3, 4, 5, 6, 7, 9]);
    assert_eq!(deflection_dof(&b, 0), None);
    assert_eq!(deflection_dof(&b, 1), Some(0));
    assert_eq!(deflection_dof(&b, 3), Some(4));
    assert_eq!(deflection_dof(&b, 4), None);
    let cfg = ModelConfig {
        beam: b,
        ..ModelConfig::default()
    };
    let sys = cfg.build().unwrap();
    assert_eq!(sys.ndof(), 7);
    // contact.node = 3 (the default): its deflection is dof 4 of the reduced system.
    assert_eq!(sys.sites[0].dof, 4);
}

fn refusal(cfg: &ModelConfig) -> (String, String) {
    match cfg.build() {
        Err(ModelError::InvalidParameter(v)) => (v.key, v.allowed),
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[test]
fn a_site_or_load_at_a_fixed_deflection_is_refused() {
    let mut cfg = ModelConfig::default();
    cfg.beam.end1 = End::Pinned;
    cfg.contact.node = 4;
    let (key, allowed) = refusal(&cfg);
    assert_eq!(key, "contact.node");
    assert!(
        allowed.contains("node 4 is pinned by beam.end1"),
        "{allowed}"
    );
    let mut cfg = ModelConfig::default();
    cfg.beam.end0 = End::Clamped;
    cfg.force.place_at_node(0);
    let (key, _) = refusal(&cfg);
    assert_eq!(key, "force.node");
}

#[test]
fn bad_rod_values_are_refused_by_name() {
    let mut cfg = ModelConfig::default();
    cfg.beam.end0 = End::Free;
    let (key, allowed) = refusal(&cfg);
    assert_eq!(key, "beam.end0");
    assert!(allowed.contains("hold the beam"), "{allowed}");
    let mut cfg = ModelConfig::default();
    cfg.supports.push(SpringConfig {
        node: Some(2),
        k_tra: -1.0,
        k_rot: 0.0,
    });
    assert_eq!(refusal(&cfg).0, "supports.0.k_tra");
    cfg.supports[0] = SpringConfig {
        node: Some(9),
        ..SpringConfig::default()
    };
    assert_eq!(refusal(&cfg).0, "supports.0.node");
    let cfg = ModelConfig {
        gravity: f64::NAN,
        ..ModelConfig::default()
    };
    assert_eq!(refusal(&cfg).0, "gravity");
    let e = serde_json::from_str::<ModelConfig>(r#"{"beam": {"end0": "welded"}}"#).unwrap_err();
    assert!(
        e.to_string()
            .contains("`clamped`, `pinned`, `free`, `springs`"),
        "{e}"
    );
}

#[test]
fn a_spring_support_at_the_tip_is_end1_springs() {
    let mut a = ModelConfig::default();
    a.beam.end1 = End::Springs;
    let mut b = ModelConfig::default();
    b.supports.push(SpringConfig {
        node: Some(4),
        k_tra: a.beam.k_tra,
        k_rot: a.beam.k_rot,
    });
    let (sa, sb) = (a.build().unwrap(), b.build().unwrap());
    assert_eq!(sa.stiffness, sb.stiffness);
    assert_ne!(
        sa.stiffness,
        ModelConfig::default().build().unwrap().stiffness
    );
}

/// A beam of 32 elements with its one contact far out of reach (gap 1e6 X0).
fn sagging(end0: End, end1: End, node: usize) -> ModelConfig {
    let mut cfg = ModelConfig {
        beam: beam(32, end0, end1),
        ..ModelConfig::default()
    };
    cfg.contact.node = node;
    cfg.contact.gap1 = Some(1e6);
    cfg.contact.gap2 = Some(1e6);
    cfg.gravity = 9.81;
    cfg
}

#[test]
fn gravity_sag_is_nodally_exact() {
    for (end0, end1, node, factor) in [
        (End::Clamped, End::Free, 32, 1.0 / 8.0),
        (End::Pinned, End::Pinned, 16, 5.0 / 384.0),
    ] {
        let cfg = sagging(end0, end1, node);
        let sys = cfg.build().unwrap();
        let b = &cfg.beam;
        let q = b.density * b.area * cfg.gravity;
        let exact = factor * q * b.length.powi(4) / b.flexural_rigidity;
        let rest = &sys.constant.as_ref().expect("a constant load").rest;
        let d = deflection_dof(b, node).unwrap();
        let fe = rest[d] * sys.x0;
        let rel = (fe - exact).abs() / exact;
        println!("{end0:?}-{end1:?}: FE {fe:.12e} m, closed form {exact:.12e} m, rel {rel:.1e}");
        assert!(rel < 1e-9, "{end0:?}-{end1:?}: {fe} vs {exact}");
    }
}

#[test]
fn the_sag_engages_a_stop_it_reaches() {
    // The cantilever's tip sags by 5.5e-3 m = 44 X0: a stop 10 X0 below it is engaged at rest,
    // and the tip rests where beam and face balance.
    let mut cfg = sagging(End::Clamped, End::Free, 32);
    cfg.contact.gap2 = Some(10.0);
    cfg.gravity = -9.81;
    let sys = cfg.build().unwrap();
    let rest = &sys.constant.as_ref().unwrap().rest;
    let d = sys.sites[0].dof;
    assert!(rest[d] < -10.0, "tip at {}", rest[d]);
    let s = sys.faces_of(rest.as_slice());
    assert!(!s.is_free());
    // K_s x = f_c + g_s holds at the rest state of its own face set, to the round-off of the
    // Cholesky solve (eps times the condition of K_s at 32 elements, ~1e7).
    let r = sys.stiffness_in(s) * rest - sys.contact_load(s);
    assert!(
        r.amax() < 1e-9 * sys.contact_load(s).amax(),
        "residual {}",
        r.amax()
    );
}
