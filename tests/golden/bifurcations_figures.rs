//! The figures of docs/reproduction.md, Section 6.1.2 (written to `docs/figures/bif_*.svg`):
//! the branches of `bifurcations.rs` over the brute-force bifurcation diagram of each window, the
//! located points marked, and the Fig. 9 equivalents (the multipliers near the Neimark-Sacker
//! points). An ignored test: `cargo test --release --test golden window_figures -- --ignored`.

use super::bifurcations::{
    asymmetric_from_rest, fig9_offsets, first_loss, follow, orbit_from_rest, resolve_at,
};
use vibroimpact::continuation::{Bifurcation, BifurcationKind, Branch, Param};
use vibroimpact::model::ModelConfig;
use vibroimpact::plot::{render_svg, Figure, Series, Style};
use vibroimpact::poincare::SectionKind;
use vibroimpact::sweep::{self, Shard, Sweep};

/// The figures of docs/reproduction.md, Section 6.1.2 (ignored: run with `-- --ignored`).
#[test]
#[ignore]
fn window_figures() {
    all();
}

fn diagram(cfg: &ModelConfig, from: f64, to: f64, steps: usize) -> Series {
    let t = Sweep {
        param: Param::Omega,
        from,
        to,
        steps,
        omega: None,
        transient: 800,
        keep: 40,
        section: SectionKind::Impact,
        face: None,
        follow: false,
        shard: Shard::parse("1/1").unwrap(),
        threads: None,
    };
    let pts = sweep::run(cfg, &t, None, None, &|| {}).unwrap();
    let xy = pts
        .iter()
        .flat_map(|p| p.v.iter().map(move |v| (p.param, *v)))
        .collect();
    Series {
        points: xy,
        style: Style::Points,
        color: 3,
        label: "brute force (from rest)".into(),
    }
}

/// A branch as lines, one per impact index, broken where the stability or the number of
/// impacts changes; `mirror` draws the mirror orbit's site-1 velocities (= -site 2's).
fn branch(b: &Branch, color: usize, label: &str, mirror: bool) -> Vec<Series> {
    let mut out = Vec::new();
    for stable in [true, false] {
        let n = b.points.iter().map(|p| p.impacts).max().unwrap_or(0);
        for j in 0..n {
            let mut pts = Vec::new();
            let mut prev: Option<(bool, usize)> = None;
            for p in &b.points {
                let v = if mirror {
                    p.site2_velocities.get(j).map(|v| -v)
                } else {
                    p.section_velocities.get(j).copied()
                };
                let key = (p.stable, p.impacts);
                if prev.is_some() && prev != Some(key) {
                    pts.push((f64::NAN, f64::NAN));
                }
                prev = Some(key);
                match v {
                    Some(v) if p.stable == stable => pts.push((p.param, v)),
                    _ => pts.push((f64::NAN, f64::NAN)),
                }
            }
            let lab = if j == 0 {
                format!("{label} ({})", if stable { "stable" } else { "unstable" })
            } else {
                String::new()
            };
            out.push(Series {
                points: pts,
                style: if stable { Style::Solid } else { Style::Dashed },
                color,
                label: lab,
            });
        }
    }
    out
}

fn marks(bs: &[&Bifurcation]) -> Series {
    let pts = bs
        .iter()
        .filter_map(|b| b.point.as_ref().map(|p| (b, p)))
        .flat_map(|(b, p)| p.section_velocities.iter().map(move |v| (b.param, *v)))
        .collect();
    Series {
        points: pts,
        style: Style::Markers,
        color: 1,
        label: "located points".into(),
    }
}

fn write(name: &str, fig: &Figure) {
    let path = format!("{}/docs/figures/{name}.svg", env!("CARGO_MANIFEST_DIR"));
    std::fs::write(&path, render_svg(fig).unwrap()).unwrap();
    println!("wrote {path}");
}

fn losses(b: &Branch) -> Vec<&Bifurcation> {
    b.bifurcations.iter().filter(|x| x.resolved).collect()
}

/// The multipliers of `DP^k` at the offsets [`fig9_offsets`] from the located point.
fn fig9(cfg: &ModelConfig, ns: &Bifurcation, k: usize, what: &str, name: &str) {
    let mut s = vec![Series {
        points: (0..=200)
            .map(|i| {
                let t = i as f64 * std::f64::consts::TAU / 200.0;
                (t.cos(), t.sin())
            })
            .collect(),
        style: Style::Dotted,
        color: 3,
        label: "unit circle".into(),
    }];
    let mut st = Vec::new();
    let mut un = Vec::new();
    for d in fig9_offsets() {
        let orb = resolve_at(cfg, ns, ns.param + d, k);
        let pts = orb.multipliers.iter().map(|z| (z.re, z.im));
        if orb.stable() {
            st.extend(pts)
        } else {
            un.extend(pts)
        }
    }
    s.push(Series {
        points: st,
        style: Style::Circles,
        color: 0,
        label: "stable (omega above the point)".into(),
    });
    s.push(Series {
        points: un,
        style: Style::Markers,
        color: 1,
        label: "unstable (below)".into(),
    });
    let mut f = Figure::new(
        format!(
            "Fig. 9 equivalent: multipliers of DP^{k}, {what}, NS at {:.6}",
            ns.param
        ),
        "Re mu",
        "Im mu",
        s,
    );
    f.x_range = Some((-1.3, 1.3));
    f.y_range = Some((-1.3, 1.3));
    write(name, &f);
}

