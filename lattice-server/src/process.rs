//! The lattice-server process: the [`Authority`] behind zenoh.
//!
//! One step: announce on `step` (the server's first step only), publish
//! every live robot's view, collect round-2 intents until every live agent
//! answered or the deadline passed (a missing intent is `wait`), commit
//! through the authority, append the trace line, publish `events`. Robots
//! whose liveliness token disappears fail at the next commit; so do robots
//! that miss `missed_steps` deadlines in a row.

use crate::authority::Authority;
use crate::resend::Asks;
use crate::roster::Roster;
use anyhow::{anyhow, Context};
use rustc_hash::FxHashMap;
use serde::Serialize;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use trellis_compiler::GradientMap;
use trellis_core::Scenario;
use trellis_core::{Action, Header, RobotAction, RobotId, Summary, TraceFile};
use trellis_wire::{
    decode, encode, AuthArgs, EndMsg, EventsMsg, Guard, Identity, IntentMsg, Keys, NetArgs, Reject, ScenarioArgs,
    StateMsg, StepMsg, WaitingMsg,
};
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
    /// Its credential.
    #[command(flatten)]
    pub auth: AuthArgs,
    /// As the run's router, admit only the processes in this zenoh user
    /// dictionary (`user:password` lines; the launcher and `trellis
    /// credentials` write it).
    #[arg(long, value_name = "FILE")]
    pub zenoh_users: Option<PathBuf>,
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
    /// Write each step to the trace without waiting for the disk (fsync):
    /// a crash of the machine may then lose the last steps. For measuring
    /// what the wait costs.
    #[arg(long)]
    pub no_fsync: bool,
    /// Go on with the run whose trace this is (its `.partial` log, cut
    /// short when the server died): the state is rebuilt from the log and
    /// the run continues with the next step, written to the same trace
    /// (which replaces --output). The other options must be the run's.
    #[arg(long, value_name = "TRACE")]
    pub resume: Option<PathBuf>,
    /// How long to wait for the map and for every agent before step 1, in seconds.
    #[arg(long, value_name = "SECS", default_value_t = trellis_wire::args::DEFAULT_START_TIMEOUT_S)]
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
    /// Steps in which the server sent views again because an intent was
    /// late (a lost message costs a resend: see `resend`).
    pub asking_steps: u64,
    /// Views sent again, over the run.
    pub views_sent_again: u64,
    /// Messages the server turned away, by kind.
    pub rejected: std::collections::BTreeMap<&'static str, u64>,
    /// When resumed: the steps its log held.
    pub resumed_after: Option<u64>,
}

/// The views of one step as they went out, to be sent again.
struct Announced {
    /// Each robot's view message and seal.
    views: FxHashMap<RobotId, (Vec<u8>, Option<Vec<u8>>)>,
    /// Whom each robot waits for in round 1: the live robots in its view
    /// and those in radio range.
    waits_for: FxHashMap<RobotId, Vec<RobotId>>,
    /// When the last view went out.
    at: tokio::time::Instant,
}

impl Default for Announced {
    fn default() -> Self {
        Announced { views: FxHashMap::default(), waits_for: FxHashMap::default(), at: tokio::time::Instant::now() }
    }
}

/// One step being collected.
struct Collecting<'a> {
    t: u64,
    auth: &'a Authority,
    sent: &'a Announced,
}

/// How the run's steps went for asking again.
#[derive(Default)]
struct Asking {
    /// How long a step's intents take to arrive.
    typical: crate::resend::Typical,
    /// Views sent again, over the run.
    views: u64,
    /// Steps in which the server asked again.
    steps: u64,
}

/// What the server says and hears on zenoh in one run.
struct Net {
    session: zenoh::Session,
    keys: Keys,
    alive: zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    intents: zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    state: zenoh::query::Queryable<zenoh::handlers::FifoChannelHandler<zenoh::query::Query>>,
    views: FxHashMap<RobotId, zenoh::pubsub::Publisher<'static>>,
    step: zenoh::pubsub::Publisher<'static>,
    events: zenoh::pubsub::Publisher<'static>,
    /// Its seal and checks.
    guard: Guard,
    /// Every other process of the run, for what all of them read.
    everyone: Vec<Identity>,
    /// How asking again went.
    asking: Asking,
    /// The server's own liveliness token, held for the run.
    _token: zenoh::liveliness::LivelinessToken,
}

