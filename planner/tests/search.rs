//! The planner against brute force, and its heuristic and hash invariants.

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rustc_hash::FxHashSet;
use std::collections::VecDeque;
use std::path::Path;
use trellis_core::{Cell, Configuration, Dir, RobotAction, Scenario, Stepper};
use trellis_planner::dist_table::DistTable;
use trellis_planner::hash::Zobrist;
use trellis_planner::heuristic::{Heuristic, HeuristicKind};
use trellis_planner::post_processing::compact;
use trellis_planner::reach::Reach;
use trellis_planner::successors::Expander;
use trellis_planner::{search, Mode, Plan, SearchError, SearchParams};

/// Optimal makespan by breadth-first search over joint states (None: too
/// big to tell). It keeps dead ends, so that it also checks that pruning
/// them never cuts a plan.
fn brute_force(s: &Scenario, cap: usize) -> Option<Option<u64>> {
    brute_force_from(s, &s.configuration(), cap)
}

/// [`brute_force`] from `start`.
fn brute_force_from(s: &Scenario, start: &Configuration, cap: usize) -> Option<Option<u64>> {
    let mut exp = Expander::new(s, usize::MAX);
    exp.prune_dead_ends = false;
    let mut seen: FxHashSet<Configuration> = FxHashSet::default();
    let mut q = VecDeque::from([(start.clone(), 0u64)]);
    seen.insert(start.clone());
    let mut out = Vec::new();
    while let Some((c, d)) = q.pop_front() {
        if c.is_complete(&s.target) {
            return Some(Some(d));
        }
        exp.expand(&c, 0, &mut Reach::new(s.rules().plane, 0), &mut |_, _, _| false, &mut out);
        for k in out.drain(..) {
            if seen.insert(k.next.clone()) {
                if seen.len() > cap {
                    return None;
                }
                q.push_back((k.next, d + 1));
            }
        }
    }
    Some(None)
}

/// A tiny scenario: a few voxels in the plane z = 0, one of them moved.
fn tiny(seed: u64) -> Option<Scenario> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = rng.gen_range(3..5);
    let mut cells = vec![Cell::new(0, 0, 0)];
    while cells.len() < n {
        let c = cells[rng.gen_range(0..cells.len())].step(Dir::from_index(rng.gen_range(0..4)));
        if !cells.contains(&c) {
            cells.push(c);
        }
    }
    let mut target = cells.clone();
    let gone = target.remove(rng.gen_range(0..target.len()));
    let add = target[rng.gen_range(0..target.len())].step(Dir::from_index(rng.gen_range(0..4)));
    if target.contains(&add) || add == gone {
        return None;
    }
    target.push(add);
    let fmt = |v: &[Cell]| v.iter().map(|c| format!("[{}, {}, {}]", c.x, c.y, c.z)).collect::<Vec<_>>().join(", ");
    let robots = rng.gen_range(1..3);
    let src = format!(
        "name = \"tiny-{seed}\"\nrobots = {{ count = {robots}, seed = {seed} }}\nbounds = {{ min = [-3, -3, -1], max = [3, 3, 1] }}\n[initial]\ncells = [{}]\n[target]\ncells = [{}]\n",
        fmt(&cells),
        fmt(&target)
    );
    Scenario::from_toml(&src, "tiny").ok()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn exact_astar_matches_brute_force(seed in any::<u64>()) {
        let Some(s) = tiny(seed) else { return Ok(()) };
        let Some(expected) = brute_force(&s, 60_000) else { return Ok(()) };
        let params = SearchParams { mode: Mode::Exact, ..Default::default() };
        match search(&s, &s.configuration(), &params, &mut |_| {}) {
            Ok((plan, stats)) => {
                prop_assert_eq!(Some(plan.steps.len() as u64), expected, "seed {}", seed);
                prop_assert!(stats.proven_optimal);
                prop_assert!(stats.lower_bound <= stats.cost, "the bound is admissible at the start");
            }
            Err(SearchError::Unreachable { .. }) => prop_assert_eq!(expected, None),
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        }
    }

    #[test]
    fn weighted_exact_astar_stays_within_its_factor_of_brute_force(seed in any::<u64>()) {
        let Some(s) = tiny(seed) else { return Ok(()) };
        let Some(Some(optimum)) = brute_force(&s, 60_000) else { return Ok(()) };
        let params = SearchParams { mode: Mode::Exact, suboptimality: 1.5, ..Default::default() };
        match search(&s, &s.configuration(), &params, &mut |_| {}) {
            Ok((plan, stats)) => {
                let cost = plan.steps.len() as u64;
                prop_assert!(cost >= optimum && 2 * cost <= 3 * optimum, "seed {}: {} against {}", seed, cost, optimum);
                prop_assert_eq!(stats.cost, cost);
                prop_assert!(stats.lower_bound <= optimum, "seed {}: bound {} above {}", seed, stats.lower_bound, optimum);
                prop_assert!(2 * cost <= 3 * stats.lower_bound, "the bound is at least the cost / 1.5");
            }
            Err(e) => return Err(TestCaseError::fail(format!("seed {seed}: {e}"))),
        }
    }
}

