//! Model keys: every value of a [`ModelConfig`] a scene, `--set KEY=VALUE` or a continuation
//! parameter can name (`beam.elements`, `contact.gap1`, `sdof.beta`, `force.node`, ...), parsed
//! once into a [`ModelKey`] and then read and written without strings:
//!
//! ```
//! use vibroimpact::model::{KeyValue, ModelConfig, ModelKey};
//!
//! let key: ModelKey = "contact.gap1".parse().unwrap();
//! let mut cfg = ModelConfig::default();
//! key.set(&mut cfg, KeyValue::Number(1.5)).unwrap();
//! assert_eq!(key.get(&cfg), KeyValue::Number(1.5));
//! assert_eq!(key.get_f64(&cfg), Some(1.5));
//! // The allowed range comes from the validation rule (model/validate.rs).
//! assert!(key.rule(&cfg).unwrap().interval().contains(1e6));
//! ```
//!
//! The text form of a value (`--set`) is read by [`ModelKey::parse_value`]: JSON (`8`, `0.5`,
//! `null`, `"sdof"`) or a bare string when it is not JSON (`model=sdof`); a switch takes exactly
//! `true` or `false`; a gap also `none`.
//!
//! Besides the leaves of the paper's model ([`ModelKey::ALL`]) there are the keys of the
//! supports model: `base.amplitude`, `base.fixed_stops`, `sdof.w2_1`, `sdof.w2_2`
//! ([`ModelKey::SUPPORTS`]) and the
//! indexed `contacts.K.<field>` ([`SiteField`]) and `loads.K.<field>` ([`LoadField`], K >= 1);
//! and the keys of the full-length rod ([`ModelKey::ROD`]): `beam.end0`, `beam.end1`,
//! `gravity` and the indexed `supports.K.<field>` ([`SupportField`], K from 0).
//! `contacts.0.node`, `contacts.0.gap_pos` and `contacts.0.gap_neg` name the same values as
//! `contact.node`, `contact.gap1` and `contact.gap2` (site 0 is the shorthand's); a message
//! names the key as it was given.

use super::config::{ModelConfig, ModelKind, Omega0};
pub use super::key_fields::{LoadField, SiteField, SupportField};
use super::rod::{End, SpringConfig};
use super::supports::MAX_SITES;
use super::supports_config::{LoadConfig, SiteConfig};
use super::{invalid, ModelError};
use serde_json::Value;

/// One value of a [`ModelConfig`], by its scene key. [`ModelKey::ALL`] lists them in the
/// order of [`ModelKey::names`] (sorted by key, the order of the serialized model).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ModelKey {
    /// `beam.area`: cross-section area A in m^2.
    BeamArea,
    /// `beam.c_k`: stiffness-proportional Rayleigh damping c_k in s.
    BeamCK,
    /// `beam.c_m`: mass-proportional Rayleigh damping c_m in 1/s.
    BeamCM,
    /// `beam.density`: rho in kg/m^3.
    BeamDensity,
    /// `beam.elements`: number of cubic Hermite elements.
    BeamElements,
    /// `beam.flexural_rigidity`: EI in N m^2.
    BeamFlexuralRigidity,
    /// `beam.k1_equivalent`: the Appendix A stiffness k1 in N/m.
    BeamK1Equivalent,
    /// `beam.k_rot`: torsion support spring in N m/rad.
    BeamKRot,
    /// `beam.k_tra`: lateral support spring in N/m.
    BeamKTra,
    /// `beam.length`: L in m.
    BeamLength,
    /// `beam.omega0`: the time scale, a number in rad/s or a named definition ([`Omega0`]).
    BeamOmega0,
    /// `contact.damping`: the contact dashpot switch.
    ContactDamping,
    /// `contact.gap1`: gap of site 1 in units of X0.
    ContactGap1,
    /// `contact.gap2`: gap of site 2 in units of X0.
    ContactGap2,
    /// `contact.gap_m`: the gap X0 in m.
    ContactGapM,
    /// `contact.node`: the beam node carrying the contact.
    ContactNode,
    /// `contact.stiffness`: k_c in N/m.
    ContactStiffness,
    /// `force.amplitude`: F in N.
    ForceAmplitude,
    /// `force.node`: the node the force acts on, or unset.
    ForceNode,
    /// `force.position_m`: the force position in m, or unset.
    ForcePositionM,
    /// `model`: `beam` or `sdof`.
    Model,
    /// `sdof.beta`: force amplitude of eq. (A.1).
    SdofBeta,
    /// `sdof.w2`: contact stiffness ratio w^2.
    SdofW2,
    /// `sdof.zeta`: damping ratio.
    SdofZeta,
    /// `base.amplitude`: base excitation amplitude in units of X0.
    BaseAmplitude,
    /// `base.fixed_stops`: the stops fixed in space under base excitation (a switch).
    BaseFixedStops,
    /// `sdof.w2_1`: the s.d.o.f.'s positive-face stiffness ratio.
    SdofW2Pos,
    /// `sdof.w2_2`: the s.d.o.f.'s negative-face stiffness ratio.
    SdofW2Neg,
    /// `contacts.K.<field>`: a value of site K (from 0).
    Site(u8, SiteField),
    /// `loads.K.<field>`: a value of extra load K (from 1; load 0 is `force` / `sdof.beta`).
    Load(u8, LoadField),
    /// `beam.end0`: the condition at node 0 ([`End`]).
    BeamEnd0,
    /// `beam.end1`: the condition at the last node ([`End`]).
    BeamEnd1,
    /// `gravity`: m/s^2 along the deflection axis.
    Gravity,
    /// `supports.K.<field>`: a value of spring support K (from 0).
    Support(u8, SupportField),
    /// `reduction.modes`: the fixed-interface modes of the Craig-Bampton reduction (0: the
    /// full model).
    ReductionModes,
    /// `reduction.tolerance`: the modes chosen instead, for this relative eigenfrequency error.
    ReductionTolerance,
    /// `reduction.band`: the frequency range (dimensionless omega) of `reduction.tolerance`.
    ReductionBand,
    /// `reduction.residuals`: the residual shapes appended to the modes (a switch).
    ReductionResiduals,
}

