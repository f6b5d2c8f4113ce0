//! The validation rules of a [`ModelConfig`]: one [`Rule`] per numeric key, the single source of
//! both [`ModelConfig::validate`] and the allowed range a key reports ([`ModelKey::rule`]).
//!
//! The rules, in the order they are checked (the first failing value is reported):
//! `contact.gap1`, `contact.gap2` (both models); for `model = sdof` then `sdof.zeta`,
//! `sdof.beta`, `sdof.w2`, `sdof.w2_1`, `sdof.w2_2`; for `model = beam` then `beam.elements`,
//! the beam's physical values, `beam.omega0` (when a number), `beam.k1_equivalent`,
//! `contact.node`, `contact.stiffness`, `contact.gap_m`, `force.amplitude`, the exclusivity of
//! `force.node` and `force.position_m`, then whichever of them is set; then (both models)
//! `base.amplitude`, every set field of every site (`contacts.K.*`) and of every extra load
//! (`loads.K.*`). Keys of the model not in use have no rule.

use super::config::{
    BeamConfig, ContactConfig, ForceConfig, ModelConfig, ModelKind, Omega0, SdofConfig,
    K1_EQUIVALENT,
};
use super::keys::{KeyValue, LoadField, ModelKey, SiteField};
use super::supports_config::GAP_MAX;
use super::{invalid, ModelError};

/// How far a physical value may lie from its Table 1 default: `SPAN^-1 .. SPAN` times it.
///
/// Six decades each way hold every rod, tube and stop the model is meant for; beyond them the
/// dimensionless matrices span more than ~20 decades and the eigendecompositions fail to converge
/// or the states overflow, which gave messages naming no input (`beam.flexural_rigidity=1e300`:
/// "stiffness matrix is not positive definite", `beam.density=1e300`: "state became non-finite
/// at tau = 1.8e-15", `contact.stiffness=1e300`: "eigendecomposition failed: NoConvergence").
pub const SPAN: f64 = 1e6;

/// The span of `beam.length` (three decades: the length enters the element stiffness as L^-3
/// and the mass as L, so six decades of L are eighteen of K; at L = 6.5e-7 m the stiffness
/// factorization failed).
const LENGTH_SPAN: f64 = 1e3;

/// The largest number of beam elements (256).
pub const MAX_ELEMENTS: usize = 256;

