//! The output and input guarantees of `vibroimpact::files`, signals included.

mod directories;
mod guarantees;
mod signals;
mod transaction;

use std::path::Path;

/// Every entry of `dir`, sorted (temporary and aside files start with `.`, so none is hidden
/// from this).
pub fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}
