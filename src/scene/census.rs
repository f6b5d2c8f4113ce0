//! `orbit --search`: the census of the periodic orbits on a section, without a start state
//! ([`crate::orbit::census`]); and the start of any engine from a census entry (`--orbit N`,
//! [`chosen_start`]) or from a census run because Newton did not converge from the
//! transient's end ([`fallback`]).

use super::initial::StateReport;
use super::report::line;
use super::SceneError;
use crate::orbit::{census, Census, CensusSettings, Origin};
use crate::poincare::{PoincareMap, SectionKind};
use crate::simulation::{EventKind, State};
use serde::Serialize;

/// Largest number of window starts of a census.
pub const MAX_STARTS: usize = 4096;
/// Largest transient of a census (its trail and each window start's settling: at most
/// `(starts + 1) x 2 x transient` map iterates besides the solves).
pub const MAX_CENSUS_TRANSIENT: usize = 100_000;

/// The default number of window starts of a census (64).
pub fn default_starts() -> usize {
    64
}

/// Check the census values of an engine's task: `starts` as [`check_census`], and the
/// `transient` bounded as there when a census entry is asked for (a census the engine falls
/// back on takes at most [`MAX_CENSUS_TRANSIENT`] of it). A census' transient starts from the
/// task's `initial` state when it has one, from rest otherwise.
///
/// # Errors
/// [`SceneError::InvalidValue`] naming the field.
pub fn check_census_of(
    orbit: Option<usize>,
    starts: usize,
    transient: usize,
) -> Result<(), SceneError> {
    check_census(
        starts,
        if orbit.is_some() {
            transient
        } else {
            transient.min(MAX_CENSUS_TRANSIENT)
        },
    )
}

/// Check the census' own values: `starts` in `1..=4096`, `transient` at most 1e5.
///
/// # Errors
/// [`SceneError::InvalidValue`] naming the field.
pub fn check_census(starts: usize, transient: usize) -> Result<(), SceneError> {
    if !(1..=MAX_STARTS).contains(&starts) {
        return Err(SceneError::invalid(
            "starts",
            starts.to_string(),
            "an integer in 1..=4096",
        ));
    }
    if transient > MAX_CENSUS_TRANSIENT {
        return Err(SceneError::invalid(
            "transient",
            transient.to_string(),
            "an integer in 0..=100000 with a census (--search, --orbit, or a start that needs one)",
        ));
    }
    Ok(())
}

/// The census settings of a task: `max_k` map iterates, `starts` window starts, the trail and
/// the settling `transient` iterates long (at most [`MAX_CENSUS_TRANSIENT`]).
pub fn settings(max_k: usize, starts: usize, transient: usize) -> CensusSettings {
    CensusSettings {
        max_k,
        starts,
        transient: transient.min(MAX_CENSUS_TRANSIENT),
        settle: transient.min(MAX_CENSUS_TRANSIENT),
        ..CensusSettings::default()
    }
}

/// One orbit of the census report.
#[derive(Debug, Clone, Serialize)]
pub struct CensusEntry {
    /// Its number in the census (`--orbit N` of the other tasks).
    pub index: usize,
    /// Map iterates `k` of the fixed point.
    pub k: usize,
    /// Forcing periods `n` the orbit spans.
    pub period: u64,
    /// Impacts (engaging switches on every face) per orbit period.
    pub impacts_per_period: usize,
    /// All multipliers inside the unit circle.
    pub stable: bool,
    /// The orbit is its own mirror image.
    pub symmetric: bool,
    /// The index of its mirror twin (absent for a symmetric orbit or a model that is not
    /// mirror symmetric).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mirror: Option<usize>,
    /// Largest multiplier modulus.
    pub spectral_radius: f64,
    /// Floquet multipliers `[re, im]` by decreasing modulus.
    pub multipliers: Vec<[f64; 2]>,
    /// Share of the window starts that settle on it (attractors only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub basin_share: Option<f64>,
    /// Starts whose Newton converged to it (0 for a twin added by symmetry).
    pub hits: usize,
    /// Where the first of them came from.
    pub origin: Origin,
    /// Impact velocities on the section's face (or the reference face on Sigma_t) along one
    /// period.
    pub section_velocities: Vec<f64>,
    /// The fixed point as a state (an `initial` state of any task).
    pub state: StateReport,
}

