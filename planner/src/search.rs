//! The search: exact A* and the study's bounded approximation.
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
use crate::cost::Weights;
use crate::dist_table::DistTable;
use crate::hash::Zobrist;
use crate::heuristic::{Heuristic, HeuristicKind};
use crate::reach::Reach;
use crate::successors::{Expander, Successor};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::time::{Duration, Instant};
use trellis_core::{Action, Cell, Configuration, RobotAction, Scenario, Stepper};

/// How to search.
#[derive(Clone, Copy, PartialEq, Eq, Debug, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// A* with an admissible heuristic: a plan of minimum cost, or an error.
    Exact,
    /// A* order with the guiding (inadmissible) heuristic, keeping at most
    /// about `expand_limit` states open beyond the best: the study's
    /// approximation, not optimal. States cut off are set aside and come
    /// back only when the kept ones are all dead ends; then the plan is
    /// compacted ([`crate::post_processing`]).
    Bounded {
        /// The cap on open states kept beyond the greedy frontier.
        expand_limit: usize,
    },
}

/// Search parameters.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SearchParams {
    /// Exact or bounded.
    pub mode: Mode,
    /// The heuristic (exact mode forces `lower-bound`).
    pub heuristic: HeuristicKind,
    /// Action weights.
    pub weights: Weights,
    /// The memory budget in bytes.
    pub memory: usize,
    /// Candidates per robot in bounded mode.
    pub branch: usize,
    /// Bounded mode orders states by `g + weight * h` (1: A* order; larger: greedier).
    pub weight: f64,
    /// Exact mode orders states by `g + suboptimality * h` (at least 1, in
    /// sixteenths): the plan costs at most `suboptimality` times the
    /// minimum, which proves the minimum at least the plan's cost divided
    /// by it (1: the minimum itself). See [`SuboptimalityBound`].
    pub suboptimality: f64,
    /// Give up after this long.
    #[serde(skip)]
    pub time_limit: Option<Duration>,
    /// Bounded mode: follow the compiler's safe order (see [`crate::order`]).
    pub ordered: bool,
    /// Bounded mode: search again with half the greedy weight, by one-robot
    /// parts where the work falls apart ([`crate::split`]), and exactly
    /// within a small budget where there is one robot; keep the shortest
    /// plan (see [`search`]).
    pub refine: bool,
}

impl Default for SearchParams {
    fn default() -> Self {
        SearchParams {
            mode: Mode::Bounded { expand_limit: 2000 },
            heuristic: HeuristicKind::Matching,
            weights: Weights::default(),
            memory: 2 << 30,
            branch: 3,
            weight: 3.0,
            suboptimality: 1.0,
            time_limit: None,
            ordered: true,
            refine: true,
        }
    }
}

/// What a search did.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct SearchStats {
    /// States expanded.
    pub expanded: u64,
    /// States generated (children that passed every rule).
    pub generated: u64,
    /// Peak memory of the search's own structures, in bytes.
    pub peak_memory: usize,
    /// Wall time in milliseconds.
    pub wall_ms: u64,
    /// Whether the plan is proven to be of minimum cost.
    pub proven_optimal: bool,
    /// The admissible lower bound on the cost from the start.
    pub lower_bound: u64,
    /// The plan's cost (its makespan with unit weights).
    pub cost: u64,
    /// Whether the plan is one-robot parts' plans side by side
    /// ([`crate::split`]) rather than the joint search's.
    pub by_parts: bool,
}

impl SearchStats {
    /// Expansions per second.
    pub fn nodes_per_second(&self) -> f64 {
        self.expanded as f64 / (self.wall_ms.max(1) as f64 / 1000.0)
    }
}

/// A search in progress, for progress displays.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// States expanded so far.
    pub expanded: u64,
    /// The best f (exact) or h (bounded) so far.
    pub best: i64,
    /// Time since the start.
    pub elapsed: Duration,
}

