//! # trellis-robot-agent
//!
//! The local robot policy and the agent process. Not implemented yet: this
//! crate holds no policy until its issue lands.
