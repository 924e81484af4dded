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
use trellis_compiler::GradientMap;
use trellis_core::Robot;
use trellis_core::{Action, RobotId};
use trellis_wire::decode;
use trellis_wire::gossip::Round1Msg;
use trellis_wire::ViewMsg;
use trellis_wire::{encode, AuthArgs, Guard, Identity, IntentMsg, Keys, NetArgs, Reject, StepMsg, WaitingMsg};
use zenoh::qos::CongestionControl;
use zenoh::sample::SampleKind;

/// The options of `robot-agent` (and `trellis agent`).
#[derive(clap::Args, Debug, Clone)]
pub struct AgentArgs {
    /// The run and its endpoints.
    #[command(flatten)]
    pub net: NetArgs,
    /// Its credential (the robot's own: it speaks as that robot only).
    #[command(flatten)]
    pub auth: AuthArgs,
    /// The robot this process is.
    #[arg(long, value_name = "ID")]
    pub robot: RobotId,
    /// The run's seed (the robot's generator is seeded by it and the id).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// How long to wait for the router and the map, in seconds.
    #[arg(long, value_name = "SECS", default_value_t = trellis_wire::args::DEFAULT_START_TIMEOUT_S)]
    pub start_timeout: u64,
    /// Fault injection: end the process abruptly, telling no one, when the
    /// view of this step arrives, as a robot dying then would. Unlike a
    /// SIGKILL from outside, which lands a step or more later when the
    /// machine is loaded, this fixes the step the robot fails at: the
    /// server sees it gone at that step (or the next one, when its
    /// liveliness goes after the step's deadline).
    #[arg(long, value_name = "STEP")]
    pub crash_at: Option<u64>,
    /// Fault injection: drop this fraction of the messages the agent sends
    /// (its round-1 messages and final intents), as a lossy radio would;
    /// drawn from the seed and the robot's id.
    #[arg(long, value_name = "P", default_value_t = 0.0, value_parser = crate::lossy::parse_fraction)]
    pub drop: f64,
    /// Fault injection: delay this fraction of the messages the agent sends
    /// (of those not dropped) by MS milliseconds.
    #[arg(long, value_name = "P:MS", value_parser = crate::lossy::parse_delay)]
    pub delay: Option<(f64, u64)>,
    /// Fault injection: the robot's digests lie ([`trellis_core::Lie`]:
    /// done, phantom, neighbours or all); its moves stay honest.
    #[arg(long, value_name = "MODE")]
    pub lie: Option<trellis_core::Lie>,
}

/// How an agent's run ended.
#[derive(Debug)]
pub enum Exit {
    /// The server announced the end.
    Ended,
    /// The robot was cleared off the structure at this step.
    Cleared(u64),
    /// The robot failed at this step while the agent was away (stopped or
    /// cut off past the lease): the server said so when it came back.
    Failed(u64),
    /// The server went away and did not come back within the grace.
    ServerGone,
    /// SIGTERM or SIGINT.
    Signalled,
}

/// A robot's last step: its pose before it, the step and the action chosen.
type LastStep = (Robot, u64, Action);

/// A message as it went out: key, payload and seal.
type Sent = (String, Vec<u8>, Option<Vec<u8>>);

/// What the agent sent for one step, to send again when the server asks
/// (by sending the step's view once more: see `trellis_lattice_server::resend`).
#[derive(Default)]
struct SentForStep {
    t: u64,
    round1: Option<Sent>,
    round2: Option<Sent>,
    /// Asks heard while it waited for its neighbours.
    asks: u32,
}

type Samples = zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>;

