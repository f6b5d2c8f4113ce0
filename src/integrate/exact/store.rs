//! The bound on the state tables an [`ExactIntegrator`] keeps. Of the `3^N` contact states of
//! N two-sided sites a run builds the tables of those it enters; a long run of a model with many
//! sites can enter thousands (a 64-element beam with 16 sites reached 5 GB resident), so the
//! tables held are bounded by [`STATE_TABLES_BYTES`], counted with their keys (the state in the
//! index and its row of the transition cache). When a new state's table would exceed the bound,
//! the least recently used tables are dropped; a dropped state entered again is built again
//! (its eigendecomposition from the process-wide cache when still there, `super::super::tables`).
//! A rebuilt table is bit for bit the dropped one (a deterministic function of the model, the
//! state and omega), so the bound changes memory and time, never an output.

use super::super::IntegrateError;
use super::{ExactIntegrator, FaceMap, StateTable, UNKNOWN};
use nalgebra::Complex;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// Tables built again after the bound dropped them, by every [`ExactIntegrator`] of the process
/// so far ([`table_rebuilds`]).
static TABLE_REBUILDS_TOTAL: AtomicU64 = AtomicU64::new(0);

/// The largest bytes of tables one integrator of the process would have held with every state
/// it entered kept ([`table_rebuilds`]).
static TABLE_DEMAND_PEAK: AtomicUsize = AtomicUsize::new(0);

/// The dropped states one integrator remembers (to count their rebuilds and the bytes that
/// would hold them): 2^20 entries, 24 MiB at most; past it a rebuild is not counted.
const DROPPED_REMEMBERED: usize = 1 << 20;

/// What the table bounds cost this process so far: the tables the [`ExactIntegrator`]s built
/// again after dropping them, and the largest bytes one of them would have held with every
/// state it entered kept (a bound that large, [`set_default_table_mib`], would have built each
/// once). The command line notes it on stderr when the rebuilds are many (`--help`, Memory);
/// the outputs do not depend on it (the module docs).
pub fn table_rebuilds() -> (u64, usize) {
    (
        TABLE_REBUILDS_TOTAL.load(Ordering::Relaxed),
        TABLE_DEMAND_PEAK.load(Ordering::Relaxed),
    )
}

/// Upper bound on the bytes of the state tables one [`ExactIntegrator`] holds, keys included
/// (256 MiB). A table of the `2n`-dimensional first-order system holds `8 (2n)^2` bytes of
/// `A_s` and `V`, `V^-1` once each, `32 (2n)` bytes per complex representative and `16 (2n)`
/// per real one (a real eigenvector without its zero imaginary parts, `panel::Panel`; its
/// decomposition is shared with the process-wide cache and counted here whole): 2.5 MB at 80
/// elements (`2n = 324`, 280 of its 302 representatives real, ~100 states held), about 25 MB
/// at the largest beam (`MAX_ELEMENTS` = 256, `2n = 1028`, 10 states), so every allowed model's
/// table fits. A command running integrators in parallel holds one bound
/// per worker thread, plus the shared eigendecomposition cache ([`super::EIGEN_CACHE_BYTES`];
/// an entry held by both is in memory once).
pub const STATE_TABLES_BYTES: usize = 256 << 20;

/// The per-integrator table bounds a process may set as its default, in MiB (16 MiB to 16 GiB):
/// below 16 MiB the 80-element rod's tables (2.5 MB each) would be rebuilt at nearly every
/// switch; above 16 GiB is more than the machines this tool runs on hold. A larger bound
/// changes time and memory, never an output (the module docs): the 80-element rod with 8
/// sites entered 251 states in 200 periods from rest, built 1567 tables under the default
/// bound and 251 under 2 GiB (6.4x faster, 1.3 GB resident; docs/performance.md).
pub const TABLE_MIB_RANGE: (usize, usize) = (16, 16 << 10);

/// The bound every [`ExactIntegrator`] built from now on starts with (bytes), set by
/// [`set_default_table_mib`]; [`STATE_TABLES_BYTES`] until then.
static DEFAULT_TABLE_BYTES: AtomicUsize = AtomicUsize::new(STATE_TABLES_BYTES);

/// The table bound of the integrators built from now on (bytes; default
/// [`STATE_TABLES_BYTES`]).
pub fn default_table_bytes() -> usize {
    DEFAULT_TABLE_BYTES.load(Ordering::Relaxed)
}

/// Set the table bound of every [`ExactIntegrator`] built from now on in this process to `mib`
/// MiB (the command line's `VIBROIMPACT_TABLE_MIB`, Python's `set_table_memory`; one integrator's
/// [`ExactIntegrator::with_table_bytes`] overrides it). A command running integrators in
/// parallel holds one bound per worker. The process-wide eigendecomposition cache follows it:
/// a quarter of it, at least [`super::EIGEN_CACHE_BYTES`] (`tables::eigen_cache_bytes`), so with
/// a large bound the integrators of other omegas find the states one of them decomposed.
///
/// # Errors
/// [`IntegrateError::InvalidParameter`] (key `table_memory`) for `mib` outside
/// [`TABLE_MIB_RANGE`].
pub fn set_default_table_mib(mib: usize) -> Result<(), IntegrateError> {
    let (lo, hi) = TABLE_MIB_RANGE;
    if !(lo..=hi).contains(&mib) {
        return Err(IntegrateError::InvalidParameter {
            key: "table_memory".into(),
            value: mib.to_string(),
            allowed: format!("an integer number of MiB in {lo}..={hi}"),
        });
    }
    DEFAULT_TABLE_BYTES.store(mib << 20, Ordering::Relaxed);
    super::super::tables::follow_table_bound(mib << 20);
    Ok(())
}