/// Report of `orbit --search` (`--json`).
#[derive(Debug, Clone, Serialize)]
pub struct CensusReport {
    /// Forcing frequency.
    pub omega: f64,
    /// Section searched.
    pub section: SectionKind,
    /// The section's label (`impact:0+`, `time`).
    pub section_label: String,
    /// Largest `k` searched (orbits of `1..=max_k` map iterates).
    pub max_k: usize,
    /// Window starts on the section.
    pub starts: usize,
    /// The window `[lo, hi]` per section coordinate (the phase first on an impact section).
    pub window: Vec<[f64; 2]>,
    /// Newton solves run.
    pub solves: usize,
    /// Solves that converged.
    pub converged: usize,
    /// Share of the window starts captured by no attractor of the census.
    pub unsettled_share: f64,
    /// The orbits, in census order.
    pub orbits: Vec<CensusEntry>,
}

/// The report of census `c` of `map`.
pub fn census_report(map: &PoincareMap, c: &Census, max_k: usize) -> CensusReport {
    let tp = map.period();
    CensusReport {
        omega: map.omega(),
        section: map.kind(),
        section_label: map.section().label(),
        max_k,
        starts: c.starts,
        window: c.window.clone(),
        solves: c.solves,
        converged: c.converged,
        unsettled_share: c.unsettled,
        orbits: c
            .orbits
            .iter()
            .enumerate()
            .map(|(index, e)| CensusEntry {
                index,
                k: e.orbit.k,
                period: e.orbit.periods,
                impacts_per_period: e
                    .orbit
                    .events
                    .iter()
                    .filter(|v| v.kind == EventKind::Enter)
                    .count(),
                stable: e.orbit.stable(),
                symmetric: e.orbit.symmetric,
                mirror: e.mirror,
                spectral_radius: e.orbit.spectral_radius(),
                multipliers: e.orbit.multipliers.iter().map(|m| [m.re, m.im]).collect(),
                basin_share: e.basin_share,
                hits: e.hits,
                origin: e.origin,
                section_velocities: e.orbit.section_velocities.clone(),
                state: StateReport::of(&e.orbit.start, tp),
            })
            .collect(),
    }
}

/// The census table.
pub fn census_text(r: &CensusReport) -> String {
    let mut out = String::new();
    line!(
        out,
        "census at omega = {} on {} (k = 1..={}): {} orbit(s) from {} window starts and the transient ({} Newton solves, {} converged); {:.1} % of the window settles on no orbit found",
        r.omega,
        r.section_label,
        r.max_k,
        r.orbits.len(),
        r.starts,
        r.solves,
        r.converged,
        100.0 * r.unsettled_share
    );
    line!(
        out,
        "  #   k  n  impacts  stability  max |mu|   symmetry   basin    hits  origin    section velocities"
    );
    for e in &r.orbits {
        let sym = match (e.symmetric, e.mirror) {
            (true, _) => "symmetric".to_string(),
            (false, Some(m)) => format!("mirror {m}"),
            (false, None) => "-".to_string(),
        };
        let v: Vec<String> = e
            .section_velocities
            .iter()
            .map(|v| format!("{v:.6}"))
            .collect();
        line!(
            out,
            "  {:<3} {:<2} {:<2} {:<8} {:<10} {:<10.6} {:<10} {:<8} {:<5} {:<9} [{}]",
            e.index,
            e.k,
            e.period,
            e.impacts_per_period,
            if e.stable { "stable" } else { "unstable" },
            e.spectral_radius,
            sym,
            e.basin_share
                .map_or("-".to_string(), |b| format!("{:.1} %", 100.0 * b)),
            e.hits,
            serde_json::to_value(e.origin)
                .ok()
                .and_then(|v| v.as_str().map(str::to_string))
                .unwrap_or_default(),
            v.join(", ")
        );
    }
    out
}

