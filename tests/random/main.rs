//! Random loads and the Monte Carlo lifetime study.

#[path = "../support"]
mod support {
    pub mod models;
}

mod fixed_stops;
mod loads;
mod montecarlo;
mod work_rate_coverage;
