//! `orbit`: a periodic orbit (fixed point of `P^k`) by Newton from a transient or a given
//! state, with its Floquet multipliers and optionally its mirror orbit (`vibroimpact orbit`).
//! Any model, on Sigma_t or the impact section of any face; the paper's rod on its Sigma keeps
//! its documented report, any other model (or a face given) adds every face's impacts and
//! work-rate (eq. 9).

use super::checks::{check_k, check_positive as check_omega, face_of, require_mirror};
use super::initial::{initial_state_for, InitialState, StateReport};
use super::naming::face_label;
use super::report::{line, report, Outputs, Run};
use super::SceneError;
use crate::model::{ModelConfig, System};
use crate::orbit::{
    explain_start, mirror_start, solve, transient_guess, NewtonSettings, Orbit, ShootInfo,
};
use crate::poincare::{PoincareMap, Section, SectionKind};
use serde::{Deserialize, Serialize};

fn default_k() -> usize {
    1
}
fn default_transient() -> usize {
    300
}
fn default_starts() -> usize {
    64
}

/// `orbit`: a periodic orbit by Newton from a transient (or a given state).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
#[serde(deny_unknown_fields)]
pub struct OrbitTask {
    /// Forcing frequency omega, in [1e-4, 1e4].
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub omega: f64,
    /// Section: impact (Sigma, eq. 2) or time (Sigma_t, eq. 14).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, value_enum, default_value_t))]
    pub section: SectionKind,
    /// Map iterates k: impacts on Sigma per orbit, or forcing periods on Sigma_t.
    #[serde(default = "default_k")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = default_k()))]
    pub period: usize,
    /// Map iterates of the transient before Newton, 0..=1e7.
    #[serde(default = "default_transient")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = default_transient()))]
    pub transient: usize,
    /// Start state (default: from rest; the command line reads it from the `--initial` file).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub initial: Option<InitialState>,
    /// Also report the mirror orbit (x -> -x, tau -> tau + T/2), built by symmetry.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub mirror: bool,
    /// Impact section on this face, `K+` or `K-` (site K of `contacts.K`, from 0; default: site
    /// 0's positive face, the paper's Sigma, or its negative face when it has none); the report
    /// then lists every face.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub face: Option<String>,
    /// A census instead of one orbit: every orbit of 1..=period map iterates found by Newton
    /// from the transient's points, a window of states around it and those states settled
    /// (docs/orbits.md, "Orbits without a start"); `transient` <= 1e5 then.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub search: bool,
    /// Window starts of the census, 1..=4096.
    #[serde(default = "default_starts")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = default_starts()))]
    pub starts: usize,
}

impl OrbitTask {
    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<(), SceneError> {
        check_omega("omega", self.omega)?;
        super::checks::check_transient(self.transient)?;
        if let (Some(f), SectionKind::Stroboscopic) = (&self.face, self.section) {
            return Err(SceneError::invalid(
                "face",
                f,
                "no face with section = time (the face chooses an impact section)",
            ));
        }
        if self.search {
            super::census::check_census(self.starts, self.transient)?;
            if self.mirror {
                return Err(SceneError::invalid(
                    "mirror",
                    "true",
                    "false with search (the census lists every mirror twin)",
                ));
            }
        }
        check_k(self.period)
    }
}

/// One face of an orbit in the report (models beyond the paper's rod, or a face given).
#[derive(Debug, Clone, Serialize)]
pub struct FaceReport {
    /// `site K +` / `site K -` (`site 1` / `site 2` for the paper's rod).
    pub face: String,
    /// Impacts (engaging switches) per orbit period.
    pub impacts: usize,
    /// Their impact velocities (dimensionless, in time order).
    pub velocities: Vec<f64>,
    /// Mean work-rate of the face along the orbit (eq. 9, per unit tau, units `k X0^2`).
    pub work_rate: f64,
}

/// Every face of `o` with its impacts and work-rate.
fn face_reports(
    sys: &System,
    map: &mut PoincareMap,
    o: &Orbit,
) -> Result<Vec<FaceReport>, crate::Error> {
    let w = crate::wear::orbit_work(map, o)?;
    Ok(sys
        .faces()
        .map(|f| {
            let v = o.impact_velocities(f);
            FaceReport {
                face: face_label(sys, f),
                impacts: v.len(),
                velocities: v,
                work_rate: w.rate(f),
            }
        })
        .collect())
}

