//! The command line.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// Trellis: reconfiguration of modular lattice structures by robot swarms.
#[derive(Parser, Debug)]
#[command(name = "trellis", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Load a scenario, check it, and show its regions, robots and layers.
    Scenario(ScenarioCmd),
    /// Replay a trace against the rules from its header and check its summary.
    Validate(ValidateCmd),
}

/// Options shared by every subcommand that takes a scenario.
#[derive(Args, Debug, Clone)]
pub struct ScenarioArgs {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    /// Replace the scenario's robots by N robots placed at random on valid
    /// faces of the initial lattice.
    #[arg(long, value_name = "N")]
    pub robots: Option<usize>,
    /// The seed of the random placement (with --robots).
    #[arg(long, value_name = "S", default_value_t = 0, requires = "robots")]
    pub placement_seed: u64,
}

/// `trellis scenario`.
#[derive(Args, Debug)]
pub struct ScenarioCmd {
    /// The scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Leave out the layer drawings.
    #[arg(long)]
    pub no_layers: bool,
}

/// `trellis validate`.
#[derive(Args, Debug)]
pub struct ValidateCmd {
    /// The trace file (JSON Lines).
    pub trace: PathBuf,
}
