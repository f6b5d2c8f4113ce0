//! The model: FE eigenfrequencies, the `--set` keys and their validation rules, the supports
//! configuration, and the paper's rod as a site list.

#[path = "../support"]
mod support {
    pub mod models;
    pub mod work_rates;
}

mod keys;
mod modes;
mod reduction;
mod rod;
mod supports_config;
mod supports_identity;