/// One robot's agent in a run.
struct Agent {
    me: RobotId,
    keys: Keys,
    session: zenoh::Session,
    views: Samples,
    intents: crate::zones::Zones,
    steps: Samples,
    server: Samples,
    agents: Samples,
    fin_out: zenoh::pubsub::Publisher<'static>,
    map: GradientMap,
    work: WorkList,
    mind: Mind,
    /// Round-1 messages by (step, robot); they may arrive before our own view.
    heard: BTreeMap<(u64, RobotId), Round1Msg>,
    /// Our last step.
    last: Option<LastStep>,
    /// How long round 1 waits for the neighbours (half the step's deadline).
    round_wait: Duration,
    server_seen: bool,
    /// Since when the server has been away, if it is.
    server_lost: Option<tokio::time::Instant>,
    /// How long to wait for it to come back.
    server_grace: Duration,
    /// Whether a server came back since the last view: only then may a
    /// view repeat the step of the last one.
    server_returned: bool,
    /// The mind and last step as they were before the last view's step,
    /// with that step: a resumed server that had not committed it sends
    /// its view again, and the robot redoes the step from here.
    before: Option<(u64, Mind, Option<LastStep>)>,
    /// Agents whose tokens went.
    gone: Vec<RobotId>,
    /// The step of the last view.
    now: u64,
    crash_at: Option<u64>,
    /// What its digests say instead of the truth (`--lie`).
    lie: Option<trellis_core::Lie>,
    /// What becomes of the messages it sends (`--drop`, `--delay`).
    lossy: crate::lossy::Lossy,
    /// Its seal and checks.
    guard: Guard,
    /// What it sent for the step of the last view.
    sent: SentForStep,
    /// A view that came while the robot waited for its neighbours, of a
    /// later step: taken in before anything else.
    pending_view: Option<zenoh::sample::Sample>,
    /// Times the server asked again and the agent sent again.
    resends: u64,
}

/// What woke the agent.
enum Event {
    View(Option<zenoh::sample::Sample>),
    Intent(Option<zenoh::sample::Sample>),
    Agent(Option<zenoh::sample::Sample>),
    Step(Option<zenoh::sample::Sample>),
    Server(Option<zenoh::sample::Sample>),
    /// The server stayed away for the whole grace.
    ServerStaysAway,
    Signal,
}

fn z(e: zenoh::Error) -> anyhow::Error {
    anyhow!("zenoh: {e}")
}

impl Agent {
    /// Joins the run and fetches the map (the token, which says the agent
    /// is ready, is declared by the caller once this returns).
    async fn connect(a: &AgentArgs) -> anyhow::Result<Self> {
        let keys = a.net.keys().map_err(|e| anyhow!(e))?;
        let me = a.robot;
        let mut guard = a.auth.guard().map_err(|e| anyhow!(e))?;
        if guard.credential().is_some_and(|c| c.who() != Identity::Robot(me)) {
            let who = guard.credential().map(|c| c.who().to_string()).unwrap_or_default();
            return Err(anyhow!("--robot {me}: the credential is {who}'s"));
        }
        let patience = Duration::from_secs(a.start_timeout);
        let session = trellis_wire::open(&a.net.joining(), &a.net.login(&guard), patience)
            .await
            .map_err(|e| anyhow!("robot {me}: opening the zenoh session: {e}"))?;
        refuse_a_second_agent(&session, &keys, me).await?;
        let views = session.declare_subscriber(keys.view(me)).await.map_err(z)?;
        let intents = crate::zones::Zones::new(&session, &keys).await.map_err(z)?;
        let steps = session.declare_subscriber(keys.step()).await.map_err(z)?;
        let server = session.liveliness().declare_subscriber(keys.server_alive()).history(true).await.map_err(z)?;
        let agents = session.liveliness().declare_subscriber(keys.alives()).history(true).await.map_err(z)?;
        let fin_out = session
            .declare_publisher(keys.final_intent(me))
            .congestion_control(CongestionControl::Block)
            .await
            .map_err(z)?;
        let start = Instant::now();
        let map = trellis_compiler::process::fetch_map(&session, &keys, &mut guard, patience)
            .await
            .map_err(|e| anyhow!("robot {me}: {e}"))?;
        tracing::info!(
            "robot {me}: map {:016x} fetched from {} in {} ms",
            map.scenario_hash,
            keys.map(),
            start.elapsed().as_millis()
        );
        let work = WorkList::new(&map);
        let mind = Mind::new(me, a.seed, &map, &work);
        Ok(Agent {
            me,
            keys,
            session,
            views,
            intents,
            steps,
            server,
            agents,
            fin_out,
            map,
            work,
            mind,
            heard: BTreeMap::new(),
            last: None,
            round_wait: Duration::from_millis(1_000),
            server_seen: false,
            server_lost: None,
            server_grace: a.net.grace(),
            server_returned: false,
            before: None,
            gone: Vec::new(),
            now: 0,
            crash_at: a.crash_at,
            lie: a.lie,
            lossy: crate::lossy::Lossy::new(
                a.drop,
                a.delay.map_or((0.0, Duration::ZERO), |(p, ms)| (p, Duration::from_millis(ms))),
                a.seed,
                me,
            ),
            guard,
            sent: SentForStep::default(),
            pending_view: None,
            resends: 0,
        })
    }

