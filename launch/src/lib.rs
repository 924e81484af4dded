//! # trellis-launch
//!
//! The `trellis` command, the front door to every Trellis tool: argument
//! parsing and the subcommands, each a thin shell that loads files, calls
//! the libraries and prints. It owns no model or algorithm logic.

#![warn(missing_docs)]

pub mod cli;
pub mod cmd;
pub mod study;
pub mod view;
