//! Following a run: the start of each step (a server's announcement of its
//! first step, then each step's events) drives the faults (scheduled and
//! drawn agent kills, and what `--chaos` planned), the events tell when the
//! server recorded a kill, and a server that dies before the end is started
//! again, resumed from the trace.

use super::super::{pss_kib, rss_kib};
use super::chaos::ChaosPlan;
use super::server::{Ended, Server};
use super::{signal, Proc, RunCmd};
use anyhow::{anyhow, Context};
use rand::{Rng, SeedableRng};
use std::time::{Duration, Instant};
use trellis_core::RobotId;
use trellis_wire::{EventsMsg, Guard, Identity, Keys, NetArgs, StepMsg};

/// What the launcher follows a run with.
pub struct Follow<'a> {
    /// The run's options.
    pub a: &'a RunCmd,
    /// The run's keys.
    pub keys: &'a Keys,
    /// Where the launcher joins the run.
    pub join: &'a NetArgs,
    /// The run's robots.
    pub ids: &'a [RobotId],
    /// Takes only the server's messages on the step and events keys.
    pub guard: &'a mut Guard,
    /// The faults to inject besides the kills of `a`.
    pub plan: &'a ChaosPlan,
}

/// What following the run saw.
pub struct Followed {
    /// Agents killed: robot, step, milliseconds until the server's events
    /// recorded the robot as failed (None if never).
    pub kills: Vec<(RobotId, u64, Option<u64>)>,
    /// Agents stopped: robot, step, seconds.
    pub stalls: Vec<(RobotId, u64, f64)>,
    /// How the last server ended; None when a signal stopped the run.
    pub ended: Option<Ended>,
    /// What the launcher and every process it started had used when the
    /// run's first step began: CPU milliseconds and context switches.
    pub at_start: Option<(f64, u64)>,
}

/// The faults of the run, as they are injected.
struct Faults<'a> {
    a: &'a RunCmd,
    plan: &'a ChaosPlan,
    rng: rand_chacha::ChaCha8Rng,
    kills: Vec<(RobotId, u64, Option<u64>)>,
    killed_at: Vec<(RobotId, Instant)>,
    stalls: Vec<(RobotId, u64, f64)>,
    /// Server kills still to come.
    server_kills: Vec<u64>,
}

/// The server's message on `key`, if it is one.
fn from_server<T: serde::de::DeserializeOwned>(s: &zenoh::sample::Sample, key: &str, guard: &mut Guard) -> Option<T> {
    trellis_wire::take(guard, key, s, Identity::Server, "message")
}

/// What woke the launcher.
enum Woke {
    Server(anyhow::Result<Ended>),
    Signal,
    Step(zenoh::sample::Sample),
    Events(zenoh::sample::Sample),
    Nothing,
}

/// Follows the run until its server ends for good (after its restarts) or
/// Ctrl-C; injects the faults and samples the agents' memory.
pub async fn follow(
    f: Follow<'_>,
    server: &mut Server,
    procs: &mut [Proc],
    shutdown: &mut trellis_wire::Shutdown,
) -> anyhow::Result<Followed> {
    let Follow { a, keys, join, ids, guard, plan } = f;
    let session = trellis_wire::open(&join.joining(), &join.login(guard), Duration::from_secs(30))
        .await
        .map_err(|e| anyhow!("the launcher's zenoh session: {e}"))?;
    let z = |e: zenoh::Error| anyhow!("zenoh: {e}");
    let steps = session.declare_subscriber(keys.step()).await.map_err(z)?;
    let events = session.declare_subscriber(keys.events()).await.map_err(z)?;
    let bar = crate::cmd::spinner(a.quiet);
    let mut faults = Faults {
        a,
        plan,
        rng: rand_chacha::ChaCha8Rng::seed_from_u64(a.sim.seed ^ 0x4B11_0000_0000_0000),
        kills: Vec::new(),
        killed_at: Vec::new(),
        stalls: Vec::new(),
        server_kills: plan.server_kills.clone(),
    };
    let mut last_t = 0;
    let mut at_start = None;
    let ended = loop {
        let woke = tokio::select! {
            e = server.ended() => Woke::Server(e),
            _ = shutdown.recv() => Woke::Signal,
            s = steps.recv_async() => s.map_or(Woke::Nothing, Woke::Step),
            e = events.recv_async() => e.map_or(Woke::Nothing, Woke::Events),
        };
        match woke {
            Woke::Server(e) => {
                let e = e?;
                if !restart(a, server, &e, last_t)? {
                    break Some(e);
                }
            }
            Woke::Signal => break None,
            Woke::Step(s) => {
                // A server's first step (the start, or a resumed server's).
                let Some(StepMsg::Begin { t, .. }) = from_server(&s, &keys.step(), guard) else { continue };
                if at_start.is_none() {
                    at_start = Some(usage(server, procs));
                }
                last_t = t;
                show(bar.as_ref(), keys, t);
                faults.begin(t, ids, server, procs).await?;
            }
            Woke::Events(e) => {
                let Some(ev) = from_server::<EventsMsg>(&e, &keys.events(), guard) else { continue };
                faults.recorded(&ev.lost);
                // The events of step t are the start of step t + 1 (later
                // steps are not announced), unless the run ends with t.
                let next = ev.t + 1;
                if !ev.complete && next <= a.sim.max_steps && next > last_t {
                    last_t = next;
                    show(bar.as_ref(), keys, next);
                    faults.begin(next, ids, server, procs).await?;
                }
            }
            Woke::Nothing => {}
        }
    };
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let _ = session.close().await;
    Ok(Followed { kills: faults.kills, stalls: faults.stalls, ended, at_start })
}

