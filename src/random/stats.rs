//! Statistics of one long run under a signal load: RMS of every degree of freedom, impact rate
//! and mean work-rate per face with batch-means confidence intervals, impact velocities and
//! peak contact forces.
//!
//! # Estimators
//! - **RMS**: the mean of `x_i^2` over the sample times of the signal (a uniform grid of step
//!   `h`; every sample time ends a piece of the exact integrator, so the state there is exact).
//!   For a stationary response the grid mean is an unbiased estimate of `E x_i^2` at any `h`.
//! - **Work-rate** of face `i` (eq. 8-9, units `k_c X0^2` per unit tau): the work of each piece
//!   in contact, `sum |Delta d^2| / 2` between the turning points of `v_c`, located exactly in
//!   the closed-form series of the piece ([`SignalSeries::roots`]), as in [`crate::wear`];
//!   divided by the time.
//! - **Impact rate**: entries into face `i` per unit tau. **Impact velocity**: `|v_c|` at an
//!   entry. **Peak contact force**: `k_c d_max` of a contact phase (dimensionless force
//!   `F / (m omega0^2 X0)`), `d_max` the largest penetration (at a turning point of `v_c`).
//!
//! # Confidence intervals: batch means
//! After a transient, the run is cut into [`BATCHES`] = 20 batches of equal length `L`; each
//! statistic's batch values `m_b` give the interval `mean +- t m_sd / sqrt(B)`, `t = 2.093` the
//! two-sided 95 % quantile of Student's t with 19 degrees of freedom. The batch means are close
//! to independent when `L` is long against the correlation time of the response,
//! `tau_c = 1 / min_j |Re lambda_j|` (the slowest decay rate of the free state: the response's
//! autocorrelation decays at least that fast once the load's own correlation time, `~ 1 /
//! bandwidth`, is shorter): the envelope of `x^2` decays at `2 / tau_c`, so neighbouring batch
//! means correlate by `rho_1 ~ tau_c / (4 L)`: the default `L = 20 tau_c` leaves 1.3 % (the
//! interval too narrow by `sqrt(1 + 2 rho_1) - 1 = 1.3 %`), the `random` task's shortest batch
//! `5 tau_c` 5 % (docs/random.md, section 3: the derivation and the coverage measured over
//! seeds). The lag-1 correlation of the batch means is reported as the check. The RMS
//! interval is the square root of the `x^2` interval's ends. The work-rate's batch values are
//! skewed (a few batches hold the largest bursts of impacts): its interval is Hall's
//! skewness-corrected one ([`Estimate::of_skewed_batches`]), wider above the mean.

use crate::integrate::exact::ExactIntegrator;
use crate::integrate::signal::SignalSeries;
use crate::integrate::{EventKind, IntegrateError, Integrator, State, Step, Time};
use crate::model::FaceId;
use serde::{Deserialize, Serialize};

/// Number of batches of the batch-means intervals.
pub const BATCHES: usize = 20;
/// Two-sided 95 % quantile of Student's t with `BATCHES - 1 = 19` degrees of freedom.
pub const T_QUANTILE_19: f64 = 2.093;

/// A mean with its 95 % batch-means interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// The mean over the batches.
    pub mean: f64,
    /// Lower end of the 95 % interval.
    pub lo: f64,
    /// Upper end of the 95 % interval.
    pub hi: f64,
    /// Lag-1 correlation of the batch values (near 0 when the batches are long enough).
    pub lag1: f64,
}

impl Estimate {
    /// The estimate of the batch values `b`.
    pub fn of_batches(b: &[f64]) -> Estimate {
        let n = b.len() as f64;
        let mean = b.iter().sum::<f64>() / n;
        let var = b.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
        let half = T_QUANTILE_19 * (var / n).sqrt();
        let num: f64 = b.windows(2).map(|w| (w[0] - mean) * (w[1] - mean)).sum();
        let den: f64 = b.iter().map(|x| (x - mean).powi(2)).sum();
        Estimate {
            mean,
            lo: mean - half,
            hi: mean + half,
            lag1: if den > 0.0 { num / den } else { 0.0 },
        }
    }