/// Why no plan came out.
#[derive(Debug, thiserror::Error)]
pub enum SearchError {
    /// The memory budget ran out.
    #[error("ran out of the memory budget ({budget} bytes) after {expanded} expansions{}", at_least_note(*.at_least, *.found))]
    Memory {
        /// The budget.
        budget: usize,
        /// Expansions done.
        expanded: u64,
        /// Exact mode: the cost every plan has at least, as far as the
        /// search got (the least f still open).
        at_least: Option<u64>,
        /// Exact mode: the cost of the plan found on the way, not proven the
        /// least (see [`search`]).
        found: Option<u64>,
    },
    /// The time limit ran out.
    #[error("ran out of time after {expanded} expansions{}", at_least_note(*.at_least, *.found))]
    Time {
        /// Expansions done.
        expanded: u64,
        /// As for [`SearchError::Memory`].
        at_least: Option<u64>,
        /// As for [`SearchError::Memory`].
        found: Option<u64>,
    },
    /// Bounded mode kept only some actions per robot, in the compiler's
    /// order, and none of the states it kept leads to the target. Not a
    /// proof that none does (exact mode's [`SearchError::Unreachable`] is).
    #[error(
        "bounded mode found no plan: none of the {expanded} states it kept leads to the target (it keeps a few \
         actions per robot and, by default, the compiler's order), which does not prove that none does"
    )]
    NotFound {
        /// Expansions done.
        expanded: u64,
    },
    /// Every reachable state was explored without reaching the goal.
    #[error("the target cannot be reached from this configuration ({expanded} states explored)")]
    Unreachable {
        /// Expansions done.
        expanded: u64,
        /// States generated.
        generated: u64,
        /// Peak memory of the search's structures, in bytes.
        peak_memory: usize,
    },
}

impl SearchError {
    /// The states expanded before it.
    pub fn expanded(&self) -> u64 {
        match *self {
            SearchError::Memory { expanded, .. }
            | SearchError::Time { expanded, .. }
            | SearchError::NotFound { expanded }
            | SearchError::Unreachable { expanded, .. } => expanded,
        }
    }

    /// The same error after `more` expansions of earlier searches, which
    /// found a plan of cost `found`, if they found one, and proved every
    /// plan costs at least `known`.
    fn after(self, more: u64, found: Option<u64>, known: u64) -> Self {
        let most = |a: Option<u64>| a.max(Some(known)).filter(|&b| b > 0);
        match self {
            SearchError::Memory { budget, expanded, at_least, .. } => {
                SearchError::Memory { budget, expanded: expanded + more, at_least: most(at_least), found }
            }
            SearchError::Time { expanded, at_least, .. } => {
                SearchError::Time { expanded: expanded + more, at_least: most(at_least), found }
            }
            SearchError::Unreachable { expanded, generated, peak_memory } => {
                SearchError::Unreachable { expanded: expanded + more, generated, peak_memory }
            }
            SearchError::NotFound { expanded } => SearchError::NotFound { expanded: expanded + more },
        }
    }
}

fn at_least_note(at_least: Option<u64>, found: Option<u64>) -> String {
    let mut note = at_least.map(|b| format!("; every plan takes at least {b} steps")).unwrap_or_default();
    if let Some(c) = found {
        note += &format!("; a plan of {c} steps was found, not proven the least");
    }
    note
}

