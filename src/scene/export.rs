//! `export`: the model's dimensionless matrices as one JSON document (`vibroimpact export`),
//! for cross-checks with other integrators (`validation/crosscheck/`).

use super::report::{Outputs, Report, Run};
use super::SceneError;
use crate::model::ModelConfig;
use serde::Serialize;

/// The dimensionless system of a model (`vibroimpact export --json`): the matrices of eq. (1)
/// in the scaling of [`crate::model`] (`M / m`, `C / (m omega0)`, `K / (m omega0^2)`,
/// `f = F / (m omega0^2 X0)`), for cross-checks with other integrators
/// (`validation/crosscheck/`). Matrices are row-major lists of rows.
///
/// The paper's rod (one site, two faces of equal stiffness and dashpot, no phased load, no base
/// excitation) gives the one-contact document (`contact_dof`, `contact_stiffness`,
/// `contact_damping`, `gap1`, `gap2`); any other model the sites document (`force_sin`, `base`,
/// `sites`). Absent fields are not written.
#[derive(Debug, Clone, Serialize)]
pub struct ExportReport {
    /// Number of degrees of freedom `n`.
    pub ndof: usize,
    /// Mass matrix (n x n).
    pub mass: Vec<Vec<f64>>,
    /// Damping matrix without contact (n x n); an engaged face adds its dashpot on its dof's
    /// diagonal.
    pub damping: Vec<Vec<f64>>,
    /// Stiffness matrix without contact (n x n); an engaged face adds its stiffness.
    pub stiffness: Vec<Vec<f64>>,
    /// Cosine load `f`: the load is `force cos(omega tau) + force_sin sin(omega tau)
    /// + omega^2 base cos(omega tau) (+ omega base_sin sin(omega tau))` (n).
    pub force: Vec<f64>,
    /// Sine load (phased loads) (sites document).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force_sin: Option<Vec<f64>>,
    /// Base excitation load per omega^2 (sites document).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub base: Option<Vec<f64>>,
    /// The base's sine load per omega, `omega base_sin sin(omega tau)` (`base.fixed_stops`
    /// only: the model is then in absolute coordinates; docs/supports.md, "Stops fixed in
    /// space").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub base_sin: Option<Vec<f64>>,
    /// The sites; an engaged positive face adds `-(k (x_d - gap) + c v_d)` on dof `d`, a negative
    /// face `-(k (x_d + gap) + c v_d)` (sites document).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sites: Option<Vec<ExportSite>>,
    /// Index of the contact dof in `x` (0-based) (one-contact document).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_dof: Option<usize>,
    /// Contact spring stiffness, dimensionless.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_stiffness: Option<f64>,
    /// Contact dashpot of an engaged spring, dimensionless (`c_k k_c / (m omega0)` with
    /// `contact.damping` on, 0 by default).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_damping: Option<f64>,
    /// Gap of site 1 (`x_c > gap1` engages site 1), units of X0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gap1: Option<f64>,
    /// Gap of site 2 (`x_c < -gap2` engages site 2), units of X0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gap2: Option<f64>,
    /// The modes `reduction.tolerance` chose (only with it; docs/supports.md, "Modal
    /// reduction").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reduction: Option<ExportReduction>,
    /// The reference frequency omega0 in rad/s (`tau = omega0 t`; 1 for the s.d.o.f. model).
    pub omega0: f64,
    /// The gap X0 in m (1 for the s.d.o.f. model).
    pub x0: f64,
}

/// The choice of `reduction.tolerance` in `export` ([`crate::model::reduction::ModeChoice`]).
#[derive(Debug, Clone, Serialize)]
pub struct ExportReduction {
    /// The fixed-interface modes kept.
    pub modes: usize,
    /// The largest relative eigenfrequency error below the band at that many modes.
    pub error: f64,
    /// The full model's eigenfrequencies checked (open and stiffest state, below the band).
    pub checked: usize,
}

