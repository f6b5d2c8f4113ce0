//! Basins of attraction by brute force (paper Section 6.2.3: "for other situations it is
//! necessary to revert to brute force number crunching"): a grid of initial conditions on a 2-D
//! section, each iterated with the return map until it is captured by one of the known
//! attractors (the foci next to the saddle), in parallel (rayon). A cell not captured within
//! `max_iter` iterates is classified from its last state on Sigma_t by the same classification
//! as the period maps ([`crate::classify`]: period k confirmed by Newton's multipliers,
//! quasi-periodic, chaotic, non-impacting, escape, undecided with a reason), so every attractor
//! the grid meets gets a label and a basin ([`finish`]), and a cell left undecided keeps why.
//!
//! The cells' ends ([`CellEnd`]) are what a part document of a sharded basin holds; [`finish`]
//! turns the ends of the whole grid, in index order, into the labels, the attractor catalogue
//! and the counts, the same for the unsharded run and for a merge of its parts.

use crate::classify::{classify_cell_orbit, Attractor, CellResult, ClassifySettings};
use crate::poincare::{PoincareMap, SectionKind};
use nalgebra::DVector;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Label of a cell that lies off the section (`v <= 0` on Sigma).
pub const OFF_SECTION: i32 = -2;
/// Label of a cell not captured within `max_iter` iterates (or whose map failed).
pub const UNDECIDED: i32 = -1;

/// Settings of a basin computation (defaults in brackets).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BasinSettings {
    /// Window `[u0_min, u0_max, u1_min, u1_max]` in section coordinates: `(phase, v)` on Sigma,
    /// `(x, v)` on Sigma_t.
    pub window: [f64; 4],
    /// Cells per axis (the grid is `grid x grid`; 100).
    pub grid: usize,
    /// Most map iterates per cell (3000: the foci contract by `exp(-zeta T)` = 0.993 per impact at
    /// omega = 4.4, so a spiral from the window's edge needs several hundred).
    pub max_iter: usize,
    /// Capture radius around an attractor, scaled coordinates (see `scale`; the `basin` task
    /// takes a quarter of the smallest distance among the saddle and the foci).
    pub capture: f64,
    /// Consecutive iterates within the capture radius needed for a label (10: more than a turn of
    /// the spiral for rotation angles above 0.6 rad per impact).
    pub confirm: usize,
    /// Scale of each coordinate for the capture distance.
    pub scale: [f64; 2],
    /// The classification of the cells not captured within `max_iter` (its `transient` is
    /// replaced by 0: the cell's `max_iter` iterates were the transient; the defaults of
    /// [`ClassifySettings`] otherwise: 200 recorded iterates, up to 10 x 200 more for a slowly
    /// converging focus, 400 Lyapunov iterates).
    pub classify: ClassifySettings,
}

/// The `format` of a basin document.
pub const BASIN_FORMAT: &str = "vibroimpact-basin";
/// Its layout version (2: a failed cell holds a `failure {kind, message}` instead of a `reason`
/// string).
pub const BASIN_VERSION: u32 = 2;

/// What determines a basin picture's cells (the study hash covers it): the task's values as
/// resolved (window, capture radius, scales) and what the set-up found (saddle, foci).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BasinStudy {
    /// Forcing frequency.
    pub omega: f64,
    /// Section of the picture.
    pub section: SectionKind,
    /// The omega the saddle was continued from, if any.
    pub continue_from: Option<f64>,
    /// Map iterates of the set-up's transient.
    pub transient: usize,
    /// The grid and the capture and classification settings.
    pub settings: BasinSettings,
    /// The saddle, section coordinates.
    pub saddle: [f64; 2],
    /// The foci (the known attractors), section coordinates.
    pub foci: Vec<[f64; 2]>,
    /// The foci's points on Sigma_t `[x_c, v_c]` (to recognise a classified period-1 cell).
    pub foci_t: Vec<[f64; 2]>,
    /// The model.
    pub model: crate::model::ModelConfig,
    /// The plane of the picture in a section of more than two coordinates (a beam); `None` for
    /// a 2-D section (the s.d.o.f.), whose plane is the section itself.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plane: Option<BasinPlane>,
}

