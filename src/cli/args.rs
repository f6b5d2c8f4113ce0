//! The clap definitions of the command line: one args struct per subcommand. A task's options
//! are its scene settings struct (`scene::<task>::XTask` derives `clap::Args` and is flattened
//! here: its fields, defaults and doc comments are the flags, defaults and help texts); an args
//! struct adds only what the command line has and the scene has not, or has in another form
//! (`--initial FILE`, `--window` as text, `--quiet`, the model and `--json`), put into the
//! task by `cli::convert`.

use crate::model::ModelConfig;
use crate::random::montecarlo::DEFAULT_PERCENTILES;
use crate::scene::continuation::ContinueTask;
use crate::scene::curve::CurveTask;
use crate::scene::diagram::DiagramTask;
use crate::scene::lyapunov::LyapunovTask;
use crate::scene::manifold::ManifoldTask;
use crate::scene::map::MapTask;
use crate::scene::montecarlo::MonteCarloTask;
use crate::scene::orbit::OrbitTask;
use crate::scene::psd::PsdTask;
use crate::scene::random::RandomTask;
use crate::scene::trajectory::TrajectoryTask;
use crate::scene::wear::WearTask;
use crate::scene::{basin, basin::BasinTask, SceneError, SimulateTask};
use clap::{Args, Parser, Subcommand};

/// The memory bound of the exact integrator's contact-state tables, as `--help` states it
/// (`STATE_TABLES_BYTES`, `EIGEN_CACHE_BYTES`; a test checks the figures).
pub(crate) const MEMORY_HELP: &str = "Memory: the exact integrator builds the eigendecomposition \
of a contact state on its first entry and keeps those of the states it enters within 2 GiB per \
task, split among the integrators the task runs at once (one per worker thread), at least 256 MiB \
each (least recently used out; a state entered again is rebuilt, to the same bits); they are \
shared through a process-wide cache of a quarter of an integrator's bound, at least 64 MiB (least \
recently used out), with the other integrators of the model (other omegas, worker threads). The \
environment variable VIBROIMPACT_TABLE_MIB=N (16..=16384) sets each integrator's bound to N MiB \
instead, and the cache's to N / 4 MiB, at least 64: a rod with many contact sites enters hundreds \
of states, and a bound that holds them all builds each once, for every omega of a sweep (more \
memory, less time, the same output; the figures a task's Memory paragraph states assume it \
unset). A run whose integrators built 100 tables or more again after the bound dropped them ends \
with a note on stderr naming the bound that would have held every state it entered.";

/// The "Memory: ..." paragraph of subcommand `task` ([`crate::scene::memory::TaskMemory::help`]).
fn memory_help(task: &str) -> String {
    crate::scene::memory::task(task)
        .map(|t| t.help())
        .unwrap_or_default()
}

#[derive(Parser)]
#[command(
    name = "vibroimpact",
    version,
    about = "Vibro-impact dynamics and impact wear of loosely supported rods",
    after_long_help = MEMORY_HELP
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Args, Clone)]
pub(crate) struct ModelArgs {
    /// Model: the FE beam or the s.d.o.f. oscillator.
    #[arg(long, value_parser = ["beam", "sdof"])]
    pub(crate) model: Option<String>,
    /// Override a model value by its scene key, e.g. beam.elements=8, contact.node=4,
    /// force.position_m=0.5, contact.gap1=1.3, sdof.zeta=0.01 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub(crate) set: Vec<String>,
}

impl ModelArgs {
    /// Apply the `--model` / `--set` options in order, then validate once
    /// ([`crate::scene::apply_sets`]).
    pub(crate) fn apply(&self, cfg: &mut ModelConfig) -> Result<(), SceneError> {
        crate::scene::apply_sets(cfg, &self.assignments())
    }

    /// The `--model` and `--set` options as `KEY=VALUE` assignments, in order.
    pub(crate) fn assignments(&self) -> Vec<String> {
        let mut all: Vec<String> = self.model.iter().map(|m| format!("model={m}")).collect();
        all.extend(self.set.iter().cloned());
        all
    }
}

// The options at the end of most subcommands: the model and `--json`.
#[derive(Args)]
pub(crate) struct Common {
    #[command(flatten)]
    pub(crate) model: ModelArgs,
    /// Print one JSON document.
    #[arg(long)]
    pub(crate) json: bool,
}