fn bundled(name: &str) -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios").join(name)).unwrap()
}

/// A plan of the joint bounded search alone (the refinements' searches
/// take seconds in a debug build).
fn bounded_plan(s: &Scenario) -> Vec<Vec<RobotAction>> {
    let params = SearchParams { refine: false, ..Default::default() };
    search(s, &s.configuration(), &params, &mut |_| {}).unwrap().0.steps
}

#[test]
fn matching_heuristic_is_zero_exactly_at_the_goal_and_hash_is_stable_under_replay() {
    let s = bundled("test2-rotation-2robots-3dof.toml");
    let steps = bounded_plan(&s);
    let zob = Zobrist::new(&s.initial);
    let table = DistTable::new(&s, &s.configuration());
    let changeable: Vec<Cell> = table.d_cells.iter().chain(&table.a_cells).copied().collect();
    let mut h =
        Heuristic::new(HeuristicKind::Matching, table, Default::default(), Reach::new(s.rules().plane, 1 << 24));
    let mut cfg = s.configuration();
    let mut lh = zob.lattice_hash(&cfg.lattice, &changeable);
    let mut stepper = Stepper::new();
    let mut hashes = Vec::new();
    for (k, step) in steps.iter().enumerate() {
        assert!(h.eval(&cfg, lh) > 0, "h > 0 before the goal (step {k})");
        stepper.apply(&mut cfg, &s.rules(), step, &[]).unwrap();
        let (removed, added) = stepper.last_changes();
        for c in removed.iter().chain(added) {
            lh ^= zob.cell_key(*c);
        }
        assert_eq!(lh, zob.lattice_hash(&cfg.lattice, &changeable), "incremental = from scratch");
        hashes.push(zob.state_hash(lh, cfg.robots()));
    }
    assert!(cfg.is_complete(&s.target));
    assert_eq!(h.eval(&cfg, lh), 0);
    // Replaying the plan again gives the same hashes.
    let mut again = s.configuration();
    for (step, want) in steps.iter().zip(&hashes) {
        stepper.apply(&mut again, &s.rules(), step, &[]).unwrap();
        assert_eq!(zob.state_hash(zob.lattice_hash(&again.lattice, &changeable), again.robots()), *want);
    }
}

#[test]
fn exact_mode_proves_the_optimum_of_a_small_case() {
    let src = "name = \"shift\"\n[initial]\nbox = { min = [0, 0, 0], max = [3, 0, 0] }\n[target]\nbox = { min = [1, 0, 0], max = [4, 0, 0] }\n[[robots]]\nid = 0\nfoot = [1, 0, 0]\nnormal = \"+z\"\n";
    let s = Scenario::from_toml(src, "shift").unwrap();
    let params = SearchParams { mode: Mode::Exact, ..Default::default() };
    let (plan, stats) = search(&s, &s.configuration(), &params, &mut |_| {}).unwrap();
    // detach -x, move +x, move +x, attach +x.
    assert_eq!(plan.steps.len(), 4);
    assert!(stats.proven_optimal);
    assert_eq!(brute_force(&s, 100_000), Some(Some(4)));
}

