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
//! `true` or `false`.

use super::config::{ModelConfig, ModelKind, Omega0};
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
    /// No value (`force.node` or `force.position_m` = `null`).
    Unset,
}

impl std::fmt::Display for ModelKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ModelKey {
    type Err = ModelError;

    /// The key of a dotted name (`contact.gap1`).
    ///
    /// # Errors
    /// [`ModelError::UnknownKey`] for any other text (`beam`, `no.such.key`).
    fn from_str(s: &str) -> Result<ModelKey, ModelError> {
        ModelKey::ALL
            .iter()
            .copied()
            .find(|k| k.name() == s)
            .ok_or_else(|| ModelError::UnknownKey { key: s.into() })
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

    /// The names of [`ModelKey::ALL`], in that order.
    pub fn names() -> Vec<&'static str> {
        ModelKey::ALL.iter().map(|k| k.name()).collect()
    }

    /// The dotted scene key (`contact.gap1`).
    pub fn name(self) -> &'static str {
        use ModelKey as K;
        match self {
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
        }
    }

    /// The kind of value the key holds.
    pub fn kind(self) -> ValueKind {
        use ModelKey as K;
        match self {
            K::BeamElements | K::ContactNode => ValueKind::Count,
            K::ForceNode => ValueKind::OptionalCount,
            K::ForcePositionM => ValueKind::OptionalNumber,
            K::ContactDamping => ValueKind::Switch,
            K::Model => ValueKind::Model,
            K::BeamOmega0 => ValueKind::Omega0,
            _ => ValueKind::Number,
        }
    }

    /// The `f64` field of a [`ValueKind::Number`] key.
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
            K::ContactGap1 => &mut cfg.contact.gap1,
            K::ContactGap2 => &mut cfg.contact.gap2,
            K::ContactGapM => &mut cfg.contact.gap_m,
            K::ContactStiffness => &mut cfg.contact.stiffness,
            K::ForceAmplitude => &mut cfg.force.amplitude,
            K::SdofBeta => &mut cfg.sdof.beta,
            K::SdofW2 => &mut cfg.sdof.w2,
            K::SdofZeta => &mut cfg.sdof.zeta,
            _ => return None,
        })
    }

    /// The value of this key in `cfg`.
    pub fn get(self, cfg: &ModelConfig) -> KeyValue {
        use ModelKey as K;
        match self {
            K::BeamElements => KeyValue::Count(cfg.beam.elements),
            K::ContactNode => KeyValue::Count(cfg.contact.node),
            K::ForceNode => cfg.force.node.map_or(KeyValue::Unset, KeyValue::Count),
            K::ForcePositionM => cfg
                .force
                .position_m
                .map_or(KeyValue::Unset, KeyValue::Number),
            K::ContactDamping => KeyValue::Switch(cfg.contact.damping),
            K::Model => KeyValue::Model(cfg.model),
            K::BeamOmega0 => KeyValue::Omega0(cfg.beam.omega0),
            _ => {
                let mut c = *cfg;
                KeyValue::Number(self.real_mut(&mut c).map_or(f64::NAN, |x| *x))
            }
        }
    }

    /// The value of this key in `cfg` as a number: the real keys, `beam.omega0` in rad/s, a
    /// set `force.position_m`, and the counts; `None` otherwise.
    pub fn get_f64(self, cfg: &ModelConfig) -> Option<f64> {
        match self.get(cfg) {
            KeyValue::Number(x) | KeyValue::Omega0(Omega0::RadPerS(x)) => Some(x),
            KeyValue::Count(n) => Some(n as f64),
            _ => None,
        }
    }

    /// Write `value` to this key of `cfg`, without validating (see [`ModelConfig::validate`]).
    /// Setting `force.node` to a node clears `force.position_m` and vice versa; setting either
    /// to [`KeyValue::Unset`] leaves the other as it is. `beam.omega0` takes a
    /// [`KeyValue::Omega0`] or a number in rad/s.
    ///
    /// # Errors
    /// [`ModelError::WrongType`] if `value` is not of the key's [`ValueKind`].
    pub fn set(self, cfg: &mut ModelConfig, value: KeyValue) -> Result<(), ModelError> {
        use KeyValue as V;
        use ModelKey as K;
        match (self, value) {
            (K::BeamElements, V::Count(n)) => cfg.beam.elements = n,
            (K::ContactNode, V::Count(n)) => cfg.contact.node = n,
            (K::ForceNode, V::Count(n)) => cfg.force.place_at_node(n),
            (K::ForceNode, V::Unset) => cfg.force.node = None,
            (K::ForcePositionM, V::Number(p)) => cfg.force.place_at(p),
            (K::ForcePositionM, V::Unset) => cfg.force.position_m = None,
            (K::ContactDamping, V::Switch(b)) => cfg.contact.damping = b,
            (K::Model, V::Model(m)) => cfg.model = m,
            (K::BeamOmega0, V::Omega0(o)) => cfg.beam.omega0 = o,
            (K::BeamOmega0, V::Number(w)) => cfg.beam.omega0 = Omega0::RadPerS(w),
            (k, V::Number(x)) if k.kind() == ValueKind::Number => {
                if let Some(f) = k.real_mut(cfg) {
                    *f = x;
                }
            }
            (key, value) => {
                return Err(ModelError::WrongType {
                    key,
                    value,
                    expected: key.kind(),
                })
            }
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
            ValueKind::Number | ValueKind::OptionalNumber | ValueKind::Omega0 => {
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
        invalid(self.name(), x, allowed)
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
        if self == ModelKey::ContactDamping {
            // A switch: exactly `true` or `false`, nothing JSON would coerce.
            return match raw {
                "true" => Ok(KeyValue::Switch(true)),
                "false" => Ok(KeyValue::Switch(false)),
                _ => Err(invalid(self.name(), raw, "true or false")),
            };
        }
        let json: Value = match serde_json::from_str(raw) {
            Ok(v) => v,
            Err(_) => match (raw.parse::<f64>(), self == ModelKey::Model) {
                // Parses as a number but is not JSON: NaN or an infinity.
                (Ok(x), false) if !x.is_finite() => return Err(self.not_json_number(cfg, x)),
                // Any other spelling Rust's `f64` / `usize` parsing accepts (`+1.2`, `.5`, `1.`,
                // `01.5`, `04`) is that number (issue 18: they were refused with the parsed value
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
        self.value_from_json(json)
            .map_err(|e| invalid(self.name(), raw, format!("a value of the right type ({e})")))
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
        })
    }
}
