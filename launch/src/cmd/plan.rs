//! `trellis plan`: the centralized planner, executed in the simulator.

use anyhow::Context;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};
use trellis_core::{Header, TraceFile};
use trellis_planner::replan::{execute, ExecParams};
use trellis_planner::{Mode, SearchParams};
use trellis_wire::ScenarioArgs;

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

/// Runs the subcommand.
pub fn run(a: &PlanCmd) -> anyhow::Result<ExitCode> {
    let s = super::load_scenario(&a.scenario)?;
    let search = SearchParams {
        mode: if a.exact { Mode::Exact } else { Mode::Bounded { expand_limit: a.expand_limit.max(1) } },
        heuristic: a.heuristic,
        weights: a.weights,
        // The budget is the whole process's: what it holds before the
        // search (the scenario, the program) comes off it, and a sixteenth
        // for what the allocator keeps of blocks the search has freed. The
        // holding is rounded up to whole 8 MiB, so that a few pages more or
        // less at the start do not change the budget, and with it the plan.
        memory: a.memory.saturating_sub(held_before_search() + a.memory / 16),
        branch: a.branch,
        weight: a.greedy_weight,
        suboptimality: a.suboptimality,
        expansions: a.expansions,
        time_limit: a.time_limit.map(Duration::from_secs_f64),
        ordered: !a.no_order,
        refine: !a.no_refine,
        refine_runs: a.refine_runs,
    };
    let kills = super::kills(&s, &a.kill)?;
    let params =
        ExecParams { search, failures: a.failures, kills, seed: a.seed, window: a.window, max_steps: a.max_steps };
    let t0 = Instant::now();
    let pb = super::spinner(a.quiet);
    let quiet = a.quiet;
    let mut show = |p: &trellis_planner::Progress| match (p.improved, &pb) {
        // On stderr, spinner or not: the refinement's record, bound and ratio.
        // Above the spinner, a line of its own.
        (Some((cost, bound)), Some(pb)) => pb.println(improved(cost, bound, t0.elapsed())),
        (Some((cost, bound)), None) if !quiet => eprintln!("{}", improved(cost, bound, t0.elapsed())),
        (None, Some(pb)) => {
            pb.set_message(format!("{} nodes expanded, best {}", p.expanded, p.best));
            pb.tick();
        }
        _ => {}
    };
    let exec = execute(&s, &params, &mut show).with_context(|| format!("{}: planning failed", s.name))?;
    if let Some(pb) = pb {
        pb.finish_and_clear();
    }
    let mut summary = exec.summary;
    summary.wall_ms = t0.elapsed().as_millis() as u64;
    let output = super::trace_path(a.output.as_deref(), &s, "plan");
    trellis_core::trace::create_parent(&output)?;
    let mut header_params = serde_json::json!({
        "search": params.search, "failures": params.failures, "window": params.window,
    });
    if !params.kills.is_empty() {
        header_params["kills"] = serde_json::json!(params.kills);
    }
    let header = Header::new(s.to_file(), "astar", header_params, a.seed);
    let mut trace = TraceFile::create(&output, &header).with_context(|| output.display().to_string())?;
    for r in &exec.records {
        trace.step(r).with_context(|| output.display().to_string())?;
    }
    trace.commit(&summary).with_context(|| output.display().to_string())?;
    let first = &exec.searches[0];
    let expanded: u64 = exec.searches.iter().map(|s| s.expanded).sum();
    let generated: u64 = exec.searches.iter().map(|s| s.generated).sum();
    let search_ms: u64 = exec.searches.iter().map(|s| s.wall_ms).sum::<u64>().max(1);
    let peak = exec.searches.iter().map(|s| s.peak_memory).max().unwrap_or(0);
    let replans = exec.searches.len() - 1;
    println!(
        "{}: {} in {} steps (distance {}, {}, {}, {}{}); {} ({}), {} nodes expanded ({} generated) at {:.0} \
         nodes/s, peak search memory {:.1} MiB; {} by {}, cost {}{}{} against a lower bound of {} ({}); trace {}",
        s.name,
        if summary.complete { "complete" } else { "NOT complete" },
        summary.makespan,
        summary.distance,
        super::counted(summary.detaches, "detach", "detaches"),
        super::counted(summary.attaches, "attach", "attaches"),
        super::count(summary.waits, "wait"),
        failed_and_cleared(&exec.records, summary.cleared),
        super::counted(exec.searches.len() as u64, "search", "searches"),
        super::count(replans as u64, "replan"),
        expanded,
        generated,
        expanded as f64 * 1000.0 / search_ms as f64,
        peak as f64 / (1024.0 * 1024.0),
        if replans == 0 { "plan" } else { "first plan" },
        first.engine.name(),
        first.cost,
        if first.by_parts { " (by parts)" } else { "" },
        restarts(&first.plans),
        first.lower_bound,
        if first.proven_optimal { "proven optimal" } else { "not proven optimal" },
        output.display(),
    );
    if exec.searches.iter().any(|s| s.timed_out) {
        eprintln!(
            "warning: the time limit stopped a search: this plan depends on the machine's speed (budgets in \
             expansions, --expansions, do not)"
        );
    }
    if let Some(why) = &exec.stopped {
        eprintln!("error: {why}");
        return Ok(ExitCode::FAILURE);
    }
    Ok(ExitCode::SUCCESS)
}

