//! The task of a scene ([`Task`], tagged by `kind`) and the one runner every subcommand and
//! `run SCENE` go through ([`run`]): compute, prepare the outputs, hand back the report. Adding a
//! task is one file in `scene/` (settings, report, `prepare`), one arm here, and one args
//! struct in `cli/`.

use super::orbit;
use super::report::Run;
use super::{basin, calibrate, continuation, curve, diagram, lyapunov, manifold, map, modes};
use super::{psd, simulate, trajectory, wear, SceneError};
use crate::model::ModelConfig;
use serde::{Deserialize, Serialize};

/// A task of a scene, tagged by `kind`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Task {
    /// Eigenfrequencies of the beam without contact.
    Modes(super::modes::ModesTask),
    /// A time integration from rest or from a given state.
    Simulate(super::simulate::SimulateTask),
    /// A periodic orbit by Newton, with its multipliers.
    Orbit(super::orbit::OrbitTask),
    /// A branch of periodic orbits in a parameter, with its bifurcations.
    Continue(super::continuation::ContinueTask),
    /// A located bifurcation followed in a second parameter (two-parameter curve).
    Curve(super::curve::CurveTask),
    /// The largest Lyapunov exponent of a Poincaré map (chaos as a number).
    Lyapunov(super::lyapunov::LyapunovTask),
    /// Wear-driven gap evolution and lifetime along a stable orbit.
    Wear(super::wear::WearTask),
    /// The calibration study of the unprinted beam configuration.
    Calibrate(super::calibrate::CalibrateTask),
    /// A brute-force bifurcation diagram (Fig. 2).
    Diagram(super::diagram::DiagramTask),
    /// Contact-node phase portraits, time histories and stroboscopic clouds (Figs. 3-5, 10, 11, 16).
    Trajectory(super::trajectory::TrajectoryTask),
    /// The displacement PSD of the contact node (Fig. 6).
    Psd(super::psd::PsdTask),
    /// Half-manifolds of a saddle and their homoclinic intersections (Figs. 19-20).
    Manifold(super::manifold::ManifoldTask),
    /// Basins of attraction by brute force, with the stable manifold overlaid.
    Basin(super::basin::BasinTask),
    /// A two-parameter map of the attractors (period map), sharded like a diagram.
    Map(super::map::MapTask),
    /// One long run under a random load and its statistics.
    Random(super::random::RandomTask),
    /// Monte Carlo over load seeds and uncertain model values: work-rate and lifetime
    /// distributions, sharded like a diagram.
    Montecarlo(super::montecarlo::MonteCarloTask),
}

