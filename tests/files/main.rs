//! The output and input guarantees of `vibroimpact::files`, signals included.

mod directories;
mod guarantees;
mod signals;
mod transaction;
