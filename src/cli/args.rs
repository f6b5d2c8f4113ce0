//! The clap definitions of the command line: one args struct per subcommand (the flags, their
//! defaults and help texts), resolved into a scene task by `cli::resolve`.

use crate::model::ModelConfig;
use crate::poincare::SectionKind;
use crate::scene::trajectory::PlotKind;
use crate::scene::{IntegratorKind, SceneError};
use clap::{Args, Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "vibroimpact",
    version,
    about = "Vibro-impact dynamics and impact wear of loosely supported rods"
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

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Eigenfrequencies of the beam without contact (FE and continuous).
    Modes(ModesArgs),
    /// Integrate the model over forcing periods and report the contact switches.
    Simulate(SimulateArgs),
    /// Find a periodic orbit (fixed point of P^k) by Newton, with its Floquet multipliers.
    Orbit(OrbitArgs),
    /// Largest Lyapunov exponent of the Poincaré map: > 0 on a chaotic attractor (the paper's
    /// chaos at 6.515), ln|mu_max| per iterate on a stable periodic orbit.
    Lyapunov(LyapunovArgs),
    /// Continue a branch of periodic orbits in a parameter and locate its bifurcations.
    Continue(ContinueArgs),
    /// Follow a located fold, flip, Neimark-Sacker, symmetry breaking, grazing or impact-count
    /// change in a second parameter (two-parameter bifurcation curve).
    Curve(CurveArgs),
    /// Brute-force bifurcation diagram: the last --keep of --transient + --keep map iterates
    /// for each parameter value (paper Fig. 2), parallel over the values.
    Diagram(DiagramArgs),
    /// Join the shard documents (diagram --shard K/N --out FILE) of one sweep.
    Merge(MergeArgs),
    /// Contact-node trajectory: phase portrait, time history or stroboscopic points
    /// (paper Figs. 3-5, 10, 11, 16).
    Trajectory(TrajectoryArgs),
    /// Displacement PSD of the contact node in steady state (paper Fig. 6).
    Psd(PsdArgs),
    /// Follow a stable orbit while one face wears (eq. 13; default the paper's site 1, --face to choose): gaps, work-rates, wear time, lifetime.
    Wear(WearArgs),
    /// Rank candidate beam configurations by their distance to the paper's fingerprint.
    Calibrate(CalibrateArgs),
    /// Stable and unstable half-manifolds of a period-one saddle and their homoclinic
    /// intersections (paper Figs. 19-20).
    Manifold(ManifoldArgs),
    /// Basins of attraction of the foci next to a saddle by brute force (on a beam in the plane of the contact dof through the saddle).
    Basin(BasinArgs),
    /// Two-parameter map of the attractors (period map): each cell's attractor classified as
    /// period k, quasi-periodic, chaotic, non-impacting, escape or undecided (docs/scenes.md).
    Map(MapArgs),
    /// One long run under a stationary Gaussian load from a one-sided PSD (band-limited white or
    /// a table), integrated exactly, and its statistics: RMS, impact rate and work-rate per face
    /// with 95 % batch-means intervals, histograms (docs/random.md).
    Random(RandomArgs),
    /// Monte Carlo over load seeds and uncertain model values (--vary KEY=DIST:A,B): each sample
    /// one `random` run; the distributions of the work-rate per face and of the lifetime to a
    /// wear depth (work-rate held, eq. 6), percentiles and histograms; sharded with --shard K/N
    /// --out FILE and `merge` (docs/random.md).
    Montecarlo(MonteCarloArgs),
    /// Print the model's dimensionless matrices M, C, K, f, the contact (dof, stiffness, gaps),
    /// omega0 and X0 as one JSON document (for cross-checks, see validation/crosscheck/).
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
    /// Forcing frequency omega = Omega / omega0, in [1e-4, 1e4].
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) omega: f64,
    /// Number of forcing periods, 1..=1e9 (with --json, periods - transient <= 1e6; with --csv,
    /// periods * samples-per-period <= 2e7).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) periods: u64,
    /// Periods at the start whose events are not reported (< periods).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub(crate) transient: u64,
    /// Integrator.
    #[arg(long, value_enum, default_value_t = IntegratorKind::Exact)]
    pub(crate) integrator: IntegratorKind,
    /// Newmark step dtau (default T/256), at least max(T / 1e6, periods * T / 1e9).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) dt: Option<f64>,
    /// Start from the state in this JSON file ({"tau" or "period"+"phase", "x": [..], "v": [..]};
    /// the "final" object of a previous --json output works).
    #[arg(long)]
    pub(crate) initial: Option<String>,
    /// Write the contact-node trajectory (tau,x,v) to this CSV file.
    #[arg(long)]
    pub(crate) csv: Option<String>,
    /// Trajectory samples per forcing period for --csv.
    #[arg(long, default_value_t = 64, allow_negative_numbers = true)]
    pub(crate) samples_per_period: u32,
    /// No progress bar (it is also off when stderr is not a terminal).
    #[arg(long)]
    pub(crate) quiet: bool,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `orbit`
