//! `reduction_orbit`: the per-face work-rates (eq. 9) of the many-site rod, full model against
//! its Craig-Bampton reductions (`model::reduction`), on one unstable periodic orbit embedded
//! in its chaos, where they are deterministic numbers rather than statistics.
//!
//! The 80-element, 8-site rod is chaotic at omega = 6.5: two models' long runs part within a
//! few periods and their work-rates agree only as means, to the 1-4 % a run of 2 10^4 periods
//! resolves (`reduction_workrates`). The chaos is made of unstable periodic orbits, and the
//! stroboscopic census (`orbit --search`) finds several of period one on the reduced model. An
//! orbit is a fixed point of `P` in every model that has it, so its work-rates per face can be
//! compared to the last digits: the census runs on the plain reduced model of `VI_RO_SEED`
//! modes, its orbit `VI_RO_PICK` (in the census's order) is continued in `m` (each Newton from
//! the last model's fixed point, projected onto the next model's basis: the bases are nested,
//! so the projection is exact), and the full model's orbit is solved from the largest reduced
//! one's physical state (`Reduction::full_state`). With `VI_RO_RESIDUALS=1` the models followed
//! carry the residual shapes (`reduction.residuals`). Per model: its impacts per
//! period, spectral radius, Newton iterations, per-face work-rates, and the largest relative
//! work-rate error against the full model over the faces that work (more than 1e-3 of the
//! largest rate), with the largest impact-velocity error relative to the largest impact
//! velocity. `docs/performance.md` ("The reduced model's work-rates on an unstable orbit of the
//! 8-site rod") quotes its table.
//!
//! Environment: `VI_RO_CASE="e:s"` (default `80:8`, the rod of `sites_scaling`), `VI_RO_OMEGA`
//! (6.5), `VI_RO_SEED` (8), `VI_RO_PICK` (the census index of the orbit, default: the first
//! symmetric one, else the first), `VI_RO_MODES` (`"8,12,16,24,32,48,all"`, `all` every
//! fixed-interface mode: the full model in other coordinates), `VI_RO_RESIDUALS` (`1`: with the
//! residual shapes), `VI_RO_SETS` (extra `--set` values, space-separated), `VI_RO_TABLE_MIB`
//! (the full model's table bound, 4096). Run `cargo bench --bench reduction_orbit`.

use std::time::Instant;
use vibroimpact::integrate::exact::set_default_table_mib;
use vibroimpact::integrate::newmark::NewmarkIntegrator;
use vibroimpact::integrate::{run_until, Event, EventKind, State, Time};
use vibroimpact::model::reduction::{interior_dofs, reduce, Reduction};
use vibroimpact::model::System;
use vibroimpact::orbit::{census, solve, CensusSettings, NewtonSettings, Orbit};
use vibroimpact::poincare::{PoincareMap, SectionKind};
use vibroimpact::wear::orbit_work;

#[path = "support/site_rod.rs"]
mod site_rod;
use site_rod::site_rod;

#[path = "../tests/support/work_rates.rs"]
mod work_rates;
use work_rates::rate_error;

#[path = "support/env.rs"]
mod env;
use env::env_or;

/// One model's orbit: its work-rates per face, impact velocities in order, and the solve's cost.
struct Solved {
    orbit: Orbit,
    rates: Vec<f64>,
    velocities: Vec<f64>,
    iterations: usize,
    seconds: f64,
}

fn impact_velocities(events: &[Event]) -> Vec<f64> {
    events
        .iter()
        .filter(|e| e.kind == EventKind::Enter)
        .map(|e| e.v.abs())
        .collect()
}

/// The orbit of `P` (stroboscopic, one period) of `sys` from `guess`, and its work.
fn solve_orbit(sys: &System, omega: f64, guess: &State) -> Solved {
    let t0 = Instant::now();
    let mut map = PoincareMap::new(sys, omega, SectionKind::Stroboscopic).unwrap();
    let (orbit, info) = solve(&mut map, guess, 1, &NewtonSettings::default())
        .unwrap_or_else(|e| panic!("no orbit from the guess: {e}"));
    let work = orbit_work(&mut map, &orbit).unwrap();
    Solved {
        rates: work.rates(),
        velocities: impact_velocities(&orbit.events),
        iterations: info.iterations,
        seconds: t0.elapsed().as_secs_f64(),
        orbit,
    }
}

