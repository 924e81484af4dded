//! One robot's mind: its memory, generator, belief and own guide, and the
//! order in which a step goes through them. The simulator and the agent
//! process both drive a robot through exactly these calls, so one seed
//! gives one trace in both.

use crate::belief::Belief;
use crate::own_guide::{OwnGuide, SearchWork};
use crate::worklist::WorkList;
use crate::{policy, robot_rng, Memory, Proposal};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;
use trellis_compiler::GradientMap;
use trellis_core::{Action, Robot, RobotId};
use trellis_wire::gossip::Digest;
use trellis_wire::view::{Guidance, ViewMsg};

/// Whether the robot of `msg` sends a digest this step: the run has
/// messages, someone is in range, and the robot has not failed.
pub fn speaks(msg: &ViewMsg) -> bool {
    msg.comm_radius > 0 && !msg.hears.is_empty() && !msg.view.me.failed
}

/// The time a mind spent on its stages of round 1, for profiles (a
/// measurement, never an input to a decision).
#[derive(Clone, Copy, Debug, Default)]
pub struct MindTimes {
    /// Taking in digests and the view (`Belief::absorb`, `sense`, `tick`).
    pub belief: std::time::Duration,
    /// The own guide's fields.
    pub guide: std::time::Duration,
    /// The proposal, and the digest to send.
    pub policy: std::time::Duration,
}

impl MindTimes {
    /// Adds `o`'s times.
    pub fn add(&mut self, o: MindTimes) {
        self.belief += o.belief;
        self.guide += o.guide;
        self.policy += o.policy;
    }
}

/// One robot's state across steps.
#[derive(Clone, Debug)]
pub struct Mind {
    memory: Memory,
    rng: ChaCha8Rng,
    belief: Belief,
    guide: OwnGuide,
    /// The digests heard in the last step, with their senders, taken in at
    /// the next.
    heard: Vec<(RobotId, Digest)>,
    times: MindTimes,
}

impl Mind {
    /// The mind of robot `id` in a run seeded by `seed`, knowing only the map.
    pub fn new(id: RobotId, seed: u64, map: &GradientMap, work: &WorkList) -> Self {
        Mind {
            memory: Memory::default(),
            rng: robot_rng(seed, id),
            belief: Belief::new(id, map, work),
            guide: OwnGuide::default(),
            heard: Vec::new(),
            times: MindTimes::default(),
        }
    }

    /// The mind, its own guide's fields repaired from the last one where
    /// it can (`on`: the same fields, at another cost; see
    /// [`crate::own_field`]) or each searched afresh.
    pub fn with_repair(mut self, on: bool) -> Self {
        self.guide.repair = on;
        self
    }

    /// Round 1: takes in the digests heard last step and what the view
    /// shows, then proposes; returns the proposal and the digest to send
    /// with it (empty when the run has no messages or the robot failed).
    pub fn propose(&mut self, msg: &ViewMsg, map: &GradientMap, work: &WorkList) -> (Proposal, Digest) {
        let view = &msg.view;
        let guidance = match &msg.oracle {
            Some(g) => g.clone(),
            None => self.own_guidance(msg, map, work),
        };
        let t = Instant::now();
        let digest = if speaks(msg) { self.belief.digest(work) } else { Digest::default() };
        let p = policy::propose(view, &guidance, map, &self.memory, &mut self.rng);
        self.times.policy += t.elapsed();
        (p, digest)
    }

    fn own_guidance(&mut self, msg: &ViewMsg, map: &GradientMap, work: &WorkList) -> Guidance {
        let view = &msg.view;
        let t = Instant::now();
        for (from, d) in std::mem::take(&mut self.heard) {
            self.belief.absorb(&d, from, work, view.t);
        }
        self.belief.sense(view, work);
        self.belief.tick(work, view.t);
        let sensed = Instant::now();
        self.times.belief += sensed - t;
        if view.me.failed {
            return Guidance { front: self.belief.front(work), guide: Vec::new() };
        }
        let g = self.guide.guidance(&mut self.belief, view, map, work);
        self.times.guide += sensed.elapsed();
        g
    }

    /// Round 1, heard: the digest of robot `from`, kept for the next step
    /// if `msg` (the robot's message of this step) says it is in range. A
    /// digest that breaks the caps, names no work of the map or a robot
    /// that is none of the run's is refused, with the reason, and its
    /// sender suspected.
    pub fn hear(
        &mut self,
        msg: &ViewMsg,
        from: RobotId,
        d: Digest,
        map: &GradientMap,
        work: &WorkList,
    ) -> Result<(), String> {
        if !msg.hears.contains(&from) || d.is_empty() {
            return Ok(());
        }
        let is_robot = |id| map.robot_ids.binary_search(&id).is_ok();
        if let Err(e) = d.check(|c| work.place(c).is_some(), is_robot, &map.bounds) {
            // No honest robot sends one: its sender is caught lying.
            self.belief.caught(work, from);
            return Err(format!("robot {from}: {e}"));
        }
        self.heard.push((from, d));
        Ok(())
    }

    /// After the step: the memory learns the outcome of `chose`.
    pub fn observe(&mut self, before: &Robot, after: &Robot, chose: Action, map: &GradientMap, t: u64) {
        policy::observe(&mut self.memory, before, after, chose, map, t);
    }

    /// The belief (for tests and the benchmarks' counts).
    pub fn belief(&self) -> &Belief {
        &self.belief
    }

    /// The time this mind spent on its stages of round 1.
    pub fn times(&self) -> MindTimes {
        self.times
    }

    /// The work the own guide spent on its fields.
    pub fn search_work(&self) -> SearchWork {
        self.guide.work
    }
}