// `--quiet` of the subcommands with a progress bar.
#[derive(Args)]
pub(crate) struct Progress {
    /// No progress bar (it is also off when stderr is not a terminal).
    #[arg(long)]
    pub(crate) quiet: bool,
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Eigenfrequencies of the beam without contact (FE and continuous).
    #[command(after_long_help = memory_help("modes"))]
    Modes(ModesArgs),
    /// Integrate the model over forcing periods and report the contact switches.
    #[command(after_long_help = memory_help("simulate"))]
    Simulate(SimulateArgs),
    /// Find a periodic orbit (fixed point of P^k) by Newton, with its Floquet multipliers.
    #[command(after_long_help = memory_help("orbit"))]
    Orbit(OrbitArgs),
    /// Largest Lyapunov exponent of the Poincaré map: > 0 on a chaotic attractor (the paper's
    /// chaos at 6.515), ln|mu_max| per iterate on a stable periodic orbit.
    #[command(after_long_help = memory_help("lyapunov"))]
    Lyapunov(LyapunovArgs),
    /// Continue a branch of periodic orbits in a parameter and locate its bifurcations.
    #[command(after_long_help = memory_help("continue"))]
    Continue(ContinueArgs),
    /// Follow a located fold, flip, Neimark-Sacker, symmetry breaking, grazing or impact-count
    /// change in a second parameter (two-parameter bifurcation curve).
    #[command(after_long_help = memory_help("curve"))]
    Curve(CurveArgs),
    /// Brute-force bifurcation diagram: the last --keep of --transient + --keep map iterates
    /// for each parameter value (paper Fig. 2), parallel over the values.
    #[command(after_long_help = memory_help("diagram"))]
    Diagram(DiagramArgs),
    /// Join the shard documents (diagram --shard K/N --out FILE) of one sweep.
    #[command(after_long_help = memory_help("merge"))]
    Merge(MergeArgs),
    /// Contact-node trajectory: phase portrait, time history or stroboscopic points
    /// (paper Figs. 3-5, 10, 11, 16).
    #[command(after_long_help = memory_help("trajectory"))]
    Trajectory(TrajectoryArgs),
    /// Displacement PSD of the contact node in steady state (paper Fig. 6).
    #[command(after_long_help = memory_help("psd"))]
    Psd(PsdArgs),
    /// Follow a stable orbit while one face wears (eq. 13; default the paper's site 1, --face to choose): gaps, work-rates, wear time, lifetime.
    #[command(after_long_help = memory_help("wear"))]
    Wear(WearArgs),
    /// Rank candidate beam configurations by their distance to the paper's fingerprint.
    #[command(after_long_help = memory_help("calibrate"))]
    Calibrate(CalibrateArgs),
    /// Stable and unstable half-manifolds of a period-one saddle and their homoclinic
    /// intersections (paper Figs. 19-20).
    #[command(after_long_help = memory_help("manifold"))]
    Manifold(ManifoldArgs),
    /// Basins of attraction of the foci next to a saddle by brute force (on a beam in the plane of the contact dof through the saddle).
    #[command(after_long_help = memory_help("basin"))]
    Basin(BasinArgs),
    /// Two-parameter map of the attractors (period map): each cell's attractor classified as
    /// period k, quasi-periodic, chaotic, non-impacting, escape or undecided (docs/scenes.md).
    #[command(after_long_help = memory_help("map"))]
    Map(MapArgs),
    /// One long run under a stationary Gaussian load from a one-sided PSD (band-limited white or
    /// a table), integrated exactly, and its statistics: RMS, impact rate and work-rate per face
    /// with 95 % batch-means intervals, histograms (docs/random.md).
    #[command(after_long_help = memory_help("random"))]
    Random(RandomArgs),
    /// Monte Carlo over load seeds and uncertain model values (--vary KEY=DIST:A,B): each sample
    /// one `random` run; the distributions of the work-rate per face and of the lifetime to a
    /// wear depth (work-rate held, eq. 6), percentiles and histograms; sharded with --shard K/N
    /// --out FILE and `merge` (docs/random.md).
    #[command(after_long_help = memory_help("montecarlo"))]
    Montecarlo(MonteCarloArgs),
    /// Print the model's dimensionless matrices M, C, K, f, the contact (dof, stiffness, gaps),
    /// omega0 and X0 as one JSON document (for cross-checks, see validation/crosscheck/).
    #[command(after_long_help = memory_help("export"))]
    Export(ExportArgs),
    /// Run a scene file (model + task), see docs/scenes.md.
    ///
    /// The task's `kind` is one of: modes, simulate, orbit, continue, curve, lyapunov, wear,
    /// calibrate, diagram, trajectory, psd, manifold, basin, map, random, montecarlo.
    ///
    /// Output paths in the scene (`svg`, `csv`, `out`) are resolved relative to the scene file and
    /// must stay inside its directory (no absolute path, no `..`) unless --allow-outside-paths;
    /// paths given here (--svg, --csv, --out) are taken as they are. Every written file is listed
    /// on stderr (`wrote PATH`).
    #[command(after_long_help = memory_help("run"))]
    Run(RunArgs),
}

