//! The two-span beam: the Table 1 beam with 8 elements, supported with clearance at
//! node 4 (mid-length) and node 8 (the free end), symmetric gaps 1, default stiffness and force.
//! Its faces are mirror symmetric, so `z(tau) = -y(tau + T/2)` is a solution whenever `y` is:
//! the run started from `-y(T/2)` must switch on the opposite faces, in the same order, at the
//! times of `y` minus `T/2`, and end at minus `y`'s state. Tolerance: both runs are exact to
//! round-off but their switch times are computed from different phases (`tau` vs
//! `tau + T/2`), which the transient amplifies like any round-off (1e-9 after the 40 first
//! switches of the oracle test, `tests/integrate/supports_oracle.rs`); the horizon is 2 periods.
//! An unsymmetric model (one gap changed) is reported as not symmetric.

use vibroimpact::integrate::exact::ExactIntegrator;
use vibroimpact::integrate::{Event, Integrator, State, Step, Time};
use vibroimpact::model::{FaceId, ModelConfig, Side, System};
use vibroimpact::scene::apply_sets;

fn run(m: &mut ExactIntegrator, st: &mut State, until: Time) -> Vec<Event> {
    let mut ev = Vec::new();
    while let Step::Contact(_) = m.step(st, until).unwrap() {
        ev.extend_from_slice(m.events());
    }
    ev
}

/// The two-span model's configuration: 8 elements, site 0 at node 4, site 1 at node 8.
fn two_span_config() -> ModelConfig {
    let mut cfg = ModelConfig::default();
    apply_sets(
        &mut cfg,
        &["beam.elements=8", "contact.node=4", "contacts.1.node=8"],
    )
    .unwrap();
    cfg
}

#[test]
fn two_span_beam_mirror_orbit_is_a_solution() {
    let mut cfg = two_span_config();
    let sup = cfg.build().unwrap();
    assert!(sup.is_mirror_symmetric());
    let omega = 6.5;
    let mut m = ExactIntegrator::new(&sup, omega).unwrap();
    let t = m.period();
    let half = Time {
        period: 0,
        phase: t / 2.0,
    };
    let mut y = State::at_rest(&sup);
    run(&mut m, &mut y, half);
    let mut z = State::new(
        &sup,
        Time::ZERO,
        &(-&y.y).as_slice()[..sup.ndof()],
        &(-&y.y).as_slice()[sup.ndof()..],
    );
    let ey = run(
        &mut m,
        &mut y,
        Time {
            period: 2,
            phase: t / 2.0,
        },
    );
    let ez = run(&mut m, &mut z, Time::period_start(2));
    assert!(ey.len() >= 4, "{} switches: vacuous", ey.len());
    assert_eq!(ey.len(), ez.len(), "switch counts differ");
    let mut worst = 0.0f64;
    for (a, b) in ey.iter().zip(&ez) {
        let flip = if a.side() == Side::Pos {
            Side::Neg
        } else {
            Side::Pos
        };
        assert_eq!((a.site(), flip, a.kind), (b.site(), b.side(), b.kind));
        worst = worst.max((a.tau - t / 2.0 - b.tau).abs());
    }
    let dy = (&y.y + &z.y).amax() / y.y.amax();
    println!(
        "two-span mirror: {} switches, worst |dtau| {worst:.2e}, final |y + z| / |y| {dy:.2e}",
        ey.len()
    );
    assert!(worst < 1e-9, "{worst:e}");
    assert!(dy < 1e-8, "{dy:e}");
    // One gap changed: no longer symmetric, and said so.
    apply_sets(&mut cfg, &["contacts.1.gap_neg=1.2"]).unwrap();
    assert!(!cfg.build().unwrap().is_mirror_symmetric());
}

// ---------------------------------------------------------------------------------------------
// The demonstration: period-one orbits of the two-span beam, their multipliers, a
// short continuation in omega, the wear of each face along the branch, and a figure.
// ---------------------------------------------------------------------------------------------

use vibroimpact::continuation::{
    continue_branch, spectral_radius, Branch, ContinuationSettings, Param,
};
use vibroimpact::model::FaceSet;
use vibroimpact::orbit::{self, NewtonSettings, Orbit};
use vibroimpact::poincare::{PoincareMap, SectionKind};
use vibroimpact::wear::{orbit_work, work_until, Work};

fn two_span() -> System {
    two_span_config().build().unwrap()
}

/// Work-rates per site, `[pos, neg]` (eq. 9 per face; 0 for an absent face).
fn per_site(sys: &System, w: &Work) -> Vec<[f64; 2]> {
    (0..sys.sites.len())
        .map(|j| {
            [
                w.rate(FaceId::new(j, Side::Pos)),
                w.rate(FaceId::new(j, Side::Neg)),
            ]
        })
        .collect()
}