/// The kind of value a [`ModelKey`] holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ValueKind {
    /// A real number ([`KeyValue::Number`]).
    Number,
    /// A count ([`KeyValue::Count`]).
    Count,
    /// A count or unset (`force.node`).
    OptionalCount,
    /// A real number or unset (`force.position_m`).
    OptionalNumber,
    /// A switch ([`KeyValue::Switch`]).
    Switch,
    /// The model kind ([`KeyValue::Model`]).
    Model,
    /// An [`Omega0`] definition ([`KeyValue::Omega0`]; a number sets rad/s).
    Omega0,
    /// A gap: a real number, or [`KeyValue::Unset`] for none (no stop on that side).
    Gap,
    /// An end condition ([`KeyValue::End`]).
    End,
}

/// A value read from or written to a [`ModelConfig`] by a [`ModelKey`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum KeyValue {
    /// A real number (also `beam.omega0` in rad/s and a set `force.position_m`).
    Number(f64),
    /// A count (`beam.elements`, `contact.node`, a set `force.node`).
    Count(usize),
    /// A switch (`contact.damping`).
    Switch(bool),
    /// The model kind (`model`).
    Model(ModelKind),
    /// The omega0 definition (`beam.omega0`).
    Omega0(Omega0),
    /// No value (`force.node` or `force.position_m` = `null`; a gap of `none`).
    Unset,
    /// An end condition (`beam.end0`, `beam.end1`).
    End(End),
}

impl std::fmt::Display for ModelKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

impl std::str::FromStr for ModelKey {
    type Err = ModelError;