// `modes`
#[derive(Args)]
pub(crate) struct ModesArgs {
    /// Number of elements (default 4, the paper's mesh).
    #[arg(long)]
    pub(crate) elements: Option<usize>,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `simulate`
#[derive(Args)]
pub(crate) struct SimulateArgs {
    #[command(flatten)]
    pub(crate) task: SimulateTask,
    /// Start from the state in this JSON file ({"tau" or "period"+"phase", "x": [..], "v": [..]};
    /// the "final" object of a previous --json output works).
    #[arg(long)]
    pub(crate) initial: Option<String>,
    #[command(flatten)]
    pub(crate) progress: Progress,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `orbit`
#[derive(Args)]
pub(crate) struct OrbitArgs {
    #[command(flatten)]
    pub(crate) task: OrbitTask,
    /// Start the transient from this state (as for simulate --initial).
    #[arg(long)]
    pub(crate) initial: Option<String>,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `lyapunov`
#[derive(Args)]
pub(crate) struct LyapunovArgs {
    #[command(flatten)]
    pub(crate) task: LyapunovTask,
    /// Start from this state (as for simulate --initial; the "state" of `orbit --json` works).
    #[arg(long)]
    pub(crate) initial: Option<String>,
    #[command(flatten)]
    pub(crate) progress: Progress,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `continue`
#[derive(Args)]
pub(crate) struct ContinueArgs {
    #[command(flatten)]
    pub(crate) task: ContinueTask,
    /// Start the transient from this state.
    #[arg(long)]
    pub(crate) initial: Option<String>,
    #[command(flatten)]
    pub(crate) progress: Progress,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `curve`
#[derive(Args)]
pub(crate) struct CurveArgs {
    #[command(flatten)]
    pub(crate) task: CurveTask,
    /// Start the transient from this state.
    #[arg(long)]
    pub(crate) initial: Option<String>,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `diagram`
#[derive(Args)]
pub(crate) struct DiagramArgs {
    #[command(flatten)]
    pub(crate) task: DiagramTask,
    /// Start the first value from the state in this JSON file instead of rest (as for
    /// simulate --initial); with --follow the sweep starts on the orbit of that state.
    #[arg(long)]
    pub(crate) initial: Option<String>,
    #[command(flatten)]
    pub(crate) progress: Progress,
    #[command(flatten)]
    pub(crate) model: ModelArgs,
    /// Print the data document as JSON on stdout.
    #[arg(long)]
    pub(crate) json: bool,
}

// `merge`
#[derive(Args)]
pub(crate) struct MergeArgs {
    /// The shard documents, in any order (each at most 256 MiB, `files::DOCUMENT_MAX_BYTES`).
    #[arg(required = true)]
    pub(crate) files: Vec<String>,
    /// Write the merged document here.
    #[arg(long)]
    pub(crate) out: String,
    /// Also write the kept points (CSV).
    #[arg(long)]
    pub(crate) csv: Option<String>,
    /// Also write the figure (SVG).
    #[arg(long)]
    pub(crate) svg: Option<String>,
    /// Print a JSON summary.
    #[arg(long)]
    pub(crate) json: bool,
}

// `trajectory`
#[derive(Args)]
pub(crate) struct TrajectoryArgs {
    #[command(flatten)]
    pub(crate) task: TrajectoryTask,
    /// Axis ranges h0,h1,v0,v1 (x0,x1,v0,v1 for a phase portrait; tau0,tau1,x0,x1 for a
    /// time history).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) window: Option<String>,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `psd`
#[derive(Args)]
pub(crate) struct PsdArgs {
    #[command(flatten)]
    pub(crate) task: PsdTask,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `wear`
#[derive(Args)]
pub(crate) struct WearArgs {
    #[command(flatten)]
    pub(crate) task: WearTask,
    /// Start from this orbit (the JSON of `orbit --json`: its "state") or state file.
    #[arg(long)]
    pub(crate) from_orbit: Option<String>,
    #[command(flatten)]
    pub(crate) progress: Progress,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `calibrate`
#[derive(Args)]
pub(crate) struct CalibrateArgs {
    /// The study's scene (task kind `calibrate`, at most 1 MiB), e.g. validation/calibrate.json;
    /// at most 10000 candidates (contact_nodes x positions_m x 2 omega0 x contact_damping) and 100
    /// in the second stage (`scene::calibrate::MAX_CANDIDATES`, `MAX_SECOND_STAGE`).
    #[arg(long)]
    pub(crate) scene: String,
    /// Evaluate only the K-th of N parts of the candidates (i mod N = K - 1); no second stage; needs --out.
    #[arg(long, value_name = "K/N")]
    pub(crate) shard: Option<String>,
    /// Write the calibration document (JSON; the input of `merge`).
    #[arg(long)]
    pub(crate) out: Option<String>,
    /// Write the figure (SVG).
    #[arg(long)]
    pub(crate) svg: Option<String>,
    /// No progress lines on stderr.
    #[arg(long)]
    pub(crate) quiet: bool,
    /// Print one JSON document.
    #[arg(long)]
    pub(crate) json: bool,
}

// `manifold`
#[derive(Args)]
pub(crate) struct ManifoldArgs {
    #[command(flatten)]
    pub(crate) task: ManifoldTask,
    /// Skip the stable half-manifolds (always skipped for the beam, which has no inverse map).
    #[arg(long)]
    pub(crate) no_stable: bool,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `basin`: `--grid` and `--max-iter` read as signed integers, so that a negative one is
// refused with the task's range (`convert`).
#[derive(Args)]
pub(crate) struct BasinArgs {
    #[command(flatten)]
    pub(crate) task: BasinTask,
    /// Cells per axis (2..=2000).
    #[arg(long, default_value_t = basin::default_grid() as i64, allow_negative_numbers = true)]
    pub(crate) grid: i64,
    /// Window u0_min,u0_max,u1_min,u1_max (phase and v_c on Sigma, x_c and v_c on Sigma_t).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) window: Option<String>,
    /// Most map iterates per cell (1..=1000000).
    #[arg(
        long,
        default_value_t = basin::default_max_iter() as i64,
        allow_negative_numbers = true
    )]
    pub(crate) max_iter: i64,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `map`
#[derive(Args)]
pub(crate) struct MapArgs {
    #[command(flatten)]
    pub(crate) task: MapTask,
    #[command(flatten)]
    pub(crate) progress: Progress,
    #[command(flatten)]
    pub(crate) model: ModelArgs,
    /// Print a JSON summary (cells, class counts, study hash).
    #[arg(long)]
    pub(crate) json: bool,
}

// `export`
#[derive(Args)]
pub(crate) struct ExportArgs {
    #[command(flatten)]
    pub(crate) model: ModelArgs,
    /// Print one JSON document (the only output format; accepted for symmetry).
    #[arg(long)]
    pub(crate) json: bool,
}

// `run`
#[derive(Args)]
pub(crate) struct RunArgs {
    /// The scene file (at most 1 MiB of UTF-8 JSON; a byte-order mark is accepted).
    pub(crate) scene: String,
    /// Let the scene's output paths be absolute or leave the scene's directory.
    #[arg(long)]
    pub(crate) allow_outside_paths: bool,
    /// Write the task's figure here (overrides the scene's `svg`).
    #[arg(long)]
    pub(crate) svg: Option<String>,
    /// Write the task's CSV here (overrides the scene's `csv`).
    #[arg(long)]
    pub(crate) csv: Option<String>,
    /// Write a diagram's data document here (overrides the scene's `out`).
    #[arg(long)]
    pub(crate) out: Option<String>,
    /// Compute only part K of N of a scene whose task shards (diagram, map, calibrate, basin,
    /// montecarlo), written to the file given by --out (required with it).
    #[arg(long, value_name = "K/N")]
    pub(crate) shard: Option<String>,
    /// No progress bar.
    #[arg(long)]
    pub(crate) quiet: bool,
    /// Override a model value of the scene (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub(crate) set: Vec<String>,
    /// Print one JSON document.
    #[arg(long)]
    pub(crate) json: bool,
}

// `random`
#[derive(Args)]
pub(crate) struct RandomArgs {
    #[command(flatten)]
    pub(crate) load: LoadArgs,
    #[command(flatten)]
    pub(crate) task: RandomTask,
    #[command(flatten)]
    pub(crate) progress: Progress,
    #[command(flatten)]
    pub(crate) common: Common,
}

// The load spectrum of `random` and `montecarlo` (`convert`).
#[derive(Args)]
pub(crate) struct LoadArgs {
    /// Band-limited white noise LO,HI (dimensionless angular frequency, like omega).
    #[arg(
        long,
        value_name = "LO,HI",
        conflicts_with = "spectrum_file",
        allow_hyphen_values = true
    )]
    pub(crate) band: Option<String>,
    /// RMS of the load multiplier s (the load is f s(tau), f the harmonic load's amplitude);
    /// with --band.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) rms: Option<f64>,
    /// A tabulated one-sided PSD S(omega): one `omega S` pair a line (# comments).
    #[arg(long)]
    pub(crate) spectrum_file: Option<String>,
}

// `montecarlo`: `--samples` read as a signed integer as basin's `--grid`; `--vary` and
// `--percentiles` parsed by `convert`.
#[derive(Args)]
pub(crate) struct MonteCarloArgs {
    #[command(flatten)]
    pub(crate) load: LoadArgs,
    #[command(flatten)]
    pub(crate) task: MonteCarloTask,
    /// Number of samples, 1..=1000000.
    #[arg(long, default_value_t = 100, allow_negative_numbers = true)]
    pub(crate) samples: i64,
    /// An uncertain model value (repeatable): KEY=normal:MEAN,SD, KEY=uniform:LO,HI or
    /// KEY=lognormal:MEDIAN,SIGMA (SIGMA of the logarithm), KEY a real-valued model key
    /// (contact.gap1, contact.stiffness, beam.c_k, sdof.zeta, ...).
    #[arg(long, value_name = "KEY=DIST:A,B", allow_hyphen_values = true)]
    pub(crate) vary: Vec<String>,
    /// Percentiles reported, comma separated, each in [0, 100].
    #[arg(
        long,
        value_name = "P,P,...",
        default_value = super::comma_list(&DEFAULT_PERCENTILES),
        allow_hyphen_values = true
    )]
    pub(crate) percentiles: String,
    #[command(flatten)]
    pub(crate) progress: Progress,
    #[command(flatten)]
    pub(crate) common: Common,
}

#[cfg(test)]
mod tests {
    use super::MEMORY_HELP;
    use crate::integrate::exact::{EIGEN_CACHE_BYTES, STATE_TABLES_BYTES};