    /// Waits for the next thing to act on.
    async fn next_event(&mut self, shutdown: &mut trellis_wire::Shutdown) -> Event {
        if let Some(v) = self.pending_view.take() {
            return Event::View(Some(v));
        }
        let grace_ends = self.server_lost.map(|t| t + self.server_grace);
        // In this order, not at random: a step's announcement (its deadline,
        // which bounds the wait for the neighbours) is taken before the
        // view that follows it, and what the tokens say before a view that
        // may be waiting on them.
        tokio::select! {
            biased;
            _ = shutdown.recv() => Event::Signal,
            s = self.steps.recv_async() => Event::Step(s.ok()),
            s = self.server.recv_async() => Event::Server(s.ok()),
            s = self.agents.recv_async() => Event::Agent(s.ok()),
            v = self.views.recv_async() => Event::View(v.ok()),
            s = self.intents.recv() => Event::Intent(s),
            _ = trellis_wire::sleep_until_some(grace_ends) => Event::ServerStaysAway,
        }
    }

    /// Handles one event; `Some` when the run is over for the agent.
    async fn handle(&mut self, e: Event) -> anyhow::Result<Option<Exit>> {
        match e {
            Event::View(None) | Event::Step(None) | Event::Server(None) => return Ok(Some(Exit::ServerGone)),
            Event::View(Some(s)) => self.on_view(&s).await?,
            Event::Intent(s) => {
                if let Some(s) = s {
                    note_intent(&s, &mut self.heard, self.now, &mut self.guard)
                }
            }
            Event::Agent(s) => {
                if let Some(s) = s {
                    note_agent(&s, &mut self.gone)
                }
            }
            Event::Step(Some(s)) => return self.on_step(&s),
            Event::Server(Some(s)) => self.on_server(s.kind()),
            Event::ServerStaysAway => return Ok(Some(Exit::ServerGone)),
            Event::Signal => return Ok(Some(Exit::Signalled)),
        }
        Ok(None)
    }

    /// The server's token came or went: one that goes is waited for, for
    /// the grace, as a server resumed from its log comes back.
    fn on_server(&mut self, kind: SampleKind) {
        match kind {
            SampleKind::Put => {
                if self.server_lost.take().is_some() {
                    tracing::info!("robot {}: the server is back", self.me);
                    self.server_returned = true;
                }
                self.server_seen = true;
            }
            SampleKind::Delete if self.server_seen && self.server_lost.is_none() => {
                tracing::warn!("robot {}: the server went; waiting {:?} for it", self.me, self.server_grace);
                self.server_lost = Some(tokio::time::Instant::now());
            }
            SampleKind::Delete => {}
        }
    }

    /// A step announcement: its deadline, the end, or robots cleared.
    fn on_step(&mut self, s: &zenoh::sample::Sample) -> anyhow::Result<Option<Exit>> {
        let me = self.me;
        match trellis_wire::take(&mut self.guard, &self.keys.step(), s, Identity::Server, "step") {
            Some(StepMsg::Begin { scenario_hash, deadline_ms, .. }) => {
                if scenario_hash != self.map.scenario_hash {
                    return Err(anyhow!(
                        "robot {me}: the server runs scenario {scenario_hash:016x}, the map is of {:016x}",
                        self.map.scenario_hash
                    ));
                }
                self.round_wait = Duration::from_millis(deadline_ms / 2);
            }
            Some(StepMsg::End(_)) => return Ok(Some(Exit::Ended)),
            Some(StepMsg::Cleared { t, robots }) if robots.contains(&me) => return Ok(Some(Exit::Cleared(t))),
            Some(StepMsg::Failed { robots }) => {
                if let Some(&(_, t)) = robots.iter().find(|r| r.0 == me) {
                    return Ok(Some(Exit::Failed(t)));
                }
            }
            Some(StepMsg::Cleared { .. }) | None => {}
        }
        Ok(None)
    }