#[test]
fn tiny_scenarios_are_mostly_decided() {
    // Guards the brute-force property against passing vacuously.
    let decided = (0..40u64).filter_map(tiny).filter(|s| matches!(brute_force(s, 60_000), Some(Some(_)))).count();
    assert!(decided >= 10, "only {decided} of 40 tiny scenarios were solved by brute force");
}

#[test]
fn compaction_keeps_plans_valid_and_takes_out_the_waits() {
    let s = bundled("test2-rotation-2robots-3dof.toml");
    let plan = bounded_plan(&s);
    let rules = s.rules();
    let mut stepper = Stepper::new();
    // The same plan with every joint step taken one robot at a time, where
    // that is still legal and ends in the same configuration.
    let mut spread: Vec<Vec<RobotAction>> = Vec::new();
    let mut cfg = s.configuration();
    for step in &plan {
        let mut joint = cfg.clone();
        stepper.apply(&mut joint, &rules, step, &[]).unwrap();
        let mut one = cfg.clone();
        let singles = step.iter().all(|ra| stepper.apply(&mut one, &rules, &[*ra], &[]).is_ok()) && one == joint;
        if singles {
            spread.extend(step.iter().map(|ra| vec![*ra]));
        } else {
            spread.push(step.clone());
        }
        cfg = joint;
    }
    assert!(spread.len() > plan.len(), "the test needs a spread-out plan");
    let start = s.configuration();
    let compacted = compact(&s, &start, Plan { steps: spread.clone() }, u64::MAX).steps;
    let mut c = start.clone();
    for step in &compacted {
        stepper.apply(&mut c, &rules, step, &[]).expect("every compacted step is legal");
    }
    assert!(c.is_complete(&s.target), "the compacted plan still reaches the target");
    assert!(compacted.len() < spread.len(), "{} steps, spread {}", compacted.len(), spread.len());
    let count = |p: &[Vec<RobotAction>]| p.iter().map(|s| s.len()).sum::<usize>();
    assert_eq!(count(&compacted), count(&spread), "every action is kept");
    assert!(compacted.len() <= plan.len() + 2, "{} steps, the search's plan {}", compacted.len(), plan.len());
}

#[test]
fn exact_mode_out_of_memory_says_how_far_it_proved() {
    // Test2 is not proven in a small budget, but every f-level exhausted
    // is a bound on every plan: at least the start's, at most the plan's.
    let s = bundled("test2-rotation-2robots-3dof.toml");
    let params = SearchParams { mode: Mode::Exact, memory: 12 << 20, ..Default::default() };
    let start = {
        let table = DistTable::new(&s, &s.configuration());
        let zob = Zobrist::new(&s.initial);
        let changeable: Vec<Cell> = table.d_cells.iter().chain(&table.a_cells).copied().collect();
        let lh = zob.lattice_hash(&s.initial, &changeable);
        let mut h = Heuristic::new(HeuristicKind::LowerBound, table, Default::default(), Reach::new(None, 1 << 20));
        h.eval(&s.configuration(), lh) as u64
    };
    let plan = bounded_plan(&s).len() as u64;
    match search(&s, &s.configuration(), &params, &mut |_| {}) {
        Err(e @ SearchError::Memory { at_least: Some(b), found, .. }) => {
            assert!(b > start && b <= plan, "{b} not within ({start}, {plan}]");
            assert!(e.to_string().contains(&format!("every plan takes at least {b} steps")), "{e}");
            // The weighted searches before A* found a plan, no shorter than the bound.
            let found = found.expect("a plan found on the way");
            assert!(found >= b, "{found} below the bound {b}");
            assert!(e.to_string().contains(&format!("a plan of {found} steps was found")), "{e}");
        }
        other => panic!("expected running out of memory with a bound, got {other:?}"),
    }
}

