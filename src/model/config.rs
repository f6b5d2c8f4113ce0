//! Model configuration: plain data, deserialized from scene files, validated by [`ModelConfig::validate`].
//!
//! Defaults are the paper's Table 1 (beam) and the s.d.o.f. parameters of Appendix A that
//! reproduce the paper's symmetry-breaking point (see `docs/scenes.md`).

use super::{beam, sdof, ModelError, System};
use serde::{Deserialize, Serialize};

/// Which model a scene integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// The finite-element beam (Sections 2-3, Table 1).
    #[default]
    Beam,
    /// The s.d.o.f. impact oscillator (Appendix A, eq. A.1).
    Sdof,
}

/// The Euler-Bernoulli beam of Table 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BeamConfig {
    /// Number of cubic Hermite elements (default 4, the paper's mesh). Range 1..=256.
    pub elements: usize,
    /// Density rho in kg/m^3 (default 9347.51).
    pub density: f64,
    /// Cross-section area A in m^2 (default 7.088e-5).
    pub area: f64,
    /// Length L in m (default 0.64).
    pub length: f64,
    /// Flexural rigidity D = EI in N m^2 (default 24.90).
    pub flexural_rigidity: f64,
    /// Mass-proportional Rayleigh damping c_m in 1/s (default 0.3984).
    pub c_m: f64,
    /// Stiffness-proportional Rayleigh damping c_k in s (default 2.975e-5).
    pub c_k: f64,
    /// Lateral support spring k_tra at node 0 in N/m (default 1.48e5).
    pub k_tra: f64,
    /// Torsion support spring k_rot at node 0 in N m/rad (default 5.35e2).
    pub k_rot: f64,
    /// The reference frequency omega0 that scales time (`tau = omega0 t`, eq. 1): a number in
    /// rad/s, `"fe_fundamental"` (the fundamental eigenfrequency of the beam without contact,
    /// 46.1896 rad/s for Table 1 and 4 elements) or `"equivalent_sdof"` (default: `sqrt(k1 / m)`
    /// with `k1 = beam.k1_equivalent` and `m` the beam's mass, 47.0665 rad/s for Table 1; the
    /// Appendix A definition `omega0^2 = k1 / m`, chosen by the calibration study,
    /// `docs/reproduction.md`).
    pub omega0: Omega0,
    /// The equivalent s.d.o.f. stiffness k1 in N/m of Appendix A that the `"equivalent_sdof"`
    /// omega0 uses (default [`K1_EQUIVALENT`] = 939.34 N/m).
    pub k1_equivalent: f64,
}

/// The Appendix A stiffness `k1 = F / (beta X0)` in N/m with Table 1's `F = 6 N`,
/// `X0 = 1.25e-4 m` and the paper's `beta = 51.0997` (Fig. 19a): 939.340 N/m.
pub const K1_EQUIVALENT: f64 = 6.0 / (51.0997 * 1.25e-4);

/// Where the harmonic force acts by default, as a fraction of the beam's length from the
/// supported end: 0.11 m of the 0.64 m Table 1 beam, as a consistent nodal load. The paper does
/// not print the position; the calibration study (`validation/calibrate.json`,
/// `docs/reproduction.md`) places it there. A fraction (not metres) keeps the default on the
/// beam when a scene changes `beam.length`.
pub const DEFAULT_FORCE_FRACTION: f64 = 11.0 / 64.0;

/// How omega0 (the time scale of eq. 1) is defined; see [`BeamConfig::omega0`].
///
/// In a scene: a number (rad/s), `"fe_fundamental"` or `"equivalent_sdof"`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Omega0 {
    /// The fundamental eigenfrequency of the FE beam without contact (the literal reading of
    /// Section 2: "omega0 is the fundamental eigenfrequency of the beam").
    FeFundamental,
    /// `sqrt(k1 / m)` with `k1` = [`BeamConfig::k1_equivalent`] and `m = rho A L` (Appendix A:
    /// `omega0^2 = k1 / m`). The default.
    #[default]
    EquivalentSdof,
    /// A given value in rad/s.
    RadPerS(f64),
}

impl Serialize for Omega0 {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Omega0::FeFundamental => s.serialize_str("fe_fundamental"),
            Omega0::EquivalentSdof => s.serialize_str("equivalent_sdof"),
            Omega0::RadPerS(w) => s.serialize_f64(*w),
        }
    }
}

