//! `lattice-server`: the authority of one multi-process swarm run.

use clap::Parser;
use std::process::ExitCode;
use trellis_lattice_server::process::{main as process_main, ServerArgs};

/// The lattice-server of a Trellis swarm run.
#[derive(Parser, Debug)]
#[command(name = "lattice-server", version, about)]
struct Cli {
    #[command(flatten)]
    args: ServerArgs,
}

fn main() -> ExitCode {
    // SAFETY: first thing in main, before any thread starts.
    unsafe { trellis_wire::choose_zenoh_threads() };
    process_main(&Cli::parse().args)
}
