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
    /// The reference frequency omega0 in rad/s that scales time; `null` (default) takes the
    /// fundamental eigenfrequency of the free beam (46.1896 rad/s for Table 1 and 4 elements).
    pub omega0: Option<f64>,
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
            omega0: None,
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
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ForceConfig {
    /// Force amplitude F in N (default 6).
    pub amplitude: f64,
    /// Node the force acts on (default 2). Exclusive with `position_m`.
    pub node: Option<usize>,
    /// Position along the beam in m from the supported end, applied as a consistent nodal load
    /// through the Hermite shape functions. Exclusive with `node`.
    pub position_m: Option<f64>,
}

impl Default for ForceConfig {
    fn default() -> Self {
        ForceConfig {
            amplitude: 6.0,
            node: Some(2),
            position_m: None,
        }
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
                if let Some(w0) = b.omega0 {
                    positive("beam.omega0", w0)?;
                }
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
                    (None, None) => {
                        return Err(invalid(
                            "force.node",
                            "null",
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
