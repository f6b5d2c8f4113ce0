//! The memory bound of every task of the command line: what a task's memory grows with, the
//! largest values its options allow, and the bound they give. Each subcommand's `--help` ends
//! with a "Memory: ..." paragraph built here ([`TaskMemory::help`]) from the constants, so no
//! figure is typed twice; docs/bad-input.md ("Memory of every task") has the table and the
//! measured figures.
//!
//! A task's bound ([`TaskMemory::bound`]) is the sum of
//! - the exact integrator's contact-state tables: [`TASK_TABLES_MIB`] split among the
//!   integrators alive at once, at least [`STATE_TABLES_BYTES`] each
//!   ([`tables_mib_per_integrator`]; one per worker thread, the command line runs at most
//!   [`MAX_WORKERS`]), taken at the worker count that gives the most,
//! - the process-wide eigendecomposition cache, a quarter of one integrator's tables and at
//!   least [`EIGEN_CACHE_BYTES`] ([`eigen_cache_for`]), when the task integrates,
//! - the model and a task's small records, [`MODEL_BYTES`],
//! - the task's own storage at its option maxima: a count cap times the bytes one item takes at
//!   most (the `*_ITEM_BYTES` constants: an item's fields, its text in the JSON, CSV and SVG
//!   outputs, which are held until they are committed together, and the growth slack of the
//!   vectors holding them; each checked with `/usr/bin/time -v` at a cheap-to-reach count,
//!   docs/bad-input.md).

use crate::simulation::{eigen_cache_for, EIGEN_CACHE_BYTES, STATE_TABLES_BYTES};

/// The contact-state tables the command line lets one task's exact integrators hold in all, in
/// MiB (2048: 2 GiB), split among the integrators the task runs at once
/// ([`tables_mib_per_integrator`]) unless `VIBROIMPACT_TABLE_MIB` sets one integrator's bound.
/// A task of one integrator (`simulate`, `lyapunov`, `psd`, `random`) may hold 2 GiB: the full
/// 80-element rod with 8 two-sided sites enters ~350 contact states over 2000 periods, 618 MB of
/// tables, which the library's default of 256 MiB drops and rebuilds ~23x slower (249 s against
/// 11 s, docs/performance.md). The Python module sets the same share before each task
/// ([`task_tables_mib`]); an integrator a Rust caller builds itself keeps the library's
/// default, [`STATE_TABLES_BYTES`] (the library does not know how many its caller runs).
pub const TASK_TABLES_MIB: usize = 2 << 10;

/// One integrator's table bound in MiB when a task runs `integrators` at once:
/// [`TASK_TABLES_MIB`] split evenly, at least [`STATE_TABLES_BYTES`] (256 MiB) each, so a task
/// of 16 workers keeps the bound it had; 2048 MiB for one, 1024 for two, 256 from 8 on.
pub fn tables_mib_per_integrator(integrators: usize) -> usize {
    (TASK_TABLES_MIB / integrators.max(1)).max(STATE_TABLES_BYTES >> 20)
}

/// The table bound in MiB one integrator of `task` takes when the task runs on a pool of
/// `workers` threads: its share of [`TASK_TABLES_MIB`] ([`integrators_at_once`],
/// [`tables_mib_per_integrator`]). The command line sets it before each task unless
/// `VIBROIMPACT_TABLE_MIB` is set, and so does the Python module unless `set_table_memory` was
/// called (`crate::integrate::exact::set_default_table_mib`).
pub fn task_tables_mib(task: &super::Task, workers: usize) -> usize {
    tables_mib_per_integrator(integrators_at_once(task.name(), workers, task.threads()))
}

/// The worker threads of this process's rayon pool (starting it when it has not started):
/// what a library caller's parallel tasks run on, for [`task_tables_mib`].
pub fn pool_workers() -> usize {
    rayon::current_num_threads()
}

/// The integrators the command line's task `name` (one of [`TASKS`]) runs at once on a pool of
/// `workers` threads (`RAYON_NUM_THREADS`, clamped to [`MAX_WORKERS`]), `threads` its
/// `--threads` when given (`diagram`, `map`: their own pool of that many): one for a task of
/// one integrator, Monte Carlo's samples at once at most
/// [`crate::random::study::MAX_SAMPLE_WORKERS`], the pool's threads otherwise.
pub fn integrators_at_once(name: &str, workers: usize, threads: Option<usize>) -> usize {
    let pool = threads.unwrap_or(workers).clamp(1, MAX_WORKERS);
    match task(name).map(|t| t.integrators) {
        Some(1) => 1,
        _ if name == "montecarlo" => pool.min(crate::random::study::MAX_SAMPLE_WORKERS),
        _ => pool,
    }
}

