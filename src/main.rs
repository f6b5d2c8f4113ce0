//! The `vibroimpact` command line: one subcommand per task, `--json` for one JSON document on
//! stdout, files written atomically, exit code 2 with a message on stderr for any error.

use clap::{Args, Parser, Subcommand};
use std::process::ExitCode;
use vibroimpact::model::ModelConfig;
use vibroimpact::poincare::SectionKind;
use vibroimpact::scene::calibrate::{run_calibrate, CalibrateTask};
use vibroimpact::scene::figures::{
    diagram_csv, diagram_figure, merge_diagrams, periodic_windows, run_diagram, run_psd,
    run_trajectory, DiagramDoc, DiagramTask, PlotKind, PsdTask, TrajectoryTask,
};
use vibroimpact::scene::manifolds::{run_basin, run_manifold, BasinTask, ManifoldTask};
use vibroimpact::scene::orbits::{
    run_continue, run_lyapunov, run_orbit, ContinueTask, LyapunovTask, OrbitTask,
};
use vibroimpact::scene::tasks::{
    run_export, run_modes, run_simulate, InitialState, ModesReport, SimulateReport,
};
use vibroimpact::scene::wear::{run_wear, WearTask};
use vibroimpact::scene::{
    apply_set, apply_sets, parse_json, write_atomic, IntegratorKind, Scene, SceneError,
    SimulateTask, Task,
};

/// `println!` that returns an error instead of panicking when stdout is closed (`| head`) or full.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
            .map_err(|e| SceneError::Io { path: "stdout".into(), message: e.to_string() })
    }};
}

#[derive(Parser)]
#[command(
    name = "vibroimpact",
    version,
    about = "Vibro-impact dynamics and impact wear of loosely supported rods"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Args, Clone)]