#[derive(Args)]
pub(crate) struct OrbitArgs {
    /// Forcing frequency omega, in [1e-4, 1e4].
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) omega: f64,
    /// Section: impact (Sigma, eq. 2) or time (Sigma_t, eq. 14).
    #[arg(long, value_enum, default_value_t = SectionKind::Impact)]
    pub(crate) section: SectionKind,
    /// Map iterates k: impacts on Sigma per orbit, or forcing periods on Sigma_t.
    #[arg(long, default_value_t = 1)]
    pub(crate) period: usize,
    /// Map iterates of the transient before Newton, 0..=1e7.
    #[arg(long, default_value_t = 300)]
    pub(crate) transient: usize,
    /// Start the transient from this state (as for simulate --initial).
    #[arg(long)]
    pub(crate) initial: Option<String>,
    /// Also report the mirror orbit (built by symmetry).
    #[arg(long)]
    pub(crate) mirror: bool,
    /// Impact section on this face, `K+` or `K-` (site K of `contacts.K`, from 0; default: site
    /// 0's positive face, the paper's Sigma); the report then lists every face.
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) face: Option<String>,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `lyapunov`
#[derive(Args)]
pub(crate) struct LyapunovArgs {
    /// Forcing frequency omega, in [1e-4, 1e4].
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) omega: f64,
    /// Section: time (Sigma_t, per forcing period) or impact (Sigma, per impact).
    #[arg(long, value_enum, default_value_t = SectionKind::Stroboscopic)]
    pub(crate) section: SectionKind,
    /// Map iterates before the tangent vector starts, 0..=1e7.
    #[arg(long, default_value_t = 300)]
    pub(crate) transient: usize,
    /// Map iterates averaged, 2..=1e7.
    #[arg(long, default_value_t = 2000)]
    pub(crate) iterates: usize,
    /// Start from this state (as for simulate --initial; the "state" of `orbit --json` works).
    #[arg(long)]
    pub(crate) initial: Option<String>,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `continue`
