//! The second stage of the fingerprint: the periodic windows of Fig. 2b, the period-three pair
//! at omega = 7.3 and the period-seven orbit of the fourth window (Section 6.1), read off a
//! brute-force sweep (the caller runs it: `scene::calibrate` with `scene::diagram::run_diagram`,
//! the task around `crate::sweep`, in follow mode, the way the paper's diagram is made).
//!
//! | item | paper | computed as | mark |
//! |---|---|---|---|
//! | each window of Fig. 2b | [6.68, 6.84], [7.258, 7.342], [7.65, 7.95] | our window (a run of periodic sweep values, [`windows`]) with the largest overlap | reproduced if the Jaccard index (overlap / union) >= 0.5; close if > 0 or the nearest window's centre within 0.1 (the 1 % of omega of the first stage) |
//! | period three at 7.3 | asymmetric, 3 impacts on Sigma (mirror 4) per 3 forcing periods | the periodicity of the sweep value nearest to 7.3 | reproduced if 3 forcing periods with 3 or 4 impacts; close if periodic |
//! | period seven in [7.65, 7.95] | 8 impacts per 7 forcing periods | any sweep value in [7.65, 7.95] with that periodicity | reproduced if found; close if any periodic value there |
//! | lower edge of that window (the Neimark-Sacker point as omega decreases) | 7.72125 | the lower end of our window with the period-seven orbit | reported only |

use serde::Serialize;

/// The paper's windows of Fig. 2b (Section 6.1), dimensionless omega.
pub const PAPER_WINDOWS: [(f64, f64); 3] = [(6.68, 6.84), (7.258, 7.342), (7.65, 7.95)];

/// One sweep value reduced to what the windows need: omega and the detected periodicity
/// `(impacts on Sigma per cycle, forcing periods per cycle)`, `None` if not periodic.
pub type SweepValue = (f64, Option<(usize, u64)>);

/// A run of consecutive periodic sweep values.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Window {
    /// First omega of the run.
    pub from: f64,
    /// Last omega of the run.
    pub to: f64,
    /// The distinct periodicities met in the run, in sweep order.
    pub periods: Vec<(usize, u64)>,
}

/// How an item compares with the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mark {
    /// Within the stated tolerance.
    Reproduced,
    /// Same structure, number off.
    Close,
    /// Absent or different.
    NotReproduced,
}

/// One paper window and the best of ours.
#[derive(Debug, Clone, Serialize)]
pub struct WindowMatch {
    /// The paper's window.
    pub paper: (f64, f64),
    /// Our window with the largest overlap (or the nearest centre if none overlaps).
    pub ours: Option<Window>,
    /// Overlap / union of the two intervals.
    pub jaccard: f64,
    /// The mark (see the module table).
    pub mark: Mark,
}

/// The second-stage fingerprint of one configuration.
#[derive(Debug, Clone, Serialize)]
pub struct SecondStage {
    /// Every periodic window of the sweep inside [6.52, 8.0] (above the first stage's fold).
    pub windows: Vec<Window>,
    /// The paper's three windows matched.
    pub matches: Vec<WindowMatch>,
    /// Periodicity at the sweep value nearest to 7.3.
    pub at_7_3: Option<(usize, u64)>,
    /// Mark of the period-three item.
    pub period_three: Mark,
    /// Omega of a period-seven orbit with 8 impacts in [7.65, 7.95], if one was met.
    pub period_seven_at: Option<f64>,
    /// Mark of the period-seven item.
    pub period_seven: Mark,
    /// Lower end of our window holding the period-seven orbit (paper's Neimark-Sacker 7.72125).
    pub period_seven_lower_edge: Option<f64>,
}

/// Runs of periodic values with omega in `[lo, hi]` (sweep order kept). A single
/// non-periodic value between two periodic ones does not end a run: inside a window the period
/// detector misses isolated values whose transient has not settled in the 800 iterates (seen on
/// the default beam at 7.31-7.37, every third or fourth value).
pub fn windows(values: &[SweepValue], lo: f64, hi: f64) -> Vec<Window> {
    let mut out: Vec<Window> = Vec::new();
    let mut last: Option<usize> = None;
    for (i, &(w, p)) in values.iter().enumerate() {
        let Some(per) = p.filter(|_| (lo..=hi).contains(&w)) else {
            continue;
        };
        match (last, out.last_mut()) {
            (Some(j), Some(win)) if i <= j + 2 => {
                win.to = w;
                if !win.periods.contains(&per) {
                    win.periods.push(per);
                }
            }
            _ => out.push(Window {
                from: w,
                to: w,
                periods: vec![per],
            }),
        }
        last = Some(i);
    }
    out
}