    #[test]
    fn the_help_states_the_memory_bounds_in_force() {
        let task = crate::scene::memory::TASK_TABLES_MIB;
        assert_eq!(task % 1024, 0, "stated in GiB");
        let tables = format!(
            "within {} GiB per task, split among the integrators the task runs at once (one per \
             worker thread), at least {} MiB each",
            task >> 10,
            STATE_TABLES_BYTES >> 20
        );
        let cache = format!(
            "cache of a quarter of an integrator's bound, at least {} MiB",
            EIGEN_CACHE_BYTES >> 20
        );
        assert_eq!(crate::integrate::exact::eigen_cache_for(1 << 32), 1 << 30);
        assert_eq!(
            crate::integrate::exact::eigen_cache_for(1 << 20),
            EIGEN_CACHE_BYTES
        );
        assert!(MEMORY_HELP.contains(&tables), "{MEMORY_HELP}");
        assert!(MEMORY_HELP.contains(&cache), "{MEMORY_HELP}");
        let (lo, hi) = crate::integrate::exact::TABLE_MIB_RANGE;
        let var = format!("{}=N ({lo}..={hi})", crate::cli::TABLE_MIB_VAR);
        assert!(MEMORY_HELP.contains(&var), "{MEMORY_HELP}");
        let noted = format!("built {} tables or more", crate::cli::REBUILDS_NOTED);
        assert!(MEMORY_HELP.contains(&noted), "{MEMORY_HELP}");
    }
}