#[derive(Args)]
pub(crate) struct ContinueArgs {
    /// omega, or a numeric model key (contact.gap1, sdof.beta, ...).
    #[arg(long, default_value = "omega")]
    pub(crate) param: String,
    /// Start value.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) from: f64,
    /// End value.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) to: f64,
    /// Step (default |to - from| / 100).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) step: Option<f64>,
    /// Forcing frequency when --param is not omega.
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) omega: Option<f64>,
    /// Section: impact or time.
    #[arg(long, value_enum, default_value_t = SectionKind::Impact)]
    pub(crate) section: SectionKind,
    /// Map iterates k of the fixed point.
    #[arg(long, default_value_t = 1)]
    pub(crate) period: usize,
    /// Pseudo-arclength continuation (passes folds, traces unstable parts).
    #[arg(long)]
    pub(crate) arclength: bool,
    /// Map iterates of the transient that gives the first guess, 0..=1e7.
    #[arg(long, default_value_t = 300)]
    pub(crate) transient: usize,
    /// Start the transient from this state.
    #[arg(long)]
    pub(crate) initial: Option<String>,
    /// Do not locate bifurcations.
    #[arg(long)]
    pub(crate) no_locate: bool,
    /// Write the branch figure (SVG).
    #[arg(long)]
    pub(crate) svg: Option<String>,
    /// Write the branch points (CSV).
    #[arg(long)]
    pub(crate) csv: Option<String>,
    /// Add the work-rates <w>_1, <w>_2 of each point (eq. 9, Fig. 12).
    #[arg(long)]
    pub(crate) work_rate: bool,
    /// Start on the asymmetric branch (branch switching at the symmetric orbit found at --from).
    #[arg(long)]
    pub(crate) asymmetric: bool,
    /// Branch-switching depth 0..8: follow what is born at each located symmetry breaking,
    /// flip or fold, recursively; the report gets the tree of branches.
    #[arg(long, default_value_t = 0)]
    pub(crate) switch: usize,
    /// No progress bar (it is also off when stderr is not a terminal).
    #[arg(long)]
    pub(crate) quiet: bool,
    /// Impact section on this face, `K+` or `K-` (site K of `contacts.K`, from 0; default: site
    /// 0's positive face, the paper's Sigma).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) face: Option<String>,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `curve`
#[derive(Args)]
pub(crate) struct CurveArgs {
    /// The kind of point followed.
    #[arg(long, value_enum)]
    pub(crate) kind: crate::scene::curve::CurveTaskKind,
    /// The first parameter, solved for (omega only).
    #[arg(long, default_value = "omega")]
    pub(crate) param: String,
    /// The second parameter: a numeric model key (sdof.beta, contact.gap1, ...).
    #[arg(long)]
    pub(crate) param2: String,
    /// Start value of param2 (the model is set to it).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) from2: f64,
    /// End value of param2 (!= from2).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) to2: f64,
    /// Forcing frequency the point is searched from: continued in omega up and down by
    /// --search, the located point of the kind nearest to it is followed.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) start: f64,
    /// Half-width in omega of the search around --start.
    #[arg(long, default_value_t = 0.25, allow_negative_numbers = true)]
    pub(crate) search: f64,
    /// Arclength step of the search (default search / 50).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) search_step: Option<f64>,
    /// Number of steps in param2 (ignored with --step).
    #[arg(long, default_value_t = 50)]
    pub(crate) steps: usize,
    /// Step in param2 (default |to2 - from2| / steps).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) step: Option<f64>,
    /// Contact site of a grazing point (1 or 2).
    #[arg(long, default_value_t = 1)]
    pub(crate) site: u8,
    /// Map iterates (periods) of the transient that gives the first guess, 0..=1e7.
    #[arg(long, default_value_t = 3000)]
    pub(crate) transient: usize,
    /// Start the transient from this state.
    #[arg(long)]
    pub(crate) initial: Option<String>,
    /// Write the curve figure (SVG).
    #[arg(long)]
    pub(crate) svg: Option<String>,
    /// The face of a grazing point, `K+` or `K-` (overrides --site).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) face: Option<String>,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `diagram`
#[derive(Args)]
pub(crate) struct DiagramArgs {
    /// omega, or a numeric model key (contact.gap1, sdof.beta, force.amplitude, ...).
    #[arg(long, default_value = "omega")]
    pub(crate) param: String,
    /// First parameter value.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) from: f64,
    /// Last parameter value.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) to: f64,
    /// Number of parameter values (from and to included), 1..=1e6.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) steps: usize,
    /// Forcing frequency when --param is not omega.
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) omega: Option<f64>,
    /// Map iterates discarded per value, 0..=1e7.
    #[arg(long, default_value_t = 800, allow_negative_numbers = true)]
    pub(crate) transient: usize,
    /// Map iterates kept per value, 1..=1e5, and steps * keep <= 1e8.
    #[arg(long, default_value_t = 200, allow_negative_numbers = true)]
    pub(crate) keep: usize,
    /// Section: impact (Sigma, keeps v) or time (Sigma_t, keeps x and v).
    #[arg(long, value_enum, default_value_t = SectionKind::Impact)]
    pub(crate) section: SectionKind,
    /// Start each value from the previous value's final state (sequential within a shard).
    #[arg(long)]
    pub(crate) follow: bool,
    /// Start the first value from the state in this JSON file instead of rest (as for
    /// simulate --initial); with --follow the sweep starts on the orbit of that state.
    #[arg(long)]
    pub(crate) initial: Option<String>,
    /// Worker threads (default: one per core); the output does not depend on it.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) threads: Option<usize>,
    /// Compute only the K-th of N interleaved parts (values i with i mod N = K - 1).
    #[arg(long, value_name = "K/N")]
    pub(crate) shard: Option<String>,
    /// Write the data document (JSON; the input of `merge`).
    #[arg(long)]
    pub(crate) out: Option<String>,
    /// Write the kept points (CSV).
    #[arg(long)]
    pub(crate) csv: Option<String>,
    /// Write the figure (SVG).
    #[arg(long)]
    pub(crate) svg: Option<String>,
    /// No progress bar (it is also off when stderr is not a terminal).
    #[arg(long)]
    pub(crate) quiet: bool,
    #[command(flatten)]
    pub(crate) model: ModelArgs,
    /// Print the data document as JSON on stdout.
    #[arg(long)]
    pub(crate) json: bool,
}

