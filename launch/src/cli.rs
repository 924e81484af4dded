//! The command line.

use clap::{Parser, Subcommand};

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
    Scenario(crate::cmd::scenario::ScenarioCmd),
    /// Replay a trace against the rules from its header and check its summary.
    Validate(crate::cmd::validate::ValidateCmd),
    /// Plan a reconfiguration with the centralized A* planner and write its trace.
    Plan(crate::cmd::plan::PlanCmd),
    /// Run the distributed gradient-field swarm in one process and write its trace.
    Simulate(crate::cmd::simulate::SimulateCmd),
    /// Run the swarm as processes over zenoh: a compiler, a lattice-server
    /// and one agent process per robot; write the trace and a summary.
    Run(crate::cmd::run::RunCmd),
    /// Write a trace's 3D replay as one self-contained HTML page, or serve it live.
    View(crate::cmd::view::ViewCmd),
    /// Reproduce the reference study's comparison: results.csv, results.md and charts.
    Experiments(crate::cmd::experiments::ExperimentsCmd),
    /// Measure: the swarm as processes (`bench run`), the planner (`bench planner`) or the
    /// in-process swarm at scale (`bench simulate`).
    Bench(crate::cmd::bench::BenchCmd),
    /// Write a run's credential files from its secret, for runs across hosts.
    Credentials(crate::cmd::credentials::CredentialsCmd),
    /// Print every message of a run's zenoh topics, decoded, one line each.
    Topics(crate::cmd::topics::TopicsCmd),
    /// A process of a run: the lattice-server (as the `lattice-server` binary).
    Server(trellis_lattice_server::process::ServerArgs),
    /// A process of a run: one robot's agent (as the `robot-agent` binary).
    Agent(trellis_robot_agent::process::AgentArgs),
    /// A process of a run: the map compiler (as the `compiler` binary).
    Compiler(trellis_compiler::process::CompilerArgs),
    /// A bare zenoh router for runs across hosts, when no zenohd is at hand.
    Router(crate::cmd::process::RouterArgs),
}
