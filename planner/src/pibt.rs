//! PIBT's configuration generator, for joint steps of many robots: one
//! joint step out of a configuration, built robot by robot in an order of
//! priority, where a robot that wants a cell another robot stands in asks
//! that robot to move out of it first (priority inheritance), and takes
//! its next choice when that robot cannot (backtracking). Okumura et al.,
//! "Priority Inheritance with Backtracking for Iterative Multi-agent Path
//! Finding" (2022), with Trellis's actions: a robot acts (detach, attach,
//! take, clear) where it can, and otherwise moves down the distance field
//! ([`crate::reach`]) of the voxel or cell the targets give it.
//!
//! The pairwise rules (one robot a cell, no swaps, one action a cell, no
//! attach into a robot's body cell and no detach under a robot's foot, at
//! the step's start or its end) hold by construction; the rest
//! (connectivity, footholds of robots beside a detach or an attach) are
//! checked by the core's step rules, and a robot the broken rule names
//! waits (`Expander::apply_repaired`). Robots that
//! stand where a voxel is to be detached or attached this step rank the
//! moves that leave it first, so that the work is not pinned under them.

use crate::order::Order;
use crate::reach::{self, Reach};
use crate::successors::{Expander, Successor, Target};
use rustc_hash::FxHashMap;
use std::rc::Rc;
use trellis_core::bfs::Bfs;
use trellis_core::{Action, Cell, Configuration, Dir, MoveGraph, Pose, Robot};

/// One robot's action fixed in advance: LaCAM's constraint.
pub type Fixed = (usize, Action);

/// Ranking score of an action whose end leaves work pinned.
const PINNED: i64 = 1 << 40;

/// Generates one joint step at a time; holds scratch space.
pub struct Generator<'a> {
    /// Candidates, targets, the dead-end test and step application.
    pub expander: Expander<'a>,
    /// Robots are given work among the first `window` times as many voxels
    /// (and as many cells) of the order as there are live robots: a wider
    /// window gives more robots work at once, a narrower one keeps the
    /// work closer to the order's (1 by default).
    pub window: usize,
    /// How many empty robots without a voxel of their own may queue behind
    /// the robot a voxel is given to: walking toward work shortens the
    /// walk back from the assembly on large structures, and crowds small
    /// ones (0 or 1).
    pub queue: usize,
    order: Order,
    /// Ranked candidates per robot (scratch).
    ranked: Vec<Vec<Action>>,
    /// Per robot: the end body cell of its chosen action.
    end: Vec<Option<Cell>>,
    /// The end cells chosen so far, and who stands in each cell now.
    reserved: FxHashMap<Cell, usize>,
    occupant: FxHashMap<Cell, usize>,
    /// Cells detached from, attached to or cleared in this step.
    touched: Vec<Cell>,
    /// Every robot's foot now, and the end feet chosen so far.
    feet: Vec<Cell>,
    end_feet: Vec<Cell>,
    chosen: Vec<Action>,
    /// The order robots are decided in (scratch).
    order_scratch: Vec<usize>,
    /// The voxels this step's candidate detaches lift and the cells its
    /// candidate attaches fill: work that a robot standing there pins.
    pinned_feet: Vec<Cell>,
    pinned_bodies: Vec<Cell>,
    /// The parking field of the last lattice hash (see [`Generator::parking`]).
    parking: Option<(u64, Rc<Vec<u16>>)>,
    /// Per carrier: the empty neighbour to hand its voxel to this step, if
    /// one is nearer its target ([`Generator::find_handoffs`]).
    handoff: Vec<Option<usize>>,
}

impl<'a> Generator<'a> {
    /// A generator for the scenario of `expander`, following `order`.
    pub fn new(expander: Expander<'a>, order: Order) -> Self {
        Generator {
            expander,
            window: 1,
            queue: 1,
            order,
            ranked: Vec::new(),
            end: Vec::new(),
            reserved: FxHashMap::default(),
            occupant: FxHashMap::default(),
            touched: Vec::new(),
            feet: Vec::new(),
            end_feet: Vec::new(),
            chosen: Vec::new(),
            order_scratch: Vec::new(),
            pinned_feet: Vec::new(),
            pinned_bodies: Vec::new(),
            parking: None,
            handoff: Vec::new(),
        }
    }

    /// The candidate actions of robot `i` in `cfg` (unranked), as the
    /// constraint tree enumerates them.
    pub fn candidates(&mut self, cfg: &Configuration, lattice_hash: u64, i: usize, out: &mut Vec<Action>) {
        self.guide(cfg, lattice_hash);
        self.expander.candidates(cfg, i, out);
    }