/// The robots that failed in `records` and how many were cleared, as the
/// summary line says them ("" when none failed).
fn failed_and_cleared(records: &[trellis_core::StepRecord], cleared: u64) -> String {
    let failed: Vec<String> = records
        .iter()
        .flat_map(|r| &r.events)
        .filter_map(|e| match e {
            trellis_core::Event::RobotFailed { robot } => Some(robot.to_string()),
            _ => None,
        })
        .collect();
    if failed.is_empty() {
        return String::new();
    }
    let robots = if failed.len() == 1 { "robot" } else { "robots" };
    format!("; {robots} {} failed, {cleared} cleared", failed.join(", "))
}

/// LaCAM's complete plans in the order its restarts found them, where
/// there was more than one: how the anytime refinement went.
fn restarts(plans: &[u64]) -> String {
    if plans.len() < 2 {
        return String::new();
    }
    let costs: Vec<String> = plans.iter().map(u64::to_string).collect();
    format!(" (LaCAM's restarts planned {})", costs.join(", "))
}

/// The process's resident memory, rounded up to a multiple of 8 MiB.
fn held_before_search() -> usize {
    const QUANTUM: usize = 8 << 20;
    (super::rss_kib(std::process::id()) as usize * 1024).div_ceil(QUANTUM) * QUANTUM
}

/// The line for a plan that anytime refinement made shorter.
fn improved(cost: u64, bound: u64, elapsed: Duration) -> String {
    let ratio = if bound > 0 { format!("{:.2} times", cost as f64 / bound as f64) } else { "unknown".into() };
    format!(
        "LaCAM: a plan of cost {cost} after {:.1} s (lower bound {bound}, ratio {ratio}); the summary names the plan kept",
        elapsed.as_secs_f64()
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use trellis_core::{Event, StepRecord};

    #[test]
    fn the_summary_names_the_robots_that_failed_and_the_progress_line_its_engine() {
        let rec = |t, events| StepRecord { t, actions: vec![], events };
        let none = [rec(1, vec![])];
        assert_eq!(failed_and_cleared(&none, 0), "");
        let two = [rec(3, vec![Event::RobotFailed { robot: 1 }]), rec(9, vec![Event::RobotFailed { robot: 4 }])];
        assert_eq!(failed_and_cleared(&two[..1], 1), "; robot 1 failed, 1 cleared");
        assert_eq!(failed_and_cleared(&two, 2), "; robots 1, 4 failed, 2 cleared");
        let line = improved(16, 8, Duration::from_millis(10));
        assert!(line.starts_with("LaCAM: a plan of cost 16") && line.contains("the summary names the plan kept"));
    }
}
