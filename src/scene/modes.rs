//! `modes`: the FE eigenfrequencies of the beam without contact and, for comparison, the
//! continuous beam's with the same supports (`vibroimpact modes`); on the s.d.o.f. its natural
//! frequencies without contact and with each face engaged.

use super::report::{line, Outputs, Report, Run};
use super::SceneError;
use crate::model::{modes, ModelConfig, ModelKind};
use serde::{Deserialize, Serialize};

/// `modes`: the FE eigenfrequencies (and, for comparison, the continuous beam's).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModesTask {}

/// Report of the `modes` task (`vibroimpact modes --json`).
#[derive(Debug, Clone, Serialize)]
pub struct ModesReport {
    /// Number of elements.
    pub elements: usize,
    /// The fundamental FE eigenfrequency of the beam without contact, rad/s.
    pub fundamental_rad_s: f64,
    /// The time scale omega0 of eq. 1 in rad/s, as `beam.omega0` defines it (default
    /// `sqrt(k1 / m)` = 47.0665 rad/s; see [`crate::model::Omega0`]).
    pub omega0_rad_s: f64,
    /// The definition behind `omega0_rad_s`.
    pub omega0_definition: crate::model::Omega0,
    /// All FE eigenfrequencies in rad/s, ascending.
    pub frequencies_rad_s: Vec<f64>,
    /// `frequencies_rad_s / fundamental_rad_s`.
    pub ratios: Vec<f64>,
    /// `frequencies_rad_s / omega0_rad_s`: the eigenfrequencies in the dimensionless time of
    /// eq. 1 (compare with the forcing frequency omega).
    pub dimensionless: Vec<f64>,
    /// The first four eigenfrequencies of the continuous beam with the same end conditions,
    /// rad/s (empty with spring supports `supports.K`, which the closed form does not hold).
    pub continuous_rad_s: Vec<f64>,
}

/// Compute the [`ModesReport`] of a beam configuration.
///
/// # Errors
/// [`SceneError::InvalidValue`] if the beam is invalid or its matrices cannot be factorized.
pub fn run_modes(cfg: &ModelConfig) -> Result<ModesReport, SceneError> {
    cfg.validate_beam_only()?;
    // The modes use no contact and no load: omega0 is assembled with the default ones, the
    // contact at the tip (a node every element count has), so `contact.*` and `force.*` are
    // neither checked nor used (`modes --elements 1` must not fail on `contact.node = 3`).
    let mut beam_cfg = cfg.clone();
    beam_cfg.model = ModelKind::Beam;
    // The tip, or the last node whose deflection no end condition fixes.
    let node = (0..=cfg.beam.elements)
        .rev()
        .find(|&k| crate::model::rod::deflection_dof(&cfg.beam, k).is_some())
        .unwrap_or(cfg.beam.elements);
    beam_cfg.contact = crate::model::ContactConfig {
        node,
        ..Default::default()
    };
    beam_cfg.force = crate::model::ForceConfig::default();
    // The full beam's modes: a reduction is a model of the dynamics with its sites.
    beam_cfg.reduction = crate::model::ReductionConfig::default();
    // Assembled first: a factorization failure names the values that set the conditioning.
    let w0 = beam_cfg.build()?.omega0;
    let f = modes::supported_eigenfrequencies(&cfg.beam, &cfg.supports)?;
    let w1 = f[0];
    Ok(ModesReport {
        elements: cfg.beam.elements,
        fundamental_rad_s: w1,
        omega0_rad_s: w0,
        omega0_definition: cfg.beam.omega0,
        ratios: f.iter().map(|w| w / w1).collect(),
        dimensionless: f.iter().map(|w| w / w0).collect(),
        frequencies_rad_s: f,
        continuous_rad_s: if cfg.supports.is_empty() {
            modes::continuous_eigenfrequencies(&cfg.beam, 4)
        } else {
            Vec::new()
        },
    })
}

