//! The rules of one time step (docs/model.md "One time step"), in one place.
//!
//! Every runtime calls this module: the validator replays traces through
//! [`Stepper::apply`], the simulator and the lattice-server arbitrate requests
//! through [`Stepper::arbitrate`]. Nothing else decides what a legal step is.
//!
//! Preconditions and the rules about what was *requested* (1, 4, 10, 11) are
//! checked on the actions as given; the rules about what *happens* (2, 3, 5
//! to 9) on the effects, where an `attach`, `detach` or `clear` hit by a
//! connection failure has none. A robot cleared in a step has its body cell
//! and foot in S and none in E; it leaves the configuration when the step
//! is committed. A step is checked by applying its lattice changes in
//! place and undoing them when it is rejected, so no copy of the lattice is
//! ever made.

use crate::action::{Action, Event, RobotAction};
use crate::cell::{Cell, Plane};
use crate::config::Configuration;
use crate::connectivity::connected_after_change;
use crate::robot::{Pose, Robot, RobotId};
use rustc_hash::FxHashMap;
use thiserror::Error;

/// The scenario's static rules that a step is checked against (the bounds
/// live in the lattice).
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub struct Rules {
    /// Restricts normals and directions to a plane (rule 10).
    pub plane: Option<Plane>,
}

/// Why a step was rejected.
#[derive(Clone, PartialEq, Eq, Debug, Error)]
pub enum StepError {
    /// The step breaks rule `rule` of docs/model.md.
    #[error("rule {rule}: {detail} (robots {robots:?})")]
    Rule {
        /// The rule number, 1 to 11.
        rule: u8,
        /// The robots involved, ascending.
        robots: Vec<RobotId>,
        /// What happened.
        detail: String,
    },
    /// The step names a robot that does not exist, or one robot twice.
    #[error("malformed step: {0}")]
    Malformed(String),
}

impl StepError {
    /// The rule number, when a rule was broken.
    pub fn rule(&self) -> Option<u8> {
        match self {
            StepError::Rule { rule, .. } => Some(*rule),
            StepError::Malformed(_) => None,
        }
    }
}

/// What a legal step did, for the metrics.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub struct StepStats {
    /// `move` actions.
    pub moves: u64,
    /// Effective detaches.
    pub detaches: u64,
    /// Effective attaches.
    pub attaches: u64,
    /// Voxels handed over (a give/take pair, or a take from a failed robot).
    pub handoffs: u64,
    /// Live robots that waited.
    pub waits: u64,
    /// Robots cleared off the structure (effective clears).
    pub cleared: u64,
    /// Attaches, detaches and clears that a connection failure voided.
    pub failed_actions: u64,
}

/// A rejected request of an arbitrated step.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct Rejection {
    /// The robot, which waits instead.
    pub robot: RobotId,
    /// What it asked for.
    pub action: Action,
    /// The rule its request broke.
    pub rule: u8,
}

/// The outcome of an arbitrated step.
#[derive(Clone, PartialEq, Eq, Debug, Default)]
pub struct Arbitration {
    /// The actions applied (waits left out), by robot id.
    pub accepted: Vec<RobotAction>,
    /// The requests dropped, in the order they were dropped.
    pub rejected: Vec<Rejection>,
    /// What the applied step did.
    pub stats: StepStats,
}

struct Violation {
    rule: u8,
    /// Every robot involved.
    who: Vec<usize>,
    /// The robot whose own request is at fault, when the rule is about one
    /// request (a precondition) rather than a conflict between several.
    culprit: Option<usize>,
    detail: String,
}

fn violation(rule: u8, who: Vec<usize>, detail: String) -> Violation {
    Violation { rule, who, culprit: None, detail }
}

