//! The search: exact A* and the study's bounded approximation, as
//! strategies over single searches (`crate::astar`): restarting weighted
//! A*, plans by parts, the searches tried with one or two robots.
//!
//! Every budget is counted in expansions (and bytes), so one command gives
//! one plan on any machine; the time limit is only a safety stop, reported
//! as such when it fires.

use crate::astar::search_once;
use crate::heuristic::HeuristicKind;
use crate::lacam::Tuning;
use crate::outcome::{Engine, Plan, Progress, SearchError, SearchStats, SuboptimalityBound};
use crate::params::{Mode, SearchParams};
use std::time::{Duration, Instant};
use trellis_core::{Configuration, Scenario};

/// Bounded mode hands instances with more live robots than this to LaCAM:
/// at the default branch of 3, the joint steps of one expansion number
/// 3^11 for 11 robots, past what an expansion can enumerate
/// ([`crate::successors::MAX_JOINT_ACTIONS`]).
pub const LACAM_ROBOTS: usize = 10;

/// From this many live robots, bounded mode also runs LaCAM after its A*
/// and keeps the shorter plan: PIBT moves every robot in every step, which
/// a joint search that prunes each robot to its best few actions seldom
/// does, and on the bundled tests with 3 to 5 robots LaCAM plans shorter;
/// with one or two, A* (and its exact searches) plans shorter.
pub const LACAM_FROM: usize = 3;

/// Plans from `start` (a configuration of `scenario`, possibly with failed
/// robots) to the scenario's target. `progress` is called every few thousand
/// expansions.
///
/// Bounded mode with `refine` searches a second time, greedier weight
/// halved, within twice the first search's expansions, and keeps the
/// shorter plan: restarting weighted A*. One weight does not suit every
/// scenario: a lower one plans shorter where it finishes within its budget,
/// a higher one finishes where it does not. Where the work falls apart
/// into one-robot parts, it also plans by parts ([`crate::split`]), and
/// keeps that plan if it is shorter.
/// With two, it tries weighted A* with the admissible bound (`pair`).
/// With one robot, it also searches exactly within a small budget
/// (`ALONE_EXACT_EXPANSIONS`, 256 MiB): one robot's optimum is often
/// within reach of an exact search, and shorter than a bounded plan.
///
/// Every budget is in expansions, within `params.expansions` when given,
/// so the plan is the same on any machine unless the time limit, a safety
/// stop, fires (then [`SearchStats::timed_out`] says so).
pub fn search(
    scenario: &Scenario,
    start: &Configuration,
    params: &SearchParams,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(Plan, SearchStats), SearchError> {
    let t0 = Instant::now();
    if params.mode == Mode::Exact {
        return exact(scenario, start, params, progress).map(|(p, s)| (p, SearchStats { engine: Engine::Exact, ..s }));
    }
    let live = start.robots().iter().filter(|r| !r.failed).count();
    if live > LACAM_ROBOTS {
        return Ok(lacam(scenario, start, params, None, progress));
    }
    let first = search_once(scenario, start, params, None, progress)?;
    if !params.refine {
        return Ok(first);
    }
    let (mut plan, mut stats) = first;
    if params.weight > 1.0 {
        let second_params = SearchParams {
            weight: (params.weight / 2.0).max(1.0),
            expansions: Some(budget(params, stats.expanded, 2 * stats.expanded)),
            time_limit: left(params, t0),
            ..params.clone()
        };
        let second = search_once(scenario, start, &second_params, None, progress);
        merge(&mut plan, &mut stats, second, |new, old| new < old);
    }
    if let Some((p3, expanded, timed_out)) = by_parts(scenario, start, params, t0, stats.expanded) {
        stats.timed_out |= timed_out;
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
            expansions: Some(budget(params, stats.expanded, ALONE_EXACT_EXPANSIONS)),
            time_limit: left(params, t0),
            ..params.clone()
        };
        // A proven plan wins a tie.
        merge(&mut plan, &mut stats, self::exact(scenario, start, &exact, progress), |new, old| new <= old);
    }
    if live >= LACAM_FROM {
        let rest = SearchParams {
            expansions: params.expansions.map(|b| b.saturating_sub(stats.expanded)),
            time_limit: left(params, t0),
            ..params.clone()
        };
        // A*'s bound holds for every plan from `start`: no second bound.
        let (p, s) = lacam(scenario, start, &rest, Some(stats.lower_bound), progress);
        let complete = s.stopped.is_none();
        let before = stats.cost;
        stats.plans = s.plans.clone();
        stats.timed_out |= s.timed_out;
        merge(&mut plan, &mut stats, Ok((p, s)), |new, old| complete && new < old);
        if stats.cost < before {
            stats.engine = Engine::Lacam;
        }
    }
    stats.wall_ms = t0.elapsed().as_millis() as u64;
    Ok((plan, stats))
}

