//! # trellis-lattice-server
//!
//! The lattice-server: the authoritative voxel state and the arbitration of
//! requested steps (through `trellis_core::step`). Not implemented yet.
