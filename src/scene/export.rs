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
#[derive(Debug, Clone, Serialize)]
pub struct ExportReport {
    /// Number of degrees of freedom `n`.
    pub ndof: usize,
    /// Mass matrix (n x n).
    pub mass: Vec<Vec<f64>>,
    /// Damping matrix without contact (n x n); an engaged spring adds `contact_damping` on the
    /// contact dof's diagonal.
    pub damping: Vec<Vec<f64>>,
    /// Stiffness matrix without contact (n x n).
    pub stiffness: Vec<Vec<f64>>,
    /// Harmonic load amplitude `f` in `f cos(omega tau)` (n).
    pub force: Vec<f64>,
    /// Index of the contact dof in `x` (0-based).
    pub contact_dof: usize,
    /// Contact spring stiffness, dimensionless.
    pub contact_stiffness: f64,
    /// Contact dashpot of an engaged spring, dimensionless (`c_k k_c / (m omega0)` with
    /// `contact.damping` on, 0 by default).
    pub contact_damping: f64,
    /// Gap of site 1 (`x_c > gap1` engages site 1), units of X0.
    pub gap1: f64,
    /// Gap of site 2 (`x_c < -gap2` engages site 2), units of X0.
    pub gap2: f64,
    /// The reference frequency omega0 in rad/s (`tau = omega0 t`; 1 for the s.d.o.f. model).
    pub omega0: f64,
    /// The gap X0 in m (1 for the s.d.o.f. model).
    pub x0: f64,
}

/// Build the model and export its dimensionless [`ExportReport`].
///
/// # Errors
/// [`SceneError`] from an invalid configuration.
pub fn run_export(cfg: &ModelConfig) -> Result<ExportReport, SceneError> {
    let sys = cfg.build()?;
    let rows = |m: &nalgebra::DMatrix<f64>| {
        (0..m.nrows())
            .map(|i| m.row(i).iter().copied().collect())
            .collect()
    };
    Ok(ExportReport {
        ndof: sys.ndof(),
        mass: rows(&sys.mass),
        damping: rows(&sys.damping),
        stiffness: rows(&sys.stiffness),
        force: sys.force.iter().copied().collect(),
        contact_dof: sys.contact.dof,
        contact_stiffness: sys.contact.stiffness,
        contact_damping: sys.contact.damping,
        gap1: sys.contact.gap1,
        gap2: sys.contact.gap2,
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
