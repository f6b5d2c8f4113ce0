//! The table of `extreme_options`: every numeric option of every task subcommand with cheap
//! base arguments.

/// One numeric option of one task on its base arguments. `{o}` in `base` is the run's output
/// directory (empty before the run), `{i}` the directory of the input files ([`INPUTS`]);
/// the option's own `--name VALUE` is taken out of `base` when there. `template` is the
/// option's value with `{}` for each numeric component, `defaults` the components' values
/// when another component is varied.
pub(super) struct Row {
    pub(super) task: &'static str,
    pub(super) option: &'static str,
    pub(super) base: &'static str,
    pub(super) template: &'static str,
    pub(super) defaults: &'static [&'static str],
}

const SIM: &str = "simulate --omega 6.3 --periods 2 --json --csv {o}/s.csv";
const SIM_NM: &str = "simulate --omega 6.3 --periods 2 --integrator newmark --json --csv {o}/s.csv";
const ORB: &str = "orbit --model sdof --omega 4.4 --transient 20 --json";
const ORB_SEARCH: &str = "orbit --model sdof --omega 4.4 --transient 20 --search --json";
const LYA: &str = "lyapunov --model sdof --omega 4.4 --transient 5 --iterates 10 --json";
const CON: &str = "continue --model sdof --from 4.4 --to 4.42 --step 0.01 --transient 20 \
                   --json --csv {o}/c.csv";
const CON_KEY: &str = "continue --model sdof --param contact.gap1 --from 1 --to 1.02 --step 0.01 \
                       --omega 4.4 --transient 20 --json";
const CUR: &str = "curve --model sdof --kind flip --param2 sdof.beta --from2 50 --to2 51 \
                   --steps 1 --start 4.3 --search 0.1 --transient 50 --json --svg {o}/c.svg";
const DIA: &str = "diagram --model sdof --from 2 --to 2.2 --steps 2 --transient 5 --keep 3 \
                   --threads 1 --json --csv {o}/d.csv";
const DIA_KEY: &str = "diagram --model sdof --param contact.gap1 --from 1 --to 1.1 --steps 2 \
                       --omega 2 --transient 5 --keep 3 --threads 1 --json";
const DIA_SHARD: &str = "diagram --model sdof --from 2 --to 2.2 --steps 2 --transient 5 \
                         --keep 3 --threads 1 --json --out {o}/d.json";
const TRA: &str = "trajectory --model sdof --omega 4.4 --periods 2 --samples-per-period 10 \
                   --json --csv {o}/t.csv";
const TRA_KEY: &str = "trajectory --model sdof --omega 4.4 --param contact.gap1 --values 1,1.1 \
                       --periods 2 --samples-per-period 10 --json";
const TRA_FOLLOW: &str = "trajectory --model sdof --omega 4.4 --periods 2 --transient 3 \
                          --samples-per-period 10 --follow-from 4.3 --follow-steps 2 --json";
const PSD: &str = "psd --model sdof --omega 4.4 --periods 8 --transient 0 \
                   --samples-per-period 8 --json --csv {o}/p.csv";
const WEA: &str = "wear --model sdof --omega 4.4 --to-gap 1.1 --step 0.05 --transient 100 \
                   --json --csv {o}/w.csv";
const MAN: &str = "manifold --model sdof --omega 4.4 --continue-from 4.8 --length 2 \
                   --no-stable --json --csv {o}/m.csv";
const MAN_CENSUS: &str =
    "manifold --model sdof --omega 4.4 --length 2 --no-stable --orbit 2 --json";
const BAS: &str = "basin --model sdof --omega 4.4 --continue-from 4.8 --grid 2 --max-iter 5 \
                   --length 0 --json --svg {o}/b.svg";
const BAS_SHARD: &str = "basin --model sdof --omega 4.4 --continue-from 4.8 --grid 2 \
                         --max-iter 5 --length 0 --json --out {o}/b.json";
const MAP: &str = "map --model sdof --from 2 --to 2.2 --steps 2 --param2 sdof.beta --from2 50 \
                   --to2 51 --steps2 2 --transient 5 --iterates 40 --threads 1 --json \
                   --csv {o}/m.csv";
