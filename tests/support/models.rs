//! Models several test files build the same way: the paper's rod restated as a site list, and
//! the two-site beam of the one-engine checks.
#![allow(dead_code)]

use vibroimpact::model::{ModelConfig, ModelKind};

/// `cfg` with site 0 stated as a site list: its node, gaps, per-face stiffness (and per-face
/// dashpots when the contact is damped) given explicitly, the values the shorthand implies.
pub fn site_list(cfg: &ModelConfig) -> ModelConfig {
    let sdof = cfg.model == ModelKind::Sdof;
    let node = if sdof { 0 } else { cfg.contact.node };
    // The beam's face stiffness in N/m; the s.d.o.f.'s the ratio w^2.
    let k = if sdof {
        cfg.sdof.w2
    } else {
        cfg.contact.stiffness
    };
    let gap = |g: Option<f64>| g.map_or("none".to_string(), |g| format!("{g:?}"));
    let mut sets = vec![
        format!("contacts.0.node={node}"),
        format!("contacts.0.gap_pos={}", gap(cfg.contact.gap1)),
        format!("contacts.0.gap_neg={}", gap(cfg.contact.gap2)),
        format!("contacts.0.stiffness_pos={k:?}"),
        format!("contacts.0.stiffness_neg={k:?}"),
    ];
    if cfg.contact.damping {
        // The dashpot the damping rule gives: beam `c_k k` in N s/m, s.d.o.f. `2 zeta (w^2 - 1)`.
        let c = if sdof {
            2.0 * cfg.sdof.zeta * (k - 1.0)
        } else {
            cfg.beam.c_k * k
        };
        sets.push(format!("contacts.0.dashpot_pos={c:?}"));
        sets.push(format!("contacts.0.dashpot_neg={c:?}"));
    }
    let mut c = cfg.clone();
    vibroimpact::scene::apply_sets(&mut c, &sets).expect("site 0's keys are valid");
    assert_eq!(c.contacts.len(), 1, "site 0 stated by its keys");
    c
}

/// The default beam with a second site at node 2, gaps 1.5 on both sides (mirror symmetric).
pub fn two_site_beam() -> ModelConfig {
    let mut cfg = ModelConfig::default();
    vibroimpact::scene::apply_sets(
        &mut cfg,
        &[
            "contacts.1.node=2",
            "contacts.1.gap_pos=1.5",
            "contacts.1.gap_neg=1.5",
        ],
    )
    .expect("the two-site keys are valid");
    cfg
}
