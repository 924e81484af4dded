//! The agent process: one robot, the same [`Mind`] as the simulator,
//! behind zenoh.
//!
//! It fetches the map from the compiler's queryable, declares its liveliness
//! token (meaning: ready), and then, for every view the server publishes:
//! observes the outcome of its last step, proposes and sends its digest
//! (round 1), waits for the round-1 messages of the robots in its view and
//! in radio range, resolves right-of-pass and handoffs exactly as its
//! neighbours do, keeps the digests it heard for the next step, and
//! publishes its final action (round 2). It keeps nothing but its mind
//! (memory, belief, own guide) and the map.

use crate::{policy, Mind, WorkList};
use anyhow::anyhow;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};
use trellis_core::Robot;
use trellis_core::{Action, RobotId};
use trellis_wire::gossip::Round1Msg;
use trellis_wire::ViewMsg;
use trellis_wire::{decode, encode, IntentMsg, Keys, NetArgs, StepMsg};
use zenoh::qos::CongestionControl;
use zenoh::sample::SampleKind;

/// The options of `robot-agent` (and `trellis agent`).
#[derive(clap::Args, Debug, Clone)]
pub struct AgentArgs {
    /// The run and its endpoints.
    #[command(flatten)]
    pub net: NetArgs,
    /// The robot this process is.
    #[arg(long, value_name = "ID")]
    pub robot: RobotId,
    /// The run's seed (the robot's generator is seeded by it and the id).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// How long to wait for the router and the map, in seconds.
    #[arg(long, value_name = "SECS", default_value_t = 60)]
    pub start_timeout: u64,
    /// Fault injection: end the process abruptly, telling no one, when the
    /// view of this step arrives, as a robot dying then would. Unlike a
    /// SIGKILL from outside, which lands a step or more later when the
    /// machine is loaded, this fixes the step the robot fails at: the
    /// server sees it gone at that step (or the next one, when its
    /// liveliness goes after the step's deadline).
    #[arg(long, value_name = "STEP")]
    pub crash_at: Option<u64>,
}

/// How an agent's run ended.
#[derive(Debug)]
pub enum Exit {
    /// The server announced the end.
    Ended,
    /// The robot was cleared off the structure at this step.
    Cleared(u64),
    /// The server went away.
    ServerGone,
    /// SIGTERM or SIGINT.
    Signalled,
}

