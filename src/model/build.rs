//! Assembly of the dimensionless [`System`] (eq. 1) from a validated [`ModelConfig`]: the top
//! of the model layer, above [`super::beam`] (FE matrices), [`super::modes`] (eigenproblem),
//! [`super::sdof`] and [`super::validate`].

use super::config::{BeamConfig, ContactConfig, ForceConfig, ModelConfig, ModelKind, Omega0};
use super::supports_config::attach_supports;
use super::validate::show;
use super::{beam, invalid, modes, sdof, ModelError, System};
use nalgebra::DVector;

/// The window `[w1 / 1e3, w1 * 1e3]` in rad/s that omega0 must lie in, for the fundamental
/// eigenfrequency `w1` of the beam without contact: farther, the dimensionless matrices are
/// scaled so far from 1 that the integrators' round-off tolerances no longer apply. Both ends
/// allowed.
pub fn omega0_window(w1: f64) -> (f64, f64) {
    (w1 * 1e-3, w1 * 1e3)
}

impl ModelConfig {
    /// Validate and assemble the dimensionless [`System`]: the structure (beam or s.d.o.f.),
    /// load 0, then the sites, extra loads and base excitation
    /// ([`super::supports_config::attach_supports`]).
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] for a value out of range (including an omega0 outside
    /// [`omega0_window`]), [`ModelError::Linalg`] if the assembled matrices cannot be factorized.
    pub fn build(&self) -> Result<System, ModelError> {
        self.validate()?;
        let mut sys = match self.model {
            ModelKind::Beam => beam_system(&self.beam, &self.contact, &self.force)
                .map_err(|e| ill_conditioned(&self.beam, e))?,
            ModelKind::Sdof => sdof::build_system(&self.sdof),
        };
        attach_supports(self, &mut sys)?;
        Ok(sys)
    }
}

/// A factorization failure of a beam whose values are each in range says which values set the
/// conditioning (issue 18: it said only "linear algebra failure: mass matrix has a
/// non-positive eigenvalue ..." for `beam.length=6.4e-4` with `beam.elements=256`).
fn ill_conditioned(b: &BeamConfig, e: ModelError) -> ModelError {
    match e {
        ModelError::Linalg(m) => ModelError::Linalg(format!(
            "{m}: the beam's mass and stiffness matrices are too ill-conditioned to factorize in \
             f64 with these values together (element length beam.length / beam.elements = \
             {:e} m, beam.flexural_rigidity = {:e} N m^2, beam.density * beam.area = {:e} kg/m; \
             Table 1: 0.16 m, 24.9 N m^2, 0.6625 kg/m); move them toward Table 1 or use fewer elements",
            b.length / b.elements as f64,
            b.flexural_rigidity,
            b.density * b.area
        )),
        other => other,
    }
}

/// Assemble the dimensionless [`System`] of the beam (eq. 1) with load 0 (`force`) and no site
/// yet (the sites are attached by [`ModelConfig::build`]).
///
/// omega0 follows `b.omega0` ([`Omega0`]): the fundamental eigenfrequency of the beam without
/// contact, `sqrt(k1 / m)` (Appendix A), or a given value.
///
/// # Errors
/// [`ModelError::Linalg`] if the mass matrix is not positive definite;
/// [`ModelError::InvalidParameter`] for an omega0 farther than three decades from the
/// fundamental eigenfrequency.
pub fn beam_system(
    b: &BeamConfig,
    c: &ContactConfig,
    f: &ForceConfig,
) -> Result<System, ModelError> {
    let (m, k) = beam::assemble(b);
    let w1 = modes::eigenfrequencies(&m, &k)?[0];
    let mref = b.density * b.area * b.length;
    let omega0 = match b.omega0 {
        Omega0::FeFundamental => w1,
        Omega0::EquivalentSdof => (b.k1_equivalent / mref).sqrt(),
        Omega0::RadPerS(w) => w,
    };
    // Within three decades of the fundamental: farther, the dimensionless matrices are
    // scaled so far from 1 that the integrators' round-off tolerances no longer apply.
    let (lo, hi) = omega0_window(w1);
    if !(lo..=hi).contains(&omega0) {
        let key = match b.omega0 {
            Omega0::EquivalentSdof => "beam.k1_equivalent",
            _ => "beam.omega0",
        };
        // The bounds in Rust's shortest round-trip form, so that the printed bounds are
        // accepted (issue 18: `{:.4e}` printed the upper one rounded up, and refused it).
        return Err(invalid(
            key,
            show(omega0),
            format!("an omega0 in [{lo:e}, {hi:e}] rad/s (1e-3 to 1e3 times the fundamental eigenfrequency {w1:.4} rad/s)"),
        ));
    }
    let mref = b.density * b.area * b.length;
    let load = beam::load_vector(b, f)?;
    let damping = (&m * b.c_m + &k * b.c_k) / (mref * omega0);
    let n = m.nrows();
    Ok(System {
        mass: &m / mref,
        damping,
        stiffness: &k / (mref * omega0 * omega0),
        force: load / (mref * omega0 * omega0 * c.gap_m),
        force_sin: DVector::zeros(n),
        base: DVector::zeros(n),
        sites: Vec::new(),
        omega0,
        x0: c.gap_m,
    })
}
