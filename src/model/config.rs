//! Model configuration: plain data, deserialized from scene files, checked by
//! [`ModelConfig::validate`] (`model/validate.rs`) and assembled by [`ModelConfig::build`]
//! (`model/build.rs`). The sites beyond the `contact` shorthand, the extra loads and the base
//! excitation are the types of [`super::supports_config`] (plain data); nothing else of the
//! model is imported.
//!
//! Defaults are the paper's Table 1 (beam) and the s.d.o.f. parameters of Appendix A that
//! reproduce the paper's symmetry-breaking point (see `docs/scenes.md`).

use super::rod::{End, SpringConfig};
use super::supports_config::{gap_serde, BaseConfig, Gap, LoadConfig, SiteConfig};
use super::ModelError;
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
    /// The condition at node 0 ([`End`]; default [`End::Springs`]: `k_tra`, `k_rot`, the
    /// paper's rod).
    #[serde(skip_serializing_if = "End::is_springs")]
    pub end0: End,
    /// The condition at node `elements` ([`End`]; default [`End::Free`], the paper's rod).
    /// `springs` puts `k_tra` and `k_rot` there too.
    #[serde(skip_serializing_if = "End::is_free")]
    pub end1: End,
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
            end0: End::Springs,
            end1: End::Free,
        }
    }
}

/// Site 0, the paper's contact (Section 2): one node, two linear springs at `+x1 X0` (the
/// paper's site 1, the positive face) and `-x2 X0` (site 2, the negative face). More sites, and
/// per-face values of site 0, are [`ModelConfig::contacts`].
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
    /// Gap of site 1 (the positive face) in units of X0 (default 1): a number in
    /// `[1e-6, 1e6]`, zero or a negative number down to `-1e6` (a preload: the face is engaged
    /// at rest), or none (`"none"` / `null`: no stop on that side). Also `contacts.0.gap_pos`.
    #[serde(with = "gap_serde")]
    pub gap1: Gap,
    /// Gap of site 2 (the negative face), as `gap1` (default 1). Also `contacts.0.gap_neg`.
    #[serde(with = "gap_serde")]
    pub gap2: Gap,
    /// Contact damping switch (default `false`: undamped contact). When true, an engaged contact
    /// spring carries the Rayleigh stiffness-proportional damper `c_k k_c` (`beam.c_k` in s
    /// times `contact.stiffness` in N/m, a dashpot in N s/m) on the contact dof, so that the
    /// engaged state's damping matrix is `c_m M + c_k K_s` with `K_s` including `k_c`; when false
    /// the contact springs are purely elastic (`C = c_m M + c_k K` without `k_c`). The paper
    /// (Rayleigh damping) does not say which; the option lets the calibration test both.
    /// On the s.d.o.f. an engaged face then carries `2 zeta k` (the analogue of `c_k k`: the
    /// s.d.o.f.'s `C = 2 zeta K`). It is the default dashpot of every face of every site; a
    /// face's own `contacts.K.dashpot_pos` / `dashpot_neg` overrides it.
    pub damping: bool,
}

