//! The `vibroimpact` command line: one subcommand per task, `--json` for one JSON document on
//! stdout, files written atomically, exit code 2 with a message on stderr for any error.

use clap::{Args, Parser, Subcommand};
use std::process::ExitCode;
use vibroimpact::model::ModelConfig;
use vibroimpact::poincare::SectionKind;
use vibroimpact::scene::orbits::{run_continue, run_orbit, ContinueTask, OrbitTask};
use vibroimpact::scene::tasks::{run_export, run_modes, run_simulate, InitialState, ModesReport, SimulateReport};
use vibroimpact::scene::{apply_set, apply_sets, parse_json, write_atomic, IntegratorKind, Scene, SceneError, SimulateTask, Task};

/// `println!` that returns an error instead of panicking when stdout is closed (`| head`) or full.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
            .map_err(|e| SceneError::Io { path: "stdout".into(), message: e.to_string() })
    }};
}

#[derive(Parser)]
#[command(name = "vibroimpact", version, about = "Vibro-impact dynamics and impact wear of loosely supported rods")]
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
    let text = std::fs::read_to_string(path)
        .map_err(|e| SceneError::Io { path: path.into(), message: format!("cannot read --initial file: {e}") })?;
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
        Command::Modes { elements, model, json } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            if let Some(n) = elements {
                apply_set(&mut cfg, &format!("beam.elements={n}"))?;
            }
            let r = run_modes(&cfg)?;
            print_modes(&r, json)
        }
        Command::Simulate { omega, periods, transient, integrator, dt, initial, csv, samples_per_period, model, json } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            let initial = initial.as_deref().map(read_initial).transpose()?;
            let task = SimulateTask { omega, periods, integrator, dt, transient, initial, samples_per_period, csv };
            simulate(&cfg, &task, json, || Ok(()))
        }
        Command::Orbit { omega, section, period, transient, initial, mirror, model, json } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            let initial = initial.as_deref().map(read_initial).transpose()?;
            let task = OrbitTask { omega, section, period, transient, initial, mirror };
            orbit(&cfg, &task, json, || Ok(()))
        }
        Command::Continue { param, from, to, step, omega, section, period, arclength, transient, initial, no_locate, svg, csv, model, json } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            let initial = initial.as_deref().map(read_initial).transpose()?;
            let task = ContinueTask { param, from, to, step, omega, section, period, arclength, transient, initial, locate: !no_locate, svg, csv };
            continuation(&cfg, &task, json, || Ok(()))
        }
        Command::Export { model, json: _ } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            let r = run_export(&cfg)?;
            say!("{}", serde_json::to_string(&r)?)?;
            Ok(())
        }
        Command::Run { scene, set, json } => {
            let mut sc = Scene::from_file(&scene)?;
            apply_sets(&mut sc.model, &set)?;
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
                Task::Continue(t) => continuation(&sc.model, t, json, heading),
            }
        }
    }
}

/// Run a simulation, write its CSV, then call `heading` and print the report: nothing reaches
/// stdout or the CSV path unless the whole run succeeded.
fn simulate(cfg: &ModelConfig, task: &SimulateTask, json: bool, heading: impl FnOnce() -> anyhow::Result<()>) -> anyhow::Result<()> {
    let r = run_simulate(cfg, task)?;
    if let (Some(path), Some(text)) = (&task.csv, &r.csv) {
        write_atomic(path, text.as_bytes())?;
    }
    heading()?;
    print_simulate(&r, json)
}

fn orbit(cfg: &ModelConfig, task: &OrbitTask, json: bool, heading: impl FnOnce() -> anyhow::Result<()>) -> anyhow::Result<()> {
    let r = run_orbit(cfg, task)?;
    heading()?;
    if json {
        say!("{}", serde_json::to_string_pretty(&r)?)?;
        return Ok(());
    }
    say!("omega = {}, section = {:?}: period-{} orbit (k = {}), {} impact(s) on Sigma per period", r.omega, r.section, r.period, r.k, r.impacts_per_period)?;
    say!("Newton: {} iterations, residual {:.2e}", r.iterations, r.residual)?;
    say!("impact velocities on Sigma: {:?}", r.section_velocities)?;
    say!("symmetric: {}, stable: {} (largest |multiplier| = {:.6})", r.symmetric, r.stable, r.spectral_radius)?;
    for m in r.multipliers.iter().take(6) {
        say!("  multiplier {:+.6} {:+.6}i  |{:.6}|", m[0], m[1], m[0].hypot(m[1]))?;
    }
    if let Some(mv) = &r.mirror_section_velocities {
        say!("mirror orbit: impact velocities on Sigma {:?}", mv)?;
    }
    Ok(())
}

fn continuation(cfg: &ModelConfig, task: &ContinueTask, json: bool, heading: impl FnOnce() -> anyhow::Result<()>) -> anyhow::Result<()> {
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
    say!("{} points in {} = [{}, {}]", b.points.len(), b.param_name, task.from, task.to)?;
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
        say!("{:<20} at {} = {:.9} (largest |multiplier| {:.6}{})", serde_json::to_value(bf.kind)?.as_str().unwrap_or(""), b.param_name, bf.param, rho, extra)?;
    }
    Ok(())
}

fn print_modes(r: &ModesReport, json: bool) -> anyhow::Result<()> {
    if json {
        say!("{}", serde_json::to_string_pretty(r)?)?;
        return Ok(());
    }
    say!("FE beam, {} elements: omega0 = {:.4} rad/s", r.elements, r.omega0_rad_s)?;
    say!("{:>4} {:>14} {:>10} {:>16}", "mode", "FE (rad/s)", "ratio", "continuous")?;
    for (i, (w, q)) in r.frequencies_rad_s.iter().zip(&r.ratios).enumerate() {
        let c = r.continuous_rad_s.get(i).map(|c| format!("{c:16.4}")).unwrap_or_default();
        say!("{:>4} {:>14.4} {:>10.4} {}", i + 1, w, q, c)?;
    }
    Ok(())
}

fn print_simulate(r: &SimulateReport, json: bool) -> anyhow::Result<()> {
    if json {
        say!("{}", serde_json::to_string(r)?)?;
        return Ok(());
    }
    say!("omega = {}, T = {:.6}, integrator = {:?}", r.omega, r.period, r.integrator)?;
    say!("{} contact switches, {} impacts on Sigma (site 1)", r.events.len(), r.section_velocities.len())?;
    let tail: Vec<String> = r.section_velocities.iter().rev().take(8).rev().map(|v| format!("{v:.6}")).collect();
    say!("last impact velocities on Sigma: [{}]", tail.join(", "))?;
    let f = &r.final_state;
    say!("final tau = {:.6}: x = {:?}", f.tau, f.x.iter().map(|x| (x * 1e6).round() / 1e6).collect::<Vec<_>>())?;
    Ok(())
}
