//! The planner's replanning with a failed robot no live robot can stand
//! beside: it puts up a temporary voxel (a scaffold) that gives one a
//! foothold, deals with the failed robot, takes the scaffold away and
//! completes. The scenarios are those of the swarm's test
//! (`tests/scenarios`), where a plan without scaffolds ends short.

use std::path::Path;
use trellis_core::{Action, Region, Scenario};
use trellis_planner::replan::{execute, ExecParams};
use trellis_planner::SearchParams;

fn scenario(name: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../tests/scenarios/{name}.toml"));
    Scenario::load(&p).unwrap()
}

#[test]
fn with_robot_0_failed_out_of_reach_the_replan_builds_a_scaffold_and_completes() {
    for name in ["failed-on-the-tip-of-a-row", "failed-in-a-pocket", "failed-carrier-out-of-reach"] {
        let s = scenario(name);
        let params = ExecParams {
            search: SearchParams::default(),
            failures: Default::default(),
            kills: vec![(0, 1)],
            seed: 0,
            window: None,
            max_steps: 1_000,
        };
        let exec = execute(&s, &params, &mut |_| {}).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(exec.summary.complete, "{name}: {:?}", exec.stopped);
        let mut cfg = s.configuration();
        let mut up = Vec::new();
        for r in &exec.records {
            cfg = trellis_core::next_configuration(&cfg, &s.rules(), &r.actions, &r.events).unwrap().0;
            if cfg.lattice.iter().any(|c| s.region(c) == Region::Void) {
                up.push(r.t);
            }
        }
        assert!(cfg.is_complete(&s.target), "{name}: the trace replays to the target");
        let dealt = exec
            .records
            .iter()
            .find(|r| r.actions.iter().any(|a| matches!(a.action, Action::Take(0) | Action::Clear(0))))
            .map(|r| r.t)
            .unwrap_or_else(|| panic!("{name}: robot 0 is dealt with"));
        assert!(up.contains(&(dealt - 1)), "{name}: dealt with at {dealt}, a scaffold up at {up:?}");
    }
}