    fn guide(&mut self, cfg: &Configuration, lattice_hash: u64) {
        let live = cfg.robots().iter().filter(|r| !r.failed).count().max(1);
        let k = live.saturating_mul(self.window);
        let plane = self.expander.plane();
        self.expander.allowed = Some(self.order.workable(&cfg.lattice, lattice_hash, k, &self.expander.dead, plane));
    }

    /// One joint step out of `cfg` (whose changeable cells hash to
    /// `lattice_hash`): the robots of `fixed` take their actions, the
    /// others theirs in the order `priority` (robot indices, first
    /// first). `None` when the constraints cannot all hold, or when every
    /// robot would wait.
    pub fn generate(
        &mut self,
        cfg: &Configuration,
        lattice_hash: u64,
        priority: &[usize],
        fixed: &[Fixed],
        reach: &mut Reach,
    ) -> Option<Successor> {
        self.guide(cfg, lattice_hash);
        let n = cfg.robots().len();
        let targets = self.expander.targets_in_order(cfg, lattice_hash, reach, self.queue);
        let parking = self.parking(cfg, lattice_hash);
        self.rank_all(cfg, &targets, &parking);
        self.end.clear();
        self.end.resize(n, None);
        self.reserved.clear();
        self.touched.clear();
        self.end_feet.clear();
        self.feet.clear();
        self.feet.extend(cfg.robots().iter().map(|r| r.pose.foot));
        self.occupant.clear();
        self.occupant.extend(cfg.robots().iter().enumerate().map(|(i, r)| (r.body(), i)));
        self.find_handoffs(cfg, &targets);
        self.chosen.clear();
        self.chosen.resize(n, Action::Wait);
        for &(i, a) in fixed {
            if i >= n || self.end[i].is_some() || !self.try_assign(cfg, i, a) {
                return None;
            }
        }
        // Failed robots stay where they are (rule 11).
        for (i, r) in cfg.robots().iter().enumerate() {
            if r.failed && self.end[i].is_none() && !self.try_assign(cfg, i, Action::Wait) {
                return None;
            }
        }
        // The order robots are decided in: robots with work of their own
        // first, then those sharing work, then the rest, those
        // standing on this step's work first; within each, `priority`'s.
        // PIBT decides a robot once, and a parked robot decided first
        // would stay put in a carrier's way (as an agent at its goal, it
        // ranks last).
        let mut order = std::mem::take(&mut self.order_scratch);
        order.clear();
        order.extend_from_slice(priority);
        // A stable sort: `priority` holds within each group.
        order.sort_by_cached_key(|&i| {
            let r = &cfg.robots()[i];
            match &targets[i] {
                Some(t) if t.own => 0u8,
                Some(_) => 1,
                None if self.pinned_feet.contains(&r.pose.foot) || self.pinned_bodies.contains(&r.body()) => 2,
                None => 3,
            }
        });
        for &i in &order {
            if self.end[i].is_none() && !self.pibt(cfg, i) {
                let own = cfg.robots()[i].body();
                if self.reserved.get(&own).is_some_and(|&k| k != i) {
                    // A constraint took its cell, and it cannot leave.
                    return None;
                }
                self.reserved.insert(own, i);
            }
        }
        self.order_scratch = order;
        let mut out = Vec::with_capacity(1);
        let chosen = std::mem::take(&mut self.chosen);
        self.expander.apply_repaired(cfg, &chosen, &mut out);
        self.chosen = chosen;
        out.pop()
    }

    /// The field of moves from each pose to one off the work (a foot on no
    /// voxel still to remove, a body in no cell still to fill), where the
    /// robots without a target of their own wait: more robots than work
    /// otherwise crowd onto it and pin it under their feet. Cached for the
    /// last lattice.
    fn parking(&mut self, cfg: &Configuration, lattice_hash: u64) -> Rc<Vec<u16>> {
        if let Some((h, f)) = &self.parking {
            if *h == lattice_hash {
                return f.clone();
            }
        }
        let l = &cfg.lattice;
        let plane = self.expander.plane();
        let mut search = Bfs::new();
        search.begin(l.pose_capacity());
        for c in l.iter() {
            for n in Dir::ALL {
                let p = Pose::new(c, n);
                let in_plane = plane.is_none_or(|pl| pl.contains(n));
                if in_plane && p.is_valid_in(l) && l.bounds().contains(p.body()) && !self.on_work(l, p) {
                    if let Some(i) = l.pose_index(p) {
                        search.source(i, p, 0);
                    }
                }
            }
        }
        let graph = MoveGraph::of(l, plane);
        search.run_all(|p, _, f| {
            for q in graph.next(l, p) {
                if let Some(j) = l.pose_index(q) {
                    f.push(j, q);
                }
            }
        });
        let f = Rc::new(search.into_distances());
        self.parking = Some((lattice_hash, f.clone()));
        f
    }

