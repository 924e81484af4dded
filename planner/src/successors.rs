//! Joint move steps out of a state, built robot by robot.
//!
//! Each robot gets its own candidate actions, pruned by the rules that need
//! only its own pose (an attach only into an assembly cell, a detach only of
//! a disassembly voxel, tangent directions in the plane, inside the bounds).
//! Where a failed robot that must be dealt with has no pose beside it, a
//! carrier may also attach into a cell that gives it one (a scaffold,
//! [`trellis_core::foothold`]), and a voxel of neither shape may be
//! detached once it is no failed robot's last foothold.
//! The joint steps are then enumerated depth-first, robot by robot, with the
//! pairwise rules (distinct body cells, no swaps, one action per voxel)
//! checked as each robot is added, so the full product is never built; the
//! survivors are checked whole by the core's step rules (connectivity and
//! the rest). In bounded mode each robot keeps only its `branch` best
//! candidates, ranked by how many moves they leave it from a pose that can
//! act on its own target ([`crate::reach`]). Steps into dead ends
//! ([`crate::dead_end`]) are dropped.

use crate::dead_end::DeadEnds;
use crate::reach::{self, Goal, Reach};
use smallvec::SmallVec;
use std::rc::Rc;
use trellis_core::foothold::{must_be_dealt_with, scaffolds_needed, serves};
use trellis_core::{Action, Cell, Configuration, RobotAction, Rules, Scenario, Stepper};

/// Above this many joint combinations, bounded mode prunes per robot.
pub const MAX_JOINT: usize = 512;

/// The most actions the joint steps of one expansion may hold in bounded
/// mode (8 bytes each) before it gives up enumerating them: pruned to
/// `branch` choices a robot, the product still grows as `branch` to the
/// power of the robots (3^60 for 60 robots). Past it, bounded mode builds
/// [`GREEDY_VARIANTS`] joint steps robot by robot instead
/// (`Expander::greedy`). With up to 10 robots at the default branch of 3
/// the product stays below it. Exact mode enumerates everything: it is for
/// instances small enough.
pub const MAX_JOINT_ACTIONS: usize = 1 << 20;

/// The joint steps one expansion builds robot by robot when there are too
/// many to enumerate: each with the robots in another order of priority.
pub const GREEDY_VARIANTS: usize = 16;

/// A distance field of [`crate::reach`]: moves from each pose to one that
/// can act on a voxel or cell.
pub(crate) type Field = Rc<Vec<u16>>;
type Fields = Vec<Field>;

/// A robot's target for PIBT: the field toward its work, and whether that
/// work is its own or shared with the robot it was given to.
#[derive(Clone)]
pub(crate) struct Target {
    /// The field.
    pub field: Field,
    /// Whether no other robot has it.
    pub own: bool,
}

/// One legal joint step and the configuration it leads to.
pub struct Successor {
    /// One action per robot of the configuration it leaves (in robot
    /// order; `Wait` included); `next` lacks the robots it clears.
    pub actions: SmallVec<[Action; 4]>,
    /// The next configuration.
    pub next: Configuration,
    /// Voxels removed by the step (on the stack, as are the others: a
    /// child's heap allocations were a tenth of exact mode's profile).
    pub removed: SmallVec<[Cell; 4]>,
    /// Cells filled by the step.
    pub added: SmallVec<[Cell; 4]>,
}

/// A joint step being built, robot by robot.
#[derive(Default)]
struct Partial {
    /// The actions of the robots chosen so far.
    chosen: Vec<Action>,
    /// Their (start body, end body) cells.
    ends: Vec<(Cell, Cell)>,
    /// The cells they detach from or attach to.
    touched: Vec<Cell>,
}