struct ModelArgs {
    /// Model: the FE beam or the s.d.o.f. oscillator.
    #[arg(long, value_parser = ["beam", "sdof"])]
    model: Option<String>,
    /// Override a model value by its scene key, e.g. beam.elements=8, contact.node=4,
    /// force.position_m=0.5, contact.gap1=1.3, sdof.zeta=0.01 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

impl ModelArgs {
    fn apply(&self, cfg: &mut ModelConfig) -> Result<(), SceneError> {
        let mut all: Vec<String> = self.model.iter().map(|m| format!("model={m}")).collect();
        all.extend(self.set.iter().cloned());
        apply_sets(cfg, &all)
    }
}

#[derive(Subcommand)]
enum Command {
    /// Eigenfrequencies of the beam without contact (FE and continuous).
    Modes {
        /// Number of elements (default 4, the paper's mesh).
        #[arg(long)]
        elements: Option<usize>,
        #[command(flatten)]
        model: ModelArgs,
        /// Print one JSON document.
        #[arg(long)]
        json: bool,
    },
    /// Integrate the model over forcing periods and report the contact switches.
    Simulate {
        /// Forcing frequency omega = Omega / omega0 (> 0).
        #[arg(long, allow_negative_numbers = true)]
        omega: f64,
        /// Number of forcing periods (>= 1).
        #[arg(long, allow_negative_numbers = true)]
        periods: u64,
        /// Periods at the start whose events are not reported.
        #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
        transient: u64,
        /// Integrator.
        #[arg(long, value_enum, default_value_t = IntegratorKind::Exact)]
        integrator: IntegratorKind,
        /// Newmark step dtau (default T/256).
        #[arg(long, allow_negative_numbers = true)]
        dt: Option<f64>,
        /// Start from the state in this JSON file ({"tau" or "period"+"phase", "x": [..], "v": [..]};
        /// the "final" object of a previous --json output works).
        #[arg(long)]
        initial: Option<String>,
        /// Write the contact-node trajectory (tau,x,v) to this CSV file.
        #[arg(long)]
        csv: Option<String>,
        /// Trajectory samples per forcing period for --csv.
        #[arg(long, default_value_t = 64, allow_negative_numbers = true)]
        samples_per_period: u32,
        #[command(flatten)]
        model: ModelArgs,
        /// Print one JSON document.
        #[arg(long)]
        json: bool,
    },
    /// Find a periodic orbit (fixed point of P^k) by Newton, with its Floquet multipliers.
    Orbit {
        /// Forcing frequency omega (> 0).
        #[arg(long, allow_negative_numbers = true)]
        omega: f64,
        /// Section: impact (Sigma, eq. 2) or time (Sigma_t, eq. 14).
        #[arg(long, value_enum, default_value_t = SectionKind::Impact)]
        section: SectionKind,
        /// Map iterates k: impacts on Sigma per orbit, or forcing periods on Sigma_t.
        #[arg(long, default_value_t = 1)]
        period: usize,
        /// Map iterates of the transient before Newton.
        #[arg(long, default_value_t = 300)]
        transient: usize,
        /// Start the transient from this state (as for simulate --initial).
        #[arg(long)]
        initial: Option<String>,
        /// Also report the mirror orbit (built by symmetry).
        #[arg(long)]
        mirror: bool,
        #[command(flatten)]
        model: ModelArgs,
        /// Print one JSON document.
        #[arg(long)]
        json: bool,
    },
    /// Largest Lyapunov exponent of the Poincaré map: > 0 on a chaotic attractor (the paper's
    /// chaos at 6.515), ln|mu_max| per iterate on a stable periodic orbit.
    Lyapunov {
        /// Forcing frequency omega (> 0).
        #[arg(long, allow_negative_numbers = true)]
        omega: f64,
        /// Section: time (Sigma_t, per forcing period) or impact (Sigma, per impact).
        #[arg(long, value_enum, default_value_t = SectionKind::Stroboscopic)]
        section: SectionKind,
        /// Map iterates before the tangent vector starts.
        #[arg(long, default_value_t = 300)]
        transient: usize,
        /// Map iterates averaged (>= 2).
        #[arg(long, default_value_t = 2000)]
        iterates: usize,
        /// Start from this state (as for simulate --initial; the "state" of `orbit --json` works).
        #[arg(long)]
        initial: Option<String>,
        #[command(flatten)]
        model: ModelArgs,
        /// Print one JSON document.
        #[arg(long)]
        json: bool,
    },
    /// Continue a branch of periodic orbits in a parameter and locate its bifurcations.
    Continue {
        /// omega, or a numeric model key (contact.gap1, sdof.beta, ...).
        #[arg(long, default_value = "omega")]
        param: String,
        /// Start value.
        #[arg(long, allow_negative_numbers = true)]
        from: f64,
        /// End value.
        #[arg(long, allow_negative_numbers = true)]
        to: f64,
        /// Step (default |to - from| / 100).
        #[arg(long, allow_negative_numbers = true)]
        step: Option<f64>,
        /// Forcing frequency when --param is not omega.
        #[arg(long, allow_negative_numbers = true)]
        omega: Option<f64>,
        /// Section: impact or time.
        #[arg(long, value_enum, default_value_t = SectionKind::Impact)]
        section: SectionKind,
        /// Map iterates k of the fixed point.
        #[arg(long, default_value_t = 1)]
        period: usize,
        /// Pseudo-arclength continuation (passes folds, traces unstable parts).
        #[arg(long)]
        arclength: bool,
        /// Map iterates of the transient that gives the first guess.
        #[arg(long, default_value_t = 300)]
        transient: usize,
        /// Start the transient from this state.
        #[arg(long)]
        initial: Option<String>,
        /// Do not locate bifurcations.
        #[arg(long)]
        no_locate: bool,
        /// Write the branch figure (SVG).
        #[arg(long)]
        svg: Option<String>,
        /// Write the branch points (CSV).
        #[arg(long)]
        csv: Option<String>,
        /// Add the work-rates <w>_1, <w>_2 of each point (eq. 9, Fig. 12).
        #[arg(long)]
        work_rate: bool,
        /// Start on the asymmetric branch (branch switching at the symmetric orbit found at --from).
        #[arg(long)]
        asymmetric: bool,
        #[command(flatten)]
        model: ModelArgs,
        /// Print one JSON document.
        #[arg(long)]
        json: bool,
    },
    /// Brute-force bifurcation diagram: the last --keep of --transient + --keep map iterates
    /// for each parameter value (paper Fig. 2), parallel over the values.
    Diagram {
        /// omega, or a numeric model key (contact.gap1, sdof.beta, force.amplitude, ...).
        #[arg(long, default_value = "omega")]
        param: String,
        /// First parameter value.
        #[arg(long, allow_negative_numbers = true)]
        from: f64,
        /// Last parameter value.
        #[arg(long, allow_negative_numbers = true)]
        to: f64,
        /// Number of parameter values (from and to included).
        #[arg(long, allow_negative_numbers = true)]
        steps: usize,
        /// Forcing frequency when --param is not omega.
        #[arg(long, allow_negative_numbers = true)]
        omega: Option<f64>,
        /// Map iterates discarded per value.
        #[arg(long, default_value_t = 800, allow_negative_numbers = true)]
        transient: usize,
        /// Map iterates kept per value.
        #[arg(long, default_value_t = 200, allow_negative_numbers = true)]
        keep: usize,
        /// Section: impact (Sigma, keeps v) or time (Sigma_t, keeps x and v).
        #[arg(long, value_enum, default_value_t = SectionKind::Impact)]
        section: SectionKind,
        /// Start each value from the previous value's final state (sequential within a shard).
        #[arg(long)]
        follow: bool,
        /// Start the first value from the state in this JSON file instead of rest (as for
        /// simulate --initial); with --follow the sweep starts on the orbit of that state.
        #[arg(long)]
        initial: Option<String>,
        /// Worker threads (default: one per core); the output does not depend on it.
        #[arg(long, allow_negative_numbers = true)]
        threads: Option<usize>,
        /// Compute only the K-th of N interleaved parts (values i with i mod N = K - 1).
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Write the data document (JSON; the input of `merge`).
        #[arg(long)]
        out: Option<String>,
        /// Write the kept points (CSV).
        #[arg(long)]
        csv: Option<String>,
        /// Write the figure (SVG).
        #[arg(long)]
        svg: Option<String>,
        /// No progress bar (it is also off when stderr is not a terminal).
        #[arg(long)]
        quiet: bool,
        #[command(flatten)]
        model: ModelArgs,
        /// Print the data document as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Join the shard documents (diagram --shard K/N --out FILE) of one sweep.
    Merge {
        /// The shard documents, in any order.
        #[arg(required = true)]
        files: Vec<String>,
        /// Write the merged document here.
        #[arg(long)]
        out: String,
        /// Also write the kept points (CSV).
        #[arg(long)]
        csv: Option<String>,
        /// Also write the figure (SVG).
        #[arg(long)]
        svg: Option<String>,
        /// Print a JSON summary.
        #[arg(long)]
        json: bool,
    },
    /// Contact-node trajectory: phase portrait, time history or stroboscopic points
    /// (paper Figs. 3-5, 10, 11, 16).
    Trajectory {
        /// Forcing frequency (repeatable: one curve each, drawn solid, dotted, dashed).
        #[arg(long, required = true, allow_negative_numbers = true)]
        omega: Vec<f64>,
        /// A model key varied between curves at one omega (with --values), e.g. contact.gap1.
        #[arg(long)]
        param: Option<String>,
        /// Values of --param, comma-separated: one curve each.
        #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
        values: Vec<f64>,
        /// Forcing periods recorded.
        #[arg(long, allow_negative_numbers = true)]
        periods: u64,
        /// Forcing periods discarded first.
        #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
        transient: u64,
        /// Samples per forcing period (every contact switch is added).
        #[arg(long, default_value_t = 200, allow_negative_numbers = true)]
        samples_per_period: u32,
        /// Only the points on Sigma_t (one per period), drawn as circles (Fig. 10).
        #[arg(long)]
        strobe: bool,
        /// Phase portrait (v vs x) or time history (x vs tau).
        #[arg(long, value_enum, default_value_t = PlotKind::Phase)]
        plot: PlotKind,
        /// Axis ranges h0,h1,v0,v1 (x0,x1,v0,v1 for a phase portrait; tau0,tau1,x0,x1 for a
        /// time history).
        #[arg(long, allow_hyphen_values = true)]
        window: Option<String>,
        /// Reach the attractor by a ramp in omega from this value (from rest there), keeping the
        /// branch a slow sweep follows.
        #[arg(long, allow_negative_numbers = true)]
        follow_from: Option<f64>,
        /// Omegas in the ramp (each integrated --transient periods).
        #[arg(long, default_value_t = 20, allow_negative_numbers = true)]
        follow_steps: usize,
        /// Draw the mirror image x -> -x, v -> -v (the mirror orbit).
        #[arg(long)]
        mirror: bool,
        /// Write the points (CSV).
        #[arg(long)]
        csv: Option<String>,
        /// Write the figure (SVG).
        #[arg(long)]
        svg: Option<String>,
        #[command(flatten)]
        model: ModelArgs,
        /// Print one JSON document.
        #[arg(long)]
        json: bool,
    },
    /// Displacement PSD of the contact node in steady state (paper Fig. 6).
    Psd {
        /// Forcing frequency (> 0).
        #[arg(long, allow_negative_numbers = true)]
        omega: f64,
        /// Forcing periods analysed.
        #[arg(long, allow_negative_numbers = true)]
        periods: u64,
        /// Forcing periods discarded first.
        #[arg(long, default_value_t = 500, allow_negative_numbers = true)]
        transient: u64,
        /// Samples per forcing period.
        #[arg(long, default_value_t = 64, allow_negative_numbers = true)]
        samples_per_period: u32,
        /// Upper end of the plotted frequency axis (default 10 omega).
        #[arg(long, allow_negative_numbers = true)]
        max_frequency: Option<f64>,
        /// Write frequency,psd (CSV).
        #[arg(long)]
        csv: Option<String>,
        /// Write the figure (SVG).
        #[arg(long)]
        svg: Option<String>,
        #[command(flatten)]
        model: ModelArgs,
        /// Print one JSON document.
        #[arg(long)]
        json: bool,
    },
    /// Follow a stable orbit while site 1 wears (eq. 13): gaps, work-rates, wear time, lifetime.
    Wear {
        /// Forcing frequency omega (> 0).
        #[arg(long, allow_negative_numbers = true)]
        omega: f64,
        /// Final gap of site 1 (units of X0).
        #[arg(long, allow_negative_numbers = true)]
        to_gap: f64,
        /// RK4 step in x1.
        #[arg(long, default_value_t = 0.01, allow_negative_numbers = true)]
        step: f64,
        /// Impact-map iterates of the transient that gives the start orbit.
        #[arg(long, default_value_t = 1000)]
        transient: usize,
        /// Start from this orbit (the JSON of `orbit --json`: its "state") or state file.
        #[arg(long)]
        from_orbit: Option<String>,
        /// Start from the asymmetric orbit found by branch switching at the symmetric one.
        #[arg(long)]
        asymmetric: bool,
        /// Start from the mirror image of the start orbit.
        #[arg(long)]
        mirror: bool,
        /// Gaps x1 at which to record the contact-node phase orbit (Fig. 16), comma-separated.
        #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
        orbits_at: Vec<f64>,
        /// Target gaps of the lifetime comparison, comma-separated.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "2,3",
            allow_negative_numbers = true
        )]
        targets: Vec<f64>,
        /// Keep following the orbit after it loses stability.
        #[arg(long)]
        follow_unstable: bool,
        /// Figure prefix: PREFIX-ratio.svg, PREFIX-work.svg, PREFIX-gaps.svg, PREFIX-orbits.svg.
        #[arg(long)]
        svg: Option<String>,
        /// Write the path (CSV).
        #[arg(long)]
        csv: Option<String>,
        #[command(flatten)]
        model: ModelArgs,
        /// Print one JSON document.
        #[arg(long)]
        json: bool,
    },
    /// Rank candidate beam configurations by their distance to the paper's fingerprint.
    Calibrate {
        /// The study's scene (task kind `calibrate`), e.g. validation/calibrate.json.
        #[arg(long)]
        scene: String,
        /// Write the figure (SVG).
        #[arg(long)]
        svg: Option<String>,
        /// No progress lines on stderr.
        #[arg(long)]
        quiet: bool,
        /// Print one JSON document.
        #[arg(long)]
        json: bool,
    },
    /// Stable and unstable half-manifolds of a period-one saddle and their homoclinic
    /// intersections (paper Figs. 19-20).
    Manifold {
        /// Forcing frequency omega of the saddle (> 0).
        #[arg(long, allow_negative_numbers = true)]
        omega: f64,
        /// Section: impact (Sigma, eq. 2) or time (Sigma_t, eq. 14).
        #[arg(long, value_enum, default_value_t = SectionKind::Impact)]
        section: SectionKind,
        /// Arclength of each half-manifold, scaled units (coordinates divided by the fixed
        /// points' size); (0, 1000].
        #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
        length: f64,
        /// Reach the saddle by continuation from this omega (e.g. 4.8 for the s.d.o.f. at 4.4).
        #[arg(long, allow_negative_numbers = true)]
        continue_from: Option<f64>,
        /// Map iterates of the transient from rest before Newton.
        #[arg(long, default_value_t = 300)]
        transient: usize,
        /// Skip the stable half-manifolds (always skipped for the beam, which has no inverse map).
        #[arg(long)]
        no_stable: bool,
        /// Write the figure (SVG).
        #[arg(long)]
        svg: Option<String>,
        /// Write the curves (CSV).
        #[arg(long)]
        csv: Option<String>,
        #[command(flatten)]
        model: ModelArgs,
        /// Print one JSON document.
        #[arg(long)]
        json: bool,
    },
    /// Basins of attraction of the foci next to a saddle by brute force (s.d.o.f.).
    Basin {
        /// Forcing frequency omega (> 0).
        #[arg(long, allow_negative_numbers = true)]
        omega: f64,
        /// Section: impact or time.
        #[arg(long, value_enum, default_value_t = SectionKind::Impact)]
        section: SectionKind,
        /// Cells per axis (2..=2000).
        #[arg(long, default_value_t = 100, allow_negative_numbers = true)]
        grid: i64,
        /// Window u0_min,u0_max,u1_min,u1_max (phase and v on Sigma, x and v on Sigma_t).
        #[arg(long, allow_negative_numbers = true)]
        window: Option<String>,
        /// Most map iterates per cell (1..=1000000).
        #[arg(long, default_value_t = 3000, allow_negative_numbers = true)]
        max_iter: i64,
        /// Arclength of the overlaid stable half-manifolds (0: none).
        #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
        length: f64,
        /// Reach the saddle by continuation from this omega.
        #[arg(long, allow_negative_numbers = true)]
        continue_from: Option<f64>,
        /// Map iterates of the transient from rest before Newton.
        #[arg(long, default_value_t = 300)]
        transient: usize,
        /// Write the figure (SVG).
        #[arg(long)]
        svg: Option<String>,
        #[command(flatten)]
        model: ModelArgs,
        /// Print one JSON document.
        #[arg(long)]
        json: bool,
    },
    /// Print the model's dimensionless matrices M, C, K, f, the contact (dof, stiffness, gaps),
    /// omega0 and X0 as one JSON document (for cross-checks, see validation/crosscheck/).
    Export {
        #[command(flatten)]
        model: ModelArgs,
        /// Print one JSON document (the only output format; accepted for symmetry).
        #[arg(long)]
        json: bool,
    },
    /// Run a scene file (model + task), see docs/scenes.md.
    Run {
        /// The scene file.
        scene: String,
        /// Write the task's figure here (overrides the scene's `svg`).
        #[arg(long)]
        svg: Option<String>,
        /// Write the task's CSV here (overrides the scene's `csv`).
        #[arg(long)]
        csv: Option<String>,
        /// Write a diagram's data document here (overrides the scene's `out`).
        #[arg(long)]
        out: Option<String>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Override a model value of the scene (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Print one JSON document.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Not `eprintln!`: that panics when stderr is closed.
            let _ = std::io::Write::write_fmt(&mut std::io::stderr(), format_args!("error: {e}\n"));
            ExitCode::from(2)
        }
    }
}