/// Applies steps; holds scratch space so that stepping allocates nothing in
/// the steady state. One per thread.
#[derive(Default)]
pub struct Stepper {
    acts: Vec<Action>,
    failed: Vec<bool>,
    conn_failed: Vec<bool>,
    end_pose: Vec<Pose>,
    end_carry: Vec<bool>,
    removed: Vec<Cell>,
    removed_by: Vec<usize>,
    added: Vec<Cell>,
    added_by: Vec<usize>,
    requested_detach: Vec<(Cell, usize)>,
    requested_attach: Vec<(Cell, usize)>,
    taken_failed: Vec<(usize, usize)>,
    /// Per robot: cleared by this step (it has no body or foot in E).
    cleared: Vec<bool>,
    /// (cleared robot, clearing robot) for every requested clear, voided or not.
    requested_clear: Vec<(usize, usize)>,
    start_body: FxHashMap<Cell, usize>,
    end_body: FxHashMap<Cell, usize>,
    feet: FxHashMap<Cell, usize>,
}

impl Stepper {
    /// A stepper with empty scratch space.
    pub fn new() -> Self {
        Self::default()
    }

    /// The voxels removed and the cells filled by the last step applied
    /// (valid after a successful `apply` or `arbitrate`).
    pub fn last_changes(&self) -> (&[Cell], &[Cell]) {
        (&self.removed, &self.added)
    }

    /// Applies one step to `cfg`: the events (at the start of the step), then
    /// every robot's action at once. On error `cfg` is unchanged.
    pub fn apply(
        &mut self,
        cfg: &mut Configuration,
        rules: &Rules,
        actions: &[RobotAction],
        events: &[Event],
    ) -> Result<StepStats, StepError> {
        self.load(cfg, actions, events, false)?;
        match self.evaluate(cfg, rules) {
            Ok(stats) => {
                self.commit(cfg);
                Ok(stats)
            }
            Err(v) => Err(self.to_error(cfg, v)),
        }
    }

    /// Arbitrates requested actions the way the lattice-server does: drops the
    /// offending requests (those robots wait) until the step is legal, then
    /// applies it. On every conflict the robot with the lowest id keeps its
    /// action: of the robots a broken rule names, the highest id with a
    /// non-wait action is dropped, and the step is checked again. Requests for
    /// unknown robots, and repeated requests, are dropped (rule 1).
    pub fn arbitrate(
        &mut self,
        cfg: &mut Configuration,
        rules: &Rules,
        requested: &[RobotAction],
        events: &[Event],
    ) -> Result<Arbitration, StepError> {
        let mut rejected = self.load(cfg, requested, events, true)?;
        // Requests that break a rule on their own go in one pass.
        for i in 0..cfg.robots().len() {
            if let Some(v) = self.local_violation(cfg, rules, i) {
                if v.rule != 1 || !matches!(self.acts[i], Action::Give(_) | Action::Take(_)) {
                    rejected.push(Rejection { robot: cfg.robots()[i].id, action: self.acts[i], rule: v.rule });
                    self.acts[i] = Action::Wait;
                }
            }
        }
        loop {
            match self.evaluate(cfg, rules) {
                Ok(stats) => {
                    let accepted = cfg
                        .robots()
                        .iter()
                        .zip(&self.acts)
                        .filter(|(_, a)| **a != Action::Wait)
                        .map(|(r, a)| RobotAction::new(r.id, *a))
                        .collect();
                    self.commit(cfg);
                    return Ok(Arbitration { accepted, rejected, stats });
                }
                Err(v) => {
                    let acting = |i: &usize| self.acts[*i] != Action::Wait;
                    let drop = v
                        .culprit
                        .filter(acting)
                        .or_else(|| v.who.iter().copied().filter(acting).max_by_key(|&i| cfg.robots()[i].id));
                    let Some(i) = drop else {
                        // Only waiting robots are involved: the start state itself is invalid.
                        return Err(self.to_error(cfg, v));
                    };
                    rejected.push(Rejection { robot: cfg.robots()[i].id, action: self.acts[i], rule: v.rule });
                    self.acts[i] = Action::Wait;
                }
            }
        }
    }