/// Report of the `orbit` task (`vibroimpact orbit --json`).
#[derive(Debug, Clone, Serialize)]
pub struct OrbitReport {
    /// True when Newton converged (otherwise the command fails with the error).
    pub converged: bool,
    /// Forcing frequency.
    pub omega: f64,
    /// Section used.
    pub section: SectionKind,
    /// Forcing periods `n` the orbit spans.
    pub period: u64,
    /// Map iterates `k`.
    pub k: usize,
    /// Impacts on Sigma (site 1) per orbit period.
    pub impacts_per_period: usize,
    /// Impact velocities on Sigma along the orbit.
    pub section_velocities: Vec<f64>,
    /// Impact velocities on site 2 along the orbit.
    pub site2_velocities: Vec<f64>,
    /// The fixed point as a state.
    pub state: StateReport,
    /// Floquet multipliers `[re, im]` by decreasing modulus.
    pub multipliers: Vec<[f64; 2]>,
    /// Largest multiplier modulus.
    pub spectral_radius: f64,
    /// All multipliers inside the unit circle.
    pub stable: bool,
    /// The orbit is its own mirror image.
    pub symmetric: bool,
    /// Final Newton residual `|F|_inf`.
    pub residual: f64,
    /// Newton iterations.
    pub iterations: usize,
    /// The mirror orbit's impact velocities on Sigma (when asked and the orbit is asymmetric).
    pub mirror_section_velocities: Option<Vec<f64>>,
    /// The section's label (`impact:0+`, `time`), for a model beyond the paper's rod or a face
    /// given (absent otherwise, as every field below).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub section_label: Option<String>,
    /// Every face: impacts, velocities and work-rate per orbit period.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub faces: Option<Vec<FaceReport>>,
    /// The mirror orbit's faces (when asked and the orbit is asymmetric).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mirror_faces: Option<Vec<FaceReport>>,
    /// Whether the model is mirror symmetric (for the text of a model beyond the paper's rod).
    #[serde(skip)]
    pub model_symmetric: bool,
}

fn orbit_report(o: &Orbit, info: ShootInfo, omega: f64, tp: f64) -> OrbitReport {
    OrbitReport {
        converged: true,
        omega,
        section: o.section.kind(),
        period: o.periods,
        k: o.k,
        impacts_per_period: o.impacts(),
        section_velocities: o.section_velocities.clone(),
        site2_velocities: o.mirror_velocities.clone(),
        state: StateReport::of(&o.start, tp),
        multipliers: o.multipliers.iter().map(|m| [m.re, m.im]).collect(),
        spectral_radius: o.spectral_radius(),
        stable: o.stable(),
        symmetric: o.symmetric,
        residual: info.residual,
        iterations: info.iterations,
        mirror_section_velocities: None,
        section_label: None,
        faces: None,
        mirror_faces: None,
        model_symmetric: true,
    }
}

/// Run the `orbit` task.
///
/// # Errors
/// Bad input ([`SceneError`]) or a failed solve ([`crate::Error::Orbit`]).
pub fn run_orbit(cfg: &ModelConfig, t: &OrbitTask) -> Result<OrbitReport, crate::Error> {
    t.validate()?;
    let sys = cfg.build()?;
    let face = face_of(&sys, t.face.as_deref())?;
    if t.mirror {
        require_mirror(&sys, "mirror")?;
    }
    let section = Section::of(t.section, face, &sys)?;
    let mut map = PoincareMap::on(&sys, t.omega, section)?;
    let start = initial_state_for(cfg, &sys, t.omega, t.initial.as_ref())?;
    let guess = transient_guess(&mut map, &start, t.transient)?;
    let (o, info) = solve(&mut map, &guess, t.period, &NewtonSettings::default()).map_err(|e| {
        explain_start(
            &mut map,
            &guess,
            t.period,
            t.transient,
            t.initial.is_none(),
            e,
        )
    })?;
    let mut r = orbit_report(&o, info, t.omega, map.period());
    let detail = !sys.paper_form() || face.is_some();
    if detail {
        r.section_label = Some(section.label());
        r.faces = Some(face_reports(&sys, &mut map, &o)?);
        r.model_symmetric = sys.is_mirror_symmetric();
    }
    if t.mirror && !o.symmetric {
        // The mirror orbit on the same section (the paper's "mirror orbit on Sigma": its
        // impacts on this face are the original's on the mirror face); an orbit that never
        // impacts the mirror face has a twin that never impacts this one: that twin is solved
        // on the mirror section, and its impacts on this face (none) reported.
        let same = mirror_start(&mut map, &o)
            .and_then(|m| solve(&mut map, &m, o.k, &NewtonSettings::default()));
        let (om, mut mmap, on_this_face) = match same {
            Ok((om, _)) => (om, map, true),
            Err(_) => {
                let mut mmap = PoincareMap::on(&sys, t.omega, section.mirror())?;
                let m = mirror_start(&mut mmap, &o)?;
                let (om, _) = solve(&mut mmap, &m, o.k, &NewtonSettings::default())?;
                (om, mmap, false)
            }
        };
        if detail {
            r.mirror_faces = Some(face_reports(&sys, &mut mmap, &om)?);
        }
        r.mirror_section_velocities = Some(if on_this_face {
            om.section_velocities
        } else {
            om.mirror_velocities
        });
    }
    Ok(r)
}