/// LaCAM alone from `start` (its runs and restarts, as `search` runs it
/// for many robots), whatever the number of robots: the replan's way out
/// where bounded A* finds no plan (`crate::replan`).
pub fn lacam_only(
    scenario: &Scenario,
    start: &Configuration,
    params: &SearchParams,
    progress: &mut dyn FnMut(&Progress),
) -> (Plan, SearchStats) {
    lacam(scenario, start, params, None, progress)
}

/// LaCAM's first runs, as (window, queue) of [`crate::pibt::Generator`],
/// in the order they run. A wider window gives more robots work at once
/// and plans the cubes of the tests shorter; the plain one is best on
/// slabs, whose wider windows let robots wander off the order's rows.
/// Empty robots queueing for work shorten the walks on large structures
/// and crowd small ones, where some instances plan only without.
pub const LACAM_RUNS: [(usize, usize); 4] = [(1, 1), (1, 0), (2, 1), (4, 1)];

/// Each run's expansion budget: this many per changeable cell, and
/// [`LACAM_RUN_BASE`]. A run whose PIBT steps make progress takes about
/// one expansion per step of its plan, and plans take a few steps per cell
/// moved; a run whose steps do not grows its constraint trees instead,
/// which this cuts short so that the other runs get their turn.
const LACAM_RUN_PER_CELL: u64 = 8;
const LACAM_RUN_BASE: u64 = 4_096;

/// Pulls tried in compacting one LaCAM plan ([`crate::post_processing`]):
/// PIBT's steps already move every robot that can, so compaction gains a
/// few steps, and at hundreds of robots over thousands of steps an
/// unbounded one would take longer than the search.
const LACAM_COMPACT_TRIES: u64 = 200_000;

/// LaCAM over [`LACAM_RUNS`], each within its share of the budget, its
/// plans compacted; where none plans, the first runs again with all the
/// budget left (LaCAM is complete given the budget); where one does,
/// [`SearchParams::refine_runs`] more refine it. With `bound`, a lower
/// bound already known, or else the admissible bound of the start. A
/// partial plan says why in
/// [`SearchStats::stopped`]; [`SearchStats::plans`] lists the complete
/// plans' costs as they came.
fn lacam(
    scenario: &Scenario,
    start: &Configuration,
    params: &SearchParams,
    bound: Option<u64>,
    progress: &mut dyn FnMut(&Progress),
) -> (Plan, SearchStats) {
    let t0 = Instant::now();
    let share = LACAM_RUN_BASE + LACAM_RUN_PER_CELL * crate::hash::changeable(scenario, start).len() as u64;
    let lower_bound = bound.unwrap_or_else(|| {
        crate::heuristic::start_bound_within(scenario, start, params.weights, params.memory / 2).unwrap_or(0)
    });
    let mut runs =
        Runs { scenario, start, params, t0, best: None, best_expanded: 0, lower_bound, total: SearchStats::default() };
    for &(window, queue) in &LACAM_RUNS {
        runs.run(Tuning { window, queue, salt: 0 }, Some(share), progress);
    }
    match runs.best_tuning() {
        None => {
            let (window, queue) = LACAM_RUNS[0];
            runs.run(Tuning { window, queue, salt: 0 }, None, progress);
        }
        Some(best) if params.refine => {
            // A run that beats the best takes about as many expansions as
            // it did: one a step, and few back. Half as many again cuts
            // short the runs that do not.
            let cap = share.min(runs.best_expanded + runs.best_expanded / 2);
            for salt in 1..=params.refine_runs {
                runs.run(Tuning { salt, ..best }, Some(cap), progress);
            }
        }
        Some(_) => {}
    }
    let Runs { best, total, .. } = runs;
    let (plan, stats, _) = best.expect("the first run always runs");
    let stats = SearchStats {
        wall_ms: t0.elapsed().as_millis() as u64,
        lower_bound,
        engine: Engine::Lacam,
        // A time limit that cut a restart short changed which plan won.
        timed_out: total.timed_out,
        ..SearchStats { cost: stats.cost, stopped: stats.stopped, ..total }
    };
    (plan, stats)
}

