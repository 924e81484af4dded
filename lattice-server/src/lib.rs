//! # trellis-lattice-server
//!
//! The authority of the distributed swarm: it holds the configuration, runs
//! the synchronous step clock (views out, intents in, failures drawn,
//! requests arbitrated by `trellis_core::step`, the step recorded), and
//! decides nothing about where robots go. [`sim`] drives it with the robot
//! policies in one process (`trellis simulate`).
//!
//! It must not hold any robot's decision logic (that is `robot-agent`'s)
//! nor redefine a rule of the step (that is `trellis-core`'s).

#![warn(missing_docs)]

pub mod authority;
pub mod sim;

pub use authority::Authority;
pub use sim::{simulate, SimOutcome, SimParams};