const MAP_KEY: &str = "map --model sdof --param contact.gap1 --from 1 --to 1.1 --steps 2 \
                       --param2 sdof.beta --from2 50 --to2 51 --steps2 2 --omega 2 \
                       --transient 5 --iterates 40 --threads 1 --json";
const MAP_SHARD: &str = "map --model sdof --from 2 --to 2.2 --steps 2 --param2 sdof.beta \
                         --from2 50 --to2 51 --steps2 2 --transient 5 --iterates 40 --threads 1 \
                         --json --out {o}/m.json";
const RAN: &str = "random --model sdof --band 0.2,8 --rms 0.015 --batch-factor 5 \
                   --transient-factor 0 --json --csv {o}/r.csv";
const MC: &str = "montecarlo --model sdof --band 0.2,8 --rms 0.015 --samples 2 \
                  --batch-factor 0.05 --transient-factor 0 --json --csv {o}/m.csv";
const MC_SHARD: &str = "montecarlo --model sdof --band 0.2,8 --rms 0.015 --samples 2 \
                        --batch-factor 0.05 --transient-factor 0 --json \
                        --out {o}/m.json";
const CAL: &str = "calibrate --scene {i}/cal.json --json --out {o}/c.json";
const RUN: &str = "run {i}/dg.json --json --out {o}/d.json";
const MOD: &str = "modes --json";

/// The input files of the `calibrate` and `run` rows, written once into `{i}`.
pub(super) const INPUTS: [(&str, &str); 2] = [
    (
        "cal.json",
        r#"{"model": {}, "task": {"kind": "calibrate", "contact_nodes": [3], "positions_m": [0.11], "omega0": ["equivalent_sdof"], "scan": [6.4, 6.6], "second_stage": 0}}"#,
    ),
    (
        "dg.json",
        r#"{"model": {"model": "sdof"}, "task": {"kind": "diagram", "from": 2, "to": 2.2, "steps": 2, "transient": 5, "keep": 3}}"#,
    ),
];

const fn r(task: &'static str, option: &'static str, base: &'static str) -> Row {
    Row {
        task,
        option,
        base,
        template: "{}",
        defaults: &["0"],
    }
}

const fn m(
    task: &'static str,
    option: &'static str,
    base: &'static str,
    template: &'static str,
    defaults: &'static [&'static str],
) -> Row {
    Row {
        task,
        option,
        base,
        template,
        defaults,
    }
}