/// LaCAM's runs of one search so far: the best plan with its tuning and
/// the expansions its run took, and the totals.
struct Runs<'a> {
    scenario: &'a Scenario,
    start: &'a Configuration,
    params: &'a SearchParams,
    t0: Instant,
    best: Option<(Plan, SearchStats, Tuning)>,
    best_expanded: u64,
    lower_bound: u64,
    total: SearchStats,
}

impl Runs<'_> {
    /// The tuning of the best complete plan, if one is.
    fn best_tuning(&self) -> Option<Tuning> {
        self.best.as_ref().filter(|b| b.1.stopped.is_none()).map(|b| b.2)
    }

    /// One run within `cap` expansions (`None`: all the budget left), its
    /// plan compacted; kept when it is the shortest complete plan, or, of
    /// partial plans, an uncapped run's (it had the whole budget).
    fn run(&mut self, tuning: Tuning, cap: Option<u64>, progress: &mut dyn FnMut(&Progress)) {
        let (scenario, start, params, t0) = (self.scenario, self.start, self.params, self.t0);
        if left(params, t0).is_some_and(|l| l.is_zero()) {
            return;
        }
        let total = &mut self.total;
        let expansions = match cap {
            Some(c) => Some(budget(params, total.expanded, c)),
            None => params.expansions.map(|b| b.saturating_sub(total.expanded)),
        };
        if expansions == Some(0) {
            return;
        }
        // What earlier runs held comes off: the allocator may keep the
        // blocks they freed, and a run's budget is the process's.
        let memory = params.memory.saturating_sub(total.peak_memory);
        let run = SearchParams { expansions, memory, time_limit: left(params, t0), ..params.clone() };
        let (plan, mut stats) = crate::lacam::search(scenario, start, &run, tuning, progress);
        total.expanded += stats.expanded;
        total.generated += stats.generated;
        total.peak_memory = total.peak_memory.max(stats.peak_memory);
        total.timed_out |= stats.stopped.as_deref().is_some_and(|w| w.contains("out of time"));
        let plan = if params.weights.is_unit() {
            crate::post_processing::compact(scenario, start, plan, LACAM_COMPACT_TRIES)
        } else {
            plan
        };
        stats.cost = plan.steps.iter().map(|s| params.weights.step_cost(s.iter().map(|a| a.action)) as u64).sum();
        let complete = stats.stopped.is_none();
        if complete {
            total.plans.push(stats.cost);
        }
        let better = match &self.best {
            None => true,
            Some((_, b, _)) if complete => b.stopped.is_some() || stats.cost < b.cost,
            Some((_, b, _)) => b.stopped.is_some() && cap.is_none(),
        };
        if better && complete {
            let elapsed = t0.elapsed();
            let improved = Some((stats.cost, self.lower_bound));
            progress(&Progress { expanded: total.expanded, best: 0, elapsed, improved });
        }
        if better {
            self.best_expanded = stats.expanded;
            self.best = Some((plan, stats, tuning));
        }
    }
}

/// The weights of exact mode's first searches (see [`exact`]): a quick
/// incumbent first, then a near-optimal one, each a bound that prunes the
/// A* after it; lower weights cost nearly as much as A* itself.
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
        let expansions = params.expansions.map(|b| b.saturating_sub(work.expanded));
        let p = SearchParams { suboptimality: w, expansions, time_limit: left(params, t0), ..params.clone() };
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
/// [`PAIR_EXACT_BOUND`]), over every joint step and within a small budget.
/// Else, or where that runs out, in bounded mode within twice the
/// expansions spent so far ([`PAIR_MIN_EXPANSIONS`] at least). With more
/// than two robots the joint space is too large for either within such
/// budgets, so neither is tried.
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
            expansions: Some(budget(params, stats.expanded, PAIR_EXACT_EXPANSIONS)),
            time_limit: left(params, t0),
            ..params.clone()
        };
        let found = search_once(scenario, start, &exact, None, progress);
        let ok = found.is_ok();
        merge(plan, stats, found, |new, old| new < old);
        if ok {
            return;
        }
    }
    let bounded = SearchParams {
        heuristic: HeuristicKind::LowerBound,
        weight: PAIR_WEIGHT,
        expansions: Some(budget(params, stats.expanded, (2 * stats.expanded).max(PAIR_MIN_EXPANSIONS))),
        time_limit: left(params, t0),
        ..params.clone()
    };
    merge(plan, stats, search_once(scenario, start, &bounded, None, progress), |new, old| new < old);
}