fn z(e: zenoh::Error) -> anyhow::Error {
    anyhow!("zenoh: {e}")
}

impl Net {
    /// Opens the session and declares everything the server uses.
    async fn open(a: &ServerArgs, keys: &Keys, ids: &[RobotId], guard: Guard) -> anyhow::Result<Self> {
        let mut login = a.net.login(&guard);
        if let (Some(c), trellis_wire::Endpoints::Listen(_)) = (guard.credential(), a.net.hosting()) {
            // The run's router: it admits the run's processes only, and
            // lets each say only what is its to say.
            let users = a.zenoh_users.clone();
            let need = || anyhow!("--zenoh-users FILE is required to host a run with credentials");
            login.dictionary = Some(users.ok_or_else(need)?);
            let who: Vec<Identity> = c.publics().identities().collect();
            login.acl = Some(trellis_wire::acl::access_control(keys, &who));
        }
        let session = trellis_wire::open(&a.net.hosting(), &login, Duration::from_secs(a.start_timeout))
            .await
            .map_err(|e| anyhow!("opening the zenoh session: {e}"))?;
        let _token = session.liveliness().declare_token(keys.server_alive()).await.map_err(z)?;
        let alive = session.liveliness().declare_subscriber(keys.alives()).history(true).await.map_err(z)?;
        let intents = session.declare_subscriber(keys.to_server()).await.map_err(z)?;
        let state = session.declare_queryable(keys.state()).await.map_err(z)?;
        let publisher = |key: String| {
            let s = session.clone();
            async move { s.declare_publisher(key).congestion_control(CongestionControl::Block).await.map_err(z) }
        };
        let mut views = FxHashMap::default();
        for &id in ids {
            views.insert(id, publisher(keys.view(id)).await?);
        }
        let step = publisher(keys.step()).await?;
        let events = publisher(keys.events()).await?;
        let everyone = guard
            .credential()
            .map(|c| c.publics().identities().filter(|&w| w != Identity::Server).collect())
            .unwrap_or_default();
        let (keys, session) = (keys.clone(), session.clone());
        let asking = Asking::default();
        Ok(Net { session, keys, alive, intents, state, views, step, events, guard, everyone, asking, _token })
    }

    /// Puts `m` on `p` for every process of the run: paired with each
    /// while they are few enough, signed when they are more (every agent
    /// reads this every step, and a tag checks in about a microsecond, a
    /// signature in tens).
    async fn put<T: Serialize>(&self, p: &zenoh::pubsub::Publisher<'static>, m: &T) -> anyhow::Result<()> {
        let bytes = encode(m);
        let seal = self.guard.seal_for(&self.everyone, p.key_expr().as_str(), &bytes);
        p.put(bytes).attachment(seal).await.map_err(z)
    }

    /// Waits until every robot's agent is up (its token declared once it
    /// has the map and its subscriptions), for at most `patience`: step 1
    /// must find them all, or the seeded run would not be the simulator's.
    /// The agents still absent then fail at step 1.
    async fn await_agents(&mut self, roster: &mut Roster, patience: Duration) -> anyhow::Result<()> {
        let until = tokio::time::Instant::now() + patience;
        while !roster.all_up() {
            match tokio::time::timeout_at(until, self.alive.recv_async()).await {
                Ok(Ok(s)) => note_liveliness(&s, roster, &mut self.guard),
                Ok(Err(_)) => return Err(anyhow!("the liveliness subscription closed")),
                Err(_) => break,
            }
        }
        let absent = roster.give_up_on_absent();
        if !absent.is_empty() {
            tracing::warn!("agents of robots {absent:?} never came up; they fail at step 1");
        }
        Ok(())
    }