fn jaccard(a: (f64, f64), b: (f64, f64)) -> f64 {
    let (a0, a1) = (a.0.min(a.1), a.0.max(a.1));
    let (b0, b1) = (b.0.min(b.1), b.0.max(b.1));
    let overlap = (a1.min(b1) - a0.max(b0)).max(0.0);
    let union = a1.max(b1) - a0.min(b0);
    if union > 0.0 {
        overlap / union
    } else {
        0.0
    }
}

/// Evaluate the second stage on a sweep (omega ascending or descending).
pub fn second_stage(values: &[SweepValue]) -> SecondStage {
    let ws = windows(values, 6.52, 8.0);
    let centre = |w: (f64, f64)| 0.5 * (w.0 + w.1);
    let matches = PAPER_WINDOWS
        .iter()
        .map(|&paper| {
            let best = ws
                .iter()
                .map(|w| (jaccard(paper, (w.from, w.to)), w))
                .max_by(|a, b| {
                    a.0.total_cmp(&b.0).then_with(|| {
                        // Among non-overlapping windows, the nearest centre wins.
                        let da = (centre((a.1.from, a.1.to)) - centre(paper)).abs();
                        let db = (centre((b.1.from, b.1.to)) - centre(paper)).abs();
                        db.total_cmp(&da)
                    })
                });
            let (jaccard, ours) = match best {
                Some((j, w)) => (j, Some(w.clone())),
                None => (0.0, None),
            };
            let near = ours
                .as_ref()
                .is_some_and(|w| (centre((w.from, w.to)) - centre(paper)).abs() <= 0.1);
            let mark = if jaccard >= 0.5 {
                Mark::Reproduced
            } else if jaccard > 0.0 || near {
                Mark::Close
            } else {
                Mark::NotReproduced
            };
            WindowMatch {
                paper,
                ours,
                jaccard,
                mark,
            }
        })
        .collect();
    let at_7_3 = values
        .iter()
        .min_by(|a, b| (a.0 - 7.3).abs().total_cmp(&(b.0 - 7.3).abs()))
        .and_then(|v| v.1);
    let period_three = match at_7_3 {
        Some((3 | 4, 3)) => Mark::Reproduced,
        Some(_) => Mark::Close,
        None => Mark::NotReproduced,
    };
    let in_fourth = |w: f64| (7.65..=7.95).contains(&w);
    let period_seven_at = values
        .iter()
        .find(|v| in_fourth(v.0) && v.1 == Some((8, 7)))
        .map(|v| v.0);
    let period_seven = if period_seven_at.is_some() {
        Mark::Reproduced
    } else if values.iter().any(|v| in_fourth(v.0) && v.1.is_some()) {
        Mark::Close
    } else {
        Mark::NotReproduced
    };
    let period_seven_lower_edge = period_seven_at.and_then(|w7| {
        ws.iter()
            .find(|w| w.from.min(w.to) <= w7 && w7 <= w.from.max(w.to))
            .map(|w| w.from.min(w.to))
    });
    SecondStage {
        windows: ws,
        matches,
        at_7_3,
        period_three,
        period_seven_at,
        period_seven,
        period_seven_lower_edge,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_and_marks_of_a_synthetic_sweep() {
        // Periodic on [6.70, 6.80] (period 1) but for one missed value at 6.75 (bridged),
        // [7.30, 7.32] (3 impacts / 3 periods), and a period-seven orbit with 8 impacts at 7.80
        // alone.
        let v: Vec<SweepValue> = (0..=300)
            .map(|i| {
                let w = 6.5 + i as f64 * 0.005;
                let p = if (w - 6.75).abs() < 1e-9 {
                    None
                } else if (6.70 - 1e-9..=6.80 + 1e-9).contains(&w) {
                    Some((1, 1))
                } else if (7.30 - 1e-9..=7.32 + 1e-9).contains(&w) {
                    Some((3, 3))
                } else if (w - 7.80).abs() < 1e-9 {
                    Some((8, 7))
                } else {
                    None
                };
                (w, p)
            })
            .collect();
        let s = second_stage(&v);
        assert_eq!(s.windows.len(), 3);
        assert!((s.windows[0].from - 6.70).abs() < 1e-9 && (s.windows[0].to - 6.80).abs() < 1e-9);
        // [6.70, 6.80] in [6.68, 6.84]: 0.10 / 0.16.
        assert!((s.matches[0].jaccard - 0.625).abs() < 1e-9);
        assert_eq!(s.matches[0].mark, Mark::Reproduced);
        // [7.30, 7.32] in [7.258, 7.342]: 0.02 / 0.084 -> close.
        assert_eq!(s.matches[1].mark, Mark::Close);
        assert_eq!(s.period_three, Mark::Reproduced);
        assert_eq!(s.period_seven, Mark::Reproduced);
        assert_eq!(s.period_seven_lower_edge, Some(s.windows[2].from));
        // A single point 7.80 in [7.65, 7.95]: 0 / 0.30, but centre 7.80 is within 0.1.
        assert_eq!(s.matches[2].mark, Mark::Close);
    }
}