/// A value for a message: plain for moderate magnitudes, `1e300` style otherwise. Both forms
/// are Rust's shortest round-trip text, so a printed bound parses back to the bound itself.
pub(crate) fn show(v: f64) -> String {
    if v != 0.0 && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// The allowed values of one numeric model key, as [`ModelConfig::validate`] checks them.
///
/// Physical values of the beam use [`Rule::Span`] ([`SPAN`] around Table 1, `LENGTH_SPAN`
/// for the length) or [`Rule::Below`] (damping); the rest are named after what they bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    /// Any finite number (no key uses it since `sdof.beta` has [`Rule::SdofLoad`]).
    Finite,
    /// A finite number > 0 (`beam.omega0` in rad/s; its window around the fundamental is
    /// checked by [`ModelConfig::build`], which needs the eigenfrequency).
    Positive,
    /// A number > 0 in `[default / span, default * span]` (the beam's physical values, the
    /// contact stiffness and gaps).
    Span {
        /// The Table 1 value.
        default: f64,
        /// The factor either way ([`SPAN`], or `LENGTH_SPAN` for `beam.length`).
        span: f64,
        /// The unit, as printed.
        unit: &'static str,
    },
    /// A number in `[0, default * SPAN]` (the Rayleigh damping coefficients).
    Below {
        /// The Table 1 value.
        default: f64,
        /// The unit, as printed.
        unit: &'static str,
    },
    /// A finite force amplitude in `[-max, max]` N, `max` = 1e6 times Table 1's 6 N.
    Amplitude {
        /// The largest |F| in N.
        max: f64,
    },
    /// The s.d.o.f. load `beta` in `[-max, max]`, `max` = [`SPAN`] times its default 51.0997
    /// (unbounded, `sdof.beta=1e307` overflowed the harmonic response, which was then reported as
    /// an undamped resonance; below the bound, with the amplification capped at
    /// [`super::RESONANCE_LIMIT`] = 1e8, the response stays below 1e16 of X0).
    SdofLoad {
        /// The largest |beta|.
        max: f64,
        /// The default beta.
        default: f64,
    },
    /// The s.d.o.f. damping ratio, `0 <= zeta < 1`.
    Zeta,
    /// The s.d.o.f. stiffness ratio `w^2 > 1` (and `w^2 > zeta^2`, implied once zeta < 1).
    W2 {
        /// The damping ratio of the model.
        zeta: f64,
        /// The largest w^2: [`SPAN`] times the default 132.7414, as the beam's contact stiffness
        /// (unbounded, `sdof.w2=1e300` failed as "eigendecomposition failed: NoConvergence").
        max: f64,
        /// The default w^2.
        default: f64,
    },
    /// The number of beam elements, `1..=256`.
    Elements,
    /// A beam node, `0..=elements` (`contact.node`, `force.node`).
    Node {
        /// `beam.elements`.
        elements: usize,
    },
    /// A position along the beam in `[0, length]` m (`force.position_m`).
    Position {
        /// `beam.length` in m.
        length: f64,
    },
    /// A finite number in `[-max, max]` (`base.amplitude`, a load's phase).
    Magnitude {
        /// The largest magnitude.
        max: f64,
        /// The unit, as printed.
        unit: &'static str,
    },
    /// A gap: a finite number in `[-GAP_MAX, GAP_MAX]` (units of X0; zero or negative: the face
    /// is engaged at rest, a preload), or none (no stop on that side).
    Gap,
    /// The fixed-interface modes of a reduction, `0..=max` (`reduction.modes`; 0: the full
    /// model).
    Modes {
        /// The free dofs without a site ([`super::reduction::interior_dofs`]; 0 on the s.d.o.f.).
        max: usize,
    },
    /// A finite number in `[lo, hi]` (`reduction.tolerance`, `reduction.band`).
    Closed {
        /// The smallest value.
        lo: f64,
        /// The largest value.
        hi: f64,
        /// What the value is, as printed.
        unit: &'static str,
    },
}

/// An interval of allowed values: `[lo, hi]` with each end open or closed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower end (may be `-inf`).
    pub lo: f64,
    /// Whether `lo` itself is allowed.
    pub lo_closed: bool,
    /// Upper end (may be `inf`).
    pub hi: f64,
    /// Whether `hi` itself is allowed.
    pub hi_closed: bool,
}

impl Interval {
    /// Whether `v` lies in the interval (NaN never does).
    pub fn contains(&self, v: f64) -> bool {
        let above = if self.lo_closed {
            v >= self.lo
        } else {
            v > self.lo
        };
        let below = if self.hi_closed {
            v <= self.hi
        } else {
            v < self.hi
        };
        above && below
    }
}

fn positive(key: &str, v: f64) -> Result<(), ModelError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(key, v, "a finite number > 0"))
    }
}

fn non_negative(key: &str, v: f64) -> Result<(), ModelError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(invalid(key, v, "a finite number >= 0"))
    }
}

impl Rule {
    /// The values the rule allows. Integer rules give their integer range as numbers.
    pub fn interval(&self) -> Interval {
        let closed = |lo: f64, hi: f64| Interval {
            lo,
            lo_closed: true,
            hi,
            hi_closed: true,
        };
        let inf = f64::INFINITY;
        match *self {
            Rule::Finite => Interval {
                lo: -inf,
                lo_closed: false,
                hi: inf,
                hi_closed: false,
            },
            Rule::Positive => Interval {
                lo: 0.0,
                lo_closed: false,
                hi: inf,
                hi_closed: false,
            },
            Rule::Span { default, span, .. } => closed(default / span, default * span),
            Rule::Below { default, .. } => closed(0.0, default * SPAN),
            Rule::Amplitude { max } => closed(-max, max),
            Rule::Zeta => Interval {
                lo: 0.0,
                lo_closed: true,
                hi: 1.0,
                hi_closed: false,
            },
            Rule::SdofLoad { max, .. } => closed(-max, max),
            Rule::W2 { zeta, max, .. } => Interval {
                lo: 1f64.max(zeta * zeta),
                lo_closed: false,
                hi: max,
                hi_closed: true,
            },
            Rule::Elements => closed(1.0, MAX_ELEMENTS as f64),
            Rule::Node { elements } => closed(0.0, elements as f64),
            Rule::Position { length } => closed(0.0, length),
            Rule::Magnitude { max, .. } => closed(-max, max),
            Rule::Gap => closed(-GAP_MAX, GAP_MAX),
            Rule::Modes { max } => closed(0.0, max as f64),
            Rule::Closed { lo, hi, .. } => closed(lo, hi),
        }
    }