    /// A view: one step of the robot, round 1 to round 2.
    async fn on_view(&mut self, s: &zenoh::sample::Sample) -> anyhow::Result<()> {
        let me = self.me;
        let Some(msg) =
            trellis_wire::take::<ViewMsg>(&mut self.guard, &self.keys.view(me), s, Identity::Server, "view")
        else {
            return Ok(());
        };
        let view = &msg.view;
        let redo = self.server_returned && view.t == self.now && self.before.as_ref().is_some_and(|b| b.0 == view.t);
        if view.me.id == me && view.t == self.now && !redo && self.sent.t == view.t {
            // The server asks again: something of this step was lost.
            return self.send_again().await;
        }
        if view.me.id != me || (view.t <= self.now && !redo) {
            self.guard.reject(if view.me.id != me { Reject::UnknownRobot } else { Reject::Stale });
            return Ok(());
        }
        self.server_returned = false;
        if redo {
            // The resumed server had not committed the step: do it again
            // from where the robot stood, as the first time.
            let (_, mind, last) = self.before.take().expect("checked");
            (self.mind, self.last) = (mind, last);
            tracing::info!("robot {me}: step {} again, for the resumed server", view.t);
        }
        self.before = Some((view.t, self.mind.clone(), self.last));
        if let Some(news) = self.guard.rejected.news() {
            // One line per step, whatever came: a flood does not flood the log.
            tracing::warn!("robot {me}: step {}: messages rejected: {news}", view.t);
        }
        self.now = view.t;
        self.sent = SentForStep { t: view.t, ..SentForStep::default() };
        if self.crash_at == Some(view.t) {
            tracing::warn!("robot {me}: crashing at step {} (--crash-at)", view.t);
            // Exit without closing the session or dropping the
            // token: the router sees the connection drop, as for a kill.
            std::process::exit(137);
        }
        if let Some((prev, pt, chose)) = self.last.take() {
            // The outcome of our last step is the `me` of this view.
            let chose = if pt + 1 == view.t { chose } else { Action::Wait };
            self.mind.observe(&prev, &view.me, chose, &self.map, pt);
        }
        let (proposal, news) = self.mind.propose(&msg, &self.map, &self.work);
        let news = match self.lie {
            Some(l) if crate::mind::speaks(&msg) => crate::liar::lie(l, view, &self.map, &self.work),
            _ => news,
        };
        let t = view.t;
        self.heard.retain(|&(ht, _), _| ht >= t);
        // A failed robot only waits: no live robot waits for its word, nor
        // addresses it theirs.
        if !view.me.failed {
            self.send_round1(&msg, Round1Msg { t, robot: me, action: proposal.first(), news }).await?;
            self.await_round1(&msg).await?;
        }
        let local: Vec<(RobotId, Action)> =
            view.robots.iter().map(|r| (r.id, self.heard.get(&(t, r.id)).map_or(Action::Wait, |m| m.action))).collect();
        let fin = policy::resolve(view, &proposal, &local);
        // The neighbours' news, taken in at the next step, in id order
        // as the simulator delivers it.
        for &o in &msg.hears {
            if let Some(m) = self.heard.remove(&(t, o)) {
                if let Err(e) = self.mind.hear(&msg, o, m.news, &self.map, &self.work) {
                    tracing::warn!("robot {me}: {e}");
                }
            }
        }
        // Before the round-2 intent: see the zones module.
        let hearing = view.radius.max(msg.comm_radius.clamp(0, trellis_wire::gossip::MAX_COMM_RADIUS));
        self.intents.follow(&self.session, &self.keys, view.me.body(), hearing).await.map_err(z)?;
        let bytes = encode(&IntentMsg { t, round: 2, robot: me, action: fin });
        let key = self.fin_out.key_expr().as_str().to_string();
        let seal = self.guard.seal_for(&[Identity::Server], &key, &bytes);
        self.sent.round2 = Some((key, bytes, seal));
        self.put_round2().await?;
        self.last = Some((view.me, t, fin));
        Ok(())
    }