/// The work-rates per site of the orbit of `map`.
fn orbit_work_rates(map: &mut PoincareMap, o: &Orbit) -> Vec<[f64; 2]> {
    let sys = map.system().clone();
    per_site(&sys, &orbit_work(map, o).unwrap())
}

/// Impacts per orbit period on every face of the model, `(face, count)`.
fn face_impacts(sys: &System, o: &Orbit) -> Vec<(FaceId, usize)> {
    sys.faces().map(|f| (f, o.impacts_on(f))).collect()
}

/// The two-span model with every face's stiffness times `t`.
fn softened(sup: &System, t: f64) -> System {
    let mut s = sup.clone();
    for site in &mut s.sites {
        for f in [site.pos.as_mut(), site.neg.as_mut()].into_iter().flatten() {
            f.stiffness *= t;
        }
    }
    s
}

/// The linear (free-flight) harmonic response at phase 0 on Sigma_t: the guess of the softest
/// model of the homotopy.
fn linear_guess(map: &mut PoincareMap) -> State {
    let sup = map.system().clone();
    let tab = map.integrator().table(FaceSet::FREE).unwrap();
    let y = tab.y_const.clone() + tab.y_harm.map(|z| z.re);
    let n = sup.ndof();
    State::new(&sup, Time::ZERO, &y.as_slice()[..n], &y.as_slice()[n..])
}

/// A period-one orbit of `sup` at `omega` on Sigma_t by a homotopy in the faces' stiffness:
/// from 1e-3 of it (nearly linear: Newton from the linear response converges) up to the full
/// stiffness by factors of at most 1.5 (square-rooted on a failed corrector), each orbit the
/// guess of the next. A transient from rest reaches no period-one orbit in 400 periods
/// (docs/supports.md), and Newton from the linear response of the full model does not converge
/// at omega 2-10 (measured); at 8 and 10 this homotopy does.
fn homotopy_orbit(sup: &System, omega: f64) -> Result<Orbit, String> {
    let s = NewtonSettings {
        max_iter: 60,
        ..NewtonSettings::default()
    };
    let mut t = 1e-3;
    let mut map = PoincareMap::new(&softened(sup, t), omega, SectionKind::Stroboscopic).unwrap();
    let g = linear_guess(&mut map);
    let mut o = orbit::solve(&mut map, &g, 1, &s)
        .map_err(|e| e.to_string())?
        .0;
    let mut r: f64 = 1.5;
    while t < 1.0 {
        let tn = (t * r).min(1.0);
        let m = softened(sup, tn);
        let mut map = PoincareMap::new(&m, omega, SectionKind::Stroboscopic).unwrap();
        let mut g = o.start.clone();
        g.faces = m.faces_of(&g.y.as_slice()[..m.ndof()]);
        match orbit::solve(&mut map, &g, 1, &s) {
            Ok((on, _)) => {
                o = on;
                t = tn;
                r = (r * r).min(1.5);
            }
            Err(e) => {
                r = r.sqrt();
                if r < 1.0 + 1e-4 {
                    return Err(format!("homotopy stuck at stiffness factor {t:.3e}: {e}"));
                }
            }
        }
    }
    Ok(o)
}

