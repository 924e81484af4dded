//! # trellis-wire
//!
//! What the swarm's processes say to each other over zenoh: the key space of
//! a run ([`Keys`]), the messages and their bincode form ([`msg`]): the
//! step announcements, a robot's [`view`] and the guidance the oracle adds
//! to it, where the order stands ([`front`]), the robots' round-1 news
//! ([`gossip`]). With the `process` feature, also what every process does
//! the same way: its command-line options (`args`), its logs (`logging`),
//! its zenoh session (`session`) and its shutdown signal (`shutdown`).
//!
//! It owns no decision and no state: the lattice-server, the agents, the
//! compiler and the launcher use it so that they agree on names and bytes.

#![warn(missing_docs)]

#[cfg(feature = "process")]
pub mod args;
pub mod front;
pub mod gossip;
pub mod keys;
#[cfg(feature = "process")]
pub mod logging;
pub mod msg;
#[cfg(feature = "process")]
pub mod session;
#[cfg(feature = "process")]
pub mod shutdown;
pub mod view;

#[cfg(feature = "process")]
pub use args::{NetArgs, ScenarioArgs};
pub use front::Front;
pub use gossip::{Digest, Round1Msg};
pub use keys::Keys;
pub use msg::{decode, encode, EndMsg, EventsMsg, IntentMsg, StateMsg, StepMsg, WireError};
#[cfg(feature = "process")]
pub use session::{fetch, free_port, open, run_process, runtime, Endpoints};
#[cfg(feature = "process")]
pub use shutdown::Shutdown;
pub use view::{Guidance, View, ViewMsg};
