//! The integrators (exact, Newmark) against independent oracles: Runge-Kutta, closed forms,
//! convergence orders, energy balances, random models, the root tolerance, the search counters,
//! the contact dashpot, sampled loads, and the `Integrator` contract.

#[path = "../support"]
mod support {
    pub mod dopri;
    pub mod map_fd;
    pub mod multi_dopri;
    pub mod oracle;
    pub mod roundoff;
    pub mod supports_draw;
}

mod beam_vs_rk;
mod conformance;
mod constant_load;
mod contact_damping;
mod fixed_stops;
mod large_rod_accuracy;
mod newmark;
mod root_tol;
mod sdof_closed_form;
mod search_counters;
mod signal;
mod stress;
mod supports_closed_form;
mod supports_newmark;
mod supports_oracle;
mod supports_stress;
mod switch_products;