    /// Announces the step (`begin`, at the server's first step) and sends
    /// every robot whose agent is up its view. Returns what it sent, to be
    /// sent again should the robot's answer be missing.
    async fn announce(
        &self,
        auth: &mut Authority,
        roster: &Roster,
        begin: Option<&StepMsg>,
    ) -> anyhow::Result<Announced> {
        if let Some(begin) = begin {
            self.put(&self.step, begin).await?;
        }
        let mut sent = Announced::default();
        for v in auth.views() {
            let id = v.view.me.id;
            if roster.is_up(id) {
                let bytes = encode(&v);
                let seal = self.guard.seal_for(&[Identity::Robot(id)], self.views[&id].key_expr().as_str(), &bytes);
                self.views[&id].put(bytes.clone()).attachment(seal.clone()).await.map_err(z)?;
                let mut waits: Vec<RobotId> = v.view.robots.iter().filter(|r| !r.failed).map(|r| r.id).collect();
                waits.extend(v.hears.iter().copied());
                sent.waits_for.insert(id, waits);
                sent.views.insert(id, (bytes, seal));
            }
        }
        sent.at = tokio::time::Instant::now();
        Ok(sent)
    }

    /// Sends the views of `ask` again, as they went out this step.
    async fn ask_again(&self, sent: &Announced, ask: &[RobotId]) -> anyhow::Result<()> {
        for id in ask {
            if let Some((bytes, seal)) = sent.views.get(id) {
                self.views[id].put(bytes.clone()).attachment(seal.clone()).await.map_err(z)?;
            }
        }
        Ok(())
    }

    /// Collects the final intents of step `t` until every agent that is up
    /// has sent one or `deadline` has passed, answering state queries and
    /// following tokens meanwhile, and asking again for what is late (see
    /// [`crate::resend`]). `None` when a signal came.
    async fn collect(
        &mut self,
        step: &Collecting<'_>,
        roster: &mut Roster,
        deadline: Duration,
        shutdown: &mut trellis_wire::Shutdown,
    ) -> anyhow::Result<Option<FxHashMap<RobotId, Action>>> {
        let mut finals = FxHashMap::default();
        let from = step.sent.at;
        let due = from + deadline;
        let mut asks = Asks::new(self.asking.typical.get(), deadline);
        let mut last_before_ask = None;
        // Waiting notes taken per robot: one per ask, as an agent sends them.
        let mut honoured: FxHashMap<RobotId, u32> = FxHashMap::default();
        let mut named = rustc_hash::FxHashSet::default();
        while roster.awaits(&finals) {
            let ask_at = (from + asks.due()).min(due);
            tokio::select! {
                s = self.intents.recv_async() => {
                    let Ok(s) = s else { break };
                    if s.key_expr().as_str().ends_with("/waiting") {
                        let mut ask = note_waiting(&s, step, &mut honoured, asks.made, &mut self.guard);
                        // Each robot once per ask, however many wait for it.
                        ask.retain(|&id| named.insert(id));
                        self.ask_again(step.sent, &ask).await?;
                        self.asking.views += ask.len() as u64;
                    } else if note_intent(&s, step.t, &mut finals, &mut self.guard) && asks.made == 0 {
                        last_before_ask = Some(from.elapsed());
                    }
                }
                s = self.alive.recv_async() => {
                    if let Ok(s) = s {
                        note_liveliness(&s, roster, &mut self.guard);
                    }
                }
                q = self.state.recv_async() => {
                    if let Ok(q) = q {
                        answer_state(&q, step.auth, &self.guard).await;
                    }
                }
                _ = tokio::time::sleep_until(ask_at), if ask_at < due => {
                    let ask = roster.missing(&finals);
                    self.ask_again(step.sent, &ask).await?;
                    asks.asked();
                    named.clear();
                    self.asking.views += ask.len() as u64;
                }
                _ = tokio::time::sleep_until(due) => break,
                _ = shutdown.recv() => return Ok(None),
            }
        }
        if asks.made > 0 {
            self.asking.steps += 1;
        }
        self.asking.typical.record(last_before_ask);
        Ok(Some(finals))
    }