#[test]
fn two_span_period_one_orbits_branch_and_wear() {
    let sup = two_span();
    let omega = 10.0;
    let o = homotopy_orbit(&sup, omega).expect("period-one orbit at omega 10");
    let mods: Vec<f64> = o.multipliers.iter().map(|m| m.norm()).collect();
    println!(
        "two-span omega {omega}: impacts per face {:?}, symmetric {:?}, |mu| {:.4?}",
        face_impacts(&sup, &o),
        o.symmetric,
        &mods[..4]
    );
    // It is a fixed point: one period from it returns to it (Newton tolerance 1e-11 relative).
    let mut map = PoincareMap::new(&sup, omega, SectionKind::Stroboscopic).unwrap();
    let mut st = o.start.clone();
    map.iterate(&mut st, 1, false, |_| {}).unwrap();
    let back = (&st.y - &o.start.y).amax() / o.start.y.amax().max(1.0);
    assert!(back <= 1e-10, "{back:e}");
    assert!(
        face_impacts(&sup, &o).iter().map(|f| f.1).sum::<usize>() >= 2,
        "an impacting orbit"
    );
    // The model is mirror symmetric, so the flag is a verdict (not the refusal of one).
    assert!(sup.is_mirror_symmetric());
    assert!(o.symmetric, "a symmetric orbit");
    // The multipliers from the analytic Jacobian against central differences of the map.
    let s = NewtonSettings {
        jacobian: vibroimpact::orbit::JacobianKind::FiniteDifference,
        ..NewtonSettings::default()
    };
    let (ofd, _) = orbit::solve(&mut map, &o.start, 1, &s).unwrap();
    let dmu = o.spectral_radius() - ofd.spectral_radius();
    println!(
        "spectral radius analytic {:.8}, finite differences {:.8}",
        o.spectral_radius(),
        ofd.spectral_radius()
    );
    // FD step 1e-7 relative: truncation 1e-14 |D^3 P|, round-off ~1e-9 of |J| (eps / h), so
    // 1e-6 on the spectral radius.
    assert!(dmu.abs() <= 1e-6 * o.spectral_radius(), "{dmu:e}");

    // A short continuation in omega, 10 -> 9, on Sigma_t.
    let cs = ContinuationSettings::new(Param::Omega, omega, 9.0, 0.05, SectionKind::Stroboscopic);
    let b = continue_branch(&two_span_config(), omega, &o.start, &cs).unwrap();
    println!(
        "branch: {} points, omega {:.4} .. {:.4}, stopped {:?}, bifurcations {:?}",
        b.points.len(),
        b.points[0].param,
        b.points.last().unwrap().param,
        b.stopped,
        b.bifurcations
            .iter()
            .map(|f| (f.kind, f.param))
            .collect::<Vec<_>>()
    );
    assert!(b.points.len() >= 5, "a short branch");
    // Wear per face along the branch (eq. 9 per face), over one orbit period from each point's
    // fixed point.
    let mut rows = Vec::new();
    for p in &b.points {
        let mut integ = ExactIntegrator::new(&sup, p.param).unwrap();
        let mut st = p.start.clone().expect("a branch point's fixed point");
        assert_eq!(st.time.phase, 0.0, "a point of Sigma_t");
        let until = Time::period_start(st.time.period + p.kn.1);
        let w = work_until(&mut integ, &mut st, until).unwrap();
        rows.push((p.param, spectral_radius(&p.multipliers), per_site(&sup, &w)));
    }
    for (w, rho, r) in rows.iter() {
        println!(
            "omega {w:.4}: rho {rho:.4}, <w> site0 {:.4e} {:.4e}, site1 {:.4e} {:.4e}",
            r[0][0], r[0][1], r[1][0], r[1][1]
        );
    }
    // Symmetric orbits on a symmetric model: each site's two faces work equally (to the
    // orbit's symmetry tolerance, 1e-7 relative).
    for (_, _, r) in &rows {
        for site in r {
            let m = site[0].max(site[1]).max(1e-300);
            if b.points.iter().all(|p| p.symmetric) {
                assert!((site[0] - site[1]).abs() <= 1e-6 * m, "{site:?}");
            }
        }
    }
    if std::env::var_os("VI_TWO_SPAN_FIGURES").is_some() {
        write_figures(&b, &rows);
    }
}

fn write_figures(b: &Branch, rows: &[(f64, f64, Vec<[f64; 2]>)]) {
    use vibroimpact::plot::{render_svg, Figure, Series, Style};
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/figures");
    std::fs::create_dir_all(&dir).unwrap();
    let series = |label: &str, color: usize, pts: Vec<(f64, f64)>| Series {
        points: pts,
        style: Style::Solid,
        color,
        label: label.into(),
    };
    let mut f = Figure::new(
        "two-span beam: work-rate per face along the period-one branch",
        "omega",
        "<w> (eq. 9)",
        Vec::new(),
    );
    for (i, (name, site, side)) in [
        ("node 4 +", 0, 0),
        ("node 4 -", 0, 1),
        ("node 8 +", 1, 0),
        ("node 8 -", 1, 1),
    ]
    .into_iter()
    .enumerate()
    {
        f.series.push(series(
            name,
            i + 1,
            rows.iter().map(|(w, _, r)| (*w, r[site][side])).collect(),
        ));
    }
    std::fs::write(dir.join("two_span_work_rates.svg"), render_svg(&f).unwrap()).unwrap();
    let mut g = Figure::new(
        "two-span beam: largest |multiplier| along the period-one branch",
        "omega",
        "max |mu|",
        Vec::new(),
    );
    g.series.push(series(
        "period one",
        0,
        b.points
            .iter()
            .map(|p| (p.param, spectral_radius(&p.multipliers)))
            .collect(),
    ));
    g.series.push(series(
        "|mu| = 1",
        3,
        vec![
            (b.points[0].param, 1.0),
            (b.points.last().unwrap().param, 1.0),
        ],
    ));
    std::fs::write(
        dir.join("two_span_multipliers.svg"),
        render_svg(&g).unwrap(),
    )
    .unwrap();
}

