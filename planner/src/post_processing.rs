//! Plan compaction: pulling actions into earlier steps where a robot only
//! waited, as long as nothing else changes, and dropping steps left empty.
//!
//! Bounded search is greedy: with several robots most of them wait in most
//! steps, often for no reason but that the search looked at one robot's
//! progress at a time.
//! Pulling robot `r`'s action from step `t` into step `t - 1` (where `r`
//! waited) is kept only when both new steps are legal and the configuration
//! after them is exactly the one the plan had, so the rest of the plan
//! stays valid unchanged; the plan is then cut where the target is first
//! reached. Exact plans are already of minimum cost and are left alone.

use crate::outcome::Plan;
use trellis_core::{Configuration, RobotAction, Scenario, Stepper};

/// At most this many passes over the plan (each moves actions one step);
/// on the bundled tests it settles well before.
pub const MAX_PASSES: usize = 100_000;

/// `plan` from `start`, compacted, trying at most `tries` pulls (each two
/// steps applied to copies of a configuration, so a try costs about the
/// structure's size): the plan is valid after every pull, and where it is
/// long and its robots many, a bound on the work keeps compaction from
/// taking longer than the search.
pub fn compact(scenario: &Scenario, start: &Configuration, plan: Plan, mut tries: u64) -> Plan {
    let rules = scenario.rules();
    let mut stepper = Stepper::new();
    let mut steps = plan.steps;
    // states[t]: the configuration before step t.
    let mut states = Vec::with_capacity(steps.len() + 1);
    let mut c = start.clone();
    states.push(c.clone());
    for s in &steps {
        if stepper.apply(&mut c, &rules, s, &[]).is_err() {
            return Plan { steps }; // not a plan of this start: leave it
        }
        states.push(c.clone());
    }
    for _ in 0..MAX_PASSES {
        let mut changed = false;
        for t in 1..steps.len() {
            let mut k = 0;
            while k < steps[t].len() {
                let ra = steps[t][k];
                if steps[t - 1].iter().any(|x| x.robot == ra.robot) {
                    k += 1;
                    continue;
                }
                if tries == 0 {
                    break;
                }
                tries -= 1;
                let mut earlier = steps[t - 1].clone();
                earlier.push(ra);
                earlier.sort_by_key(|x| x.robot);
                let later: Vec<RobotAction> = steps[t].iter().copied().filter(|x| x.robot != ra.robot).collect();
                let mut mid = states[t - 1].clone();
                let ok = stepper.apply(&mut mid, &rules, &earlier, &[]).is_ok() && {
                    let mut end = mid.clone();
                    stepper.apply(&mut end, &rules, &later, &[]).is_ok() && end == states[t + 1]
                };
                if ok {
                    steps[t - 1] = earlier;
                    steps[t] = later;
                    states[t] = mid;
                    changed = true;
                } else {
                    k += 1;
                }
            }
        }
        // A step with no action changes nothing: drop it and its state.
        let mut t = 0;
        while t < steps.len() {
            if steps[t].is_empty() {
                steps.remove(t);
                states.remove(t + 1);
                changed = true;
            } else {
                t += 1;
            }
        }
        if !changed || tries == 0 {
            break;
        }
    }
    // Pulled forward, the last attach can come before robots' last moves,
    // which are then of no use: the plan ends where the target is reached.
    if let Some(end) = states.iter().position(|c| c.is_complete(&scenario.target)) {
        steps.truncate(end);
    }
    Plan { steps }
}
