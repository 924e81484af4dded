//! # trellis-wire
//!
//! What the swarm's processes say to each other over zenoh: the key space of
//! a run ([`Keys`]), the messages and their bincode form ([`msg`]), and the
//! session configuration every process opens with ([`Endpoints`]).
//!
//! It owns no decision and no state: the lattice-server, the agents, the
//! compiler and the launcher use it so that they agree on names and bytes.

#![warn(missing_docs)]

pub mod args;
pub mod keys;
pub mod logging;
pub mod msg;
pub mod session;

pub use args::{NetArgs, ScenarioArgs};
pub use keys::Keys;
pub use msg::{decode, encode, EndMsg, EventsMsg, IntentMsg, StateMsg, StepMsg, WireError};
pub use session::{fetch, free_port, open, Endpoints};