/// The CPU milliseconds and context switches of the launcher and of the
/// processes it started, so far.
fn usage(server: &Server, procs: &[Proc]) -> (f64, u64) {
    let pids = std::iter::once("self".to_string())
        .chain(std::iter::once(server.pid.to_string()))
        .chain(procs.iter().map(|p| p.pid.to_string()));
    pids.map(|p| crate::cmd::usage_of(&p)).fold((0.0, 0), |(c, s), (c2, s2)| (c + c2, s + s2))
}

/// The progress line at the start of step `t`.
fn show(bar: Option<&indicatif::ProgressBar>, keys: &Keys, t: u64) {
    if let Some(b) = bar {
        b.set_message(format!("run {}: step {t}", keys.run()));
        b.tick();
    }
}

/// Starts the server again, resumed from the trace, when it died before
/// the end of the run (no report) and restarts are left; returns whether it did.
fn restart(a: &RunCmd, server: &mut Server, e: &Ended, last_t: u64) -> anyhow::Result<bool> {
    let log = trellis_core::trace::partial_path(&a.output);
    if e.report().is_some() || server.restarts.len() >= a.server_restarts as usize || !log.exists() {
        return Ok(false);
    }
    eprintln!(
        "the lattice-server died ({}) with step {last_t} begun: started again, resumed from {} (restart {} of at most {})",
        e.status,
        log.display(),
        server.restarts.len() + 1,
        a.server_restarts
    );
    server.restart(&a.output, last_t)?;
    Ok(true)
}

impl Faults<'_> {
    /// Step `t` begins: the memory sample, then the faults due now.
    async fn begin(&mut self, t: u64, ids: &[RobotId], server: &mut Server, procs: &mut [Proc]) -> anyhow::Result<()> {
        if t % 10 == 1 {
            for p in procs.iter_mut().filter(|p| p.robot.is_some()) {
                p.rss_max_kib = p.rss_max_kib.max(rss_kib(p.pid));
                // Less often: the kernel walks the process's page tables
                // for it, about 2% of the machine's time at 200 agents if
                // every tenth step.
                if t % 100 == 1 {
                    p.pss_max_kib = p.pss_max_kib.max(pss_kib(p.pid));
                }
            }
        }
        for &id in ids {
            self.kill_agent(t, id, procs).await?;
        }
        let plan = self.plan;
        for &(id, at, secs) in plan.stalls.iter().filter(|s| s.1 == t) {
            if self.stalls.iter().any(|s| s.0 == id) {
                continue;
            }
            if let Some(p) = procs.iter().find(|p| p.robot == Some(id) && p.child.id().is_some()) {
                stall(p.pid, secs);
                self.stalls.push((id, at, secs.as_secs_f64()));
                tracing::info!("stopped agent {id} (pid {}) at step {t} for {secs:?}", p.pid);
            }
        }
        if let Some(k) = self.server_kills.iter().position(|&s| s <= t) {
            // Once per planned kill: the resumed server begins this step again.
            self.server_kills.remove(k);
            tracing::info!("killing the lattice-server (pid {}) at step {t}", server.pid);
            signal(server.pid, libc::SIGKILL);
        }
        Ok(())
    }

    /// Kills robot `id`'s agent if a kill of it is due at step `t`.
    async fn kill_agent(&mut self, t: u64, id: RobotId, procs: &mut [Proc]) -> anyhow::Result<()> {
        let a = self.a;
        let scheduled = a.kill.iter().any(|k| k.robot == id && k.step == t);
        let drawn = a.kill_rate > 0.0 && self.rng.gen::<f64>() < a.kill_rate;
        if !(scheduled || drawn) || self.killed_at.iter().any(|k| k.0 == id) {
            return Ok(());
        }
        let Some(p) = procs.iter_mut().find(|p| p.robot == Some(id)) else { return Ok(()) };
        if scheduled {
            // It crashes itself on this step's view; a kill stands in if it
            // does not (e.g. it never gets one).
            let crashed = tokio::time::timeout(Duration::from_secs(5), p.child.wait()).await;
            if crashed.is_err() {
                p.child.start_kill().with_context(|| format!("killing agent {id}"))?;
            }
        } else {
            p.child.start_kill().with_context(|| format!("killing agent {id}"))?;
        }
        let _ = p.child.wait().await;
        self.killed_at.push((id, Instant::now()));
        self.kills.push((id, t, None));
        tracing::info!("killed agent {id} (pid {}) at step {t}", p.pid);
        Ok(())
    }

    /// The server's events recorded the robots `lost` as failed.
    fn recorded(&mut self, lost: &[RobotId]) {
        for id in lost {
            if let Some((_, at)) = self.killed_at.iter().find(|k| k.0 == *id) {
                if let Some(k) = self.kills.iter_mut().find(|k| k.0 == *id) {
                    k.2 = Some(at.elapsed().as_millis() as u64);
                }
            }
        }
    }
}

/// Stops process `pid` (SIGSTOP) and lets it go on (SIGCONT) `secs` later,
/// as a host that hangs or swaps would.
fn stall(pid: u32, secs: Duration) {
    signal(pid, libc::SIGSTOP);
    tokio::spawn(async move {
        tokio::time::sleep(secs).await;
        signal(pid, libc::SIGCONT);
    });
}