/// The least number of robot-steps with a live robot standing on a voxel
/// still to remove over every plan of `s`, by Dijkstra over joint states
/// (None: too big to tell, or no plan).
fn least_exposure(s: &Scenario, cap: usize) -> Option<u64> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    use trellis_core::exposure::{exposed, Hazard};
    let mut exp = Expander::new(s, usize::MAX);
    exp.prune_dead_ends = false;
    let mut best: rustc_hash::FxHashMap<Configuration, u64> = Default::default();
    // The heap holds indices into `states`: configurations have no order.
    let mut states = vec![s.configuration()];
    best.insert(states[0].clone(), 0);
    let mut heap = BinaryHeap::from([Reverse((0u64, 0usize))]);
    let mut out = Vec::new();
    while let Some(Reverse((cost, i))) = heap.pop() {
        let c = states[i].clone();
        if best.get(&c).is_some_and(|&b| b < cost) {
            continue;
        }
        if c.is_complete(&s.target) {
            return Some(cost);
        }
        let step = exposed(s, &c).filter(|(_, h)| matches!(h, Hazard::OnVoxelToRemove(_))).count() as u64;
        exp.expand(&c, 0, &mut Reach::new(s.rules().plane, 0), &mut |_, _, _| false, &mut out);
        for k in out.drain(..) {
            let next = cost + step;
            if best.get(&k.next).is_none_or(|&b| next < b) {
                best.insert(k.next.clone(), next);
                if best.len() > cap {
                    return None;
                }
                states.push(k.next);
                heap.push(Reverse((next, states.len() - 1)));
            }
        }
    }
    None
}

#[test]
fn no_plan_spends_fewer_steps_on_voxels_to_remove_than_the_exposure_bound() {
    let row = |len: i32, by: i32, foot: i32, robots: &str| {
        let src = format!(
            "name = \"row\"\nbounds = {{ min = [-1, -1, -1], max = [{}, 1, 1] }}\n\
             [initial]\nbox = {{ min = [0, 0, 0], max = [{}, 0, 0] }}\n\
             [target]\nbox = {{ min = [{by}, 0, 0], max = [{}, 0, 0] }}\n\
             [[robots]]\nid = 0\nfoot = [{foot}, 0, 0]\nnormal = \"+z\"\n{robots}",
            len + by,
            len - 1,
            len - 1 + by
        );
        Scenario::from_toml(&src, "row").unwrap()
    };
    let second = "[[robots]]\nid = 1\nfoot = [0, 0, 0]\nnormal = \"-z\"\n";
    let rectangle = |plane: &str| {
        let src = format!(
            "name = \"rectangle\"\n{plane}bounds = {{ min = [-1, -1, -1], max = [5, 2, 1] }}\n\
             [initial]\nbox = {{ min = [0, 0, 0], max = [2, 1, 0] }}\n\
             [target]\nbox = {{ min = [2, 0, 0], max = [4, 1, 0] }}\n\
             [[robots]]\nid = 0\nfoot = [1, 1, 0]\nnormal = \"+y\"\n"
        );
        Scenario::from_toml(&src, "rectangle").unwrap()
    };
    let mut positive = 0;
    for (s, what) in [
        (row(5, 3, 4, ""), "a row of 5 moved by 3"),
        (row(4, 3, 3, ""), "a row of 4 moved by 3"),
        (row(4, 2, 0, ""), "a row of 4 moved by 2, the robot at the far end"),
        (row(4, 3, 3, second), "a row of 4 moved by 3, two robots"),
        (rectangle("plane = \"xy\"\n"), "a 3 x 2 rectangle moved by 2, in the plane"),
        (rectangle(""), "a 3 x 2 rectangle moved by 2"),
    ] {
        let bound = trellis_core::exposure::bound(&s);
        let least = least_exposure(&s, 400_000).unwrap_or_else(|| panic!("{what}: brute force out of reach"));
        assert!(bound <= least, "{what}: bound {bound} above the least exposure {least}");
        positive += usize::from(bound > 0);
    }
    assert_eq!(positive, 6, "every case has work that must be done standing on voxels to remove");
    for seed in 0..40 {
        let Some(s) = tiny(seed) else { continue };
        if let Some(least) = least_exposure(&s, 60_000) {
            let bound = trellis_core::exposure::bound(&s);
            assert!(bound <= least, "tiny-{seed}: bound {bound} above the least exposure {least}");
        }
    }
}