/// The state of entry `n` of a census of `map` (transient from `from`; `k` map iterates at
/// most), with the census.
///
/// # Errors
/// The map's failure when `from` never reaches the section; [`SceneError::InvalidValue`]
/// (key `orbit`) when the census has no entry `n`.
pub fn census_start(
    map: &mut PoincareMap,
    from: &State,
    s: &CensusSettings,
    n: usize,
) -> Result<(State, Census), crate::Error> {
    let c = census(map, from, s)?;
    let Some(e) = c.orbits.get(n) else {
        return Err(SceneError::invalid(
            "orbit",
            n.to_string(),
            format!(
                "an entry of the census at omega = {} on {} (k = 1..={}): {}",
                map.omega(),
                map.section().label(),
                s.max_k,
                if c.orbits.is_empty() {
                    "it found no orbit (run `orbit --search` to see it)".to_string()
                } else {
                    format!(
                        "0..={} (run `orbit --search` to list them)",
                        c.orbits.len() - 1
                    )
                }
            ),
        )
        .into());
    };
    Ok((e.orbit.start.clone(), c))
}

/// How an engine's start was found, when not from its transient (reported as `start`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct CensusStart {
    /// The census entry the engine started on.
    pub census_entry: usize,
    /// Whether it was asked for (`--orbit`) or taken because Newton did not converge from the
    /// transient's end (the first census orbit of the engine's `k`: attractors first).
    pub asked: bool,
}

impl CensusStart {
    /// The line of a text report.
    pub fn text(&self) -> String {
        if self.asked {
            format!("start: census entry {} (--orbit)", self.census_entry)
        } else {
            format!(
                "start: census entry {} (the transient's end gave no orbit to start on; `orbit --search` lists the census)",
                self.census_entry
            )
        }
    }
}

/// The start of an engine: census entry `orbit` of `map` when given (transient from `from`),
/// else `guess` as it is.
///
/// # Errors
/// As [`census_start`].
pub fn chosen_start(
    map: &mut PoincareMap,
    from: &State,
    guess: State,
    orbit: Option<usize>,
    s: &CensusSettings,
) -> Result<(State, Option<CensusStart>), crate::Error> {
    match orbit {
        Some(n) => {
            let (st, _) = census_start(map, from, s, n)?;
            Ok((
                st,
                Some(CensusStart {
                    census_entry: n,
                    asked: true,
                }),
            ))
        }
        None => Ok((guess, None)),
    }
}

/// The start taken when Newton failed from the transient's end: the first census orbit of `k`
/// map iterates (attractors first, by basin share), or `None` with what the census found.
///
/// # Errors
/// The map's failure when `from` never reaches the section.
pub fn fallback(
    map: &mut PoincareMap,
    from: &State,
    k: usize,
    s: &CensusSettings,
) -> Result<Result<(State, CensusStart), String>, crate::Error> {
    fallback_where(map, from, k, s, |_| true)
}

/// As [`fallback`], the first census orbit of `k` map iterates that `keep` accepts (the
/// symmetry-breaking curve takes a symmetric one).
///
/// # Errors
/// As [`fallback`].
pub fn fallback_where(
    map: &mut PoincareMap,
    from: &State,
    k: usize,
    s: &CensusSettings,
    keep: impl Fn(&crate::orbit::Orbit) -> bool,
) -> Result<Result<(State, CensusStart), String>, crate::Error> {
    let c = census(map, from, s)?;
    Ok(match c.orbits.iter().position(|e| e.orbit.k == k && keep(&e.orbit)) {
        Some(i) => Ok((
            c.orbits[i].orbit.start.clone(),
            CensusStart {
                census_entry: i,
                asked: false,
            },
        )),
        None => Err(format!(
            "a census at omega = {} on {} ({} window starts and the transient) found {} orbit(s), none of {k} map iterate(s) that the task can start on",
            map.omega(),
            map.section().label(),
            c.starts,
            c.orbits.len()
        )),
    })
}

super::report::report!(CensusReport, census_text, pretty);