    /// Whether the rule holds integers (`beam.elements`, the nodes).
    pub fn is_integer(&self) -> bool {
        matches!(
            self,
            Rule::Elements | Rule::Node { .. } | Rule::Modes { .. }
        )
    }

    /// Check `value` for `key`.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming `key`, the value and the allowed range (the
    /// message of the stage that fails: sign or finiteness first, then the bounds); a count
    /// handed to a real rule or the reverse is checked as the number it is.
    pub fn check(&self, key: &str, value: KeyValue) -> Result<(), ModelError> {
        let v = match value {
            KeyValue::Count(n) => return self.check_count(key, n),
            KeyValue::Number(v) => v,
            _ => return Ok(()),
        };
        match *self {
            Rule::Finite => {
                if !v.is_finite() {
                    return Err(invalid(key, v, "a finite number"));
                }
            }
            Rule::Positive => positive(key, v)?,
            Rule::Span {
                default,
                span,
                unit,
            } => {
                positive(key, v)?;
                let (lo, hi) = (default / span, default * span);
                if v < lo || v > hi {
                    return Err(invalid(key, show(v), format!("a number in [{lo:e}, {hi:e}] {unit} ({:e} to {span:e} times the Table 1 value {default})", 1.0 / span)));
                }
            }
            Rule::Below { default, unit } => {
                non_negative(key, v)?;
                if v > default * SPAN {
                    return Err(invalid(
                        key,
                        show(v),
                        format!(
                            "a number in [0, {:e}] {unit} (at most 1e6 times the Table 1 value {default})",
                            default * SPAN
                        ),
                    ));
                }
            }
            Rule::Amplitude { max } => {
                if !v.is_finite() {
                    return Err(invalid(key, v, "a finite number (N)"));
                }
                if v.abs() > max {
                    return Err(invalid(key, show(v), amplitude_text(max)));
                }
            }
            Rule::Zeta => {
                if !(v.is_finite() && (0.0..1.0).contains(&v)) {
                    return Err(invalid(key, v, "0 <= zeta < 1"));
                }
            }
            Rule::SdofLoad { max, default } => {
                if !v.is_finite() {
                    return Err(invalid(key, v, sdof_load_text(max, default)));
                }
                if v.abs() > max {
                    return Err(invalid(key, show(v), sdof_load_text(max, default)));
                }
            }
            Rule::W2 { zeta, max, default } => {
                if !(v.is_finite() && v > 1.0 && v - zeta * zeta > 0.0) {
                    return Err(invalid(key, v, "a finite number > 1"));
                }
                if v > max {
                    return Err(invalid(key, show(v), w2_text(max, default)));
                }
            }
            Rule::Position { length } => {
                if !(v.is_finite() && (0.0..=length).contains(&v)) {
                    return Err(invalid(key, v, position_text(length)));
                }
            }
            Rule::Magnitude { max, unit } => {
                if !(v.is_finite() && v.abs() <= max) {
                    return Err(invalid(key, show(v), magnitude_text(max, unit)));
                }
            }
            Rule::Gap => {
                if !(v.is_finite() && v.abs() <= GAP_MAX) {
                    return Err(invalid(key, show(v), gap_text()));
                }
            }
            Rule::Closed { lo, hi, unit } => {
                if !(v.is_finite() && (lo..=hi).contains(&v)) {
                    return Err(invalid(key, show(v), closed_text(lo, hi, unit)));
                }
            }
            Rule::Elements | Rule::Node { .. } | Rule::Modes { .. } => {
                if !(v.is_finite() && v >= 0.0 && v.fract() == 0.0) {
                    return Err(invalid(key, v, self.integer_text()));
                }
                return self.check_count(key, v as usize);
            }
        }
        Ok(())
    }