/// The plane of a basin picture in a section of any dimension: the cells vary two section
/// coordinates (`axes`: `(phase, v_c)` on Sigma, `(x_c, v_c)` on Sigma_t) and hold every other
/// at its value at the saddle (`through`); a cell is captured by a focus when its iterate comes
/// within the capture radius of the focus in all coordinates (scaled by `scale`), not only in
/// the two plotted ones.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BasinPlane {
    /// The section coordinates of the window's `u0` and `u1`.
    pub axes: [usize; 2],
    /// The coordinates on Sigma_t of `(x_c, v_c)`: the points kept of a classified periodic
    /// orbit and of the foci (`foci_t`).
    pub strobe_axes: [usize; 2],
    /// The point the plane passes through (the saddle), all section coordinates.
    pub through: Vec<f64>,
    /// The foci, all section coordinates.
    pub foci: Vec<Vec<f64>>,
    /// Scale of every section coordinate for the capture distance.
    pub scale: Vec<f64>,
}

impl BasinPlane {
    /// The plane of a 2-D section: the section itself, with `foci` and `scale` as given.
    pub fn flat(foci: &[[f64; 2]], scale: [f64; 2]) -> BasinPlane {
        BasinPlane {
            axes: [0, 1],
            strobe_axes: [0, 1],
            through: vec![0.0, 0.0],
            foci: foci.iter().map(|f| f.to_vec()).collect(),
            scale: scale.to_vec(),
        }
    }

    /// The section point of the cell centre `c`.
    fn point(&self, c: [f64; 2]) -> DVector<f64> {
        let mut u = DVector::from_column_slice(&self.through);
        u[self.axes[0]] = c[0];
        u[self.axes[1]] = c[1];
        u
    }
}

impl BasinStudy {
    /// The plane of the picture ([`BasinStudy::plane`], or the 2-D section itself).
    pub fn plane(&self) -> BasinPlane {
        self.plane
            .clone()
            .unwrap_or_else(|| BasinPlane::flat(&self.foci, self.settings.scale))
    }
}

impl BasinStudy {
    /// FNV-1a (64 bit, hex) of the JSON of (format, version, program, study).
    pub fn hash(&self) -> String {
        let text = serde_json::to_string(&(BASIN_FORMAT, BASIN_VERSION, program(), self))
            .unwrap_or_default();
        crate::sweep::parts::fnv1a_hex(&text)
    }
}

fn program() -> String {
    format!("vibroimpact {}", env!("CARGO_PKG_VERSION"))
}

/// One cell of a basin document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BasinCell {
    /// Row-major index `i * grid + j`.
    pub index: usize,
    /// How it ended.
    pub end: CellEnd,
}

/// A basin document: part `K/N` of a picture (cells `c` with `c mod N = K - 1`), or the whole
/// (1/1); the `--out` file of `basin` and the input and output of `merge`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BasinDoc {
    /// [`BASIN_FORMAT`].
    pub format: String,
    /// [`BASIN_VERSION`].
    pub version: u32,
    /// `vibroimpact <version>`.
    pub program: String,
    /// [`BasinStudy::hash`].
    pub study_hash: String,
    /// The study.
    pub study: BasinStudy,
    /// Which part.
    pub shard: crate::sweep::Shard,
    /// Content hash of `(shard, cells)` ([`crate::sweep::parts::results_hash`]).
    pub results_hash: String,
    /// The part's cells in index order.
    pub cells: Vec<BasinCell>,
}

impl BasinDoc {
    /// The document of part `shard` of `study` holding `cells`.
    pub fn new(study: &BasinStudy, shard: crate::sweep::Shard, cells: Vec<BasinCell>) -> BasinDoc {
        BasinDoc {
            format: BASIN_FORMAT.into(),
            version: BASIN_VERSION,
            program: program(),
            study_hash: study.hash(),
            study: study.clone(),
            shard,
            results_hash: crate::sweep::parts::results_hash(shard, &cells),
            cells,
        }
    }

    /// The picture of a whole document (shard 1/1).
    pub fn finish(&self) -> Basin {
        let ends: Vec<CellEnd> = self.cells.iter().map(|c| c.end.clone()).collect();
        finish(&self.study.settings, &self.study.foci_t, &ends)
    }
}

/// The cells part `shard` holds: `c` with `c mod N = K - 1`.
pub fn part_cells(grid: usize, shard: crate::sweep::Shard) -> Vec<usize> {
    (0..grid * grid).filter(|&c| shard.holds(c)).collect()
}

