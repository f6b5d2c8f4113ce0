//! The supports configuration (the `contacts`, `loads`, `base` and `sdof.w2_1` / `sdof.w2_2`
//! values of a `ModelConfig`, set by `scene::apply_sets`): keys, their refusals (naming the
//! key), and the default's identity with the paper's one-site model.

use nalgebra::DMatrix;
use vibroimpact::model::{Face, FaceSet, ModelConfig, ModelKind, Side, Site, System};
use vibroimpact::scene::{apply_sets, SceneError};

fn bits(m: &DMatrix<f64>) -> Vec<u64> {
    m.iter().map(|v| v.to_bits()).collect()
}

/// `cfg` with the assignments `kv` (`KEY=VALUE`) applied, built.
fn set(cfg: &ModelConfig, kv: &[&str]) -> System {
    let mut c = cfg.clone();
    apply_sets(&mut c, kv).unwrap_or_else(|e| panic!("{kv:?}: {e}"));
    c.build().unwrap_or_else(|e| panic!("{kv:?}: {e}"))
}

/// The refusal of `kv` on `cfg` (by `apply_sets` or by `build`): asserts it is a bad value
/// naming `key`; a message that docs/bad-input.md does not list verbatim is pushed to
/// `undocumented`.
fn refused(cfg: &ModelConfig, kv: &[&str], key: &str, undocumented: &mut Vec<String>) -> String {
    let mut c = cfg.clone();
    let err: vibroimpact::Error = match apply_sets(&mut c, kv) {
        Err(e) => e.into(),
        Ok(()) => c
            .build()
            .map(|_| ())
            .expect_err(&format!("{kv:?} must be refused"))
            .into(),
    };
    let v = match &err {
        vibroimpact::Error::Scene(SceneError::InvalidValue(v)) => v.clone(),
        vibroimpact::Error::Model(e) => e
            .invalid_value()
            .unwrap_or_else(|| panic!("not a bad value: {err}"))
            .clone(),
        other => panic!("not a bad value: {other:?}"),
    };
    assert_eq!(v.key, key, "{err}");
    assert_eq!(err.kind(), vibroimpact::ErrorKind::BadInput, "{err}");
    // docs/bad-input.md lists every message of this test verbatim.
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/bad-input.md"))
        .expect("docs/bad-input.md");
    if !doc.contains(&format!("`` {err} ``")) {
        undocumented.push(format!("{kv:?}: {err}"));
    }
    err.to_string()
}

#[test]
fn empty_supports_are_the_one_site_model() {
    for model in [ModelKind::Beam, ModelKind::Sdof] {
        let cfg = ModelConfig {
            model,
            ..ModelConfig::default()
        };
        assert!(cfg.contacts.is_empty() && cfg.loads.is_empty());
        let none: [&str; 0] = [];
        let a = set(&cfg, &none);
        let b = cfg.build().unwrap();
        // The paper's rod: one site at the contact dof, both faces at gap 1 with the contact
        // stiffness, no dashpot.
        let dof = if model == ModelKind::Beam {
            2 * cfg.contact.node
        } else {
            0
        };
        let k = a.sites[0].pos.unwrap().stiffness;
        let face = Face {
            gap: 1.0,
            stiffness: k,
            damping: 0.0,
        };
        assert_eq!(
            a.sites,
            [Site {
                dof,
                pos: Some(face),
                neg: Some(face)
            }]
        );
        assert_eq!(a.sites, b.sites);
        assert!(a.paper_form() && a.is_mirror_symmetric() && !a.has_phased_load());
        // The contact states' matrices: K + k e e^T bit for bit, the damping unchanged.
        for s in [0u64, 1, 2] {
            let f = FaceSet(s);
            let mut paper = a.stiffness.clone();
            if s != 0 {
                paper[(dof, dof)] += k;
            }
            assert_eq!(bits(&a.stiffness_in(f)), bits(&paper), "{f:?}");
            assert_eq!(bits(&a.stiffness_in(f)), bits(&b.stiffness_in(f)));
            assert_eq!(bits(&a.damping_in(f)), bits(&a.damping), "{f:?}");
            assert_eq!(bits(&a.damping_in(f)), bits(&b.damping_in(f)));
        }
        assert_eq!(a.force, b.force);
        assert!(a.force_sin.iter().all(|x| *x == 0.0));
        assert!(a.base.iter().all(|x| *x == 0.0));
        // Site 0 stated through the site list with the shorthand's own values is the same
        // model, bit for bit.
        let explicit = if model == ModelKind::Beam {
            set(
                &cfg,
                &[
                    "contacts.0.node=3",
                    "contacts.0.gap_pos=1",
                    "contacts.0.gap_neg=1",
                    "contacts.0.stiffness=123750",
                ],
            )
        } else {
            set(&cfg, &["sdof.w2_1=132.7414", "sdof.w2_2=132.7414"])
        };
        assert_eq!(explicit.sites, a.sites);
        for s in [0u64, 1, 2] {
            let f = FaceSet(s);
            assert_eq!(bits(&explicit.stiffness_in(f)), bits(&a.stiffness_in(f)));
            assert_eq!(bits(&explicit.damping_in(f)), bits(&a.damping_in(f)));
        }
        assert_eq!(explicit.force, a.force);
    }
    // With the contact dashpot on the beam, site 0 keeps the shorthand's dashpot exactly when
    // it is refined through the site list.
    let mut cfg = ModelConfig::default();
    cfg.contact.damping = true;
    let a = cfg.build().unwrap();
    let d = a.sites[0].pos.unwrap().damping;
    assert!(d > 0.0);
    assert_eq!(a.sites[0].neg.unwrap().damping, d);
    assert_eq!(set(&cfg, &["contacts.0.stiffness=123750"]).sites, a.sites);
}

