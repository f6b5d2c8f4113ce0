//! The configuration of the sites beyond the `contact` shorthand, of the extra harmonic loads
//! and of the base excitation ([`SiteConfig`], [`LoadConfig`], [`BaseConfig`], fields of
//! [`ModelConfig`]), and their assembly into the [`System`]'s sites and loads
//! ([`attach_supports`], called by [`ModelConfig::build`]). Keys, units and ranges:
//! `docs/scenes.md` ("Supports"); choices: `docs/supports.md`.
//!
//! Site 0 is the `contact` shorthand (`contact.node`, `contact.gap1`, `contact.gap2`,
//! `contact.stiffness`), refined by `contacts.0.*` (per-face stiffness and dashpots; its node
//! and gaps are the shorthand's own, [`ModelConfig::normalize`]). Without any entry the model is
//! the paper's one-site rod, operation for operation.

use super::config::{ForceConfig, ModelConfig, ModelKind};
use super::supports::{Face, Site};
use super::system::System;
use super::{beam, invalid, ModelError};
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

/// A face's gap: a number in units of X0 (negative = preload), or `None` = no stop on that
/// side (JSON `null` or `"none"`).
pub type Gap = Option<f64>;

/// Largest gap magnitude of any face, in units of X0 (1e6: six decades above the paper's 1).
pub const GAP_MAX: f64 = 1e6;

/// One contact site (`contacts.K.*`). Unset fields of site 0 come from the `contact` shorthand;
/// of a site K >= 1: gaps 1, stiffness `contact.stiffness` (the s.d.o.f. has one site only), and
/// `node` must be given.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SiteConfig {
    /// Beam node of the site, `0..=beam.elements`, distinct from every other site's (site 0:
    /// `contact.node`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub node: Option<usize>,
    /// Gap of the positive face in units of X0 (any finite number in `[-1e6, 1e6]`; negative =
    /// preload), or none (`Some(None)`: no stop). Site 0: `contact.gap1`.
    #[serde(with = "site_gap_serde", skip_serializing_if = "Option::is_none")]
    pub gap_pos: Option<Gap>,
    /// Gap of the negative face (as `gap_pos`). Site 0: `contact.gap2`.
    #[serde(with = "site_gap_serde", skip_serializing_if = "Option::is_none")]
    pub gap_neg: Option<Gap>,
    /// Stiffness of both faces: N/m for the beam, the ratio `w^2 = (k1 + k2) / k1` for the
    /// s.d.o.f.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    /// Stiffness of the positive face (overrides `stiffness`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stiffness_pos: Option<f64>,
    /// Stiffness of the negative face (overrides `stiffness`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stiffness_neg: Option<f64>,
    /// Dashpot of the positive face while engaged: N s/m for the beam, `c / (m omega0)` for the
    /// s.d.o.f. Default: `contact.damping`'s rule (beam `c_k k`, s.d.o.f. `2 zeta k`) or 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dashpot_pos: Option<f64>,
    /// Dashpot of the negative face (as `dashpot_pos`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dashpot_neg: Option<f64>,
}

impl SiteConfig {
    /// Whether no field is set.
    pub fn is_empty(&self) -> bool {
        *self == SiteConfig::default()
    }
}

/// One extra harmonic load `A cos(omega tau - phase)` (`loads.K.*`, K >= 1; load 0 is `force`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoadConfig {
    /// Beam node (exclusive with `position_m`; one of them required). The s.d.o.f. ignores it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub node: Option<usize>,
    /// Position in m from the supported end, as a consistent load.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position_m: Option<f64>,
    /// Amplitude: N for the beam, `beta` units for the s.d.o.f.
    pub amplitude: f64,
    /// Phase lag in rad (`A cos(omega tau - phase)`), finite.
    pub phase: f64,
}

/// The base excitation: the supports move by `amplitude cos(omega tau)` (`base.amplitude`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BaseConfig {
    /// Amplitude `a` in units of X0, in `[-1e6, 1e6]` (default 0: no base excitation).
    pub amplitude: f64,
}

impl BaseConfig {
    /// No base excitation (left out of the serialized model).
    pub fn is_none(&self) -> bool {
        self.amplitude == 0.0
    }
}

