//! Random multi-site models for the property tests (`tests/integrate/supports_oracle.rs`,
//! `tests/stm.rs`, `tests/integrate/supports_stress.rs`): 4-8 element beams with 1-4 sites, each
//! face present or not, any gap (preloads included), its own stiffness and dashpot, phased extra
//! loads and base excitation (`case()`), assembled into a [`System`] (`build`): the default beam
//! of `case.elements` elements with its sites, loads and base set directly on the system's
//! public fields.
#![allow(dead_code)]

use proptest::prelude::*;
use vibroimpact::model::{Face, ModelConfig, Site, System};

#[derive(Debug, Clone)]
pub struct FaceDraw {
    pub present: bool,
    pub gap: f64,
    pub log_k: f64,
    pub damped: bool,
    pub dashpot: f64,
}

#[derive(Debug, Clone)]
pub struct Case {
    pub elements: usize,
    pub nodes: Vec<usize>,
    pub faces: Vec<(FaceDraw, FaceDraw)>,
    pub force_node: usize,
    pub loads: Vec<(usize, f64, f64)>,
    pub base: Option<f64>,
    pub omega: f64,
}

pub fn face() -> impl Strategy<Value = FaceDraw> {
    (0..5u8, -0.3f64..1.5, -1f64..1.0, any::<bool>(), 0f64..0.05).prop_map(
        |(p, gap, log_k, damped, dashpot)| FaceDraw {
            present: p != 0,
            gap,
            log_k,
            damped,
            dashpot,
        },
    )
}

pub fn case() -> impl Strategy<Value = Case> {
    (4usize..=8, 1usize..=4)
        .prop_flat_map(|(ne, ns)| {
            (
                Just(ne),
                proptest::sample::subsequence((1..=ne).collect::<Vec<_>>(), ns).prop_shuffle(),
                proptest::collection::vec((face(), face()), ns),
                0..=ne,
                proptest::collection::vec(
                    (0..=ne, 0.3f64..1.0, 0f64..std::f64::consts::TAU),
                    0..=2,
                ),
                proptest::option::of(0.02f64..0.3),
                3f64..8.0,
            )
        })
        .prop_map(
            |(elements, nodes, faces, force_node, loads, base, omega)| Case {
                elements,
                nodes,
                faces,
                force_node,
                loads,
                base,
                omega,
            },
        )
}

pub fn build(c: &Case) -> System {
    let mut cfg = ModelConfig::default();
    cfg.beam.elements = c.elements;
    cfg.force.place_at_node(c.force_node);
    let sys = cfg.build().expect("random beam builds");
    // The default contact stiffness k_c (dimensionless) of the shorthand's site 0.
    let kc = sys.sites[0]
        .pos
        .expect("the default site has a positive face")
        .stiffness;
    let mut sup = sys.clone();
    let mk = |d: &FaceDraw| {
        d.present.then(|| Face {
            gap: d.gap,
            stiffness: kc * 10f64.powf(d.log_k),
            damping: if d.damped { d.dashpot } else { 0.0 },
        })
    };
    sup.sites = c
        .nodes
        .iter()
        .zip(&c.faces)
        .map(|(&node, (p, q))| {
            let (mut pos, neg) = (mk(p), mk(q));
            if pos.is_none() && neg.is_none() {
                pos = Some(Face {
                    gap: p.gap,
                    stiffness: kc,
                    damping: 0.0,
                });
            }
            Site {
                dof: 2 * node,
                pos,
                neg,
            }
        })
        .collect();
    let amp = sys.force.amax();
    for &(node, a, phi) in &c.loads {
        sup.force[2 * node] += amp * a * phi.cos();
        sup.force_sin[2 * node] += amp * a * phi.sin();
    }
    if let Some(a) = c.base {
        let n = sys.ndof();
        let r = nalgebra::DVector::from_fn(n, |i, _| if i % 2 == 0 { 1.0 } else { 0.0 });
        sup.base = &sys.mass * r * a;
    }
    sup.check().expect("a valid random model");
    sup
}