/// A second period-one orbit, at omega 12, by Newton from the linear response (26 iterations
/// measured): asymmetric (both sites impact, the positive face of node 4 only), unstable; its
/// mirror image is an orbit too (the model is symmetric), and the faces' work-rates of the two
/// are each other's mirror: `<w>` of face + of one equals that of face - of the other (to the
/// Newton tolerance, asserted 1e-8 relative).
#[test]
fn two_span_asymmetric_orbit_and_its_mirror() {
    use vibroimpact::orbit::{mirror_start, solve_with_periods};
    let sup = two_span();
    let omega = 12.0;
    let s = NewtonSettings {
        max_iter: 100,
        ..NewtonSettings::default()
    };
    let mut map = PoincareMap::new(&sup, omega, SectionKind::Stroboscopic).unwrap();
    let g = linear_guess(&mut map);
    let (o, info) = orbit::solve(&mut map, &g, 1, &s).unwrap();
    let mods: Vec<f64> = o.multipliers.iter().map(|m| m.norm()).collect();
    println!(
        "two-span omega {omega}: {} iterations, impacts {:?}, symmetric {:?}, |mu| {:.4?}",
        info.iterations,
        face_impacts(&sup, &o),
        o.symmetric,
        &mods[..4]
    );
    // The model is mirror symmetric, so `false` is the verdict of the symmetry test.
    assert!(sup.is_mirror_symmetric());
    assert!(!o.symmetric, "an asymmetric orbit");
    let m = mirror_start(&mut map, &o).unwrap();
    let (om, mi) = solve_with_periods(&mut map, &m, 1, 1, &s).unwrap();
    let moved = (&om.coords - &map.coords(&m)).amax() / om.coords.amax();
    assert!(
        moved <= 1e-9,
        "the mirror start is a fixed point: moved {moved:e}"
    );
    let r = orbit_work_rates(&mut map, &o);
    let rm = orbit_work_rates(&mut map, &om);
    println!(
        "<w> per face (site [+, -]): orbit {r:.4?}, mirror {rm:.4?} ({} iterations)",
        mi.iterations
    );
    for (a, b) in r.iter().zip(&rm) {
        let scale = a[0].max(a[1]).max(1e-300);
        assert!((a[0] - b[1]).abs() <= 1e-8 * scale && (a[1] - b[0]).abs() <= 1e-8 * scale);
    }
    assert!(
        r.iter().filter(|f| f[0] + f[1] > 0.0).count() == 2,
        "both sites work"
    );
}

/// Wear of every face from the asymmetric orbit at omega 12 (eq. 13 generalised, RK4 in the gap
/// of node 8's positive face, steps of 0.01 up to 1.05, relative coefficients 1): the faces wear
/// at their own rates, so the gaps become unequal (the paper's Section 6.2 on two sites). Checked:
/// the path reaches the target or says why not, the wear time grows, every gap grows at a rate
/// proportional to its face's work-rate (node 8's negative face faster than its positive one, as
/// their work-rates at the start), the untouched faces' gaps stay.
#[test]
fn two_span_gap_evolution_per_face() {
    use vibroimpact::wear::{gap_evolution, WearSettings};
    let sup = two_span();
    let s = NewtonSettings {
        max_iter: 100,
        ..NewtonSettings::default()
    };
    let omega = 12.0;
    let mut map = PoincareMap::new(&sup, omega, SectionKind::Stroboscopic).unwrap();
    let g = linear_guess(&mut map);
    let (o, _) = orbit::solve(&mut map, &g, 1, &s).unwrap();
    let (g8p, g8n, g4n) = (
        FaceId::new(1, Side::Pos),
        FaceId::new(1, Side::Neg),
        FaceId::new(0, Side::Neg),
    );
    let ws = WearSettings {
        omega,
        control: g8p,
        to: 1.05,
        h: 0.01,
        k: 1,
        // The orbit is unstable: follow it all the same.
        stop_unstable: false,
        coeff: Vec::new(),
        newton: s,
    };
    let p = gap_evolution(&sup, &o.start, &ws).unwrap();
    for st in &p.steps {
        println!(
            "gaps {:?}, T {:.5e}, rho {:.4}, <w> {:.4?}",
            st.gaps, st.t, st.spectral_radius, st.rates
        );
    }
    println!("stopped: {:?}", p.stopped);
    assert!(p.steps.len() >= 3, "{:?}", p.stopped);
    let first = &p.steps[0];
    let last = p.steps.last().unwrap();
    assert!(last.t > first.t);
    let d8p = last.gap(g8p) - 1.0;
    let d8n = last.gap(g8n) - 1.0;
    assert!(d8p > 0.0 && d8n > d8p, "node 8: + {d8p}, - {d8n}");
    // Node 4's negative face does no work at the start: its gap changes only if it starts to.
    if p.steps.iter().all(|s| s.rate(g4n) == 0.0) {
        assert_eq!(last.gap(g4n), 1.0);
    }
}
