//! # trellis-compiler
//!
//! The offline compiler of gradient-field maps for the distributed swarm.
//! Not implemented yet: this crate holds no compiler until its issue lands.
