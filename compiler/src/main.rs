//! `compiler`: compiles a scenario and serves its map to one swarm run.

use clap::Parser;
use std::process::ExitCode;
use trellis_compiler::process::{main as process_main, CompilerArgs};

/// The map compiler of a Trellis swarm run.
#[derive(Parser, Debug)]
#[command(name = "compiler", version, about)]
struct Cli {
    #[command(flatten)]
    args: CompilerArgs,
}

fn main() -> ExitCode {
    // SAFETY: first thing in main, before any thread starts.
    unsafe { trellis_wire::choose_zenoh_threads() };
    process_main(&Cli::parse().args)
}
