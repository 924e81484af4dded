//! `lattice-server`: the authority of one multi-process swarm run.

use clap::Parser;
use std::process::ExitCode;
use trellis_lattice_server::process::{serve, ServerArgs};

/// The lattice-server of a Trellis swarm run.
#[derive(Parser, Debug)]
#[command(name = "lattice-server", version, about)]
struct Cli {
    #[command(flatten)]
    args: ServerArgs,
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> ExitCode {
    trellis_wire::logging::init();
    let cli = Cli::parse();
    trellis_lattice_server::process::exit(serve(&cli.args).await)
}