/// A plan: one joint step per time step.
#[derive(Clone, Debug, Default)]
pub struct Plan {
    /// The steps, waits left out.
    pub steps: Vec<Vec<RobotAction>>,
}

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
    fn push_child(&mut self, node: Node, from: &Configuration, acts: &[Action], ids: &[trellis_core::RobotId]) -> u32 {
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

    fn step_of(&self, id: u32, ids: &[trellis_core::RobotId]) -> Vec<RobotAction> {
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
    fn state(&mut self, id: u32, scenario: &Scenario, ids: &[trellis_core::RobotId]) -> Configuration {
        if let Some(c) = self.cache.get(id) {
            return c;
        }
        let cfg = self.replay(id, scenario, ids);
        self.cache.insert(id, &cfg);
        cfg
    }

    /// Node `id`'s configuration replayed from its nearest cached ancestor.
    fn replay(&self, id: u32, scenario: &Scenario, ids: &[trellis_core::RobotId]) -> Configuration {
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

    fn plan_to(&self, mut id: u32, ids: &[trellis_core::RobotId]) -> Plan {
        let mut steps = Vec::new();
        while self.nodes[id as usize].parent != NO_PARENT {
            steps.push(self.step_of(id, ids));
            id = self.nodes[id as usize].parent;
        }
        steps.reverse();
        Plan { steps }
    }
}

/// Plans from `start` (a configuration of `scenario`, possibly with failed
/// robots) to the scenario's target. `progress` is called every few thousand
/// expansions.
///
/// Bounded mode with `refine` searches a second time, greedier weight
/// halved, within twice the first search's time (and the time limit), and
/// keeps the shorter plan: restarting weighted A*. One weight does not suit
/// every test: 1.5 plans test7 in 707 steps where 3 takes 1066, but runs
/// out of time on test6, which 3 plans. Where the work falls apart into
/// one-robot parts, it also plans by parts ([`crate::split`]; test2: 39
/// steps, the joint searches' best 48) and keeps that plan if it is shorter.
/// With two, it tries weighted A* with the admissible bound ([`pair`]).
/// With one robot, it also searches exactly within a small budget (10 s,
/// 256 MiB): test1's bounded plan took 141 steps, its proven optimum 119
/// takes 0.28 M expansions, about a second.
pub fn search(
    scenario: &Scenario,
    start: &Configuration,
    params: &SearchParams,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(Plan, SearchStats), SearchError> {
    let t0 = Instant::now();
    if params.mode == Mode::Exact {
        return exact(scenario, start, params, progress);
    }
    let first = search_once(scenario, start, params, None, progress)?;
    if !params.refine {
        return Ok(first);
    }
    let (mut plan, mut stats) = first;
    if params.weight > 1.0 {
        let spent = t0.elapsed();
        let mut budget = spent * 2;
        if let Some(limit) = params.time_limit {
            budget = budget.min(limit.saturating_sub(spent));
        }
        let second_params =
            SearchParams { weight: (params.weight / 2.0).max(1.0), time_limit: Some(budget), ..params.clone() };
        let second = search_once(scenario, start, &second_params, None, progress);
        merge(&mut plan, &mut stats, second, |new, old| new < old);
    }
    if let Some((p3, expanded)) = by_parts(scenario, start, params, t0) {
        let cost = p3.steps.iter().map(|s| params.weights.step_cost(s.iter().map(|a| a.action)) as u64).sum();
        if cost < stats.cost {
            plan = p3;
            stats.cost = cost;
            stats.by_parts = true;
        }
        stats.expanded += expanded;
    }
    if start.robots().iter().filter(|r| !r.failed).count() == 2 {
        pair(scenario, start, params, t0, &mut plan, &mut stats, progress);
    }
    // One robot: small enough, often, to prove (test1: 0.28 M expansions,
    // about a second); the bounded plan stands otherwise. Not for the last
    // live robot of several, after failures: each replan would spend the
    // budget on a search that seldom ends.
    if matches!(start.robots(), [r] if !r.failed) {
        let exact = SearchParams {
            mode: Mode::Exact,
            memory: params.memory.min(ALONE_EXACT_MEMORY),
            time_limit: Some(left(params, t0).unwrap_or(ALONE_EXACT_TIME).min(ALONE_EXACT_TIME)),
            ..params.clone()
        };
        // A proven plan wins a tie.
        merge(&mut plan, &mut stats, self::exact(scenario, start, &exact, progress), |new, old| new <= old);
    }
    stats.wall_ms = t0.elapsed().as_millis() as u64;
    Ok((plan, stats))
}

/// The weights of exact mode's first searches (see [`exact`]). On test2,
/// weight 2 alone finds 36 steps in 525 expansions, 1.25 finds 29, and
/// 1.125 runs out of the 2 GiB budget; on test1 weight 2 finds the
/// optimum, 119, in 34 k expansions, an eighth of what A* takes.
const INCUMBENT_WEIGHTS: [f64; 2] = [2.0, 1.25];

/// Exact mode. With weight 1: restarting weighted A* with pruning. Each
/// search, the weights of [`INCUMBENT_WEIGHTS`] and then 1, stores only the
/// states that could lead to a plan cheaper than the best so far (an f at
/// or above its cost is never kept), so A* comes last and holds far less
/// than alone (test2: 28 to 29 of f is as far as 8 GiB took A* alone). A
/// search that finds nothing cheaper proves the best plan the minimum;
/// the plan the last one finds is the minimum. A weighted search that runs
/// out of memory leaves the next to try.
fn exact(
    scenario: &Scenario,
    start: &Configuration,
    params: &SearchParams,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(Plan, SearchStats), SearchError> {
    let t0 = Instant::now();
    if !SuboptimalityBound::new(params.suboptimality).is_optimal() {
        return search_once(scenario, start, params, None, progress);
    }
    let mut best: Option<(Plan, SearchStats)> = None;
    let mut work = SearchStats::default();
    let weights = INCUMBENT_WEIGHTS.into_iter().chain([1.0]);
    // The best plan, proven the minimum, with the work of every search.
    let proven = |best: Option<(Plan, SearchStats)>, work: &SearchStats| {
        best.map(|(plan, s)| {
            let stats = SearchStats {
                expanded: work.expanded,
                generated: work.generated,
                peak_memory: work.peak_memory,
                wall_ms: t0.elapsed().as_millis() as u64,
                proven_optimal: true,
                lower_bound: s.cost,
                ..s
            };
            (plan, stats)
        })
    };
    for w in weights {
        let p = SearchParams { suboptimality: w, time_limit: left(params, t0), ..params.clone() };
        let cutoff = best.as_ref().map(|(_, s)| u32::try_from(s.cost).unwrap_or(u32::MAX));
        match search_once(scenario, start, &p, cutoff, progress) {
            Ok((plan, s)) => {
                work.expanded += s.expanded;
                work.generated += s.generated;
                work.peak_memory = work.peak_memory.max(s.peak_memory);
                work.lower_bound = work.lower_bound.max(s.lower_bound);
                let minimum = s.proven_optimal || s.lower_bound >= s.cost;
                best = Some((plan, s));
                if minimum {
                    return Ok(proven(best, &work).expect("a plan"));
                }
            }
            Err(SearchError::Unreachable { expanded, generated, peak_memory }) => {
                work.expanded += expanded;
                work.generated += generated;
                work.peak_memory = work.peak_memory.max(peak_memory);
                let (expanded, generated, peak_memory) = (work.expanded, work.generated, work.peak_memory);
                return proven(best, &work).ok_or(SearchError::Unreachable { expanded, generated, peak_memory });
            }
            Err(e @ SearchError::Memory { .. }) if w > 1.0 => work.expanded += e.expanded(),
            Err(e) => {
                let found = best.as_ref().map(|(_, s)| s.cost);
                return Err(e.after(work.expanded, found, work.lower_bound));
            }
        }
    }
    unreachable!("the last search, of weight 1, returns")
}

/// Bounded mode's last tries with two live robots: weighted A* with the
/// admissible bound, which guides two robots better than the matching
/// does. Where the plan is short (the start's bound at most
/// [`PAIR_EXACT_BOUND`]), over every joint step and within a small budget:
/// test2 in 29 steps (1.8 s, 95 k expansions, 143 MiB) where the searches
/// before take 39. Else, or where that runs out, in bounded mode within twice
/// the time spent so far (a second at least): test3 in 312 steps (0.24 s)
/// where they take 406. With three to five robots (tests 4 to 7) neither
/// found a plan within 30 s at weights 1.25 and 2, so neither is tried.
fn pair(
    scenario: &Scenario,
    start: &Configuration,
    params: &SearchParams,
    t0: Instant,
    plan: &mut Plan,
    stats: &mut SearchStats,
    progress: &mut dyn FnMut(&Progress),
) {
    if stats.lower_bound <= PAIR_EXACT_BOUND {
        let exact = SearchParams {
            mode: Mode::Exact,
            suboptimality: PAIR_WEIGHT,
            memory: params.memory.min(PAIR_EXACT_MEMORY),
            time_limit: Some(left(params, t0).unwrap_or(PAIR_EXACT_TIME).min(PAIR_EXACT_TIME)),
            ..params.clone()
        };
        let found = search_once(scenario, start, &exact, None, progress);
        let ok = found.is_ok();
        merge(plan, stats, found, |new, old| new < old);
        if ok {
            return;
        }
    }
    let mut budget = (t0.elapsed() * 2).max(Duration::from_secs(1));
    if let Some(rest) = left(params, t0) {
        budget = budget.min(rest);
    }
    let bounded = SearchParams {
        heuristic: HeuristicKind::LowerBound,
        weight: PAIR_WEIGHT,
        time_limit: Some(budget),
        ..params.clone()
    };
    merge(plan, stats, search_once(scenario, start, &bounded, None, progress), |new, old| new < old);
}

/// The weight of [`pair`]'s searches (test3 in bounded mode: 1.5 takes 322
/// steps, 1.25 312, 1.125 311 but in ten times as long).
const PAIR_WEIGHT: f64 = 1.25;
/// [`pair`]'s exact search: the start's bound at most this (test2's is 22,
/// test3's 258, for which 192 MiB ran out after 5 s), and its budget.
const PAIR_EXACT_BOUND: u64 = 100;
const PAIR_EXACT_TIME: Duration = Duration::from_secs(10);
const PAIR_EXACT_MEMORY: usize = 192 << 20;

/// Counts another search's work into `stats` and, where `wins` says its
/// cost beats the plan's, takes its plan (its cost and whether it is
/// proven). A search that found nothing leaves the plan as it is.
fn merge(
    plan: &mut Plan,
    stats: &mut SearchStats,
    other: Result<(Plan, SearchStats), SearchError>,
    wins: impl Fn(u64, u64) -> bool,
) {
    match other {
        Ok((p, s)) => {
            if wins(s.cost, stats.cost) {
                *plan = p;
                stats.cost = s.cost;
                stats.proven_optimal = s.proven_optimal;
                stats.by_parts = false;
            }
            stats.expanded += s.expanded;
            stats.generated += s.generated;
            stats.peak_memory = stats.peak_memory.max(s.peak_memory);
            // Every search's bound holds (a weighted exact one's is its cost / W).
            stats.lower_bound = stats.lower_bound.max(s.lower_bound);
        }
        Err(e) => stats.expanded += e.expanded(),
    }
}

/// What is left of the time limit, if there is one.
fn left(params: &SearchParams, t0: Instant) -> Option<Duration> {
    params.time_limit.map(|l| l.saturating_sub(t0.elapsed()))
}

/// The budget of bounded mode's exact search of a one-robot scenario.
const ALONE_EXACT_TIME: Duration = Duration::from_secs(10);
const ALONE_EXACT_MEMORY: usize = 256 << 20;

/// The plan by one-robot parts ([`crate::split`]), where the work falls
/// apart, and the expansions it took. Each part is searched exactly
/// within a small budget (128 MiB, 10 s, or what is left of the time
/// limit) and in bounded mode, and both plans are candidates.
fn by_parts(scenario: &Scenario, start: &Configuration, params: &SearchParams, t0: Instant) -> Option<(Plan, u64)> {
    let left = || left(params, t0);
    let mut expanded = 0;
    let plan = crate::split::by_parts(scenario, start, |part| {
        let exact = SearchParams {
            mode: Mode::Exact,
            memory: params.memory.min(PART_EXACT_MEMORY),
            time_limit: Some(left().unwrap_or(PART_EXACT_TIME).min(PART_EXACT_TIME)),
            ..params.clone()
        };
        // Not refined: with one robot, that would search it exactly again.
        let bounded = SearchParams { time_limit: left(), refine: false, ..params.clone() };
        let mut out = Vec::new();
        for p in [&exact, &bounded] {
            match search(part, &part.configuration(), p, &mut |_| {}) {
                Ok((plan, s)) => {
                    expanded += s.expanded;
                    out.push(plan);
                }
                Err(e) => expanded += e.expanded(),
            }
        }
        out
    })?;
    let plan = if params.weights.is_unit() { crate::post_processing::compact(scenario, start, plan) } else { plan };
    Some((plan, expanded))
}

/// The budget of the exact search of one part.
const PART_EXACT_TIME: Duration = Duration::from_secs(10);
const PART_EXACT_MEMORY: usize = 128 << 20;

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

/// Exact mode's order weighted by `W` = `w16 / 16` at least 1: states by
/// `16 g + w16 h`. Bounded-suboptimal A* (weighted A* that reopens a state
/// whenever a cheaper way to it turns up, as exact mode does): while
/// no plan is found, a state of some cheapest plan, reached at its least
/// cost, is open, with a key of at most `w16 (g + h) <= w16 C*`. The key
/// popped is the least open, so the minimum `C*` is at least `key / w16`, and
/// a plan popped at key `16 C` costs at most `W C*`.
#[derive(Clone, Copy, Debug)]
pub struct SuboptimalityBound {
    w16: u32,
}

impl SuboptimalityBound {
    /// The bound of weight `w` (below 1 and NaN count as 1), to a sixteenth.
    pub fn new(w: f64) -> Self {
        let w16 = (w.max(1.0) * 16.0).round().min(16.0 * 1024.0) as u32;
        SuboptimalityBound { w16: w16.max(16) }
    }

    /// The key of a state of cost `g` and bound `h`.
    pub fn key(&self, g: u32, h: u32) -> u32 {
        g.saturating_mul(16).saturating_add(self.w16.saturating_mul(h))
    }

    /// The least cost of any plan, given that `key` is the least open.
    pub fn at_least(&self, key: u32) -> u64 {
        (key as u64).div_ceil(self.w16 as u64)
    }

    /// Whether a plan found is of minimum cost (weight 1).
    pub fn is_optimal(&self) -> bool {
        self.w16 == 16
    }
}

/// One search. With `cutoff`, exact mode stores no state whose f is at
/// or above it, so it finds only plans cheaper than that.
fn search_once(
    scenario: &Scenario,
    start: &Configuration,
    params: &SearchParams,
    cutoff: Option<u32>,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(Plan, SearchStats), SearchError> {
    let t0 = Instant::now();
    let table = DistTable::new(scenario);
    let kind = if params.mode == Mode::Exact { HeuristicKind::LowerBound } else { params.heuristic };
    let plane = scenario.rules().plane;
    let mut heur = Heuristic::new(kind, table.clone(), params.weights, Reach::new(plane, params.memory / 8));
    let mut lb = Heuristic::new(HeuristicKind::LowerBound, table, params.weights, Reach::new(plane, 0));
    let zob = Zobrist::new(&start.lattice);
    let changeable: Vec<Cell> = scenario
        .initial
        .iter()
        .filter(|c| !scenario.target.contains(*c))
        .chain(scenario.target.iter().filter(|c| !scenario.initial.contains(*c)))
        .collect();
    let ids: Vec<trellis_core::RobotId> = start.robots().iter().map(|r| r.id).collect();
    let branch = match params.mode {
        Mode::Exact => usize::MAX,
        Mode::Bounded { .. } => params.branch.max(1),
    };
    let mut expander = Expander::new(scenario, branch);
    let order =
        (params.ordered && matches!(params.mode, Mode::Bounded { .. })).then(|| crate::order::Order::new(scenario));
    // As many next voxels (cells) as robots, so that each can have its own.
    if let Some(o) = &order {
        heur.set_addition_order(o.additions());
    }
    let k_next = start.robots().iter().filter(|r| !r.failed).count().max(1);
    // The expander's dead-end test also decides which voxels may go next.
    let next_of = |l: &trellis_core::Lattice, lh: u64, dead: &crate::dead_end::DeadEnds| {
        order.as_ref().map(|o| o.next(l, lh, k_next, dead))
    };
    // A quarter of the budget for configurations.
    let mut store = Store {
        robots: ids.len(),
        nodes: Vec::new(),
        actions: Vec::new(),
        cache: ConfigCache::new(params.memory / 4, start, &changeable),
    };
    let lh0 = zob.lattice_hash(&start.lattice, &changeable);
    heur.fronts = next_of(&start.lattice, lh0, &expander.dead);
    let h0 = heur.eval(start, lh0);
    let mut stats = SearchStats { lower_bound: lb.lower_bound(start, lh0) as u64, ..Default::default() };
    let root =
        store.push(Node { parent: NO_PARENT, g: 0, h: h0 as u32, lattice_hash: lh0 }, &vec![Action::Wait; ids.len()]);
    store.cache.insert_root(root, start);
    // Sized for a typical exact search up front: growing it was a twentieth of test1's profile.
    let mut closed = Closed::with_capacity(1 << 18);
    closed.insert(zob.state_hash(lh0, start.robots()), 0);
    let mut children: Vec<Successor> = Vec::new();
    let mut fresh: Vec<u32> = Vec::new();
    let goal = |c: &Configuration| c.is_complete(&scenario.target);
    let finish = |store: &Store, id: u32, mut stats: SearchStats, optimal: bool| {
        stats.wall_ms = t0.elapsed().as_millis() as u64;
        stats.proven_optimal = optimal;
        stats.cost = store.nodes[id as usize].g as u64;
        (store.plan_to(id, &ids), stats)
    };
    if goal(start) {
        return Ok(finish(&store, root, stats, true));
    }

    // Children of `id`: generated, hashed, deduplicated, evaluated, cached.
    let generate = |store: &mut Store,
                    closed: &mut Closed,
                    heur: &mut Heuristic,
                    expander: &mut Expander,
                    children: &mut Vec<Successor>,
                    stats: &mut SearchStats,
                    id: u32,
                    out: &mut Vec<u32>| {
        let cfg = store.state(id, scenario, &ids);
        let parent = store.nodes[id as usize];
        let allowed = next_of(&cfg.lattice, parent.lattice_hash, &expander.dead);
        expander.allowed = allowed;
        // Seen states are told by the hash their step would give, before
        // the step is applied and checked.
        let mut seen = |cfg: &Configuration, acts: &[Action], look_ahead: bool| {
            predicted_hash(&zob, parent.lattice_hash, cfg, acts).is_some_and(|hash| {
                if look_ahead {
                    closed.prefetch(hash);
                    return false;
                }
                let g = parent.g + params.weights.step_cost(acts.iter().copied());
                closed.get(hash).is_some_and(|old| old <= g)
            })
        };
        expander.expand(&cfg, parent.lattice_hash, &mut heur.reach, &mut seen, children);
        stats.expanded += 1;
        out.clear();
        for (k, s) in children.drain(..).enumerate() {
            // One expansion of test7 in exact mode evaluates so many children
            // that it ran 36 s past a 20 s time limit.
            if k % 1024 == 1023 && params.time_limit.is_some_and(|l| t0.elapsed() > l) {
                return true;
            }
            let mut lh = parent.lattice_hash;
            for c in s.removed.iter().chain(&s.added) {
                lh ^= zob.cell_key(*c);
            }
            let hash = zob.state_hash(lh, s.next.robots());
            debug_assert!(predicted_hash(&zob, parent.lattice_hash, &cfg, &s.actions).is_none_or(|p| p == hash));
            let g = parent.g + params.weights.step_cost(s.actions.iter().copied());
            if closed.get(hash).is_some_and(|old| old <= g) {
                continue;
            }
            closed.insert(hash, g);
            stats.generated += 1;
            heur.fronts = next_of(&s.next.lattice, lh, &expander.dead);
            let h = heur.eval(&s.next, lh).min(u32::MAX as i64 / 2) as u32;
            if cutoff.is_some_and(|u| g.saturating_add(h) >= u) {
                continue;
            }
            let child = store.push_child(Node { parent: id, g, h, lattice_hash: lh }, &cfg, &s.actions, &ids);
            store.cache.insert(child, &s.next);
            out.push(child);
        }
        false
    };
    let check_limits = |store: &Store,
                        closed_bytes: usize,
                        open_bytes: usize,
                        extra: usize,
                        stats: &mut SearchStats,
                        at_least| {
        let bytes = store.bytes(closed_bytes, open_bytes) + extra;
        stats.peak_memory = stats.peak_memory.max(bytes);
        if bytes > params.memory {
            return Err(SearchError::Memory { budget: params.memory, expanded: stats.expanded, at_least, found: None });
        }
        if params.time_limit.is_some_and(|l| t0.elapsed() > l) {
            return Err(SearchError::Time { expanded: stats.expanded, at_least, found: None });
        }
        Ok(())
    };

    match params.mode {
        Mode::Exact => {
            // f (g + W h, in sixteenths), then h (deeper first), then newest first.
            let bound = SuboptimalityBound::new(params.suboptimality);
            let mut open = BucketQueue::new();
            open.push(bound.key(0, h0 as u32), h0 as u32, root);
            let mut next_check = 1 << 16;
            while let Some((f, id)) = open.pop() {
                let node = store.nodes[id as usize];
                if bound.key(node.g, node.h) < f {
                    continue;
                }
                if node.h == 0 && goal(&store.state(id, scenario, &ids)) {
                    let (plan, mut stats) = finish(&store, id, stats, bound.is_optimal());
                    stats.lower_bound = stats.lower_bound.max(bound.at_least(f));
                    return Ok((plan, stats));
                }
                let late = generate(
                    &mut store,
                    &mut closed,
                    &mut heur,
                    &mut expander,
                    &mut children,
                    &mut stats,
                    id,
                    &mut fresh,
                );
                for &c in &fresh {
                    let n = store.nodes[c as usize];
                    // No plan of a million steps is searched for: a bound this
                    // large is the heuristic's "unreachable".
                    if n.h < 1 << 20 {
                        open.push(bound.key(n.g, n.h), n.h, c);
                    }
                }
                // Also after every 64 k states generated: with five robots an
                // expansion generates thousands, and 4,096 expansions of test7
                // ran far past a 20 s time limit.
                if late || stats.expanded.is_multiple_of(4096) || stats.generated >= next_check {
                    next_check = stats.generated + (1 << 16);
                    // The least f open: with an admissible bound, no plan costs less.
                    let at_least = Some(bound.at_least(f));
                    check_limits(&store, closed.bytes(), open.bytes(), heur.cache_bytes(), &mut stats, at_least)?;
                    progress(&Progress { expanded: stats.expanded, best: f as i64, elapsed: t0.elapsed() });
                }
            }
            Err(SearchError::Unreachable {
                expanded: stats.expanded,
                generated: stats.generated,
                peak_memory: stats.peak_memory,
            })
        }
        Mode::Bounded { expand_limit } => {
            // A* order with the (inadmissible) guiding heuristic, the open
            // list cut back to its best `expand_limit` states whenever it
            // doubles: the study's bound on extra states explored. The
            // states cut off wait aside (as ids) until the kept ones run dry.
            let wq = (params.weight.max(0.0) * 16.0).round() as u64;
            let fkey = |g: u32, h: u32| g as u64 * 16 + wq * h as u64;
            let mut open: BinaryHeap<Reverse<(u64, u32, Reverse<u32>)>> = BinaryHeap::new();
            open.push(Reverse((fkey(0, h0 as u32), h0 as u32, Reverse(root))));
            let mut best_h = h0;
            let mut spill: Vec<Reverse<(u64, u32, Reverse<u32>)>> = Vec::new();
            while let Some(Reverse((_, h, Reverse(id)))) = open.pop() {
                if h == 0 && goal(&store.state(id, scenario, &ids)) {
                    let (plan, mut stats) = finish(&store, id, stats, false);
                    // With unit weights every step costs 1, so compaction
                    // never costs more; with others a fuller step can.
                    let plan = if params.weights.is_unit() {
                        crate::post_processing::compact(scenario, start, plan)
                    } else {
                        plan
                    };
                    stats.cost =
                        plan.steps.iter().map(|s| params.weights.step_cost(s.iter().map(|a| a.action)) as u64).sum();
                    stats.wall_ms = t0.elapsed().as_millis() as u64;
                    return Ok((plan, stats));
                }
                best_h = best_h.min(h as i64);
                let late = generate(
                    &mut store,
                    &mut closed,
                    &mut heur,
                    &mut expander,
                    &mut children,
                    &mut stats,
                    id,
                    &mut fresh,
                );
                for &c in &fresh {
                    let n = store.nodes[c as usize];
                    open.push(Reverse((fkey(n.g, n.h), n.h, Reverse(c))));
                }
                if open.len() > 2 * expand_limit.max(16) {
                    let mut keep = std::mem::take(&mut open).into_sorted_vec();
                    keep.reverse(); // into_sorted_vec of Reverse is worst-first
                    spill.extend(keep.drain(expand_limit.max(16)..));
                    open = keep.into_iter().collect();
                }
                if open.is_empty() && !spill.is_empty() {
                    // Everything kept was a dead end: go back to the states
                    // cut off (ids only; they are rebuilt by replay), best
                    // first, rather than give up on a reachable target.
                    spill.sort_unstable();
                    let rest = spill.len().saturating_sub(expand_limit.max(16));
                    open = spill.drain(rest..).collect();
                }
                if late || stats.expanded.is_multiple_of(1024) {
                    let open_len = open.len() + spill.len();
                    check_limits(&store, closed.bytes(), open_len * 24, heur.cache_bytes(), &mut stats, None)?;
                    progress(&Progress { expanded: stats.expanded, best: best_h, elapsed: t0.elapsed() });
                }
            }
            Err(SearchError::NotFound { expanded: stats.expanded })
        }
    }
}
