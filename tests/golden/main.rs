//! The golden snapshots of `golden/` (insta; each file sets `snapshot_path` to that directory and
//! names its snapshots itself). Regenerate after a deliberate model change with
//! `INSTA_UPDATE=always cargo test --release --test golden` and review the diff.

mod beam;
mod bifurcations;
mod bifurcations_figures;
mod sdof_orbits;