/// A row of four moved one cell along x, with two robots: robot 0 stands on
/// the voxel to remove (at x = 0), robot 1 on x = `live_at`.
fn row_with_a_blocker(live_at: i32, plane: bool) -> Scenario {
    let src = format!(
        "name = \"blocked-row\"\n{}bounds = {{ min = [-2, -2, -1], max = [6, 2, 2] }}\n\
         [initial]\nbox = {{ min = [0, 0, 0], max = [3, 0, 0] }}\n\
         [target]\nbox = {{ min = [1, 0, 0], max = [4, 0, 0] }}\n\
         [[robots]]\nid = 0\nfoot = [0, 0, 0]\nnormal = \"+y\"\n\
         [[robots]]\nid = 1\nfoot = [{live_at}, 0, 0]\nnormal = \"+y\"\n",
        if plane { "plane = \"xy\"\n" } else { "" }
    );
    Scenario::from_toml(&src, "blocked-row").unwrap()
}

#[test]
fn with_a_failed_robot_on_the_work_the_exact_search_clears_it_and_its_bound_stays_admissible() {
    for (live_at, plane) in [(2, true), (3, true), (2, false), (3, false)] {
        let s = row_with_a_blocker(live_at, plane);
        let mut start = s.configuration();
        start.robots_mut()[0].failed = true;
        let what = format!("robot 1 at {live_at}, plane {plane}");
        let optimum = brute_force_from(&s, &start, 400_000)
            .unwrap_or_else(|| panic!("{what}: brute force out of reach"))
            .unwrap_or_else(|| panic!("{what}: no plan, though robot 0 can be cleared"));
        let params = SearchParams { mode: Mode::Exact, ..Default::default() };
        let (plan, stats) = search(&s, &start, &params, &mut |_| {}).unwrap();
        assert_eq!(plan.steps.len() as u64, optimum, "{what}");
        assert!(stats.proven_optimal, "{what}");
        assert!(stats.lower_bound <= optimum, "{what}: bound {} above the optimum {optimum}", stats.lower_bound);
        // Every state on the optimal plan: the bound never exceeds what is left.
        bound_holds_along(&s, &start, &plan, &what);
        let mut cfg = start.clone();
        let mut stepper = Stepper::new();
        for step in &plan.steps {
            stepper.apply(&mut cfg, &s.rules(), step, &[]).unwrap();
        }
        assert!(cfg.is_complete(&s.target), "{what}");
        let cleared = plan.steps.iter().flatten().any(|a| a.action == trellis_core::Action::Clear(0));
        assert!(cleared && cfg.robot(0).is_none(), "{what}: the failed robot was cleared");
    }
}

/// The bound's check along a plan from `start`: at each state it is at
/// most the steps left.
fn bound_holds_along(s: &Scenario, start: &Configuration, plan: &Plan, what: &str) {
    let table = DistTable::new(s, start);
    let mut lb = Heuristic::new(HeuristicKind::LowerBound, table, Default::default(), Reach::new(s.rules().plane, 0));
    let changeable = trellis_planner::hash::changeable(s, start);
    let zob = Zobrist::new(&start.lattice);
    let mut cfg = start.clone();
    let mut stepper = Stepper::new();
    for (k, step) in plan.steps.iter().enumerate() {
        let left = (plan.steps.len() - k) as i64;
        let lh = zob.lattice_hash(&cfg.lattice, &changeable);
        assert!(lb.lower_bound(&cfg, lh) <= left, "{what}: at step {k} the bound exceeds the {left} steps left");
        stepper.apply(&mut cfg, &s.rules(), step, &[]).unwrap();
    }
    assert!(cfg.is_complete(&s.target), "{what}");
}