impl Task {
    /// The task's `kind`, which is also its subcommand (`scene::memory::TASKS`).
    pub fn name(&self) -> &'static str {
        match self {
            Task::Modes(_) => "modes",
            Task::Simulate(_) => "simulate",
            Task::Orbit(_) => "orbit",
            Task::Continue(_) => "continue",
            Task::Curve(_) => "curve",
            Task::Lyapunov(_) => "lyapunov",
            Task::Wear(_) => "wear",
            Task::Calibrate(_) => "calibrate",
            Task::Diagram(_) => "diagram",
            Task::Trajectory(_) => "trajectory",
            Task::Psd(_) => "psd",
            Task::Manifold(_) => "manifold",
            Task::Basin(_) => "basin",
            Task::Map(_) => "map",
            Task::Random(_) => "random",
            Task::Montecarlo(_) => "montecarlo",
        }
    }

    /// The worker threads of a task that runs its own pool (`diagram`, `map`: `threads`), when
    /// given; the others run on the process's pool.
    pub fn threads(&self) -> Option<usize> {
        match self {
            Task::Diagram(d) => d.threads,
            Task::Map(m) => m.threads,
            _ => None,
        }
    }

    /// Check the model values this task uses: all of them ([`ModelConfig::validate`]), but for
    /// `modes` on the beam only the beam's ([`ModelConfig::validate_beam_only`]: it assembles no
    /// contact and no load).
    ///
    /// # Errors
    /// [`crate::model::ModelError::InvalidParameter`] naming the first offending key.
    pub fn validate_model(&self, cfg: &ModelConfig) -> Result<(), crate::model::ModelError> {
        if matches!(self, Task::Modes(_)) && cfg.model == crate::model::ModelKind::Beam {
            cfg.validate_beam_only()
        } else {
            cfg.validate()
        }
    }

    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field and its allowed range.
    pub fn validate(&self) -> Result<(), SceneError> {
        match self {
            Task::Modes(_) => Ok(()),
            Task::Simulate(s) => s.validate(),
            Task::Orbit(o) => o.validate(),
            Task::Lyapunov(l) => l.validate(),
            Task::Continue(c) => c.validate(),
            Task::Curve(c) => c.validate(),
            Task::Wear(w) => w.validate(),
            Task::Calibrate(_) => Ok(()),
            Task::Diagram(d) => d.validate(),
            Task::Trajectory(t) => t.validate(),
            Task::Psd(p) => p.validate(),
            Task::Manifold(m) => m.validate(),
            Task::Basin(b) => b.validate(),
            Task::Map(m) => m.validate(),
            Task::Random(r) => r.validate(),
            Task::Montecarlo(m) => m.validate(),
        }
    }
}

/// How a task runs, beside its settings.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RunOptions {
    /// No progress output on stderr (`simulate`, `continue`, `wear`, `diagram`, `map`,
    /// `calibrate`; they show none off a terminal).
    pub quiet: bool,
    /// The `--json` document will be printed: tasks keep what only it shows (`simulate`'s
    /// events); without it they keep only what the text report prints.
    pub json: bool,
}

/// Run `task` on the model `cfg`: the report and the outputs it prepared (nothing is written
/// yet: commit them with [`super::Outputs::commit`]). A cancel requested meanwhile
/// ([`crate::cancel::request`]) ends the run with [`crate::Error::Interrupted`].
///
/// # Errors
/// The task's bad input or numerical failure; [`crate::Error::Interrupted`] when cancelled.
pub fn run(cfg: &ModelConfig, task: &Task, opts: RunOptions) -> Result<Run, crate::Error> {
    crate::cancel::catch(|| run_task(cfg, task, opts))?
}

/// [`run`] without the cancellation's catch.
fn run_task(cfg: &ModelConfig, task: &Task, opts: RunOptions) -> Result<Run, crate::Error> {
    // The tasks without a bar of their own show their elapsed time on a terminal (a transient
    // of up to 1e7 or 1e8 iterates takes minutes).
    let ticker = match task {
        Task::Orbit(t) if !t.search => Some("orbit"),
        Task::Curve(_) => Some("curve"),
        Task::Trajectory(_) => Some("trajectory"),
        Task::Psd(_) => Some("psd"),
        Task::Manifold(_) => Some("manifold"),
        Task::Basin(_) => Some("basin"),
        _ => None,
    }
    .map(|what| crate::files::progress::Progress::ticker(&format!("{what}: running"), opts.quiet));
    let run = run_task_body(cfg, task, opts);
    drop(ticker);
    run
}