/// The weight of [`pair`]'s searches: lower weights plan hardly shorter
/// for many times the expansions.
const PAIR_WEIGHT: f64 = 1.25;
/// [`pair`]'s exact search: the start's bound at most this (a plan of a
/// few tens of steps; the joint space of a longer one outgrows memory
/// within seconds), and its budget.
const PAIR_EXACT_BOUND: u64 = 100;
const PAIR_EXACT_EXPANSIONS: u64 = 400_000;
const PAIR_EXACT_MEMORY: usize = 192 << 20;
/// The least budget of [`pair`]'s bounded search.
const PAIR_MIN_EXPANSIONS: u64 = 200_000;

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
        Err(e) => {
            stats.timed_out |= matches!(e, SearchError::Time { .. });
            stats.expanded += e.expanded();
        }
    }
}

/// What is left of the time limit, if there is one.
fn left(params: &SearchParams, t0: Instant) -> Option<Duration> {
    params.time_limit.map(|l| l.saturating_sub(t0.elapsed()))
}

/// A later search's expansion budget: `wanted`, within what is left of the
/// whole search's budget after `spent`.
fn budget(params: &SearchParams, spent: u64, wanted: u64) -> u64 {
    params.expansions.map_or(wanted, |b| wanted.min(b.saturating_sub(spent)))
}

/// The budget of bounded mode's exact search of a one-robot scenario: a
/// few times what the bundled one-robot test's optimum takes.
const ALONE_EXACT_EXPANSIONS: u64 = 2_000_000;
const ALONE_EXACT_MEMORY: usize = 256 << 20;

/// The plan by one-robot parts ([`crate::split`]), where the work falls
/// apart, the expansions it took, and whether the time limit stopped a
/// search of it. Each part is searched exactly
/// within a small budget ([`PART_EXACT_MEMORY`], [`PART_EXACT_EXPANSIONS`])
/// and in bounded mode, and both plans are candidates; `spent`: the
/// expansions of the searches before.
fn by_parts(
    scenario: &Scenario,
    start: &Configuration,
    params: &SearchParams,
    t0: Instant,
    spent: u64,
) -> Option<(Plan, u64, bool)> {
    let left = || left(params, t0);
    let mut expanded = 0;
    let mut timed_out = false;
    let plan = crate::split::by_parts(scenario, start, |part| {
        let exact = SearchParams {
            mode: Mode::Exact,
            memory: params.memory.min(PART_EXACT_MEMORY),
            expansions: Some(budget(params, spent + expanded, PART_EXACT_EXPANSIONS)),
            time_limit: left(),
            ..params.clone()
        };
        // Not refined: with one robot, that would search it exactly again.
        let expansions = params.expansions.map(|b| b.saturating_sub(spent + expanded));
        let bounded = SearchParams { expansions, time_limit: left(), refine: false, ..params.clone() };
        let mut out = Vec::new();
        for p in [&exact, &bounded] {
            match search(part, &part.configuration(), p, &mut |_| {}) {
                Ok((plan, s)) => {
                    expanded += s.expanded;
                    out.push(plan);
                }
                Err(e) => {
                    timed_out |= matches!(e, SearchError::Time { .. });
                    expanded += e.expanded();
                }
            }
        }
        out
    })?;
    let plan =
        if params.weights.is_unit() { crate::post_processing::compact(scenario, start, plan, u64::MAX) } else { plan };
    Some((plan, expanded, timed_out))
}

/// The budget of the exact search of one part.
const PART_EXACT_EXPANSIONS: u64 = 2_000_000;
const PART_EXACT_MEMORY: usize = 128 << 20;
