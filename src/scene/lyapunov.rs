//! `lyapunov`: the largest Lyapunov exponent of the Poincaré map (chaos as a number: > 0 on
//! the paper's chaotic attractor at 6.515), `vibroimpact lyapunov`.

use super::checks::check_positive as check_omega;
use super::initial::{initial_state_for, InitialState};
use super::report::{line, report, Outputs, Run};
use super::SceneError;
use crate::model::ModelConfig;
use crate::poincare::{PoincareMap, SectionKind, Verdict};
use serde::{Deserialize, Serialize};

fn default_lyapunov_section() -> SectionKind {
    SectionKind::Stroboscopic
}
fn default_lyapunov_transient() -> usize {
    300
}
fn default_lyapunov_iterates() -> usize {
    2000
}

/// `lyapunov`: the largest Lyapunov exponent of the Poincaré map
/// ([`crate::poincare::largest_lyapunov`]): positive on a chaotic attractor (the paper's
/// "chaos at 6.515", Section 6.1), `ln |mu_max|` per iterate on a stable periodic orbit.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
#[serde(deny_unknown_fields)]
pub struct LyapunovTask {
    /// Forcing frequency omega, in [1e-4, 1e4].
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub omega: f64,
    /// Section: time (Sigma_t, per forcing period) or impact (Sigma, per impact).
    #[serde(default = "default_lyapunov_section")]
    #[cfg_attr(
        feature = "cli",
        arg(long, value_enum, default_value_t = default_lyapunov_section())
    )]
    pub section: SectionKind,
    /// Map iterates before the tangent vector starts, 0..=1e7.
    #[serde(default = "default_lyapunov_transient")]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = default_lyapunov_transient())
    )]
    pub transient: usize,
    /// Map iterates averaged, 2..=1e7.
    #[serde(default = "default_lyapunov_iterates")]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = default_lyapunov_iterates())
    )]
    pub iterates: usize,
    /// Start state (default: from rest; give a state on a branch to measure its attractor; the
    /// command line reads it from the `--initial` file).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub initial: Option<InitialState>,
}

impl LyapunovTask {
    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<(), SceneError> {
        check_omega("omega", self.omega)?;
        let bad = |key: &str, v: usize, allowed: &str| SceneError::invalid(key, v, allowed);
        if self.transient > 10_000_000 {
            return Err(bad(
                "transient",
                self.transient,
                "an integer in 0..=10000000",
            ));
        }
        if !(2..=10_000_000).contains(&self.iterates) {
            return Err(bad("iterates", self.iterates, "an integer in 2..=10000000"));
        }
        Ok(())
    }
}

/// Report of the `lyapunov` task.
#[derive(Debug, Clone, Serialize)]
pub struct LyapunovReport {
    /// Forcing frequency.
    pub omega: f64,
    /// Section used.
    pub section: SectionKind,
    /// The estimate (exponent per map iterate, its first half, iterates, switches).
    pub estimate: crate::poincare::LyapunovEstimate,
    /// What it says ([`crate::poincare::LyapunovEstimate::verdict`]: `chaotic` only when the
    /// exponent exceeds twice its spread between the halves of the run).
    pub verdict: Verdict,
}

/// Run the `lyapunov` task.
///
/// # Errors
/// Bad input ([`SceneError`]) or a failed map iterate (for example no impact on Sigma).
pub fn run_lyapunov(cfg: &ModelConfig, t: &LyapunovTask) -> Result<LyapunovReport, crate::Error> {
    t.validate()?;
    let sys = cfg.build()?;
    let mut map = PoincareMap::new(&sys, t.omega, t.section)?;
    let mut start = initial_state_for(cfg, &sys, t.omega, t.initial.as_ref())?;
    map.to_section(&mut start)?;
    let estimate = crate::poincare::largest_lyapunov(&mut map, &start, t.transient, t.iterates)?;
    Ok(LyapunovReport {
        omega: t.omega,
        section: t.section,
        verdict: estimate.verdict(),
        estimate,
    })
}

fn text(r: &LyapunovReport) -> String {
    let mut out = String::new();
    let per = match r.section {
        SectionKind::Stroboscopic => "forcing period",
        SectionKind::Impact => "impact on Sigma",
    };
    line!(
        out,
        "omega = {}: largest Lyapunov exponent {:.6} per {per} over {} iterates (first half {:.6}): {}",
        r.omega,
        r.estimate.exponent,
        r.estimate.iterates,
        r.estimate.first_half,
        match r.verdict {
            Verdict::Chaotic => "chaotic".to_string(),
            Verdict::Attracting => "not chaotic (an attracting orbit)".to_string(),
            Verdict::Unresolved => format!(
                "not resolved (zero within twice the spread {:.2e} between the halves: a torus, or more iterates needed)",
                r.estimate.sigma()
            ),
            Verdict::Linear => "not chaotic (no contact switch over the iterates: linear motion, the exponent is its slowest modal decay)".to_string(),
        }
    );
    out
}
report!(LyapunovReport, text, pretty);

/// Run the `lyapunov` task (it writes no file).
///
/// # Errors
/// As [`run_lyapunov`].
pub fn prepare(cfg: &ModelConfig, t: &LyapunovTask, quiet: bool) -> Result<Run, crate::Error> {
    // Up to 2e7 map iterates: a bar over them on a terminal (`largest_lyapunov` reports).
    let bar = crate::files::progress::Progress::fraction(
        &format!("{} + {} iterates", t.transient, t.iterates),
        quiet,
    );
    let r = run_lyapunov(cfg, t);
    drop(bar);
    Ok(Run::new(r?, Outputs::default()))
}
