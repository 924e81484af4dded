//! Executing plans under failures, with windowed replanning.
//!
//! A plan is executed step by step in the simulator; failures are drawn by
//! the core's seeded [`FailureDraw`]. Whenever a failure changes what the
//! step did (a robot fails, an attach or detach does not latch) the rest of
//! the plan no longer fits the configuration, so the planner plans again
//! from the configuration reached; with a window of K steps it also plans
//! again every K steps. Each new plan is marked by a `replan` event.

use crate::outcome::{Plan, Progress, SearchError, SearchStats};
use crate::params::SearchParams;
use crate::search::search;
use trellis_core::{Configuration, Event, FailureDraw, FailureRates, Metrics, Scenario, StepRecord, Stepper, Summary};

/// How to execute.
#[derive(Clone, Debug)]
pub struct ExecParams {
    /// How each plan is searched.
    pub search: SearchParams,
    /// Failure rates.
    pub failures: FailureRates,
    /// Robots failed at the start of a step, (robot, step), as
    /// `trellis simulate --kill` fails them.
    pub kills: Vec<(u32, u64)>,
    /// The run's seed (failure draws).
    pub seed: u64,
    /// Replan every this many steps, even without failures.
    pub window: Option<usize>,
    /// Stop after this many steps.
    pub max_steps: u64,
}

/// An executed run.
#[derive(Clone, Debug)]
pub struct Execution {
    /// Every step as executed, with its events.
    pub records: Vec<StepRecord>,
    /// The run's summary (`wall_ms` 0: the caller times the run).
    pub summary: Summary,
    /// One entry per plan searched (the first, then each replan).
    pub searches: Vec<SearchStats>,
    /// Why the run stopped short, when it did.
    pub stopped: Option<String>,
}

/// Plans and executes `scenario` under `params`.
pub fn execute(
    scenario: &Scenario,
    params: &ExecParams,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Execution, SearchError> {
    let rules = scenario.rules();
    let mut cfg = scenario.configuration();
    let mut draw = FailureDraw::new(params.failures, params.seed);
    let mut stepper = Stepper::new();
    let mut metrics = Metrics::new(cfg.is_complete(&scenario.target));
    let mut records = Vec::new();
    let mut searches = Vec::new();
    let (plan, st) = search(scenario, &cfg, &params.search, progress)?;
    // A partial plan is executed, and the run then stops, for its reason.
    let mut partial = st.stopped.clone();
    searches.push(st);
    let mut steps = plan.steps.into_iter();
    let mut since_plan = 0usize;
    let mut replan_reason: Option<String> = None;
    let mut stopped = None;
    let mut t = 0u64;
    while !cfg.is_complete(&scenario.target) {
        if t >= params.max_steps {
            stopped = Some(format!("stopped at the step limit {}", params.max_steps));
            break;
        }
        let window_over = params.window.is_some_and(|w| since_plan >= w);
        let mut events = Vec::new();
        if steps.len() == 0 && replan_reason.is_none() {
            if let Some(why) = partial.take() {
                stopped = Some(format!("the search {why}; the trace holds the partial plan it reached"));
                break;
            }
        }
        if replan_reason.is_some() || window_over || steps.len() == 0 {
            let reason = replan_reason.take().unwrap_or_else(|| {
                if window_over {
                    "end of the planning window".into()
                } else {
                    "plan exhausted".into()
                }
            });
            // A failure that pins a voxel or a cell leaves nothing to plan
            // for; the search would only run into its limits.
            if let Some(why) = trellis_core::infeasibility(scenario, &cfg) {
                stopped = Some(format!("{why} (at t={t})"));
                break;
            }
            match replan(scenario, &cfg, &params.search, progress) {
                Ok((plan, st)) => {
                    partial.clone_from(&st.stopped);
                    searches.push(st);
                    steps = plan.steps.into_iter();
                    since_plan = 0;
                    events.push(Event::Replan { reason });
                }
                Err(e) => {
                    stopped = Some(format!("replanning after {reason}: {e}"));
                    break;
                }
            }
        }
        let step = steps.next().unwrap_or_default();
        since_plan += 1;
        t += 1;
        let mut failures = draw.draw(&cfg, &step);
        for &(robot, _) in params.kills.iter().filter(|k| k.1 == t) {
            let live = cfg.robot(robot).is_some_and(|r| !r.failed);
            if live && !failures.contains(&Event::RobotFailed { robot }) {
                failures.push(Event::RobotFailed { robot });
            }
        }
        if !failures.is_empty() {
            replan_reason = Some(describe(&failures));
        }
        events.extend(failures);
        let arb = stepper
            .arbitrate(&mut cfg, &rules, &step, &events)
            .expect("a configuration reached by legal steps is valid");
        if !arb.rejected.is_empty() && replan_reason.is_none() {
            replan_reason = Some("a planned action became illegal".into());
        }
        metrics.record(t, &arb.stats, cfg.is_complete(&scenario.target));
        records.push(StepRecord { t, actions: arb.accepted, events });
    }
    Ok(Execution { records, summary: metrics.summary(0), searches, stopped })
}

/// The expansions one search of a replan may take. A replan waits on the
/// run; where A* has no plan within this, the ways out below have theirs
/// (test7 with a failed robot spent minutes filling the memory budget
/// first, twice per replan).
pub const REPLAN_EXPANSIONS: u64 = 500_000;

/// A plan from `cfg` after a failure or at the end of a window. A replan
/// takes the first plan it finds: the run is waiting. A failed robot on
/// the work can leave the joint search with no plan within its budget: a
/// live robot then walks to a failed robot and clears it (or takes its
/// voxel) first ([`crate::clear_way`]), and the search plans the rest when
/// that is done. Where no robot can, or no failed robot is left, LaCAM
/// plans (its wider windows of the order free what A*'s window of one
/// voxel per live robot cannot), and failing that bounded mode searches
/// once more without the compiler's order: its next voxels
/// may all wait behind a failed robot, and after failures the structure
/// has left the order's dry run (work taken over from failed robots, a
/// scaffold), where the order's way rules can leave no step.
fn replan(
    scenario: &Scenario,
    cfg: &Configuration,
    search_params: &SearchParams,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(Plan, SearchStats), SearchError> {
    let expansions = Some(search_params.expansions.map_or(REPLAN_EXPANSIONS, |b| b.min(REPLAN_EXPANSIONS)));
    let quick = SearchParams { refine: false, expansions, ..search_params.clone() };
    search(scenario, cfg, &quick, progress).or_else(|e| match e {
        SearchError::NotFound { .. }
        | SearchError::Memory { .. }
        | SearchError::Budget { .. }
        | SearchError::Time { .. } => match crate::clear_way::clear_way(scenario, cfg) {
            Some(steps) => Ok((Plan { steps }, SearchStats::default())),
            None if quick.ordered => match crate::search::lacam_only(scenario, cfg, &quick, progress) {
                (plan, st) if st.stopped.is_none() => Ok((plan, st)),
                _ => search(scenario, cfg, &SearchParams { ordered: false, ..quick.clone() }, progress),
            },
            None => Err(e),
        },
        e => Err(e),
    })
}

/// The failures of a step, in words (the replan's reason).
fn describe(failures: &[Event]) -> String {
    let what: Vec<String> = failures
        .iter()
        .map(|e| match e {
            Event::RobotFailed { robot } => format!("robot {robot} failed"),
            Event::ConnectionFailed { robot } => format!("robot {robot}'s connection failed"),
            Event::Replan { .. } => String::new(),
        })
        .collect();
    what.join(", ")
}