fn run_task_body(cfg: &ModelConfig, task: &Task, opts: RunOptions) -> Result<Run, crate::Error> {
    match task {
        Task::Modes(_) => modes::prepare(cfg),
        Task::Simulate(t) => simulate::prepare(cfg, t, opts.json, opts.quiet),
        Task::Orbit(t) => orbit::prepare(cfg, t, opts.quiet),
        Task::Lyapunov(t) => lyapunov::prepare(cfg, t, opts.quiet),
        Task::Continue(t) => continuation::prepare(cfg, t, opts.quiet),
        Task::Curve(t) => curve::prepare(cfg, t),
        Task::Wear(t) => wear::prepare(cfg, t, opts.quiet),
        Task::Calibrate(t) => calibrate::prepare(cfg, t, opts.quiet),
        Task::Diagram(t) => diagram::prepare(cfg, t, opts.quiet),
        Task::Trajectory(t) => trajectory::prepare(cfg, t),
        Task::Psd(t) => psd::prepare(cfg, t),
        Task::Manifold(t) => manifold::prepare(cfg, t),
        Task::Basin(t) => basin::prepare(cfg, t),
        Task::Map(t) => map::prepare(cfg, t, opts.quiet),
        Task::Random(t) => super::random::prepare(cfg, t, opts.quiet),
        Task::Montecarlo(t) => super::montecarlo::prepare(cfg, t, opts.quiet),
    }
}

/// A task's output path fields (`svg`, `csv`, `out`), `None` where the task has no such output.
type Slots<'a> = (
    Option<&'a mut Option<String>>,
    Option<&'a mut Option<String>>,
    Option<&'a mut Option<String>>,
);