    /// Whether a robot in pose `p` stands on the work: its foot on a voxel
    /// still to remove, or its body in a cell still to fill.
    fn on_work(&self, l: &trellis_core::Lattice, p: Pose) -> bool {
        let s = self.expander.scenario();
        (l.contains(p.foot) && !s.target.contains(p.foot))
            || (!l.contains(p.body()) && s.target.contains(p.body()) && !s.initial.contains(p.body()))
    }

    /// Ranks every robot's candidates: acting first, then moves by the
    /// moves they leave to the robot's target, waiting last among equals;
    /// a robot without a target goes by the `parking` field, waiting first
    /// among equals. Ends that would pin this step's work (a foot on a
    /// voxel to detach, a body in a cell to fill) rank last.
    fn rank_all(&mut self, cfg: &Configuration, targets: &[Option<Target>], parking: &[u16]) {
        let n = cfg.robots().len();
        self.ranked.resize_with(n, Vec::new);
        for i in 0..n {
            let mut c = std::mem::take(&mut self.ranked[i]);
            self.expander.candidates(cfg, i, &mut c);
            self.ranked[i] = c;
        }
        // The cells this step's acting robots would work on.
        let mut pinned_feet = std::mem::take(&mut self.pinned_feet);
        let mut pinned_bodies = std::mem::take(&mut self.pinned_bodies);
        pinned_feet.clear();
        pinned_bodies.clear();
        for (r, c) in cfg.robots().iter().zip(&self.ranked) {
            for a in c {
                match *a {
                    Action::Detach(d) => pinned_feet.push(r.pose.foot.step(d)),
                    Action::Attach(d) => pinned_bodies.push(r.pose.foot.step(d)),
                    _ => {}
                }
            }
        }
        let l = &cfg.lattice;
        for (i, r) in cfg.robots().iter().enumerate() {
            let field = targets.get(i).and_then(|t| t.as_ref()).map(|t| t.field.as_slice());
            let score = |a: &Action| -> i64 {
                let pose = match *a {
                    Action::Move(d) => r.pose.moved(d, l).0,
                    Action::Wait => r.pose,
                    _ => return -1,
                };
                let pinned = pinned_feet.contains(&pose.foot) || pinned_bodies.contains(&pose.body());
                let left = match field {
                    Some(f) => 2 * reach::at(f, l, pose) as i64 + i64::from(*a == Action::Wait),
                    None => 2 * reach::at(parking, l, pose) as i64 + i64::from(*a != Action::Wait),
                };
                left + if pinned { PINNED } else { 0 }
            };
            self.ranked[i].sort_by_key(score);
        }
        self.pinned_feet = pinned_feet;
        self.pinned_bodies = pinned_bodies;
    }

    /// For each carrier with a target, the live empty robot beside it
    /// (bodies adjacent) nearest that target, where handing the voxel over
    /// takes it at least two moves nearer than the carrier's best move
    /// would: a handoff costs both robots the step, and only then does it
    /// shorten the carry (beside each other on one face, robots are a move
    /// apart; across an edge, more). Handing over to any nearer idle robot
    /// instead, as the swarm's bucket brigade does, made LaCAM's plans
    /// longer: its carriers already take the shortest ways.
    fn find_handoffs(&mut self, cfg: &Configuration, targets: &[Option<Target>]) {
        let robots = cfg.robots();
        let l = &cfg.lattice;
        self.handoff.clear();
        self.handoff.resize(robots.len(), None);
        for (i, r) in robots.iter().enumerate().filter(|(_, r)| r.carrying && !r.failed) {
            let Some(f) = targets.get(i).and_then(|t| t.as_ref()).map(|t| t.field.as_slice()) else { continue };
            let best_move = self.ranked[i]
                .iter()
                .filter_map(|a| match *a {
                    Action::Move(d) => Some(reach::at(f, l, r.pose.moved(d, l).0) as i64),
                    _ => None,
                })
                .min()
                .unwrap_or(reach::UNREACHABLE as i64);
            let partner = r
                .body()
                .neighbours()
                .filter_map(|c| self.occupant.get(&c).copied())
                .filter(|&j| !robots[j].carrying && !robots[j].failed)
                .map(|j| (reach::at(f, l, robots[j].pose) as i64, j))
                .filter(|&(v, _)| v + 1 < best_move)
                .min();
            self.handoff[i] = partner.map(|(_, j)| j);
        }
    }

    /// Hands robot `i`'s voxel to its handoff partner, when both are free
    /// to stay where they are this step.
    fn try_handoff(&mut self, cfg: &Configuration, i: usize) -> bool {
        let Some(j) = self.handoff[i] else { return false };
        if self.end[j].is_some() {
            return false;
        }
        let (ri, rj) = (cfg.robots()[i].id, cfg.robots()[j].id);
        if !self.try_assign(cfg, i, Action::Give(rj)) {
            return false;
        }
        if !self.try_assign(cfg, j, Action::Take(ri)) {
            self.unassign(cfg, i, Action::Give(rj));
            return false;
        }
        true
    }