    fn to_error(&self, cfg: &Configuration, v: Violation) -> StepError {
        let mut robots: Vec<RobotId> = v.who.iter().map(|&i| cfg.robots()[i].id).collect();
        robots.sort_unstable();
        robots.dedup();
        StepError::Rule { rule: v.rule, robots, detail: v.detail }
    }

    /// Fills the dense per-robot arrays from the step's actions and events.
    /// In lenient mode, unknown and repeated robots are dropped (and reported)
    /// instead of rejected.
    fn load(
        &mut self,
        cfg: &Configuration,
        actions: &[RobotAction],
        events: &[Event],
        lenient: bool,
    ) -> Result<Vec<Rejection>, StepError> {
        let n = cfg.robots().len();
        let mut dropped = Vec::new();
        self.acts.clear();
        self.acts.resize(n, Action::Wait);
        self.failed.clear();
        self.failed.extend(cfg.robots().iter().map(|r| r.failed));
        self.conn_failed.clear();
        self.conn_failed.resize(n, false);
        let mut seen = vec![false; if lenient { n } else { 0 }];
        for ra in actions {
            let Some(i) = cfg.robot_index(ra.robot) else {
                if lenient {
                    dropped.push(Rejection { robot: ra.robot, action: ra.action, rule: 1 });
                    continue;
                }
                return Err(StepError::Malformed(format!("action for unknown robot {}", ra.robot)));
            };
            let repeated = if lenient { std::mem::replace(&mut seen[i], true) } else { self.acts[i] != Action::Wait };
            if repeated {
                if lenient {
                    dropped.push(Rejection { robot: ra.robot, action: ra.action, rule: 1 });
                    continue;
                }
                return Err(StepError::Malformed(format!("robot {} has two actions", ra.robot)));
            }
            self.acts[i] = ra.action;
        }
        for e in events {
            let (Event::RobotFailed { robot } | Event::ConnectionFailed { robot }) = e else { continue };
            let Some(i) = cfg.robot_index(*robot) else {
                return Err(StepError::Malformed(format!("event for unknown robot {robot}")));
            };
            if matches!(e, Event::RobotFailed { .. }) {
                self.failed[i] = true;
            } else {
                self.conn_failed[i] = true;
            }
        }
        Ok(dropped)
    }

    /// Rules 11, 10, 1 and 9 for robot `i` alone (the pairing of a handoff is
    /// part of rule 1 and is checked here too, against the partner's action).
    fn local_violation(&self, cfg: &Configuration, rules: &Rules, i: usize) -> Option<Violation> {
        self.request_violation(cfg, rules, i).map(|mut v| {
            v.culprit = Some(i);
            v
        })
    }

    /// Rules 11 and 10 (a failed robot only waits; a planar run stays in
    /// its plane), a move direction tangent to the normal, then
    /// [`Self::action_violation`].
    fn request_violation(&self, cfg: &Configuration, rules: &Rules, i: usize) -> Option<Violation> {
        let r = &cfg.robots()[i];
        let a = self.acts[i];
        if a == Action::Wait {
            return None;
        }
        if self.failed[i] {
            return Some(violation(11, vec![i], format!("robot {} has failed and may only wait, not {a}", r.id)));
        }
        let n = r.pose.normal;
        if let Some(p) = rules.plane {
            if !p.contains(n) {
                return Some(violation(
                    10,
                    vec![i],
                    format!("robot {}'s normal {n} is outside plane {}", r.id, p.as_str()),
                ));
            }
            if let Some(d) = a.dir() {
                if !p.contains(d) {
                    return Some(violation(
                        10,
                        vec![i],
                        format!("robot {}'s {a} is outside plane {}", r.id, p.as_str()),
                    ));
                }
            }
        }
        if let Some(d) = a.dir().filter(|d| !d.is_perpendicular(n)) {
            let why = format!("robot {}: {a}: {d} is not tangent to the normal {n}", r.id);
            return Some(violation(1, vec![i], why));
        }
        self.action_violation(cfg, i)
    }

