//! `wear` on a multi-site model (issue 14): the start orbit on Sigma_t found as `orbit` finds it
//! ([`super::supported_orbit::run_orbit_multi`]: a transient from `initial`, then the orbit
//! Newton of [`crate::orbit::multi`]), the work-rate of every face on it (eq. 8-9 per face,
//! [`crate::wear::multi::orbit_work_rates`]) and the evolution of every face's gap while all
//! wear ([`crate::wear::multi::gap_evolution`], eq. 13 generalised, RK4 in the control face's
//! gap), with the incremental against the linear lifetime to each of `targets`.
//!
//! The control face (eq. 13's `x1`) is site 0's positive face (the paper's site 1), or its
//! negative face when it has none. Keys of [`WearTask`] this path does not do are refused with
//! exit 2 naming the key: `asymmetric` (the one-site branch switching), `orbits_at` (Fig. 16's
//! phase orbits), `svg`; `mirror` runs only on a mirror-symmetric model (as `orbit`).
//! `follow_unstable = false` (the default) ends the path at its first unstable point, as the
//! one-site `wear` does. Reached through [`super::supported::run_supported`].

use super::report::{line, Outputs, Report, Run};
use super::supported::{face_name, start};
use super::wear::WearTask;
use super::SceneError;
use crate::model::supports::{Side, Supported};
use crate::model::ModelConfig;
use crate::orbit::multi::{mirror_start, solve_on};
use crate::orbit::NewtonSettings;
use crate::poincare::multi::{MultiMap, MultiSection};
use crate::wear::multi::{gap_evolution, orbit_work_rates, MultiWearPath, MultiWearSettings};
use crate::wear::Lifetime;
use serde::Serialize;

/// One face at the start orbit.
#[derive(Debug, Clone, Serialize)]
pub struct WearFace {
    /// `site K +` / `site K -`.
    pub face: String,
    /// Its gap at the start (units of X0).
    pub gap: f64,
    /// Impact velocities on it along the start orbit (time order).
    pub velocities: Vec<f64>,
    /// Its work-rate `<w>_f` on the start orbit (eq. 9, per unit tau).
    pub work_rate: f64,
}

/// Report of `wear` on a multi-site model (`vibroimpact wear --json`).
#[derive(Debug, Clone, Serialize)]
pub struct MultiWearReport {
    /// Forcing frequency.
    pub omega: f64,
    /// The control face (its gap is the parameter, eq. 13's `x1`).
    pub control: String,
    /// Forcing periods of the start orbit (on Sigma_t).
    pub period: u64,
    /// Every face at the start orbit.
    pub faces: Vec<WearFace>,
    /// The path: per step the gaps and work-rates per site `[pos, neg]`, the wear time `T`,
    /// the spectral radius.
    #[serde(flatten)]
    pub path: MultiWearPath,
    /// Incremental against linear lifetime of the control face for each target gap
    /// (`linear = (target - g0) / <w>_ref^0`, paper Section 6.2.3).
    pub lifetimes: Vec<Lifetime>,
    /// CSV text (not serialized).
    #[serde(skip)]
    pub csv: Option<String>,
}

/// The faces of `sup` in report order (site by site, `+` then `-`).
fn faces(sup: &Supported) -> Vec<(usize, Side)> {
    let mut out = Vec::new();
    for (k, s) in sup.sites.iter().enumerate() {
        for side in [Side::Pos, Side::Neg] {
            if s.face(side).is_some() {
                out.push((k, side));
            }
        }
    }
    out
}

/// The wear time at control gap `x` on `path` by cubic Hermite interpolation of `T(g_ref)` with
/// `dT/dg_ref = 1 / <w>_ref` (as the one-site [`crate::wear::time_at`]).
fn time_at(path: &MultiWearPath, ctl: (usize, usize), x: f64) -> Option<f64> {
    let g = |s: &crate::wear::multi::MultiWearStep| s.gaps[ctl.0][ctl.1].unwrap_or(f64::NAN);
    let w = |s: &crate::wear::multi::MultiWearStep| s.rates[ctl.0][ctl.1];
    for p in path.steps.windows(2) {
        let (a, b) = (&p[0], &p[1]);
        let (lo, hi) = (g(a).min(g(b)), g(a).max(g(b)));
        if (lo..=hi).contains(&x) {
            let h = g(b) - g(a);
            if h == 0.0 {
                return Some(a.t);
            }
            let u = (x - g(a)) / h;
            let (h00, h10, h01, h11) = (
                2.0 * u.powi(3) - 3.0 * u * u + 1.0,
                u.powi(3) - 2.0 * u * u + u,
                -2.0 * u.powi(3) + 3.0 * u * u,
                u.powi(3) - u * u,
            );
            return Some(h00 * a.t + h10 * h / w(a) + h01 * b.t + h11 * h / w(b));
        }
    }
    path.steps
        .iter()
        .find(|s| (g(s) - x).abs() <= 1e-9 * x.abs().max(1.0))
        .map(|s| s.t)
}

