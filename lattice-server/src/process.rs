//! The lattice-server process: the [`Authority`] behind zenoh.
//!
//! One step: announce on `step`, publish every live robot's view, collect
//! round-2 intents until every live agent answered or the deadline passed (a
//! missing intent is `wait`), commit through the authority, append the trace
//! line, publish `events`. Robots whose liveliness token disappears fail at
//! the next commit; so do robots that miss `missed_steps` deadlines in a row.

use crate::authority::Authority;
use anyhow::{anyhow, Context};
use rustc_hash::{FxHashMap, FxHashSet};
use serde::Serialize;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use trellis_core::{Action, Header, RobotAction, RobotId, Summary, TraceFile};
use trellis_wire::{decode, encode, EndMsg, EventsMsg, IntentMsg, Keys, NetArgs, ScenarioArgs, StateMsg, StepMsg};
use zenoh::qos::CongestionControl;
use zenoh::sample::SampleKind;

/// How long a step waits for intents when told nothing, in milliseconds.
pub const DEFAULT_STEP_TIMEOUT_MS: u64 = 2_000;

/// The options of `lattice-server` (and `trellis server`).
#[derive(clap::Args, Debug, Clone)]
pub struct ServerArgs {
    /// The scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The run and its endpoints.
    #[command(flatten)]
    pub net: NetArgs,
    /// Where to write the trace.
    #[arg(short, long, value_name = "TRACE", default_value = "out/run.jsonl")]
    pub output: PathBuf,
    /// Seed, failures, limits and view radius.
    #[command(flatten)]
    pub sim: crate::args::SimArgs,
    /// How long a step waits for intents, in milliseconds.
    #[arg(long, value_name = "MS", default_value_t = DEFAULT_STEP_TIMEOUT_MS)]
    pub step_timeout_ms: u64,
    /// A robot that misses this many deadlines in a row is declared failed.
    #[arg(long, value_name = "K", default_value_t = 3)]
    pub missed_steps: u32,
    /// How long to wait for the map and for every agent before step 1, in seconds.
    #[arg(long, value_name = "SECS", default_value_t = 60)]
    pub start_timeout: u64,
}

/// What a finished run reports (one JSON line on the server's stdout).
#[derive(Clone, Debug, Serialize)]
pub struct RunReport {
    /// The run's name.
    pub run: String,
    /// The trace written.
    pub trace: String,
    /// Why it stopped before completing, if it did.
    pub stopped: Option<String>,
    /// The summary line of the trace.
    pub summary: Summary,
    /// Robots.
    pub robots: usize,
    /// Steps committed per second of the step loop.
    pub steps_per_s: f64,
    /// Median wall time of one step, in milliseconds.
    pub step_ms_p50: f64,
    /// 99th percentile of the wall time of one step, in milliseconds.
    pub step_ms_p99: f64,
    /// Robots declared failed because their agent went away: (robot, step,
    /// milliseconds from the loss of its token to the commit that recorded it).
    pub lost: Vec<(RobotId, u64, u64)>,
    /// Robots that failed during the run, drawn or lost (cleared ones included).
    pub failed: usize,
    /// Robots cleared off the structure: (robot, step).
    pub cleared: Vec<(RobotId, u64)>,
    /// Steps that ended at the deadline with intents missing.
    pub late_steps: u64,
}