// `merge`
#[derive(Args)]
pub(crate) struct MergeArgs {
    /// The shard documents, in any order.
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
    /// Forcing frequency (repeatable: one curve each, drawn solid, dotted, dashed).
    #[arg(long, required = true, allow_negative_numbers = true)]
    pub(crate) omega: Vec<f64>,
    /// A model key varied between curves at one omega (with --values), e.g. contact.gap1.
    #[arg(long)]
    pub(crate) param: Option<String>,
    /// Values of --param, comma-separated: one curve each.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub(crate) values: Vec<f64>,
    /// Forcing periods recorded.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) periods: u64,
    /// Forcing periods discarded first, 0..=1e8.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub(crate) transient: u64,
    /// Samples per forcing period (every contact switch is added).
    #[arg(long, default_value_t = 200, allow_negative_numbers = true)]
    pub(crate) samples_per_period: u32,
    /// Only the points on Sigma_t (one per period), drawn as circles (Fig. 10).
    #[arg(long)]
    pub(crate) strobe: bool,
    /// Phase portrait (v vs x) or time history (x vs tau).
    #[arg(long, value_enum, default_value_t = PlotKind::Phase)]
    pub(crate) plot: PlotKind,
    /// Axis ranges h0,h1,v0,v1 (x0,x1,v0,v1 for a phase portrait; tau0,tau1,x0,x1 for a
    /// time history).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) window: Option<String>,
    /// Reach the attractor by a ramp in omega from this value (from rest there), keeping the
    /// branch a slow sweep follows.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) follow_from: Option<f64>,
    /// Omegas in the ramp (each integrated --transient periods).
    #[arg(long, default_value_t = 20, allow_negative_numbers = true)]
    pub(crate) follow_steps: usize,
    /// Draw the mirror image x -> -x, v -> -v (the mirror orbit).
    #[arg(long)]
    pub(crate) mirror: bool,
    /// Write the points (CSV).
    #[arg(long)]
    pub(crate) csv: Option<String>,
    /// Write the figure (SVG).
    #[arg(long)]
    pub(crate) svg: Option<String>,
    /// Node drawn / analysed (default: the contact node; 0 for the s.d.o.f.).
    #[arg(long)]
    pub(crate) node: Option<usize>,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `psd`
#[derive(Args)]
pub(crate) struct PsdArgs {
    /// Forcing frequency (> 0).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) omega: f64,
    /// Forcing periods analysed.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) periods: u64,
    /// Forcing periods discarded first, 0..=1e8.
    #[arg(long, default_value_t = 500, allow_negative_numbers = true)]
    pub(crate) transient: u64,
    /// Samples per forcing period.
    #[arg(long, default_value_t = 64, allow_negative_numbers = true)]
    pub(crate) samples_per_period: u32,
    /// Upper end of the plotted frequency axis (default 10 omega).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) max_frequency: Option<f64>,
    /// Write frequency,psd (CSV).
    #[arg(long)]
    pub(crate) csv: Option<String>,
    /// Write the figure (SVG).
    #[arg(long)]
    pub(crate) svg: Option<String>,
    /// Node drawn / analysed (default: the contact node; 0 for the s.d.o.f.).
    #[arg(long)]
    pub(crate) node: Option<usize>,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `wear`
#[derive(Args)]
pub(crate) struct WearArgs {
    /// Forcing frequency omega, in [1e-4, 1e4].
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) omega: f64,
    /// Final gap of site 1 (units of X0).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) to_gap: f64,
    /// RK4 step in x1, in [1e-6, 1].
    #[arg(long, default_value_t = 0.01, allow_negative_numbers = true)]
    pub(crate) step: f64,
    /// Impact-map iterates of the transient that gives the start orbit, 0..=1e7.
    #[arg(long, default_value_t = 1000)]
    pub(crate) transient: usize,
    /// Start from this orbit (the JSON of `orbit --json`: its "state") or state file.
    #[arg(long)]
    pub(crate) from_orbit: Option<String>,
    /// Start from the asymmetric orbit found by branch switching at the symmetric one.
    #[arg(long)]
    pub(crate) asymmetric: bool,
    /// Start from the mirror image of the start orbit.
    #[arg(long)]
    pub(crate) mirror: bool,
    /// Gaps x1 at which to record the contact-node phase orbit (Fig. 16), comma-separated.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub(crate) orbits_at: Vec<f64>,
    /// Target gaps of the lifetime comparison, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "2,3",
        allow_negative_numbers = true
    )]
    pub(crate) targets: Vec<f64>,
    /// Keep following the orbit after it loses stability.
    #[arg(long)]
    pub(crate) follow_unstable: bool,
    /// Figure prefix: PREFIX-ratio.svg, PREFIX-work.svg, PREFIX-gaps.svg, PREFIX-orbits.svg.
    #[arg(long)]
    pub(crate) svg: Option<String>,
    /// Write the path (CSV).
    #[arg(long)]
    pub(crate) csv: Option<String>,
    /// No progress bar (it is also off when stderr is not a terminal).
    #[arg(long)]
    pub(crate) quiet: bool,
    /// The control face whose gap is the path's parameter, `K+` or `K-` (default: site 0's
    /// positive face, the paper's site 1).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) face: Option<String>,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `calibrate`
