//! LaCAM (Okumura, "LaCAM: Search-Based Algorithm for Quick Multi-Agent
//! Pathfinding", AAAI 2023): a depth-first search over joint
//! configurations in which a node never enumerates its successors. Each
//! visit of a node takes the next constraint of its low-level tree (some
//! robots' actions fixed, in the node's order of priority) and asks the
//! configuration generator ([`crate::pibt`]) for one successor that keeps
//! it. The tree grows lazily, one robot deeper a visit, over every action
//! of that robot, so that a node visited often enough tries every joint
//! step its robots' candidates make: the search is complete over the
//! joint steps whose work the compiler's order lets robots do at each
//! node (the workable voxels and cells of [`Order::workable`]). Where the
//! generator's greedy step makes progress it needs about as many visits
//! as the plan has steps; where it does not (at scale today) the trees
//! grow one robot a visit, and the budgets end the search.
//!
//! Unlike the A* of [`crate::astar`], it holds each node's configuration
//! (a few kilobytes at the scale it is for; a replay would cost a whole
//! plan's steps a visit). Every structure that grows is counted against
//! the memory budget; when a budget ends the search, the plan to the node
//! that left the least work comes back as a partial plan.

use crate::hash::Zobrist;
use crate::order::Order;
use crate::outcome::{Plan, Progress, SearchStats};
use crate::params::SearchParams;
use crate::pibt::{Fixed, Generator};
use crate::reach::Reach;
use crate::successors::Expander;
use rustc_hash::FxHashMap;
use std::collections::VecDeque;
use std::time::Instant;
use trellis_core::{Action, Cell, Configuration, RobotAction, Scenario};

/// A low-level node: the robots' actions fixed so far.
type Constraint = Vec<Fixed>;

struct Node {
    cfg: Configuration,
    lattice_hash: u64,
    parent: u32,
    /// The step from the parent (waits left out).
    step: Vec<RobotAction>,
    /// Per robot: steps since it last acted (PIBT's rising priority).
    waited: Vec<u32>,
    /// Robot indices, highest priority first.
    priority: Vec<usize>,
    /// The low-level tree's open constraints.
    tree: VecDeque<Constraint>,
    /// The work left ([`Lacam::wrong`]).
    wrong: u32,
}

/// Bytes the allocator holds for a heap block of `n` bytes: its size
/// classes round up by up to an eighth, and a block carries some
/// bookkeeping; counted so that the budget holds for the process, not
/// only for the bytes asked for.
fn block(n: usize) -> usize {
    if n == 0 {
        0
    } else {
        n + n / 8 + 16
    }
}

/// The heap bytes of one constraint of `len` robots.
fn constraint_bytes(len: usize) -> usize {
    block(len * std::mem::size_of::<Fixed>()) + std::mem::size_of::<Constraint>()
}

impl Node {
    /// The heap bytes it holds (its own slot in the node list aside).
    fn bytes(&self) -> usize {
        block(self.cfg.lattice.capacity().div_ceil(64) * 8)
            + block(std::mem::size_of_val(self.cfg.robots()))
            + block(self.step.len() * std::mem::size_of::<RobotAction>())
            + block(self.waited.len() * 4)
            + block(self.priority.len() * std::mem::size_of::<usize>())
            + block(self.tree.capacity() * std::mem::size_of::<Constraint>())
            + self.tree.iter().map(|c| constraint_bytes(c.len())).sum::<usize>()
    }
}

/// Plans from `start` to the scenario's target, PIBT's robots given work
/// among the first `window` times as many voxels and cells of the
/// compiler's order as there are live robots ([`Generator::window`]), and
/// up to `queue` empty robots queueing for each voxel ([`Generator::queue`]).
/// When a budget (memory, expansions, time) runs out, or every node's tree
/// is exhausted, the plan is the partial plan to the node with the least
/// work left, and [`SearchStats::stopped`] says why.
pub fn search(
    scenario: &Scenario,
    start: &Configuration,
    params: &SearchParams,
    tuning: Tuning,
    progress: &mut dyn FnMut(&Progress),
) -> (Plan, SearchStats) {
    Lacam::new(scenario, start, params, tuning).run(progress)
}

/// How one LaCAM run is set up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tuning {
    /// [`Generator::window`], in live robots.
    pub window: usize,
    /// [`Generator::queue`].
    pub queue: usize,
    /// Breaks ties of priority between robots: 0 by id, any other value by
    /// a hash of id and salt (another run, another joint plan).
    pub salt: u64,
}