impl<'de> Deserialize<'de> for Omega0 {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = serde_json::Value::deserialize(d)?;
        match &v {
            serde_json::Value::String(s) if s == "fe_fundamental" => Ok(Omega0::FeFundamental),
            serde_json::Value::String(s) if s == "equivalent_sdof" => Ok(Omega0::EquivalentSdof),
            serde_json::Value::Number(n) => Ok(Omega0::RadPerS(n.as_f64().unwrap_or(f64::NAN))),
            other => Err(serde::de::Error::custom(format!(
                "beam.omega0 = {other}: allowed a number in rad/s, \"fe_fundamental\" or \"equivalent_sdof\""
            ))),
        }
    }
}

impl Default for BeamConfig {
    fn default() -> Self {
        BeamConfig {
            elements: 4,
            density: 9347.51,
            area: 7.088e-5,
            length: 0.64,
            flexural_rigidity: 24.90,
            c_m: 0.3984,
            c_k: 2.975e-5,
            k_tra: 1.48e5,
            k_rot: 5.35e2,
            omega0: Omega0::EquivalentSdof,
            k1_equivalent: K1_EQUIVALENT,
        }
    }
}

/// The contact sites (Section 2): one node, two linear springs at `+x1 X0` and `-x2 X0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactConfig {
    /// Beam node carrying the contact, 0 (support) to `elements` (free end); default 3.
    /// Ignored by the s.d.o.f. model.
    pub node: usize,
    /// Contact spring stiffness k_c in N/m (default 123750). Ignored by the s.d.o.f. model
    /// (it uses `sdof.w2`).
    pub stiffness: f64,
    /// The gap X0 in m that scales displacements (default 1.25e-4). Ignored by the s.d.o.f. model.
    pub gap_m: f64,
    /// Gap of site 1 in units of X0 (default 1).
    pub gap1: f64,
    /// Gap of site 2 in units of X0 (default 1).
    pub gap2: f64,
    /// Contact damping switch (default `false`: undamped contact). When true, an engaged contact
    /// spring carries the Rayleigh stiffness-proportional damper `c_k k_c` (`beam.c_k` in s
    /// times `contact.stiffness` in N/m, a dashpot in N s/m) on the contact dof, so that the
    /// engaged state's damping matrix is `c_m M + c_k K_s` with `K_s` including `k_c`; when false
    /// the contact springs are purely elastic (`C = c_m M + c_k K` without `k_c`). The paper
    /// (Rayleigh damping) does not say which; the option lets the calibration test both.
    /// Ignored by the s.d.o.f. model (its contact is always undamped).
    pub damping: bool,
}

impl Default for ContactConfig {
    fn default() -> Self {
        ContactConfig {
            node: 3,
            stiffness: 123_750.0,
            gap_m: 1.25e-4,
            gap1: 1.0,
            gap2: 1.0,
            damping: false,
        }
    }
}

/// The harmonic load `F cos(Omega t)` on the beam.
///
/// Where it acts: `node`, or `position_m`, or neither (the default): then at
/// [`DEFAULT_FORCE_FRACTION`] of the length, 0.11 m from the support of the Table 1 beam, as a
/// consistent nodal load. Both at once is an error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ForceConfig {
    /// Force amplitude F in N (default 6).
    pub amplitude: f64,
    /// Node the force acts on (default none: see [`ForceConfig`]). Exclusive with `position_m`.
    pub node: Option<usize>,
    /// Position along the beam in m from the supported end, applied as a consistent nodal load
    /// through the Hermite shape functions (default none: see [`ForceConfig`]). Exclusive with
    /// `node`.
    pub position_m: Option<f64>,
}

impl Default for ForceConfig {
    fn default() -> Self {
        ForceConfig {
            amplitude: 6.0,
            node: None,
            position_m: None,
        }
    }
}

impl ForceConfig {
    /// Put the force at node `n` (clears `position_m`).
    pub fn place_at_node(&mut self, n: usize) {
        self.node = Some(n);
        self.position_m = None;
    }

    /// Put the force at `p` metres from the supported end as a consistent load (clears `node`).
    pub fn place_at(&mut self, p: f64) {
        self.node = None;
        self.position_m = Some(p);
    }
}

/// The s.d.o.f. oscillator of eq. (A.1): `x'' + 2 zeta x' + h(x) = beta cos(omega tau)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SdofConfig {
    /// Damping ratio zeta (default 0.005). Range [0, 1).
    pub zeta: f64,
    /// Force amplitude beta = F / (k1 X0) (default 51.0997).
    pub beta: f64,
    /// Contact-state stiffness ratio w^2 = (k1 + k2) / k1 (default 132.7414). Range > 1.
    pub w2: f64,
}

