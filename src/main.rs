//! The `vibroimpact` command line: one subcommand per task, `--json` for one JSON document on
//! stdout, files written atomically, exit code 2 with a message on stderr for any error.

use clap::{Args, Parser, Subcommand};
use std::process::ExitCode;
use vibroimpact::model::ModelConfig;
use vibroimpact::poincare::SectionKind;
use vibroimpact::scene::manifolds::{run_basin, run_manifold, BasinTask, ManifoldTask};
use vibroimpact::scene::orbits::{run_continue, run_orbit, ContinueTask, OrbitTask};
use vibroimpact::scene::tasks::{run_modes, run_simulate, InitialState, ModesReport, SimulateReport};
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
        Command::Manifold { omega, section, length, continue_from, transient, no_stable, svg, csv, model, json } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            let stable = if no_stable { Some(false) } else { None };
            let task = ManifoldTask { omega, section, continue_from, transient, length, stable, svg, csv };
            manifold(&cfg, &task, json, || Ok(()))
        }
        Command::Basin { omega, section, grid, window, max_iter, length, continue_from, transient, svg, model, json } => {
            let mut cfg = ModelConfig::default();
            model.apply(&mut cfg)?;
            let window = window.as_deref().map(parse_window).transpose()?;
            let bad = |key: &str, v: i64, allowed: &str| SceneError::InvalidValue { key: key.into(), value: v.to_string(), allowed: allowed.into() };
            let grid = usize::try_from(grid).map_err(|_| bad("grid", grid, "an integer in 2..=2000"))?;
            let max_iter = usize::try_from(max_iter).map_err(|_| bad("max_iter", max_iter, "an integer in 1..=1000000"))?;
            let task = BasinTask { omega, section, continue_from, transient, grid, window, max_iter, length, svg };
            basin(&cfg, &task, json, || Ok(()))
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
                Task::Manifold(t) => manifold(&sc.model, t, json, heading),
                Task::Basin(t) => basin(&sc.model, t, json, heading),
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

/// `--window a,b,c,d` as four numbers.
fn parse_window(text: &str) -> Result<[f64; 4], SceneError> {
    let bad = || SceneError::InvalidValue { key: "window".into(), value: format!("`{text}`"), allowed: "four finite numbers u0_min,u0_max,u1_min,u1_max with min < max".into() };
    let v: Vec<f64> = text.split(',').map(|z| z.trim().parse::<f64>()).collect::<Result<_, _>>().map_err(|_| bad())?;
    let w: [f64; 4] = v.try_into().map_err(|_| bad())?;
    if !(w.iter().all(|z| z.is_finite()) && w[0] < w[1] && w[2] < w[3]) {
        return Err(bad());
    }
    Ok(w)
}

fn manifold(cfg: &ModelConfig, task: &ManifoldTask, json: bool, heading: impl FnOnce() -> anyhow::Result<()>) -> anyhow::Result<()> {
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
    say!("omega = {}, section = {:?}; plotted ({}, {})", r.omega, r.section, r.plot_axes[0], r.plot_axes[1])?;
    say!("saddle S at {:?}, mu = {:.6}, lambda_s = {:?}", r.saddle.plot, r.mu, r.lambda_s)?;
    for (i, f) in r.foci.iter().enumerate() {
        say!("focus {i}: {:?} (|multiplier| {:.6})", f.plot, f.multipliers_abs.first().copied().unwrap_or(0.0))?;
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
        if let (Some(d), Some(st), Some(dd)) = (c.destination, c.destination_step, c.destination_distances) {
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
        say!("homoclinic intersections: {} ({} crossings)", if h.found { "yes" } else { "no" }, h.count)?;
    }
    Ok(())
}

fn basin(cfg: &ModelConfig, task: &BasinTask, json: bool, heading: impl FnOnce() -> anyhow::Result<()>) -> anyhow::Result<()> {
    let r = run_basin(cfg, task)?;
    if let (Some(path), Some(text)) = (&task.svg, &r.svg) {
        write_atomic(path, text.as_bytes())?;
    }
    heading()?;
    if json {
        say!("{}", serde_json::to_string(&r)?)?;
        return Ok(());
    }
    say!("omega = {}, section = {:?}, grid {}x{}, window {:?}", r.omega, r.section, r.basin.grid, r.basin.grid, r.basin.window)?;
    say!("cells per focus {:?}, undecided {}, off the section {}", &r.basin.counts[..r.attractors.len()], r.basin.counts[r.attractors.len()], r.basin.counts[r.attractors.len() + 1])?;
    say!("mean iterates to capture {:.1}; {} boundary cells", r.basin.mean_iterations, r.boundary_cells)?;
    if let Some(f) = r.boundary_near_stable_manifold {
        say!("boundary cells within 3 cell diagonals of W^s: {:.1} %", 100.0 * f)?;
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