impl Task {
    /// The task's output path fields (`svg`, `csv`, `out`).
    fn output_slots(&mut self) -> Slots<'_> {
        match self {
            Task::Modes(_) => (None, None, None),
            Task::Simulate(t) => (None, Some(&mut t.csv), None),
            Task::Orbit(_) | Task::Lyapunov(_) => (None, None, None),
            Task::Continue(t) => (Some(&mut t.svg), Some(&mut t.csv), None),
            Task::Curve(t) => (Some(&mut t.svg), None, None),
            Task::Diagram(t) => (Some(&mut t.svg), Some(&mut t.csv), Some(&mut t.out)),
            Task::Trajectory(t) => (Some(&mut t.svg), Some(&mut t.csv), None),
            Task::Psd(t) => (Some(&mut t.svg), Some(&mut t.csv), None),
            Task::Wear(t) => (Some(&mut t.svg), Some(&mut t.csv), None),
            Task::Calibrate(t) => (Some(&mut t.svg), None, Some(&mut t.out)),
            Task::Manifold(t) => (Some(&mut t.svg), Some(&mut t.csv), None),
            Task::Basin(t) => (Some(&mut t.svg), None, Some(&mut t.out)),
            Task::Map(t) => (Some(&mut t.svg), Some(&mut t.csv), Some(&mut t.out)),
            Task::Random(t) => (Some(&mut t.svg), Some(&mut t.csv), None),
            Task::Montecarlo(t) => (Some(&mut t.svg), Some(&mut t.csv), Some(&mut t.out)),
        }
    }

    /// Every file the task will write, for the check before the run
    /// ([`crate::files::check_targets`]): its `svg`, `csv` and `out` paths; for `wear` the
    /// figures `PREFIX-ratio.svg`, `PREFIX-work.svg`, `PREFIX-gaps.svg` (and `PREFIX-orbits.svg`
    /// with `orbits_at`) instead of the prefix.
    pub fn output_paths(&self) -> Vec<String> {
        let mut t = self.clone();
        let wear_orbits = match self {
            Task::Wear(w) => Some(!w.orbits_at.is_empty()),
            _ => None,
        };
        // `random` and `montecarlo` take a prefix too: their figure files.
        let prefixed = match self {
            Task::Random(r) => Some(super::random::svg_paths(r.svg.as_deref())),
            Task::Montecarlo(m) => Some(super::montecarlo::svg_paths(m.svg.as_deref())),
            _ => None,
        };
        let (svg, csv, out) = t.output_slots();
        let mut paths = Vec::new();
        if let Some(figs) = prefixed {
            paths.extend(figs);
        } else if let Some(Some(p)) = svg.map(|s| s.clone()) {
            match wear_orbits {
                Some(orbits) => {
                    for name in ["ratio", "work", "gaps"] {
                        paths.push(format!("{p}-{name}.svg"));
                    }
                    if orbits {
                        paths.push(format!("{p}-orbits.svg"));
                    }
                }
                None => paths.push(p),
            }
        }
        for slot in [csv, out].into_iter().flatten() {
            if let Some(p) = slot.clone() {
                paths.push(p);
            }
        }
        paths
    }

    /// Check every output before the run: the figure prefix of `wear`, `random` and
    /// `montecarlo` must itself name a file ([`crate::files::check_name`]: `--svg .` wrote the
    /// dotfiles `.-ratio.svg`, ...), then every path of [`Task::output_paths`]
    /// ([`crate::files::check_targets`]).
    ///
    /// # Errors
    /// The first [`crate::files::FilesError`].
    pub fn check_outputs(&self) -> Result<(), crate::files::FilesError> {
        let prefix = match self {
            Task::Wear(t) => t.svg.as_deref(),
            Task::Random(t) => t.svg.as_deref(),
            Task::Montecarlo(t) => t.svg.as_deref(),
            _ => None,
        };
        if let Some(p) = prefix {
            crate::files::check_name(p)?;
        }
        crate::files::check_targets(&self.output_paths())
    }

    /// Resolve every output path of a scene file's task relative to the scene file and keep it
    /// inside the scene's directory unless `allow_outside` ([`crate::files::resolve_scene_path`];
    /// the field is named `task.svg`, `task.csv`, `task.out`).
    ///
    /// # Errors
    /// The [`crate::files::FilesError`] of the first path that leaves the directory.
    pub fn resolve_scene_paths(
        &mut self,
        scene_file: &str,
        allow_outside: bool,
    ) -> Result<(), crate::files::FilesError> {
        let (svg, csv, out) = self.output_slots();
        for (field, slot) in [("task.svg", svg), ("task.csv", csv), ("task.out", out)] {
            if let Some(slot) = slot {
                if let Some(p) = slot.as_ref() {
                    let r = crate::files::resolve_scene_path(scene_file, p, field, allow_outside)?;
                    *slot = Some(r.to_string_lossy().into_owned());
                }
            }
        }
        Ok(())
    }

    /// Put the `run --svg/--csv/--out` paths into the task.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the option when the task has no such output.
    pub fn override_outputs(
        &mut self,
        svg: Option<String>,
        csv: Option<String>,
        out: Option<String>,
    ) -> Result<(), SceneError> {
        let kind = serde_json::to_value(&*self)
            .ok()
            .and_then(|v| v.get("kind").and_then(|k| k.as_str().map(String::from)))
            .unwrap_or_default();
        let refuse =
            |opt: &str| SceneError::invalid(opt, "given", format!("not for a `{kind}` task"));
        let (t_svg, t_csv, t_out) = self.output_slots();
        for (opt, given, slot) in [
            ("--svg", svg, t_svg),
            ("--csv", csv, t_csv),
            ("--out", out, t_out),
        ] {
            match (given, slot) {
                (None, _) => {}
                (Some(p), Some(slot)) => *slot = Some(p),
                (Some(_), None) => return Err(refuse(opt)),
            }
        }
        Ok(())
    }
}

impl Task {
    /// Put the `run --shard K/N` part into a task that shards (`diagram`, `map`).
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming `--shard` when the task does not shard.
    pub fn override_shard(&mut self, shard: Option<String>) -> Result<(), SceneError> {
        let Some(s) = shard else { return Ok(()) };
        match self {
            Task::Diagram(t) => t.shard = Some(s),
            Task::Map(t) => t.shard = Some(s),
            Task::Calibrate(t) => t.shard = Some(s),
            Task::Basin(t) => t.shard = Some(s),
            Task::Montecarlo(t) => t.shard = Some(s),
            _ => {
                return Err(SceneError::invalid(
                    "--shard",
                    s,
                    "a scene whose task shards (kind `diagram`, `map`, `calibrate`, `basin` or `montecarlo`)",
                ))
            }
        }
        Ok(())
    }
}
