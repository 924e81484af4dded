//! `robot-agent`: one robot of a Trellis swarm run, as its own process.

use clap::Parser;
use std::process::ExitCode;
use trellis_robot_agent::process::{main as process_main, AgentArgs};

/// One robot of a Trellis swarm run.
#[derive(Parser, Debug)]
#[command(name = "robot-agent", version, about)]
struct Cli {
    #[command(flatten)]
    args: AgentArgs,
}

fn main() -> ExitCode {
    // SAFETY: first thing in main, before any thread starts.
    unsafe { trellis_wire::choose_zenoh_threads() };
    process_main(&Cli::parse().args)
}