/// Join the parts of one basin picture (any order) into the whole picture's document, byte
/// for byte the unsharded run's: each a basin document of this version whose hash matches its
/// study and the first's, each part once, none missing, each holding exactly its cells in
/// index order, its `results_hash` matching its cells.
///
/// # Errors
/// `(file, what was expected)`.
pub fn merge(docs: &[(String, BasinDoc)]) -> Result<BasinDoc, (String, String)> {
    use crate::sweep::parts::{check_hash, check_items, results_hash, Parts};
    let Some((name0, first)) = docs.first() else {
        return Err(("(no files)".into(), "one or more basin documents".into()));
    };
    let mut parts = Parts::new("part", name0, first.shard.n);
    for (name, d) in docs {
        let refuse = |e: String| (name.clone(), e);
        let header = crate::sweep::parts::Header {
            format: &d.format,
            version: d.version,
            program: &d.program,
            study_hash: &d.study_hash,
        };
        let study = (d.study.hash(), d.study == first.study);
        parts
            .admit_document(
                name,
                (BASIN_FORMAT, BASIN_VERSION),
                header,
                (&study.0, study.1),
                &first.study_hash,
                d.shard,
            )
            .map_err(|r| refuse(r.into()))?;
        let expect = part_cells(d.study.settings.grid, d.shard);
        let got: Vec<usize> = d.cells.iter().map(|c| c.index).collect();
        check_items("part", "cells", d.shard, &expect, &got).map_err(|r| refuse(r.into()))?;
        check_hash("cells", &d.results_hash, &results_hash(d.shard, &d.cells))
            .map_err(|r| refuse(r.into()))?;
    }
    parts.complete(docs.len())?;
    let mut cells: Vec<BasinCell> = docs
        .iter()
        .flat_map(|(_, d)| d.cells.iter().cloned())
        .collect();
    cells.sort_by_key(|c| c.index);
    Ok(BasinDoc::new(
        &first.study,
        crate::sweep::Shard::WHOLE,
        cells,
    ))
}

/// How one cell ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "end", rename_all = "snake_case", deny_unknown_fields)]
pub enum CellEnd {
    /// Captured by focus `focus` (index into the known attractors) after `iterates` map
    /// iterates.
    Captured {
        /// The focus.
        focus: usize,
        /// Map iterates to capture.
        iterates: usize,
    },
    /// The cell centre lies off the section (`v <= 0` on Sigma).
    OffSection,
    /// Not captured within `max_iter`: the classification from the last state, and for a
    /// periodic attractor the points of its orbit on Sigma_t (`[x_c, v_c]`, `k` of them).
    Classified {
        /// The classification (on Sigma_t).
        result: CellResult,
        /// The periodic orbit's points on Sigma_t, if periodic.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        orbit: Option<Vec<[f64; 2]>>,
    },
    /// The section map failed before `max_iter`.
    Failed {
        /// The error: its class (bad input or numerical) and message.
        failure: crate::stop::Failure,
    },
}

/// One attractor of a basin picture.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BasinAttractor {
    /// Its name: `focus 1`, `focus 2` (the known foci, on the section of the picture), then
    /// `period-3 a`, `period-3 b`, ... (distinct orbits of one period, in the order their first
    /// cell appears), `chaotic`, `quasi_periodic`, `non_impacting`, `escape` (one each: the
    /// classification does not tell two chaotic attractors apart).
    pub label: String,
    /// A point of it on Sigma_t `[x_c, v_c]` (the orbit point of least `x_c`), for a periodic one.
    pub point: Option<[f64; 2]>,
    /// Cells in its basin.
    pub cells: usize,
}

