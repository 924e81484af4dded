//! The one shutdown signal of every process: Ctrl-C (SIGINT) or SIGTERM.
//!
//! Listening starts when the [`Shutdown`] is made and lasts as long as it
//! lives, so a signal that arrives between two turns of a process's loop
//! is kept for the next `recv` (a listener made afresh each turn is not
//! listening between turns, and its signal is lost).

use tokio::signal::unix::{signal, Signal, SignalKind};

/// Which signal asked a process to stop.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Stop {
    /// SIGINT (Ctrl-C).
    Interrupt,
    /// SIGTERM.
    Terminate,
}

/// Listens for SIGINT and SIGTERM from its creation on.
#[derive(Debug)]
pub struct Shutdown {
    int: Signal,
    term: Signal,
    /// The signal received, once one was.
    got: Option<Stop>,
}

impl Shutdown {
    /// Starts listening (needs a tokio runtime).
    pub fn listen() -> std::io::Result<Self> {
        Ok(Shutdown { int: signal(SignalKind::interrupt())?, term: signal(SignalKind::terminate())?, got: None })
    }

    /// Waits for the signal; at once if one was already received.
    pub async fn recv(&mut self) -> Stop {
        if let Some(s) = self.got {
            return s;
        }
        let s = tokio::select! {
            _ = self.int.recv() => Stop::Interrupt,
            _ = self.term.recv() => Stop::Terminate,
        };
        self.got = Some(s);
        s
    }
}