fn read_initial(path: &str) -> anyhow::Result<InitialState> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
        path: path.into(),
        message: format!("cannot read --initial file: {e}"),
    })?;
    let source = format!("--initial file {path}");
    // Accept a whole `simulate --json` document as well as its "final" object (whose `tau` is
    // ignored in favour of `period` and `phase`).
    #[derive(serde::Deserialize)]
    struct Document {
        #[serde(rename = "final")]
        final_state: InitialState,
    }
    let v: serde_json::Value = parse_json(&text, &source)?;
    if v.get("final").is_some() {
        Ok(parse_json::<Document>(&text, &source)?.final_state)
    } else {
        Ok(parse_json::<InitialState>(&text, &source)?)
    }
}

fn dispatch(cmd: Command) -> anyhow::Result<()> {
    match cmd {
        Command::Modes {
            elements,
            model,
            json,
        } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            if let Some(n) = elements {
                apply_set(&mut cfg, &format!("beam.elements={n}"))?;
            }
            let r = run_modes(&cfg)?;
            print_modes(&r, json)
        }
        Command::Simulate {
            omega,
            periods,
            transient,
            integrator,
            dt,
            initial,
            csv,
            samples_per_period,
            model,
            json,
        } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            let initial = initial.as_deref().map(read_initial).transpose()?;
            let task = SimulateTask {
                omega,
                periods,
                integrator,
                dt,
                transient,
                initial,
                samples_per_period,
                csv,
            };
            simulate(&cfg, &task, json, || Ok(()))
        }
        Command::Orbit {
            omega,
            section,
            period,
            transient,
            initial,
            mirror,
            model,
            json,
        } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            let initial = initial.as_deref().map(read_initial).transpose()?;
            let task = OrbitTask {
                omega,
                section,
                period,
                transient,
                initial,
                mirror,
            };
            orbit(&cfg, &task, json, || Ok(()))
        }
        Command::Lyapunov {
            omega,
            section,
            transient,
            iterates,
            initial,
            model,
            json,
        } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            let initial = initial.as_deref().map(read_initial).transpose()?;
            let task = LyapunovTask {
                omega,
                section,
                transient,
                iterates,
                initial,
            };
            lyapunov(&cfg, &task, json, || Ok(()))
        }
        Command::Continue {
            param,
            from,
            to,
            step,
            omega,
            section,
            period,
            arclength,
            transient,
            initial,
            no_locate,
            svg,
            csv,
            work_rate,
            asymmetric,
            model,
            json,
        } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            let initial = initial.as_deref().map(read_initial).transpose()?;
            let task = ContinueTask {
                param,
                from,
                to,
                step,
                omega,
                section,
                period,
                arclength,
                transient,
                initial,
                locate: !no_locate,
                svg,
                csv,
                work_rate,
                asymmetric,
            };
            continuation(&cfg, &task, json, || Ok(()))
        }
        Command::Wear {
            omega,
            to_gap,
            step,
            transient,
            from_orbit,
            asymmetric,
            mirror,
            orbits_at,
            targets,
            follow_unstable,
            svg,
            csv,
            model,
            json,
        } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            let initial = from_orbit.as_deref().map(read_orbit_state).transpose()?;
            let transient = if initial.is_some() { 0 } else { transient };
            let task = WearTask {
                omega,
                to_gap,
                step,
                transient,
                initial,
                asymmetric,
                mirror,
                orbits_at,
                targets,
                follow_unstable,
                svg,
                csv,
            };
            wear(&cfg, &task, json, || Ok(()))
        }
        Command::Calibrate {
            scene,
            svg,
            quiet,
            json,
        } => {
            let sc = Scene::from_file(&scene)?;
            let Task::Calibrate(mut t) = sc.task.clone() else {
                return Err(SceneError::invalid(
                    "task.kind",
                    "not calibrate",
                    "a scene of kind `calibrate`",
                )
                .into());
            };
            if svg.is_some() {
                t.svg = svg;
            }
            calibrate(&sc.model, &t, json, quiet, || Ok(()))
        }
        Command::Manifold {
            omega,
            section,
            length,
            continue_from,
            transient,
            no_stable,
            svg,
            csv,
            model,
            json,
        } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            let stable = if no_stable { Some(false) } else { None };
            let task = ManifoldTask {
                omega,
                section,
                continue_from,
                transient,
                length,
                stable,
                svg,
                csv,
            };
            manifold(&cfg, &task, json, || Ok(()))
        }
        Command::Basin {
            omega,
            section,
            grid,
            window,
            max_iter,
            length,
            continue_from,
            transient,
            svg,
            model,
            json,
        } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            let window = window.as_deref().map(parse_window).transpose()?;
            let bad =
                |key: &str, v: i64, allowed: &str| SceneError::invalid(key, v.to_string(), allowed);
            let grid =
                usize::try_from(grid).map_err(|_| bad("grid", grid, "an integer in 2..=2000"))?;
            let max_iter = usize::try_from(max_iter)
                .map_err(|_| bad("max_iter", max_iter, "an integer in 1..=1000000"))?;
            let task = BasinTask {
                omega,
                section,
                continue_from,
                transient,
                grid,
                window,
                max_iter,
                length,
                svg,
            };
            basin(&cfg, &task, json, || Ok(()))
        }
        Command::Diagram {
            param,
            from,
            to,
            steps,
            omega,
            transient,
            keep,
            section,
            follow,
            initial,
            threads,
            shard,
            out,
            csv,
            svg,
            quiet,
            model,
            json,
        } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            let initial = initial.as_deref().map(read_initial).transpose()?;
            let task = DiagramTask {
                param,
                from,
                to,
                steps,
                omega,
                transient,
                keep,
                section,
                follow,
                initial,
                shard,
                threads,
                out,
                csv,
                svg,
            };
            diagram(&cfg, &task, json, quiet, || Ok(()))
        }
        Command::Merge {
            files,
            out,
            csv,
            svg,
            json,
        } => merge(&files, &out, csv.as_deref(), svg.as_deref(), json),
        Command::Trajectory {
            omega,
            param,
            values,
            periods,
            transient,
            samples_per_period,
            strobe,
            plot,
            window,
            follow_from,
            follow_steps,
            mirror,
            csv,
            svg,
            model,
            json,
        } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            let window = window.as_deref().map(parse_window).transpose()?;
            let task = TrajectoryTask {
                omega,
                param,
                values,
                periods,
                transient,
                samples_per_period,
                strobe,
                plot,
                window,
                follow_from,
                follow_steps,
                mirror,
                csv,
                svg,
            };
            trajectory(&cfg, &task, json, || Ok(()))
        }
        Command::Psd {
            omega,
            periods,
            transient,
            samples_per_period,
            max_frequency,
            csv,
            svg,
            model,
            json,
        } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            let task = PsdTask {
                omega,
                periods,
                transient,
                samples_per_period,
                max_frequency,
                csv,
                svg,
            };
            psd(&cfg, &task, json, || Ok(()))
        }
        Command::Export { model, json: _ } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            let r = run_export(&cfg)?;
            say!("{}", serde_json::to_string(&r)?)?;
            Ok(())
        }
        Command::Run {
            scene,
            svg,
            csv,
            out,
            quiet,
            set,
            json,
        } => {
            let mut sc = Scene::from_file(&scene)?;
            apply_sets(&mut sc.model, &set)?;
            override_outputs(&mut sc.task, svg, csv, out)?;
            // Compute first: a failing scene prints nothing on stdout, not even its description.
            let heading = || -> anyhow::Result<()> {
                if !sc.description.is_empty() && !json {
                    say!("# {}", sc.description)?;
                }
                Ok(())
            };
            match &sc.task {
                Task::Modes(_) => {
                    let r = run_modes(&sc.model)?;
                    heading()?;
                    print_modes(&r, json)
                }
                Task::Simulate(t) => simulate(&sc.model, t, json, heading),
                Task::Orbit(t) => orbit(&sc.model, t, json, heading),
                Task::Lyapunov(t) => lyapunov(&sc.model, t, json, heading),
                Task::Continue(t) => continuation(&sc.model, t, json, heading),
                Task::Wear(t) => wear(&sc.model, t, json, heading),
                Task::Calibrate(t) => calibrate(&sc.model, t, json, false, heading),
                Task::Diagram(t) => diagram(&sc.model, t, json, quiet, heading),
                Task::Trajectory(t) => trajectory(&sc.model, t, json, heading),
                Task::Psd(t) => psd(&sc.model, t, json, heading),
                Task::Manifold(t) => manifold(&sc.model, t, json, heading),
                Task::Basin(t) => basin(&sc.model, t, json, heading),
            }
        }
    }
}