/// Least-recent-use bookkeeping of the tables held, by table index.
#[derive(Debug, Clone, Default)]
pub(super) struct Usage {
    /// Per table: the clock of its last use.
    last: Vec<u64>,
    /// Per table: its bytes ([`table_bytes`]).
    bytes: Vec<usize>,
    clock: u64,
    /// The bytes held, the sum of `bytes`.
    held: usize,
    /// Tables built so far, rebuilt ones included.
    pub(super) built: usize,
    /// The states dropped and not built again, with their bytes (at most
    /// [`DROPPED_REMEMBERED`]), and the sum of those bytes.
    dropped: FaceMap,
    dropped_bytes: usize,
}

impl Usage {
    /// Mark table `i` as used now.
    pub(super) fn touch(&mut self, i: usize) {
        self.clock += 1;
        self.last[i] = self.clock;
    }

    /// The bytes held.
    pub(super) fn held(&self) -> usize {
        self.held
    }
}

/// The bytes table `t` holds, with its keys: its decomposition (counted whole, although it is
/// shared with the process-wide cache and with the table of the other side's state), the
/// vectors of the table (the sites' rows twice: in index order and, by parts, in the order of
/// the split bound), the state and index in the integrator's index, and its row of `nslots`
/// transition entries.
pub(super) fn table_bytes(t: &StateTable, nslots: usize) -> usize {
    let c = std::mem::size_of::<Complex<f64>>();
    let f = std::mem::size_of::<f64>();
    let u = std::mem::size_of::<usize>();
    let rows: usize = t.rows.iter().map(Vec::len).sum();
    let signal = t.signal.as_ref().map_or(0, |_| 2 * t.y_const.len() * f);
    t.eigen.bytes()
        + c * (t.y_harm.len() + 2 * rows)
        + f * (t.g.len() + t.b.len() + t.y_const.len() + t.hmag.len())
        + u * (nslots + 2)
        + signal
        + std::mem::size_of::<StateTable>()
}

impl ExactIntegrator {
    /// Bound the bytes of the state tables held to `bytes` (default [`default_table_bytes`]; the
    /// least recently used are dropped and rebuilt when entered again, with the same result to
    /// the bit). A table larger than the bound is held alone.
    pub fn with_table_bytes(mut self, bytes: usize) -> ExactIntegrator {
        self.table_budget = bytes;
        self
    }

    /// The bytes of the state tables held now, keys included (at most the bound of
    /// [`ExactIntegrator::with_table_bytes`] unless one table exceeds it).
    pub fn table_bytes_held(&self) -> usize {
        self.usage.held()
    }

    /// Keep `t` (of `bytes` bytes), first dropping the least recently used tables while the
    /// held bytes and `bytes` exceed `budget` (a table larger than the budget is kept alone);
    /// its index.
    pub(super) fn keep(&mut self, t: StateTable, bytes: usize, budget: usize) -> usize {
        while !self.tables.is_empty() && self.usage.held + bytes > budget {
            let lru = (0..self.tables.len())
                .min_by_key(|&i| self.usage.last[i])
                .unwrap_or(0);
            self.drop_table(lru);
        }
        if let Some(b) = self.usage.dropped.remove(&t.faces) {
            self.usage.dropped_bytes -= b;
            TABLE_REBUILDS_TOTAL.fetch_add(1, Ordering::Relaxed);
        }
        let i = self.tables.len();
        self.index.insert(t.faces, i);
        self.tables.push(t);
        self.next
            .extend(std::iter::repeat_n(UNKNOWN, self.slots.len));
        self.usage.last.push(0);
        self.usage.bytes.push(bytes);
        self.usage.held += bytes;
        self.usage.built += 1;
        self.usage.touch(i);
        TABLE_DEMAND_PEAK.fetch_max(
            self.usage.held + self.usage.dropped_bytes,
            Ordering::Relaxed,
        );
        i
    }

    /// Drop table `i`: the last table takes its index (the index, the transition cache and
    /// the current piece follow it); transitions to `i` are forgotten.
    fn drop_table(&mut self, i: usize) {
        let nslots = self.slots.len;
        let last = self.tables.len() - 1;
        self.index.remove(&self.tables[i].faces);
        for e in &mut self.next {
            if *e == i {
                *e = UNKNOWN;
            }
        }
        let gone = self.tables.swap_remove(i);
        if self.usage.dropped.len() < DROPPED_REMEMBERED {
            self.usage.dropped.insert(gone.faces, self.usage.bytes[i]);
            self.usage.dropped_bytes += self.usage.bytes[i];
        }
        self.usage.held -= self.usage.bytes[i];
        self.usage.last.swap_remove(i);
        self.usage.bytes.swap_remove(i);
        if i != last {
            self.index.insert(self.tables[i].faces, i);
            for e in &mut self.next {
                if *e == last {
                    *e = i;
                }
            }
            self.next
                .copy_within(last * nslots..(last + 1) * nslots, i * nslots);
        }
        self.next.truncate(last * nslots);
        self.current = match self.current {
            Some((_, c)) if c == i => None,
            Some((f, c)) if c == last => Some((f, i)),
            other => other,
        };
    }
}
