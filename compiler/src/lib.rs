//! # trellis-compiler
//!
//! The offline compiler of the distributed algorithm: it turns a scenario
//! into a [`GradientMap`], plain data over the faces and cells of the
//! structure that every robot reads but nobody changes: distance fields to
//! the disassembly and assembly fronts, the study's potential in the
//! intersection, the order in which voxels are to be removed and added,
//! and the dry run's ways of acting on each cell ([`way`]: the certificate
//! that the order can always be finished, and the two rules that keep it).
//!
//! It owns the map and its wire form. It must not decide a robot's action
//! (the policy in `robot-agent` does, with where the order stands and its
//! local safety checks). Only `process` (the `process` feature), the thin
//! shell of the `compiler` binary that serves the map over zenoh, knows
//! about processes and networks; the library builds without them.

#![warn(missing_docs)]

pub mod fields;
pub mod in_order;
pub mod map;
pub mod ordering;
pub mod potential;
#[cfg(feature = "process")]
pub mod process;
pub mod way;

pub use map::{GradientMap, MAP_VERSION};
pub use ordering::Ordering;

/// Compiles `s` with `ordering` into its map.
pub fn compile(s: &trellis_core::Scenario, ordering: Ordering) -> GradientMap {
    map::GradientMap::build(s, ordering)
}