struct Lacam<'a> {
    scenario: &'a Scenario,
    params: &'a SearchParams,
    t0: Instant,
    zob: Zobrist,
    changeable: Vec<Cell>,
    gen: Generator<'a>,
    reach: Reach,
    nodes: Vec<Node>,
    explored: FxHashMap<u64, u32>,
    bytes: usize,
    stats: SearchStats,
    cands: Vec<Action>,
    salt: u64,
}

impl<'a> Lacam<'a> {
    fn new(scenario: &'a Scenario, start: &Configuration, params: &'a SearchParams, tuning: Tuning) -> Self {
        let changeable = crate::hash::changeable(scenario, start);
        let zob = Zobrist::new(&start.lattice);
        let mut gen = Generator::new(Expander::new(scenario, usize::MAX), Order::new(scenario));
        gen.window = tuning.window;
        gen.queue = tuning.queue;
        let mut s = Lacam {
            scenario,
            params,
            t0: Instant::now(),
            zob,
            changeable,
            gen,
            // An eighth of the budget for distance fields, as A* gives them.
            reach: Reach::new(scenario.rules().plane, params.memory / 8),
            nodes: Vec::new(),
            explored: FxHashMap::default(),
            bytes: 0,
            stats: SearchStats::default(),
            cands: Vec::new(),
            salt: tuning.salt,
        };
        let lh = s.zob.lattice_hash(&start.lattice, &s.changeable);
        let waited = vec![0; start.robots().len()];
        s.push(start.clone(), lh, u32::MAX, Vec::new(), waited);
        s
    }

    /// The work left: two for each cell still wrong (to fill or to empty)
    /// and one for each voxel carried, so that a detach (one cell right, one
    /// voxel carried) counts as progress as well as an attach; zero only at
    /// the target.
    fn wrong(&self, cfg: &Configuration) -> u32 {
        let l = &cfg.lattice;
        let cells = self.changeable.iter().filter(|&&c| l.contains(c) != self.scenario.target.contains(c)).count();
        (2 * cells + cfg.carried()) as u32
    }

    /// Adds a node (its tree holding the empty constraint) and returns its id.
    fn push(
        &mut self,
        cfg: Configuration,
        lattice_hash: u64,
        parent: u32,
        step: Vec<RobotAction>,
        waited: Vec<u32>,
    ) -> u32 {
        let robots = cfg.robots();
        let mut priority: Vec<usize> = (0..robots.len()).filter(|&i| !robots[i].failed).collect();
        // Rising priority while waiting; carriers before empty robots; ids
        // (or their hash with the run's salt) break ties.
        let salt = self.salt;
        let tie = |id: u32| if salt == 0 { id as u64 } else { crate::hash::mix(id as u64 ^ salt.rotate_left(17)) };
        priority.sort_by_key(|&i| (std::cmp::Reverse(waited[i]), !robots[i].carrying, tie(robots[i].id)));
        let hash = self.zob.state_hash(lattice_hash, cfg.robots());
        let wrong = self.wrong(&cfg);
        let node =
            Node { cfg, lattice_hash, parent, step, waited, priority, tree: VecDeque::from([Vec::new()]), wrong };
        self.bytes += node.bytes();
        self.nodes.push(node);
        let id = (self.nodes.len() - 1) as u32;
        self.explored.insert(hash, id);
        id
    }

    fn plan_to(&self, mut id: u32) -> Plan {
        let mut steps = Vec::new();
        while self.nodes[id as usize].parent != u32::MAX {
            steps.push(self.nodes[id as usize].step.clone());
            id = self.nodes[id as usize].parent;
        }
        steps.reverse();
        Plan { steps }
    }

    /// The bytes of every structure that grows with the search: the nodes
    /// (their list's slots, their heap blocks, their trees), the table of
    /// states seen (a key, a value and a control byte a slot), the
    /// distance fields.
    fn memory(&self) -> usize {
        block(self.nodes.capacity() * std::mem::size_of::<Node>())
            + self.bytes
            + block(self.explored.capacity() * (8 + 4 + 1))
            + self.reach.bytes()
    }

    /// Why the search must stop now, if it must.
    fn limit(&self) -> Option<String> {
        let expanded = self.stats.expanded;
        if self.memory() > self.params.memory {
            return Some(format!(
                "ran out of the memory budget ({} bytes) after {expanded} expansions",
                self.params.memory
            ));
        }
        if let Some(b) = self.params.expansions.filter(|&b| expanded >= b) {
            return Some(format!("ran out of the budget of {b} expansions"));
        }
        if self.params.time_limit.is_some_and(|l| self.t0.elapsed() > l) {
            return Some(format!("ran out of time after {expanded} expansions"));
        }
        None
    }