/// Runs the server until the run ends.
pub async fn serve(a: &ServerArgs) -> anyhow::Result<RunReport> {
    a.sim.params().check().map_err(|e| anyhow!(e))?;
    let scenario = a.scenario.load()?;
    let keys = a.net.keys().map_err(|e| anyhow!(e))?;
    let hash = trellis_compiler::map::scenario_hash(&scenario);
    let session = trellis_wire::open(&a.net.hosting(), Duration::from_secs(a.start_timeout))
        .await
        .map_err(|e| anyhow!("opening the zenoh session: {e}"))?;
    let z = |e: zenoh::Error| anyhow!("zenoh: {e}");
    let _token = session.liveliness().declare_token(keys.server_alive()).await.map_err(z)?;
    let alive_sub = session.liveliness().declare_subscriber(keys.alives()).history(true).await.map_err(z)?;
    let intents = session.declare_subscriber(keys.final_intents()).await.map_err(z)?;
    let state_q = session.declare_queryable(keys.state()).await.map_err(z)?;

    let ids: Vec<RobotId> = scenario.robots.iter().map(|r| r.id).collect();
    let mut views = FxHashMap::default();
    for &id in &ids {
        let p =
            session.declare_publisher(keys.view(id)).congestion_control(CongestionControl::Block).await.map_err(z)?;
        views.insert(id, p);
    }
    let step_pub =
        session.declare_publisher(keys.step()).congestion_control(CongestionControl::Block).await.map_err(z)?;
    let events_pub =
        session.declare_publisher(keys.events()).congestion_control(CongestionControl::Block).await.map_err(z)?;

    // The map tells which ordering the compiler chose, and proves it was
    // compiled from the same scenario.
    let start = Instant::now();
    let patience = Duration::from_secs(a.start_timeout);
    let map = trellis_compiler::process::fetch_map(&session, &keys, patience).await?;
    if map.scenario_hash != hash {
        return Err(anyhow!(
            "the compiler serves a map of another scenario (hash {:016x}, expected {hash:016x})",
            map.scenario_hash
        ));
    }

    let mut auth = Authority::new(scenario.clone(), &map, a.sim.failures, a.sim.seed, a.sim.radius)
        .inform(a.sim.information, a.sim.comm_radius);

    // Every robot's agent must be up (its token declared once it has the
    // map and its subscriptions) before step 1, or the seeded run would not
    // be the simulator's.
    let mut alive: FxHashSet<RobotId> = FxHashSet::default();
    let mut lost_at: FxHashMap<RobotId, Instant> = FxHashMap::default();
    // Robots cleared off the structure: out of the run for good, whatever
    // their agents' tokens do.
    let mut cleared: FxHashSet<RobotId> = FxHashSet::default();
    let mut cleared_report: Vec<(RobotId, u64)> = Vec::new();
    while ids.iter().any(|id| !alive.contains(id)) {
        let left = patience.saturating_sub(start.elapsed());
        match tokio::time::timeout(left, alive_sub.recv_async()).await {
            Ok(Ok(s)) => note_liveliness(&s, &mut alive, &mut lost_at, &cleared),
            Ok(Err(_)) => return Err(anyhow!("the liveliness subscription closed")),
            Err(_) => break,
        }
    }
    let absent: Vec<RobotId> = ids.iter().copied().filter(|id| !alive.contains(id)).collect();
    if !absent.is_empty() {
        tracing::warn!("agents of robots {absent:?} never came up; they fail at step 1");
        for &id in &absent {
            lost_at.insert(id, Instant::now());
        }
    }
    tracing::info!(
        "run {}: {} agents up after {} ms; map ordering {:?}",
        keys.run(),
        alive.len(),
        start.elapsed().as_millis(),
        map.ordering
    );

    trellis_core::trace::create_parent(&a.output)?;
    let params = serde_json::json!({
        "runtime": "zenoh", "ordering": map.ordering, "radius": a.sim.radius, "failures": a.sim.failures,
        "information": a.sim.information, "comm_radius": a.sim.comm_radius,
        "max_steps": a.sim.max_steps, "stall_steps": a.sim.stall_steps, "map_hash": map.scenario_hash,
        "step_timeout_ms": a.step_timeout_ms,
    });
    let header = Header::new(scenario.to_file(), "gradient", params, a.sim.seed);
    let mut trace = TraceFile::create(&a.output, &header).with_context(|| a.output.display().to_string())?;

    let mut shutdown = trellis_wire::Shutdown::listen()?;
    let deadline = Duration::from_millis(a.step_timeout_ms);
    let mut missed: FxHashMap<RobotId, u32> = FxHashMap::default();
    let mut step_ms: Vec<f64> = Vec::new();
    let mut lost_report = Vec::new();
    let mut late_steps = 0;
    let loop_start = Instant::now();
    let mut stopped = None;
    let mut finals: FxHashMap<RobotId, Action> = FxHashMap::default();
    while !auth.is_complete() {
        if let Some(why) = auth.stop_reason(a.sim.max_steps, a.sim.stall_steps) {
            stopped = Some(why);
            break;
        }
        let t0 = Instant::now();
        let t = auth.t() + 1;
        step_pub
            .put(encode(&StepMsg::Begin { t, deadline_ms: a.step_timeout_ms, scenario_hash: hash }))
            .await
            .map_err(z)?;
        for v in auth.views() {
            if alive.contains(&v.view.me.id) {
                views[&v.view.me.id].put(encode(&v)).await.map_err(z)?;
            }
        }
        finals.clear();
        let due = tokio::time::Instant::now() + deadline;
        let mut interrupted = false;
        while alive.iter().any(|id| !finals.contains_key(id)) {
            tokio::select! {
                s = intents.recv_async() => {
                    let Ok(s) = s else { break };
                    match decode::<IntentMsg>(&s.payload().to_bytes(), "intent") {
                        Ok(i) if i.t == t && i.round == 2 && Keys::robot_of(s.key_expr().as_str()) == Some(i.robot) => {
                            finals.insert(i.robot, i.action);
                        }
                        Ok(_) => {}
                        Err(e) => tracing::warn!("{}: {e}", s.key_expr()),
                    }
                }
                s = alive_sub.recv_async() => {
                    if let Ok(s) = s {
                        note_liveliness(&s, &mut alive, &mut lost_at, &cleared);
                    }
                }
                q = state_q.recv_async() => {
                    if let Ok(q) = q {
                        let c = auth.configuration();
                        let m = StateMsg {
                            t: auth.t(),
                            bounds: *c.lattice.bounds(),
                            cells: c.lattice.iter().collect(),
                            robots: c.robots().to_vec(),
                            complete: auth.is_complete(),
                        };
                        if let Err(e) = q.reply(q.key_expr().clone(), encode(&m)).await {
                            tracing::warn!("state reply: {e}");
                        }
                    }
                }
                _ = tokio::time::sleep_until(due) => break,
                _ = shutdown.recv() => { interrupted = true; break }
            }
        }
        if interrupted {
            stopped = Some(format!("interrupted at t={}", auth.t()));
            break;
        }
        let missing: Vec<RobotId> = alive.iter().copied().filter(|id| !finals.contains_key(id)).collect();
        if !missing.is_empty() {
            late_steps += 1;
        }
        let mut lost: Vec<RobotId> = lost_at.keys().copied().collect();
        for &id in &ids {
            let m = missed.entry(id).or_default();
            if missing.contains(&id) {
                *m += 1;
                if *m >= a.missed_steps && !lost.contains(&id) {
                    tracing::warn!("robot {id} missed {} deadlines: declared failed", a.missed_steps);
                    alive.remove(&id);
                    lost_at.insert(id, Instant::now());
                    lost.push(id);
                }
            } else {
                *m = 0;
            }
        }
        lost.sort_unstable();
        let mut requested: Vec<RobotAction> = finals
            .iter()
            .filter(|(id, act)| **act != Action::Wait && !lost.contains(id))
            .map(|(&id, &act)| RobotAction::new(id, act))
            .collect();
        requested.sort_by_key(|r| r.robot);
        let (rec, rejected) = auth.commit_with(&requested, &lost);
        for id in lost.drain(..) {
            if let Some(at) = lost_at.remove(&id) {
                lost_report.push((id, rec.t, at.elapsed().as_millis() as u64));
            }
        }
        let gone = auth.last_cleared().to_vec();
        for &id in &gone {
            alive.remove(&id);
            lost_at.remove(&id);
            cleared.insert(id);
            cleared_report.push((id, rec.t));
        }
        let line = serde_json::to_string(&rec).expect("steps serialise");
        trace.step(&rec).and_then(|_| trace.flush()).with_context(|| a.output.display().to_string())?;
        let ev = EventsMsg {
            t: rec.t,
            record: line,
            rejected: rejected.iter().map(|r| (r.robot, r.action, r.rule)).collect(),
            lost: lost_report.iter().filter(|l| l.1 == rec.t).map(|l| l.0).collect(),
            missing,
            complete: auth.is_complete(),
        };
        events_pub.put(encode(&ev)).await.map_err(z)?;
        if !gone.is_empty() {
            step_pub.put(encode(&StepMsg::Cleared { t: rec.t, robots: gone })).await.map_err(z)?;
        }
        step_ms.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    let loop_s = loop_start.elapsed().as_secs_f64();
    let mut summary = auth.metrics().summary(0);
    summary.wall_ms = start.elapsed().as_millis() as u64;
    let end = EndMsg { t: auth.t(), stopped: stopped.clone(), summary };
    step_pub.put(encode(&StepMsg::End(end))).await.map_err(z)?;
    trace.commit(&summary).with_context(|| a.output.display().to_string())?;
    // Let the end announcement reach everyone before the router goes.
    tokio::time::sleep(Duration::from_millis(100)).await;
    session.close().await.map_err(z)?;
    step_ms.sort_by(f64::total_cmp);
    let pct = |p: f64| step_ms.get(((step_ms.len() as f64 - 1.0) * p).round() as usize).copied().unwrap_or(0.0);
    Ok(RunReport {
        run: keys.run().to_string(),
        trace: a.output.display().to_string(),
        stopped,
        summary,
        robots: ids.len(),
        steps_per_s: if loop_s > 0.0 { step_ms.len() as f64 / loop_s } else { 0.0 },
        step_ms_p50: pct(0.5),
        step_ms_p99: pct(0.99),
        lost: lost_report,
        failed: auth.failed(),
        cleared: cleared_report,
        late_steps,
    })
}

/// Tracks the agents' liveliness tokens (those of cleared robots no longer count).
fn note_liveliness(
    s: &zenoh::sample::Sample,
    alive: &mut FxHashSet<RobotId>,
    lost_at: &mut FxHashMap<RobotId, Instant>,
    cleared: &FxHashSet<RobotId>,
) {
    let Some(id) = Keys::robot_of(s.key_expr().as_str()).filter(|id| !cleared.contains(id)) else { return };
    match s.kind() {
        SampleKind::Put => {
            alive.insert(id);
        }
        SampleKind::Delete => {
            if alive.remove(&id) {
                tracing::warn!("agent of robot {id} is gone");
                lost_at.insert(id, Instant::now());
            }
        }
    }
}

/// The server process, from its parsed options to its exit status (the
/// `lattice-server` binary and `trellis server`): the report as one JSON
/// line on stdout, status 0 when the run completed, 1 otherwise.
pub fn main(a: &ServerArgs) -> std::process::ExitCode {
    trellis_wire::run_process(2, serve(a), |rep| {
        println!("{}", serde_json::to_string(&rep).expect("reports serialise"));
        if rep.summary.complete {
            std::process::ExitCode::SUCCESS
        } else {
            std::process::ExitCode::FAILURE
        }
    })
}
