//! One weighted A* search over joint configurations, exact or bounded
//! (the strategies that combine several are `crate::search`'s).
//!
//! Memory is kept to what the study keeps: for every generated state its
//! 64-bit hash (in the closed table) and, per node, its parent, costs and the
//! move step that led to it. Full configurations live only in a bounded
//! cache (children are cached as they are generated, since most are
//! expanded soon or never); a node whose configuration has been evicted is
//! rebuilt by replaying the move steps from its nearest cached ancestor.
//!
//! This is a search of its own rather than `pathfinding::astar` because the
//! design needs what that lacks: states that are not kept in memory (rebuilt
//! by replay), a memory budget, and the expand-limited greedy mode.

use crate::bucket_queue::BucketQueue;
use crate::closed::Closed;
use crate::config_cache::ConfigCache;
use crate::dist_table::DistTable;
use crate::hash::Zobrist;
use crate::heuristic::{Heuristic, HeuristicKind};
use crate::order::Order;
use crate::outcome::{Plan, Progress, SearchError, SearchStats, SuboptimalityBound};
use crate::params::{Mode, SearchParams};
use crate::reach::Reach;
use crate::successors::{Expander, Successor};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::time::Instant;
use trellis_core::{Action, Cell, Configuration, RobotAction, RobotId, Scenario, Stepper};

#[derive(Clone, Copy)]
struct Node {
    parent: u32,
    g: u32,
    h: u32,
    lattice_hash: u64,
}

const NO_PARENT: u32 = u32::MAX;

struct Store {
    robots: usize,
    nodes: Vec<Node>,
    actions: Vec<Action>,
    cache: ConfigCache,
}

impl Store {
    fn push(&mut self, node: Node, acts: &[Action]) -> u32 {
        debug_assert_eq!(acts.len(), self.robots);
        self.nodes.push(node);
        self.actions.extend_from_slice(acts);
        (self.nodes.len() - 1) as u32
    }

    /// Pushes a child of `from` reached by `acts` (one per robot of `from`):
    /// stored one per robot of the root, a robot cleared on the way waiting
    /// in its slot for good.
    fn push_child(&mut self, node: Node, from: &Configuration, acts: &[Action], ids: &[RobotId]) -> u32 {
        if from.robots().len() == ids.len() {
            return self.push(node, acts);
        }
        let mut slots = vec![Action::Wait; ids.len()];
        for (r, a) in from.robots().iter().zip(acts) {
            let k = ids.binary_search(&r.id).expect("a robot of the root");
            slots[k] = *a;
        }
        self.push(node, &slots)
    }

    fn step_of(&self, id: u32, ids: &[RobotId]) -> Vec<RobotAction> {
        let k = id as usize * self.robots;
        self.actions[k..k + self.robots]
            .iter()
            .zip(ids)
            .filter(|(a, _)| **a != Action::Wait)
            .map(|(a, r)| RobotAction::new(*r, *a))
            .collect()
    }

    /// The configuration of node `id`: unpacked from the cache, or
    /// replayed and cached.
    fn state(&mut self, id: u32, scenario: &Scenario, ids: &[RobotId]) -> Configuration {
        if let Some(c) = self.cache.get(id) {
            return c;
        }
        let cfg = self.replay(id, scenario, ids);
        self.cache.insert(id, &cfg);
        cfg
    }

    /// Node `id`'s configuration replayed from its nearest cached ancestor.
    fn replay(&self, id: u32, scenario: &Scenario, ids: &[RobotId]) -> Configuration {
        let mut path = vec![id];
        let mut cur = self.nodes[id as usize].parent;
        while !self.cache.contains(cur) {
            path.push(cur);
            cur = self.nodes[cur as usize].parent;
        }
        let mut cfg = self.cache.get(cur).expect("an ancestor is cached (the root always is)");
        let rules = scenario.rules();
        let mut stepper = Stepper::new();
        for &n in path.iter().rev() {
            let step = self.step_of(n, ids);
            stepper.apply(&mut cfg, &rules, &step, &[]).expect("replaying recorded legal steps");
        }
        cfg
    }