    fn run(mut self, progress: &mut dyn FnMut(&Progress)) -> (Plan, SearchStats) {
        let mut open: Vec<u32> = vec![0];
        let mut best = 0u32;
        while let Some(&top) = open.last() {
            let node = &self.nodes[top as usize];
            if node.wrong == 0 && node.cfg.is_complete(&self.scenario.target) {
                return self.finish(top);
            }
            if node.wrong < self.nodes[best as usize].wrong {
                best = top;
            }
            if self.stats.expanded.is_multiple_of(64) {
                if let Some(why) = self.limit() {
                    return self.stopped(why, best);
                }
                let best_wrong = self.nodes[best as usize].wrong as i64;
                progress(&Progress {
                    expanded: self.stats.expanded,
                    best: best_wrong,
                    elapsed: self.t0.elapsed(),
                    improved: None,
                });
            }
            let Some(constraint) = self.nodes[top as usize].tree.pop_front() else {
                open.pop();
                continue;
            };
            self.bytes = self.bytes.saturating_sub(constraint_bytes(constraint.len()));
            self.stats.expanded += 1;
            self.grow_tree(top, &constraint);
            let node = &self.nodes[top as usize];
            let Some(s) = self.gen.generate(&node.cfg, node.lattice_hash, &node.priority, &constraint, &mut self.reach)
            else {
                continue;
            };
            let mut lh = node.lattice_hash;
            for c in s.removed.iter().chain(&s.added) {
                lh ^= self.zob.cell_key(*c);
            }
            let hash = self.zob.state_hash(lh, s.next.robots());
            if let Some(&known) = self.explored.get(&hash) {
                // LaCAM: visit the known node again, with its next constraint.
                open.push(known);
                continue;
            }
            self.stats.generated += 1;
            let robots = node.cfg.robots();
            let step: Vec<RobotAction> = robots
                .iter()
                .zip(&s.actions)
                .filter(|(_, a)| **a != Action::Wait)
                .map(|(r, a)| RobotAction::new(r.id, *a))
                .collect();
            // Robots cleared in the step leave `next`; the rest keep their order.
            let waited: Vec<u32> = robots
                .iter()
                .zip(&s.actions)
                .zip(&node.waited)
                .filter(|((r, _), _)| s.next.robot(r.id).is_some())
                .map(|((_, a), w)| if matches!(a, Action::Wait | Action::Move(_)) { w + 1 } else { 0 })
                .collect();
            let id = self.push(s.next, lh, top, step, waited);
            open.push(id);
        }
        let why = format!(
            "no plan within the compiler's order: every one of the {} nodes was tried in full",
            self.nodes.len()
        );
        self.stopped(why, best)
    }

    /// Adds the children of `constraint` to node `id`'s tree: the next robot
    /// in its order, fixed to each of its candidates.
    fn grow_tree(&mut self, id: u32, constraint: &Constraint) {
        let node = &self.nodes[id as usize];
        let Some(&i) = node.priority.get(constraint.len()) else { return };
        let mut cands = std::mem::take(&mut self.cands);
        self.gen.candidates(&node.cfg, node.lattice_hash, i, &mut cands);
        let node = &mut self.nodes[id as usize];
        let before = node.tree.capacity();
        for &a in &cands {
            let mut c = Vec::with_capacity(constraint.len() + 1);
            c.extend_from_slice(constraint);
            c.push((i, a));
            node.tree.push_back(c);
        }
        let grown = (node.tree.capacity() - before) * std::mem::size_of::<Constraint>();
        self.bytes += cands.len() * constraint_bytes(constraint.len() + 1) + grown + grown / 8;
        self.cands = cands;
    }

    fn stats_now(&self) -> SearchStats {
        let mut stats = self.stats.clone();
        stats.wall_ms = self.t0.elapsed().as_millis() as u64;
        stats.peak_memory = self.memory();
        stats
    }

    fn finish(&self, goal: u32) -> (Plan, SearchStats) {
        let plan = self.plan_to(goal);
        let mut stats = self.stats_now();
        stats.cost = plan.steps.len() as u64;
        (plan, stats)
    }

    fn stopped(&self, why: String, best: u32) -> (Plan, SearchStats) {
        let (plan, stats) = self.finish(best);
        (plan, SearchStats { stopped: Some(why), ..stats })
    }
}