/// The text of a model beyond the paper's rod (or a face given): the section, every face.
fn faces_text(r: &OrbitReport, faces: &[FaceReport], out: &mut String) {
    line!(
        out,
        "orbit at omega = {} on {} ({} map iterate(s), {} forcing period(s)): Newton {} iterations, residual {:.2e}",
        r.omega,
        r.section_label.as_deref().unwrap_or(""),
        r.k,
        r.period,
        r.iterations,
        r.residual
    );
    line!(
        out,
        "{}, largest |multiplier| {:.6}{}",
        if r.stable { "stable" } else { "unstable" },
        r.spectral_radius,
        match (r.model_symmetric, r.symmetric) {
            (true, true) => ", symmetric",
            (true, false) => ", asymmetric",
            (false, _) => " (the model is not mirror symmetric)",
        }
    );
    for m in &r.multipliers {
        line!(
            out,
            "  mu = {:+.6} {:+.6}i  |mu| = {:.6}",
            m[0],
            m[1],
            m[0].hypot(m[1])
        );
    }
    face_lines(faces, out);
}

fn face_lines(faces: &[FaceReport], out: &mut String) {
    for f in faces {
        let v: Vec<String> = f.velocities.iter().map(|v| format!("{v:.6}")).collect();
        line!(
            out,
            "  {}: {} impact(s) per orbit [{}], work-rate {:.6e}",
            f.face,
            f.impacts,
            v.join(", "),
            f.work_rate
        );
    }
}

fn text(r: &OrbitReport) -> String {
    let mut out = String::new();
    if let Some(faces) = &r.faces {
        faces_text(r, faces, &mut out);
        if let Some(m) = &r.mirror_faces {
            line!(out, "mirror orbit:");
            face_lines(m, &mut out);
        }
        return out;
    }
    line!(
        out,
        "omega = {}, section = {:?}: period-{} orbit (k = {}), {} impact(s) on Sigma per period",
        r.omega,
        r.section,
        r.period,
        r.k,
        r.impacts_per_period
    );
    line!(
        out,
        "Newton: {} iterations, residual {:.2e}",
        r.iterations,
        r.residual
    );
    line!(
        out,
        "impact velocities on Sigma: {:?}",
        r.section_velocities
    );
    line!(
        out,
        "symmetric: {}, stable: {} (largest |multiplier| = {:.6})",
        r.symmetric,
        r.stable,
        r.spectral_radius
    );
    for m in r.multipliers.iter().take(6) {
        line!(
            out,
            "  multiplier {:+.6} {:+.6}i  |{:.6}|",
            m[0],
            m[1],
            m[0].hypot(m[1])
        );
    }
    if let Some(mv) = &r.mirror_section_velocities {
        line!(out, "mirror orbit: impact velocities on Sigma {:?}", mv);
    }
    out
}
report!(OrbitReport, text, pretty);

/// Run the `orbit` task (it writes no file); a census (`search`) shows a progress bar on a
/// terminal unless `quiet`.
///
/// # Errors
/// As [`run_orbit`].
pub fn prepare(cfg: &ModelConfig, t: &OrbitTask, quiet: bool) -> Result<Run, crate::Error> {
    if t.search {
        // The census reports the share of its starts solved (a terminal and not --quiet).
        let bar = crate::files::progress::Progress::fraction(
            &format!("the census' starts at omega {}", t.omega),
            quiet,
        );
        let r = run_census(cfg, t);
        drop(bar);
        return Ok(Run::new(r?, Outputs::default()));
    }
    Ok(Run::new(run_orbit(cfg, t)?, Outputs::default()))
}

/// Run `orbit --search`: the census of the orbits of `1..=period` map iterates.
///
/// # Errors
/// Bad input ([`SceneError`]) or a transient that never reaches the section.
pub fn run_census(
    cfg: &ModelConfig,
    t: &OrbitTask,
) -> Result<super::census::CensusReport, crate::Error> {
    t.validate()?;
    let sys = cfg.build()?;
    let face = face_of(&sys, t.face.as_deref())?;
    let section = Section::of(t.section, face, &sys)?;
    let mut map = PoincareMap::on(&sys, t.omega, section)?;
    let start = initial_state_for(cfg, &sys, t.omega, t.initial.as_ref())?;
    let s = super::census::settings(t.period, t.starts, t.transient);
    let c = crate::orbit::census(&mut map, &start, &s)?;
    Ok(super::census::census_report(&map, &c, t.period))
}