/// A computed basin picture.
#[derive(Debug, Clone, Serialize)]
pub struct Basin {
    /// The window.
    pub window: [f64; 4],
    /// Cells per axis.
    pub grid: usize,
    /// Label per cell, row-major with row `i` at `u1 = u1_min + (i + 1/2) h1` and column `j` at
    /// `u0 = u0_min + (j + 1/2) h0`: the index into `attractors`, [`UNDECIDED`] or
    /// [`OFF_SECTION`].
    pub labels: Vec<i32>,
    /// Every attractor met: the known foci first (also when no cell reaches one), then the
    /// others in the order of their first cell.
    pub attractors: Vec<BasinAttractor>,
    /// Cells per label, indexed as `attractors`, then undecided, then off-section.
    pub counts: Vec<usize>,
    /// Why the undecided cells are undecided: each reason (the classification's, its numbers
    /// cut off at the first `:` or `(`) with its cell count, most frequent first.
    pub undecided: Vec<(String, usize)>,
    /// Mean iterates to capture of the cells captured by a focus.
    pub mean_iterations: f64,
    /// Cells captured by a focus within `max_iter` (the others labelled were classified).
    pub captured: usize,
}

impl Basin {
    /// Centre of cell `(i, j)` (row `i` in `u1`, column `j` in `u0`).
    pub fn center(&self, i: usize, j: usize) -> [f64; 2] {
        center(self.window, self.grid, i, j)
    }

    /// Cells with a 4-neighbour of a different attractor label (both labels `>= 0`): the
    /// numerical basin boundary.
    pub fn boundary_cells(&self) -> Vec<(usize, usize)> {
        let n = self.grid;
        let mut out = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let l = self.labels[i * n + j];
                if l < 0 {
                    continue;
                }
                let nb = [
                    (i.wrapping_sub(1), j),
                    (i + 1, j),
                    (i, j.wrapping_sub(1)),
                    (i, j + 1),
                ];
                if nb.iter().any(|&(a, b)| {
                    a < n && b < n && self.labels[a * n + b] >= 0 && self.labels[a * n + b] != l
                }) {
                    out.push((i, j));
                }
            }
        }
        out
    }
}

/// Distance in scaled coordinates over all coordinates, with coordinate 0 taken modulo `period`
/// when given (for two coordinates `hypot(d0 / s0, d1 / s1)`: `hypot(0, a) = |a|` exactly).
fn sdist(a: &DVector<f64>, b: &[f64], scale: &[f64], period: Option<f64>) -> f64 {
    let mut acc = 0.0f64;
    for (i, (&ai, &bi)) in a.iter().zip(b).enumerate() {
        let mut d = ai - bi;
        if i == 0 {
            if let Some(t) = period {
                d -= (d / t).round() * t;
            }
        }
        acc = acc.hypot(d / scale[i]);
    }
    acc
}

/// The end of every cell in `cells` (indices into the row-major grid), in that order, on a 2-D
/// section map (the s.d.o.f.): [`cell_ends_on`] the section itself, `attractors` being the known
/// foci in the section's coordinates.
pub fn cell_ends(
    map: &PoincareMap,
    omega: f64,
    attractors: &[[f64; 2]],
    s: &BasinSettings,
    cells: &[usize],
) -> Vec<CellEnd> {
    cell_ends_on(map, omega, &BasinPlane::flat(attractors, s.scale), s, cells)
}

/// The end of every cell in `cells` (indices into the row-major grid) of a picture on `plane`,
/// in that order. `map` is cloned once per worker thread; the result does not depend on the
/// thread count.
pub fn cell_ends_on(
    map: &PoincareMap,
    omega: f64,
    plane: &BasinPlane,
    s: &BasinSettings,
    cells: &[usize],
) -> Vec<CellEnd> {
    let n = s.grid;
    let [sx, sv] = plane.strobe_axes;
    let period = (map.kind() == SectionKind::Impact).then(|| map.period());
    let classify = ClassifySettings {
        transient: 0,
        ..s.classify
    };
    cells
        .par_iter()
        .map_init(
            || map.clone(),
            |m, &idx| {
                crate::cancel::point();
                let u = plane.point(center(s.window, n, idx / n, idx % n));
                let Some(mut st) = m.state_from(&u, 1000) else {
                    return CellEnd::OffSection;
                };
                let mut run = 0usize;
                let mut last = UNDECIDED;
                let mut q = DVector::zeros(st.y.len());
                for it in 0..s.max_iter {
                    if let Err(e) = m.iterate(&mut st, 1, false, |_| {}) {
                        return CellEnd::Failed {
                            failure: crate::stop::Failure::of(&e.into()),
                        };
                    }
                    m.coords_into(&st, &mut q);
                    let hit = plane
                        .foci
                        .iter()
                        .position(|a| sdist(&q, a, &plane.scale, period) < s.capture);
                    match hit {
                        Some(k) if k as i32 == last => run += 1,
                        Some(k) => {
                            last = k as i32;
                            run = 1;
                        }
                        None => {
                            last = UNDECIDED;
                            run = 0;
                        }
                    }
                    if run >= s.confirm {
                        return CellEnd::Captured {
                            focus: last as usize,
                            iterates: it + 1,
                        };
                    }
                }
                // Not captured: classify from the last state, moved to the next period start.
                let sys = m.system().clone();
                let mut strobe = match PoincareMap::new(&sys, omega, SectionKind::Stroboscopic) {
                    Ok(p) => p,
                    Err(e) => {
                        return CellEnd::Failed {
                            failure: crate::stop::Failure::of(&e.into()),
                        }
                    }
                };
                if let Err(e) = strobe.to_section(&mut st) {
                    return CellEnd::Failed {
                        failure: crate::stop::Failure::of(&e.into()),
                    };
                }
                let (result, _, orbit) = classify_cell_orbit(&sys, omega, Some(st), &classify);
                CellEnd::Classified {
                    result,
                    orbit: orbit.map(|o| o.iter().map(|p| [p[sx], p[sv]]).collect()),
                }
            },
        )
        .collect()
}