#[derive(Args)]
pub(crate) struct CalibrateArgs {
    /// The study's scene (task kind `calibrate`), e.g. validation/calibrate.json.
    #[arg(long)]
    pub(crate) scene: String,
    /// Evaluate only the K-th of N parts of the candidates (i mod N = K - 1); no second stage.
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
    /// Forcing frequency omega of the saddle, in [1e-4, 1e4].
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) omega: f64,
    /// Section: impact (Sigma, eq. 2) or time (Sigma_t, eq. 14).
    #[arg(long, value_enum, default_value_t = SectionKind::Impact)]
    pub(crate) section: SectionKind,
    /// Arclength of each half-manifold, scaled units (coordinates divided by the fixed
    /// points' size); (0, 1000].
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub(crate) length: f64,
    /// Reach the saddle by continuation from this omega (e.g. 4.8 for the s.d.o.f. at 4.4).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) continue_from: Option<f64>,
    /// Map iterates of the transient from rest before Newton, 0..=1e6.
    #[arg(long, default_value_t = 300)]
    pub(crate) transient: usize,
    /// Skip the stable half-manifolds (always skipped for the beam, which has no inverse map).
    #[arg(long)]
    pub(crate) no_stable: bool,
    /// Write the figure (SVG).
    #[arg(long)]
    pub(crate) svg: Option<String>,
    /// Write the curves (CSV).
    #[arg(long)]
    pub(crate) csv: Option<String>,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `basin`
