//! The `trellis` command: a thin shell over the libraries.

use clap::Parser;
use std::process::ExitCode;
use trellis_launch::cli::{Cli, Command};
use trellis_launch::cmd;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Scenario(a) => cmd::scenario::run(a),
        Command::Validate(a) => cmd::validate::run(a),
        Command::Plan(a) => cmd::plan::run(a),
        Command::Simulate(a) => cmd::simulate::run(a),
        Command::Run(a) => cmd::run::run(a),
        Command::Topics(a) => cmd::topics::run(a),
        Command::Bench(a) => cmd::bench::run(a),
        Command::View(a) => cmd::view::run(a),
        Command::Experiments(a) => cmd::experiments::run(a),
        Command::Server(a) => cmd::process::server(a),
        Command::Agent(a) => cmd::process::agent(a),
        Command::Compiler(a) => cmd::process::compiler(a),
        Command::Router(a) => cmd::process::router(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
