//! The Rust side of the overhead benchmark (`python/bench/orbit_overhead.py`): `N` orbit solves
//! of the default beam at omega = `FROM + k * STEP` (k = 0..N) through the one runner
//! `scene::run`, each report's `--json` document made, as the Python module does per call.
//! Prints the elapsed wall time in seconds.
//!
//! Usage: `orbit-bench N FROM STEP`.

use std::time::Instant;
use vibroimpact::model::ModelConfig;
use vibroimpact::scene::{self, RunOptions, Task};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [n, from, step] = args.as_slice() else {
        return Err("usage: orbit-bench N FROM STEP".into());
    };
    let (n, from, step): (usize, f64, f64) = (n.parse()?, from.parse()?, step.parse()?);
    let cfg = ModelConfig::default();
    let opts = RunOptions {
        quiet: true,
        json: true,
    };
    let start = Instant::now();
    let mut bytes = 0;
    for k in 0..n {
        let omega = from + k as f64 * step;
        let task: Task = serde_json::from_str(&format!(r#"{{"kind":"orbit","omega":{omega}}}"#))?;
        let run = scene::run(&cfg, &task, opts)?;
        bytes += run.report.json()?.len();
    }
    let secs = start.elapsed().as_secs_f64();
    println!("{secs:.6} s for {n} orbit solves ({bytes} bytes of JSON)");
    Ok(())
}