    /// The estimate of right-skewed batch values (the work-rate, dominated by the batches that
    /// hold the largest bursts of impacts): the mean of [`Estimate::of_batches`] with Hall's
    /// skewness-corrected 95 % interval (P. Hall, "On the removal of skewness by
    /// transformation", J. R. Statist. Soc. B 54 (1992) 221-228). With `n` batches, `s` their
    /// standard deviation, `G` their adjusted sample skewness (`g_1 sqrt(n (n - 1)) / (n - 2)`)
    /// and `a = G / sqrt(n)`, the studentized mean `T = (mean - mu) / (s / sqrt(n))` is mapped
    /// by `g(T) = ((1 + a T / 3)^3 - 1) / a + a / 6`, close to symmetric, so the interval is
    /// `mean - s / sqrt(n) g^-1(+-t)`, `t` = [`T_QUANTILE_19`]:
    /// `g^-1(y) = 3 ((1 + a (y - a / 6))^(1/3) - 1) / a`. It is wider above the mean than below
    /// it. The symmetric interval of skewed batch values is too low when the run drew few
    /// large batches (its mean and its spread are then small together): measured 91.0 % of
    /// 400 seeds at 5 correlation times a batch against 93.8 % for this one (docs/random.md,
    /// section 3). For a zero spread or a skewness below `1e-12` it is the symmetric interval.
    pub fn of_skewed_batches(b: &[f64]) -> Estimate {
        let base = Estimate::of_batches(b);
        let n = b.len() as f64;
        let m2 = b.iter().map(|x| (x - base.mean).powi(2)).sum::<f64>() / n;
        let m3 = b.iter().map(|x| (x - base.mean).powi(3)).sum::<f64>() / n;
        if b.len() < 3 || !(m2 > 0.0) {
            return base;
        }
        let adjusted = m3 / m2.powf(1.5) * (n * (n - 1.0)).sqrt() / (n - 2.0);
        let a = adjusted / n.sqrt();
        if !(a.abs() >= 1e-12) {
            return base;
        }
        let se = (m2 / (n - 1.0)).sqrt();
        let inverse = |y: f64| 3.0 * ((1.0 + a * (y - a / 6.0)).cbrt() - 1.0) / a;
        Estimate {
            lo: base.mean - se * inverse(T_QUANTILE_19),
            hi: base.mean - se * inverse(-T_QUANTILE_19),
            ..base
        }
    }

    /// The square root of an estimate of a mean square (ends clamped at 0).
    pub fn sqrt(self) -> Estimate {
        Estimate {
            mean: self.mean.max(0.0).sqrt(),
            lo: self.lo.max(0.0).sqrt(),
            hi: self.hi.max(0.0).sqrt(),
            lag1: self.lag1,
        }
    }

    /// Half-width of the interval over the mean (infinite for a zero mean).
    pub fn relative_half_width(&self) -> f64 {
        0.5 * (self.hi - self.lo) / self.mean.abs()
    }
}

/// A histogram of equal bins on `[0, max]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    /// Bin edges (`bins + 1`).
    pub edges: Vec<f64>,
    /// Counts per bin.
    pub counts: Vec<u64>,
}

impl Histogram {
    /// `bins` equal bins from 0 to the largest value (one empty bin for no values).
    pub fn of(values: &[f64], bins: usize) -> Histogram {
        let bins = bins.max(1);
        let max = values.iter().copied().fold(0.0, f64::max);
        let top = if max > 0.0 { max } else { 1.0 };
        let edges = (0..=bins).map(|i| top * i as f64 / bins as f64).collect();
        let mut counts = vec![0; bins];
        for v in values {
            let i = ((v / top) * bins as f64) as usize;
            counts[i.min(bins - 1)] += 1;
        }
        Histogram { edges, counts }
    }
}

/// Per face (for the paper's rod site 1 at `+x1`, site 2 at `-x2`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaceStats {
    /// Which face (the paper's site number on the paper's rod).
    #[serde(flatten)]
    pub tag: crate::model::FaceTag,
    /// Impacts (entries) over the measured time.
    pub impacts: u64,
    /// Impact rate, entries per unit tau.
    pub impact_rate: Estimate,
    /// Mean work-rate `<w>` (units `k_c X0^2` per unit tau, eq. 9), with the skewness-corrected
    /// interval of [`Estimate::of_skewed_batches`].
    pub work_rate: Estimate,
    /// Impact velocities `|v_c|` at entry.
    #[serde(skip)]
    pub impact_velocities: Vec<f64>,
    /// Peak contact forces `k_c d_max` of the phases completed.
    #[serde(skip)]
    pub peak_forces: Vec<f64>,
}

