//! Continuation: branches, located bifurcations, two-parameter curves and branch switching.

#[path = "../support"]
mod support {
    pub mod models;
}

mod beam;
mod grazing_closed_form;
mod sdof;
mod sdof_proptest;
mod supports_bifurcations;
mod supports_branch_switching;