/// The most worker threads of the command line (16): its rayon pool has
/// `min(RAYON_NUM_THREADS or the cores, MAX_WORKERS)` threads and `diagram`/`map --threads` is
/// at most this. Each worker builds its own integrator, so each may hold
/// [`tables_mib_per_integrator`] of tables: 16 workers 256 MiB each, 4 GiB.
pub const MAX_WORKERS: usize = 16;

/// The allowed range of `--threads` (diagram, map), with why.
pub fn threads_allowed() -> String {
    format!(
        "an integer in 1..={MAX_WORKERS} (each worker holds its integrator's tables, {} split among them, at least {} each)",
        size((TASK_TABLES_MIB as u64) << 20),
        size(STATE_TABLES_BYTES as u64)
    )
}

/// The model, a task's small records and the allocator's slack, at most (128 MiB): the dense
/// matrices of the largest beam (256 elements, `2n = 1028` state rows: 8.5 MB a matrix, a few
/// at once), a census's 4096 starts (8 KB each), an orbit's Jacobian and multipliers; a
/// 64-element beam with 16 two-sided sites was measured 70 MiB resident beyond its tables and
/// the cache (docs/bad-input.md).
pub const MODEL_BYTES: usize = 128 << 20;

/// A kept contact switch of `simulate --json` (384 bytes): the record (80 bytes, 160 with the
/// vector's doubling), its JSON (at most ~100 bytes, 200 with the text's doubling) and its
/// section velocity.
pub const EVENT_ITEM_BYTES: usize = 384;

/// A kept point of `diagram` (and of a merged diagram) at most (512 bytes): its value and
/// stroboscopic displacement (16 bytes), its text in the document, the CSV and the figure
/// (154 bytes of files; 325 bytes a point resident in all (KiB of `/usr/bin/time`), measured at 1e6 points,
/// docs/bad-input.md), with the vectors' growth slack.
pub const DIAGRAM_ITEM_BYTES: usize = 512;

/// A `trajectory` sample at most (512 bytes): tau, x, v and the four energies (56 bytes), the
/// sample's CSV row (about 128 bytes, held twice while it is committed) and figure text (381
/// bytes a sample resident in all, measured at 2.06e6 samples with `--csv --svg`,
/// docs/bad-input.md), with the vectors' growth slack.
pub const TRAJECTORY_ITEM_BYTES: usize = 512;

/// A `psd` sample at most (64 bytes): the signal, the window, the FFT's complex buffer at the
/// next power of two and the CSV row of its bin (52 bytes a sample measured at the cap,
/// docs/bad-input.md).
pub const PSD_ITEM_BYTES: usize = 64;

/// A step of a `wear` path at most (2 KiB): the gaps, work-rates and impact counts of at most
/// 32 faces (16 two-sided sites) and their CSV row.
pub const WEAR_ITEM_BYTES: usize = 2 << 10;

/// A point of a continued branch or curve at most (32 KiB): its state and Floquet multipliers
/// at the largest beam (1028 complex numbers) and its CSV row.
pub const BRANCH_ITEM_BYTES: usize = 32 << 10;

/// A cell of `map` at most (1 KiB): its class, period, the values of its attractor and its text
/// in the document, CSV and figure.
pub const MAP_ITEM_BYTES: usize = 1 << 10;

/// A cell of `basin` at most (64 bytes): its label and iterate count (8 bytes), its text in the
/// document and its pixel in the figure.
pub const BASIN_ITEM_BYTES: usize = 64;

/// A Monte Carlo sample's record at most (2 KiB): at most 100 varied values and the work-rate,
/// impact rate and lifetime of at most 32 faces, with their text in the document.
pub const MONTECARLO_ITEM_BYTES: usize = 2 << 10;

/// A `calibrate` candidate's result at most (16 KiB): its model values, fingerprint and the
/// distances of its windows.
pub const CANDIDATE_ITEM_BYTES: usize = 16 << 10;

/// A point of a half-manifold at most (1 KiB): its section coordinates and the state it stands
/// for at the largest beam (reduced), with its CSV row.
pub const MANIFOLD_ITEM_BYTES: usize = 1 << 10;

/// The input documents of one `merge`, in all (1 GiB; each at most
/// [`crate::files::DOCUMENT_MAX_BYTES`]): they are all read before the merge.
pub const MERGE_INPUT_BYTES: u64 = 1 << 30;

/// How many times its input text a merge holds at most (4): the texts, the parsed documents,
/// the merged document and its text (and CSV, figure, of the same order).
pub const MERGE_FACTOR: usize = 4;

/// One term of a task's storage: what it is, its count cap, the bytes an item takes at most.
#[derive(Debug, Clone)]
pub struct Storage {
    /// What is stored, with the option that bounds it (`"kept points (steps * keep <= 1e7)"`).
    pub what: String,
    /// The most items the options allow.
    pub count: u64,
    /// The bytes one item takes at most.
    pub item_bytes: usize,
}

impl Storage {
    /// The term's bytes, `count * item_bytes`.
    pub fn bytes(&self) -> u64 {
        self.count.saturating_mul(self.item_bytes as u64)
    }
}