/// The statistics of one long run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LongRun {
    /// Correlation time `tau_c = 1 / min |Re lambda|` of the free state.
    pub correlation_time: f64,
    /// Discarded transient (tau).
    pub transient: f64,
    /// Batch length `L` (tau).
    pub batch_length: f64,
    /// Number of batches.
    pub batches: usize,
    /// RMS of each degree of freedom's displacement (dimensionless, units X0).
    pub rms: Vec<Estimate>,
    /// Every face of the model (site 1 then site 2 for the paper's rod).
    pub faces: Vec<FaceStats>,
    /// Samples in the RMS means.
    pub samples: u64,
    /// The recorded degree of freedom's displacement at the sample times, one vector per batch
    /// ([`long_run_recording`]; empty for [`long_run`]).
    #[serde(skip)]
    pub trace: Vec<Vec<f64>>,
    /// The sums of every batch, in order.
    #[serde(skip)]
    pub batch_sums: Vec<BatchSums>,
}

/// The slowest decay time `1 / min |Re lambda|` of the state at rest of `integ` (free flight,
/// or the preloaded faces engaged).
///
/// # Errors
/// [`IntegrateError::Model`] if that state's eigendecomposition fails.
pub fn correlation_time(integ: &mut ExactIntegrator) -> Result<f64, IntegrateError> {
    let rest = State::at_rest(integ.system()).faces;
    let tab = integ.table(rest)?;
    let slow = tab
        .lambda
        .iter()
        .map(|l| -l.re)
        .fold(f64::INFINITY, f64::min);
    Ok(1.0 / slow)
}

/// The sums of one batch (the raw material of every estimate of [`LongRun`]).
#[derive(Debug, Default, Clone, PartialEq)]
pub struct BatchSums {
    /// Per degree of freedom: the sum of `x_i^2` over the batch's sample times.
    pub sq: Vec<f64>,
    /// Sample times in the batch.
    pub count: u64,
    /// Per face of the model: the work (units `k_c X0^2`).
    pub work: Vec<f64>,
    /// Per face of the model: the impacts.
    pub impacts: Vec<u64>,
}

/// Run `integ` (carrying a signal load) from `start` through `transient` and then `batches`
/// batches of length `batch`, and collect the statistics (module docs).
///
/// # Errors
/// As [`Integrator::step`].
pub fn long_run(
    integ: &mut ExactIntegrator,
    start: State,
    transient: f64,
    batch: f64,
    batches: usize,
) -> Result<LongRun, IntegrateError> {
    long_run_recording(integ, start, transient, batch, batches, None)
}

/// The series of the piece starting at `st` of its engaged faces, each with its index in
/// `faces` and its threshold: one modal start for all of them ([`SignalSeries::of_sites`]).
fn engaged_series(
    integ: &mut ExactIntegrator,
    st: &State,
    faces: &[FaceId],
) -> Result<Vec<(usize, f64, SignalSeries)>, IntegrateError> {
    let engaged: Vec<(usize, FaceId)> = st
        .faces
        .faces()
        .filter_map(|f| faces.iter().position(|&g| g == f).map(|i| (i, f)))
        .collect();
    if engaged.is_empty() {
        return Ok(Vec::new());
    }
    let sites: Vec<usize> = engaged.iter().map(|(_, f)| f.site).collect();
    let Some(series) = SignalSeries::of_sites(integ, st, &sites)? else {
        return Ok(Vec::new());
    };
    let sys = integ.system();
    Ok(engaged
        .iter()
        .zip(series)
        .map(|((i, f), ser)| (*i, sys.threshold(*f), ser))
        .collect())
}