    /// Publishes a committed step: its events and, if it cleared robots,
    /// their leave.
    async fn publish(
        &mut self,
        ev: EventsMsg,
        gone: Vec<RobotId>,
        returned: Vec<(RobotId, u64)>,
    ) -> anyhow::Result<()> {
        let t = ev.t;
        self.put(&self.events, &ev).await?;
        if !gone.is_empty() {
            self.put(&self.step, &StepMsg::Cleared { t, robots: gone }).await?;
        }
        if !returned.is_empty() {
            // Not awaited: their robots failed, as the model says. They
            // are told, and leave.
            tracing::warn!("agents back to robots that failed while they were away (robot, step): {returned:?}");
            self.put(&self.step, &StepMsg::Failed { robots: returned }).await?;
        }
        if let Some(news) = self.guard.rejected.news() {
            // One line per step, whatever came: a flood does not flood the log.
            tracing::warn!("step {t}: messages rejected: {news}");
        }
        Ok(())
    }

    /// Announces the end and closes the session. The run is over by then:
    /// a session that does not close cleanly (a flood can hold it) is
    /// logged, not the run's failure.
    async fn close(self, end: EndMsg) -> anyhow::Result<Guard> {
        self.put(&self.step, &StepMsg::End(end)).await?;
        // Let the end announcement reach everyone before the router goes.
        tokio::time::sleep(Duration::from_millis(100)).await;
        if let Err(e) = self.session.close().await {
            tracing::warn!("closing the zenoh session: {e}");
        }
        Ok(self.guard)
    }
}

/// Takes a final intent of step `t` when it is one: sealed by the robot
/// whose key it came on, of this step, the robot's first of the step.
/// Returns whether it was taken. The same intent again (an agent asked
/// again resends what it sent) is no rejection; anything else is counted
/// by kind.
fn note_intent(s: &zenoh::sample::Sample, t: u64, finals: &mut FxHashMap<RobotId, Action>, guard: &mut Guard) -> bool {
    let key = s.key_expr().as_str();
    let Some(id) = Keys::robot_of(key).filter(|&id| guard.knows_robot(id)) else {
        guard.reject(Reject::UnknownRobot);
        return false;
    };
    let (payload, seal) = trellis_wire::opened(s);
    let Ok(i) = decode::<IntentMsg>(&payload, "intent") else {
        guard.reject(Reject::Undecodable);
        return false;
    };
    let verdict = match () {
        _ if i.robot != id || i.round != 2 => Err(Reject::UnknownRobot),
        _ if i.t < t => Err(Reject::Stale),
        _ if i.t > t => Err(Reject::Ahead),
        _ if finals.get(&id) == Some(&i.action) => return false,
        _ if finals.contains_key(&id) => Err(Reject::OverBound),
        _ => Ok(()),
    };
    match verdict {
        // The seal last: the cheap checks turn most garbage away first.
        Ok(()) if guard.admits(key, &payload, seal.as_deref(), Identity::Robot(id)) => {
            finals.insert(id, i.action);
            true
        }
        Ok(()) => false,
        Err(r) => {
            guard.reject(r);
            false
        }
    }
}

/// The most bytes a waiting note may take: a step, a robot and the ids of
/// far more robots than a view and radio range hold.
const MAX_WAITING_BYTES: usize = 4096;

/// Takes a robot's waiting note of step `step.t` when it is one: sealed
/// by the robot whose key it came on, of this step, at most one for each
/// ask made. Returns the robots to ask again: those it names that it
/// really waits for (the live robots in its view and radio range).
fn note_waiting(
    s: &zenoh::sample::Sample,
    step: &Collecting<'_>,
    honoured: &mut FxHashMap<RobotId, u32>,
    asks_made: u32,
    guard: &mut Guard,
) -> Vec<RobotId> {
    let key = s.key_expr().as_str();
    let Some(id) = Keys::robot_of(key).filter(|&id| guard.knows_robot(id)) else {
        guard.reject(Reject::UnknownRobot);
        return Vec::new();
    };
    let (payload, seal) = trellis_wire::opened(s);
    if payload.len() > MAX_WAITING_BYTES {
        guard.reject(Reject::OverBound);
        return Vec::new();
    }
    let Ok(w) = decode::<WaitingMsg>(&payload, "waiting note") else {
        guard.reject(Reject::Undecodable);
        return Vec::new();
    };
    let taken = honoured.entry(id).or_default();
    let verdict = match () {
        _ if w.robot != id => Err(Reject::UnknownRobot),
        _ if w.t < step.t => Err(Reject::Stale),
        _ if w.t > step.t => Err(Reject::Ahead),
        _ if *taken >= asks_made => Err(Reject::OverBound),
        _ => Ok(()),
    };
    if let Err(r) = verdict {
        guard.reject(r);
        return Vec::new();
    }
    if !guard.admits(key, &payload, seal.as_deref(), Identity::Robot(id)) {
        return Vec::new();
    }
    *taken += 1;
    let waits = step.sent.waits_for.get(&id).map_or(&[][..], |w| &w[..]);
    let mut ask: Vec<RobotId> = w.waits_for.into_iter().filter(|r| waits.contains(r)).collect();
    ask.sort_unstable();
    ask.dedup();
    ask
}