/// Put the `run --svg/--csv/--out` paths into the scene's task.
fn override_outputs(
    task: &mut Task,
    svg: Option<String>,
    csv: Option<String>,
    out: Option<String>,
) -> Result<(), SceneError> {
    let refuse = |opt: &str, kind: &str| {
        SceneError::invalid(opt, "given", format!("not for a `{kind}` task"))
    };
    let kind = serde_json::to_value(&*task)
        .ok()
        .and_then(|v| v.get("kind").and_then(|k| k.as_str().map(String::from)))
        .unwrap_or_default();
    type Slot<'a> = Option<&'a mut Option<String>>;
    let (t_svg, t_csv, t_out): (Slot, Slot, Slot) = match task {
        Task::Modes(_) => (None, None, None),
        Task::Simulate(t) => (None, Some(&mut t.csv), None),
        Task::Orbit(_) | Task::Lyapunov(_) => (None, None, None),
        Task::Continue(t) => (Some(&mut t.svg), Some(&mut t.csv), None),
        Task::Diagram(t) => (Some(&mut t.svg), Some(&mut t.csv), Some(&mut t.out)),
        Task::Trajectory(t) => (Some(&mut t.svg), Some(&mut t.csv), None),
        Task::Psd(t) => (Some(&mut t.svg), Some(&mut t.csv), None),
        Task::Wear(t) => (Some(&mut t.svg), Some(&mut t.csv), None),
        Task::Calibrate(t) => (Some(&mut t.svg), None, None),
        Task::Manifold(t) => (Some(&mut t.svg), Some(&mut t.csv), None),
        Task::Basin(t) => (Some(&mut t.svg), None, None),
    };
    for (opt, given, slot) in [
        ("--svg", svg, t_svg),
        ("--csv", csv, t_csv),
        ("--out", out, t_out),
    ] {
        match (given, slot) {
            (None, _) => {}
            (Some(p), Some(slot)) => *slot = Some(p),
            (Some(_), None) => return Err(refuse(opt, &kind)),
        }
    }
    Ok(())
}

