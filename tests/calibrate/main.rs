//! The calibration study and its loss-of-stability values.

mod loss;
mod study;