/// Answers a query of the whole state, sealed.
async fn answer_state(q: &zenoh::query::Query, auth: &Authority, guard: &Guard) {
    let c = auth.configuration();
    let m = StateMsg {
        t: auth.t(),
        bounds: *c.lattice.bounds(),
        cells: c.lattice.iter().collect(),
        robots: c.robots().to_vec(),
        complete: auth.is_complete(),
    };
    let bytes = encode(&m);
    let seal = guard.seal(q.key_expr().as_str(), &bytes);
    if let Err(e) = q.reply(q.key_expr().clone(), bytes).attachment(seal).await {
        tracing::warn!("state reply: {e}");
    }
}

/// Fetches the map and checks it was compiled from `scenario`.
async fn fetch_checked_map(net: &mut Net, scenario: &Scenario, patience: Duration) -> anyhow::Result<GradientMap> {
    let hash = trellis_compiler::map::scenario_hash(scenario);
    let map = trellis_compiler::process::fetch_map(&net.session, &net.keys, &mut net.guard, patience).await?;
    if map.scenario_hash != hash {
        return Err(anyhow!(
            "the compiler serves a map of another scenario (hash {:016x}, expected {hash:016x})",
            map.scenario_hash
        ));
    }
    Ok(map)
}

/// The run's trace header: how the run was made.
fn trace_header(a: &ServerArgs, scenario: &Scenario, map: &GradientMap) -> Header {
    let params = serde_json::json!({
        "runtime": "zenoh", "ordering": map.ordering, "radius": a.sim.radius, "failures": a.sim.failures,
        "information": a.sim.information, "comm_radius": a.sim.comm_radius,
        "max_steps": a.sim.max_steps, "stall_steps": a.sim.stall_steps, "map_hash": map.scenario_hash,
        "step_timeout_ms": a.step_timeout_ms,
    });
    Header::new(scenario.to_file(), "gradient", params, a.sim.seed)
}

/// Creates the run's trace: its log, kept should the server die, so that a
/// resumed server goes on from it.
fn create_trace(a: &ServerArgs, header: &Header) -> anyhow::Result<TraceFile> {
    trellis_core::trace::create_parent(&a.output)?;
    Ok(TraceFile::create(&a.output, header).with_context(|| a.output.display().to_string())?.keep())
}

/// Rebuilds `auth` from the log of the trace `a.output`, and opens the log
/// to go on writing. Returns the roster of the resumed run too.
fn resume_trace(
    a: &ServerArgs,
    header: &Header,
    auth: &mut Authority,
    ids: &[RobotId],
) -> anyhow::Result<(TraceFile, Roster, u64)> {
    let log = trellis_core::trace::partial_path(&a.output);
    if !log.exists() && a.output.exists() {
        return Err(anyhow!("--resume {}: the run is over (the trace is finished)", a.output.display()));
    }
    let r = crate::resume::replay(&log, header, auth).map_err(|e| anyhow!("--resume: {e}"))?;
    if r.torn {
        tracing::warn!("{}: a torn last line (a step not yet durable) was dropped", log.display());
    }
    tracing::info!("resumed {} after step {} ({} robots failed so far)", log.display(), r.steps, r.failed.len());
    let present: Vec<RobotId> = auth.configuration().robots().iter().map(|r| r.id).collect();
    let roster = Roster::new(ids.to_vec(), a.missed_steps).resumed(&r.failed, &present);
    let trace = TraceFile::resume(&a.output, r.whole).with_context(|| log.display().to_string())?;
    Ok((trace, roster, r.steps))
}

