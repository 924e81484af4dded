//! What a search gives: a plan, its statistics, or why there is none; the
//! progress it reports on the way; and the bound a weighted search keeps.

use std::time::Duration;
use trellis_core::RobotAction;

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
    /// Whether the time limit stopped one of the searches that made it:
    /// then the plan depends on the machine's speed.
    pub timed_out: bool,
    /// Which search made the plan.
    pub engine: Engine,
    /// Set when the plan is partial: it stops short of the target, for
    /// this reason (a budget ran out; see [`crate::lacam`]).
    pub stopped: Option<String>,
    /// The costs of the complete plans LaCAM's runs found, in the order
    /// found (the plan is the cheapest); empty where LaCAM did not run.
    pub plans: Vec<u64>,
}

/// The search that made a plan: chosen by the instance's size (see [`crate::search::search`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Engine {
    /// A* with the admissible bound.
    Exact,
    /// The study's bounded A* (with its refinements).
    #[default]
    Bounded,
    /// LaCAM over PIBT's joint steps ([`crate::lacam`]).
    Lacam,
}

impl Engine {
    /// Its name, as the summary prints it.
    pub fn name(self) -> &'static str {
        match self {
            Engine::Exact => "exact A*",
            Engine::Bounded => "bounded A*",
            Engine::Lacam => "LaCAM",
        }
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
    /// A complete plan shorter than every one before it in this search, as
    /// (its cost, the admissible lower bound or 0 where it is not known):
    /// LaCAM's restarts report each as they refine the plan.
    pub improved: Option<(u64, u64)>,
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
        /// least (see [`crate::search::search`]).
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
    /// The expansion budget ran out.
    #[error("ran out of the budget of {budget} expansions after {expanded}{}", at_least_note(*.at_least, *.found))]
    Budget {
        /// The budget.
        budget: u64,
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
            | SearchError::Budget { expanded, .. }
            | SearchError::Time { expanded, .. }
            | SearchError::NotFound { expanded }
            | SearchError::Unreachable { expanded, .. } => expanded,
        }
    }

    /// The same error after `more` expansions of earlier searches, which
    /// found a plan of cost `found`, if they found one, and proved every
    /// plan costs at least `known`.
    pub(crate) fn after(self, more: u64, found: Option<u64>, known: u64) -> Self {
        let most = |a: Option<u64>| a.max(Some(known)).filter(|&b| b > 0);
        match self {
            SearchError::Memory { budget, expanded, at_least, .. } => {
                SearchError::Memory { budget, expanded: expanded + more, at_least: most(at_least), found }
            }
            SearchError::Time { expanded, at_least, .. } => {
                SearchError::Time { expanded: expanded + more, at_least: most(at_least), found }
            }
            SearchError::Budget { budget, expanded, at_least, .. } => {
                SearchError::Budget { budget, expanded: expanded + more, at_least: most(at_least), found }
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