/// The largest impact-velocity difference relative to the largest velocity (NaN when the
/// impact counts differ: another orbit).
fn velocity_error(a: &[f64], b: &[f64]) -> f64 {
    if a.len() != b.len() {
        return f64::NAN;
    }
    let top = a.iter().cloned().fold(0.0, f64::max);
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / top)
        .fold(0.0, f64::max)
}

/// The state of reduction `to` nearest (in `mass`'s norm) to reduction `from`'s state `s`: the
/// `M`-orthogonal projection of its physical state onto `to`'s basis. The bases are nested
/// (sites, the fixed-interface modes by ascending frequency, then the load shapes, whose span
/// with the modes holds every load's static response), so the projection is exact.
fn lift(s: &State, from: &Reduction, to: &Reduction, mass: &nalgebra::DMatrix<f64>) -> State {
    let nt = to.basis.ncols();
    let x = from.full_state(&s.y);
    let n = from.basis.nrows();
    let tm = to.basis.transpose() * mass;
    let gram = (&tm * &to.basis).cholesky().expect("a basis of full rank");
    let mut y = nalgebra::DVector::zeros(2 * nt);
    y.rows_mut(0, nt)
        .copy_from(&gram.solve(&(&tm * x.rows(0, n))));
    y.rows_mut(nt, nt)
        .copy_from(&gram.solve(&(&tm * x.rows(n, n))));
    State {
        time: s.time,
        y,
        faces: s.faces,
    }
}

/// The largest site-displacement residual `|P(u) - u|` relative to the largest site
/// displacement of `u`, for `P` one period of Newmark's scheme at `steps` steps a period on
/// `sys` (physical coordinates), from the state `u` at a period start.
fn newmark_residual(sys: &System, omega: f64, u: &State, steps: u64) -> f64 {
    let tp = std::f64::consts::TAU / omega;
    let mut nm = NewmarkIntegrator::new(sys, omega, tp / steps as f64).unwrap();
    let mut st = u.clone();
    run_until(
        &mut nm,
        &mut st,
        Time::period_start(u.time.period + 1),
        |_, _| {},
    )
    .unwrap();
    let dofs: Vec<usize> = sys.sites.iter().map(|s| s.dof).collect();
    let top = dofs.iter().map(|&d| u.y[d].abs()).fold(0.0, f64::max);
    dofs.iter()
        .map(|&d| (st.y[d] - u.y[d]).abs() / top)
        .fold(0.0, f64::max)
}