/// [`long_run`], also recording the displacement of degree of freedom `record` at every
/// sample time of the measured batches ([`LongRun::trace`], for the displacement PSD), and
/// reporting the fraction of batches done to [`crate::files::progress::report`] (a no-op
/// unless a progress bar over a fraction is live).
///
/// # Errors
/// As [`Integrator::step`].
pub fn long_run_recording(
    integ: &mut ExactIntegrator,
    start: State,
    transient: f64,
    batch: f64,
    batches: usize,
    record: Option<usize>,
) -> Result<LongRun, IntegrateError> {
    let sys = integ.system().clone();
    let t = integ.period();
    let n = sys.ndof();
    let faces: Vec<FaceId> = sys.faces().collect();
    let nf = faces.len();
    let slot = |f: FaceId| faces.iter().position(|&g| g == f);
    let tau_c = correlation_time(integ)?;
    let mut st = start;
    let t0 = st.time.add(transient, t);
    crate::integrate::run_until(integ, &mut st, t0, |_, _| {})?;
    let mut per_batch: Vec<BatchSums> = Vec::with_capacity(batches);
    let mut vel: Vec<Vec<f64>> = vec![Vec::new(); nf];
    let mut peak: Vec<Vec<f64>> = vec![Vec::new(); nf];
    // Per face: largest penetration of the contact phase in progress (None before its entry).
    let mut dmax: Vec<Option<f64>> = vec![None; nf];
    let tau0 = t0.tau(t);
    let mut trace: Vec<Vec<f64>> = Vec::new();
    for b in 0..batches {
        let mut rec: Vec<f64> = Vec::new();
        let end = Time::ZERO.add(tau0 + batch * (b + 1) as f64, t);
        let mut acc = BatchSums {
            sq: vec![0.0; n],
            count: 0,
            work: vec![0.0; nf],
            impacts: vec![0; nf],
        };
        loop {
            let pieces = engaged_series(integ, &st, &faces)?;
            let before = st.time;
            let step = integ.step(&mut st, end)?;
            for (i, thr, series) in pieces {
                let u_end = before.until(st.time, t);
                let pen = |u: f64| (series.derivative(u, 0) - thr).abs();
                let (mut w, mut prev) = (0.0, pen(0.0));
                let mut top = prev;
                for r in series.roots(1, u_end) {
                    let d = pen(r);
                    w += 0.5 * (d * d - prev * prev).abs();
                    top = top.max(d);
                    prev = d;
                }
                // The face's own release ends the piece on its threshold.
                let released = matches!(step, Step::Contact(_))
                    && integ.events().iter().any(|e| slot(e.face) == Some(i));
                let d = if released { 0.0 } else { pen(u_end) };
                w += 0.5 * (d * d - prev * prev).abs();
                acc.work[i] += w;
                dmax[i] = dmax[i].map(|m| m.max(top.max(d)));
            }
            match step {
                Step::Reached => break,
                Step::Internal => {
                    for i in 0..n {
                        acc.sq[i] += st.y[i] * st.y[i];
                    }
                    acc.count += 1;
                    if let Some(d) = record {
                        rec.push(st.y[d]);
                    }
                }
                Step::Contact(_) => {
                    for e in integ.events() {
                        let Some(i) = slot(e.face) else { continue };
                        match e.kind {
                            EventKind::Enter => {
                                acc.impacts[i] += 1;
                                vel[i].push(e.v.abs());
                                dmax[i] = Some(0.0);
                            }
                            EventKind::Leave => {
                                if let Some(m) = dmax[i].take() {
                                    let k = sys.face(e.face).map_or(0.0, |f| f.stiffness);
                                    peak[i].push(k * m);
                                }
                            }
                        }
                    }
                }
            }
        }
        per_batch.push(acc);
        if record.is_some() {
            trace.push(rec);
        }
        crate::files::progress::report((b + 1) as f64 / batches as f64);
    }
    let est = |f: &dyn Fn(&BatchSums) -> f64| {
        Estimate::of_batches(&per_batch.iter().map(f).collect::<Vec<_>>())
    };
    let rms = (0..n)
        .map(|i| est(&|a: &BatchSums| a.sq[i] / a.count.max(1) as f64).sqrt())
        .collect();
    let paper = sys.paper_form();
    let face = |i: usize, vel: Vec<f64>, peak: Vec<f64>| FaceStats {
        tag: crate::model::FaceTag::new(paper, faces[i]),
        impacts: per_batch.iter().map(|a| a.impacts[i]).sum(),
        impact_rate: est(&|a: &BatchSums| a.impacts[i] as f64 / batch),
        work_rate: Estimate::of_skewed_batches(
            &per_batch
                .iter()
                .map(|a| a.work[i] / batch)
                .collect::<Vec<_>>(),
        ),
        impact_velocities: vel,
        peak_forces: peak,
    };
    let face_stats = vel
        .into_iter()
        .zip(peak)
        .enumerate()
        .map(|(i, (v, p))| face(i, v, p))
        .collect();
    Ok(LongRun {
        correlation_time: tau_c,
        transient,
        batch_length: batch,
        batches,
        rms,
        faces: face_stats,
        samples: per_batch.iter().map(|a| a.count).sum(),
        trace,
        batch_sums: per_batch,
    })
}
