//! `orbit` on a multi-site model (issue 14): the periodic orbit by the globalized Newton of
//! [`crate::orbit::multi`] on Sigma_t or on the impact section of any face (`face`: `K+` /
//! `K-`), its Floquet multipliers, the impacts and the work-rate of every face (eq. 8-9 per face,
//! [`crate::wear::multi::orbit_work_rates`]), and the mirror orbit only where the model is mirror
//! symmetric. Reached through [`super::supported::run_supported`] for a multi-site model, and for
//! the paper's model when `face` is given (its one-site path has no section on site 2's face).

use super::orbit::OrbitTask;
use super::report::{Outputs, Report, Run};
use super::supported::{face_name, start};
use super::SceneError;
use crate::integrate::multi::MultiState;
use crate::model::supports::{Side, Supported};
use crate::model::ModelConfig;
use crate::orbit::multi::{mirror_start, solve_on, MultiOrbit};
use crate::orbit::{NewtonSettings, ShootInfo};
use crate::poincare::multi::{MultiMap, MultiSection};
use crate::poincare::SectionKind;
use serde::Serialize;

/// Parse a face `K+` / `K-` (site index from 0, as `contacts.K`) against `sup`.
///
/// # Errors
/// [`SceneError::InvalidValue`] naming `face`: not of the form, a site past the end, a face the
/// site does not have.
pub fn parse_face(raw: &str, sup: &Supported) -> Result<(usize, Side), SceneError> {
    let allowed = || {
        let faces: Vec<String> = sup
            .sites
            .iter()
            .enumerate()
            .flat_map(|(k, s)| {
                [(Side::Pos, '+'), (Side::Neg, '-')]
                    .into_iter()
                    .filter(move |(side, _)| s.face(*side).is_some())
                    .map(move |(_, c)| format!("{k}{c}"))
            })
            .collect();
        format!("a face of the model: {}", faces.join(", "))
    };
    let t = raw.trim();
    let (num, side) = match t.chars().last() {
        Some('+') => (&t[..t.len() - 1], Side::Pos),
        Some('-') => (&t[..t.len() - 1], Side::Neg),
        _ => return Err(SceneError::invalid("face", raw, allowed())),
    };
    let site: usize = num
        .parse()
        .map_err(|_| SceneError::invalid("face", raw, allowed()))?;
    match sup.sites.get(site) {
        Some(s) if s.face(side).is_some() => Ok((site, side)),
        _ => Err(SceneError::invalid("face", raw, allowed())),
    }
}

/// The section of `t` on `sup`: Sigma_t for `section = time`; for `impact`, the face `t.face`,
/// or site 0's positive face (the paper's site 1), or its negative face when it has no positive.
///
/// # Errors
/// As [`parse_face`].
pub fn section_of(t: &OrbitTask, sup: &Supported) -> Result<MultiSection, SceneError> {
    match t.section {
        SectionKind::Stroboscopic => {
            if let Some(f) = &t.face {
                return Err(SceneError::invalid(
                    "face",
                    f,
                    "no face with section = time (the face chooses an impact section)",
                ));
            }
            Ok(MultiSection::Stroboscopic)
        }
        SectionKind::Impact => {
            let (site, side) = match &t.face {
                Some(f) => parse_face(f, sup)?,
                None => {
                    let s0 = &sup.sites[0];
                    (
                        0,
                        if s0.pos.is_some() {
                            Side::Pos
                        } else {
                            Side::Neg
                        },
                    )
                }
            };
            Ok(MultiSection::Impact { site, side })
        }
    }
}

/// One face of a multi-site orbit in the report.
#[derive(Debug, Clone, Serialize)]
pub struct FaceReport {
    /// `site K +` / `site K -`.
    pub face: String,
    /// Impacts (engaging switches) per orbit period.
    pub impacts: usize,
    /// Their impact velocities (dimensionless, in time order).
    pub velocities: Vec<f64>,
    /// Mean work-rate of the face along the orbit (eq. 9, per unit tau, dimensionless as in
    /// `wear`).
    pub work_rate: f64,
}

/// Report of `orbit` on a multi-site model (`vibroimpact orbit --json`).
#[derive(Debug, Clone, Serialize)]
pub struct MultiOrbitReport {
    /// True when Newton converged (otherwise the command fails with the error).
    pub converged: bool,
    /// Forcing frequency.
    pub omega: f64,
    /// Section: `time` or `impact:K+` / `impact:K-`.
    pub section: String,
    /// Forcing periods `n` the orbit spans.
    pub period: u64,
    /// Map iterates `k`.
    pub k: usize,
    /// Newton iterations taken (the final residual is the next field).
    pub newton_iterations: usize,
    /// Final residual `|F|_inf`.
    pub residual: f64,
    /// Every multiplier inside the unit circle.
    pub stable: bool,
    /// Largest multiplier modulus.
    pub spectral_radius: f64,
    /// Floquet multipliers `[re, im]`, by decreasing modulus.
    pub multipliers: Vec<[f64; 2]>,
    /// The orbit is its own mirror image; `null` when the model is not mirror symmetric.
    pub symmetric: Option<bool>,
    /// The fixed point: tau, displacements, velocities.
    pub start: MultiStateReport,
    /// Every face of the model.
    pub faces: Vec<FaceReport>,
    /// The mirror orbit (`mirror = true`, symmetric models only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mirror: Option<Box<MultiOrbitReport>>,
}