/// Fail before any work if an output's directory does not exist (so nothing is computed in
/// vain and nothing is written when a later output could not be).
fn check_outputs(paths: &[Option<&str>]) -> Result<(), SceneError> {
    for p in paths.iter().flatten() {
        let path = std::path::Path::new(p);
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(std::path::Path::new("."));
        if !dir.is_dir() {
            return Err(SceneError::Io {
                path: (*p).into(),
                message: format!("cannot write: directory {} does not exist", dir.display()),
            });
        }
        if path.is_dir() {
            return Err(SceneError::Io {
                path: (*p).into(),
                message: "cannot write: is a directory".into(),
            });
        }
    }
    Ok(())
}

fn parse_window(s: &str) -> Result<[f64; 4], SceneError> {
    let err = || {
        SceneError::invalid(
            "--window",
            format!("`{s}`"),
            "four finite numbers h0,h1,v0,v1 with h0 < h1 and v0 < v1",
        )
    };
    let v: Vec<f64> = s
        .split(',')
        .map(|z| z.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| err())?;
    match v.as_slice() {
        &[a, b, c, d] if [a, b, c, d].iter().all(|z| z.is_finite()) && b > a && d > c => {
            Ok([a, b, c, d])
        }
        _ => Err(err()),
    }
}

fn progress_bar(len: u64, quiet: bool) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} [{bar:40}] {pos}/{len} values, eta {eta}",
    ) {
        pb.set_style(style.progress_chars("=> "));
    }
    pb
}

fn print_windows(doc: &DiagramDoc) -> anyhow::Result<()> {
    let w = periodic_windows(doc, 1);
    if w.is_empty() {
        say!("no periodic values (period detector: tolerance 1e-6 relative)")?;
    }
    for win in w {
        let per: Vec<String> = win
            .periods
            .iter()
            .map(|(p, n)| format!("{p} iterate(s) / {n} period(s)"))
            .collect();
        say!(
            "periodic {} in [{}, {}] ({} values): {}",
            doc.sweep.param,
            win.from,
            win.to,
            win.count,
            per.join(", ")
        )?;
    }
    Ok(())
}

fn diagram(
    cfg: &ModelConfig,
    task: &DiagramTask,
    json: bool,
    quiet: bool,
    heading: impl FnOnce() -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    task.validate_for(cfg)?;
    check_outputs(&[
        task.out.as_deref(),
        task.csv.as_deref(),
        task.svg.as_deref(),
    ])?;
    let shard = task.shard()?;
    let count = (0..task.steps).filter(|&i| shard.holds(i)).count();
    let pb = progress_bar(count as u64, quiet);
    let t0 = std::time::Instant::now();
    let doc = run_diagram(cfg, task, &|| pb.inc(1))?;
    let elapsed = t0.elapsed().as_secs_f64();
    pb.finish_and_clear();
    let text = serde_json::to_string(&doc)?;
    let svg = match &task.svg {
        Some(_) => Some(
            vibroimpact::plot::render_svg(&diagram_figure(&doc)).map_err(|e| SceneError::Io {
                path: "svg".into(),
                message: e,
            })?,
        ),
        None => None,
    };
    let csv = task.csv.as_ref().map(|_| diagram_csv(&doc));
    if let Some(p) = &task.out {
        write_atomic(p, text.as_bytes())?;
    }
    if let (Some(p), Some(t)) = (&task.csv, &csv) {
        write_atomic(p, t.as_bytes())?;
    }
    if let (Some(p), Some(t)) = (&task.svg, &svg) {
        write_atomic(p, t.as_bytes())?;
    }
    heading()?;
    if json {
        say!("{text}")?;
        return Ok(());
    }
    let iterates = count * (task.transient + task.keep);
    say!(
        "{} values of {} in [{}, {}] (shard {}/{}), section {:?}, {} + {} iterates each: {:.2} s ({:.0} iterates/s)",
        count, task.param, task.from, task.to, shard.k, shard.n, task.section, task.transient, task.keep, elapsed, iterates as f64 / elapsed.max(1e-9)
    )?;
    let notes = doc.points.iter().filter(|p| p.note.is_some()).count();
    if notes > 0 {
        say!(
            "{notes} value(s) with a note (e.g. {})",
            doc.points
                .iter()
                .find_map(|p| p.note.clone())
                .unwrap_or_default()
        )?;
    }
    print_windows(&doc)
}

