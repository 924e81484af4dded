//! # trellis-wire
//!
//! What the swarm's processes say to each other over zenoh: the key space of
//! a run ([`Keys`]), the messages and their bincode form ([`msg`]): the
//! step announcements, a robot's [`view`] and the guidance the oracle adds
//! to it, where the order stands ([`front`]), the robots' round-1 news
//! ([`gossip`]), who may say what ([`credential`]), how it is sealed
//! ([`seal`]) and each process's check of it ([`guard`]). With the `process` feature, also what every process does
//! the same way: its command-line options (`args`), its logs (`logging`),
//! its zenoh session (`session`) and its shutdown signal (`shutdown`).
//!
//! It owns no decision and no state: the lattice-server, the agents, the
//! compiler and the launcher use it so that they agree on names and bytes.

#![warn(missing_docs)]

pub mod acl;
#[cfg(feature = "process")]
pub mod args;
pub mod credential;
/// The order's front, defined in core (the map and the views share it).
pub use trellis_core::front;
pub mod gossip;
pub mod guard;
pub mod keys;
#[cfg(feature = "process")]
pub mod logging;
pub mod msg;
pub mod seal;
#[cfg(feature = "process")]
pub mod session;
#[cfg(feature = "process")]
pub mod shutdown;
pub mod view;

#[cfg(feature = "process")]
pub use args::{AuthArgs, NetArgs, ScenarioArgs};
pub use credential::{Credential, Identity, Publics, RunSecret};
pub use front::Front;
pub use gossip::{Digest, Round1Msg};
pub use guard::Guard;
pub use keys::Keys;
pub use msg::{decode, encode, EndMsg, EventsMsg, IntentMsg, StateMsg, StepMsg, WaitingMsg, WireError, PROTOCOL};
pub use seal::{Reject, Rejections};
#[cfg(feature = "process")]
pub use session::{
    choose_zenoh_threads, fetch, free_port, open, opened, run_process, runtime, sleep_until_some, take,
    without_huge_pages, Endpoints, Login, DEFAULT_LEASE_MS,
};
#[cfg(feature = "process")]
pub use shutdown::Shutdown;
pub use view::{Guidance, View, ViewMsg};