    /// Puts the round-2 intent kept for this step, unless it is lost.
    async fn put_round2(&mut self) -> anyhow::Result<()> {
        if let Some((_, bytes, seal)) = self.sent.round2.clone() {
            if self.sends().await {
                self.fin_out.put(bytes).attachment(seal).await.map_err(z)?;
            }
        }
        Ok(())
    }

    /// Puts the round-1 message kept for this step, unless it is lost.
    async fn put_round1(&mut self) -> anyhow::Result<()> {
        if let Some((key, bytes, seal)) = self.sent.round1.clone() {
            if self.sends().await {
                let put = self.session.put(key, bytes).attachment(seal);
                put.congestion_control(CongestionControl::Block).await.map_err(z)?;
            }
        }
        Ok(())
    }

    /// The server sent this step's view again: it misses this robot's
    /// round-2 intent or a neighbour's, which may wait for this robot's
    /// round 1. Both go out again as they went the first time; receivers
    /// take a message they already have as nothing new.
    async fn send_again(&mut self) -> anyhow::Result<()> {
        self.resends += 1;
        self.put_round1().await?;
        self.put_round2().await
    }

    /// Sends the round-1 message `first` of the step of `msg` to the robots
    /// that wait for it: those in view and in radio range (both relations
    /// are symmetric among live robots).
    async fn send_round1(&mut self, msg: &ViewMsg, first: Round1Msg) -> anyhow::Result<()> {
        let view = &msg.view;
        let key = self.keys.zone_intent(trellis_wire::keys::zone_of(view.me.body()));
        let bytes = encode(&first);
        let mut to: Vec<Identity> = view.robots.iter().filter(|r| !r.failed).map(|r| Identity::Robot(r.id)).collect();
        to.extend(msg.hears.iter().map(|&id| Identity::Robot(id)));
        to.sort_unstable();
        to.dedup();
        let seal = if to.len() > crate::zones::MAX_ROUND1_TAGS {
            self.guard.seal(&key, &bytes)
        } else {
            self.guard.seal_for(&to, &key, &bytes)
        };
        self.sent.round1 = Some((key, bytes, seal));
        self.put_round1().await
    }

    /// Whether the next message goes out (`--drop`), once its delay, if
    /// any (`--delay`), has passed.
    async fn sends(&mut self) -> bool {
        match self.lossy.fate() {
            crate::lossy::Fate::Send => true,
            crate::lossy::Fate::Drop => false,
            crate::lossy::Fate::Delay(d) => {
                tokio::time::sleep(d).await;
                true
            }
        }
    }

    /// Waits for the round-1 messages of the live robots in view and of
    /// those in radio range, for at most `round_wait`: one whose agent is
    /// gone is not waited for (the server fails it), and one that is late
    /// counts as waiting.
    async fn await_round1(&mut self, msg: &ViewMsg) -> anyhow::Result<()> {
        let t = msg.view.t;
        let mut waiting: Vec<RobotId> = msg.view.robots.iter().filter(|r| !r.failed).map(|r| r.id).collect();
        waiting.extend(msg.hears.iter().copied());
        let due = tokio::time::Instant::now() + self.round_wait;
        while waiting.iter().any(|id| !self.heard.contains_key(&(t, *id)) && !self.gone.contains(id)) {
            tokio::select! {
                s = self.intents.recv() => match s {
                    Some(s) => note_intent(&s, &mut self.heard, self.now, &mut self.guard),
                    None => break,
                },
                s = self.agents.recv_async() => {
                    if let Ok(s) = s { note_agent(&s, &mut self.gone) }
                }
                v = self.views.recv_async(), if self.pending_view.is_none() => {
                    let Ok(v) = v else { break };
                    let unheard: Vec<RobotId> = waiting
                        .iter()
                        .copied()
                        .filter(|id| !self.heard.contains_key(&(t, *id)) && !self.gone.contains(id))
                        .collect();
                    if !self.asked_again(&v, t, &unheard).await? {
                        // Not this step's: the step went on without this
                        // robot's answer. The view is taken in next.
                        self.pending_view = Some(v);
                        break;
                    }
                }
                _ = tokio::time::sleep_until(due) => {
                    tracing::warn!("robot {}: step {t}: round-1 intents missing; those neighbours wait", self.me);
                    break;
                }
            }
        }
        Ok(())
    }

