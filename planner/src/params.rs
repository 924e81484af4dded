//! What a search is asked: exact or bounded, its heuristic, weights and
//! budgets. The strategies (`crate::search`) and the single searches
//! (`crate::astar`, `crate::lacam`) all read it.

use crate::cost::Weights;
use crate::heuristic::HeuristicKind;
use std::time::Duration;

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
    /// by it (1: the minimum itself). See [`crate::outcome::SuboptimalityBound`].
    pub suboptimality: f64,
    /// Give up after this many expansions: the deterministic budget.
    pub expansions: Option<u64>,
    /// Give up after this long: a safety stop (a plan then depends on the
    /// machine's speed, and the error says the limit fired).
    #[serde(skip)]
    pub time_limit: Option<Duration>,
    /// Bounded mode: follow the compiler's safe order (see [`crate::order`]).
    pub ordered: bool,
    /// Bounded mode: search again with half the greedy weight, by one-robot
    /// parts where the work falls apart ([`crate::split`]), and exactly
    /// within a small budget where there is one robot; keep the shortest
    /// plan (see [`crate::search::search`]).
    pub refine: bool,
    /// LaCAM's refinement restarts after its first runs, where one planned
    /// ([`crate::search::LACAM_RUNS`]): each another tie-break of the robots' priorities.
    pub refine_runs: u64,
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
            expansions: None,
            time_limit: None,
            ordered: true,
            refine: true,
            refine_runs: LACAM_REFINE_RUNS,
        }
    }
}

/// Refinement runs after the first ones by default
/// ([`SearchParams::refine_runs`]), when a plan is complete: the tuning of
/// the best plan so far with another tie-break of the robots' priorities
/// each ([`crate::lacam::Tuning::salt`]) (anytime refinement by restarts:
/// deterministic, as it is budgeted in expansions; the time limit stops it
/// sooner). Each complete run costs about what the best one did, at
/// hundreds of robots tens of seconds: one by default.
pub const LACAM_REFINE_RUNS: u64 = 1;
