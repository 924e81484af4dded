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
    /// Plan a reconfiguration with the centralized A* planner and write its trace.
    Plan(PlanCmd),
    /// Run the distributed gradient-field swarm in one process and write its trace.
    Simulate(SimulateCmd),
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

pub use trellis_wire::ScenarioArgs;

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

/// `trellis plan`.
#[derive(Args, Debug)]
pub struct PlanCmd {
    /// The scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Where to write the trace (default: out/<scenario>.plan.jsonl).
    #[arg(short, long, value_name = "TRACE")]
    pub output: Option<PathBuf>,
    /// A* with an admissible heuristic: a plan of minimum makespan, or an error.
    #[arg(long)]
    pub exact: bool,
    /// Bounded mode: states explored beyond the greedy frontier before moving on.
    #[arg(long, value_name = "N", default_value_t = 2000)]
    pub expand_limit: usize,
    /// Exact mode: a plan at most W times the minimum cost (weighted A*,
    /// to a sixteenth), which proves every plan costs at least its cost / W.
    #[arg(long, value_name = "W", default_value_t = 1.0, value_parser = parse_suboptimality)]
    pub suboptimality: f64,
    /// Bounded mode: candidate actions kept per robot.
    #[arg(long, value_name = "K", default_value_t = 3)]
    pub branch: usize,
    /// Bounded mode: order states by g + W * h (1 is A* order; larger is greedier).
    #[arg(long, value_name = "W", default_value_t = 3.0)]
    pub greedy_weight: f64,
    /// Bounded mode: no second search with half the greedy weight (by default
    /// it runs within twice the first one's time, and the shorter plan wins),
    /// no planning by one-robot parts where the work falls apart, and no
    /// exact search (10 s, 256 MiB at most) where there is one robot; and
    /// no LaCAM refinement runs (`--refine-runs`).
    #[arg(long)]
    pub no_refine: bool,
    /// LaCAM's refinement runs after its first four (from 3 robots): each
    /// plans again with another tie-break of the robots' priorities, and
    /// the shortest plan wins (each is reported with the bound and ratio).
    /// At most 64: each costs about a whole run.
    #[arg(long, value_name = "N", default_value_t = trellis_planner::params::LACAM_REFINE_RUNS,
          value_parser = clap::value_parser!(u64).range(0..=64))]
    pub refine_runs: u64,
    /// The memory budget of the search (e.g. 2GiB, 512MiB).
    #[arg(long, value_name = "SIZE", default_value = "2GiB", value_parser = parse_size)]
    pub memory: usize,
    /// The heuristic: matching, com, gradient or lower-bound (exact mode uses lower-bound).
    #[arg(long, default_value = "matching")]
    pub heuristic: trellis_planner::HeuristicKind,
    /// Action weights, e.g. move=1,detach=2,attach=2 (default all 1: cost = makespan).
    #[arg(long, default_value = "")]
    pub weights: trellis_planner::Weights,
    /// Give up a search after this many expansions (the deterministic
    /// budget: the same plan on any machine).
    #[arg(long, value_name = "N")]
    pub expansions: Option<u64>,
    /// Give up a search after this many seconds: a safety stop; when it
    /// fires the plan depends on the machine's speed, and the summary says so.
    #[arg(long, value_name = "SECS")]
    pub time_limit: Option<f64>,
    /// Bounded mode: do not restrict detaches and attaches to the next voxels
    /// and cells of the compiler's safe order.
    #[arg(long)]
    pub no_order: bool,
    /// Failure rates while executing the plan, e.g. robot=0.001,connection=0.01.
    #[arg(long, default_value = "")]
    pub failures: trellis_core::FailureRates,
    /// The seed of the failure draws.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Fail robots at the start of a step, ID@STEP, comma-separated (as
    /// `trellis simulate --kill` does).
    #[arg(long, value_name = "ID@STEP", value_delimiter = ',')]
    pub kill: Vec<crate::cmd::run::KillAt>,
    /// Replan every K steps even without failures.
    #[arg(long, value_name = "K")]
    pub window: Option<usize>,
    /// Stop executing after this many steps.
    #[arg(long, value_name = "K", default_value_t = 100_000)]
    pub max_steps: u64,
    /// No progress display.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Parses a suboptimality factor: a finite number of at least 1.
pub fn parse_suboptimality(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(w) if w.is_finite() && w >= 1.0 => Ok(w),
        _ => Err(format!("`{s}`: expected a factor of at least 1, such as 1.25")),
    }
}

/// Parses `2GiB`, `512MiB`, `100MB`, `1000000`.
pub fn parse_size(s: &str) -> Result<usize, String> {
    let s = s.trim();
    let split = s.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(s.len());
    let (num, unit) = s.split_at(split);
    let n: f64 = num.parse().map_err(|_| format!("`{s}`: expected a size such as 2GiB"))?;
    let mult = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "k" | "kb" => 1e3,
        "kib" => 1024.0,
        "m" | "mb" => 1e6,
        "mib" => 1024.0 * 1024.0,
        "g" | "gb" => 1e9,
        "gib" => 1024.0 * 1024.0 * 1024.0,
        other => return Err(format!("`{s}`: unknown unit `{other}`")),
    };
    Ok((n * mult) as usize)
}

/// `trellis simulate`.
#[derive(Args, Debug)]
pub struct SimulateCmd {
    /// The scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Where to write the trace (default: out/<scenario>.simulate.jsonl).
    #[arg(short, long, value_name = "TRACE")]
    pub output: Option<PathBuf>,
    /// Seed, failures, limits and view radius.
    #[command(flatten)]
    pub sim: trellis_lattice_server::args::SimArgs,
    /// Fail robots at the start of a step, ID@STEP, comma-separated (as
    /// `trellis run --kill` kills their agents).
    #[arg(long, value_name = "ID@STEP", value_delimiter = ',')]
    pub kill: Vec<crate::cmd::run::KillAt>,
    /// Robots whose digests lie, ID:MODE, comma-separated; MODE is done
    /// (work claimed done), phantom (failed robots of no run), neighbours
    /// (live neighbours claimed failed) or all. Their moves stay honest.
    #[arg(long, value_name = "ID:MODE", value_delimiter = ',')]
    pub liars: Vec<trellis_robot_agent::liar::Liar>,
    /// The compiler's ordering: frontier, skeleton, frep, safe or auto.
    #[arg(long, default_value = "auto")]
    pub ordering: trellis_compiler::Ordering,
}
