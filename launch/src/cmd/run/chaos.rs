//! `trellis run --chaos SPEC`: seeded fault injection into a multi-process
//! run, and the plan it draws.
//!
//! A spec names what to inject; the plan is drawn from the run's seed
//! before any process starts, so one spec and seed inject the same faults
//! at the same steps every time (what each fault then does to the run
//! depends on timing only where the fault is itself about timing: stalls
//! and lost messages).

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use std::str::FromStr;
use std::time::Duration;
use trellis_core::Liar;
use trellis_core::RobotId;
use trellis_robot_agent::lossy::{parse_delay, parse_fraction};

/// What to inject, as `--chaos` reads it.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ChaosSpec {
    /// The fraction of the agents to crash, each at a drawn step.
    pub kill: f64,
    /// Server kills (SIGKILL) at drawn steps.
    pub server: u32,
    /// Server kills at these steps.
    pub server_at: Vec<u64>,
    /// Agents to stop (SIGSTOP) at drawn steps, and for how long.
    pub stall: (u32, Duration),
    /// The fraction of the messages each agent sends that it drops.
    pub drop: f64,
    /// The fraction of the messages each agent sends that it delays, and
    /// by how many milliseconds.
    pub delay: (f64, u64),
    /// The steps drawn faults fall in (inclusive).
    pub window: (u64, u64),
    /// Robots whose digests lie, from the start.
    pub liars: Vec<Liar>,
}

/// The steps drawn faults fall in when the spec does not say.
pub const DEFAULT_WINDOW: (u64, u64) = (10, 200);

const FORM: &str =
    "kill=F, server=K, server-at=T+T, stall=K:SECS, drop=P, delay=P:MS, liar=ID:MODE+ID:MODE or window=A..B";

impl FromStr for ChaosSpec {
    type Err = String;
    /// E.g. `kill=0.1,server=2,stall=1:3,drop=0.01,window=10..200`.
    fn from_str(s: &str) -> Result<Self, String> {
        let keys = ["kill", "server", "server-at", "stall", "drop", "delay", "liar", "window"];
        let mut c = ChaosSpec { window: DEFAULT_WINDOW, ..ChaosSpec::default() };
        for (k, v) in trellis_core::key_values::split(s, FORM, "fault", &keys)? {
            let bad = |what: &str| format!("`{k}={v}`: {what}");
            let fraction = || parse_fraction(v).map_err(|e| format!("`{k}={v}`: {e}"));
            let count = |x: &str| x.parse::<u32>().map_err(|_| bad("expected a count"));
            let step = |x: &str| x.trim().parse::<u64>().map_err(|_| bad("expected a step"));
            match k {
                "kill" => c.kill = fraction()?,
                "drop" => c.drop = fraction()?,
                "server" => c.server = count(v)?,
                "server-at" => c.server_at = v.split('+').map(step).collect::<Result<_, _>>()?,
                "delay" => c.delay = parse_delay(v).map_err(|e| format!("`{k}={v}`: {e}"))?,
                "liar" => {
                    c.liars = v
                        .split('+')
                        .map(|l| l.parse::<Liar>().map_err(|e: String| bad(&e)))
                        .collect::<Result<_, _>>()?
                }
                "stall" => {
                    let (n, secs) = v.split_once(':').ok_or_else(|| bad("expected K:SECS"))?;
                    let secs: f64 = secs.parse().map_err(|_| bad("expected seconds after `:`"))?;
                    if !(0.0..=600.0).contains(&secs) {
                        return Err(bad("a stall lasts 0 to 600 s"));
                    }
                    c.stall = (count(n)?, Duration::from_secs_f64(secs));
                }
                _ => {
                    let (a, b) = v.split_once("..").ok_or_else(|| bad("expected A..B"))?;
                    let (a, b) = (step(a)?, step(b)?);
                    if a == 0 || b < a {
                        return Err(bad("expected 1 <= A <= B"));
                    }
                    c.window = (a, b);
                }
            }
        }
        Ok(c)
    }
}

/// The faults of one run, drawn.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ChaosPlan {
    /// Agents to crash: (robot, step), at most one a robot.
    pub kills: Vec<(RobotId, u64)>,
    /// Steps at whose start the server is killed, in order.
    pub server_kills: Vec<u64>,
    /// Agents to stop: (robot, step, for how long).
    pub stalls: Vec<(RobotId, u64, Duration)>,
    /// The fraction of its messages each agent drops.
    pub drop: f64,
    /// The fraction of its messages each agent delays, and by how long (ms).
    pub delay: (f64, u64),
    /// Robots whose digests lie.
    pub liars: Vec<Liar>,
}

impl ChaosSpec {
    /// The plan for the robots `ids` in a run seeded by `seed`. Crashed and
    /// stopped agents are different robots; the counts are capped by the
    /// robots there are.
    pub fn plan(&self, ids: &[RobotId], seed: u64) -> ChaosPlan {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0xC4A0_5000_0000_0000);
        let (lo, hi) = self.window;
        let step = |rng: &mut rand_chacha::ChaCha8Rng| rng.gen_range(lo..=hi);
        let mut robots = ids.to_vec();
        robots.shuffle(&mut rng);
        let killed = ((self.kill * ids.len() as f64).round() as usize).min(robots.len());
        let mut kills: Vec<(RobotId, u64)> = robots.drain(..killed).map(|id| (id, step(&mut rng))).collect();
        kills.sort_by_key(|&(id, t)| (t, id));
        let stalled = (self.stall.0 as usize).min(robots.len());
        let mut stalls: Vec<(RobotId, u64, Duration)> =
            robots.drain(..stalled).map(|id| (id, step(&mut rng), self.stall.1)).collect();
        stalls.sort_by_key(|&(id, t, _)| (t, id));
        let mut server_kills: Vec<u64> =
            (0..self.server).map(|_| step(&mut rng)).chain(self.server_at.clone()).collect();
        server_kills.sort_unstable();
        ChaosPlan { kills, server_kills, stalls, drop: self.drop, delay: self.delay, liars: self.liars.clone() }
    }
}