    /// Rule 1's preconditions of robot `i`'s action, and rule 9 (the bounds).
    fn action_violation(&self, cfg: &Configuration, i: usize) -> Option<Violation> {
        let robots = cfg.robots();
        let l = &cfg.lattice;
        let r = &robots[i];
        let a = self.acts[i];
        let n = r.pose.normal;
        let foot = r.pose.foot;
        // The reason is written only for a request that breaks the rule:
        // most requests are legal, and the planner checks thousands a second.
        let pre = |ok: bool, why: &dyn Fn() -> String| {
            if ok {
                None
            } else {
                Some(violation(1, vec![i], format!("robot {}: {a}: {}", r.id, why())))
            }
        };
        let bounds = l.bounds();
        match a {
            Action::Wait => {}
            Action::Move(d) => {
                let (p, _) = r.pose.moved(d, l);
                if !bounds.contains(p.body()) {
                    return Some(violation(
                        9,
                        vec![i],
                        format!("robot {}: {a} takes its body to {} outside the bounds", r.id, p.body()),
                    ));
                }
            }
            Action::Detach(d) => {
                let v = pre(!r.carrying, &|| "already carrying".to_string())
                    .or_else(|| pre(l.contains(foot.step(d)), &|| format!("no voxel at {}", foot.step(d))))
                    .or_else(|| {
                        pre(!l.contains(foot.step(d).step(n)), &|| {
                            format!("{} above the voxel is not free", foot.step(d).step(n))
                        })
                    });
                if v.is_some() {
                    return v;
                }
            }
            Action::Attach(d) => {
                let v = pre(r.carrying, &|| "not carrying".to_string())
                    .or_else(|| pre(!l.contains(foot.step(d)), &|| format!("{} already holds a voxel", foot.step(d))))
                    .or_else(|| {
                        pre(!l.contains(foot.step(d).step(n)), &|| {
                            format!("{} above the cell is not free", foot.step(d).step(n))
                        })
                    });
                if v.is_some() {
                    return v;
                }
                if !bounds.contains(foot.step(d)) {
                    return Some(violation(
                        9,
                        vec![i],
                        format!("robot {}: {a} places a voxel at {} outside the bounds", r.id, foot.step(d)),
                    ));
                }
            }
            Action::Clear(_) | Action::Give(_) | Action::Take(_) => return self.exchange_violation(cfg, i),
        }
        None
    }