impl Report for ModesReport {
    fn text(&self) -> String {
        let r = self;
        let mut s = String::new();
        let def = match r.omega0_definition {
            crate::model::Omega0::FeFundamental => "fe_fundamental".to_string(),
            crate::model::Omega0::EquivalentSdof => "equivalent_sdof, sqrt(k1/m)".to_string(),
            crate::model::Omega0::RadPerS(_) => "given".to_string(),
        };
        line!(
            s,
            "FE beam, {} elements: fundamental {:.4} rad/s; omega0 = {:.4} rad/s ({def})",
            r.elements,
            r.fundamental_rad_s,
            r.omega0_rad_s
        );
        line!(
            s,
            "{:>4} {:>14} {:>10} {:>10} {:>16}",
            "mode",
            "FE (rad/s)",
            "ratio",
            "/ omega0",
            "continuous"
        );
        for (i, (w, q)) in r.frequencies_rad_s.iter().zip(&r.ratios).enumerate() {
            let c = r
                .continuous_rad_s
                .get(i)
                .map(|c| format!("{c:16.4}"))
                .unwrap_or_default();
            line!(
                s,
                "{:>4} {:>14.4} {:>10.4} {:>10.4} {}",
                i + 1,
                w,
                q,
                r.dimensionless[i],
                c
            );
        }
        s
    }
    fn json(&self) -> serde_json::Result<String> {
        serde_json::to_string_pretty(self)
    }
}

/// Report of the `modes` task on the s.d.o.f. (eq. A.1): its natural frequencies in units of
/// omega0 (the dimensionless time of eq. 1), without contact and with each face engaged.
#[derive(Debug, Clone, Serialize)]
pub struct SdofModesReport {
    /// `sqrt(k / m)` without contact: 1 by the scaling of Appendix A.
    pub free: f64,
    /// Per face (`0+`, `0-`), `sqrt((k1 + k_face) / m) = sqrt(w^2)` with that face engaged.
    pub engaged: Vec<(String, f64)>,
    /// The damping ratio `sdof.zeta`.
    pub zeta: f64,
}

/// Compute the [`SdofModesReport`] of an s.d.o.f. configuration.
///
/// # Errors
/// A model that does not build.
pub fn run_sdof_modes(cfg: &ModelConfig) -> Result<SdofModesReport, crate::Error> {
    let sys = cfg.build()?;
    let m = sys.mass[(0, 0)];
    let w = |st: crate::model::FaceSet| (sys.stiffness_in(st)[(0, 0)] / m).sqrt();
    Ok(SdofModesReport {
        free: w(crate::model::FaceSet::FREE),
        engaged: sys
            .faces()
            .map(|f| {
                (
                    f.to_string(),
                    w(crate::model::FaceSet::FREE.toggled_face(f)),
                )
            })
            .collect(),
        zeta: cfg.sdof.zeta,
    })
}

impl Report for SdofModesReport {
    fn text(&self) -> String {
        let mut s = String::new();
        line!(
            s,
            "s.d.o.f. (eq. A.1, frequencies in units of omega0): {:.4} without contact, damping ratio {}",
            self.free,
            self.zeta
        );
        for (f, w) in &self.engaged {
            line!(s, "  face {f} engaged: {w:.4}");
        }
        s
    }
    fn json(&self) -> serde_json::Result<String> {
        serde_json::to_string_pretty(self)
    }
}

/// Run the `modes` task (it writes no file): the beam's FE modes, or the s.d.o.f.'s
/// frequencies.
///
/// # Errors
/// As [`run_modes`] / [`run_sdof_modes`].
pub fn prepare(cfg: &ModelConfig) -> Result<Run, crate::Error> {
    if cfg.model == ModelKind::Sdof {
        return Ok(Run::new(run_sdof_modes(cfg)?, Outputs::default()));
    }
    Ok(Run::new(run_modes(cfg)?, Outputs::default()))
}