impl ChaosPlan {
    /// One line saying what the plan injects.
    pub fn describe(&self) -> String {
        self.describe_until(None)
    }

    /// One line saying what the plan injected in a run that ended at step
    /// `end` (when given): faults planned for later steps never happened,
    /// and are named apart.
    pub fn describe_until(&self, end: Option<u64>) -> String {
        let reached = |t: u64| end.is_none_or(|e| t <= e);
        let mut parts = Vec::new();
        let mut later = Vec::new();
        let (now, then): (Vec<_>, Vec<_>) = self.kills.iter().partition(|k| reached(k.1));
        if !now.is_empty() {
            let k: Vec<String> = now.iter().map(|(r, t)| format!("{r}@{t}")).collect();
            parts.push(format!("agents crashed (robot@step) {}", k.join(" ")));
        }
        later.extend(then.iter().map(|(r, t)| format!("agent {r} crash @{t}")));
        let (now, then): (Vec<u64>, Vec<u64>) = self.server_kills.iter().partition(|&&t| reached(t));
        if !now.is_empty() {
            let k: Vec<String> = now.iter().map(|t| t.to_string()).collect();
            parts.push(format!("server killed at step{} {}", if k.len() == 1 { "" } else { "s" }, k.join(" ")));
        }
        later.extend(then.iter().map(|t| format!("server kill @{t}")));
        let (now, then): (Vec<_>, Vec<_>) = self.stalls.iter().partition(|s| reached(s.1));
        if !now.is_empty() {
            let k: Vec<String> = now.iter().map(|(r, t, d)| format!("{r}@{t} for {:.1} s", d.as_secs_f64())).collect();
            parts.push(format!("agents stopped {}", k.join(", ")));
        }
        later.extend(then.iter().map(|(r, t, _)| format!("agent {r} stop @{t}")));
        if self.drop > 0.0 {
            parts.push(format!("{:.1}% of the agents' messages dropped", self.drop * 100.0));
        }
        if self.delay.0 > 0.0 {
            parts.push(format!("{:.1}% of the agents' messages delayed {} ms", self.delay.0 * 100.0, self.delay.1));
        }
        if !self.liars.is_empty() {
            let l: Vec<String> = self.liars.iter().map(|l| format!("{} ({:?})", l.robot, l.lie)).collect();
            parts.push(format!("lying robots {}", l.join(", ")));
        }
        if let (Some(e), false) = (end, later.is_empty()) {
            parts.push(format!("not reached, the run ended at step {e}: {}", later.join(", ")));
        }
        if parts.is_empty() {
            "nothing".into()
        } else {
            parts.join("; ")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spec_reads_every_fault_and_refuses_what_is_not_one() {
        let c: ChaosSpec =
            "kill=0.25, server=2, server-at=40+90, stall=1:3, drop=0.05, delay=0.1:50, window=5..50".parse().unwrap();
        assert_eq!(c.delay, (0.1, 50));
        assert_eq!(c.kill, 0.25);
        assert_eq!((c.server, c.server_at.clone()), (2, vec![40, 90]));
        assert_eq!(c.stall, (1, Duration::from_secs(3)));
        assert_eq!((c.drop, c.window), (0.05, (5, 50)));
        for bad in
            ["kill=2", "server=-1", "stall=1", "window=9..3", "window=0..3", "fire=1", "drop", "delay=0.1", "delay=2:5"]
        {
            assert!(bad.parse::<ChaosSpec>().is_err(), "{bad}");
        }
    }

    #[test]
    fn a_plan_is_the_seed_s_and_keeps_its_counts_and_window() {
        let c: ChaosSpec = "kill=0.25,server=2,stall=2:3,window=10..20".parse().unwrap();
        let ids: Vec<RobotId> = (0..32).collect();
        let p = c.plan(&ids, 7);
        assert_eq!(p, c.plan(&ids, 7), "one seed, one plan");
        assert_ne!(p, c.plan(&ids, 8));
        assert_eq!((p.kills.len(), p.server_kills.len(), p.stalls.len()), (8, 2, 2));
        let steps =
            p.kills.iter().map(|k| k.1).chain(p.server_kills.iter().copied()).chain(p.stalls.iter().map(|s| s.1));
        assert!(steps.into_iter().all(|t| (10..=20).contains(&t)));
        let mut robots: Vec<RobotId> = p.kills.iter().map(|k| k.0).chain(p.stalls.iter().map(|s| s.0)).collect();
        robots.sort_unstable();
        robots.dedup();
        assert_eq!(robots.len(), 10, "a robot is crashed or stopped, not both");
        assert!(c.plan(&ids[..1], 0).kills.len() + c.plan(&ids[..1], 0).stalls.len() <= 1);
        assert!(p.kills.windows(2).all(|w| w[0].1 <= w[1].1), "in step order: {:?}", p.kills);
    }

    #[test]
    fn what_a_run_ended_before_is_said_apart_and_in_step_order() {
        let p = ChaosPlan {
            kills: vec![(2, 30), (6, 92), (10, 168), (11, 171)],
            server_kills: vec![65],
            ..ChaosPlan::default()
        };
        assert_eq!(
            p.describe_until(Some(149)),
            "agents crashed (robot@step) 2@30 6@92; server killed at step 65; \
             not reached, the run ended at step 149: agent 10 crash @168, agent 11 crash @171"
        );
        assert!(p.describe().contains("10@168 11@171") && !p.describe().contains("not reached"));
    }
}