/// Generates successors; holds scratch space.
pub struct Expander<'a> {
    scenario: &'a Scenario,
    rules: Rules,
    stepper: Stepper,
    /// Candidates kept per robot (`usize::MAX`: all).
    pub branch: usize,
    /// Bounded mode's guide: only these voxels may be detached and these
    /// cells filled (see [`crate::order`]).
    pub allowed: Option<(Vec<Cell>, Vec<Cell>)>,
    /// Whether steps into dead ends are dropped (on by default; a brute
    /// force that checks the pruning turns it off).
    pub prune_dead_ends: bool,
    /// The scenario's dead-end test.
    pub dead: DeadEnds,
    /// Scratch kept between expansions (an allocation each was a tenth of
    /// exact mode's profile): the candidates per robot, the partial joint
    /// step, the step as applied.
    per: Vec<Vec<Action>>,
    partial: Partial,
    acts: Vec<RobotAction>,
    /// The joint steps that pass the pairwise rules, one action per robot
    /// each, back to back: they are told seen or not all together, before
    /// any is applied (see [`Expander::expand`]).
    joint: Vec<Action>,
}

impl<'a> Expander<'a> {
    /// An expander for `scenario`.
    pub fn new(scenario: &'a Scenario, branch: usize) -> Self {
        Expander {
            scenario,
            rules: scenario.rules(),
            stepper: Stepper::new(),
            branch,
            allowed: None,
            prune_dead_ends: true,
            dead: DeadEnds::new(scenario),
            per: Vec::new(),
            partial: Partial::default(),
            acts: Vec::new(),
            joint: Vec::new(),
        }
    }