    /// The key of a dotted name (`contact.gap1`, `contacts.1.node`, `loads.1.phase`).
    ///
    /// # Errors
    /// [`ModelError::UnknownKey`] for any other text (`beam`, `no.such.key`);
    /// [`ModelError::InvalidParameter`] for an indexed key with a bad index or field
    /// (`contacts.99.node`, `loads.0.amplitude`, `contacts.1.nodes`).
    fn from_str(s: &str) -> Result<ModelKey, ModelError> {
        if let Some(k) = ModelKey::ALL
            .iter()
            .chain(ModelKey::SUPPORTS.iter())
            .chain(ModelKey::ROD.iter())
            .copied()
            .find(|k| k.name() == s)
        {
            return Ok(k);
        }
        let mut parts = s.splitn(3, '.');
        let (list, idx, field) = (parts.next(), parts.next(), parts.next());
        let (list, max) = match list {
            Some("contacts") => ("contacts", MAX_SITES - 1),
            Some("loads") => ("loads", 255),
            Some("supports") => ("supports", 255),
            _ => return Err(ModelError::UnknownKey { key: s.into() }),
        };
        let Some(k) = idx.and_then(|k| k.parse::<usize>().ok()) else {
            return Err(invalid(
                s,
                idx.unwrap_or(""),
                "contacts.K.<field>, loads.K.<field> or supports.K.<field> with K = 0, 1, ...",
            ));
        };
        let field = field.unwrap_or("");
        if list == "supports" {
            if k > max {
                return Err(invalid(s, k, format!("a support index in 0..={max}")));
            }
            return SupportField::ALL
                .into_iter()
                .find(|f| f.name() == field)
                .map(|f| ModelKey::Support(k as u8, f))
                .ok_or_else(|| {
                    let names: Vec<_> = SupportField::ALL.iter().map(|f| f.name()).collect();
                    invalid(s, field, format!("a support field: {}", names.join(", ")))
                });
        }
        if list == "contacts" {
            if k > max {
                return Err(invalid(
                    s,
                    k,
                    format!("a site index in 0..={max} (at most {MAX_SITES} sites)"),
                ));
            }
            return SiteField::ALL
                .into_iter()
                .find(|f| f.name() == field)
                .map(|f| ModelKey::Site(k as u8, f))
                .ok_or_else(|| {
                    let names: Vec<_> = SiteField::ALL.iter().map(|f| f.name()).collect();
                    invalid(s, field, format!("a site field: {}", names.join(", ")))
                });
        }
        if k == 0 || k > max {
            return Err(invalid(
                s,
                k,
                format!("loads.K with K in 1..={max} (load 0 is force.* / sdof.beta)"),
            ));
        }
        LoadField::ALL
            .into_iter()
            .find(|f| f.name() == field)
            .map(|f| ModelKey::Load(k as u8, f))
            .ok_or_else(|| {
                let names: Vec<_> = LoadField::ALL.iter().map(|f| f.name()).collect();
                invalid(s, field, format!("a load field: {}", names.join(", ")))
            })
    }
}

impl ModelKey {
    /// Every key, sorted by name.
    pub const ALL: [ModelKey; 24] = {
        use ModelKey as K;
        [
            K::BeamArea,
            K::BeamCK,
            K::BeamCM,
            K::BeamDensity,
            K::BeamElements,
            K::BeamFlexuralRigidity,
            K::BeamK1Equivalent,
            K::BeamKRot,
            K::BeamKTra,
            K::BeamLength,
            K::BeamOmega0,
            K::ContactDamping,
            K::ContactGap1,
            K::ContactGap2,
            K::ContactGapM,
            K::ContactNode,
            K::ContactStiffness,
            K::ForceAmplitude,
            K::ForceNode,
            K::ForcePositionM,
            K::Model,
            K::SdofBeta,
            K::SdofW2,
            K::SdofZeta,
        ]
    };

    /// The keys of the supports model that are not indexed.
    pub const SUPPORTS: [ModelKey; 4] = [
        ModelKey::BaseAmplitude,
        ModelKey::BaseFixedStops,
        ModelKey::SdofW2Pos,
        ModelKey::SdofW2Neg,
    ];

    /// The keys of the full-length rod that are not indexed (`beam.end0`, `beam.end1`,
    /// `gravity`, `reduction.modes`, `reduction.tolerance`, `reduction.band`,
    /// `reduction.residuals`;
    /// `docs/supports.md`, "Ends, springs and constant loads", "Modal reduction").
    pub const ROD: [ModelKey; 7] = [
        ModelKey::BeamEnd0,
        ModelKey::BeamEnd1,
        ModelKey::Gravity,
        ModelKey::ReductionModes,
        ModelKey::ReductionTolerance,
        ModelKey::ReductionBand,
        ModelKey::ReductionResiduals,
    ];

    /// The names of [`ModelKey::ALL`], in that order.
    pub fn names() -> Vec<String> {
        ModelKey::ALL.iter().map(|k| k.name()).collect()
    }

    /// Every key a model takes, as a message lists them: the names of [`ModelKey::ALL`] and
    /// [`ModelKey::SUPPORTS`] and [`ModelKey::ROD`], then the indexed patterns
    /// `contacts.K.<field>`, `loads.K.<field>` and `supports.K.<field>`.
    pub fn all_names() -> Vec<String> {
        let mut v = ModelKey::names();
        v.extend(ModelKey::SUPPORTS.iter().map(|k| k.name()));
        v.extend(ModelKey::ROD.iter().map(|k| k.name()));
        v.extend(
            SiteField::ALL
                .iter()
                .map(|f| format!("contacts.K.{}", f.name())),
        );
        v.extend(
            LoadField::ALL
                .iter()
                .map(|f| format!("loads.K.{}", f.name())),
        );
        v.extend(
            SupportField::ALL
                .iter()
                .map(|f| format!("supports.K.{}", f.name())),
        );
        v
    }