    /// Whether view sample `v` asks again for step `t` while this robot
    /// waits for the round-1 intents of `waiting`. It then tells the
    /// server whom it waits for (a [`WaitingMsg`]), and the server asks
    /// them; at the second ask of the step it also sends its own round 1
    /// again, once, for two robots whose round-1 messages were both lost
    /// wait for each other. A sample that fails its seal is counted
    /// and taken as an ask of nothing.
    async fn asked_again(&mut self, v: &zenoh::sample::Sample, t: u64, waiting: &[RobotId]) -> anyhow::Result<bool> {
        let key = self.keys.view(self.me);
        match trellis_wire::take::<ViewMsg>(&mut self.guard, &key, v, Identity::Server, "view") {
            None => Ok(true),
            Some(m) if m.view.t == t && m.view.me.id == self.me => {
                self.resends += 1;
                self.sent.asks += 1;
                let note = WaitingMsg { t, robot: self.me, waits_for: waiting.to_vec() };
                let (key, bytes) = (self.keys.waiting(self.me), encode(&note));
                let seal = self.guard.seal_for(&[Identity::Server], &key, &bytes);
                if self.sends().await {
                    self.session.put(key, bytes).attachment(seal).await.map_err(z)?;
                }
                if self.sent.asks == 2 {
                    self.put_round1().await?;
                }
                Ok(true)
            }
            // An earlier step's view, late: nothing to do now.
            Some(m) if m.view.t < t => {
                self.guard.reject(Reject::Stale);
                Ok(true)
            }
            Some(_) => Ok(false),
        }
    }
}

/// What an agent's log says at the end about the facts it found false, per
/// originator, and the robots it suspects: `suspicion: 1=6,4=1; suspects: 1`.
pub const SUSPICION: &str = "suspicion:";

/// What one agent found of others' word: facts found false per
/// originator, and its suspects.
pub type Found = (Vec<(RobotId, u64)>, Vec<RobotId>);

/// Reads the [`SUSPICION`] line of an agent's log; `None` if it has none
/// (or garbles it).
pub fn read_suspicion(log: &str) -> Option<Found> {
    let line = log.lines().rev().find(|l| l.contains(SUSPICION))?;
    let rest = &line[line.find(SUSPICION)? + SUSPICION.len()..];
    let (found, suspects) = rest.split_once("; suspects:")?;
    let found = found
        .trim()
        .split(',')
        .map(|p| p.split_once('=').and_then(|(o, n)| Some((o.parse().ok()?, n.parse().ok()?))))
        .collect::<Option<Vec<_>>>()?;
    let suspects =
        suspects.trim().split(',').filter(|x| !x.is_empty()).map(|o| o.parse().ok()).collect::<Option<_>>()?;
    Some((found, suspects))
}