    fn check_count(&self, key: &str, n: usize) -> Result<(), ModelError> {
        let ok = match *self {
            Rule::Elements => (1..=MAX_ELEMENTS).contains(&n),
            Rule::Node { elements } => n <= elements,
            Rule::Modes { max } => n <= max,
            _ => return self.check(key, KeyValue::Number(n as f64)),
        };
        if ok {
            Ok(())
        } else {
            Err(invalid(key, n, self.integer_text()))
        }
    }

    fn integer_text(&self) -> String {
        match *self {
            Rule::Node { elements } => {
                format!("a node in 0..={elements} (beam.elements = {elements})")
            }
            Rule::Modes { max: 0 } => {
                "0 (the full model: no dof without a site to reduce)".to_string()
            }
            Rule::Modes { max } => format!(
                "an integer in 0..={max} (0: the full model; at most the free dofs without a \
                 site: 2 (beam.elements + 1), less the fixed ones, less the sites)"
            ),
            _ => format!("an integer in 1..={MAX_ELEMENTS}"),
        }
    }

    /// The allowed range `--set` names for a NaN or an infinite value: the statement of the
    /// rule's lower bound (sign or minimum; `force.amplitude` its magnitude bound, the integer
    /// rules their range). `None` for [`Rule::Finite`], which any finite number satisfies.
    pub fn non_finite_text(&self) -> Option<String> {
        Some(match *self {
            Rule::Finite => return None,
            Rule::Positive | Rule::Span { .. } => "a finite number > 0".into(),
            Rule::Below { .. } => "a finite number >= 0".into(),
            Rule::Amplitude { max } => amplitude_text(max),
            Rule::SdofLoad { max, default } => sdof_load_text(max, default),
            Rule::Zeta => "0 <= zeta < 1".into(),
            Rule::W2 { .. } => "a finite number > 1".into(),
            Rule::Elements | Rule::Node { .. } | Rule::Modes { .. } => self.integer_text(),
            Rule::Position { length } => position_text(length),
            Rule::Magnitude { max, unit } => magnitude_text(max, unit),
            Rule::Gap => gap_text(),
            Rule::Closed { lo, hi, unit } => closed_text(lo, hi, unit),
        })
    }
}

fn closed_text(lo: f64, hi: f64, unit: &str) -> String {
    format!("a finite number in [{}, {}] {unit}", show(lo), show(hi))
}

fn magnitude_text(max: f64, unit: &str) -> String {
    format!("a finite number in [-{max:e}, {max:e}] {unit}")
}

fn gap_text() -> String {
    format!("a finite number in [-{GAP_MAX:e}, {GAP_MAX:e}] (units of X0; <= 0: a preload) or none")
}

fn amplitude_text(max: f64) -> String {
    format!("a finite number in [-{max:e}, {max:e}] N (at most 1e6 times the Table 1 value 6)")
}

fn sdof_load_text(max: f64, default: f64) -> String {
    format!("a finite number in [-{max:e}, {max:e}] (at most 1e6 times the default {default}, as force.amplitude)")
}

fn w2_text(max: f64, default: f64) -> String {
    format!(
        "a number in (1, {max:e}] (at most 1e6 times the default {default}, as contact.stiffness)"
    )
}

fn position_text(length: f64) -> String {
    format!("a position in [0, {length}] m (beam.length)")
}