fn merge(
    files: &[String],
    out: &str,
    csv: Option<&str>,
    svg: Option<&str>,
    json: bool,
) -> anyhow::Result<()> {
    check_outputs(&[Some(out), csv, svg])?;
    let mut docs = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(f).map_err(|e| SceneError::Io {
            path: f.clone(),
            message: format!("cannot read diagram document: {e}"),
        })?;
        let d: DiagramDoc = parse_json(&text, &format!("diagram document {f}"))?;
        docs.push((f.clone(), d));
    }
    let doc = merge_diagrams(&docs)?;
    let text = serde_json::to_string(&doc)?;
    let svg_text = match svg {
        Some(_) => Some(
            vibroimpact::plot::render_svg(&diagram_figure(&doc)).map_err(|e| SceneError::Io {
                path: "svg".into(),
                message: e,
            })?,
        ),
        None => None,
    };
    write_atomic(out, text.as_bytes())?;
    if let Some(p) = csv {
        write_atomic(p, diagram_csv(&doc).as_bytes())?;
    }
    if let (Some(p), Some(t)) = (svg, &svg_text) {
        write_atomic(p, t.as_bytes())?;
    }
    if json {
        say!(
            "{}",
            serde_json::json!({"shards": docs.len(), "points": doc.points.len(), "windows": periodic_windows(&doc, 1)})
        )?;
        return Ok(());
    }
    say!(
        "merged {} shard(s): {} values of {} in [{}, {}]",
        docs.len(),
        doc.points.len(),
        doc.sweep.param,
        doc.sweep.from,
        doc.sweep.to
    )?;
    print_windows(&doc)
}

fn trajectory(
    cfg: &ModelConfig,
    task: &TrajectoryTask,
    json: bool,
    heading: impl FnOnce() -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    task.validate_for(cfg)?;
    check_outputs(&[task.csv.as_deref(), task.svg.as_deref()])?;
    let r = run_trajectory(cfg, task)?;
    if let (Some(p), Some(t)) = (&task.csv, &r.csv) {
        write_atomic(p, t.as_bytes())?;
    }
    if let (Some(p), Some(t)) = (&task.svg, &r.svg) {
        write_atomic(p, t.as_bytes())?;
    }
    heading()?;
    if json {
        say!("{}", serde_json::to_string(&r)?)?;
        return Ok(());
    }
    for c in &r.curves {
        let what = c.value.map(|v| format!(", value {v}")).unwrap_or_default();
        say!(
            "omega = {}{what}: {} points, x in [{:.6}, {:.6}], v in [{:.6}, {:.6}], {} impacts on Sigma, distinct velocities {:?}",
            c.omega, c.points, c.x_range[0], c.x_range[1], c.v_range[0], c.v_range[1], c.impacts, c.section_velocities.iter().map(|v| (v * 1e6).round() / 1e6).collect::<Vec<_>>()
        )?;
    }
    Ok(())
}

fn psd(
    cfg: &ModelConfig,
    task: &PsdTask,
    json: bool,
    heading: impl FnOnce() -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    task.validate()?;
    check_outputs(&[task.csv.as_deref(), task.svg.as_deref()])?;
    let r = run_psd(cfg, task)?;
    if let (Some(p), Some(t)) = (&task.csv, &r.csv) {
        write_atomic(p, t.as_bytes())?;
    }
    if let (Some(p), Some(t)) = (&task.svg, &r.svg) {
        write_atomic(p, t.as_bytes())?;
    }
    heading()?;
    if json {
        say!("{}", serde_json::to_string(&r)?)?;
        return Ok(());
    }
    say!(
        "omega = {}: {} samples, dtau = {:.6}, dnu = {:.6}, Hann window, mean x = {:.6}",
        r.omega,
        r.samples,
        r.dtau,
        r.dnu,
        r.mean
    )?;
    say!(
        "Parseval: mean square {:.9e}, integrated PSD {:.9e}",
        r.mean_square,
        r.integrated
    )?;
    for p in &r.peaks {
        say!(
            "  peak at nu = {:.6} ({:.6} omega): {:.6e}",
            p.frequency,
            p.over_omega,
            p.power
        )?;
    }
    Ok(())
}

/// Run a simulation, write its CSV, then call `heading` and print the report: nothing reaches
/// stdout or the CSV path unless the whole run succeeded.
fn simulate(
    cfg: &ModelConfig,
    task: &SimulateTask,
    json: bool,
    heading: impl FnOnce() -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let r = run_simulate(cfg, task)?;
    if let (Some(path), Some(text)) = (&task.csv, &r.csv) {
        write_atomic(path, text.as_bytes())?;
    }
    heading()?;
    print_simulate(&r, json)
}

fn lyapunov(
    cfg: &ModelConfig,
    task: &LyapunovTask,
    json: bool,
    heading: impl FnOnce() -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let r = run_lyapunov(cfg, task)?;
    heading()?;
    if json {
        say!("{}", serde_json::to_string_pretty(&r)?)?;
        return Ok(());
    }
    let per = match r.section {
        SectionKind::Stroboscopic => "forcing period",
        SectionKind::Impact => "impact on Sigma",
    };
    say!(
        "omega = {}: largest Lyapunov exponent {:.6} per {per} over {} iterates (first half {:.6}): {}",
        r.omega,
        r.estimate.exponent,
        r.estimate.iterates,
        r.estimate.first_half,
        if r.estimate.exponent > 0.0 { "chaotic" } else { "not chaotic (an attracting orbit or torus)" }
    )?;
    Ok(())
}

fn orbit(
    cfg: &ModelConfig,
    task: &OrbitTask,
    json: bool,
    heading: impl FnOnce() -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let r = run_orbit(cfg, task)?;
    heading()?;
    if json {
        say!("{}", serde_json::to_string_pretty(&r)?)?;
        return Ok(());
    }
    say!(
        "omega = {}, section = {:?}: period-{} orbit (k = {}), {} impact(s) on Sigma per period",
        r.omega,
        r.section,
        r.period,
        r.k,
        r.impacts_per_period
    )?;
    say!(
        "Newton: {} iterations, residual {:.2e}",
        r.iterations,
        r.residual
    )?;
    say!("impact velocities on Sigma: {:?}", r.section_velocities)?;
    say!(
        "symmetric: {}, stable: {} (largest |multiplier| = {:.6})",
        r.symmetric,
        r.stable,
        r.spectral_radius
    )?;
    for m in r.multipliers.iter().take(6) {
        say!(
            "  multiplier {:+.6} {:+.6}i  |{:.6}|",
            m[0],
            m[1],
            m[0].hypot(m[1])
        )?;
    }
    if let Some(mv) = &r.mirror_section_velocities {
        say!("mirror orbit: impact velocities on Sigma {:?}", mv)?;
    }
    Ok(())
}