/// A state of a multi-site model in a report.
#[derive(Debug, Clone, Serialize)]
pub struct MultiStateReport {
    /// Dimensionless time.
    pub tau: f64,
    /// Displacements.
    pub x: Vec<f64>,
    /// Velocities.
    pub v: Vec<f64>,
    /// Engaged faces.
    pub engaged: Vec<String>,
}

fn state_report(sup: &Supported, s: &MultiState, tp: f64) -> MultiStateReport {
    let n = sup.ndof();
    MultiStateReport {
        tau: s.time.tau(tp),
        x: s.y.rows(0, n).iter().copied().collect(),
        v: s.y.rows(n, n).iter().copied().collect(),
        engaged: sup
            .engaged(s.faces)
            .map(|(k, side, _)| face_name(k, side))
            .collect(),
    }
}

fn orbit_report(
    sup: &Supported,
    o: &MultiOrbit,
    info: &ShootInfo,
    tp: f64,
) -> Result<MultiOrbitReport, crate::Error> {
    let rates = crate::wear::multi::orbit_work_rates(sup, o)?;
    let mut faces = Vec::new();
    for (k, site) in sup.sites.iter().enumerate() {
        for side in [Side::Pos, Side::Neg] {
            if site.face(side).is_some() {
                let v = o.impact_velocities(k, side);
                faces.push(FaceReport {
                    face: face_name(k, side),
                    impacts: v.len(),
                    velocities: v,
                    work_rate: rates[k][side.offset()],
                });
            }
        }
    }
    Ok(MultiOrbitReport {
        converged: true,
        omega: o.omega,
        section: o.section.label(),
        period: o.periods,
        k: o.k,
        newton_iterations: info.iterations,
        residual: info.residual,
        stable: o.stable(),
        spectral_radius: o.spectral_radius(),
        multipliers: o.multipliers.iter().map(|m| [m.re, m.im]).collect(),
        symmetric: o.symmetric,
        start: state_report(sup, &o.start, tp),
        faces,
        mirror: None,
    })
}

/// Run `orbit` on `sup` (assembled from `cfg` and the supports keys).
///
/// # Errors
/// Bad input (the face, the initial state, `mirror` on a model that is not mirror symmetric);
/// the orbit's numerical failure with its cause (no convergence, singular Newton matrix).
pub fn run_orbit_multi(
    cfg: &ModelConfig,
    sup: &Supported,
    t: &OrbitTask,
) -> Result<MultiOrbitReport, crate::Error> {
    t.validate()?;
    let section = section_of(t, sup)?;
    if t.mirror && !sup.is_mirror_symmetric() {
        return Err(SceneError::invalid(
            "mirror",
            true,
            "false: the model is not mirror symmetric (a site's two faces differ), so no orbit has a mirror twin",
        )
        .into());
    }
    let mut map = MultiMap::new(sup, t.omega, section)?;
    let tp = map.period();
    let mut g = start(cfg, sup, t.omega, t.initial.as_ref())?;
    map.to_section(&mut g)?;
    map.iterate(&mut g, t.transient, false, |_| {})?;
    let newton = NewtonSettings::default();
    let (o, info) = solve_on(&mut map, &g, t.period, &newton)?;
    let mut r = orbit_report(sup, &o, &info, tp)?;
    if t.mirror {
        let ms = mirror_start(&mut map, &o)?;
        let mut mmap = MultiMap::new(sup, t.omega, section.mirror())?;
        let (mo, minfo) = solve_on(&mut mmap, &ms, t.period, &newton)?;
        r.mirror = Some(Box::new(orbit_report(sup, &mo, &minfo, tp)?));
    }
    Ok(r)
}

fn text_of(r: &MultiOrbitReport, out: &mut String) {
    use std::fmt::Write;
    let _ = writeln!(
        out,
        "orbit at omega = {} on {} ({} map iterate(s), {} forcing period(s)): Newton {} iterations, residual {:.2e}",
        r.omega, r.section, r.k, r.period, r.newton_iterations, r.residual
    );
    let _ = writeln!(
        out,
        "{}, largest |multiplier| {:.6}{}",
        if r.stable { "stable" } else { "unstable" },
        r.spectral_radius,
        match r.symmetric {
            Some(true) => ", symmetric",
            Some(false) => ", asymmetric",
            None => " (the model is not mirror symmetric)",
        }
    );
    for m in &r.multipliers {
        let _ = writeln!(
            out,
            "  mu = {:+.6} {:+.6}i  |mu| = {:.6}",
            m[0],
            m[1],
            m[0].hypot(m[1])
        );
    }
    for f in &r.faces {
        let v: Vec<String> = f.velocities.iter().map(|v| format!("{v:.6}")).collect();
        let _ = writeln!(
            out,
            "  {}: {} impact(s) per orbit [{}], work-rate {:.6e}",
            f.face,
            f.impacts,
            v.join(", "),
            f.work_rate
        );
    }
}

impl Report for MultiOrbitReport {
    fn text(&self) -> String {
        let mut s = String::new();
        text_of(self, &mut s);
        if let Some(m) = &self.mirror {
            s.push_str("mirror orbit:\n");
            text_of(m, &mut s);
        }
        s
    }
    fn json(&self) -> serde_json::Result<String> {
        serde_json::to_string(self)
    }
}

/// `orbit` on a multi-site model: the report, no files.
///
/// # Errors
/// As [`run_orbit_multi`].
pub fn prepare_orbit_multi(
    cfg: &ModelConfig,
    sup: &Supported,
    t: &OrbitTask,
) -> Result<Run, crate::Error> {
    Ok(Run::new(run_orbit_multi(cfg, sup, t)?, Outputs::default()))
}