    fn bytes(&self, closed_bytes: usize, open_bytes: usize) -> usize {
        self.nodes.capacity() * std::mem::size_of::<Node>()
            + self.actions.capacity() * std::mem::size_of::<Action>()
            + self.cache.bytes()
            + closed_bytes
            + open_bytes
    }

    fn plan_to(&self, mut id: u32, ids: &[RobotId]) -> Plan {
        let mut steps = Vec::new();
        while self.nodes[id as usize].parent != NO_PARENT {
            steps.push(self.step_of(id, ids));
            id = self.nodes[id as usize].parent;
        }
        steps.reverse();
        Plan { steps }
    }
}

/// The state hash of the step `acts` out of `cfg` (whose lattice part is
/// `lattice_hash`) without applying it, or `None` for a step with a
/// hand-over (a taken voxel changes the giver too) or a clear (the
/// cleared robot leaves, which shifts the robots after it).
fn predicted_hash(zob: &Zobrist, lattice_hash: u64, cfg: &Configuration, acts: &[Action]) -> Option<u64> {
    let mut h = lattice_hash;
    for (i, (r, a)) in cfg.robots().iter().zip(acts).enumerate() {
        let mut next = *r;
        match *a {
            Action::Wait => {}
            Action::Move(d) => next.pose = r.pose.moved(d, &cfg.lattice).0,
            Action::Detach(d) => {
                next.carrying = true;
                h ^= zob.cell_key(r.pose.foot.step(d));
            }
            Action::Attach(d) => {
                next.carrying = false;
                h ^= zob.cell_key(r.pose.foot.step(d));
            }
            Action::Give(_) | Action::Take(_) | Action::Clear(_) => return None,
        }
        h ^= zob.robot_key(i, &next);
    }
    Some(h)
}

/// An entry of bounded mode's open list: (f key, h, node), least first.
type OpenEntry = Reverse<(u64, u32, Reverse<u32>)>;

/// One search in progress.
struct Astar<'a> {
    scenario: &'a Scenario,
    start: &'a Configuration,
    params: &'a SearchParams,
    /// Exact mode stores no state whose f is at or above it.
    cutoff: Option<u32>,
    t0: Instant,
    heur: Heuristic,
    zob: Zobrist,
    ids: Vec<RobotId>,
    expander: Expander<'a>,
    /// Bounded mode's order guide (see `crate::order`).
    order: Option<Order>,
    /// As many next voxels (cells) as robots, so that each can have its own.
    k_next: usize,
    store: Store,
    closed: Closed,
    children: Vec<Successor>,
    fresh: Vec<u32>,
    stats: SearchStats,
}