#[derive(Args)]
pub(crate) struct BasinArgs {
    /// Forcing frequency omega, in [1e-4, 1e4].
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) omega: f64,
    /// Section: impact or time.
    #[arg(long, value_enum, default_value_t = SectionKind::Impact)]
    pub(crate) section: SectionKind,
    /// Cells per axis (2..=2000).
    #[arg(long, default_value_t = 100, allow_negative_numbers = true)]
    pub(crate) grid: i64,
    /// Window u0_min,u0_max,u1_min,u1_max (phase and v_c on Sigma, x_c and v_c on Sigma_t).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) window: Option<String>,
    /// Most map iterates per cell (1..=1000000).
    #[arg(long, default_value_t = 3000, allow_negative_numbers = true)]
    pub(crate) max_iter: i64,
    /// Arclength of the overlaid stable half-manifolds (default 10 on the s.d.o.f., 0 on a
    /// beam, which has none to overlay; 0: none).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) length: Option<f64>,
    /// Reach the saddle by continuation from this omega.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) continue_from: Option<f64>,
    /// Map iterates of the transient from rest before Newton, 0..=1e6.
    #[arg(long, default_value_t = 300)]
    pub(crate) transient: usize,
    /// Write the figure (SVG).
    #[arg(long)]
    pub(crate) svg: Option<String>,
    /// Compute only the K-th of N parts (cells c with c mod N = K - 1; needs --out).
    #[arg(long, value_name = "K/N")]
    pub(crate) shard: Option<String>,
    /// Write the basin document (JSON; the input of `merge`).
    #[arg(long)]
    pub(crate) out: Option<String>,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `map`
#[derive(Args)]
pub(crate) struct MapArgs {
    /// First parameter, along the rows (followed with --follow): omega or a numeric model key.
    #[arg(long, default_value = "omega")]
    pub(crate) param: String,
    /// First value of --param.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) from: f64,
    /// Last value of --param.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) to: f64,
    /// Values of --param (1..=10000).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) steps: usize,
    /// Second parameter, one row per value: omega or a numeric model key (sdof.beta, contact.gap1, ...).
    #[arg(long)]
    pub(crate) param2: String,
    /// First value of --param2.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) from2: f64,
    /// Last value of --param2.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) to2: f64,
    /// Values of --param2 (1..=10000; steps * steps2 <= 1000000).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) steps2: usize,
    /// Forcing frequency when neither parameter is omega.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) omega: Option<f64>,
    /// What the figure colours: period (class), lyapunov, impacts, work_rate.
    #[arg(long, value_enum, default_value_t = crate::scene::map::Measure::Period)]
    pub(crate) measure: crate::scene::map::Measure,
    /// Map iterates discarded per cell, 0..=1e8.
    #[arg(long, default_value_t = 1000, allow_negative_numbers = true)]
    pub(crate) transient: usize,
    /// Map iterates recorded per cell, 2 max_period..=1e7.
    #[arg(long, default_value_t = 200, allow_negative_numbers = true)]
    pub(crate) iterates: usize,
    /// Start each cell of a row from the previous cell's final state (the first from rest).
    #[arg(long)]
    pub(crate) follow: bool,
    /// Worker threads (default: one per core); the output does not depend on it.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) threads: Option<usize>,
    /// Compute only the K-th of N parts (rows j with j mod N = K - 1).
    #[arg(long, value_name = "K/N")]
    pub(crate) shard: Option<String>,
    /// Write the data document (JSON; the input of `merge`).
    #[arg(long)]
    pub(crate) out: Option<String>,
    /// Write one line per cell (CSV).
    #[arg(long)]
    pub(crate) csv: Option<String>,
    /// Write the figure (SVG).
    #[arg(long)]
    pub(crate) svg: Option<String>,
    /// No progress bar (it is also off when stderr is not a terminal).
    #[arg(long)]
    pub(crate) quiet: bool,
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
    /// Compute only part K of N of a scene whose task shards (diagram, map).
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
    /// Seed of the synthesis.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub(crate) seed: u64,
    /// Batch length in correlation times (20 batches), in [1, 1e4].
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
    pub(crate) batch_factor: f64,
    /// Transient in correlation times, in [0, 1e4].
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
    pub(crate) transient_factor: f64,
    /// Load samples per period of the highest frequency, 4..=1000.
    #[arg(long, default_value_t = 20)]
    pub(crate) points_per_period: usize,
    /// Histogram bins, 1..=1000.
    #[arg(long, default_value_t = 30)]
    pub(crate) bins: usize,
    /// Write the histograms (CSV: site,quantity,lo,hi,count).
    #[arg(long)]
    pub(crate) csv: Option<String>,
    /// Write the figures PREFIX-impacts.svg, PREFIX-forces.svg (histograms) and PREFIX-psd.svg
    /// (displacement PSD of the contact node).
    #[arg(long, value_name = "PREFIX")]
    pub(crate) svg: Option<String>,
    /// No progress bar (it is also off when stderr is not a terminal).
    #[arg(long)]
    pub(crate) quiet: bool,
    #[command(flatten)]
    pub(crate) common: Common,
}