    /// Rule 1's preconditions of robot `i`'s clear, give or take: its
    /// partner, their hands, their agreement, adjacent bodies.
    fn exchange_violation(&self, cfg: &Configuration, i: usize) -> Option<Violation> {
        let robots = cfg.robots();
        let r = &robots[i];
        let a = self.acts[i];
        // The reason is written only for a request that breaks the rule:
        // most requests are legal, and the planner checks thousands a second.
        let pre = |ok: bool, why: &dyn Fn() -> String| {
            if ok {
                None
            } else {
                Some(violation(1, vec![i], format!("robot {}: {a}: {}", r.id, why())))
            }
        };
        match a {
            Action::Clear(to) => {
                let Some(j) = cfg.robot_index(to).filter(|&j| j != i) else {
                    return pre(false, &|| format!("no other robot {to}"));
                };
                let o = &robots[j];
                let v = pre(!r.carrying, &|| "carrying".to_string())
                    .or_else(|| pre(self.failed[j], &|| format!("robot {to} has not failed")))
                    .or_else(|| pre(!o.carrying, &|| format!("robot {to} still carries a voxel")))
                    .or_else(|| {
                        pre(r.body().is_adjacent(o.body()), &|| {
                            format!("body cells {} and {} are not adjacent", r.body(), o.body())
                        })
                    });
                if let Some(mut v) = v {
                    v.who.push(j);
                    return Some(v);
                }
            }
            Action::Give(to) | Action::Take(to) => {
                let give = matches!(a, Action::Give(_));
                let Some(j) = cfg.robot_index(to).filter(|&j| j != i) else {
                    return pre(false, &|| format!("no other robot {to}"));
                };
                let o = &robots[j];
                let v = if give {
                    pre(r.carrying, &|| "not carrying".to_string())
                        .or_else(|| pre(!o.carrying, &|| format!("robot {to} is carrying")))
                        .or_else(|| {
                            pre(self.acts[j] == Action::Take(r.id), &|| {
                                format!("robot {to} does not take from {}", r.id)
                            })
                        })
                } else {
                    pre(!r.carrying, &|| "already carrying".to_string())
                        .or_else(|| pre(o.carrying, &|| format!("robot {to} is not carrying")))
                        .or_else(|| {
                            pre(self.acts[j] == Action::Give(r.id) || self.failed[j], &|| {
                                format!("robot {to} does not give to {} and has not failed", r.id)
                            })
                        })
                };
                if let Some(mut v) = v {
                    v.who.push(j);
                    return Some(v);
                }
                if !r.body().is_adjacent(o.body()) {
                    return Some(violation(
                        1,
                        vec![i, j],
                        format!("robot {}: {a}: body cells {} and {} are not adjacent", r.id, r.body(), o.body()),
                    ));
                }
            }
            _ => {}
        }
        None
    }

    /// Checks the loaded step. On success the lattice of `cfg` has become the
    /// step's result (the robots are updated by `commit`); on error `cfg` is
    /// as it was.
    fn evaluate(&mut self, cfg: &mut Configuration, rules: &Rules) -> Result<StepStats, Violation> {
        self.reset(cfg);
        let stats = self.effects(cfg, rules)?;
        let robots: &[Robot] = cfg.robots();
        self.check_bodies(robots)?;
        self.check_requests(robots)?;
        self.check_attached_cells(robots)?;
        self.check_detached_voxels(robots)?;
        self.apply_checked(cfg)?;
        Ok(stats)
    }

    /// Empties the buffers of the last step.
    fn reset(&mut self, cfg: &Configuration) {
        self.end_pose.clear();
        self.end_carry.clear();
        self.end_pose.extend(cfg.robots().iter().map(|r| r.pose));
        self.end_carry.extend(cfg.robots().iter().map(|r| r.carrying));
        self.removed.clear();
        self.removed_by.clear();
        self.added.clear();
        self.added_by.clear();
        self.requested_detach.clear();
        self.requested_attach.clear();
        self.taken_failed.clear();
        self.cleared.clear();
        self.cleared.resize(cfg.robots().len(), false);
        self.requested_clear.clear();
    }

    /// Rule 1 for each robot alone ([`Self::local_violation`]), and what
    /// each action does: the poses and hands at the end, the voxels
    /// removed and added, the requests (rule 4's input), the robots cleared.
    fn effects(&mut self, cfg: &Configuration, rules: &Rules) -> Result<StepStats, Violation> {
        let mut stats = StepStats::default();
        let robots: &[Robot] = cfg.robots();
        for (i, r) in robots.iter().enumerate() {
            if let Some(v) = self.local_violation(cfg, rules, i) {
                return Err(v);
            }
            let foot = r.pose.foot;
            match self.acts[i] {
                Action::Wait => {
                    if !self.failed[i] {
                        stats.waits += 1;
                    }
                }
                Action::Move(d) => {
                    self.end_pose[i] = r.pose.moved(d, &cfg.lattice).0;
                    stats.moves += 1;
                }
                Action::Detach(d) => {
                    self.requested_detach.push((foot.step(d), i));
                    if self.conn_failed[i] {
                        stats.failed_actions += 1;
                    } else {
                        self.removed.push(foot.step(d));
                        self.removed_by.push(i);
                        self.end_carry[i] = true;
                    }
                }
                Action::Attach(d) => {
                    self.requested_attach.push((foot.step(d), i));
                    if self.conn_failed[i] {
                        stats.failed_actions += 1;
                    } else {
                        self.added.push(foot.step(d));
                        self.added_by.push(i);
                        self.end_carry[i] = false;
                    }
                }
                Action::Clear(to) => {
                    let j = cfg.robot_index(to).expect("checked by local_violation");
                    self.requested_clear.push((j, i));
                    if self.conn_failed[i] {
                        stats.failed_actions += 1;
                    } else {
                        self.cleared[j] = true;
                        stats.cleared += 1;
                    }
                }
                Action::Give(_) => self.end_carry[i] = false,
                Action::Take(from) => {
                    let j = cfg.robot_index(from).expect("checked by local_violation");
                    self.end_carry[i] = true;
                    stats.handoffs += 1;
                    if self.failed[j] {
                        self.end_carry[j] = false;
                        self.taken_failed.push((j, i));
                    }
                }
            }
        }
        stats.detaches = self.removed.len() as u64;
        stats.attaches = self.added.len() as u64;
        Ok(stats)
    }