impl ModelKey {
    /// The rule [`ModelConfig::validate`] checks this key's value against in `cfg`; `None` for
    /// keys the model in use ignores and for the non-numeric keys (`model`,
    /// `contact.damping`). The rule of `contact.node`, `force.node` depends on
    /// `beam.elements`, that of `force.position_m` on `beam.length`, that of `sdof.w2` on
    /// `sdof.zeta`.
    pub fn rule(self, cfg: &ModelConfig) -> Option<Rule> {
        use ModelKey as K;
        let b = BeamConfig::default();
        let c = ContactConfig::default();
        let sd = SdofConfig::default();
        let span = |default: f64, unit: &'static str| Rule::Span {
            default,
            span: SPAN,
            unit,
        };
        let beam = cfg.model == ModelKind::Beam;
        let sdof = cfg.model == ModelKind::Sdof;
        let w2 = Rule::W2 {
            zeta: cfg.sdof.zeta,
            max: sd.w2 * SPAN,
            default: sd.w2,
        };
        Some(match self {
            K::ReductionModes => Rule::Modes {
                max: if beam {
                    super::rod::free_dofs(&cfg.beam)
                        .len()
                        .saturating_sub(cfg.site_count())
                } else {
                    0
                },
            },
            K::ReductionTolerance => Rule::Closed {
                lo: 1e-8,
                hi: 0.5,
                unit: "(the relative eigenfrequency error below reduction.band)",
            },
            K::ReductionBand => Rule::Closed {
                lo: 1e-4,
                hi: 1e4,
                unit: "(dimensionless omega, the forcing range)",
            },
            K::ContactGap1 | K::ContactGap2 => Rule::Gap,
            K::Site(_, SiteField::GapPos | SiteField::GapNeg) => Rule::Gap,
            K::Site(_, SiteField::Node) if beam => Rule::Node {
                elements: cfg.beam.elements,
            },
            K::Site(0, SiteField::Node) if sdof => return None,
            K::Site(_, SiteField::Node) => Rule::Node { elements: 0 },
            K::Site(
                _,
                SiteField::Stiffness | SiteField::StiffnessPos | SiteField::StiffnessNeg,
            ) => {
                if sdof {
                    w2
                } else {
                    span(c.stiffness, "N/m")
                }
            }
            // The default dashpot of contact.damping (c_k k_c, N s/m; 2 zeta k on the s.d.o.f.)
            // and up to 1e6 times it.
            K::Site(_, SiteField::DashpotPos | SiteField::DashpotNeg) => Rule::Below {
                default: if sdof {
                    2.0 * sd.zeta * (sd.w2 - 1.0)
                } else {
                    b.c_k * c.stiffness
                },
                unit: if sdof { "(units of m omega0)" } else { "N s/m" },
            },
            K::Load(_, LoadField::Amplitude) if sdof => Rule::SdofLoad {
                max: sd.beta * SPAN,
                default: sd.beta,
            },
            K::Load(_, LoadField::Amplitude) => Rule::Amplitude {
                max: ForceConfig::default().amplitude * SPAN,
            },
            K::Load(_, LoadField::Phase) => Rule::Magnitude {
                max: SPAN,
                unit: "rad",
            },
            K::Load(_, LoadField::Node) if beam => Rule::Node {
                elements: cfg.beam.elements,
            },
            K::Load(_, LoadField::PositionM) if beam => Rule::Position {
                length: cfg.beam.length,
            },
            K::BaseAmplitude => Rule::Magnitude {
                max: GAP_MAX,
                unit: "(units of X0)",
            },
            K::SdofW2Pos | K::SdofW2Neg if sdof => w2,
            K::SdofZeta if sdof => Rule::Zeta,
            K::SdofBeta if sdof => Rule::SdofLoad {
                max: sd.beta * SPAN,
                default: sd.beta,
            },
            K::SdofW2 if sdof => w2,
            K::BeamElements if beam => Rule::Elements,
            K::BeamDensity if beam => span(b.density, "kg/m^3"),
            K::BeamArea if beam => span(b.area, "m^2"),
            K::BeamLength if beam => Rule::Span {
                default: b.length,
                span: LENGTH_SPAN,
                unit: "m",
            },
            K::BeamFlexuralRigidity if beam => span(b.flexural_rigidity, "N m^2"),
            K::BeamCM if beam => Rule::Below {
                default: b.c_m,
                unit: "1/s",
            },
            K::BeamCK if beam => Rule::Below {
                default: b.c_k,
                unit: "s",
            },
            K::BeamKTra if beam => span(b.k_tra, "N/m"),
            K::BeamKRot if beam => span(b.k_rot, "N m/rad"),
            K::BeamOmega0 if beam => Rule::Positive,
            K::BeamK1Equivalent if beam => span(K1_EQUIVALENT, "N/m"),
            K::ContactNode | K::ForceNode if beam => Rule::Node {
                elements: cfg.beam.elements,
            },
            K::ContactStiffness if beam => span(c.stiffness, "N/m"),
            K::ContactGapM if beam => span(c.gap_m, "m"),
            K::ForceAmplitude if beam => Rule::Amplitude {
                max: ForceConfig::default().amplitude * SPAN,
            },
            K::ForcePositionM if beam => Rule::Position {
                length: cfg.beam.length,
            },
            _ => return None,
        })
    }

    /// Whether the model `kind` reads this key: the `sdof.*` keys only the s.d.o.f.; the
    /// `beam.*` keys, `contact.node`, `contact.stiffness`, `contact.gap_m`, `force.*` and a
    /// load's `node` and `position_m` only the beam; the rest (`model`, `contact.damping`, the
    /// gaps, `base.amplitude`, the sites' fields, a load's `amplitude` and `phase`) both. A
    /// sweep or a draw of a key the model does not read gives values identical across it.
    pub fn read_by(self, kind: ModelKind) -> bool {
        use ModelKey as K;
        match self {
            K::SdofBeta | K::SdofW2 | K::SdofZeta | K::SdofW2Pos | K::SdofW2Neg => {
                kind == ModelKind::Sdof
            }
            K::BeamArea
            | K::BeamCK
            | K::BeamCM
            | K::BeamDensity
            | K::BeamElements
            | K::BeamFlexuralRigidity
            | K::BeamK1Equivalent
            | K::BeamKRot
            | K::BeamKTra
            | K::BeamLength
            | K::BeamOmega0
            | K::ContactNode
            | K::ContactStiffness
            | K::ContactGapM
            | K::ForceAmplitude
            | K::ForceNode
            | K::ForcePositionM
            | K::Load(_, LoadField::Node | LoadField::PositionM) => kind == ModelKind::Beam,
            _ => true,
        }
    }

    /// Refuse this key as the value of `option` (a swept or varied key) when the model of
    /// `cfg` does not read it ([`ModelKey::read_by`]), naming the option and the model the key
    /// belongs to.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming `option`.
    pub fn check_read(self, cfg: &ModelConfig, option: &str) -> Result<(), ModelError> {
        if self.read_by(cfg.model) {
            return Ok(());
        }
        let (used, other) = match cfg.model {
            ModelKind::Beam => ("beam", "s.d.o.f. model (--model sdof)"),
            ModelKind::Sdof => ("s.d.o.f.", "beam model (--model beam)"),
        };
        Err(invalid(
            option,
            self.name(),
            format!(
                "a key the {used} model reads: `{}` belongs to the {other}, so every value of it would give the same result",
                self.name()
            ),
        ))
    }

    /// Check this key's value in `cfg` against its [`rule`](ModelKey::rule) (nothing to check
    /// for a named omega0 or an unset force position).
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming the key.
    pub fn check(self, cfg: &ModelConfig) -> Result<(), ModelError> {
        let Some(rule) = self.rule(cfg) else {
            return Ok(());
        };
        match self.get(cfg) {
            v @ (KeyValue::Number(_) | KeyValue::Count(_)) => rule.check(&self.name(), v),
            KeyValue::Omega0(Omega0::RadPerS(w)) => rule.check(&self.name(), KeyValue::Number(w)),
            _ => Ok(()),
        }
    }
}