/// Refuse the keys of `t` this path does not do (module docs).
fn refuse_unsupported(t: &WearTask, sup: &Supported) -> Result<(), SceneError> {
    let why = "not on a multi-site model (docs/supports.md, \"wear on several supports\")";
    if t.asymmetric {
        return Err(SceneError::invalid(
            "asymmetric",
            true,
            format!("false: {why}"),
        ));
    }
    if !t.orbits_at.is_empty() {
        return Err(SceneError::invalid(
            "orbits_at",
            format!("{:?}", t.orbits_at),
            format!("none: {why}"),
        ));
    }
    if let Some(s) = &t.svg {
        return Err(SceneError::invalid("svg", s, format!("none: {why}")));
    }
    if t.mirror && !sup.is_mirror_symmetric() {
        return Err(SceneError::invalid(
            "mirror",
            true,
            "false: the model is not mirror symmetric (a site's two faces differ), so no orbit has a mirror twin",
        ));
    }
    Ok(())
}

/// Run `wear` on `sup` (assembled from `cfg` and the supports keys).
///
/// # Errors
/// Bad input (the refused keys, `to_gap` not above the control face's gap, the initial state);
/// no start orbit; the start's work-rates.
pub fn run_wear_multi(
    cfg: &ModelConfig,
    sup: &Supported,
    t: &WearTask,
) -> Result<MultiWearReport, crate::Error> {
    t.validate()?;
    refuse_unsupported(t, sup)?;
    let s0 = &sup.sites[0];
    let control = if s0.pos.is_some() {
        (0, Side::Pos)
    } else {
        (0, Side::Neg)
    };
    let g0 = sup.sites[0].face(control.1).map_or(f64::NAN, |f| f.gap);
    if !(t.to_gap > g0) {
        return Err(SceneError::invalid(
            "to_gap",
            t.to_gap,
            format!(
                "a gap above the control face's ({}) gap {g0}",
                face_name(control.0, control.1)
            ),
        )
        .into());
    }
    let mut map = MultiMap::new(sup, t.omega, MultiSection::Stroboscopic)?;
    let mut g = start(cfg, sup, t.omega, t.initial.as_ref())?;
    map.to_section(&mut g)?;
    map.iterate(&mut g, t.transient, false, |_| {})?;
    let newton = NewtonSettings::default();
    let (mut o, _) = solve_on(&mut map, &g, 1, &newton)?;
    if t.mirror {
        let ms = mirror_start(&mut map, &o)?;
        o = solve_on(&mut map, &ms, 1, &newton)?.0;
    }
    let rates = orbit_work_rates(sup, &o)?;
    let settings = MultiWearSettings {
        control,
        to: t.to_gap,
        h: t.step,
        k: o.periods as usize,
        coeff: Vec::new(),
        newton,
    };
    let mut path = gap_evolution(sup, &o, &settings)?;
    if !t.follow_unstable {
        if let Some(i) = path.steps.iter().position(|s| !(s.spectral_radius < 1.0)) {
            if i + 1 < path.steps.len() || path.stopped.is_none() {
                let sr = path.steps[i].spectral_radius;
                let x = path.steps[i].gaps[control.0][control.1.offset()].unwrap_or(f64::NAN);
                path.steps.truncate(i + 1);
                path.stopped = Some(format!(
                    "the orbit lost stability at control gap {x} (largest |multiplier| {sr}); follow_unstable continues"
                ));
            }
        }
    }
    let ctl = (control.0, control.1.offset());
    let w0 = path.steps[0].rates[ctl.0][ctl.1];
    let lifetimes = t
        .targets
        .iter()
        .map(|&x| {
            let depth = x - g0;
            let linear = depth / w0;
            let incremental = time_at(&path, ctl, x);
            Lifetime {
                target_gap: x,
                wear_depth: depth,
                incremental,
                linear,
                ratio: incremental.map(|v| v / linear),
            }
        })
        .collect();
    let fl = faces(sup);
    let csv = t.csv.as_ref().map(|_| {
        let mut s = String::new();
        let names: Vec<String> = fl
            .iter()
            .map(|&(k, sd)| format!("gap_{k}{}", if sd == Side::Pos { '+' } else { '-' }))
            .chain(
                fl.iter()
                    .map(|&(k, sd)| format!("w_{k}{}", if sd == Side::Pos { '+' } else { '-' })),
            )
            .collect();
        s.push_str(&format!("{},T,spectral_radius\n", names.join(",")));
        for p in &path.steps {
            let mut row: Vec<String> = fl
                .iter()
                .map(|&(k, sd)| format!("{:.10}", p.gaps[k][sd.offset()].unwrap_or(f64::NAN)))
                .collect();
            row.extend(
                fl.iter()
                    .map(|&(k, sd)| format!("{:.10e}", p.rates[k][sd.offset()])),
            );
            s.push_str(&format!(
                "{},{:.10e},{:.8}\n",
                row.join(","),
                p.t,
                p.spectral_radius
            ));
        }
        s
    });
    Ok(MultiWearReport {
        omega: t.omega,
        control: face_name(control.0, control.1),
        period: o.periods,
        faces: fl
            .iter()
            .map(|&(k, sd)| WearFace {
                face: face_name(k, sd),
                gap: sup.sites[k].face(sd).map_or(f64::NAN, |f| f.gap),
                velocities: o.impact_velocities(k, sd),
                work_rate: rates[k][sd.offset()],
            })
            .collect(),
        path,
        lifetimes,
        csv,
    })
}