/// Commits one step from its final intents: the robots lost fail, the rest
/// act; the line goes to the trace. Returns the step's events and the
/// robots it cleared.
fn commit(
    auth: &mut Authority,
    roster: &mut Roster,
    finals: &FxHashMap<RobotId, Action>,
    trace: &mut TraceFile,
    a: &ServerArgs,
) -> anyhow::Result<(EventsMsg, Vec<RobotId>)> {
    let d = roster.deadline(finals);
    for id in &d.timed_out {
        tracing::warn!("robot {id} missed {} deadlines: declared failed", a.missed_steps);
    }
    let mut requested: Vec<RobotAction> = finals
        .iter()
        .filter(|(id, act)| **act != Action::Wait && d.lost.binary_search(id).is_err())
        .map(|(&id, &act)| RobotAction::new(id, act))
        .collect();
    requested.sort_by_key(|r| r.robot);
    let (rec, rejected) = auth.commit_with(&requested, &d.lost);
    let gone = auth.last_cleared().to_vec();
    roster.committed(rec.t, &d.lost, &gone);
    // Durable before anyone hears of it: the step's events go out after.
    let durable = |t: &mut TraceFile| if a.no_fsync { t.flush() } else { t.sync() };
    trace.step(&rec).and_then(|_| durable(trace)).with_context(|| a.output.display().to_string())?;
    let ev = EventsMsg {
        t: rec.t,
        record: serde_json::to_string(&rec).expect("steps serialise"),
        rejected: rejected.iter().map(|r| (r.robot, r.action, r.rule)).collect(),
        lost: roster.lost_at_step(rec.t),
        missing: d.missing,
        complete: auth.is_complete(),
    };
    Ok((ev, gone))
}

