//! Which robots' agents take part in a multi-process run, as the server
//! sees them: up (liveliness token present), lost (token gone, or too many
//! deadlines missed in a row: the robot fails at the next commit) or
//! cleared off the structure (out of the run for good, whatever its
//! agent's token does). Plain data: the process feeds it what zenoh says.

use rustc_hash::{FxHashMap, FxHashSet};
use std::time::Instant;
use trellis_core::{Action, RobotId};

/// What one step's deadline found, by robot id.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Deadline {
    /// Agents up that sent no final intent in time (their robots wait).
    pub missing: Vec<RobotId>,
    /// Robots to fail at this commit: lost tokens, and `timed_out`.
    pub lost: Vec<RobotId>,
    /// Agents that missed the limit of deadlines in a row at this one.
    pub timed_out: Vec<RobotId>,
}

/// The agents of one run.
#[derive(Debug)]
pub struct Roster {
    ids: Vec<RobotId>,
    alive: FxHashSet<RobotId>,
    /// Robots to fail at the next commit, with when their agent was lost.
    lost_at: FxHashMap<RobotId, Instant>,
    cleared: FxHashSet<RobotId>,
    /// Deadlines missed in a row, per robot.
    missed: FxHashMap<RobotId, u32>,
    missed_limit: u32,
    /// Robots failed because their agent went away: (robot, step,
    /// milliseconds from the loss to the commit that recorded it).
    pub lost_report: Vec<(RobotId, u64, u64)>,
    /// Robots cleared off the structure: (robot, step).
    pub cleared_report: Vec<(RobotId, u64)>,
    /// Robots failed because their agent went away, by the step.
    failed_at: FxHashMap<RobotId, u64>,
    /// Robots so failed whose agent came back since the last
    /// [`Roster::take_returned`]: (robot, the step it failed at).
    returned: Vec<(RobotId, u64)>,
    /// Steps that ended at the deadline with intents missing.
    pub late_steps: u64,
}

impl Roster {
    /// The robots `ids`, none up yet; a robot that misses `missed_limit`
    /// deadlines in a row is lost.
    pub fn new(ids: Vec<RobotId>, missed_limit: u32) -> Self {
        Roster {
            ids,
            alive: FxHashSet::default(),
            lost_at: FxHashMap::default(),
            cleared: FxHashSet::default(),
            missed: FxHashMap::default(),
            missed_limit,
            lost_report: Vec::new(),
            cleared_report: Vec::new(),
            failed_at: FxHashMap::default(),
            returned: Vec::new(),
            late_steps: 0,
        }
    }

    /// The roster of a run resumed from its log, where the robots in
    /// `failed` (robot, step) failed and only those in `present` are
    /// still on the structure (the others were cleared): neither kind is
    /// waited for, as after the commits that failed and cleared them.
    pub fn resumed(mut self, failed: &[(RobotId, u64)], present: &[RobotId]) -> Self {
        self.failed_at.extend(failed.iter().copied());
        let gone = self.ids.iter().copied().filter(|id| !present.contains(id));
        self.cleared.extend(gone);
        self
    }

    /// Whether the step clock waits for robot `id`'s agent: one of the
    /// run's robots, neither cleared nor failed while its agent was away.
    fn expected(&self, id: RobotId) -> bool {
        !self.failed_at.contains_key(&id) && !self.cleared.contains(&id)
    }

    /// Whether robot `id` is one of the run's.
    pub fn has(&self, id: RobotId) -> bool {
        self.ids.contains(&id)
    }

    /// Robot `id`'s agent declared its token. Ignored for a robot not in
    /// the run, which no step may wait for, and once it is cleared; for a
    /// robot that failed while its agent was away, the agent is noted as
    /// returned (see [`Roster::take_returned`]), not up.
    pub fn up(&mut self, id: RobotId) {
        if let Some(&t) = self.failed_at.get(&id) {
            self.returned.push((id, t));
        } else if self.has(id) && !self.cleared.contains(&id) {
            self.alive.insert(id);
        }
    }

    /// The agents returned to robots that failed while they were away,
    /// since the last call: (robot, the step it failed at).
    pub fn take_returned(&mut self) -> Vec<(RobotId, u64)> {
        std::mem::take(&mut self.returned)
    }

    /// Robot `id`'s token went: it fails at the next commit. Returns
    /// whether that is news (its agent was up).
    pub fn down(&mut self, id: RobotId) -> bool {
        let news = !self.cleared.contains(&id) && self.alive.remove(&id);
        if news {
            self.lost_at.insert(id, Instant::now());
        }
        news
    }

    /// The robots of the run.
    pub fn robot_count(&self) -> usize {
        self.ids.len()
    }

    /// Whether robot `id`'s agent is up.
    pub fn is_up(&self, id: RobotId) -> bool {
        self.alive.contains(&id)
    }

    /// The robots whose agents are up.
    pub fn up_count(&self) -> usize {
        self.alive.len()
    }