fn all() {
    let cfg = ModelConfig::default();
    // Windows 1 and 4: both analogues are in [6.95, 7.09].
    let o4 = asymmetric_from_rest(&cfg, 7.05, 4, 800, 5);
    let o7 = orbit_from_rest(&cfg, 6.99, 7, 800);
    let b4d = follow(&cfg, &o4.start, 4, 7.05, 6.98, 0.001);
    let b4u = follow(&cfg, &o4.start, 4, 7.05, 7.09, 0.001);
    let b7d = follow(&cfg, &o7.start, 7, 6.99, 6.95, 0.001);
    let b7u = follow(&cfg, &o7.start, 7, 6.99, 7.05, 0.001);
    let mut s = vec![diagram(&cfg, 6.95, 7.09, 141)];
    for (b, c, l, m) in [
        (&b4d, 2, "period 4, 5 impacts", false),
        (&b4u, 2, "", false),
        (&b4d, 4, "its mirror", true),
        (&b4u, 4, "", true),
        (&b7d, 0, "(8, 7) symmetric", false),
        (&b7u, 0, "", false),
    ] {
        let mut v = branch(b, c, l, m);
        if l.is_empty() {
            v.iter_mut().for_each(|x| x.label.clear());
        }
        s.extend(v);
    }
    let all: Vec<&Bifurcation> = [&b4d, &b4u, &b7d, &b7u]
        .iter()
        .flat_map(|b| losses(b))
        .collect();
    s.push(marks(&all));
    let mut f = Figure::new(
        "Windows 1 and 4 (default beam): branches over the brute-force diagram",
        "omega",
        "v (impact velocity, site 1)",
        s,
    );
    f.x_range = Some((6.95, 7.09));
    f.y_range = Some((0.0, 40.0));
    write("bif_window1_window4", &f);

    // Window 3.
    let o5 = asymmetric_from_rest(&cfg, 7.33, 5, 300, 5);
    let b5d = follow(&cfg, &o5.start, 5, 7.33, 7.26, 0.004);
    let b5u = follow(&cfg, &o5.start, 5, 7.33, 7.39, 0.002);
    let mut s = vec![diagram(&cfg, 7.26, 7.39, 131)];
    for (b, c, l, m) in [
        (&b5d, 2, "period 5, 5 impacts", false),
        (&b5u, 2, "", false),
        (&b5d, 4, "its mirror", true),
        (&b5u, 4, "", true),
    ] {
        let mut v = branch(b, c, l, m);
        if l.is_empty() {
            v.iter_mut().for_each(|x| x.label.clear());
        }
        s.extend(v);
    }
    let all: Vec<&Bifurcation> = [&b5d, &b5u].iter().flat_map(|b| losses(b)).collect();
    s.push(marks(&all));
    let mut f = Figure::new(
        "Window 3 (default beam): the period-five orbit over the brute-force diagram",
        "omega",
        "v (impact velocity, site 1)",
        s,
    );
    f.x_range = Some((7.26, 7.39));
    f.y_range = Some((0.0, 40.0));
    write("bif_window3", &f);

    // Fig. 9 equivalent: the multipliers near the Neimark-Sacker points.
    fig9(
        &cfg,
        first_loss(&b7d),
        7,
        "(8, 7) orbit",
        "bif_fig09_multipliers",
    );

    // Window 4 inside the paper's window: the period-six orbit.
    let o6 = asymmetric_from_rest(&cfg, 7.80, 6, 800, 6);
    let b6d = follow(&cfg, &o6.start, 6, 7.80, 7.74, 0.001);
    let b6u = follow(&cfg, &o6.start, 6, 7.80, 7.83, 0.001);
    let mut s = vec![diagram(&cfg, 7.74, 7.83, 91)];
    for (b, c, l, m) in [
        (&b6d, 2, "period 6, 6 impacts", false),
        (&b6u, 2, "", false),
        (&b6d, 4, "its mirror", true),
        (&b6u, 4, "", true),
    ] {
        let mut v = branch(b, c, l, m);
        if l.is_empty() {
            v.iter_mut().for_each(|x| x.label.clear());
        }
        s.extend(v);
    }
    let all: Vec<&Bifurcation> = [&b6d, &b6u].iter().flat_map(|b| losses(b)).collect();
    s.push(marks(&all));
    let mut f = Figure::new(
        "Window 4 (default beam, in the paper's window): the period-six orbit",
        "omega",
        "v (impact velocity, site 1)",
        s,
    );
    f.x_range = Some((7.74, 7.83));
    f.y_range = Some((0.0, 40.0));
    write("bif_window4_period6", &f);
    fig9(
        &cfg,
        first_loss(&b6d),
        6,
        "period-six orbit",
        "bif_fig09_multipliers_period6",
    );

    // Fig. 17 region.
    let o1 = orbit_from_rest(&cfg, 5.8, 1, 2000);
    let b1 = follow(&cfg, &o1.start, 1, 5.8, 5.3, 0.002);
    let last = b1.points.last().unwrap();
    let r1 = follow(&cfg, last.start.as_ref().unwrap(), 1, 5.8, 5.87, 0.001);
    let u1 = follow(&cfg, &o1.start, 1, 5.8, 6.0, 0.002);
    let mut s = vec![diagram(&cfg, 5.35, 6.0, 131)];
    for (b, l) in [(&b1, "symmetric period 1"), (&r1, ""), (&u1, "")] {
        let mut v = branch(b, 2, l, false);
        if l.is_empty() {
            v.iter_mut().for_each(|x| x.label.clear());
        }
        s.extend(v);
    }
    let all: Vec<&Bifurcation> = [&b1]
        .iter()
        .flat_map(|b| losses(b))
        .filter(|x| x.kind == BifurcationKind::CyclicFold)
        .collect();
    s.push(marks(&all));
    let mut f = Figure::new(
        "Fig. 17 region (default beam): the symmetric branch through 5.61",
        "omega",
        "v (impact velocity, site 1)",
        s,
    );
    f.x_range = Some((5.35, 6.0));
    write("bif_fig17", &f);
}
