//! Thread CPU time (`clock_gettime(CLOCK_THREAD_CPUTIME_ID)`, Linux) for the paired timings of
//! the benches: on a machine shared with other jobs the wall time of a run includes the time the
//! thread waited for a core, its CPU time does not (cache sharing still shows).

#[repr(C)]
struct Timespec {
    tv_sec: i64,
    tv_nsec: i64,
}

extern "C" {
    fn clock_gettime(clk: i32, tp: *mut Timespec) -> i32;
}

/// `CLOCK_THREAD_CPUTIME_ID` of Linux.
const CLOCK_THREAD_CPUTIME_ID: i32 = 3;

/// CPU time of the calling thread, in seconds.
pub fn thread_cpu_s() -> f64 {
    let mut t = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid, writable timespec; the clock id is a Linux constant.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

/// Paired timing of `variants` (each a closure doing one unit of work): `rounds` rounds, each
/// running every variant once in turn (the order rotated per round), timed in thread CPU time.
/// Returns per variant (minimum, median) over the rounds, and per variant the median over the
/// rounds of its time divided by variant 0's time in the same round.
pub fn paired(rounds: usize, variants: &mut [&mut dyn FnMut()]) -> Vec<(f64, f64, f64)> {
    let nv = variants.len();
    let mut t = vec![Vec::with_capacity(rounds); nv];
    for r in 0..rounds {
        for k in 0..nv {
            let i = (k + r) % nv;
            let t0 = thread_cpu_s();
            (variants[i])();
            t[i].push(thread_cpu_s() - t0);
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    (0..nv)
        .map(|i| {
            let mut ratio: Vec<f64> = (0..rounds).map(|r| t[i][r] / t[0][r]).collect();
            let mut ti = t[i].clone();
            let min = ti.iter().copied().fold(f64::INFINITY, f64::min);
            (min, median(&mut ti), median(&mut ratio))
        })
        .collect()
}