    /// Rule 2: distinct body cells at the end; rule 3: no swaps. A robot
    /// cleared in this step has a body in S and none in E.
    fn check_bodies(&mut self, robots: &[Robot]) -> Result<(), Violation> {
        self.start_body.clear();
        self.end_body.clear();
        for (i, r) in robots.iter().enumerate() {
            self.start_body.insert(r.body(), i);
            if self.cleared[i] {
                continue;
            }
            if let Some(j) = self.end_body.insert(self.end_pose[i].body(), i) {
                return Err(violation(
                    2,
                    vec![j, i],
                    format!("robots {} and {} both end in {}", robots[j].id, r.id, self.end_pose[i].body()),
                ));
            }
        }
        for (i, r) in robots.iter().enumerate() {
            let eb = self.end_pose[i].body();
            if eb != r.body() {
                if let Some(&j) = self.start_body.get(&eb) {
                    if j != i && !self.cleared[j] && self.end_pose[j].body() == r.body() {
                        return Err(violation(
                            3,
                            vec![i, j],
                            format!("robots {} and {} swap body cells {} and {}", r.id, robots[j].id, r.body(), eb),
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// Rule 4: one request per cell and voxel; one clear per robot, and one
    /// take per failed robot's voxel.
    fn check_requests(&mut self, robots: &[Robot]) -> Result<(), Violation> {
        for list in [&mut self.requested_detach, &mut self.requested_attach] {
            list.sort_unstable();
            for w in list.windows(2) {
                if w[0].0 == w[1].0 {
                    return Err(violation(
                        4,
                        vec![w[0].1, w[1].1],
                        format!("robots {} and {} both act on {}", robots[w[0].1].id, robots[w[1].1].id, w[0].0),
                    ));
                }
            }
        }
        // One clear per robot, and one take per failed robot's voxel.
        for (list, what) in
            [(&mut self.requested_clear, "clear robot"), (&mut self.taken_failed, "take the voxel of failed robot")]
        {
            if let Some((j, a, b)) = first_repeat(list) {
                let (a_id, b_id, j_id) = (robots[a].id, robots[b].id, robots[j].id);
                return Err(violation(4, vec![a, b], format!("robots {a_id} and {b_id} both {what} {j_id}")));
            }
        }
        Ok(())
    }

    /// Rule 5: an attached cell is nobody's body cell.
    fn check_attached_cells(&self, robots: &[Robot]) -> Result<(), Violation> {
        for (k, &c) in self.added.iter().enumerate() {
            if let Some(&j) = self.start_body.get(&c).or_else(|| self.end_body.get(&c)) {
                let i = self.added_by[k];
                return Err(violation(
                    5,
                    vec![i, j],
                    format!("robot {} attaches at {}, the body cell of robot {}", robots[i].id, c, robots[j].id),
                ));
            }
        }
        Ok(())
    }

    /// Rule 6: a detached voxel is nobody's foot (a robot cleared in this
    /// step keeps its foot in S).
    fn check_detached_voxels(&mut self, robots: &[Robot]) -> Result<(), Violation> {
        if !self.removed.is_empty() {
            self.feet.clear();
            for (i, r) in robots.iter().enumerate() {
                self.feet.entry(r.pose.foot).or_insert(i);
                if !self.cleared[i] {
                    self.feet.entry(self.end_pose[i].foot).or_insert(i);
                }
            }
            for (k, &c) in self.removed.iter().enumerate() {
                if let Some(&j) = self.feet.get(&c) {
                    let i = self.removed_by[k];
                    return Err(violation(
                        6,
                        vec![i, j],
                        format!("robot {} detaches {}, the foot of robot {}", robots[i].id, c, robots[j].id),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Rules 7 and 8 look at the resulting lattice: it is built in place,
    /// and put back when either is broken.
    fn apply_checked(&self, cfg: &mut Configuration) -> Result<(), Violation> {
        for &c in &self.removed {
            cfg.lattice.remove(c);
        }
        for &c in &self.added {
            cfg.lattice.insert(c);
        }
        let broken = (|| {
            for (i, p) in self.end_pose.iter().enumerate() {
                if !self.cleared[i] && !p.is_valid_in(&cfg.lattice) {
                    return Some(violation(
                        7,
                        vec![i],
                        format!(
                            "robot {}'s pose {} {} is not valid after the step",
                            cfg.robots()[i].id,
                            p.foot,
                            p.normal
                        ),
                    ));
                }
            }
            let changed = !self.removed.is_empty() || !self.added.is_empty();
            if changed && !connected_after_change(&cfg.lattice, &self.removed, &self.added) {
                let mut who = self.removed_by.clone();
                who.extend(&self.added_by);
                let cells: Vec<String> = self.removed.iter().map(|c| c.to_string()).collect();
                return Some(violation(
                    8,
                    who,
                    format!("the structure falls apart when {} is removed", cells.join(", ")),
                ));
            }
            None
        })();
        if let Some(v) = broken {
            for &c in &self.added {
                cfg.lattice.remove(c);
            }
            for &c in &self.removed {
                cfg.lattice.insert(c);
            }
            return Err(v);
        }
        Ok(())
    }

    fn commit(&self, cfg: &mut Configuration) {
        for (i, r) in cfg.robots_mut().iter_mut().enumerate() {
            r.pose = self.end_pose[i];
            r.carrying = self.end_carry[i];
            r.failed = self.failed[i];
        }
        if self.cleared.iter().any(|&c| c) {
            let mut k = 0;
            cfg.retain_robots(|_| {
                k += 1;
                !self.cleared[k - 1]
            });
        }
    }

    /// The robots cleared off the structure by the last step applied, by
    /// their index in the configuration the step started from.
    pub fn last_cleared(&self) -> impl Iterator<Item = usize> + '_ {
        self.cleared.iter().enumerate().filter(|(_, &c)| c).map(|(i, _)| i)
    }
}

/// The first key that two entries of `list` (key, robot) share, with the
/// two robots; sorts `list`.
fn first_repeat(list: &mut [(usize, usize)]) -> Option<(usize, usize, usize)> {
    list.sort_unstable();
    list.windows(2).find(|w| w[0].0 == w[1].0).map(|w| (w[0].0, w[0].1, w[1].1))
}

/// Applies one step to a copy of `cfg`: the next configuration, or the rule it breaks.
pub fn next_configuration(
    cfg: &Configuration,
    rules: &Rules,
    actions: &[RobotAction],
    events: &[Event],
) -> Result<(Configuration, StepStats), StepError> {
    let mut next = cfg.clone();
    let stats = Stepper::new().apply(&mut next, rules, actions, events)?;
    Ok((next, stats))
}
