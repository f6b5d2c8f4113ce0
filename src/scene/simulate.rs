//! `simulate`: integrate the model over forcing periods and report the contact switches
//! (`vibroimpact simulate`). Any model, exact or Newmark: the paper's rod reports its switches
//! by site 1 / site 2 and the impacts on Sigma (site 1), any other model per face
//! ([`super::naming`]).

use super::initial::{initial_state_for, InitialState};
use super::naming::{face_label, EventRecord};
use super::report::{files_error, line, report, Outputs, Run};
use super::SceneError;
use crate::files::progress::Progress;
use crate::model::{FaceId, ModelConfig, System};
pub use crate::simulation::IntegratorKind;
use crate::simulation::{Event, EventKind, Schedule, State, Time};
use serde::{Deserialize, Serialize};

/// `simulate`: integrate `periods` forcing periods.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
#[serde(deny_unknown_fields)]
pub struct SimulateTask {
    /// Forcing frequency omega = Omega / omega0, in [1e-4, 1e4].
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub omega: f64,
    /// Number of forcing periods, 1..=1e9 (with --json, periods - transient <= 1e6; with --csv,
    /// periods * samples-per-period <= 2e7).
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub periods: u64,
    /// Integrator.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, value_enum, default_value_t))]
    pub integrator: IntegratorKind,
    /// Newmark step dtau (default T/256), at least max(T / 1e6, periods * T / 1e9); ignored by
    /// the exact integrator.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub dt: Option<f64>,
    /// Periods at the start whose events are not reported (< periods).
    #[serde(default)]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t, allow_negative_numbers = true)
    )]
    pub transient: u64,
    /// Start state (default: from rest at tau = 0); the command line reads it from the file of
    /// `--initial`.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub initial: Option<InitialState>,
    /// Trajectory samples per forcing period for --csv.
    #[serde(default = "default_samples")]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = default_samples(), allow_negative_numbers = true)
    )]
    pub samples_per_period: u32,
    /// Write the contact-node trajectory (tau,x,v) to this CSV file (a model beyond the paper's
    /// rod: tau,x_site0,v_site0,x_site1,... of every site).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub csv: Option<String>,
}

/// The most rows of a `simulate` CSV (`periods * samples_per_period`).
pub const MAX_CSV_ROWS: u64 = 20_000_000;
/// The most Newmark steps of one run (`periods * T / dt`): about an hour of work.
pub const MAX_NEWMARK_STEPS: f64 = 1e9;
/// The most Newmark steps per forcing period (`T / dt`): below that, `dt` is so small that the
/// state loses its resolution (`--dt 1e-300` ended "state became non-finite").
pub const MAX_NEWMARK_STEPS_PER_PERIOD: f64 = 1e6;
/// The most periods recorded (`periods - transient`) when the events are kept for `--json`
/// (~350 bytes of JSON a period at omega = 6.3: 350 MB).
pub const MAX_JSON_PERIODS: u64 = 1_000_000;
/// The most contact switches kept for `--json` (4e6: four a period over [`MAX_JSON_PERIODS`],
/// the default rod's rate at omega = 6.3), each within `scene::memory::EVENT_ITEM_BYTES`; a
/// run that would keep more (many sites, chatter) stops keeping and fails naming `periods`.
pub const MAX_JSON_EVENTS: u64 = 4_000_000;

fn default_samples() -> u32 {
    64
}