/// Centre of cell `(i, j)` of a `grid x grid` picture of `window`.
fn center(w: [f64; 4], grid: usize, i: usize, j: usize) -> [f64; 2] {
    let h0 = (w[1] - w[0]) / grid as f64;
    let h1 = (w[3] - w[2]) / grid as f64;
    [w[0] + (j as f64 + 0.5) * h0, w[2] + (i as f64 + 0.5) * h1]
}

/// Relative distance on Sigma_t under which two periodic orbits of one period are the same
/// attractor: 1e-6 of `max(1, |p|_inf)`, the classification's closure tolerance
/// ([`ClassifySettings::tol`] default; Newton's fixed points agree to about 1e-9, distinct
/// orbits of the s.d.o.f. differ by O(0.1) in gap units).
pub const SAME_ORBIT: f64 = 1e-6;

/// The picture of the whole grid from the ends of all its cells in index order: labels, the
/// attractor catalogue (the known foci first, `foci_t` being their points on Sigma_t, then every
/// other attractor met, in the order of its first cell), counts and the reasons of the
/// undecided cells. A periodic orbit of period 1 within [`SAME_ORBIT`] of a focus's point is
/// that focus.
pub fn finish(s: &BasinSettings, foci_t: &[[f64; 2]], ends: &[CellEnd]) -> Basin {
    let nf = foci_t.len();
    let mut att: Vec<BasinAttractor> = (0..nf)
        .map(|i| BasinAttractor {
            label: format!("focus {}", i + 1),
            point: Some(foci_t[i]),
            cells: 0,
        })
        .collect();
    // Per catalogue entry: the period (0 for a non-periodic class) and, for a class, its label.
    let mut kinds: Vec<(usize, String)> = (0..nf).map(|_| (1, String::new())).collect();
    let mut reasons = std::collections::BTreeMap::<String, usize>::new();
    let (mut sum, mut captured) = (0.0, 0usize);
    let (mut undecided, mut off) = (0usize, 0usize);
    let same = |a: &[f64; 2], b: &[f64; 2]| {
        let scale = a[0].abs().max(a[1].abs()).max(1.0);
        (a[0] - b[0]).abs().max((a[1] - b[1]).abs()) <= SAME_ORBIT * scale
    };
    let mut labels = Vec::with_capacity(ends.len());
    for e in ends {
        let l: i32 = match e {
            CellEnd::Captured { focus, iterates } => {
                sum += *iterates as f64;
                captured += 1;
                *focus as i32
            }
            CellEnd::OffSection => {
                off += 1;
                OFF_SECTION
            }
            CellEnd::Failed { failure } => {
                undecided += 1;
                *reasons
                    .entry(format!("map failed: {}", short(&failure.message)))
                    .or_default() += 1;
                UNDECIDED
            }
            CellEnd::Classified { result, orbit } => match (&result.attractor, orbit) {
                (Attractor::Periodic { k, .. }, Some(pts)) if !pts.is_empty() => {
                    let p = pts
                        .iter()
                        .copied()
                        .fold(pts[0], |m, q| if q[0] < m[0] { q } else { m });
                    let found = (0..att.len()).find(|&a| {
                        kinds[a].1.is_empty()
                            && kinds[a].0 == *k
                            && att[a].point.is_some_and(|q| {
                                // A focus is one point; an orbit is compared by its least-x point,
                                // or, for a focus (period 1), by any of its points.
                                same(&q, &p) || (a < nf && pts.iter().any(|r| same(&q, r)))
                            })
                    });
                    match found {
                        Some(a) => a as i32,
                        None => {
                            let m = kinds.iter().filter(|x| x.1.is_empty() && x.0 == *k).count()
                                - if *k == 1 { nf } else { 0 };
                            att.push(BasinAttractor {
                                label: format!("period-{k} {}", letter(m)),
                                point: Some(p),
                                cells: 0,
                            });
                            kinds.push((*k, String::new()));
                            (att.len() - 1) as i32
                        }
                    }
                }
                (
                    Attractor::Undecided { reason: text }
                    | Attractor::Failed {
                        failure: crate::stop::Failure { message: text, .. },
                    },
                    _,
                ) => {
                    undecided += 1;
                    *reasons.entry(short(text)).or_default() += 1;
                    UNDECIDED
                }
                (a, _) => {
                    let class = a.label();
                    match kinds.iter().position(|x| x.1 == class) {
                        Some(i) => i as i32,
                        None => {
                            att.push(BasinAttractor {
                                label: class.clone(),
                                point: None,
                                cells: 0,
                            });
                            kinds.push((0, class));
                            (att.len() - 1) as i32
                        }
                    }
                }
            },
        };
        if l >= 0 {
            att[l as usize].cells += 1;
        }
        labels.push(l);
    }
    let mut counts: Vec<usize> = att.iter().map(|a| a.cells).collect();
    counts.extend([undecided, off]);
    let mut undecided: Vec<(String, usize)> = reasons.into_iter().collect();
    undecided.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    Basin {
        window: s.window,
        grid: s.grid,
        labels,
        attractors: att,
        counts,
        undecided,
        mean_iterations: if captured > 0 {
            sum / captured as f64
        } else {
            0.0
        },
        captured,
    }
}

