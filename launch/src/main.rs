//! The `trellis` command: a thin shell over the libraries.

use clap::Parser;
use std::process::ExitCode;
use trellis_launch::cli::{Cli, Command};
use trellis_launch::cmd;

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    // SAFETY: first thing in main, before any thread starts.
    unsafe { trellis_wire::choose_zenoh_threads() };
    let cli = Cli::parse();
    if writes_only_to_the_terminal(&cli.command) {
        die_quietly_on_a_closed_pipe();
    }
    let result = match &cli.command {
        Command::Scenario(a) => cmd::scenario::run(a),
        Command::Validate(a) => cmd::validate::run(a),
        Command::Plan(a) => cmd::plan::run(a),
        Command::Simulate(a) => cmd::simulate::run(a),
        Command::Run(a) => cmd::run::run(a),
        Command::Topics(a) => cmd::topics::run(a),
        Command::Credentials(a) => cmd::credentials::run(a),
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
            // What a bad file or message put in the error (a key, a
            // character) reaches the terminal escaped, as one line.
            eprintln!("error: {}", cmd::printable(&format!("{e:#}")));
            ExitCode::FAILURE
        }
    }
}

/// Commands whose only peer is whoever reads their output (no sockets, no
/// child processes).
fn writes_only_to_the_terminal(c: &Command) -> bool {
    matches!(
        c,
        Command::Scenario(_)
            | Command::Validate(_)
            | Command::Plan(_)
            | Command::Simulate(_)
            | Command::Topics(_)
            | Command::Credentials(_)
            | Command::Bench(_)
            | Command::Experiments(_)
    )
}

/// `trellis validate T | head` ended in a panic ("failed printing to
/// stdout") once `head` had read enough: Rust ignores SIGPIPE, so a write to
/// a closed pipe is an error, which `println!` turns into a panic. For
/// these commands, a closed pipe now ends the process as it does any Unix
/// filter. The networked ones keep ignoring it: there a peer that goes away
/// must be an error to handle, not the end of the server.
fn die_quietly_on_a_closed_pipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in `main`, before any thread starts;
    // setting a signal's disposition to the default is always sound.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