#[test]
fn a_failed_robot_on_the_tip_of_a_row_is_cleared_from_a_scaffold_in_an_optimal_plan() {
    // A row x = 0..=3 to become x = 1..=5; robot 0 fails on the tip of the
    // row, x = 0 (to remove), facing -x: no pose has its body beside robot
    // 0's. Robot 1 carries the voxel for x = 5.
    let src = "name = \"tip\"\nbounds = { min = [-2, -2, -1], max = [6, 2, 1] }\n\
               [initial]\nbox = { min = [0, 0, 0], max = [3, 0, 0] }\n\
               [target]\nbox = { min = [1, 0, 0], max = [5, 0, 0] }\n\
               [[robots]]\nid = 0\nfoot = [0, 0, 0]\nnormal = \"-x\"\n\
               [[robots]]\nid = 1\nfoot = [2, 0, 0]\nnormal = \"+z\"\ncarrying = true\n";
    let s = Scenario::from_toml(src, "tip").unwrap();
    let mut start = s.configuration();
    start.robots_mut()[0].failed = true;
    assert!(!trellis_core::foothold::scaffolds_needed(&s, &start).is_empty(), "robot 0 is out of reach");
    let optimum =
        brute_force_from(&s, &start, 2_000_000).expect("brute force in reach").expect("a plan with a scaffold exists");
    let params = SearchParams { mode: Mode::Exact, ..Default::default() };
    let (plan, stats) = search(&s, &start, &params, &mut |_| {}).unwrap();
    assert_eq!(plan.steps.len() as u64, optimum);
    assert!(stats.proven_optimal && stats.lower_bound <= optimum, "bound {} optimum {optimum}", stats.lower_bound);
    bound_holds_along(&s, &start, &plan, "tip");
    let mut cfg = start.clone();
    let mut stepper = Stepper::new();
    let mut scaffold_up = false;
    for step in &plan.steps {
        stepper.apply(&mut cfg, &s.rules(), step, &[]).unwrap();
        scaffold_up |= cfg.lattice.iter().any(|c| !s.initial.contains(c) && !s.target.contains(c));
    }
    assert!(scaffold_up, "the plan stands a voxel in neither shape for a while");
    assert!(plan.steps.iter().flatten().any(|a| a.action == trellis_core::Action::Clear(0)));
}

#[test]
fn with_many_robots_bounded_mode_builds_a_few_legal_joint_steps_instead_of_their_product() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/d-cube-translation.toml");
    // 40 robots at 3 choices each: 3^40 joint steps, which the expansion
    // must not enumerate.
    let s = Scenario::load(&path).unwrap().with_random_robots(40, 1).unwrap();
    let start = s.configuration();
    let mut exp = Expander::new(&s, 3);
    let mut out = Vec::new();
    exp.expand(&start, 0, &mut Reach::new(s.rules().plane, 1 << 24), &mut |_, _, _| false, &mut out);
    assert!(!out.is_empty(), "some joint step is legal");
    assert!(out.len() <= trellis_planner::successors::GREEDY_VARIANTS, "{} successors", out.len());
    for k in &out {
        let acts = acting(&start, &k.actions);
        let mut next = start.clone();
        Stepper::new().apply(&mut next, &s.rules(), &acts, &[]).expect("a legal joint step");
        assert_eq!(next, k.next);
        assert!(acts.len() > 20, "most robots act in a joint step: {}", acts.len());
    }
}

#[test]
fn pibt_builds_one_legal_joint_step_in_which_most_of_40_robots_act() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/d-cube-translation.toml");
    let s = Scenario::load(&path).unwrap().with_random_robots(40, 1).unwrap();
    let start = s.configuration();
    let (mut g, mut reach) = pibt(&s);
    let priority: Vec<usize> = (0..start.robots().len()).collect();
    let k = g.generate(&start, 0, &priority, &[], &mut reach).expect("a joint step");
    let acts = acting(&start, &k.actions);
    let mut next = start.clone();
    Stepper::new().apply(&mut next, &s.rules(), &acts, &[]).expect("a legal joint step");
    assert_eq!(next, k.next);
    assert!(acts.len() > 20, "most robots act: {}", acts.len());
    // A constraint that fixes robot 0 to wait is kept.
    let held = g.generate(&start, 0, &priority, &[(0, trellis_core::Action::Wait)], &mut reach).expect("a joint step");
    assert_eq!(held.actions[0], trellis_core::Action::Wait);
}

