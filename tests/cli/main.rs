//! The command line, through the release binary (`CARGO_BIN_EXE_vibroimpact`): bad input and
//! its messages, exit codes, bounds, progress, signals, every task on every model, the figure,
//! random and Monte Carlo commands, sharded runs and their merge, and fuzzed scenes.

#[path = "../support"]
mod support {
    pub mod cli;
}

mod bad_input;
mod bounds;
mod census_starts;
mod continuation;
mod every_model;
mod every_model_mirror;
mod exit_codes;
mod extreme_keys;
mod extreme_options;
mod figures;
mod fuzz_scenes;
mod ignored_options;
mod json_documents;
mod magnitudes;
mod manifolds;
mod memory_help;
mod memory_limits;
mod merge_checks;
mod messages;
mod montecarlo;
mod outputs;
mod progress;
mod random;
mod rods;
mod shard_calibrate;
mod shard_map;
mod signals;
mod supports;
mod supports_continuation;
mod sweep_keys;
mod table_memory;
mod validation;