impl Report for MultiWearReport {
    fn text(&self) -> String {
        let mut out = String::new();
        line!(
            out,
            "omega = {}: start orbit on Sigma_t ({} forcing period(s)), control face {}",
            self.omega,
            self.period,
            self.control
        );
        for f in &self.faces {
            let v: Vec<String> = f.velocities.iter().map(|v| format!("{v:.6}")).collect();
            line!(
                out,
                "  {}: gap {}, impacts [{}], start work-rate {:.6e}",
                f.face,
                f.gap,
                v.join(", "),
                f.work_rate
            );
        }
        // Columns: the gap and work-rate of every face, then T and |mu|max.
        let mut head = String::new();
        let present: Vec<(usize, usize)> = self
            .path
            .steps
            .first()
            .map(|s| {
                s.gaps
                    .iter()
                    .enumerate()
                    .flat_map(|(k, g)| (0..2).filter(move |&j| g[j].is_some()).map(move |j| (k, j)))
                    .collect()
            })
            .unwrap_or_default();
        let tag = |k: usize, j: usize| format!("{k}{}", if j == 0 { '+' } else { '-' });
        for &(k, j) in &present {
            head.push_str(&format!(" {:>9}", format!("gap {}", tag(k, j))));
        }
        for &(k, j) in &present {
            head.push_str(&format!(" {:>12}", format!("<w> {}", tag(k, j))));
        }
        line!(out, "{head} {:>12} {:>8}", "T", "|mu|max");
        let n = self.path.steps.len();
        let every = (n / 20).max(1);
        for (i, p) in self.path.steps.iter().enumerate() {
            if i % every == 0 || i + 1 == n {
                let mut row = String::new();
                for &(k, j) in &present {
                    row.push_str(&format!(" {:>9.4}", p.gaps[k][j].unwrap_or(f64::NAN)));
                }
                for &(k, j) in &present {
                    row.push_str(&format!(" {:>12.5e}", p.rates[k][j]));
                }
                line!(out, "{row} {:>12.5e} {:>8.5}", p.t, p.spectral_radius);
            }
        }
        if let Some(s) = &self.path.stopped {
            line!(out, "stopped: {s}");
        }
        for l in &self.lifetimes {
            match (l.incremental, l.ratio) {
                (Some(t), Some(q)) => line!(out, "to gap {:.3} (wear depth {:.3}): incremental T = {:.6e}, linear = {:.6e}, incremental / linear = {:.4}", l.target_gap, l.wear_depth, t, l.linear, q),
                _ => line!(out, "to gap {:.3}: not reached (linear estimate {:.6e})", l.target_gap, l.linear),
            }
        }
        out
    }
    fn json(&self) -> serde_json::Result<String> {
        serde_json::to_string(self)
    }
}

/// `wear` on a multi-site model: the report and the CSV file (`csv`).
///
/// # Errors
/// As [`run_wear_multi`].
pub fn prepare_wear_multi(
    cfg: &ModelConfig,
    sup: &Supported,
    t: &WearTask,
) -> Result<Run, crate::Error> {
    let r = run_wear_multi(cfg, sup, t)?;
    let mut out = Outputs::default();
    out.add(t.csv.as_ref(), r.csv.as_ref());
    Ok(Run::new(r, out))
}