/// Serde of a [`Gap`]: a number, or `"none"` / `null` (written `"none"`).
pub(crate) mod gap_serde {
    use super::Gap;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(g: &Gap, s: S) -> Result<S::Ok, S::Error> {
        match g {
            None => s.serialize_str("none"),
            Some(x) => s.serialize_f64(*x),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Gap, D::Error> {
        let v = serde_json::Value::deserialize(d)?;
        match &v {
            serde_json::Value::Null => Ok(None),
            serde_json::Value::String(s) if s == "none" => Ok(None),
            serde_json::Value::Number(n) => Ok(Some(n.as_f64().unwrap_or(f64::NAN))),
            other => Err(serde::de::Error::custom(format!(
                "a gap is a number (units of X0) or \"none\", not {other}"
            ))),
        }
    }
}

/// Serde of an optional [`Gap`] (a site's field: absent = unset).
mod site_gap_serde {
    use super::Gap;
    use serde::{Deserializer, Serializer};

    pub fn serialize<S: Serializer>(g: &Option<Gap>, s: S) -> Result<S::Ok, S::Error> {
        match g {
            None => s.serialize_none(),
            Some(g) => super::gap_serde::serialize(g, s),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Gap>, D::Error> {
        super::gap_serde::deserialize(d).map(Some)
    }
}

impl ModelConfig {
    /// Fold `contacts.0`'s node and gaps into the shorthand (`contact.node`, `contact.gap1`,
    /// `contact.gap2`: the one place site 0's values live) and drop trailing empty sites, so that
    /// a model stated as a site list and the same model stated by the shorthand are one value
    /// (same serialization, same hash). Called after a scene is read.
    pub fn normalize(&mut self) {
        if let Some(s0) = self.contacts.first_mut() {
            if let Some(n) = s0.node.take() {
                self.contact.node = n;
            }
            if let Some(g) = s0.gap_pos.take() {
                self.contact.gap1 = g;
            }
            if let Some(g) = s0.gap_neg.take() {
                self.contact.gap2 = g;
            }
        }
        while self.contacts.last().is_some_and(SiteConfig::is_empty) {
            self.contacts.pop();
        }
    }

    /// The number of contact sites (at least 1: site 0 is the shorthand).
    pub fn site_count(&self) -> usize {
        self.contacts.len().max(1)
    }
}

/// Dimensionless factors of a beam's face values: stiffness `k / (m omega0^2)`, dashpot
/// `c / (m omega0)`, load `F / (m omega0^2 X0)` (`m` the beam's mass).
struct Scale {
    mref: f64,
    omega0: f64,
}

/// Put the sites of `cfg`, its extra loads and its base excitation into `sys` (built by
/// [`ModelConfig::build`] with no site and load 0 only).
///
/// # Errors
/// [`ModelError::InvalidParameter`] naming `contact.*`, `contacts.K.<field>`,
/// `loads.K.<field>` or `base.amplitude`: a node out of range or used twice, a site without any
/// face, the s.d.o.f. with more than one site, a load without a position.
pub(crate) fn attach_supports(cfg: &ModelConfig, sys: &mut System) -> Result<(), ModelError> {
    let sdof = cfg.model == ModelKind::Sdof;
    if sdof && cfg.contacts.len() > 1 {
        return Err(invalid(
            "contacts.1.node",
            cfg.contacts[1]
                .node
                .map_or("unset".into(), |n| n.to_string()),
            "no second site: the s.d.o.f. has one degree of freedom (contacts.0 only)",
        ));
    }
    let scale = Scale {
        mref: cfg.beam.density * cfg.beam.area * cfg.beam.length,
        omega0: sys.omega0,
    };
    let mut sites = Vec::new();
    for k in 0..cfg.site_count() {
        let site = site(cfg, k, &scale, &sites)?;
        sites.push(site);
    }
    sys.sites = sites;
    attach_loads(cfg, sys, &scale)?;
    sys.check()
}

/// Site `k` of `cfg`, dimensionless; `others` the sites before it.
fn site(cfg: &ModelConfig, k: usize, sc: &Scale, others: &[Site]) -> Result<Site, ModelError> {
    let sdof = cfg.model == ModelKind::Sdof;
    let nodes = if sdof { 0 } else { cfg.beam.elements };
    let s = cfg.contacts.get(k).copied().unwrap_or_default();
    let key = |f: &str| format!("contacts.{k}.{f}");
    let (node, gap_pos, gap_neg) = if k == 0 {
        (cfg.contact.node, cfg.contact.gap1, cfg.contact.gap2)
    } else {
        let node = s
            .node
            .ok_or_else(|| invalid(&key("node"), "unset", format!("a beam node in 0..={nodes}")))?;
        (
            node,
            s.gap_pos.unwrap_or(Some(1.0)),
            s.gap_neg.unwrap_or(Some(1.0)),
        )
    };
    if !sdof && node > nodes {
        return Err(invalid(
            &if k == 0 {
                "contact.node".into()
            } else {
                key("node")
            },
            node,
            format!("a node in 0..={nodes} (beam.elements = {nodes})"),
        ));
    }
    let dof = if sdof { 0 } else { 2 * node };
    if others.iter().any(|o| o.dof == dof) {
        return Err(invalid(&key("node"), node, "a node no other site uses"));
    }
    if gap_pos.is_none() && gap_neg.is_none() {
        let name = if k == 0 {
            "contact.gap1".into()
        } else {
            key("gap_pos")
        };
        return Err(invalid(
            &name,
            "none (and the other face's gap none)",
            "at least one face per site (a number for gap_pos or gap_neg)",
        ));
    }
    let kp = face_stiffness(cfg, s.stiffness_pos.or(s.stiffness), cfg.sdof.w2_1, sc);
    let kn = face_stiffness(cfg, s.stiffness_neg.or(s.stiffness), cfg.sdof.w2_2, sc);
    let face = |g: Gap, (kf, c_default): (f64, f64), d: Option<f64>| {
        g.map(|gap| Face {
            gap,
            stiffness: kf,
            damping: match d {
                Some(c) if cfg.model == ModelKind::Sdof => c,
                Some(c) => c / (sc.mref * sc.omega0),
                None => c_default,
            },
        })
    };
    Ok(Site {
        dof,
        pos: face(gap_pos, kp, s.dashpot_pos),
        neg: face(gap_neg, kn, s.dashpot_neg),
    })
}

/// A face's dimensionless stiffness and its default dashpot. The beam's `k / (m omega0^2)` from
/// N/m (default `contact.stiffness`) and, with `contact.damping`, the dashpot `c_k k / (m
/// omega0)` (`c_k k` in N s/m: the Rayleigh stiffness-proportional damper of the spring); the
/// s.d.o.f.'s `w^2 - 1` from the ratio (default `sdof.w2_i`, then `sdof.w2`) and `2 zeta k`.
/// Without `contact.damping` the default dashpot is 0. The values were range-checked by
/// [`ModelConfig::validate`].
fn face_stiffness(
    cfg: &ModelConfig,
    given: Option<f64>,
    w2_side: Option<f64>,
    sc: &Scale,
) -> (f64, f64) {
    let on = cfg.contact.damping;
    if cfg.model == ModelKind::Sdof {
        let k = given.or(w2_side).unwrap_or(cfg.sdof.w2) - 1.0;
        return (k, if on { 2.0 * cfg.sdof.zeta * k } else { 0.0 });
    }
    let k_n = given.unwrap_or(cfg.contact.stiffness);
    let c = if on {
        cfg.beam.c_k * k_n / (sc.mref * sc.omega0)
    } else {
        0.0
    };
    (k_n / (sc.mref * sc.omega0 * sc.omega0), c)
}

/// Add the extra loads and the base excitation of `cfg` to `sys`.
fn attach_loads(cfg: &ModelConfig, sys: &mut System, sc: &Scale) -> Result<(), ModelError> {
    let sdof = cfg.model == ModelKind::Sdof;
    let nodes = cfg.beam.elements;
    for (i, l) in cfg.loads.iter().enumerate() {
        let k = i + 1;
        let key = |f: &str| format!("loads.{k}.{f}");
        let (c, s) = (l.amplitude * l.phase.cos(), l.amplitude * l.phase.sin());
        if sdof {
            sys.force[0] += c;
            sys.force_sin[0] += s;
            continue;
        }
        if l.node.is_none() && l.position_m.is_none() {
            return Err(invalid(&key("node"), "unset", "a node or a position_m"));
        }
        let f = ForceConfig {
            amplitude: 1.0,
            node: l.node,
            position_m: l.position_m,
        };
        let v = beam::load_vector(&cfg.beam, &f).map_err(|_| {
            invalid(
                &key("node"),
                l.node.map_or_else(
                    || format!("position_m {:?}", l.position_m),
                    |n| n.to_string(),
                ),
                format!(
                    "a node in 0..={nodes} or a position in [0, {}] m",
                    cfg.beam.length
                ),
            )
        })?;
        let scale = 1.0 / (sc.mref * sc.omega0 * sc.omega0 * cfg.contact.gap_m);
        for d in 0..v.len() {
            sys.force[d] += c * v[d] * scale;
            sys.force_sin[d] += s * v[d] * scale;
        }
    }
    let a = cfg.base.amplitude;
    if a != 0.0 {
        let n = sys.ndof();
        let r = DVector::from_fn(n, |i, _| if sdof || i % 2 == 0 { 1.0 } else { 0.0 });
        sys.base = &sys.mass * r * a;
    }
    Ok(())
}
