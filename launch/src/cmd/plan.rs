//! `trellis plan`: the centralized planner, executed in the simulator.

use crate::cli::PlanCmd;
use anyhow::Context;
use std::process::ExitCode;
use std::time::{Duration, Instant};
use trellis_core::{Header, TraceFile};
use trellis_planner::replan::{execute, ExecParams};
use trellis_planner::{Mode, SearchParams};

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
