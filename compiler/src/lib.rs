//! # trellis-compiler
//!
//! The offline compiler of the distributed algorithm: it turns a scenario
//! into a [`GradientMap`], plain data over the faces and cells of the
//! structure that every robot reads but nobody changes: distance fields to
//! the disassembly and assembly fronts, the study's potential in the
//! intersection, and the order in which voxels are to be removed and added;
//! and the things computed from the map during a run: where the order
//! stands and what is next in it ([`front`]), the live guide toward that
//! work ([`guide`], which the lattice-server recomputes) and the local
//! dead-end checks a robot makes before it works out of order ([`safety`],
//! which keeps the dry run's ways open, [`way`]).
//!
//! It owns the map and its wire form. It must not decide a robot's action
//! (the policy in `robot-agent` does). Only [`process`], the thin shell of
//! the `compiler` binary that serves the map over zenoh, knows about
//! processes and networks; the map code never does.

#![warn(missing_docs)]

pub mod fields;
pub mod front;
pub mod guide;
pub mod map;
pub mod ordering;
pub mod potential;
pub mod process;
pub mod safety;
pub mod way;

pub use map::{GradientMap, MAP_VERSION};
pub use ordering::Ordering;

/// Compiles `s` with `ordering` into its map.
pub fn compile(s: &trellis_core::Scenario, ordering: Ordering) -> GradientMap {
    map::GradientMap::build(s, ordering)
}