/// Runs the agent until the run ends, the server goes, or a signal comes.
pub async fn run(a: &AgentArgs) -> anyhow::Result<Exit> {
    let keys = a.net.keys().map_err(|e| anyhow!(e))?;
    let me = a.robot;
    let patience = Duration::from_secs(a.start_timeout);
    let session = trellis_wire::open(&a.net.joining(), patience)
        .await
        .map_err(|e| anyhow!("robot {me}: opening the zenoh session: {e}"))?;
    let z = |e: zenoh::Error| anyhow!("zenoh: {e}");
    let views = session.declare_subscriber(keys.view(me)).await.map_err(z)?;
    let mut intents = crate::zones::Zones::new(&session, &keys).await.map_err(z)?;
    let steps = session.declare_subscriber(keys.step()).await.map_err(z)?;
    let server = session.liveliness().declare_subscriber(keys.server_alive()).history(true).await.map_err(z)?;
    let agents = session.liveliness().declare_subscriber(keys.alives()).history(true).await.map_err(z)?;

    let fin_out = session
        .declare_publisher(keys.final_intent(me))
        .congestion_control(CongestionControl::Block)
        .await
        .map_err(z)?;

    let start = Instant::now();
    let map = trellis_compiler::process::fetch_map(&session, &keys, patience)
        .await
        .map_err(|e| anyhow!("robot {me}: {e}"))?;
    tracing::info!(
        "robot {me}: map {:016x} fetched from {} in {} ms",
        map.scenario_hash,
        keys.map(),
        start.elapsed().as_millis()
    );
    let _token = session.liveliness().declare_token(keys.alive(me)).await.map_err(z)?;

    let work = WorkList::new(&map);
    let mut mind = Mind::new(me, a.seed, &map, &work);
    // Round-1 messages by (step, robot); they may arrive before our own view.
    let mut heard: BTreeMap<(u64, RobotId), Round1Msg> = BTreeMap::new();
    let mut last: Option<(Robot, u64, Action)> = None;
    let mut round_wait = Duration::from_millis(1_000);
    let mut shutdown = trellis_wire::Shutdown::listen()?;
    let mut server_seen = false;
    let mut gone: Vec<RobotId> = Vec::new();
    let mut now = 0;
    let exit = loop {
        tokio::select! {
            v = views.recv_async() => {
                let Ok(s) = v else { break Exit::ServerGone };
                let msg: ViewMsg = match decode(&s.payload().to_bytes(), "view") {
                    Ok(v) => v,
                    Err(e) => { tracing::warn!("robot {me}: {e}"); continue }
                };
                let view = &msg.view;
                if view.me.id != me || view.t <= now {
                    tracing::warn!("robot {me}: a view of robot {} at step {} dropped", view.me.id, view.t);
                    continue;
                }
                now = view.t;
                if a.crash_at == Some(view.t) {
                    tracing::warn!("robot {me}: crashing at step {} (--crash-at)", view.t);
                    // Exit without closing the session or dropping the
                    // token: the router sees the connection drop, as for a kill.
                    std::process::exit(137);
                }
                if let Some((prev, pt, chose)) = last.take() {
                    // The outcome of our last step is the `me` of this view.
                    let chose = if pt + 1 == view.t { chose } else { Action::Wait };
                    mind.observe(&prev, &view.me, chose, &map, pt);
                }
                let (proposal, news) = mind.propose(&msg, &map, &work);
                let t = view.t;
                let first = Round1Msg { t, robot: me, action: proposal.first(), news };
                let zone = trellis_wire::keys::zone_of(view.me.body());
                session.put(keys.zone_intent(zone), encode(&first)).congestion_control(CongestionControl::Block).await.map_err(z)?;
                heard.retain(|&(ht, _), _| ht >= t);
                // Only live neighbours propose anything but `wait`; one whose
                // agent is gone is not waited for (the server fails it).
                let mut waiting: Vec<RobotId> = view.robots.iter().filter(|r| !r.failed).map(|r| r.id).collect();
                waiting.extend(msg.hears.iter().copied());
                let due = tokio::time::Instant::now() + round_wait;
                while waiting.iter().any(|id| !heard.contains_key(&(t, *id)) && !gone.contains(id)) {
                    tokio::select! {
                        s = intents.recv() => match s {
                            Some(s) => note_intent(&s, &mut heard, now),
                            None => break,
                        },
                        s = agents.recv_async() => {
                            if let Ok(s) = s { note_agent(&s, &mut gone) }
                        }
                        _ = tokio::time::sleep_until(due) => {
                            tracing::warn!("robot {me}: step {t}: round-1 intents missing; those neighbours wait");
                            break;
                        }
                    }
                }
                let local: Vec<(RobotId, Action)> = view
                    .robots
                    .iter()
                    .map(|r| (r.id, heard.get(&(t, r.id)).map_or(Action::Wait, |m| m.action)))
                    .collect();
                let fin = policy::resolve(view, &proposal, &local);
                // The neighbours' news, taken in at the next step, in id order
                // as the simulator delivers it.
                for &o in &msg.hears {
                    if let Some(m) = heard.remove(&(t, o)) {
                        if let Err(e) = mind.hear(&msg, o, m.news, &map, &work) {
                            tracing::warn!("robot {me}: {e}");
                        }
                    }
                }
                // Before the round-2 intent: see the zones module.
                let hearing = view.radius.max(msg.comm_radius.clamp(0, trellis_wire::gossip::MAX_COMM_RADIUS));
                intents.follow(&session, &keys, view.me.body(), hearing).await.map_err(z)?;
                fin_out.put(encode(&IntentMsg { t, round: 2, robot: me, action: fin })).await.map_err(z)?;
                last = Some((view.me, t, fin));
            }
            s = intents.recv() => {
                if let Some(s) = s { note_intent(&s, &mut heard, now) }
            }
            s = agents.recv_async() => {
                if let Ok(s) = s { note_agent(&s, &mut gone) }
            }
            s = steps.recv_async() => {
                let Ok(s) = s else { break Exit::ServerGone };
                match decode::<StepMsg>(&s.payload().to_bytes(), "step") {
                    Ok(StepMsg::Begin { scenario_hash, deadline_ms, .. }) => {
                        if scenario_hash != map.scenario_hash {
                            return Err(anyhow!(
                                "robot {me}: the server runs scenario {scenario_hash:016x}, the map is of {:016x}",
                                map.scenario_hash
                            ));
                        }
                        round_wait = Duration::from_millis(deadline_ms / 2);
                    }
                    Ok(StepMsg::End(_)) => break Exit::Ended,
                    Ok(StepMsg::Cleared { t, robots }) if robots.contains(&me) => break Exit::Cleared(t),
                    Ok(StepMsg::Cleared { .. }) => {}
                    Err(e) => tracing::warn!("robot {me}: {e}"),
                }
            }
            s = server.recv_async() => {
                let Ok(s) = s else { break Exit::ServerGone };
                match s.kind() {
                    SampleKind::Put => server_seen = true,
                    SampleKind::Delete if server_seen => break Exit::ServerGone,
                    SampleKind::Delete => {}
                }
            }
            _ = shutdown.recv() => break Exit::Signalled,
        }
    };
    if let Exit::Cleared(t) = exit {
        tracing::info!("robot {me}: failed, and cleared off the structure at step {t}: leaving");
    }
    drop(_token);
    session.close().await.map_err(z)?;
    Ok(exit)
}

/// Tracks which agents went away (an agent that comes back is live again).
fn note_agent(s: &zenoh::sample::Sample, gone: &mut Vec<RobotId>) {
    let Some(id) = Keys::robot_of(s.key_expr().as_str()) else { return };
    gone.retain(|&g| g != id);
    if s.kind() == SampleKind::Delete {
        gone.push(id);
    }
}

/// Keeps a round-1 message (the first one of a robot in a step).
/// Only this step's and the next one's are kept (`now`: the step of the
/// last view), so what is kept stays bounded by the robots of two steps.
fn note_intent(s: &zenoh::sample::Sample, heard: &mut BTreeMap<(u64, RobotId), Round1Msg>, now: u64) {
    match decode::<Round1Msg>(&s.payload().to_bytes(), "round-1 intent") {
        Ok(i) if i.t >= now && i.t <= now + 1 => {
            heard.entry((i.t, i.robot)).or_insert(i);
        }
        Ok(_) => {}
        Err(e) => tracing::warn!("{}: {e}", s.key_expr()),
    }
}

/// The agent process, from its parsed options to its exit status (the
/// `robot-agent` binary and `trellis agent`).
pub fn main(a: &AgentArgs) -> std::process::ExitCode {
    trellis_wire::run_process(1, run(a), |_| std::process::ExitCode::SUCCESS)
}