    /// The dotted scene key (`contact.gap1`, `contacts.1.gap_pos`).
    pub fn name(self) -> String {
        use ModelKey as K;
        match self {
            K::Site(k, f) => return format!("contacts.{k}.{}", f.name()),
            K::Load(k, f) => return format!("loads.{k}.{}", f.name()),
            K::Support(k, f) => return format!("supports.{k}.{}", f.name()),
            _ => {}
        }
        let s: &'static str = match self {
            K::BeamArea => "beam.area",
            K::BeamCK => "beam.c_k",
            K::BeamCM => "beam.c_m",
            K::BeamDensity => "beam.density",
            K::BeamElements => "beam.elements",
            K::BeamFlexuralRigidity => "beam.flexural_rigidity",
            K::BeamK1Equivalent => "beam.k1_equivalent",
            K::BeamKRot => "beam.k_rot",
            K::BeamKTra => "beam.k_tra",
            K::BeamLength => "beam.length",
            K::BeamOmega0 => "beam.omega0",
            K::ContactDamping => "contact.damping",
            K::ContactGap1 => "contact.gap1",
            K::ContactGap2 => "contact.gap2",
            K::ContactGapM => "contact.gap_m",
            K::ContactNode => "contact.node",
            K::ContactStiffness => "contact.stiffness",
            K::ForceAmplitude => "force.amplitude",
            K::ForceNode => "force.node",
            K::ForcePositionM => "force.position_m",
            K::Model => "model",
            K::SdofBeta => "sdof.beta",
            K::SdofW2 => "sdof.w2",
            K::SdofZeta => "sdof.zeta",
            K::BaseAmplitude => "base.amplitude",
            K::BaseFixedStops => "base.fixed_stops",
            K::SdofW2Pos => "sdof.w2_1",
            K::SdofW2Neg => "sdof.w2_2",
            K::BeamEnd0 => "beam.end0",
            K::BeamEnd1 => "beam.end1",
            K::Gravity => "gravity",
            K::ReductionModes => "reduction.modes",
            K::ReductionTolerance => "reduction.tolerance",
            K::ReductionBand => "reduction.band",
            K::ReductionResiduals => "reduction.residuals",
            K::Site(..) | K::Load(..) | K::Support(..) => unreachable!("named above"),
        };
        s.to_string()
    }

    /// The kind of value the key holds.
    pub fn kind(self) -> ValueKind {
        use ModelKey as K;
        match self {
            K::BeamElements | K::ContactNode | K::Site(0, SiteField::Node) | K::ReductionModes => {
                ValueKind::Count
            }
            K::ForceNode
            | K::Site(_, SiteField::Node)
            | K::Load(_, LoadField::Node)
            | K::Support(_, SupportField::Node) => ValueKind::OptionalCount,
            K::BeamEnd0 | K::BeamEnd1 => ValueKind::End,
            K::ForcePositionM | K::Load(_, LoadField::PositionM) => ValueKind::OptionalNumber,
            K::ContactGap1 | K::ContactGap2 => ValueKind::Gap,
            K::Site(_, SiteField::GapPos | SiteField::GapNeg) => ValueKind::Gap,
            K::SdofW2Pos | K::SdofW2Neg => ValueKind::OptionalNumber,
            K::ReductionTolerance | K::ReductionBand => ValueKind::OptionalNumber,
            K::Site(..) => ValueKind::OptionalNumber,
            K::ContactDamping | K::BaseFixedStops | K::ReductionResiduals => ValueKind::Switch,
            K::Model => ValueKind::Model,
            K::BeamOmega0 => ValueKind::Omega0,
            _ => ValueKind::Number,
        }
    }

    /// The `f64` field of a [`ValueKind::Number`] key of the paper's model.
    fn real_mut(self, cfg: &mut ModelConfig) -> Option<&mut f64> {
        use ModelKey as K;
        Some(match self {
            K::BeamArea => &mut cfg.beam.area,
            K::BeamCK => &mut cfg.beam.c_k,
            K::BeamCM => &mut cfg.beam.c_m,
            K::BeamDensity => &mut cfg.beam.density,
            K::BeamFlexuralRigidity => &mut cfg.beam.flexural_rigidity,
            K::BeamK1Equivalent => &mut cfg.beam.k1_equivalent,
            K::BeamKRot => &mut cfg.beam.k_rot,
            K::BeamKTra => &mut cfg.beam.k_tra,
            K::BeamLength => &mut cfg.beam.length,
            K::ContactGapM => &mut cfg.contact.gap_m,
            K::ContactStiffness => &mut cfg.contact.stiffness,
            K::ForceAmplitude => &mut cfg.force.amplitude,
            K::SdofBeta => &mut cfg.sdof.beta,
            K::SdofW2 => &mut cfg.sdof.w2,
            K::SdofZeta => &mut cfg.sdof.zeta,
            K::BaseAmplitude => &mut cfg.base.amplitude,
            K::Gravity => &mut cfg.gravity,
            _ => return None,
        })
    }

    /// The value of this key in `cfg`. A site's or load's field that is not set reads as its
    /// default where it has one (a gap of site K >= 1: 1), else [`KeyValue::Unset`].
    pub fn get(self, cfg: &ModelConfig) -> KeyValue {
        use ModelKey as K;
        let gap = |g: Option<f64>| g.map_or(KeyValue::Unset, KeyValue::Number);
        let opt = |x: Option<f64>| x.map_or(KeyValue::Unset, KeyValue::Number);
        match self {
            K::BeamElements => KeyValue::Count(cfg.beam.elements),
            K::ReductionModes => KeyValue::Count(cfg.reduction.modes),
            K::ReductionTolerance => opt(cfg.reduction.tolerance),
            K::ReductionBand => opt(cfg.reduction.band),
            K::ReductionResiduals => KeyValue::Switch(cfg.reduction.residuals),
            K::ContactNode | K::Site(0, SiteField::Node) => KeyValue::Count(cfg.contact.node),
            K::ForceNode => cfg.force.node.map_or(KeyValue::Unset, KeyValue::Count),
            K::ForcePositionM => cfg
                .force
                .position_m
                .map_or(KeyValue::Unset, KeyValue::Number),
            K::ContactDamping => KeyValue::Switch(cfg.contact.damping),
            K::BaseFixedStops => KeyValue::Switch(cfg.base.fixed_stops),
            K::Model => KeyValue::Model(cfg.model),
            K::BeamOmega0 => KeyValue::Omega0(cfg.beam.omega0),
            K::ContactGap1 | K::Site(0, SiteField::GapPos) => gap(cfg.contact.gap1),
            K::ContactGap2 | K::Site(0, SiteField::GapNeg) => gap(cfg.contact.gap2),
            K::SdofW2Pos => opt(cfg.sdof.w2_1),
            K::SdofW2Neg => opt(cfg.sdof.w2_2),
            K::Site(k, f) => {
                let s = cfg.contacts.get(k as usize).copied().unwrap_or_default();
                match f {
                    SiteField::Node => s.node.map_or(KeyValue::Unset, KeyValue::Count),
                    SiteField::GapPos => gap(s.gap_pos.unwrap_or(Some(1.0))),
                    SiteField::GapNeg => gap(s.gap_neg.unwrap_or(Some(1.0))),
                    SiteField::Stiffness => opt(s.stiffness),
                    SiteField::StiffnessPos => opt(s.stiffness_pos),
                    SiteField::StiffnessNeg => opt(s.stiffness_neg),
                    SiteField::DashpotPos => opt(s.dashpot_pos),
                    SiteField::DashpotNeg => opt(s.dashpot_neg),
                }
            }
            K::Load(k, f) => {
                let Some(l) = cfg.loads.get(k as usize - 1) else {
                    return KeyValue::Unset;
                };
                match f {
                    LoadField::Node => l.node.map_or(KeyValue::Unset, KeyValue::Count),
                    LoadField::PositionM => opt(l.position_m),
                    LoadField::Amplitude => KeyValue::Number(l.amplitude),
                    LoadField::Phase => KeyValue::Number(l.phase),
                    LoadField::Static => KeyValue::Number(l.static_n),
                }
            }
            K::BeamEnd0 => KeyValue::End(cfg.beam.end0),
            K::BeamEnd1 => KeyValue::End(cfg.beam.end1),
            K::Support(k, f) => {
                let Some(s) = cfg.supports.get(k as usize) else {
                    return KeyValue::Unset;
                };
                match f {
                    SupportField::Node => s.node.map_or(KeyValue::Unset, KeyValue::Count),
                    SupportField::KTra => KeyValue::Number(s.k_tra),
                    SupportField::KRot => KeyValue::Number(s.k_rot),
                }
            }
            _ => {
                let mut c = ModelConfig {
                    contacts: Vec::new(),
                    loads: Vec::new(),
                    ..cfg.clone()
                };
                KeyValue::Number(self.real_mut(&mut c).map_or(f64::NAN, |x| *x))
            }
        }
    }

    /// The value of this key in `cfg` as a number: the real keys, `beam.omega0` in rad/s, a
    /// set `force.position_m`, a gap that is a number, and the counts; `None` otherwise.
    pub fn get_f64(self, cfg: &ModelConfig) -> Option<f64> {
        match self.get(cfg) {
            KeyValue::Number(x) | KeyValue::Omega0(Omega0::RadPerS(x)) => Some(x),
            KeyValue::Count(n) => Some(n as f64),
            _ => None,
        }
    }

    /// The site entry `k` of `cfg.contacts`, appended when `k` is the next site (entry 0 is
    /// created as the shorthand's refinement).
    fn site_mut(self, cfg: &mut ModelConfig, k: usize) -> Result<&mut SiteConfig, ModelError> {
        let count = cfg.site_count();
        if k > count {
            return Err(invalid(
                &self.name(),
                k,
                format!(
                    "a site index in 0..={} (sites are numbered from 0 without holes, at most {MAX_SITES})",
                    count.min(MAX_SITES - 1)
                ),
            ));
        }
        while cfg.contacts.len() <= k {
            cfg.contacts.push(SiteConfig::default());
        }
        Ok(&mut cfg.contacts[k])
    }

    /// The load entry `k` (from 1) of `cfg.loads`, appended when `k` is the next load.
    fn load_mut(self, cfg: &mut ModelConfig, k: usize) -> Result<&mut LoadConfig, ModelError> {
        let next = cfg.loads.len() + 1;
        if k > next {
            return Err(invalid(
                &self.name(),
                k,
                format!("a load index in 1..={next} (numbered without holes)"),
            ));
        }
        if k == next {
            cfg.loads.push(LoadConfig::default());
        }
        Ok(&mut cfg.loads[k - 1])
    }

    /// The spring support entry `k` (from 0) of `cfg.supports`, appended when `k` is the next
    /// one.
    fn support_mut(self, cfg: &mut ModelConfig, k: usize) -> Result<&mut SpringConfig, ModelError> {
        let next = cfg.supports.len();
        if k > next {
            return Err(invalid(
                &self.name(),
                k,
                format!("a support index in 0..={next} (numbered from 0 without holes)"),
            ));
        }
        if k == next {
            cfg.supports.push(SpringConfig::default());
        }
        Ok(&mut cfg.supports[k])
    }

    /// Write `value` to this key of `cfg`, without validating (see [`ModelConfig::validate`]).
    /// Setting `force.node` to a node clears `force.position_m` and vice versa (likewise a
    /// load's `node` and `position_m`); setting either to [`KeyValue::Unset`] leaves the other as
    /// it is. `beam.omega0` takes a [`KeyValue::Omega0`] or a number in rad/s. A gap takes a
    /// number or [`KeyValue::Unset`] (none). A site's or load's field with the index of the next
    /// site (load) appends it.
    ///
    /// # Errors
    /// [`ModelError::WrongType`] if `value` is not of the key's [`ValueKind`];
    /// [`ModelError::InvalidParameter`] for a site or load index past the next one.
    pub fn set(self, cfg: &mut ModelConfig, value: KeyValue) -> Result<(), ModelError> {
        use KeyValue as V;
        use ModelKey as K;
        let wrong = |key: ModelKey, value: KeyValue| ModelError::WrongType {
            key,
            value,
            expected: key.kind(),
        };
        let gap = |v: KeyValue| match v {
            V::Number(x) => Ok(Some(x)),
            V::Unset => Ok(None),
            other => Err(wrong(self, other)),
        };
        let opt = |v: KeyValue| match v {
            V::Number(x) => Ok(Some(x)),
            V::Unset => Ok(None),
            other => Err(wrong(self, other)),
        };
        match (self, value) {
            (K::BeamElements, V::Count(n)) => cfg.beam.elements = n,
            (K::ReductionModes, V::Count(n)) => cfg.reduction.modes = n,
            (K::ReductionTolerance, v) => cfg.reduction.tolerance = opt(v)?,
            (K::ReductionBand, v) => cfg.reduction.band = opt(v)?,
            (K::ReductionResiduals, V::Switch(b)) => cfg.reduction.residuals = b,
            (K::Site(0, SiteField::Node), V::Count(n))
                if cfg.model == ModelKind::Sdof && n != 0 =>
            {
                return Err(invalid(&self.name(), n, "0 (the s.d.o.f. mass)"));
            }
            (K::ContactNode | K::Site(0, SiteField::Node), V::Count(n)) => cfg.contact.node = n,
            (K::ForceNode, V::Count(n)) => cfg.force.place_at_node(n),
            (K::ForceNode, V::Unset) => cfg.force.node = None,
            (K::ForcePositionM, V::Number(p)) => cfg.force.place_at(p),
            (K::ForcePositionM, V::Unset) => cfg.force.position_m = None,
            (K::ContactDamping, V::Switch(b)) => cfg.contact.damping = b,
            (K::BaseFixedStops, V::Switch(b)) => cfg.base.fixed_stops = b,
            (K::Model, V::Model(m)) => cfg.model = m,
            (K::BeamOmega0, V::Omega0(o)) => cfg.beam.omega0 = o,
            (K::BeamOmega0, V::Number(w)) => cfg.beam.omega0 = Omega0::RadPerS(w),
            (K::ContactGap1 | K::Site(0, SiteField::GapPos), v) => cfg.contact.gap1 = gap(v)?,
            (K::ContactGap2 | K::Site(0, SiteField::GapNeg), v) => cfg.contact.gap2 = gap(v)?,
            (K::SdofW2Pos, v) => cfg.sdof.w2_1 = opt(v)?,
            (K::SdofW2Neg, v) => cfg.sdof.w2_2 = opt(v)?,
            (K::Site(k, f), v) => {
                let s = self.site_mut(cfg, k as usize)?;
                match (f, v) {
                    (SiteField::Node, V::Count(n)) => s.node = Some(n),
                    (SiteField::Node, V::Unset) => s.node = None,
                    (SiteField::GapPos, v) => s.gap_pos = Some(gap(v)?),
                    (SiteField::GapNeg, v) => s.gap_neg = Some(gap(v)?),
                    (SiteField::Stiffness, v) => s.stiffness = opt(v)?,
                    (SiteField::StiffnessPos, v) => s.stiffness_pos = opt(v)?,
                    (SiteField::StiffnessNeg, v) => s.stiffness_neg = opt(v)?,
                    (SiteField::DashpotPos, v) => s.dashpot_pos = opt(v)?,
                    (SiteField::DashpotNeg, v) => s.dashpot_neg = opt(v)?,
                    (_, v) => return Err(wrong(self, v)),
                }
            }
            (K::Load(k, f), v) => {
                let l = self.load_mut(cfg, k as usize)?;
                match (f, v) {
                    (LoadField::Node, V::Count(n)) => {
                        l.node = Some(n);
                        l.position_m = None;
                    }
                    (LoadField::Node, V::Unset) => l.node = None,
                    (LoadField::PositionM, V::Number(p)) => {
                        l.position_m = Some(p);
                        l.node = None;
                    }
                    (LoadField::PositionM, V::Unset) => l.position_m = None,
                    (LoadField::Amplitude, V::Number(x)) => l.amplitude = x,
                    (LoadField::Phase, V::Number(x)) => l.phase = x,
                    (LoadField::Static, V::Number(x)) => l.static_n = x,
                    (_, v) => return Err(wrong(self, v)),
                }
            }
            (K::BeamEnd0, V::End(e)) => cfg.beam.end0 = e,
            (K::BeamEnd1, V::End(e)) => cfg.beam.end1 = e,
            (K::Support(k, f), v) => {
                let s = self.support_mut(cfg, k as usize)?;
                match (f, v) {
                    (SupportField::Node, V::Count(n)) => s.node = Some(n),
                    (SupportField::Node, V::Unset) => s.node = None,
                    (SupportField::KTra, V::Number(x)) => s.k_tra = x,
                    (SupportField::KRot, V::Number(x)) => s.k_rot = x,
                    (_, v) => return Err(wrong(self, v)),
                }
            }
            (k, V::Number(x)) if k.kind() == ValueKind::Number => {
                if let Some(f) = k.real_mut(cfg) {
                    *f = x;
                }
            }
            (key, value) => return Err(wrong(key, value)),
        }
        Ok(())
    }

    /// Set this key to the number `x`, as a continuation or sweep parameter does: refused
    /// when `x` is not finite (with the key's range, like `--set`). The real keys,
    /// `beam.omega0` (rad/s) and `force.position_m` take `x` as it is; the other keys take it
    /// as `--set` reads its text `{x:e}` (the counts refuse a floating-point value, the switch
    /// and `model` any number), so every key behaves as it did through `--set`.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming the key.
    pub fn set_f64(self, cfg: &mut ModelConfig, x: f64) -> Result<(), ModelError> {
        match self.kind() {
            ValueKind::Number | ValueKind::OptionalNumber | ValueKind::Omega0 | ValueKind::Gap => {
                if !x.is_finite() {
                    return Err(self.not_json_number(cfg, x));
                }
                self.set(cfg, KeyValue::Number(x))
            }
            _ => {
                let v = self.parse_value(cfg, &format!("{x:e}"))?;
                self.set(cfg, v)
            }
        }
    }

    /// The refusal of a number that is not JSON (NaN, an infinity, `+1`, `.5`): the value
    /// and the key's range from its [`rule`](ModelKey::rule) in `cfg` ("a finite number" for
    /// keys without one).
    fn not_json_number(self, cfg: &ModelConfig, x: f64) -> ModelError {
        let allowed = self
            .rule(cfg)
            .and_then(|r| r.non_finite_text())
            .unwrap_or_else(|| "a finite number".into());
        invalid(&self.name(), x, allowed)
    }

    /// Read the text of a value for this key (`--set KEY=VALUE`'s VALUE, trimmed): JSON (`8`,
    /// `0.5`, `null`, `"sdof"`), or a bare string when it is not JSON (`model=sdof`,
    /// `beam.omega0=fe_fundamental`); a switch (`contact.damping`) takes exactly `true` or
    /// `false`. `cfg` gives the range named for a number that is not JSON (`nan`, `inf`,
    /// `1e999`).
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming the key: "true or false" for a switch; the key's
    /// range for a non-JSON number ([`Rule::non_finite_text`](super::Rule::non_finite_text));
    /// "a value of the right type (serde's message)" for a value of the wrong type.
    pub fn parse_value(self, cfg: &ModelConfig, raw: &str) -> Result<KeyValue, ModelError> {
        if self.kind() == ValueKind::Switch {
            // A switch: exactly `true` or `false`, nothing JSON would coerce.
            return match raw {
                "true" => Ok(KeyValue::Switch(true)),
                "false" => Ok(KeyValue::Switch(false)),
                _ => Err(invalid(&self.name(), raw, "true or false")),
            };
        }
        if self.kind() == ValueKind::Gap && (raw == "none" || raw == "null") {
            return Ok(KeyValue::Unset);
        }
        let json: Value = match serde_json::from_str(raw) {
            Ok(v) => v,
            Err(_) => match (raw.parse::<f64>(), self == ModelKey::Model) {
                // Parses as a number but is not JSON: NaN or an infinity.
                (Ok(x), false) if !x.is_finite() => return Err(self.not_json_number(cfg, x)),
                // Any other spelling Rust's `f64` / `usize` parsing accepts (`+1.2`, `.5`, `1.`,
                // `01.5`, `04`) is that number (they were once refused with the parsed value
                // printed as if it were out of range).
                (Ok(x), false) => match (self.kind(), raw.parse::<usize>()) {
                    (ValueKind::Count | ValueKind::OptionalCount, Ok(n)) => Value::from(n),
                    _ => serde_json::Number::from_f64(x)
                        .map(Value::Number)
                        .unwrap_or_else(|| Value::String(raw.into())),
                },
                _ => Value::String(raw.into()),
            },
        };
        if self.kind() == ValueKind::End {
            return self
                .value_from_json(json)
                .map_err(|_| invalid(&self.name(), raw, End::ALLOWED));
        }
        self.value_from_json(json).map_err(|e| {
            invalid(
                &self.name(),
                raw,
                format!("a value of the right type ({e})"),
            )
        })
    }

    /// The value of a JSON value for this key, as serde reads it in a scene.
    ///
    /// # Errors
    /// serde's error for a value of the wrong type.
    pub fn value_from_json(self, v: Value) -> Result<KeyValue, serde_json::Error> {
        Ok(match self.kind() {
            ValueKind::Number => KeyValue::Number(serde_json::from_value(v)?),
            ValueKind::Count => KeyValue::Count(serde_json::from_value(v)?),
            ValueKind::OptionalCount => {
                serde_json::from_value::<Option<usize>>(v)?.map_or(KeyValue::Unset, KeyValue::Count)
            }
            ValueKind::OptionalNumber => {
                serde_json::from_value::<Option<f64>>(v)?.map_or(KeyValue::Unset, KeyValue::Number)
            }
            ValueKind::Switch => KeyValue::Switch(serde_json::from_value(v)?),
            ValueKind::Model => KeyValue::Model(serde_json::from_value(v)?),
            ValueKind::Omega0 => KeyValue::Omega0(serde_json::from_value(v)?),
            ValueKind::End => KeyValue::End(serde_json::from_value(v)?),
            ValueKind::Gap => match v {
                Value::String(s) if s == "none" => KeyValue::Unset,
                v => serde_json::from_value::<Option<f64>>(v)?
                    .map_or(KeyValue::Unset, KeyValue::Number),
            },
        })
    }
}
