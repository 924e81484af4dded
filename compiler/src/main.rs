//! `compiler`: compiles a scenario and serves its map to one swarm run.

use clap::Parser;
use std::process::ExitCode;
use trellis_compiler::process::{serve, CompilerArgs};

/// The map compiler of a Trellis swarm run.
#[derive(Parser, Debug)]
#[command(name = "compiler", version, about)]
struct Cli {
    #[command(flatten)]
    args: CompilerArgs,
}

#[tokio::main(flavor = "multi_thread", worker_threads = 1)]
async fn main() -> ExitCode {
    trellis_wire::logging::init();
    match serve(&Cli::parse().args).await {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