/// The memory of one task: what it grows with, the integrators alive at once, its storage.
#[derive(Debug, Clone)]
pub struct TaskMemory {
    /// The subcommand.
    pub task: &'static str,
    /// What the memory grows with, the options and their largest allowed values.
    pub grows_with: String,
    /// Integrators alive at once (worker threads), each with its tables; 0 for a task that
    /// does not integrate.
    pub integrators: usize,
    /// Bytes beyond the integrators and the storage terms (a random load's history and FFT,
    /// Monte Carlo's samples, the model, a scene file).
    pub fixed: Vec<(String, u64)>,
    /// The task's own storage at its option maxima.
    pub storage: Vec<Storage>,
    /// Where the caps are enforced (the functions that refuse, exit 2).
    pub enforced: &'static str,
}

/// `bytes` in MiB rounded up, or from 1 GiB in GiB rounded up to a tenth (`5 GiB`, `1.9 GiB`).
pub fn size(bytes: u64) -> String {
    if bytes >= 1 << 30 {
        let tenths = (bytes * 10).div_ceil(1 << 30);
        match tenths % 10 {
            0 => format!("{} GiB", tenths / 10),
            t => format!("{}.{t} GiB", tenths / 10),
        }
    } else {
        format!("{} MiB", bytes.div_ceil(1 << 20))
    }
}

impl TaskMemory {
    /// The integrators' tables and the cache at the worker count (1 to [`Self::integrators`])
    /// that gives the most, with that count: `(count, tables, cache)` in bytes; zeros for a task
    /// that does not integrate.
    pub fn tables(&self) -> (usize, u64, u64) {
        (1..=self.integrators)
            .map(|n| {
                let one = (tables_mib_per_integrator(n) as u64) << 20;
                (n, n as u64 * one, eigen_cache_for(one as usize) as u64)
            })
            .max_by_key(|&(n, t, c)| (t + c, n))
            .unwrap_or((0, 0, 0))
    }

    /// The bound: the integrators' tables and the cache (when it integrates, at the worst worker
    /// count, [`Self::tables`]), the fixed terms and the storage terms.
    pub fn bound(&self) -> u64 {
        let (_, tables, cache) = self.tables();
        let fixed: u64 = self.fixed.iter().map(|f| f.1).sum();
        let storage: u64 = self.storage.iter().map(Storage::bytes).sum();
        tables + cache + fixed + storage
    }

    /// The `--help` paragraph: "Memory: grows with ...; at most B: the terms."
    pub fn help(&self) -> String {
        let mut terms = Vec::new();
        if self.integrators > 0 {
            let (n, tables, cache) = self.tables();
            let split = format!(
                "{} split among them, at least {} each",
                size((TASK_TABLES_MIB as u64) << 20),
                size(STATE_TABLES_BYTES as u64)
            );
            terms.push(match self.integrators {
                1 => format!("one integrator's contact-state tables ({})", size(tables)),
                m => format!(
                    "the contact-state tables of at most {m} integrators, one per worker ({split}: {} with {n})",
                    size(tables)
                ),
            });
            terms.push(format!(
                "the eigendecomposition cache (a quarter of an integrator's tables, at least {}: {})",
                size(EIGEN_CACHE_BYTES as u64),
                size(cache)
            ));
        }
        for (what, b) in &self.fixed {
            terms.push(format!("{what} ({})", size(*b)));
        }
        for s in &self.storage {
            terms.push(format!(
                "{} ({} x {} B: {})",
                s.what,
                count_text(s.count),
                s.item_bytes,
                size(s.bytes())
            ));
        }
        format!(
            "Memory: grows with {}. At most {} in all: {}. Bounded by {}.",
            self.grows_with,
            size(self.bound()),
            terms.join(" + "),
            self.enforced
        )
    }
}

/// A count as the docs write it: `1e7` for a power of ten from 1e4, `2^24` for a power of two
/// from 2^16, the digits otherwise.
pub fn count_text(n: u64) -> String {
    if n >= 10_000 {
        let mut m = n;
        let mut e = 0;
        while m % 10 == 0 {
            m /= 10;
            e += 1;
        }
        if e >= 3 {
            return format!("{m}e{e}");
        }
        if n.is_power_of_two() && n >= 1 << 16 {
            return format!("2^{}", n.trailing_zeros());
        }
    }
    n.to_string()
}

/// Every subcommand the memory paragraph is stated for, in `--help` order.
pub const TASKS: [&str; 19] = [
    "modes",
    "simulate",
    "orbit",
    "lyapunov",
    "continue",
    "curve",
    "diagram",
    "merge",
    "trajectory",
    "psd",
    "wear",
    "calibrate",
    "manifold",
    "basin",
    "map",
    "random",
    "montecarlo",
    "export",
    "run",
];

mod tasks;
pub use tasks::task;