/// Runs the agent until the run ends, the server goes, or a signal comes.
pub async fn run(a: &AgentArgs) -> anyhow::Result<Exit> {
    let mut agent = Agent::connect(a).await?;
    let token = agent.session.liveliness().declare_token(agent.keys.alive(agent.me)).await.map_err(z)?;
    let mut shutdown = trellis_wire::Shutdown::listen()?;
    let exit = loop {
        let e = agent.next_event(&mut shutdown).await;
        if let Some(exit) = agent.handle(e).await? {
            break exit;
        }
    };
    match exit {
        Exit::Cleared(t) => {
            tracing::info!("robot {}: failed, and cleared off the structure at step {t}: leaving", agent.me)
        }
        Exit::Failed(t) => tracing::warn!(
            "robot {}: the server says the robot failed at step {t}, while this agent was away: leaving",
            agent.me
        ),
        Exit::ServerGone => tracing::warn!("robot {}: the server did not come back: leaving", agent.me),
        Exit::Ended | Exit::Signalled => {}
    }
    // What it found of others' word, for the launcher's summary
    // (`trellis run` reads this line from the agent's log).
    let b = agent.mind.belief();
    if !b.contradicted().is_empty() {
        let found: Vec<String> = b.contradicted().iter().map(|(o, n)| format!("{o}={n}")).collect();
        let suspects: Vec<String> = b.suspects().iter().map(|o| o.to_string()).collect();
        tracing::warn!("robot {}: {SUSPICION} {}; suspects: {}", agent.me, found.join(","), suspects.join(","));
    }
    if agent.intents.oversized() > 0 {
        let (n, max) = (agent.intents.oversized(), crate::zones::MAX_ROUND1_BYTES);
        tracing::warn!("robot {}: {n} round-1 messages refused, larger than {max} bytes", agent.me);
    }
    if agent.intents.dropped() > 0 {
        tracing::warn!("robot {}: {} round-1 intents dropped (queue full)", agent.me, agent.intents.dropped());
    }
    if agent.resends > 0 {
        tracing::info!("robot {}: asked again by the server {} times, and sent again", agent.me, agent.resends);
    }
    if agent.lossy.any() {
        let (d, l) = (agent.lossy.dropped, agent.lossy.delayed);
        tracing::warn!("robot {}: of the messages it sent, {d} dropped and {l} delayed (--drop, --delay)", agent.me);
    }
    if agent.guard.rejected.total() > 0 {
        tracing::warn!("robot {}: messages rejected in all: {:?}", agent.me, agent.guard.rejected.nonzero());
    }
    drop(token);
    agent.session.close().await.map_err(z)?;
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

/// The most round-1 messages an agent keeps: this step's and the next
/// one's from at most [`crate::zones::QUEUE`] robots each.
const HEARD: usize = 2 * crate::zones::QUEUE;

/// Keeps a round-1 message: the first one sealed by its robot in a step.
/// Only this step's and the next one's are kept (`now`: the step of the
/// last view), and at most [`HEARD`] of them. The seal is checked
/// before the message takes its robot's place for the step, so a forgery
/// cannot keep the robot's own message out.
fn note_intent(
    s: &zenoh::sample::Sample,
    heard: &mut BTreeMap<(u64, RobotId), Round1Msg>,
    now: u64,
    guard: &mut Guard,
) {
    let (payload, seal) = trellis_wire::opened(s);
    let Ok(i) = decode::<Round1Msg>(&payload, "round-1 intent") else {
        return guard.reject(Reject::Undecodable);
    };
    let verdict = match () {
        _ if i.t < now => Err(Reject::Stale),
        _ if i.t > now + 1 => Err(Reject::Ahead),
        _ if !guard.knows_robot(i.robot) => Err(Reject::UnknownRobot),
        // The same message again (two subscriptions overlap while the
        // agent changes zones) is no rejection.
        _ if heard.get(&(i.t, i.robot)) == Some(&i) => return,
        _ if heard.len() >= HEARD || heard.contains_key(&(i.t, i.robot)) => Err(Reject::OverBound),
        _ => Ok(()),
    };
    let verdict =
        verdict.and_then(|()| guard.check(s.key_expr().as_str(), &payload, seal.as_deref(), Identity::Robot(i.robot)));
    match verdict {
        Ok(()) => {
            heard.insert((i.t, i.robot), i);
        }
        // Meant for other robots: a zone carries every robot's in it.
        Err(Reject::NotAddressed) => {}
        Err(r) => guard.reject(r),
    }
}

/// Refuses to be a robot's second agent: another process holding the
/// robot's liveliness token is its agent already.
async fn refuse_a_second_agent(session: &zenoh::Session, keys: &Keys, me: RobotId) -> anyhow::Result<()> {
    let replies = session.liveliness().get(keys.alive(me)).timeout(Duration::from_millis(300)).await.map_err(z)?;
    while let Ok(reply) = replies.recv_async().await {
        if reply.result().is_ok() {
            return Err(anyhow!("robot {me} has an agent already (its token {} is held)", keys.alive(me)));
        }
    }
    Ok(())
}

/// The agent process, from its parsed options to its exit status (the
/// `robot-agent` binary and `trellis agent`).
pub fn main(a: &AgentArgs) -> std::process::ExitCode {
    trellis_wire::without_huge_pages();
    trellis_wire::run_process(1, run(a), |_| std::process::ExitCode::SUCCESS)
}
