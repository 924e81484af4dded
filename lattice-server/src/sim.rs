//! The in-process simulator: the authority and N robot policies in one
//! process, following the protocol's announce, propose, resolve, commit.

use crate::authority::Authority;
use trellis_compiler::GradientMap;
use trellis_core::{Action, FailureRates, RobotAction, RobotId, Scenario, StepRecord, Summary};
use trellis_robot_agent::{policy, robot_rng, Memory, Proposal, View};

/// Simulation parameters.
#[derive(Clone, Debug)]
pub struct SimParams {
    /// The run's seed.
    pub seed: u64,
    /// Failure rates.
    pub failures: FailureRates,
    /// Stop after this many steps.
    pub max_steps: u64,
    /// Stop when nothing was detached, attached or handed over for this many steps.
    pub stall_steps: u64,
    /// The view radius.
    pub radius: i32,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams { seed: 0, failures: FailureRates::none(), max_steps: 100_000, stall_steps: 2_000, radius: 2 }
    }
}

/// A finished simulation.
#[derive(Clone, Debug)]
pub struct SimOutcome {
    /// Every step.
    pub records: Vec<StepRecord>,
    /// The summary (`wall_ms` 0).
    pub summary: Summary,
    /// Why it stopped before completing, if it did.
    pub stopped: Option<String>,
}

/// Runs the swarm on `scenario` with `map`; `each` sees every step as it is committed.
pub fn simulate(
    scenario: &Scenario,
    map: &GradientMap,
    p: &SimParams,
    each: &mut dyn FnMut(&StepRecord),
) -> SimOutcome {
    let mut auth = Authority::new(scenario.clone(), p.failures, p.seed, p.radius);
    let ids: Vec<RobotId> = auth.configuration().robots().iter().map(|r| r.id).collect();
    let mut minds: Vec<(Memory, rand_chacha::ChaCha8Rng)> =
        ids.iter().map(|&id| (Memory::default(), robot_rng(p.seed, id))).collect();
    let mut records = Vec::new();
    let mut stopped = None;
    while !auth.is_complete() {
        if let Some(why) = auth.stop_reason(p.max_steps, p.stall_steps) {
            stopped = Some(why);
            break;
        }
        let views = auth.views();
        let proposals: Vec<Proposal> = crate::parallel::zip_map(&views, &mut minds, |v, (mem, rng)| {
            policy::perceive(mem, v, map);
            policy::propose(v, map, mem, rng)
        });
        let intents: Vec<(RobotId, Action)> = ids.iter().zip(&proposals).map(|(&id, pr)| (id, pr.first())).collect();
        let mut scratch: Vec<()> = vec![(); views.len()];
        let pairs: Vec<(&View, &Proposal)> = views.iter().zip(&proposals).collect();
        let finals: Vec<Action> = crate::parallel::zip_map(&pairs, &mut scratch, |(v, pr), _| {
            let local: Vec<(RobotId, Action)> = v
                .robots
                .iter()
                .filter_map(|o| intents.binary_search_by_key(&o.id, |x| x.0).ok().map(|k| intents[k]))
                .collect();
            policy::resolve(v, pr, &local)
        });
        let requested: Vec<RobotAction> = ids
            .iter()
            .zip(&finals)
            .filter(|(_, a)| **a != Action::Wait)
            .map(|(&id, &a)| RobotAction::new(id, a))
            .collect();
        let before: Vec<trellis_core::Robot> = auth.configuration().robots().to_vec();
        let rec = auth.commit(&requested);
        let t = rec.t;
        for (k, (mem, _)) in minds.iter_mut().enumerate() {
            let after = auth.configuration().robots()[k];
            policy::observe(mem, &before[k], &after, finals[k], map, t);
        }
        each(&rec);
        records.push(rec);
    }
    SimOutcome { records, summary: auth.metrics().summary(0), stopped }
}