impl Default for SdofConfig {
    fn default() -> Self {
        SdofConfig {
            zeta: 0.005,
            beta: 51.0997,
            w2: 132.7414,
        }
    }
}

/// A whole model: which kind, and every parameter of both kinds (scene key prefix in brackets).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ModelConfig {
    /// `beam` (default) or `sdof` (scene key `model`).
    pub model: ModelKind,
    /// Beam parameters (`beam.*`).
    pub beam: BeamConfig,
    /// Contact parameters (`contact.*`).
    pub contact: ContactConfig,
    /// Force parameters (`force.*`).
    pub force: ForceConfig,
    /// s.d.o.f. parameters (`sdof.*`).
    pub sdof: SdofConfig,
}

impl ModelConfig {
    /// The uncalibrated reading of the paper, the project default before the calibration
    /// study: force at node 2 (mid-length), omega0 the FE fundamental (46.1896 rad/s); all else
    /// as [`ModelConfig::default`]. Kept for comparison (`docs/reproduction.md`) and for the
    /// tests and figures whose subject is a property rather than the default's numbers.
    /// In a scene: `"beam": {"omega0": "fe_fundamental"}, "force": {"node": 2}`.
    pub fn uncalibrated() -> ModelConfig {
        let mut c = ModelConfig::default();
        c.beam.omega0 = Omega0::FeFundamental;
        c.force.place_at_node(2);
        c
    }
}