fn continuation(
    cfg: &ModelConfig,
    task: &ContinueTask,
    json: bool,
    heading: impl FnOnce() -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let r = run_continue(cfg, task)?;
    if let (Some(path), Some(text)) = (&task.svg, &r.svg) {
        write_atomic(path, text.as_bytes())?;
    }
    if let (Some(path), Some(text)) = (&task.csv, &r.csv) {
        write_atomic(path, text.as_bytes())?;
    }
    heading()?;
    if json {
        say!("{}", serde_json::to_string(&r)?)?;
        return Ok(());
    }
    let b = &r.branch;
    say!(
        "{} points in {} = [{}, {}]",
        b.points.len(),
        b.param_name,
        task.from,
        task.to
    )?;
    if let Some(s) = &b.stopped {
        say!("branch ended: {s}")?;
    }
    for bf in &b.bifurcations {
        let rho = vibroimpact::continuation::spectral_radius(&bf.multipliers);
        let extra = match (bf.angle, bf.impacts) {
            (Some(a), _) => format!(", angle {a:.6} rad"),
            (_, Some((a, c))) => format!(", impacts {a} -> {c}"),
            _ => String::new(),
        };
        say!(
            "{:<20} at {} = {:.9} (largest |multiplier| {:.6}{})",
            serde_json::to_value(bf.kind)?.as_str().unwrap_or(""),
            b.param_name,
            bf.param,
            rho,
            extra
        )?;
    }
    Ok(())
}

/// The start state of `wear --from-orbit`: the "state" of an `orbit --json` document, or a
/// plain state file as for `--initial`.
fn read_orbit_state(path: &str) -> anyhow::Result<InitialState> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
        path: path.into(),
        message: format!("cannot read --from-orbit file: {e}"),
    })?;
    let source = format!("--from-orbit file {path}");
    let v: serde_json::Value = parse_json(&text, &source)?;
    match v.get("state") {
        Some(state) => {
            let mut st = state.clone();
            if let Some(o) = st.as_object_mut() {
                o.remove("tau");
            }
            Ok(
                serde_json::from_value(st).map_err(|e| SceneError::Malformed {
                    source_name: source,
                    message: format!("at `state`: {e}"),
                })?,
            )
        }
        None => read_initial(path),
    }
}

fn wear(
    cfg: &ModelConfig,
    task: &WearTask,
    json: bool,
    heading: impl FnOnce() -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let r = run_wear(cfg, task)?;
    for (path, text) in &r.figures {
        write_atomic(path, text.as_bytes())?;
    }
    if let (Some(path), Some(text)) = (&task.csv, &r.csv) {
        write_atomic(path, text.as_bytes())?;
    }
    heading()?;
    if json {
        say!("{}", serde_json::to_string(&r)?)?;
        return Ok(());
    }
    say!(
        "omega = {}: start orbit impact velocities site 1 {:?}, site 2 {:?}",
        task.omega,
        r.start_velocities.0,
        r.start_velocities.1
    )?;
    say!(
        "start work-rates <w>_1 = {:.6e}, <w>_2 = {:.6e}",
        r.start_work_rates.0,
        r.start_work_rates.1
    )?;
    say!(
        "{:>9} {:>9} {:>8} {:>12} {:>12} {:>12} {:>7}",
        "x1",
        "x2",
        "x2/x1",
        "<w>_1",
        "<w>_2",
        "T",
        "stable"
    )?;
    let n = r.path.steps.len();
    let every = (n / 20).max(1);
    for (i, p) in r.path.steps.iter().enumerate() {
        if i % every == 0 || i + 1 == n {
            say!(
                "{:>9.4} {:>9.4} {:>8.4} {:>12.5e} {:>12.5e} {:>12.5e} {:>7}",
                p.x1,
                p.x2,
                p.ratio,
                p.w1,
                p.w2,
                p.t,
                p.stable
            )?;
        }
    }
    if let Some(s) = &r.path.stopped {
        say!("stopped: {s}")?;
    }
    for l in &r.lifetimes {
        match (l.incremental, l.ratio) {
            (Some(t), Some(q)) => say!("to gap {:.3} (wear depth {:.3}): incremental T = {:.6e}, linear = {:.6e}, incremental / linear = {:.4}", l.target_gap, l.wear_depth, t, l.linear, q)?,
            _ => say!("to gap {:.3}: not reached (linear estimate {:.6e})", l.target_gap, l.linear)?,
        }
    }
    Ok(())
}

fn calibrate(
    cfg: &ModelConfig,
    task: &CalibrateTask,
    json: bool,
    quiet: bool,
    heading: impl FnOnce() -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    use std::io::IsTerminal;
    let show = !quiet && std::io::stderr().is_terminal();
    let progress = move |k: usize, n: usize| {
        if show {
            let _ = std::io::Write::write_fmt(
                &mut std::io::stderr(),
                format_args!("\rcalibrate: {k}/{n} candidates"),
            );
        }
    };
    let r = run_calibrate(cfg, task, &progress)?;
    if show {
        let _ = std::io::Write::write_fmt(&mut std::io::stderr(), format_args!("\n"));
    }
    if let (Some(path), Some(text)) = (&task.svg, &r.svg) {
        write_atomic(path, text.as_bytes())?;
    }
    heading()?;
    if json {
        say!("{}", serde_json::to_string(&r)?)?;
        return Ok(());
    }
    say!("{} candidates in {:.1} s; paper: v(6.505) ~ 42, 1 -> 2 impacts at 6.508, cyclic fold at 6.5131, chaos at 6.515 (lambda > 0)", r.candidates, r.seconds)?;
    say!(
        "{:>4} {:>6} {:>15} {:>7} {:>8} {:>10} {:>10} {:>13} {:>8} {:>8}",
        "node",
        "x_F(m)",
        "omega0",
        "c_damp",
        "v(6.505)",
        "omega_12",
        "omega_loss",
        "kind",
        "lambda",
        "distance"
    )?;
    for f in &r.ranking {
        let o =
            |x: Option<f64>, d: usize| x.map(|v| format!("{v:.d$}")).unwrap_or_else(|| "-".into());
        let kind = f
            .loss_kind
            .map(|k| {
                serde_json::to_value(k)
                    .ok()
                    .and_then(|v| v.as_str().map(String::from))
                    .unwrap_or_default()
            })
            .unwrap_or_else(|| "-".into());
        say!(
            "{:>4} {:>6.3} {:>15} {:>7} {:>8} {:>10} {:>10} {:>13} {:>8} {:>8.2}",
            f.candidate.contact_node,
            f.candidate.force_position_m,
            format!("{:.3} rad/s", f.omega0_rad_s),
            if f.candidate.contact_damping {
                "on"
            } else {
                "off"
            },
            o(f.v_6505, 2),
            o(f.omega_12, 5),
            o(f.omega_loss, 5),
            kind,
            o(f.lyapunov_6515, 3),
            f.distance
        )?;
    }
    if !r.second.is_empty() {
        say!("second stage (follow sweep of [5.75, 8.2]; paper windows [6.68, 6.84], [7.258, 7.342], [7.65, 7.95]; period 3 at 7.3; period 7 with 8 impacts, Neimark-Sacker 7.72125):")?;
        for (c, s) in &r.second {
            let m = |k: vibroimpact::calibrate::windows::Mark| {
                serde_json::to_value(k)
                    .ok()
                    .and_then(|v| v.as_str().map(String::from))
                    .unwrap_or_default()
            };
            let wins: Vec<String> = s
                .matches
                .iter()
                .map(|w| match &w.ours {
                    Some(o) => format!(
                        "[{:.3}, {:.3}] J={:.2} {}",
                        o.from,
                        o.to,
                        w.jaccard,
                        m(w.mark)
                    ),
                    None => format!("none {}", m(w.mark)),
                })
                .collect();
            say!(
                "  node {} x_F {:.3} m, {}, damping {}: windows {}; at 7.3 {:?} {}; period 7 {:?} {} (lower edge {:?})",
                c.contact_node,
                c.force_position_m,
                match c.omega0 {
                    vibroimpact::model::Omega0::FeFundamental => "omega0 FE",
                    vibroimpact::model::Omega0::EquivalentSdof => "omega0 sqrt(k1/m)",
                    vibroimpact::model::Omega0::RadPerS(_) => "omega0 given",
                },
                if c.contact_damping { "on" } else { "off" },
                wins.join(" | "),
                s.at_7_3,
                m(s.period_three),
                s.period_seven_at,
                m(s.period_seven),
                s.period_seven_lower_edge
            )?;
        }
    }
    Ok(())
}

