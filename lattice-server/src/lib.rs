//! # trellis-lattice-server
//!
//! The authority of the distributed swarm: it holds the configuration, runs
//! the synchronous step clock (views out, intents in, failures drawn,
//! requests arbitrated by `trellis_core::step`, the step recorded), keeps
//! every robot its view: what its sensors see, and who is within radio
//! range. Only as the named baseline `--information oracle` does it also
//! track how far the compiler's order has come ([`progress`]) and hand
//! every robot the order's front and the live guide's values
//! ([`oracle_guide`]). It decides nothing about where robots go.
//! `trellis-simulator` drives it with the robots' minds in one process
//! (`trellis simulate`); `process` (the `process` feature) puts it behind
//! zenoh for the multi-process swarm (`lattice-server`, `trellis server`),
//! with the command-line options of a run (`args`); the library builds
//! without them. Both take a run's [`params`].
//!
//! It must not hold any robot's decision logic (that is `robot-agent`'s,
//! which it does not link) nor redefine a rule of the step (that is
//! `trellis-core`'s).

#![warn(missing_docs)]

#[cfg(feature = "process")]
pub mod args;
pub mod authority;
pub mod oracle_guide;
pub mod parallel;
pub mod params;
#[cfg(feature = "process")]
pub mod process;
pub mod progress;
pub mod resend;
pub mod resume;
pub mod roster;

pub use authority::Authority;
pub use params::SimParams;