/// One search. With `cutoff`, exact mode stores no state whose f is at
/// or above it, so it finds only plans cheaper than that.
pub(crate) fn search_once(
    scenario: &Scenario,
    start: &Configuration,
    params: &SearchParams,
    cutoff: Option<u32>,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(Plan, SearchStats), SearchError> {
    let (a, root, h0) = Astar::new(scenario, start, params, cutoff);
    if start.is_complete(&scenario.target) {
        return Ok(a.finish(root, true));
    }
    match params.mode {
        Mode::Exact => a.exact(root, h0, progress),
        Mode::Bounded { expand_limit } => a.bounded(root, h0, expand_limit.max(16), progress),
    }
}

impl<'a> Astar<'a> {
    /// The search with its root pushed; returns it, the root and the root's h.
    fn new(
        scenario: &'a Scenario,
        start: &'a Configuration,
        params: &'a SearchParams,
        cutoff: Option<u32>,
    ) -> (Self, u32, u32) {
        let t0 = Instant::now();
        let table = DistTable::new(scenario, start);
        let kind = if params.mode == Mode::Exact { HeuristicKind::LowerBound } else { params.heuristic };
        let plane = scenario.rules().plane;
        let mut heur = Heuristic::new(kind, table.clone(), params.weights, Reach::new(plane, params.memory / 8));
        let mut lb = Heuristic::new(HeuristicKind::LowerBound, table, params.weights, Reach::new(plane, 0));
        let zob = Zobrist::new(&start.lattice);
        let changeable = crate::hash::changeable(scenario, start);
        let ids: Vec<RobotId> = start.robots().iter().map(|r| r.id).collect();
        let branch = match params.mode {
            Mode::Exact => usize::MAX,
            Mode::Bounded { .. } => params.branch.max(1),
        };
        let order = (params.ordered && matches!(params.mode, Mode::Bounded { .. })).then(|| Order::new(scenario));
        if let Some(o) = &order {
            heur.set_addition_order(o.additions());
        }
        let k_next = start.robots().iter().filter(|r| !r.failed).count().max(1);
        // A quarter of the budget for configurations.
        let store = Store {
            robots: ids.len(),
            nodes: Vec::new(),
            actions: Vec::new(),
            cache: ConfigCache::new(params.memory / 4, start, &changeable),
        };
        let lh0 = zob.lattice_hash(&start.lattice, &changeable);
        let stats = SearchStats { lower_bound: lb.lower_bound(start, lh0) as u64, ..Default::default() };
        let mut a = Astar {
            scenario,
            start,
            params,
            cutoff,
            t0,
            heur,
            zob,
            ids,
            expander: Expander::new(scenario, branch),
            order,
            k_next,
            store,
            // Sized for a typical exact search up front: growing it costs
            // a rehash of everything seen.
            closed: Closed::with_capacity(1 << 18),
            children: Vec::new(),
            fresh: Vec::new(),
            stats,
        };
        a.heur.fronts = a.next_of(&start.lattice, lh0);
        let h0 = a.heur.eval(start, lh0) as u32;
        let root =
            a.store.push(Node { parent: NO_PARENT, g: 0, h: h0, lattice_hash: lh0 }, &vec![Action::Wait; a.ids.len()]);
        a.store.cache.insert_root(root, start);
        a.closed.insert(a.zob.state_hash(lh0, start.robots()), 0);
        (a, root, h0)
    }

    /// The voxels (cells) that may go next in bounded mode's order; the
    /// expander's dead-end test also decides which.
    fn next_of(&self, l: &trellis_core::Lattice, lh: u64) -> Option<(Vec<Cell>, Vec<Cell>)> {
        self.order.as_ref().map(|o| o.next(l, lh, self.k_next, &self.expander.dead))
    }

    /// Whether node `id` is a goal (its bound is 0 and its lattice the target).
    fn is_goal_node(&mut self, id: u32) -> bool {
        self.store.nodes[id as usize].h == 0
            && self.store.state(id, self.scenario, &self.ids).is_complete(&self.scenario.target)
    }

    /// The plan to node `id` and the search's statistics.
    fn finish(&self, id: u32, optimal: bool) -> (Plan, SearchStats) {
        let mut stats = self.stats.clone();
        stats.wall_ms = self.t0.elapsed().as_millis() as u64;
        stats.proven_optimal = optimal;
        stats.cost = self.store.nodes[id as usize].g as u64;
        (self.store.plan_to(id, &self.ids), stats)
    }

    /// Whether the time limit has passed (a safety stop).
    fn out_of_time(&self) -> bool {
        self.params.time_limit.is_some_and(|l| self.t0.elapsed() > l)
    }

    /// Expands node `id` into `self.fresh`: its children generated, hashed,
    /// deduplicated, evaluated and cached. Returns whether the time limit
    /// passed on the way.
    fn generate(&mut self, id: u32) -> bool {
        let cfg = self.store.state(id, self.scenario, &self.ids);
        let parent = self.store.nodes[id as usize];
        self.expander.allowed = self.next_of(&cfg.lattice, parent.lattice_hash);
        let (zob, closed, weights) = (&self.zob, &mut self.closed, self.params.weights);
        // Seen states are told by the hash their step would give, before
        // the step is applied and checked.
        let mut seen = |cfg: &Configuration, acts: &[Action], look_ahead: bool| {
            predicted_hash(zob, parent.lattice_hash, cfg, acts).is_some_and(|hash| {
                if look_ahead {
                    closed.prefetch(hash);
                    return false;
                }
                let g = parent.g + weights.step_cost(acts.iter().copied());
                closed.get(hash).is_some_and(|old| old <= g)
            })
        };
        self.expander.expand(&cfg, parent.lattice_hash, &mut self.heur.reach, &mut seen, &mut self.children);
        self.stats.expanded += 1;
        self.fresh.clear();
        let children = std::mem::take(&mut self.children);
        let mut late = false;
        for (k, s) in children.iter().enumerate() {
            // One expansion with many robots can evaluate so many children
            // that the time limit must be checked within it.
            if k % 1024 == 1023 && self.out_of_time() {
                late = true;
                break;
            }
            self.add_child(id, parent, &cfg, s);
        }
        self.children = children;
        self.children.clear();
        late
    }

    /// Adds one successor of node `id` unless its state was reached as
    /// cheaply before or it cannot beat the cutoff.
    fn add_child(&mut self, id: u32, parent: Node, cfg: &Configuration, s: &Successor) {
        let mut lh = parent.lattice_hash;
        for c in s.removed.iter().chain(&s.added) {
            lh ^= self.zob.cell_key(*c);
        }
        let hash = self.zob.state_hash(lh, s.next.robots());
        debug_assert!(predicted_hash(&self.zob, parent.lattice_hash, cfg, &s.actions).is_none_or(|p| p == hash));
        let g = parent.g + self.params.weights.step_cost(s.actions.iter().copied());
        if self.closed.get(hash).is_some_and(|old| old <= g) {
            return;
        }
        self.closed.insert(hash, g);
        self.stats.generated += 1;
        self.heur.fronts = self.next_of(&s.next.lattice, lh);
        let h = self.heur.eval(&s.next, lh).min(u32::MAX as i64 / 2) as u32;
        if self.cutoff.is_some_and(|u| g.saturating_add(h) >= u) {
            return;
        }
        let child = self.store.push_child(Node { parent: id, g, h, lattice_hash: lh }, cfg, &s.actions, &self.ids);
        self.store.cache.insert(child, &s.next);
        self.fresh.push(child);
    }

    /// The memory budget, the expansion budget and the time limit, with
    /// `open_bytes` in the open list; `at_least` is what an error reports
    /// every plan costs.
    fn check_limits(&mut self, open_bytes: usize, at_least: Option<u64>) -> Result<(), SearchError> {
        let bytes = self.store.bytes(self.closed.bytes(), open_bytes) + self.heur.cache_bytes();
        self.stats.peak_memory = self.stats.peak_memory.max(bytes);
        let expanded = self.stats.expanded;
        if bytes > self.params.memory {
            return Err(SearchError::Memory { budget: self.params.memory, expanded, at_least, found: None });
        }
        if let Some(budget) = self.params.expansions.filter(|&b| expanded >= b) {
            return Err(SearchError::Budget { budget, expanded, at_least, found: None });
        }
        if self.out_of_time() {
            return Err(SearchError::Time { expanded, at_least, found: None });
        }
        Ok(())
    }

    /// Whether the expansion budget is spent (checked before every expansion).
    fn budget_spent(&self) -> bool {
        self.params.expansions.is_some_and(|b| self.stats.expanded >= b)
    }

    /// Exact mode: f (g + W h, in sixteenths), then h (deeper first), then
    /// newest first.
    fn exact(
        mut self,
        root: u32,
        h0: u32,
        progress: &mut dyn FnMut(&Progress),
    ) -> Result<(Plan, SearchStats), SearchError> {
        let bound = SuboptimalityBound::new(self.params.suboptimality);
        let mut open = BucketQueue::new();
        open.push(bound.key(0, h0), h0, root);
        let mut next_check = 1 << 16;
        while let Some((f, id)) = open.pop() {
            let node = self.store.nodes[id as usize];
            if bound.key(node.g, node.h) < f {
                continue;
            }
            if self.is_goal_node(id) {
                let (plan, mut stats) = self.finish(id, bound.is_optimal());
                stats.lower_bound = stats.lower_bound.max(bound.at_least(f));
                return Ok((plan, stats));
            }
            let at_least = Some(bound.at_least(f));
            if self.budget_spent() {
                self.check_limits(open.bytes(), at_least)?;
            }
            let late = self.generate(id);
            for &c in &self.fresh {
                let n = self.store.nodes[c as usize];
                // No plan of a million steps is searched for: a bound this
                // large is the heuristic's "unreachable".
                if n.h < 1 << 20 {
                    open.push(bound.key(n.g, n.h), n.h, c);
                }
            }
            // Also after every 64 k states generated: with five robots an
            // expansion generates thousands, and 4,096 expansions of test7
            // ran far past a 20 s time limit.
            if late || self.stats.expanded.is_multiple_of(4096) || self.stats.generated >= next_check {
                next_check = self.stats.generated + (1 << 16);
                // The least f open: with an admissible bound, no plan costs less.
                self.check_limits(open.bytes(), at_least)?;
                progress(&Progress {
                    expanded: self.stats.expanded,
                    best: f as i64,
                    elapsed: self.t0.elapsed(),
                    improved: None,
                });
            }
        }
        let s = &self.stats;
        Err(SearchError::Unreachable { expanded: s.expanded, generated: s.generated, peak_memory: s.peak_memory })
    }

    /// Bounded mode: A* order with the (inadmissible) guiding heuristic, the
    /// open list cut back to its best `keep` states whenever it doubles: the
    /// study's bound on extra states explored. The states cut off wait aside
    /// (as ids) until the kept ones run dry.
    fn bounded(
        mut self,
        root: u32,
        h0: u32,
        keep: usize,
        progress: &mut dyn FnMut(&Progress),
    ) -> Result<(Plan, SearchStats), SearchError> {
        let wq = (self.params.weight.max(0.0) * 16.0).round() as u64;
        let fkey = |g: u32, h: u32| g as u64 * 16 + wq * h as u64;
        let mut open: BinaryHeap<OpenEntry> = BinaryHeap::new();
        open.push(Reverse((fkey(0, h0), h0, Reverse(root))));
        let mut best_h = h0 as i64;
        let mut spill: Vec<OpenEntry> = Vec::new();
        while let Some(Reverse((_, h, Reverse(id)))) = open.pop() {
            if self.is_goal_node(id) {
                return Ok(self.compacted(id));
            }
            if self.budget_spent() {
                self.check_limits((open.len() + spill.len()) * 24, None)?;
            }
            best_h = best_h.min(h as i64);
            let late = self.generate(id);
            for &c in &self.fresh {
                let n = self.store.nodes[c as usize];
                open.push(Reverse((fkey(n.g, n.h), n.h, Reverse(c))));
            }
            if open.len() > 2 * keep {
                let mut kept = std::mem::take(&mut open).into_sorted_vec();
                kept.reverse(); // into_sorted_vec of Reverse is worst-first
                spill.extend(kept.drain(keep..));
                open = kept.into_iter().collect();
            }
            if open.is_empty() && !spill.is_empty() {
                // Everything kept was a dead end: go back to the states
                // cut off (ids only; they are rebuilt by replay), best
                // first, rather than give up on a reachable target.
                spill.sort_unstable();
                let rest = spill.len().saturating_sub(keep);
                open = spill.drain(rest..).collect();
            }
            if late || self.stats.expanded.is_multiple_of(1024) {
                self.check_limits((open.len() + spill.len()) * 24, None)?;
                progress(&Progress {
                    expanded: self.stats.expanded,
                    best: best_h,
                    elapsed: self.t0.elapsed(),
                    improved: None,
                });
            }
        }
        Err(SearchError::NotFound { expanded: self.stats.expanded })
    }

    /// Bounded mode's plan to goal node `id`, compacted: with unit weights
    /// every step costs 1, so compaction never costs more; with others a
    /// fuller step can.
    fn compacted(&self, id: u32) -> (Plan, SearchStats) {
        let (plan, mut stats) = self.finish(id, false);
        let params = self.params;
        let plan = if params.weights.is_unit() {
            crate::post_processing::compact(self.scenario, self.start, plan, u64::MAX)
        } else {
            plan
        };
        stats.cost = plan.steps.iter().map(|s| params.weights.step_cost(s.iter().map(|a| a.action)) as u64).sum();
        stats.wall_ms = self.t0.elapsed().as_millis() as u64;
        (plan, stats)
    }
}
