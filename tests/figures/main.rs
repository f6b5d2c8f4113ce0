//! The figure tasks as a library: bifurcation-diagram sweeps, the period detector, the PSD, and
//! the attractor classification of the two-parameter map grid, with their shards and merges.

mod classify;
mod tasks;