/// One face in `export`.
#[derive(Debug, Clone, Serialize)]
pub struct ExportFace {
    /// Gap, units of X0 (negative: preload).
    pub gap: f64,
    /// Stiffness, dimensionless.
    pub stiffness: f64,
    /// Dashpot, dimensionless.
    pub damping: f64,
}

/// One site in `export`.
#[derive(Debug, Clone, Serialize)]
pub struct ExportSite {
    /// The site's dof in `x` (0-based).
    pub dof: usize,
    /// The positive face (engaged while `x_d > gap`), or null.
    pub pos: Option<ExportFace>,
    /// The negative face (engaged while `x_d < -gap`), or null.
    pub neg: Option<ExportFace>,
}

/// Build the model and export its dimensionless [`ExportReport`].
///
/// # Errors
/// [`SceneError`] from an invalid configuration.
pub fn run_export(cfg: &ModelConfig) -> Result<ExportReport, SceneError> {
    // A reduced model is built once, with the modes `reduction.tolerance` chose.
    let (sys, choice) = match cfg.build_reduction()? {
        Some((red, choice)) => (red.system, choice),
        None => (cfg.build()?, None),
    };
    let rows = |m: &nalgebra::DMatrix<f64>| {
        (0..m.nrows())
            .map(|i| m.row(i).iter().copied().collect())
            .collect()
    };
    let s0 = sys.sites[0];
    let one_contact = match (s0.pos, s0.neg) {
        (Some(p), Some(n)) => {
            sys.sites.len() == 1
                && p.stiffness == n.stiffness
                && p.damping == n.damping
                && !sys.has_phased_load()
        }
        _ => false,
    };
    let face = |f: Option<crate::model::Face>| {
        f.map(|f| ExportFace {
            gap: f.gap,
            stiffness: f.stiffness,
            damping: f.damping,
        })
    };
    let (pos, neg) = (s0.pos, s0.neg);
    let gap = |f: Option<crate::model::Face>| f.map(|f| f.gap);
    let reduction = choice.map(|c| ExportReduction {
        modes: c.modes,
        error: c.error,
        checked: c.checked,
    });
    Ok(ExportReport {
        ndof: sys.ndof(),
        mass: rows(&sys.mass),
        damping: rows(&sys.damping),
        stiffness: rows(&sys.stiffness),
        force: sys.force.iter().copied().collect(),
        force_sin: (!one_contact).then(|| sys.force_sin.iter().copied().collect()),
        base: (!one_contact).then(|| sys.base.iter().copied().collect()),
        base_sin: sys
            .has_base_sine()
            .then(|| sys.base_sin.iter().copied().collect()),
        sites: (!one_contact).then(|| {
            sys.sites
                .iter()
                .map(|s| ExportSite {
                    dof: s.dof,
                    pos: face(s.pos),
                    neg: face(s.neg),
                })
                .collect()
        }),
        contact_dof: one_contact.then_some(s0.dof),
        contact_stiffness: pos.filter(|_| one_contact).map(|f| f.stiffness),
        contact_damping: pos.filter(|_| one_contact).map(|f| f.damping),
        gap1: gap(pos).filter(|_| one_contact),
        gap2: gap(neg).filter(|_| one_contact),
        reduction,
        omega0: sys.omega0,
        x0: sys.x0,
    })
}

/// `export` prints its JSON document with and without `--json`.
impl Report for ExportReport {
    fn text(&self) -> String {
        format!("{}\n", serde_json::to_string(self).unwrap_or_default())
    }
    fn json(&self) -> serde_json::Result<String> {
        serde_json::to_string(self)
    }
}

/// Run the `export` task (it writes no file).
///
/// # Errors
/// As [`run_export`].
pub fn prepare(cfg: &ModelConfig) -> Result<Run, crate::Error> {
    Ok(Run::new(run_export(cfg)?, Outputs::default()))
}