/// PIBT's generator over `s`, following the compiler's order, and a field cache for it.
fn pibt(s: &Scenario) -> (trellis_planner::pibt::Generator<'_>, Reach) {
    let order = trellis_planner::order::Order::new(s);
    let g = trellis_planner::pibt::Generator::new(Expander::new(s, usize::MAX), order);
    (g, Reach::new(s.rules().plane, 1 << 24))
}

/// The actions of a successor's joint step (one per robot of `start`), waits left out.
fn acting(start: &Configuration, actions: &[trellis_core::Action]) -> Vec<RobotAction> {
    let robots = start.robots().iter().zip(actions).filter(|(_, a)| **a != trellis_core::Action::Wait);
    robots.map(|(r, a)| RobotAction::new(r.id, *a)).collect()
}

#[test]
fn lacam_plans_shape_d_with_24_robots_to_the_target_in_legal_steps() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/d-cube-translation.toml");
    let s = Scenario::load(&path).unwrap().with_random_robots(24, 0).unwrap();
    let start = s.configuration();
    // One run (window 1, one empty robot queueing a voxel), within a
    // budget far above the few hundred visits a plan takes.
    let params = SearchParams { expansions: Some(20_000), ..Default::default() };
    let (plan, stats) = trellis_planner::lacam::search(
        &s,
        &start,
        &params,
        trellis_planner::lacam::Tuning { window: 1, queue: 1, salt: 0 },
        &mut |_| {},
    );
    assert_eq!(stats.stopped, None, "LaCAM planned");
    let mut cfg = start.clone();
    let mut stepper = Stepper::new();
    for (t, step) in plan.steps.iter().enumerate() {
        stepper.apply(&mut cfg, &s.rules(), step, &[]).unwrap_or_else(|e| panic!("step {t}: {e}"));
    }
    assert!(cfg.is_complete(&s.target), "the plan reaches the target");
    // PIBT moves the robots together: far fewer steps than one robot at a
    // time would take (each of the 144 voxels costs a detach and an attach).
    assert!(plan.steps.len() < 2 * 144, "{} steps", plan.steps.len());
}

#[test]
fn pibt_hands_a_voxel_over_where_the_carry_is_longer_than_the_step() {
    // A U of voxels: the carrier on top of its one end, an empty robot on
    // the side of the other end's top voxel, their bodies side by side
    // across the gap; the cell to fill is above the empty robot, several
    // moves away for the carrier (around the U), none for the robot beside it.
    let src = r#"
        name = "handoff"
        [initial]
        cells = [[0, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0], [2, 0, 0], [2, 0, 1]]
        [target]
        cells = [[0, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0], [2, 0, 0], [2, 0, 1], [2, 0, 2]]
        [[robots]]
        id = 0
        foot = [0, 0, 0]
        normal = "+z"
        carrying = true
        [[robots]]
        id = 1
        foot = [2, 0, 1]
        normal = "-x"
    "#;
    let s = Scenario::from_toml(src, "handoff").unwrap();
    let start = s.configuration();
    let (mut g, mut reach) = pibt(&s);
    let k = g.generate(&start, 0, &[0, 1], &[], &mut reach).expect("a joint step");
    use trellis_core::Action::{Give, Take};
    assert_eq!(k.actions.as_slice(), &[Give(1), Take(0)], "the carrier hands its voxel over");
    let mut next = start.clone();
    Stepper::new().apply(&mut next, &s.rules(), &acting(&start, &k.actions), &[]).expect("a legal step");
    assert!(next.robot(1).unwrap().carrying && !next.robot(0).unwrap().carrying);
    // And LaCAM's plan is that handoff and the attach.
    let params = SearchParams { expansions: Some(1_000), ..Default::default() };
    let tuning = trellis_planner::lacam::Tuning { window: 1, queue: 1, salt: 0 };
    let (plan, stats) = trellis_planner::lacam::search(&s, &start, &params, tuning, &mut |_| {});
    assert_eq!(stats.stopped, None);
    assert_eq!(plan.steps.len(), 2, "{:?}", plan.steps);
}
