//! `robot-agent`: one robot of a Trellis swarm run, as its own process.

use clap::Parser;
use std::process::ExitCode;
use trellis_robot_agent::process::{run, AgentArgs};

/// One robot of a Trellis swarm run.
#[derive(Parser, Debug)]
#[command(name = "robot-agent", version, about)]
struct Cli {
    #[command(flatten)]
    args: AgentArgs,
}

#[tokio::main(flavor = "multi_thread", worker_threads = 1)]
async fn main() -> ExitCode {
    trellis_wire::logging::init();
    match run(&Cli::parse().args).await {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