fn main() {
    let case = std::env::var("VI_RO_CASE").unwrap_or_else(|_| "80:8".into());
    let (e, s) = case.split_once(':').expect("VI_RO_CASE is e:s");
    let (elements, sites): (usize, usize) = (e.parse().unwrap(), s.parse().unwrap());
    let omega: f64 = env_or("VI_RO_OMEGA", 6.5);
    let seed: usize = env_or("VI_RO_SEED", 8);
    let pick: Option<usize> = std::env::var("VI_RO_PICK").ok().map(|v| v.parse().unwrap());
    let table_mib: usize = env_or("VI_RO_TABLE_MIB", 4096);
    let residuals = std::env::var("VI_RO_RESIDUALS").is_ok_and(|v| v == "1");
    let extra: Vec<String> = std::env::var("VI_RO_SETS")
        .map(|v| v.split_whitespace().map(String::from).collect())
        .unwrap_or_default();
    set_default_table_mib(table_mib).unwrap();
    let full = site_rod(elements, sites, &extra);
    let all = interior_dofs(&full);
    let mut modes: Vec<usize> = std::env::var("VI_RO_MODES")
        .unwrap_or_else(|_| "8,12,16,24,32,48,all".into())
        .split(',')
        .map(|m| match m.trim() {
            "all" => all,
            m => m.parse().unwrap(),
        })
        .collect();
    modes.sort_unstable();

    // The census on the seed model.
    let t0 = Instant::now();
    let seed_red = reduce(&full, seed, false).unwrap();
    let mut map = PoincareMap::new(&seed_red.system, omega, SectionKind::Stroboscopic).unwrap();
    let settings = CensusSettings {
        transient: 200,
        starts: 16,
        ..CensusSettings::default()
    };
    let found = census(&mut map, &State::at_rest(&seed_red.system), &settings).unwrap();
    for (k, o) in found.orbits.iter().enumerate() {
        println!(
            "census orbit {k}: {} impacts, max |mu| {:.4}, symmetric {}",
            impact_velocities(&o.orbit.events).len(),
            o.orbit.spectral_radius(),
            o.orbit.symmetric
        );
    }
    assert!(
        !found.orbits.is_empty(),
        "the census on m = {seed} found no period-one orbit at omega = {omega}"
    );
    // The first symmetric orbit, else the first one.
    let index = pick.unwrap_or_else(|| {
        found
            .orbits
            .iter()
            .position(|o| o.orbit.symmetric)
            .unwrap_or(0)
    });
    let chosen = &found.orbits[index].orbit;
    println!(
        "census on m = {seed}: {} orbits ({:.1} s); orbit {index}: {} impacts per period ({} on the reference face), max |mu| {:.4}, symmetric {}",
        found.orbits.len(),
        t0.elapsed().as_secs_f64(),
        impact_velocities(&chosen.events).len(),
        chosen.impacts(),
        chosen.spectral_radius(),
        chosen.symmetric
    );

    // Followed in m, each Newton from the previous model's fixed point.
    let mut rows: Vec<(String, Solved)> = Vec::new();
    let (mut prev_red, mut prev_state) = (seed_red.clone(), chosen.start.clone());
    for &m in &modes {
        let red = reduce(&full, m, residuals).unwrap();
        let guess = lift(&prev_state, &prev_red, &red, &full.mass);
        let solved = solve_orbit(&red.system, omega, &guess);
        let name = match red.residual_omega2.len() {
            0 => format!("reduced m = {m}"),
            a => format!("reduced m = {m} + {a} residual shapes"),
        };
        prev_state = solved.orbit.start.clone();
        prev_red = red;
        rows.push((name, solved));
    }
    let physical = State {
        time: prev_state.time,
        y: prev_red.full_state(&prev_state.y),
        faces: prev_state.faces,
    };
    let reference = solve_orbit(&full, omega, &physical);

    println!(
        "\n| model | impacts / period | max abs mu | Newton iterations | solve + work (s) | work-rate error | impact-velocity error |"
    );
    println!("|---|---|---|---|---|---|---|");
    let show = |name: &str, r: &Solved| {
        println!(
            "| {name} | {} | {:.4} | {} | {:.2} | {:.2e} | {:.2e} |",
            r.velocities.len(),
            r.orbit.spectral_radius(),
            r.iterations,
            r.seconds,
            rate_error(&reference.rates, &r.rates),
            velocity_error(&reference.velocities, &r.velocities)
        );
    };
    for (name, r) in &rows {
        show(name, r);
    }
    show("full", &reference);
    let list = |r: &[f64]| {
        let v: Vec<String> = r.iter().map(|x| format!("{x:.6e}")).collect();
        v.join(" ")
    };
    println!("\nper-face work-rates (faces in order 0+ 0- 1+ 1- ...):");
    for (name, r) in &rows {
        println!("{name}: {}", list(&r.rates));
    }
    println!("full: {}", list(&reference.rates));

    // The oracle: which fixed point is one of the full model? Newmark's one-period residual at
    // each physical state, refined in the step.
    if std::env::var("VI_RO_ORACLE").is_ok() {
        let physical = |st: &State| State {
            time: st.time,
            y: prev_red.full_state(&st.y),
            faces: st.faces,
        };
        let candidates = [
            ("full", reference.orbit.start.clone()),
            (rows.last().unwrap().0.as_str(), physical(&prev_state)),
        ];
        for steps in [1u64 << 12, 1 << 14, 1 << 16] {
            for (name, u) in &candidates {
                println!(
                    "Newmark, {steps} steps a period: residual at the {name} fixed point {:.3e}",
                    newmark_residual(&full, omega, u, steps)
                );
            }
        }
    }
}