    /// Robot `i` takes its best action that the choices so far allow,
    /// first asking the robot standing in the cell it would enter to move
    /// out (recursively). When none is left, it stays where it is and the
    /// answer is false: as in PIBT, a robot is decided once, so a step
    /// costs each robot its candidates at most once.
    fn pibt(&mut self, cfg: &Configuration, i: usize) -> bool {
        if self.try_handoff(cfg, i) {
            return true;
        }
        let cands = std::mem::take(&mut self.ranked[i]);
        let mut ok = false;
        for &a in &cands {
            if !self.try_assign(cfg, i, a) {
                continue;
            }
            let end = self.end[i].expect("just assigned");
            match self.occupant.get(&end).copied() {
                Some(j) if j != i && self.end[j].is_none() && !self.pibt(cfg, j) => {
                    // `j` stays: its cell is its own again.
                    self.unassign(cfg, i, a);
                    self.reserved.insert(end, j);
                }
                _ => {
                    ok = true;
                    break;
                }
            }
        }
        self.ranked[i] = cands;
        if !ok {
            // Its cell is held by whoever asked it to move, who gives it back.
            self.end[i] = Some(cfg.robots()[i].body());
            self.chosen[i] = Action::Wait;
        }
        ok
    }

    /// The body cell robot `r` ends in after `a`.
    fn end_of(cfg: &Configuration, r: &Robot, a: Action) -> Cell {
        match a {
            Action::Move(d) => r.pose.moved(d, &cfg.lattice).0.body(),
            _ => r.body(),
        }
    }

    /// The foot voxel robot `r` ends on after `a`.
    fn end_foot(cfg: &Configuration, r: &Robot, a: Action) -> Cell {
        match a {
            Action::Move(d) => r.pose.moved(d, &cfg.lattice).0.foot,
            _ => r.pose.foot,
        }
    }

    /// The cell `a` detaches from, attaches to or clears.
    fn touch_of(cfg: &Configuration, r: &Robot, a: Action) -> Option<Cell> {
        match a {
            Action::Detach(d) | Action::Attach(d) => Some(r.pose.foot.step(d)),
            Action::Clear(id) => cfg.robot(id).map(|o| o.body()),
            _ => None,
        }
    }

    /// Gives robot `i` action `a` when the pairwise rules allow it beside
    /// the choices so far: its end cell free, no swap with a robot
    /// already placed, no cell touched twice.
    fn try_assign(&mut self, cfg: &Configuration, i: usize, a: Action) -> bool {
        let r = &cfg.robots()[i];
        let end = Self::end_of(cfg, r, a);
        if self.reserved.contains_key(&end) {
            return false;
        }
        let swap = self.occupant.get(&end).is_some_and(|&j| j != i && self.end[j] == Some(r.body()));
        let touch = Self::touch_of(cfg, r, a);
        if swap || touch.is_some_and(|t| self.touched.contains(&t)) {
            return false;
        }
        // Rules 5 and 6: no attach into a body cell, no detach under a
        // foot, in S or in E; so neither a robot's work where another
        // stands or ends, nor a robot's end on work chosen before it. A
        // touched cell under an end foot was detached (feet stand on
        // voxels), and one at an end body was attached (a cleared robot's
        // cell is reserved by its wait).
        let end_foot = Self::end_foot(cfg, r, a);
        let blocked = match a {
            Action::Detach(d) => {
                let c = r.pose.foot.step(d);
                self.feet.contains(&c) || self.end_feet.contains(&c)
            }
            Action::Attach(d) => {
                let c = r.pose.foot.step(d);
                self.occupant.contains_key(&c) || self.reserved.contains_key(&c)
            }
            _ => self.touched.contains(&end_foot) || self.touched.contains(&end),
        };
        if blocked {
            return false;
        }
        self.end_feet.push(end_foot);
        self.touched.extend(touch);
        self.reserved.insert(end, i);
        self.end[i] = Some(end);
        self.chosen[i] = a;
        true
    }

    fn unassign(&mut self, cfg: &Configuration, i: usize, a: Action) {
        let r = &cfg.robots()[i];
        if let Some(end) = self.end[i].take() {
            self.reserved.remove(&end);
        }
        let foot = Self::end_foot(cfg, r, a);
        if let Some(k) = self.end_feet.iter().rposition(|&c| c == foot) {
            self.end_feet.swap_remove(k);
        }
        if let Some(t) = Self::touch_of(cfg, r, a) {
            if let Some(k) = self.touched.iter().rposition(|&c| c == t) {
                self.touched.remove(k);
            }
        }
        self.chosen[i] = Action::Wait;
    }
}
