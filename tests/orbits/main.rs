//! Poincaré maps and what is built on them: the analytic Jacobian, the mirror symmetry,
//! periodic orbits on several supports, Lyapunov exponents, the saddles' manifolds and basins,
//! work rates and wear.

#[path = "../support"]
mod support {
    pub mod map_fd;
}

mod census;
mod jacobian;
mod lyapunov;
mod manifolds;
mod mirror;
mod supports_orbits;
mod supports_two_span;
mod wear;