fn manifold(
    cfg: &ModelConfig,
    task: &ManifoldTask,
    json: bool,
    heading: impl FnOnce() -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let r = run_manifold(cfg, task)?;
    if let (Some(path), Some(text)) = (&task.svg, &r.svg) {
        write_atomic(path, text.as_bytes())?;
    }
    if let (Some(path), Some(text)) = (&task.csv, &r.csv) {
        write_atomic(path, text.as_bytes())?;
    }
    heading()?;
    if json {
        say!("{}", serde_json::to_string(&r)?)?;
        return Ok(());
    }
    say!(
        "omega = {}, section = {:?}; plotted ({}, {})",
        r.omega,
        r.section,
        r.plot_axes[0],
        r.plot_axes[1]
    )?;
    say!(
        "saddle S at {:?}, mu = {:.6}, lambda_s = {:?}",
        r.saddle.plot,
        r.mu,
        r.lambda_s
    )?;
    for (i, f) in r.foci.iter().enumerate() {
        say!(
            "focus {i}: {:?} (|multiplier| {:.6})",
            f.plot,
            f.multipliers_abs.first().copied().unwrap_or(0.0)
        )?;
    }
    for c in &r.curves {
        say!(
            "{}: {} points, {} levels, arclength {:.3}, {} breaks; end nearest focus {:?} at distance {:.3e} (tail min {:.3e})",
            c.name,
            c.points,
            c.curve.level_count,
            c.curve.arclength,
            c.curve.breaks,
            c.end_nearest_focus,
            c.end_distance.unwrap_or(f64::NAN),
            c.tail_min_distance.unwrap_or(f64::NAN)
        )?;
        if let (Some(d), Some(st), Some(dd)) =
            (c.destination, c.destination_step, c.destination_distances)
        {
            say!(
                "  after {} more iterates: {:?}, last step {:.2e}, distance to nearest focus ({:?}) {:.3e}, to the saddle {:.3e}",
                vibroimpact::scene::manifolds::SETTLE,
                d,
                st,
                c.destination_focus,
                dd[0],
                dd[1]
            )?;
        }
    }
    if let Some(h) = &r.homoclinic {
        say!(
            "homoclinic intersections: {} ({} crossings)",
            if h.found { "yes" } else { "no" },
            h.count
        )?;
    }
    Ok(())
}

fn basin(
    cfg: &ModelConfig,
    task: &BasinTask,
    json: bool,
    heading: impl FnOnce() -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let r = run_basin(cfg, task)?;
    if let (Some(path), Some(text)) = (&task.svg, &r.svg) {
        write_atomic(path, text.as_bytes())?;
    }
    heading()?;
    if json {
        say!("{}", serde_json::to_string(&r)?)?;
        return Ok(());
    }
    say!(
        "omega = {}, section = {:?}, grid {}x{}, window {:?}",
        r.omega,
        r.section,
        r.basin.grid,
        r.basin.grid,
        r.basin.window
    )?;
    say!(
        "cells per focus {:?}, undecided {}, off the section {}",
        &r.basin.counts[..r.attractors.len()],
        r.basin.counts[r.attractors.len()],
        r.basin.counts[r.attractors.len() + 1]
    )?;
    say!(
        "mean iterates to capture {:.1}; {} boundary cells",
        r.basin.mean_iterations,
        r.boundary_cells
    )?;
    if let Some(f) = r.boundary_near_stable_manifold {
        say!(
            "boundary cells within 3 cell diagonals of W^s: {:.1} %",
            100.0 * f
        )?;
    }
    Ok(())
}

fn print_modes(r: &ModesReport, json: bool) -> anyhow::Result<()> {
    if json {
        say!("{}", serde_json::to_string_pretty(r)?)?;
        return Ok(());
    }
    let def = match r.omega0_definition {
        vibroimpact::model::Omega0::FeFundamental => "fe_fundamental".to_string(),
        vibroimpact::model::Omega0::EquivalentSdof => "equivalent_sdof, sqrt(k1/m)".to_string(),
        vibroimpact::model::Omega0::RadPerS(_) => "given".to_string(),
    };
    say!(
        "FE beam, {} elements: fundamental {:.4} rad/s; omega0 = {:.4} rad/s ({def})",
        r.elements,
        r.fundamental_rad_s,
        r.omega0_rad_s
    )?;
    say!(
        "{:>4} {:>14} {:>10} {:>10} {:>16}",
        "mode",
        "FE (rad/s)",
        "ratio",
        "/ omega0",
        "continuous"
    )?;
    for (i, (w, q)) in r.frequencies_rad_s.iter().zip(&r.ratios).enumerate() {
        let c = r
            .continuous_rad_s
            .get(i)
            .map(|c| format!("{c:16.4}"))
            .unwrap_or_default();
        say!(
            "{:>4} {:>14.4} {:>10.4} {:>10.4} {}",
            i + 1,
            w,
            q,
            r.dimensionless[i],
            c
        )?;
    }
    Ok(())
}

fn print_simulate(r: &SimulateReport, json: bool) -> anyhow::Result<()> {
    if json {
        say!("{}", serde_json::to_string(r)?)?;
        return Ok(());
    }
    say!(
        "omega = {}, T = {:.6}, integrator = {:?}",
        r.omega,
        r.period,
        r.integrator
    )?;
    say!(
        "{} contact switches, {} impacts on Sigma (site 1)",
        r.events.len(),
        r.section_velocities.len()
    )?;
    let tail: Vec<String> = r
        .section_velocities
        .iter()
        .rev()
        .take(8)
        .rev()
        .map(|v| format!("{v:.6}"))
        .collect();
    say!("last impact velocities on Sigma: [{}]", tail.join(", "))?;
    let f = &r.final_state;
    say!(
        "final tau = {:.6}: x = {:?}",
        f.tau,
        f.x.iter()
            .map(|x| (x * 1e6).round() / 1e6)
            .collect::<Vec<_>>()
    )?;
    Ok(())
}
