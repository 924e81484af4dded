//! # trellis-robot-agent
//!
//! The local robot policy of the distributed algorithm, as plain functions
//! over plain data: from a robot's view (`trellis_wire::View`: cells and
//! robots within a small radius), the compiled map, its short [`Memory`]
//! and its seeded generator to its proposed actions ([`policy::propose`]),
//! and from its neighbours' proposals to its final action
//! ([`policy::resolve`], right-of-pass and handoff agreement); with the
//! run-time judgement they rest on: which work next in the order
//! (`trellis_compiler::in_order`) to take, and the local dead-end checks
//! before work out of order ([`safety`]). The in-process simulator and the agent process run
//! exactly these functions.
//!
//! The policy must not see the whole configuration, talk to the network, or
//! decide legality: the lattice-server arbitrates with the core's step
//! rules. `process` (the `process` feature) is the thin shell of the
//! `robot-agent` binary that feeds the policy from zenoh; the library
//! builds without it.

#![warn(missing_docs)]

pub mod belief;
pub mod escape;
pub mod foothold;
pub mod liar;
pub mod lossy;
pub mod memory;
pub mod mind;
pub mod own_field;
pub mod own_guide;
pub mod policy;
#[cfg(feature = "process")]
pub mod process;
pub mod safety;
pub mod worklist;
#[cfg(feature = "process")]
pub mod zones;

pub use policy::observe;

pub use memory::Memory;
pub use mind::Mind;
pub use policy::{propose, resolve, Proposal};
pub use worklist::WorkList;

/// The generator of robot `id` in a run seeded by `seed`.
pub fn robot_rng(seed: u64, id: trellis_core::RobotId) -> rand_chacha::ChaCha8Rng {
    use rand::SeedableRng;
    let mut x = seed ^ (id as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x0B07;
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    rand_chacha::ChaCha8Rng::seed_from_u64(x ^ (x >> 31))
}