#[test]
fn keys_build_the_sites() {
    let mut cfg = ModelConfig::default();
    cfg.beam.elements = 8;
    let sup = set(
        &cfg,
        &[
            "contact.gap1=none",
            "contact.gap2=-0.2",
            "contacts.1.node=8",
            "contacts.1.stiffness_pos=2e5",
            "contacts.1.gap_neg=0",
            "loads.1.node=5",
            "loads.1.amplitude=3",
            "loads.1.phase=1.5707963267948966",
            "base.amplitude=0.1",
        ],
    );
    assert_eq!(sup.sites.len(), 2);
    assert!(
        sup.sites[0].pos.is_none(),
        "contact.gap1=none removes the stop"
    );
    assert_eq!(sup.sites[0].neg.unwrap().gap, -0.2);
    assert_eq!(sup.sites[1].dof, 16);
    let (p, n) = (sup.sites[1].pos.unwrap(), sup.sites[1].neg.unwrap());
    // 2e5 N/m against the default 123750 N/m, both scaled by the same m omega0^2.
    let ratio = p.stiffness / n.stiffness;
    assert!((ratio - 2e5 / 123_750.0).abs() < 1e-14, "{ratio}");
    assert_eq!(n.gap, 0.0);
    // A load at phase pi/2 is a sine load.
    assert!(sup.force_sin[10] > 0.0 && sup.force[10].abs() < 1e-12 * sup.force_sin[10]);
    assert!(sup.has_phased_load());
    assert!(sup.base.iter().any(|b| *b != 0.0));
    assert!(!sup.is_mirror_symmetric());
    assert!(!sup.paper_form());
    // The s.d.o.f.: per-face ratios and the contact dashpot 2 zeta k.
    let mut cfg = ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    };
    cfg.contact.damping = true;
    let sup = set(&cfg, &["sdof.w2_1=50", "sdof.w2_2=200"]);
    let (p, n) = (sup.sites[0].pos.unwrap(), sup.sites[0].neg.unwrap());
    assert_eq!((p.stiffness, n.stiffness), (49.0, 199.0));
    assert_eq!(p.damping, 2.0 * cfg.sdof.zeta * 49.0);
    assert!(sup.sites[0].face(Side::Neg).is_some());
}

#[test]
fn bad_supports_name_their_key() {
    let cfg = ModelConfig::default();
    let mut u = Vec::new();
    let m = refused(&cfg, &["contacts.1.node=9"], "contacts.1.node", &mut u);
    assert!(m.contains("0..=4"), "{m}");
    refused(&cfg, &["contacts.1.node=3"], "contacts.1.node", &mut u); // the node of site 0
    refused(&cfg, &["contacts.1.gap_pos=1"], "contacts.1.node", &mut u); // node unset
    refused(&cfg, &["contacts.2.node=1"], "contacts.2.node", &mut u); // a hole
                                                                      // Site 0 without any face: named by the shorthand key that was given.
    refused(
        &cfg,
        &["contact.gap1=none", "contact.gap2=none"],
        "contact.gap1",
        &mut u,
    );
    refused(
        &cfg,
        &["contacts.0.gap_pos=nan"],
        "contacts.0.gap_pos",
        &mut u,
    );
    refused(
        &cfg,
        &["contacts.0.stiffness=-1"],
        "contacts.0.stiffness",
        &mut u,
    );
    refused(
        &cfg,
        &["contacts.0.dashpot_neg=inf"],
        "contacts.0.dashpot_neg",
        &mut u,
    );
    refused(&cfg, &["contacts.0.gapp=1"], "contacts.0.gapp", &mut u);
    refused(&cfg, &["loads.0.amplitude=1"], "loads.0.amplitude", &mut u);
    refused(&cfg, &["loads.1.amplitude=1"], "loads.1.node", &mut u);
    refused(&cfg, &["base.amplitude=nan"], "base.amplitude", &mut u);
    let sd = ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    };
    // `sdof.w2_1` is checked where the s.d.o.f. uses it (like `sdof.w2`, which the beam
    // ignores).
    refused(&sd, &["sdof.w2_1=1"], "sdof.w2_1", &mut u);
    refused(&sd, &["contacts.1.node=0"], "contacts.1.node", &mut u);
    assert!(
        u.is_empty(),
        "docs/bad-input.md lacks {} message(s):\n{}",
        u.len(),
        u.join("\n")
    );
}
