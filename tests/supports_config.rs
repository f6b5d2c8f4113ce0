//! The supports configuration (issue 14): keys, their refusals (naming the key), and the
//! default's identity with the one-site model.

use vibroimpact::model::supports::{Side, Supported};
use vibroimpact::model::supports_config::SupportsConfig;
use vibroimpact::model::{ModelConfig, ModelKind};

fn bits(m: &nalgebra::DMatrix<f64>) -> Vec<u64> {
    m.iter().map(|v| v.to_bits()).collect()
}

fn set(s: &mut SupportsConfig, kv: &[(&str, &str)]) {
    for (k, v) in kv {
        s.set(k, v).unwrap_or_else(|e| panic!("{k}={v}: {e}"));
    }
}

fn refused(cfg: &ModelConfig, kv: &[(&str, &str)], key: &str) -> String {
    let mut s = SupportsConfig::default();
    let err = kv
        .iter()
        .try_for_each(|(k, v)| s.set(k, v))
        .and_then(|_| s.build(cfg).map(|_| ()))
        .expect_err("must be refused");
    let v = err
        .invalid_value()
        .unwrap_or_else(|| panic!("not a bad value: {err}"));
    assert_eq!(v.key, key, "{err}");
    // docs/bad-input.md lists every message of this test verbatim.
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/bad-input.md"))
        .expect("docs/bad-input.md");
    assert!(
        doc.contains(&format!("`` {err} ``")),
        "docs/bad-input.md lacks: {err}"
    );
    err.to_string()
}

#[test]
fn empty_supports_are_the_one_site_model() {
    for model in [ModelKind::Beam, ModelKind::Sdof] {
        let mut cfg = ModelConfig::default();
        cfg.model = model;
        let a = SupportsConfig::default().build(&cfg).unwrap();
        let b = Supported::from_system(&cfg.build().unwrap());
        assert_eq!(a.sites, b.sites);
        for s in [0u64, 1, 2] {
            let f = vibroimpact::model::supports::FaceSet(s);
            assert_eq!(bits(&a.stiffness_in(f)), bits(&b.stiffness_in(f)));
            assert_eq!(bits(&a.damping_in(f)), bits(&b.damping_in(f)));
        }
        assert_eq!(a.sys.force, b.sys.force);
    }
    // With the contact dashpot on the beam, site 0 keeps the shorthand's dashpot exactly.
    let mut cfg = ModelConfig::default();
    cfg.contact.damping = true;
    let a = SupportsConfig::default().build(&cfg).unwrap();
    assert_eq!(a.sites, Supported::from_system(&cfg.build().unwrap()).sites);
}

#[test]
fn keys_build_the_sites() {
    let mut cfg = ModelConfig::default();
    cfg.beam.elements = 8;
    let mut s = SupportsConfig::default();
    set(
        &mut s,
        &[
            ("contact.gap1", "none"),
            ("contact.gap2", "-0.2"),
            ("contacts.1.node", "8"),
            ("contacts.1.stiffness_pos", "2e5"),
            ("contacts.1.gap_neg", "0"),
            ("loads.1.node", "5"),
            ("loads.1.amplitude", "3"),
            ("loads.1.phase", "1.5707963267948966"),
            ("base.amplitude", "0.1"),
        ],
    );
    let sup = s.build(&cfg).unwrap();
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
    assert!(sup.force_sin[10] > 0.0 && sup.sys.force[10].abs() < 1e-12 * sup.force_sin[10]);
    assert!(sup.base.iter().any(|b| *b != 0.0));
    assert!(!sup.is_mirror_symmetric());
    // The s.d.o.f.: per-face ratios and the contact dashpot 2 zeta k.
    let mut cfg = ModelConfig::default();
    cfg.model = ModelKind::Sdof;
    cfg.contact.damping = true;
    let mut s = SupportsConfig::default();
    set(&mut s, &[("sdof.w2_1", "50"), ("sdof.w2_2", "200")]);
    let sup = s.build(&cfg).unwrap();
    let (p, n) = (sup.sites[0].pos.unwrap(), sup.sites[0].neg.unwrap());
    assert_eq!((p.stiffness, n.stiffness), (49.0, 199.0));
    assert_eq!(p.damping, 2.0 * cfg.sdof.zeta * 49.0);
    assert!(sup.sites[0].face(Side::Neg).is_some());
}

#[test]
fn bad_supports_name_their_key() {
    let cfg = ModelConfig::default();
    let m = refused(&cfg, &[("contacts.1.node", "9")], "contacts.1.node");
    assert!(m.contains("0..=4"), "{m}");
    refused(&cfg, &[("contacts.1.node", "3")], "contacts.1.node"); // the node of site 0
    refused(&cfg, &[("contacts.1.gap_pos", "1")], "contacts.1.node"); // node unset
    refused(&cfg, &[("contacts.2.node", "1")], "contacts.2.node"); // a hole
    refused(
        &cfg,
        &[("contact.gap1", "none"), ("contact.gap2", "none")],
        "contacts.0.gap_pos",
    );
    refused(&cfg, &[("contacts.0.gap_pos", "nan")], "contacts.0.gap_pos");
    refused(
        &cfg,
        &[("contacts.0.stiffness", "-1")],
        "contacts.0.stiffness",
    );
    refused(
        &cfg,
        &[("contacts.0.dashpot_neg", "inf")],
        "contacts.0.dashpot_neg",
    );
    refused(&cfg, &[("contacts.0.gapp", "1")], "contacts.0.gapp");
    refused(&cfg, &[("loads.0.amplitude", "1")], "loads.0.amplitude");
    refused(&cfg, &[("loads.1.amplitude", "1")], "loads.1.node");
    refused(&cfg, &[("base.amplitude", "nan")], "base.amplitude");
    refused(&cfg, &[("sdof.w2_1", "1")], "sdof.w2_1");
    let mut sd = ModelConfig::default();
    sd.model = ModelKind::Sdof;
    refused(&sd, &[("contacts.1.node", "0")], "contacts.1.node");
}