/// Build an [`ModelError::InvalidParameter`].
pub(crate) fn invalid(key: &str, value: impl std::fmt::Display, allowed: &str) -> ModelError {
    ModelError::InvalidParameter {
        key: key.into(),
        value: value.to_string(),
        allowed: allowed.into(),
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

/// How far a physical value may lie from its Table 1 default: `SPAN^-1 .. SPAN` times it.
///
/// Six decades each way hold every rod, tube and stop the model is meant for; beyond them the
/// dimensionless matrices span more than ~20 decades and the eigendecompositions fail to converge
/// or the states overflow, which gave messages naming no input (`beam.flexural_rigidity=1e300`:
/// "stiffness matrix is not positive definite", `beam.density=1e300`: "state became non-finite
/// at tau = 1.8e-15", `contact.stiffness=1e300`: "eigendecomposition failed: NoConvergence").
pub const SPAN: f64 = 1e6;

/// A value for a message: plain for moderate magnitudes, `1e300` style otherwise.
pub(crate) fn show(v: f64) -> String {
    if v != 0.0 && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// `positive`, then within `[default / SPAN, default * SPAN]`.
fn in_span(key: &str, v: f64, default: f64, unit: &str) -> Result<(), ModelError> {
    in_span_of(key, v, default, SPAN, unit)
}

/// `positive`, then within `[default / span, default * span]`.
fn in_span_of(key: &str, v: f64, default: f64, span: f64, unit: &str) -> Result<(), ModelError> {
    positive(key, v)?;
    let (lo, hi) = (default / span, default * span);
    if v < lo || v > hi {
        return Err(invalid(key, show(v), &format!("a number in [{lo:e}, {hi:e}] {unit} ({:e} to {span:e} times the Table 1 value {default})", 1.0 / span)));
    }
    Ok(())
}

/// `non_negative`, then at most `default * SPAN`.
fn below_span(key: &str, v: f64, default: f64, unit: &str) -> Result<(), ModelError> {
    non_negative(key, v)?;
    if v > default * SPAN {
        return Err(invalid(
            key,
            show(v),
            &format!(
                "a number in [0, {:e}] {unit} (at most 1e6 times the Table 1 value {default})",
                default * SPAN
            ),
        ));
    }
    Ok(())
}

impl ModelConfig {
    /// Check every value that the chosen model uses.
    ///
    /// Beyond the sign and finiteness checks, the beam's physical values must lie within six
    /// decades of their Table 1 defaults ([`SPAN`]; damping and force from 0 up to 1e6 times
    /// them; the length within three decades) and the gaps `x1`, `x2` within `[1e-6, 1e6]` (units of X0).
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming the first offending key and its allowed range.
    pub fn validate(&self) -> Result<(), ModelError> {
        let c = &self.contact;
        in_span("contact.gap1", c.gap1, 1.0, "(units of X0)")?;
        in_span("contact.gap2", c.gap2, 1.0, "(units of X0)")?;
        match self.model {
            ModelKind::Sdof => {
                let s = &self.sdof;
                if !(s.zeta.is_finite() && (0.0..1.0).contains(&s.zeta)) {
                    return Err(invalid("sdof.zeta", s.zeta, "0 <= zeta < 1"));
                }
                if !(s.beta.is_finite()) {
                    return Err(invalid("sdof.beta", s.beta, "a finite number"));
                }
                if !(s.w2.is_finite() && s.w2 > 1.0 && s.w2 - s.zeta * s.zeta > 0.0) {
                    return Err(invalid("sdof.w2", s.w2, "a finite number > 1"));
                }
            }
            ModelKind::Beam => {
                let b = &self.beam;
                if !(1..=256).contains(&b.elements) {
                    return Err(invalid(
                        "beam.elements",
                        b.elements,
                        "an integer in 1..=256",
                    ));
                }
                let d = BeamConfig::default();
                in_span("beam.density", b.density, d.density, "kg/m^3")?;
                in_span("beam.area", b.area, d.area, "m^2")?;
                // The length enters the element stiffness as L^-3 (and the mass as L): six decades
                // of L are eighteen of K; at L = 6.5e-7 m the stiffness factorization failed.
                in_span_of("beam.length", b.length, d.length, 1e3, "m")?;
                in_span(
                    "beam.flexural_rigidity",
                    b.flexural_rigidity,
                    d.flexural_rigidity,
                    "N m^2",
                )?;
                below_span("beam.c_m", b.c_m, d.c_m, "1/s")?;
                below_span("beam.c_k", b.c_k, d.c_k, "s")?;
                in_span("beam.k_tra", b.k_tra, d.k_tra, "N/m")?;
                in_span("beam.k_rot", b.k_rot, d.k_rot, "N m/rad")?;
                if let Omega0::RadPerS(w0) = b.omega0 {
                    positive("beam.omega0", w0)?;
                }
                in_span("beam.k1_equivalent", b.k1_equivalent, K1_EQUIVALENT, "N/m")?;
                if c.node > b.elements {
                    return Err(invalid(
                        "contact.node",
                        c.node,
                        &format!(
                            "a node in 0..={} (beam.elements = {})",
                            b.elements, b.elements
                        ),
                    ));
                }
                let dc = ContactConfig::default();
                in_span("contact.stiffness", c.stiffness, dc.stiffness, "N/m")?;
                in_span("contact.gap_m", c.gap_m, dc.gap_m, "m")?;
                let f = &self.force;
                if !f.amplitude.is_finite() {
                    return Err(invalid(
                        "force.amplitude",
                        f.amplitude,
                        "a finite number (N)",
                    ));
                }
                let fmax = ForceConfig::default().amplitude * SPAN;
                if f.amplitude.abs() > fmax {
                    return Err(invalid("force.amplitude", show(f.amplitude), &format!("a finite number in [-{fmax:e}, {fmax:e}] N (at most 1e6 times the Table 1 value 6)")));
                }
                match (f.node, f.position_m) {
                    (Some(_), Some(_)) => {
                        return Err(invalid(
                            "force.position_m",
                            "set together with force.node",
                            "exactly one of force.node and force.position_m",
                        ))
                    }
                    (Some(n), None) if n > b.elements => {
                        return Err(invalid(
                            "force.node",
                            n,
                            &format!(
                                "a node in 0..={} (beam.elements = {})",
                                b.elements, b.elements
                            ),
                        ))
                    }
                    (None, Some(p)) if !(p.is_finite() && (0.0..=b.length).contains(&p)) => {
                        return Err(invalid(
                            "force.position_m",
                            p,
                            &format!("a position in [0, {}] m (beam.length)", b.length),
                        ))
                    }
                    _ => {}
                }
            }
        }
        Ok(())
    }

    /// Validate and assemble the dimensionless [`System`].
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] for a value out of range, [`ModelError::Linalg`] if the
    /// assembled matrices cannot be factorized.
    pub fn build(&self) -> Result<System, ModelError> {
        self.validate()?;
        match self.model {
            ModelKind::Beam => beam::build_system(&self.beam, &self.contact, &self.force),
            ModelKind::Sdof => Ok(sdof::build_system(&self.sdof, &self.contact)),
        }
    }
}