impl Default for ContactConfig {
    fn default() -> Self {
        ContactConfig {
            node: 3,
            stiffness: 123_750.0,
            gap_m: 1.25e-4,
            gap1: Some(1.0),
            gap2: Some(1.0),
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
    /// The stiffness ratio of the positive face alone (`sdof.w2_1`; default: `w2`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub w2_1: Option<f64>,
    /// The stiffness ratio of the negative face alone (`sdof.w2_2`; default: `w2`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub w2_2: Option<f64>,
}

impl Default for SdofConfig {
    fn default() -> Self {
        SdofConfig {
            zeta: 0.005,
            beta: 51.0997,
            w2: 132.7414,
            w2_1: None,
            w2_2: None,
        }
    }
}

/// A whole model: which kind, and every parameter of both kinds (scene key prefix in brackets).
///
/// The paper's rod is `contact` (site 0) and `force` (load 0); `contacts`, `loads` and `base`
/// add sites, per-face values, phased loads and base excitation (`docs/supports.md`). They are
/// left out of the serialized model when empty, so the paper's model serializes (and hashes,
/// `sweep::model_hash`) as it always has.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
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
    /// The sites (`contacts.K.*`): entry 0 refines the `contact` shorthand (its per-face
    /// stiffness and dashpots; its node and gaps are `contact.node`, `contact.gap1`,
    /// `contact.gap2`), entries K >= 1 are further sites. Empty for the paper's rod.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub contacts: Vec<SiteConfig>,
    /// Extra harmonic loads `A cos(omega tau - phase)` (`loads.K.*`, K >= 1; load 0 is `force` /
    /// `sdof.beta`). Empty by default.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub loads: Vec<LoadConfig>,
    /// Base excitation (`base.amplitude`; default none).
    #[serde(skip_serializing_if = "BaseConfig::is_none")]
    pub base: BaseConfig,
    /// Spring supports to ground at beam nodes (`supports.K.*`, K from 0; `super::rod`). Empty
    /// by default.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub supports: Vec<SpringConfig>,
    /// Gravity in m/s^2 along the deflection axis (`gravity`; default 0): the constant load
    /// `rho A g` N/m, whose static equilibrium is the rest state (`super::rod`).
    #[serde(skip_serializing_if = "is_zero")]
    pub gravity: f64,
    /// The modal reduction (`reduction.*`; default none: the full model). Left out of the
    /// serialized model when none.
    #[serde(skip_serializing_if = "ReductionConfig::is_full")]
    pub reduction: ReductionConfig,
}

/// The Craig-Bampton reduction of a beam ([`super::reduction`], `docs/supports.md`,
/// "Modal reduction"): every site's dof kept as a coordinate, with the static constraint modes
/// and the lowest `modes` fixed-interface modes, or as many as a requested `tolerance` on the
/// eigenfrequencies below `band` needs ([`super::reduction::choose_modes`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ReductionConfig {
    /// The fixed-interface modes kept (`reduction.modes`): 0 (the default) is the full model,
    /// else at most the free dofs without a site (`model::reduction::interior_dofs`).
    #[serde(skip_serializing_if = "is_zero_count")]
    pub modes: usize,
    /// `reduction.tolerance`: choose the modes instead, the fewest that keep every undamped
    /// eigenfrequency below `band` (open and stiffest contact state) within this relative
    /// error; in `[1e-8, 0.5]`, with `band` and without `modes`. Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// `reduction.band`: the frequency range of interest of `tolerance`, dimensionless omega
    /// (`Omega / omega0`) in `(0, 1e4]`. Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub band: Option<f64>,
    /// `reduction.residuals`: append to the modes the residual shapes, the part of each load's
    /// and each site's inertia's static response that the modes miss
    /// ([`super::reduction::residual_shapes`]; with `modes` = 0 the reduction is the sites and
    /// these shapes alone). Default false (plain Craig-Bampton).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub residuals: bool,
}

impl ReductionConfig {
    /// Whether this is the full model (`modes` = 0, no tolerance and no residual shapes).
    pub fn is_full(&self) -> bool {
        self.modes == 0 && self.tolerance.is_none() && !self.residuals
    }

    /// The reduction of the assembled full model `sys`: with `modes`, or with the modes
    /// [`super::reduction::choose_modes`] picks for `tolerance` and `band` (and that choice).
    ///
    /// # Errors
    /// As [`super::reduction::reduce`] and [`super::reduction::choose_modes`].
    pub fn reduce(
        &self,
        sys: &super::System,
    ) -> Result<
        (
            super::reduction::Reduction,
            Option<super::reduction::ModeChoice>,
        ),
        ModelError,
    > {
        use super::reduction::{choose_modes, reduce};
        match (self.tolerance, self.band) {
            (Some(t), Some(b)) => {
                let choice = choose_modes(sys, t, b, self.residuals)?;
                Ok((reduce(sys, choice.modes, self.residuals)?, Some(choice)))
            }
            _ => Ok((reduce(sys, self.modes, self.residuals)?, None)),
        }
    }
}

/// Whether a count is zero (left out of the serialized model).
fn is_zero_count(n: &usize) -> bool {
    *n == 0
}

/// Whether `x` is zero (a constant load left out of the serialized model).
fn is_zero(x: &f64) -> bool {
    *x == 0.0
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