impl ModelConfig {
    /// Check every value that the chosen model uses, in the order of the module documentation.
    ///
    /// Beyond the sign and finiteness checks, the beam's physical values must lie within six
    /// decades of their Table 1 defaults ([`SPAN`]; damping and force from 0 up to 1e6 times
    /// them; the length within three decades) and every gap within `[-1e6, 1e6]` (units of X0) or
    /// none.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming the first offending key and its allowed range.
    pub fn validate(&self) -> Result<(), ModelError> {
        use ModelKey as K;
        K::ContactGap1.check(self)?;
        K::ContactGap2.check(self)?;
        match self.model {
            ModelKind::Sdof => {
                for k in [
                    K::SdofZeta,
                    K::SdofBeta,
                    K::SdofW2,
                    K::SdofW2Pos,
                    K::SdofW2Neg,
                ] {
                    k.check(self)?;
                }
            }
            ModelKind::Beam => {
                self.validate_beam_only()?;
                for k in [
                    K::ContactNode,
                    K::ContactStiffness,
                    K::ContactGapM,
                    K::ForceAmplitude,
                ] {
                    k.check(self)?;
                }
                if self.force.node.is_some() && self.force.position_m.is_some() {
                    return Err(invalid(
                        "force.position_m",
                        "set together with force.node",
                        "exactly one of force.node and force.position_m",
                    ));
                }
                K::ForceNode.check(self)?;
                K::ForcePositionM.check(self)?;
            }
        }
        self.validate_supports()?;
        super::rod::validate_rod(self)?;
        K::ReductionModes.check(self)?;
        K::ReductionTolerance.check(self)?;
        K::ReductionBand.check(self)?;
        self.check_reduction_choice()
    }

