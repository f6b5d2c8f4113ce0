//! The configuration of the sites beyond the `contact` shorthand, of the extra harmonic loads
//! and of the base excitation ([`SiteConfig`], [`LoadConfig`], [`BaseConfig`], fields of
//! [`super::ModelConfig`]): plain data and its serde, imported by the configuration and by its
//! assembly into the [`super::System`]'s sites and loads (`build.rs`, `attach_supports`). Keys,
//! units and ranges: `docs/scenes.md` ("Supports"); choices: `docs/supports.md`.
//!
//! Site 0 is the `contact` shorthand (`contact.node`, `contact.gap1`, `contact.gap2`,
//! `contact.stiffness`), refined by `contacts.0.*` (per-face stiffness and dashpots; its node
//! and gaps are the shorthand's own, [`super::ModelConfig::normalize`]). Without any entry the
//! model is the paper's one-site rod, operation for operation.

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
    /// A constant (static) load at the same place (`loads.K.static`): N for the beam, `beta`
    /// units for the s.d.o.f., in `[-6e6, 6e6]`; default 0 (`super::rod`).
    #[serde(rename = "static", skip_serializing_if = "is_zero")]
    pub static_n: f64,
}

/// Whether `x` is zero (a static load left out of the serialized model).
fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// The base excitation: the supports move by `amplitude cos(omega tau)` (`base.amplitude`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BaseConfig {
    /// Amplitude `a` in units of X0, in `[-1e6, 1e6]` (default 0: no base excitation).
    pub amplitude: f64,
    /// `base.fixed_stops`: the stops (every site's faces) stay fixed in space while the base
    /// (the rod's ends and spring supports) moves; the model is then stated in absolute
    /// coordinates (docs/supports.md, "Stops fixed in space"). Default `false`: the stops move
    /// with the base and displacements are relative to it. Left out of the serialized model
    /// when false.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub fixed_stops: bool,
}

impl BaseConfig {
    /// No base excitation and no key set (left out of the serialized model).
    pub fn is_none(&self) -> bool {
        self.amplitude == 0.0 && !self.fixed_stops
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
