//! The output and input guarantees of `vibroimpact::files`, signals included.

mod guarantees;
mod signals;
mod transaction;