/// The table: every numeric option of every task subcommand (`option_table_covers_every_help`
/// checks it against `--help`).
pub(super) const ROWS: &[Row] = &[
    r("modes", "elements", MOD),
    r("simulate", "omega", SIM),
    r("simulate", "periods", SIM),
    r("simulate", "dt", SIM_NM),
    r("simulate", "transient", SIM),
    r("simulate", "samples-per-period", SIM),
    r("orbit", "omega", ORB),
    r("orbit", "period", ORB),
    r("orbit", "transient", ORB),
    m("orbit", "face", ORB, "{}+", &["0"]),
    r("orbit", "starts", ORB_SEARCH),
    r("lyapunov", "omega", LYA),
    r("lyapunov", "transient", LYA),
    r("lyapunov", "iterates", LYA),
    r("continue", "from", CON),
    r("continue", "to", CON),
    r("continue", "step", CON),
    r("continue", "omega", CON_KEY),
    m("continue", "face", CON, "{}+", &["0"]),
    r("continue", "period", CON),
    r("continue", "transient", CON),
    r("continue", "switch", CON),
    r("continue", "orbit", CON),
    r("continue", "starts", CON),
    r("curve", "from2", CUR),
    r("curve", "to2", CUR),
    r("curve", "start", CUR),
    r("curve", "search", CUR),
    r("curve", "search-step", CUR),
    r("curve", "steps", CUR),
    r("curve", "step", CUR),
    r("curve", "site", CUR),
    m("curve", "face", CUR, "{}+", &["0"]),
    r("curve", "transient", CUR),
    r("curve", "orbit", CUR),
    r("curve", "starts", CUR),
    r("diagram", "from", DIA),
    r("diagram", "to", DIA),
    r("diagram", "steps", DIA),
    r("diagram", "omega", DIA_KEY),
    r("diagram", "transient", DIA),
    r("diagram", "keep", DIA),
    m("diagram", "shard", DIA_SHARD, "{}/{}", &["1", "2"]),
    r("diagram", "threads", DIA),
    r("trajectory", "omega", TRA),
    m("trajectory", "values", TRA_KEY, "{},{}", &["1", "1.1"]),
    r("trajectory", "periods", TRA),
    r("trajectory", "transient", TRA),
    r("trajectory", "samples-per-period", TRA),
    r("trajectory", "follow-from", TRA_FOLLOW),
    r("trajectory", "follow-steps", TRA_FOLLOW),
    r("trajectory", "node", TRA),
    m(
        "trajectory",
        "window",
        TRA,
        "{},{},{},{}",
        &["-2", "2", "-10", "10"],
    ),
    r("psd", "omega", PSD),
    r("psd", "periods", PSD),
    r("psd", "transient", PSD),
    r("psd", "samples-per-period", PSD),
    r("psd", "max-frequency", PSD),
    r("psd", "node", PSD),
    r("wear", "omega", WEA),
    r("wear", "to-gap", WEA),
    r("wear", "step", WEA),
    r("wear", "transient", WEA),
    m("wear", "orbits-at", WEA, "{},{}", &["1.02", "1.05"]),
    m("wear", "targets", WEA, "{},{}", &["2", "3"]),
    m("wear", "face", WEA, "{}+", &["0"]),
    r("wear", "orbit", WEA),
    r("wear", "starts", WEA),
    r("manifold", "omega", MAN),
    r("manifold", "continue-from", MAN),
    r("manifold", "transient", MAN),
    r("manifold", "length", MAN),
    r("manifold", "orbit", MAN_CENSUS),
    r("manifold", "starts", MAN_CENSUS),
    r("basin", "omega", BAS),
    r("basin", "continue-from", BAS),
    r("basin", "transient", BAS),
    r("basin", "length", BAS),
    m("basin", "shard", BAS_SHARD, "{}/{}", &["1", "2"]),
    r("basin", "grid", BAS),
    m(
        "basin",
        "window",
        BAS,
        "{},{},{},{}",
        &["0.5", "2", "5", "12"],
    ),
    r("basin", "max-iter", BAS),
    r("map", "from", MAP),
    r("map", "to", MAP),
    r("map", "steps", MAP),
    r("map", "from2", MAP),
    r("map", "to2", MAP),
    r("map", "steps2", MAP),
    r("map", "omega", MAP_KEY),
    r("map", "transient", MAP),
    r("map", "iterates", MAP),
    m("map", "shard", MAP_SHARD, "{}/{}", &["1", "2"]),
    r("map", "threads", MAP),
    m("random", "band", RAN, "{},{}", &["0.2", "8"]),
    r("random", "rms", RAN),
    r("random", "seed", RAN),
    r("random", "batch-factor", RAN),
    r("random", "transient-factor", RAN),
    r("random", "points-per-period", RAN),
    r("random", "bins", RAN),
    m("montecarlo", "band", MC, "{},{}", &["0.2", "8"]),
    r("montecarlo", "rms", MC),
    r("montecarlo", "seed", MC),
    r("montecarlo", "batch-factor", MC),
    r("montecarlo", "transient-factor", MC),
    r("montecarlo", "points-per-period", MC),
    r("montecarlo", "depth", MC),
    r("montecarlo", "bins", MC),
    m("montecarlo", "shard", MC_SHARD, "{}/{}", &["1", "2"]),
    r("montecarlo", "samples", MC),
    m(
        "montecarlo",
        "vary",
        MC,
        "contact.gap1=uniform:{},{}",
        &["1", "1.1"],
    ),
    m("montecarlo", "percentiles", MC, "{},{}", &["25", "75"]),
    m("calibrate", "shard", CAL, "{}/{}", &["1", "2"]),
    m("run", "shard", RUN, "{}/{}", &["1", "2"]),
];

/// Options taking a value that is not a number: paths, model keys and choices (an option
/// with `[possible values: ...]` is a choice and needs no entry).
pub(super) const NOT_NUMERIC: &[&str] = &[
    "csv",
    "svg",
    "out",
    "initial",
    "from-orbit",
    "spectrum-file",
    "scene",
    "model",
    "set",
    "param",
    "param2",
    // Choices documented value by value (their short help lists no `[possible values]`).
    "integrator",
    "plot",
];