    /// Whether every robot's agent the clock waits for is up.
    pub fn all_up(&self) -> bool {
        self.ids.iter().filter(|&&id| self.expected(id)).all(|id| self.alive.contains(id))
    }

    /// Gives up on the agents not up yet: their robots fail at step 1.
    /// Returns them.
    pub fn give_up_on_absent(&mut self) -> Vec<RobotId> {
        let absent: Vec<RobotId> =
            self.ids.iter().copied().filter(|&id| self.expected(id) && !self.alive.contains(&id)).collect();
        for &id in &absent {
            self.lost_at.insert(id, Instant::now());
        }
        absent
    }

    /// Whether some agent that is up has not sent its final intent yet.
    pub fn awaits(&self, finals: &FxHashMap<RobotId, Action>) -> bool {
        self.alive.iter().any(|id| !finals.contains_key(id))
    }

    /// The agents up that have not sent their final intent yet, by id.
    pub fn missing(&self, finals: &FxHashMap<RobotId, Action>) -> Vec<RobotId> {
        let mut missing: Vec<RobotId> = self.alive.iter().copied().filter(|id| !finals.contains_key(id)).collect();
        missing.sort_unstable();
        missing
    }

    /// Counts the deadline of a step whose final intents are `finals`.
    pub fn deadline(&mut self, finals: &FxHashMap<RobotId, Action>) -> Deadline {
        let missing = self.missing(finals);
        if !missing.is_empty() {
            self.late_steps += 1;
        }
        let mut lost: Vec<RobotId> = self.lost_at.keys().copied().collect();
        let mut timed_out = Vec::new();
        for &id in &self.ids {
            let m = self.missed.entry(id).or_default();
            if missing.binary_search(&id).is_err() {
                *m = 0;
                continue;
            }
            *m += 1;
            if *m >= self.missed_limit && !lost.contains(&id) {
                self.alive.remove(&id);
                self.lost_at.insert(id, Instant::now());
                lost.push(id);
                timed_out.push(id);
            }
        }
        lost.sort_unstable();
        Deadline { missing, lost, timed_out }
    }

    /// Records the commit of step `t`, which failed `lost` and cleared `gone`.
    pub fn committed(&mut self, t: u64, lost: &[RobotId], gone: &[RobotId]) {
        for id in lost {
            if let Some(at) = self.lost_at.remove(id) {
                self.lost_report.push((*id, t, at.elapsed().as_millis() as u64));
            }
            self.alive.remove(id);
            self.failed_at.insert(*id, t);
        }
        for &id in gone {
            self.alive.remove(&id);
            self.lost_at.remove(&id);
            self.cleared.insert(id);
            self.cleared_report.push((id, t));
        }
    }

    /// The robots lost at step `t`, by id.
    pub fn lost_at_step(&self, t: u64) -> Vec<RobotId> {
        self.lost_report.iter().filter(|l| l.1 == t).map(|l| l.0).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_agent_that_misses_deadlines_in_a_row_is_lost_once() {
        let mut r = Roster::new(vec![0, 1], 2);
        r.up(0);
        r.up(1);
        let mut finals = FxHashMap::default();
        finals.insert(0, Action::Wait);
        assert_eq!(r.deadline(&finals), Deadline { missing: vec![1], lost: vec![], timed_out: vec![] });
        assert_eq!(r.deadline(&finals), Deadline { missing: vec![1], lost: vec![1], timed_out: vec![1] });
        r.committed(2, &[1], &[]);
        assert!(!r.is_up(1) && r.is_up(0));
        assert_eq!(r.lost_at_step(2), vec![1]);
        assert_eq!(r.late_steps, 2);
        // Lost and recorded: not lost again.
        assert_eq!(r.deadline(&finals), Deadline { missing: vec![], lost: vec![], timed_out: vec![] });
    }

    #[test]
    fn an_agent_back_to_a_robot_failed_while_it_was_away_is_not_awaited() {
        let mut r = Roster::new(vec![0, 1], 3);
        r.up(0);
        r.up(1);
        assert!(r.down(1));
        let d = r.deadline(&FxHashMap::default());
        assert_eq!(d.lost, vec![1]);
        r.committed(7, &d.lost, &[]);
        r.up(1);
        assert!(!r.is_up(1), "a failed robot's agent is not waited for");
        assert_eq!(r.take_returned(), vec![(1, 7)]);
        assert_eq!(r.take_returned(), vec![]);
        let mut finals = FxHashMap::default();
        finals.insert(0, Action::Wait);
        assert!(!r.awaits(&finals));
    }

    #[test]
    fn a_cleared_robot_stays_out_whatever_its_token_does() {
        let mut r = Roster::new(vec![0], 3);
        r.up(0);
        r.committed(5, &[], &[0]);
        r.up(0);
        assert!(!r.is_up(0));
        assert_eq!(r.cleared_report, vec![(0, 5)]);
    }
}