    /// `reduction.tolerance` needs `reduction.band` (and the reverse), a beam, and no
    /// `reduction.modes` (the tolerance chooses them); `reduction.residuals` needs a beam.
    fn check_reduction_choice(&self) -> Result<(), ModelError> {
        const KEY: &str = "reduction.residuals";
        const NO_DOF: &str = "false (the s.d.o.f. has no dof to reduce)";
        let r = &self.reduction;
        match (r.tolerance, r.band) {
            _ if r.residuals && self.model == ModelKind::Sdof => Err(invalid(KEY, "true", NO_DOF)),
            (None, None) => Ok(()),
            (Some(t), None) => Err(invalid(
                "reduction.band",
                "unset",
                format!("a band for reduction.tolerance = {} (the frequency range of interest, dimensionless omega)", show(t)),
            )),
            (None, Some(b)) => Err(invalid(
                "reduction.tolerance",
                "unset",
                format!("a tolerance for reduction.band = {}", show(b)),
            )),
            (Some(t), Some(_)) if self.model == ModelKind::Sdof => Err(invalid(
                "reduction.tolerance",
                show(t),
                "unset (the s.d.o.f. has no dof to reduce)",
            )),
            _ if r.modes != 0 => Err(invalid(
                "reduction.modes",
                r.modes,
                "0 with reduction.tolerance (the tolerance chooses the modes)",
            )),
            _ => Ok(()),
        }
    }

    /// Check `base.amplitude`, every set field of every site and every extra load (in that
    /// order; site 0's node and gaps are the shorthand's, checked above).
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming the first offending key.
    fn validate_supports(&self) -> Result<(), ModelError> {
        use ModelKey as K;
        K::BaseAmplitude.check(self)?;
        for (k, s) in self.contacts.iter().enumerate() {
            let k = k as u8;
            for f in SiteField::ALL {
                let site0_shorthand =
                    k == 0 && matches!(f, SiteField::Node | SiteField::GapPos | SiteField::GapNeg);
                if !site0_shorthand && site_field_set(s, f) {
                    K::Site(k, f).check(self)?;
                }
            }
        }
        for (i, l) in self.loads.iter().enumerate() {
            let k = (i + 1) as u8;
            if l.node.is_some() && l.position_m.is_some() {
                return Err(invalid(
                    &format!("loads.{k}.position_m"),
                    "set together with node",
                    "exactly one of node and position_m",
                ));
            }
            for f in LoadField::ALL {
                K::Load(k, f).check(self)?;
            }
        }
        Ok(())
    }

    /// Check the values of the beam alone (`beam.*`, in the order of [`ModelConfig::validate`]),
    /// whatever `model` says: what `modes` uses, which assembles no contact and no load (issue
    /// 18: `modes --elements 1` failed on the default `contact.node = 3`).
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming the first offending `beam.*` key.
    pub fn validate_beam_only(&self) -> Result<(), ModelError> {
        use ModelKey as K;
        let mut beam = self.clone();
        beam.model = ModelKind::Beam;
        for k in [
            K::BeamElements,
            K::BeamDensity,
            K::BeamArea,
            K::BeamLength,
            K::BeamFlexuralRigidity,
            K::BeamCM,
            K::BeamCK,
            K::BeamKTra,
            K::BeamKRot,
            K::BeamOmega0,
            K::BeamK1Equivalent,
        ] {
            k.check(&beam)?;
        }
        super::rod::validate_rod(&beam)
    }
}

/// Whether field `f` of a site's configuration is set.
fn site_field_set(s: &super::SiteConfig, f: SiteField) -> bool {
    match f {
        SiteField::Node => s.node.is_some(),
        SiteField::GapPos => s.gap_pos.is_some(),
        SiteField::GapNeg => s.gap_neg.is_some(),
        SiteField::Stiffness => s.stiffness.is_some(),
        SiteField::StiffnessPos => s.stiffness_pos.is_some(),
        SiteField::StiffnessNeg => s.stiffness_neg.is_some(),
        SiteField::DashpotPos => s.dashpot_pos.is_some(),
        SiteField::DashpotNeg => s.dashpot_neg.is_some(),
    }
}