impl SimulateTask {
    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field and its allowed range.
    pub fn validate(&self) -> Result<(), SceneError> {
        let bad =
            |key: &str, value: String, allowed: &str| SceneError::invalid(key, value, allowed);
        if !(self.omega.is_finite() && self.omega > 0.0) {
            return Err(bad("omega", self.omega.to_string(), "a finite number > 0"));
        }
        if self.periods == 0 {
            return Err(bad("periods", "0".into(), "an integer >= 1"));
        }
        if self.periods > 1_000_000_000 {
            return Err(bad(
                "periods",
                self.periods.to_string(),
                "an integer <= 1e9",
            ));
        }
        if let Some(dt) = self.dt {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(bad("dt", dt.to_string(), "a finite number > 0"));
            }
            if self.integrator == IntegratorKind::Exact {
                return Err(bad(
                    "dt",
                    dt.to_string(),
                    "absent with integrator = exact (it steps from contact switch to contact switch; dt is the newmark step)",
                ));
            }
        }
        if self.transient >= self.periods {
            return Err(bad(
                "transient",
                self.transient.to_string(),
                &format!("an integer < periods ({})", self.periods),
            ));
        }
        if self.samples_per_period == 0 || self.samples_per_period > 100_000 {
            return Err(bad(
                "samples_per_period",
                self.samples_per_period.to_string(),
                "an integer in 1..=100000",
            ));
        }
        // The CSV is streamed to its file, but the file is bounded (~60 bytes a row): at most
        // 2e7 rows (about 1.2 GB), as `trajectory`.
        if self.csv.is_some()
            && self.periods.saturating_mul(self.samples_per_period as u64) > MAX_CSV_ROWS
        {
            return Err(bad(
                "periods",
                self.periods.to_string(),
                &format!(
                    "at most 2e7 CSV rows: periods * samples_per_period <= {MAX_CSV_ROWS} (samples_per_period = {})",
                    self.samples_per_period
                ),
            ));
        }
        if let (IntegratorKind::Newmark, Some(dt)) = (self.integrator, self.dt) {
            let tp = std::f64::consts::TAU / self.omega;
            let steps = self.periods as f64 * tp / dt;
            let min_dt = tp / MAX_NEWMARK_STEPS_PER_PERIOD;
            if dt < min_dt || steps > MAX_NEWMARK_STEPS {
                return Err(bad(
                    "dt",
                    format!("{dt:e}"),
                    &format!(
                        "a step >= max(T / 1e6, periods * T / 1e9) = {:e} (T = {tp}, periods = {})",
                        min_dt.max(self.periods as f64 * tp / MAX_NEWMARK_STEPS),
                        self.periods
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The final state of a simulation (also accepted back as an [`InitialState`]).
#[derive(Debug, Clone, Serialize)]
pub struct FinalState {
    /// Dimensionless time.
    pub tau: f64,
    /// Forcing-period index.
    pub period: u64,
    /// Phase within the period.
    pub phase: f64,
    /// Displacements (x = X / X0).
    pub x: Vec<f64>,
    /// Velocities (v = dx / dtau).
    pub v: Vec<f64>,
}

/// Report of the `simulate` task (`vibroimpact simulate --json`).
#[derive(Debug, Clone, Serialize)]
pub struct SimulateReport {
    /// Forcing frequency omega.
    pub omega: f64,
    /// Forcing period T = 2 pi / omega.
    pub period: f64,
    /// Integrator used.
    pub integrator: IntegratorKind,
    /// The sites' dofs (`2 node` for the beam, 0 for the s.d.o.f.); absent for the paper's rod.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub site_dofs: Option<Vec<usize>>,
    /// Contact switches after the transient.
    pub events: Vec<EventRecord>,
    /// Impact velocities on the impact section Sigma (site 1, entering) after the transient
    /// (the paper's rod; absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub section_velocities: Option<Vec<f64>>,
    /// Impacts (engaging switches) after the transient per face, `site K +` (a model beyond the
    /// paper's rod; absent for it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub impacts: Option<Vec<(String, u64)>>,
    /// The state at the end.
    #[serde(rename = "final")]
    pub final_state: FinalState,
    /// The energies of the end state (units of `m omega0^2 X0^2`: kinetic, strain, contact,
    /// the constant load's potential, total).
    pub energy: crate::model::Energies,
    /// Contact switches after the transient (the length of `events` when they are kept).
    #[serde(skip)]
    pub events_count: u64,
    /// Impacts on Sigma after the transient (the length of `section_velocities` when kept).
    #[serde(skip)]
    pub section_count: u64,
    /// The last (up to) 8 impact velocities on Sigma, for the text report.
    #[serde(skip)]
    pub section_tail: Vec<f64>,
    /// The last (up to) 8 switches, for the text report of a model beyond the paper's rod.
    #[serde(skip)]
    pub tail: Vec<EventRecord>,
    /// The trajectory CSV text, when asked for (written by the caller, not serialized).
    #[serde(skip)]
    pub csv: Option<String>,
}

/// Run a simulation, keeping every event (for `--json`).
///
/// # Errors
/// [`SceneError::InvalidValue`] for bad input; integration failures are reported as
/// [`crate::Error::Integrate`].
pub fn run_simulate(cfg: &ModelConfig, t: &SimulateTask) -> Result<SimulateReport, crate::Error> {
    run_simulate_keeping(cfg, t, true)
}

/// Run a simulation; with `keep_events` false only the counts and the last 8 section
/// velocities are kept (`events` and `section_velocities` stay empty), so the memory does not
/// grow with `periods` (the text report prints no more). The CSV, if asked for, is returned
/// in [`SimulateReport::csv`] (held in memory; `vibroimpact simulate` streams it to the file
/// instead, [`prepare`]).
///
/// # Errors
/// As [`run_simulate`]; with `keep_events`, [`SceneError::InvalidValue`] for `periods` when
/// more than [`MAX_JSON_PERIODS`] periods would be recorded.
pub fn run_simulate_keeping(
    cfg: &ModelConfig,
    t: &SimulateTask,
    keep_events: bool,
) -> Result<SimulateReport, crate::Error> {
    let mut buf = Vec::new();
    let csv = t
        .csv
        .is_some()
        .then_some(&mut buf as &mut dyn std::io::Write);
    let mut r = simulate_into(cfg, t, keep_events, csv, &Progress::new(0, "", true))?;
    if t.csv.is_some() {
        // The CSV is ASCII, so the lossy conversion is the exact one.
        r.csv = Some(String::from_utf8_lossy(&buf).into_owned());
    }
    Ok(r)
}

/// The CSV header: `tau,x,v` of the contact node (the paper's rod), else `tau`,
/// `x_siteK,v_siteK` of every site and the energies `kinetic,strain,contact,load`.
fn csv_header(sys: &System) -> String {
    if sys.paper_form() {
        return "tau,x,v".into();
    }
    let mut head = "tau".to_string();
    for k in 0..sys.sites.len() {
        head.push_str(&format!(",x_site{k},v_site{k}"));
    }
    head.push_str(",kinetic,strain,contact,load");
    head
}

/// The CSV row of `s`: `tau` and `x,v` of every site (of the contact node for the paper's rod),
/// then (beyond the paper's rod) the energies of [`System::energies`].
fn csv_row(w: &mut dyn std::io::Write, s: &State, tp: f64, sys: &System) -> std::io::Result<()> {
    let n = sys.ndof();
    write!(w, "{:.12}", s.time.tau(tp))?;
    for site in &sys.sites {
        write!(w, ",{:.12e},{:.12e}", s.y[site.dof], s.y[n + site.dof])?;
    }
    if !sys.paper_form() {
        let e = sys.energies_at(
            &s.y.rows(0, n).into_owned(),
            &s.y.rows(n, n).into_owned(),
            std::f64::consts::TAU / tp,
            s.time.tau(tp),
        );
        write!(
            w,
            ",{:.12e},{:.12e},{:.12e},{:.12e}",
            e.kinetic, e.strain, e.contact, e.load
        )?;
    }
    writeln!(w)
}

/// A CSV write that failed, as the error naming the file.
fn csv_error(t: &SimulateTask, e: std::io::Error) -> crate::Error {
    SceneError::Io {
        path: t.csv.clone().unwrap_or_default(),
        message: format!("cannot write: {e}"),
    }
    .into()
}

/// The simulation, with the CSV rows written to `csv` as they are produced (when given) and the
/// forcing periods done shown on `progress` ([`crate::simulation::run`]).
fn simulate_into(
    cfg: &ModelConfig,
    t: &SimulateTask,
    keep_events: bool,
    mut csv: Option<&mut dyn std::io::Write>,
    progress: &Progress,
) -> Result<SimulateReport, crate::Error> {
    t.validate()?;
    if keep_events && t.periods - t.transient > MAX_JSON_PERIODS {
        return Err(SceneError::invalid(
            "periods",
            t.periods,
            format!("with --json, periods - transient <= {MAX_JSON_PERIODS} (every contact switch is printed); without --json up to 1e9"),
        )
        .into());
    }
    let sys = cfg.build()?;
    let mut state = initial_state_for(cfg, &sys, t.omega, t.initial.as_ref())?;
    let tp = std::f64::consts::TAU / t.omega;
    let mut integ = crate::simulation::Runner::new(&sys, t.omega, t.integrator, t.dt)?;
    // `record` reads the events alone.
    integ.switch_states(false);
    let start = state.time.period;
    let keep_from = Time::period_start(start + t.transient);
    let paper = sys.paper_form();
    let faces: Vec<FaceId> = sys.faces().collect();
    let mut impacts = vec![0u64; faces.len()];
    let mut events = Vec::new();
    let mut section = Vec::new();
    let (mut events_count, mut section_count) = (0u64, 0u64);
    let mut tail = std::collections::VecDeque::with_capacity(8);
    let mut last = std::collections::VecDeque::with_capacity(8);
    // The period in which the kept switches passed MAX_JSON_EVENTS (then none more is kept).
    let mut overflow: Option<u64> = None;
    let record = |e: &Event, _: &State| {
        if keep_events && overflow.is_none() && events_count >= MAX_JSON_EVENTS {
            overflow = Some(e.time.period);
        }
        let keep_events = keep_events && overflow.is_none();
        if e.time >= keep_from {
            if e.is_impact_section() {
                section_count += 1;
                if tail.len() == 8 {
                    tail.pop_front();
                }
                tail.push_back(e.v);
                if keep_events {
                    section.push(e.v);
                }
            }
            if e.kind == EventKind::Enter {
                if let Some(i) = faces.iter().position(|&f| f == e.face) {
                    impacts[i] += 1;
                }
            }
            events_count += 1;
            if !paper {
                if last.len() == 8 {
                    last.pop_front();
                }
                last.push_back(EventRecord::of(&sys, e));
            }
            if keep_events {
                events.push(EventRecord::of(&sys, e));
            }
        }
    };
    let on_period = |k: u64| progress.set(k - start);
    match csv.as_mut() {
        Some(w) => {
            writeln!(w, "{}", csv_header(&sys)).map_err(|e| csv_error(t, e))?;
            csv_row(*w, &state, tp, &sys).map_err(|e| csv_error(t, e))?;
            let m = t.samples_per_period as u64;
            integ.run(
                &mut state,
                start + t.periods,
                Schedule::PerPeriod(m),
                record,
                |s: &State| csv_row(*w, s, tp, &sys).map_err(|e| csv_error(t, e)),
                on_period,
            )?;
        }
        None => integ.run(
            &mut state,
            start + t.periods,
            Schedule::None,
            record,
            |_: &State| Ok::<(), crate::Error>(()),
            on_period,
        )?,
    }
    if let Some(at) = overflow {
        return Err(SceneError::invalid(
            "periods",
            t.periods,
            format!("with --json at most {MAX_JSON_EVENTS} contact switches kept (4e6, scene::memory), reached in period {at}; fewer periods, or no --json"),
        )
        .into());
    }
    let n = sys.ndof();
    let final_state = FinalState {
        tau: state.time.tau(tp),
        period: state.time.period,
        phase: state.time.phase,
        x: state.y.rows(0, n).iter().copied().collect(),
        v: state.y.rows(n, n).iter().copied().collect(),
    };
    // A state that is not finite at the end is no answer (extreme in-range beam
    // values, e.g. beam.length=6.4e-4 with flexural_rigidity=2.4e7 and density=1e-2, ended
    // with x = [NaN, ...] and exit 0).
    if !state.y.iter().all(|v| v.is_finite()) {
        return Err(crate::simulation::IntegrateError::NonFinite {
            tau: final_state.tau,
        }
        .into());
    }
    Ok(SimulateReport {
        omega: t.omega,
        period: tp,
        integrator: t.integrator,
        site_dofs: (!paper).then(|| sys.sites.iter().map(|s| s.dof).collect()),
        events,
        section_velocities: paper.then_some(section),
        impacts: (!paper).then(|| {
            faces
                .iter()
                .zip(&impacts)
                .map(|(&f, &c)| (face_label(&sys, f), c))
                .collect()
        }),
        events_count,
        section_count,
        section_tail: tail.into_iter().collect(),
        tail: last.into_iter().collect(),
        energy: sys.energies_at(
            &state.y.rows(0, n).into_owned(),
            &state.y.rows(n, n).into_owned(),
            std::f64::consts::TAU / tp,
            state.time.tau(tp),
        ),
        final_state,
        csv: None,
    })
}

fn text(r: &SimulateReport) -> String {
    let mut s = String::new();
    if let (Some(dofs), Some(impacts)) = (&r.site_dofs, &r.impacts) {
        line!(
            s,
            "omega = {}, T = {:.6}, integrator = {:?}, {} site{} (dofs {:?})",
            r.omega,
            r.period,
            r.integrator,
            dofs.len(),
            if dofs.len() == 1 { "" } else { "s" },
            dofs
        );
        let per: Vec<String> = impacts.iter().map(|(f, c)| format!("{f}: {c}")).collect();
        line!(
            s,
            "{} contact switches; impacts per face: {}",
            r.events_count,
            per.join(", ")
        );
        for e in &r.tail {
            line!(
                s,
                "  {} {} at tau = {:.9}, v = {:.6}",
                e.face.as_deref().unwrap_or(""),
                match e.kind {
                    EventKind::Enter => "enter",
                    EventKind::Leave => "leave",
                },
                e.tau,
                e.v
            );
        }
    } else {
        line!(
            s,
            "omega = {}, T = {:.6}, integrator = {:?}",
            r.omega,
            r.period,
            r.integrator
        );
        line!(
            s,
            "{} contact switches, {} impacts on Sigma (site 1)",
            r.events_count,
            r.section_count
        );
        let tail: Vec<String> = r.section_tail.iter().map(|v| format!("{v:.6}")).collect();
        line!(s, "last impact velocities on Sigma: [{}]", tail.join(", "));
    }
    let f = &r.final_state;
    line!(
        s,
        "final tau = {:.6}: x = {:?}",
        f.tau,
        f.x.iter()
            .map(|&x| super::report::round6(x))
            .collect::<Vec<_>>()
    );
    s
}
report!(SimulateReport, text);

/// Run a simulation with a progress bar over the forcing periods on a terminal (unless
/// `quiet`), the CSV streamed as it is produced into a temporary file next to its target
/// (committed with the other outputs, removed on a failure or a signal; memory does not grow
/// with the CSV).
///
/// # Errors
/// As [`run_simulate`], or the CSV file's [`crate::files::FilesError`].
pub fn prepare(
    cfg: &ModelConfig,
    t: &SimulateTask,
    json: bool,
    quiet: bool,
) -> Result<Run, crate::Error> {
    t.validate()?;
    let progress = Progress::new(t.periods, "periods", quiet);
    let Some(path) = &t.csv else {
        let r = simulate_into(cfg, t, json, None, &progress)?;
        return Ok(Run::new(r, Outputs::default()));
    };
    let mut set = crate::files::OutputSet::new().map_err(files_error)?;
    let file = set.create(path).map_err(files_error)?;
    let r = simulate_into(cfg, t, json, Some(file), &progress)?;
    Ok(Run::new(r, Outputs::default()).with_streamed(set))
}
