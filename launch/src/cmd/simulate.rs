//! `trellis simulate`: the distributed swarm in one process.

use anyhow::Context;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;
use trellis_core::{Header, TraceFile};
use trellis_simulator::simulate;
use trellis_wire::ScenarioArgs;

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
    pub liars: Vec<trellis_core::Liar>,
    /// The compiler's ordering: frontier, skeleton, frep, safe or auto.
    #[arg(long, default_value = "auto")]
    pub ordering: trellis_compiler::Ordering,
}

/// Runs the subcommand.
pub fn run(a: &SimulateCmd) -> anyhow::Result<ExitCode> {
    let s = super::load_scenario(&a.scenario)?;
    let t0 = Instant::now();
    let map = trellis_compiler::compile(&s, a.ordering);
    let compile_ms = t0.elapsed().as_millis();
    let mut p = a.sim.params();
    p.check().map_err(|e| anyhow::anyhow!(e))?;
    p.kills = super::kills(&s, &a.kill)?;
    if let Some(l) = a.liars.iter().find(|l| s.robots.iter().all(|r| r.id != l.robot)) {
        anyhow::bail!("--liars {}: the scenario has no robot {}", l.robot, l.robot);
    }
    p.liars.clone_from(&a.liars);
    let p = &p;
    let output = super::trace_path(a.output.as_deref(), &s, "simulate");
    trellis_core::trace::create_parent(&output)?;
    let mut params = serde_json::json!({
        "ordering": map.ordering, "radius": p.radius, "failures": p.failures,
        "information": p.information, "comm_radius": p.comm_radius,
        "max_steps": p.max_steps, "stall_steps": p.stall_steps, "map_hash": map.scenario_hash,
    });
    if !p.kills.is_empty() {
        params["kills"] = serde_json::json!(p.kills);
    }
    if !p.liars.is_empty() {
        params["liars"] = p.liars.iter().map(|l| serde_json::json!({"robot": l.robot, "lie": l.lie})).collect();
    }
    let header = Header::new(s.to_file(), "gradient", params, p.seed);
    let mut trace = TraceFile::create(&output, &header).with_context(|| output.display().to_string())?;
    let mut io_err = None;
    let out = simulate(&s, &map, p, &mut |rec| {
        if io_err.is_none() {
            io_err = trace.step(rec).err();
        }
    });
    if let Some(e) = io_err {
        return Err(anyhow::anyhow!("{}: {e}", output.display()));
    }
    let mut summary = out.summary;
    summary.wall_ms = t0.elapsed().as_millis() as u64;
    trace.commit(&summary).with_context(|| output.display().to_string())?;
    println!(
        "{}: {} in {} steps with {} (distance {}, {}, {} failed, {} cleared, {}, \
         {}); information {}, ordering {:?}, compiled in {} ms, {} ms in all; trace {}",
        s.name,
        if summary.complete { "complete" } else { "NOT complete" },
        summary.makespan,
        super::count(s.robots.len() as u64, "robot"),
        summary.distance,
        super::count(summary.handoffs, "handoff"),
        out.failed,
        summary.cleared,
        super::count(summary.waits, "wait"),
        super::count(summary.failed_actions, "failed action"),
        p.information,
        map.ordering,
        compile_ms,
        summary.wall_ms,
        output.display()
    );
    if !out.suspicion.contradicted.is_empty() {
        println!("{}", super::suspicion_line(&out.suspicion));
    }
    if let Some(why) = out.stopped {
        eprintln!("error: {}: {why}", s.name);
        return Ok(ExitCode::FAILURE);
    }
    Ok(ExitCode::SUCCESS)
}