/// Runs the server until the run ends.
pub async fn serve(a: &ServerArgs) -> anyhow::Result<RunReport> {
    let mut a = a.clone();
    if let Some(r) = &a.resume {
        a.output = finished_path(r);
    }
    let a = &a;
    a.sim.params().check().map_err(|e| anyhow!(e))?;
    let scenario = a.scenario.load()?;
    let keys = a.net.keys().map_err(|e| anyhow!(e))?;
    let ids: Vec<RobotId> = scenario.robots.iter().map(|r| r.id).collect();
    let start = Instant::now();
    let patience = Duration::from_secs(a.start_timeout);
    let guard = a.auth.guard().map_err(|e| anyhow!(e))?;
    let mut net = Net::open(a, &keys, &ids, guard).await?;
    // The map tells which ordering the compiler chose, and proves it was
    // compiled from the same scenario.
    let map = fetch_checked_map(&mut net, &scenario, patience).await?;
    let mut auth = Authority::new(scenario.clone(), &map, a.sim.failures, a.sim.seed, a.sim.radius)
        .inform(a.sim.information, a.sim.comm_radius);
    let header = trace_header(a, &scenario, &map);
    // A fresh trace is created once every agent is up; a resumed one is
    // the log, open from the start.
    let (trace, mut roster, resumed_after) = match a.resume {
        Some(_) => {
            let (trace, roster, steps) = resume_trace(a, &header, &mut auth, &ids)?;
            (Some(trace), roster, Some(steps))
        }
        None => (None, Roster::new(ids.clone(), a.missed_steps), None),
    };
    net.await_agents(&mut roster, patience.saturating_sub(start.elapsed())).await?;
    tracing::info!(
        "run {}: {} agents up after {} ms; map ordering {:?}",
        keys.run(),
        roster.up_count(),
        start.elapsed().as_millis(),
        map.ordering
    );
    let mut trace = match trace {
        Some(t) => t,
        None => create_trace(a, &header)?,
    };
    let mut shutdown = trellis_wire::Shutdown::listen()?;
    let deadline = Duration::from_millis(a.step_timeout_ms);
    let mut step_ms: Vec<f64> = Vec::new();
    let loop_start = Instant::now();
    let mut stopped = None;
    let first_t = auth.t() + 1;
    while !auth.is_complete() {
        if let Some(why) = auth.stop_reason(a.sim.max_steps, a.sim.stall_steps) {
            stopped = Some(why);
            break;
        }
        let t0 = Instant::now();
        let t = auth.t() + 1;
        // Only this server's first step is announced: the deadline and the
        // scenario hold for the whole run, a view says which step it is, and
        // an announcement every step woke every process once more per step
        // (a sixth of the messages of a 32-agent step) for nothing new.
        let begin = StepMsg::Begin { t, deadline_ms: a.step_timeout_ms, scenario_hash: map.scenario_hash };
        let sent = net.announce(&mut auth, &roster, (t == first_t).then_some(&begin)).await?;
        let step = Collecting { t, auth: &auth, sent: &sent };
        let Some(finals) = net.collect(&step, &mut roster, deadline, &mut shutdown).await? else {
            stopped = Some(format!("interrupted at t={}", auth.t()));
            break;
        };
        let (ev, gone) = commit(&mut auth, &mut roster, &finals, &mut trace, a)?;
        net.publish(ev, gone, roster.take_returned()).await?;
        step_ms.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    let loop_s = loop_start.elapsed().as_secs_f64();
    let mut summary = auth.metrics().summary(0);
    summary.wall_ms = start.elapsed().as_millis() as u64;
    let asking = (net.asking.steps, net.asking.views);
    let guard = net.close(EndMsg { t: auth.t(), stopped: stopped.clone(), summary }).await?;
    trace.commit(&summary).with_context(|| a.output.display().to_string())?;
    let mut r = report(a, &keys, &auth, roster, stopped, summary, step_ms, loop_s);
    r.rejected = guard.rejected.nonzero();
    (r.asking_steps, r.views_sent_again) = asking;
    r.resumed_after = resumed_after;
    Ok(r)
}

/// The trace whose log is `p` (`p` itself, unless it names the `.partial` log).
pub fn finished_path(p: &std::path::Path) -> PathBuf {
    match p.to_str().and_then(|s| s.strip_suffix(".partial")) {
        Some(s) => PathBuf::from(s),
        None => p.to_path_buf(),
    }
}

/// The run's report.
#[allow(clippy::too_many_arguments)]
fn report(
    a: &ServerArgs,
    keys: &Keys,
    auth: &Authority,
    roster: Roster,
    stopped: Option<String>,
    summary: Summary,
    mut step_ms: Vec<f64>,
    loop_s: f64,
) -> RunReport {
    step_ms.sort_by(f64::total_cmp);
    let pct = |p: f64| step_ms.get(((step_ms.len() as f64 - 1.0) * p).round() as usize).copied().unwrap_or(0.0);
    RunReport {
        run: keys.run().to_string(),
        trace: a.output.display().to_string(),
        stopped,
        summary,
        robots: roster.robot_count(),
        steps_per_s: if loop_s > 0.0 { step_ms.len() as f64 / loop_s } else { 0.0 },
        step_ms_p50: pct(0.5),
        step_ms_p99: pct(0.99),
        lost: roster.lost_report,
        failed: auth.failed(),
        cleared: roster.cleared_report,
        late_steps: roster.late_steps,
        asking_steps: 0,
        views_sent_again: 0,
        rejected: Default::default(),
        resumed_after: None,
    }
}

/// Follows the agents' liveliness tokens: only the run's robots' count.
fn note_liveliness(s: &zenoh::sample::Sample, roster: &mut Roster, guard: &mut Guard) {
    let Some(id) = Keys::robot_of(s.key_expr().as_str()).filter(|&id| roster.has(id)) else {
        return guard.reject(Reject::UnknownRobot);
    };
    match s.kind() {
        SampleKind::Put => roster.up(id),
        SampleKind::Delete => {
            if roster.down(id) {
                tracing::warn!("agent of robot {id} is gone");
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