    /// The scenario it expands for.
    pub fn scenario(&self) -> &'a Scenario {
        self.scenario
    }

    /// The scenario's plane, if it has one.
    pub fn plane(&self) -> Option<trellis_core::Plane> {
        self.rules.plane
    }

    fn is_disassembly(&self, c: Cell) -> bool {
        self.scenario.initial.contains(c) && !self.scenario.target.contains(c)
    }

    fn is_assembly(&self, c: Cell) -> bool {
        self.scenario.target.contains(c) && !self.scenario.initial.contains(c)
    }

    /// Whether a voxel at `c` would be a scaffold: in neither shape. Such a
    /// voxel stands only where a failed robot needed a foothold (an attach
    /// goes into a cell of neither shape only then).
    fn is_scaffold(&self, c: Cell) -> bool {
        !self.scenario.target.contains(c) && !self.scenario.initial.contains(c)
    }

    /// Whether voxel `c` is the last foothold beside a failed robot of
    /// `cfg` that must be dealt with ([`trellis_core::foothold::serves`]):
    /// it is not taken away before that robot is.
    fn serves(&self, cfg: &Configuration, c: Cell) -> bool {
        let l = &cfg.lattice;
        let known = |x: Cell| Some(l.contains(x));
        let dealt_with = |o: &&trellis_core::Robot| must_be_dealt_with(self.scenario, |x| l.contains(x), o);
        cfg.robots().iter().filter(dealt_with).any(|o| serves(&known, self.rules.plane, o.pose, c))
    }

    /// The candidate actions of robot number `i`, pruned by its own rules,
    /// into `out` (cleared first).
    pub fn candidates(&self, cfg: &Configuration, i: usize, out: &mut Vec<Action>) {
        let robots = cfg.robots();
        let r = &robots[i];
        out.clear();
        out.push(Action::Wait);
        if r.failed {
            return;
        }
        let l = &cfg.lattice;
        let n = r.pose.normal;
        let bounds = l.bounds();
        // Scaffolds only where a failed robot is in the way and out of
        // reach: with none failed, nothing is computed.
        let any_failed = robots.iter().any(|o| o.failed);
        let scaffolds = if r.carrying && any_failed { scaffolds_needed(self.scenario, cfg) } else { Vec::new() };
        for m in r.pose.all_moves(l, self.rules.plane) {
            let d = m.dir;
            if bounds.contains(m.to.body()) {
                out.push(Action::Move(d));
            }
            let c = r.pose.foot.step(d);
            let lift_free = !l.contains(c.step(n));
            let ok_d = self.allowed.as_ref().is_none_or(|a| a.0.contains(&c));
            let ok_a = self.allowed.as_ref().is_none_or(|a| a.1.contains(&c));
            let scaffold = |c| self.is_scaffold(c) && !self.serves(cfg, c);
            if !r.carrying && lift_free && l.contains(c) && (self.is_disassembly(c) && ok_d || scaffold(c)) {
                out.push(Action::Detach(d));
            }
            if r.carrying && lift_free && !l.contains(c) && (self.is_assembly(c) && ok_a || scaffolds.contains(&c)) {
                out.push(Action::Attach(d));
            }
        }
        if !r.carrying {
            for o in robots.iter().filter(|o| o.failed && o.body().is_adjacent(r.body())) {
                out.push(if o.carrying { Action::Take(o.id) } else { Action::Clear(o.id) });
            }
        }
    }

    /// Ranks robot `i`'s candidates by the moves they leave to a pose
    /// that can act on its target (`field`), and keeps the best `keep`.
    fn rank(cfg: &Configuration, i: usize, mut cands: Vec<Action>, field: Option<&[u16]>, keep: usize) -> Vec<Action> {
        if cands.len() <= keep {
            return cands;
        }
        let r = &cfg.robots()[i];
        let l = &cfg.lattice;
        let score = |a: &Action| -> i64 {
            let left = |p| field.map_or(0, |f| reach::at(f, l, p) as i64);
            match a {
                Action::Detach(_) | Action::Attach(_) | Action::Take(_) | Action::Clear(_) => -100,
                Action::Move(d) => 2 * left(r.pose.moved(*d, l).0),
                _ => 2 * left(r.pose) + 1,
            }
        };
        cands.sort_by_key(score);
        cands.truncate(keep);
        cands
    }

    /// The fields of moves to a pose that can act on each voxel and cell of
    /// the fronts: the voxels and cells [`Expander::allowed`] lets robots
    /// work on, or else every disassembly voxel and assembly cell on the
    /// structure's surface.
    fn front_fields(&self, cfg: &Configuration, lattice_hash: u64, reach: &mut Reach) -> (Fields, Fields) {
        let l = &cfg.lattice;
        let mut dfront = Vec::new();
        let mut afront = Vec::new();
        if let Some((d, a)) = &self.allowed {
            dfront.clone_from(d);
            afront.clone_from(a);
        } else {
            for c in self.scenario.initial.iter() {
                if l.contains(c) && self.is_disassembly(c) && c.neighbours().any(|n| !l.contains(n)) {
                    dfront.push(c);
                }
            }
            for c in self.scenario.target.iter() {
                if !l.contains(c) && self.is_assembly(c) && c.neighbours().any(|n| l.contains(n)) {
                    afront.push(c);
                }
            }
        }
        let field = |reach: &mut Reach, front: &[Cell], goal| -> Vec<_> {
            front.iter().map(|&c| reach.field(l, lattice_hash, c, goal)).collect()
        };
        (field(reach, &dfront, Goal::Detach), field(reach, &afront, Goal::Attach))
    }

    /// Targets for the robots, nearest first in id order: a disassembly
    /// voxel on the front for an empty robot, an empty assembly cell next
    /// to the structure for a carrying one; each as the field of moves to a
    /// pose that can act on it. A robot left without one of its own shares
    /// the nearest.
    pub(crate) fn targets(&self, cfg: &Configuration, lattice_hash: u64, reach: &mut Reach) -> Vec<Option<Field>> {
        let l = &cfg.lattice;
        let (fd, fa) = self.front_fields(cfg, lattice_hash, reach);
        let mut taken: Vec<(bool, usize)> = Vec::new();
        cfg.robots()
            .iter()
            .map(|r| {
                let fields = if r.carrying { &fa } else { &fd };
                let d = |k: &usize| reach::at(&fields[*k], l, r.pose);
                let best = (0..fields.len())
                    .filter(|k| !taken.contains(&(r.carrying, *k)))
                    .min_by_key(d)
                    .or_else(|| (0..fields.len()).min_by_key(d));
                best.map(|k| {
                    taken.push((r.carrying, k));
                    fields[k].clone()
                })
            })
            .collect()
    }

    /// Targets given in the order of the fronts (the compiler's order,
    /// where it guides): each voxel, then each cell, to the nearest robot
    /// left that can reach it, empty for a voxel and carrying for a cell.
    /// Taken robot by robot instead, the robots nearest to work further on
    /// in the order take it first, and the work that comes first is left
    /// for last, stranding a thin rim of voxels that only one robot at a
    /// time can take apart. A robot left without work of its own shares
    /// the nearest, so that it walks toward the work and queues there
    /// rather than wait where it stands: a carrying one any cell, an empty
    /// one a voxel that fewer than `queue` others share. The others
    /// have none, and park: many more empty robots than voxels crowd onto
    /// the work and pin it under their feet.
    pub(crate) fn targets_in_order(
        &self,
        cfg: &Configuration,
        lattice_hash: u64,
        reach: &mut Reach,
        queue: usize,
    ) -> Vec<Option<Target>> {
        let (fd, fa) = self.front_fields(cfg, lattice_hash, reach);
        let l = &cfg.lattice;
        let robots = cfg.robots();
        let mut out: Vec<Option<Target>> = vec![None; robots.len()];
        for (fields, carrying) in [(&fd, false), (&fa, true)] {
            for f in fields {
                let nearest = (0..robots.len())
                    .filter(|&i| out[i].is_none() && robots[i].carrying == carrying && !robots[i].failed)
                    .map(|i| (reach::at(f, l, robots[i].pose), i))
                    .filter(|&(d, _)| d != reach::UNREACHABLE)
                    .min();
                if let Some((_, i)) = nearest {
                    out[i] = Some(Target { field: f.clone(), own: true });
                }
            }
        }
        let mut queued = vec![0usize; fd.len()];
        for (i, r) in robots.iter().enumerate() {
            if out[i].is_some() || r.failed {
                continue;
            }
            let d = |f: &Field| reach::at(f, l, r.pose);
            let nearest = if r.carrying {
                fa.iter().filter(|f| d(f) != reach::UNREACHABLE).min_by_key(|f| d(f))
            } else {
                let k = (0..fd.len())
                    .filter(|&k| queued[k] < queue && d(&fd[k]) != reach::UNREACHABLE)
                    .min_by_key(|&k| d(&fd[k]));
                k.map(|k| {
                    queued[k] += 1;
                    &fd[k]
                })
            };
            out[i] = nearest.map(|f| Target { field: f.clone(), own: false });
        }
        out
    }

    /// Every legal joint step out of `cfg` (the all-wait step left out);
    /// `lattice_hash` is the hash of `cfg`'s changeable cells, the key of
    /// `reach`'s cache. Joint steps for which `skip` says yes (given `cfg`
    /// and one action per robot) are left out before they are applied and
    /// checked: the search's test for states it has seen, which most
    /// children are. Every joint step is first announced to `skip` with
    /// `true` (a look-ahead, whose answer is ignored) and then asked with
    /// `false`.
    pub fn expand(
        &mut self,
        cfg: &Configuration,
        lattice_hash: u64,
        reach: &mut Reach,
        skip: &mut dyn FnMut(&Configuration, &[Action], bool) -> bool,
        out: &mut Vec<Successor>,
    ) {
        out.clear();
        let n = cfg.robots().len();
        let mut per = std::mem::take(&mut self.per);
        per.resize_with(n, Vec::new);
        for (i, c) in per.iter_mut().enumerate() {
            self.candidates(cfg, i, c);
        }
        // Prune only when the product of choices is large: keep the best
        // `branch` per robot, but never fewer than the product allows.
        let product: f64 = per.iter().map(|p| p.len() as f64).product();
        if self.branch < usize::MAX && product > MAX_JOINT as f64 {
            let targets = self.targets(cfg, lattice_hash, reach);
            let keep = ((MAX_JOINT as f64).powf(1.0 / n as f64).floor() as usize).max(self.branch);
            per = per
                .into_iter()
                .enumerate()
                .map(|(i, c)| Self::rank(cfg, i, c, targets[i].as_deref().map(|v| v.as_slice()), keep))
                .collect();
        }
        let mut partial = std::mem::take(&mut self.partial);
        let mut joint = std::mem::take(&mut self.joint);
        joint.clear();
        let pruned: f64 = per.iter().map(|p| p.len() as f64).product();
        let greedy = self.branch < usize::MAX && pruned * n as f64 > MAX_JOINT_ACTIONS as f64;
        if greedy {
            Self::greedy(cfg, &per, &mut partial, &mut joint);
        } else {
            Self::dfs(cfg, &per, &mut partial, &mut joint);
        }
        // Seen or not, for all of them before any is applied, and each
        // announced once before that: each asks the closed table, one cache
        // miss, which the search starts loading on the announcement. Asked
        // in turn between the steps applied, each would wait for its miss.
        for acts in joint.chunks(n.max(1)) {
            skip(cfg, acts, true);
        }
        let seen: SmallVec<[bool; 64]> = joint.chunks(n.max(1)).map(|acts| skip(cfg, acts, false)).collect();
        for (acts, _) in joint.chunks(n.max(1)).zip(&seen).filter(|(_, s)| !**s) {
            if greedy {
                self.apply_repaired(cfg, acts, out);
            } else {
                self.apply(cfg, acts, out);
            }
        }
        self.joint = joint;
        self.partial = partial;
        self.per = per;
    }

    /// Joint step `chosen` (one action per robot of `cfg`) applied to
    /// `cfg` under every rule.
    fn step(&mut self, cfg: &Configuration, chosen: &[Action]) -> Result<Configuration, trellis_core::StepError> {
        self.acts.clear();
        let acting = cfg.robots().iter().zip(chosen).filter(|(_, a)| **a != Action::Wait);
        self.acts.extend(acting.map(|(r, a)| RobotAction::new(r.id, *a)));
        let mut next = cfg.clone();
        self.stepper.apply(&mut next, &self.rules, &self.acts, &[]).map(|_| next)
    }

    /// Keeps `chosen`, which led to `next` under every rule (the stepper's
    /// last step), unless it leads into a dead end.
    fn keep(&mut self, next: Configuration, chosen: &[Action], out: &mut Vec<Successor>) {
        let (removed, added) = self.stepper.last_changes();
        if self.prune_dead_ends && (self.dead.seals(&next.lattice, removed) || self.dead.seals(&next.lattice, added)) {
            return;
        }
        out.push(Successor {
            actions: SmallVec::from_slice(chosen),
            next,
            removed: SmallVec::from_slice(removed),
            added: SmallVec::from_slice(added),
        });
    }

    /// Applies joint step `chosen` to `cfg` and keeps it when every rule
    /// holds and it leads into no dead end.
    fn apply(&mut self, cfg: &Configuration, chosen: &[Action], out: &mut Vec<Successor>) {
        if let Ok(next) = self.step(cfg, chosen) {
            self.keep(next, chosen, out);
        }
    }

    /// [`Expander::apply`] for a joint step built robot by robot, which the
    /// pairwise rules alone do not make legal: while the step breaks a rule,
    /// the first acting robot the rule names waits instead (at most once a
    /// robot, so it ends).
    pub(crate) fn apply_repaired(&mut self, cfg: &Configuration, chosen: &[Action], out: &mut Vec<Successor>) {
        let mut chosen = chosen.to_vec();
        for _ in 0..=chosen.len() {
            let culprit = match self.step(cfg, &chosen) {
                Ok(next) => {
                    if chosen.iter().any(|a| *a != Action::Wait) {
                        self.keep(next, &chosen, out);
                    }
                    return;
                }
                Err(trellis_core::StepError::Rule { robots, .. }) => {
                    robots.iter().find_map(|&id| cfg.robot_index(id).filter(|&k| chosen[k] != Action::Wait))
                }
                Err(_) => None,
            };
            let Some(k) = culprit else { return };
            chosen[k] = Action::Wait;
        }
    }

    /// Joint steps for many robots, built one robot at a time in an order
    /// of priority, as PIBT builds a configuration (without its
    /// backtracking): each robot takes its best candidate that the robots
    /// before it leave legal under the pairwise rules. Variant `v` starts
    /// the order at robot `v * n / GREEDY_VARIANTS`; a variant in which
    /// some robot has no candidate left is dropped. Appended to `joint`,
    /// one action per robot in robot order, the all-wait step left out.
    fn greedy(cfg: &Configuration, per: &[Vec<Action>], partial: &mut Partial, joint: &mut Vec<Action>) {
        let n = per.len();
        let mut chosen = vec![Action::Wait; n];
        for v in 0..GREEDY_VARIANTS.min(n) {
            partial.ends.clear();
            partial.touched.clear();
            let start = v * n / GREEDY_VARIANTS.min(n);
            let whole = (0..n).map(|k| (start + k) % n).all(|i| match Self::first_fit(cfg, i, &per[i], partial) {
                Some(a) => {
                    chosen[i] = a;
                    true
                }
                None => false,
            });
            let fresh = joint.chunks(n).all(|j| j != chosen.as_slice());
            if whole && fresh && chosen.iter().any(|a| *a != Action::Wait) {
                joint.extend_from_slice(&chosen);
            }
        }
        partial.ends.clear();
        partial.touched.clear();
    }

    /// Robot `i`'s first candidate of `cands` that the pairwise rules allow
    /// beside the choices in `partial`, which it joins.
    fn first_fit(cfg: &Configuration, i: usize, cands: &[Action], partial: &mut Partial) -> Option<Action> {
        let r = &cfg.robots()[i];
        cands.iter().copied().find(|&a| Self::fits(cfg, r, a, partial))
    }

    /// Whether robot `r`'s action `a` keeps the pairwise rules beside the
    /// choices in `partial`: no two robots end in one cell or swap cells,
    /// and no cell is detached from, attached to or cleared twice (a clear
    /// is keyed by the cleared robot's body cell, which no detach or attach
    /// can touch: one clear per robot, rule 4). When it does, the action
    /// joins `partial` (but for `chosen`, which the caller keeps).
    fn fits(cfg: &Configuration, r: &trellis_core::Robot, a: Action, partial: &mut Partial) -> bool {
        let end = match a {
            Action::Move(d) => r.pose.moved(d, &cfg.lattice).0.body(),
            _ => r.body(),
        };
        if partial.ends.iter().any(|&(s, e)| e == end || (s == end && e == r.body())) {
            return false;
        }
        let target = match a {
            Action::Detach(d) | Action::Attach(d) => Some(r.pose.foot.step(d)),
            Action::Clear(id) => cfg.robot(id).map(|o| o.body()),
            _ => None,
        };
        if target.is_some_and(|t| partial.touched.contains(&t)) {
            return false;
        }
        partial.touched.extend(target);
        partial.ends.push((r.body(), end));
        true
    }

    /// The joint steps out of `cfg` that pass the pairwise rules (the
    /// all-wait step left out), appended to `joint`.
    fn dfs(cfg: &Configuration, per: &[Vec<Action>], partial: &mut Partial, joint: &mut Vec<Action>) {
        let k = partial.chosen.len();
        if k == per.len() {
            if partial.chosen.iter().any(|a| *a != Action::Wait) {
                joint.extend_from_slice(&partial.chosen);
            }
            return;
        }
        let r = &cfg.robots()[k];
        let (ends, touched) = (partial.ends.len(), partial.touched.len());
        for &a in &per[k] {
            if !Self::fits(cfg, r, a, partial) {
                continue;
            }
            partial.chosen.push(a);
            Self::dfs(cfg, per, partial, joint);
            partial.chosen.pop();
            partial.ends.truncate(ends);
            partial.touched.truncate(touched);
        }
    }
}