// `montecarlo`
#[derive(Args)]
pub(crate) struct MonteCarloArgs {
    /// Band-limited white noise LO,HI (dimensionless angular frequency, like omega).
    #[arg(
        long,
        value_name = "LO,HI",
        conflicts_with = "spectrum_file",
        allow_hyphen_values = true
    )]
    pub(crate) band: Option<String>,
    /// RMS of the load multiplier s; with --band.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) rms: Option<f64>,
    /// A tabulated one-sided PSD S(omega): one `omega S` pair a line (# comments).
    #[arg(long)]
    pub(crate) spectrum_file: Option<String>,
    /// Study seed: sample i draws its load seed and model values from (seed, i) alone.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub(crate) seed: u64,
    /// Number of samples, 1..=1000000.
    #[arg(long, default_value_t = 100, allow_negative_numbers = true)]
    pub(crate) samples: i64,
    /// An uncertain model value (repeatable): KEY=normal:MEAN,SD, KEY=uniform:LO,HI or
    /// KEY=lognormal:MEDIAN,SIGMA (SIGMA of the logarithm), KEY a real-valued model key
    /// (contact.gap1, contact.stiffness, beam.c_k, sdof.zeta, ...).
    #[arg(long, value_name = "KEY=DIST:A,B", allow_hyphen_values = true)]
    pub(crate) vary: Vec<String>,
    /// Batch length of each sample's run in correlation times (20 batches), in [0.01, 1e4].
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
    pub(crate) batch_factor: f64,
    /// Transient of each run in correlation times, in [0, 1e4].
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
    pub(crate) transient_factor: f64,
    /// Load samples per period of the highest frequency, 4..=1000.
    #[arg(long, default_value_t = 20)]
    pub(crate) points_per_period: usize,
    /// Wear depth of the lifetime (gap units X0), > 0.
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
    pub(crate) depth: f64,
    /// Percentiles reported, comma separated, each in [0, 100].
    #[arg(
        long,
        value_name = "P,P,...",
        default_value = "1,5,10,25,50,75,90,95,99",
        allow_hyphen_values = true
    )]
    pub(crate) percentiles: String,
    /// Histogram bins, 1..=1000.
    #[arg(long, default_value_t = 30)]
    pub(crate) bins: usize,
    /// Compute only the K-th of N parts (samples i with i mod N = K - 1; needs --out).
    #[arg(long, value_name = "K/N")]
    pub(crate) shard: Option<String>,
    /// Write the Monte Carlo document (JSON; the input of `merge`).
    #[arg(long)]
    pub(crate) out: Option<String>,
    /// Write one line per sample (CSV).
    #[arg(long)]
    pub(crate) csv: Option<String>,
    /// Write the figures PREFIX-work.svg and PREFIX-lifetime.svg (histograms).
    #[arg(long, value_name = "PREFIX")]
    pub(crate) svg: Option<String>,
    /// No progress bar (it is also off when stderr is not a terminal).
    #[arg(long)]
    pub(crate) quiet: bool,
    #[command(flatten)]
    pub(crate) common: Common,
}