/// `a`, `b`, ..., `z`, `aa`, `ab`, ...: the names of distinct orbits of one period.
fn letter(m: usize) -> String {
    let mut s = String::new();
    let mut m = m + 1;
    while m > 0 {
        m -= 1;
        s.insert(0, (b'a' + (m % 26) as u8) as char);
        m /= 26;
    }
    s
}

/// A reason without its numbers: the text before the first `(`, each number replaced by `x`
/// and a trailing `:` dropped, so that the undecided cells group by cause ("Lyapunov exponent
/// x +- x per period: not resolved", "slowly converging to a stable period-1 orbit").
fn short(reason: &str) -> String {
    let head = reason.split('(').next().unwrap_or(reason);
    let words: Vec<&str> = head
        .split_whitespace()
        .map(|w| {
            let core = w.trim_end_matches([':', ',']);
            if core.parse::<f64>().is_ok() {
                if core.len() < w.len() {
                    "x:"
                } else {
                    "x"
                }
            } else {
                w
            }
        })
        .collect();
    words.join(" ").trim_end_matches(':').to_string()
}

/// Scaled distance of `q` to a curve and (on Sigma) its translates by multiples of T.
pub fn distance_to_stable(
    q: &DVector<f64>,
    curve: &[DVector<f64>],
    scale: &[f64],
    section: SectionKind,
    tp: f64,
) -> f64 {
    if section != SectionKind::Impact {
        return super::distance_to_polyline(q, curve, scale);
    }
    let (lo, hi) = curve
        .iter()
        .filter(|c| c[0].is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |m, c| {
            (m.0.min(c[0]), m.1.max(c[0]))
        });
    if !lo.is_finite() {
        return f64::INFINITY;
    }
    let m0 = ((q[0] - hi) / tp).floor() as i64;
    let m1 = ((q[0] - lo) / tp).ceil() as i64;
    (m0..=m1)
        .map(|m| {
            let mut qq = q.clone();
            qq[0] -= m as f64 * tp;
            super::distance_to_polyline(&qq, curve, scale)
        })
        .fold(f64::INFINITY, f64::min)
}
