//! Failed robots no live robot can stand beside: the swarm puts up a
//! temporary voxel (a scaffold) that gives it a foothold, deals with the
//! failed robot, takes the scaffold away and completes. Each scenario of
//! `tests/scenarios` is built so that without scaffolds the run stalls
//! (the work the failed robot keeps waits for good).

use std::path::Path;
use trellis_compiler::{compile, Ordering};
use trellis_core::Information;
use trellis_core::{Action, Region, Scenario};
use trellis_lattice_server::SimParams;
use trellis_simulator::simulate;

fn scenario(name: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../tests/scenarios/{name}.toml"));
    Scenario::load(&p).unwrap()
}

/// Runs `name` with robot 0 failing at step 1, checking that the run
/// completes and replays; returns the steps after which a voxel stood in a
/// cell of neither shape (the scaffold's life) and the step robot 0 was
/// dealt with (its voxel taken, or it cleared).
fn run_with_robot_0_failed(name: &str, information: Information) -> (Vec<u64>, u64) {
    let s = scenario(name);
    let map = compile(&s, Ordering::Auto);
    let p = SimParams { kills: vec![(0, 1)], information, stall_steps: 300, ..Default::default() };
    let out = simulate(&s, &map, &p, &mut |_| {});
    assert!(out.summary.complete, "{name} ({information:?}): {:?}", out.stopped);
    assert_eq!(out.failed, 1, "{name}");
    let mut cfg = s.configuration();
    let mut temporary = Vec::new();
    for r in &out.records {
        cfg = trellis_core::next_configuration(&cfg, &s.rules(), &r.actions, &r.events).unwrap().0;
        if cfg.lattice.iter().any(|c| s.region(c) == Region::Void) {
            temporary.push(r.t);
        }
    }
    assert!(cfg.is_complete(&s.target), "{name}: the trace replays to the target");
    // One voxel more went up than the target has cells to fill: the scaffold.
    let to_fill = s.target.iter().filter(|&c| !s.initial.contains(c)).count() as u64;
    assert!(out.summary.attaches > to_fill, "{name}: {} attaches for {to_fill} cells", out.summary.attaches);
    let dealt = out
        .records
        .iter()
        .find(|r| r.actions.iter().any(|a| matches!(a.action, Action::Take(0) | Action::Clear(0))))
        .map(|r| r.t)
        .expect("robot 0 is dealt with");
    (temporary, dealt)
}

#[test]
fn a_failed_robot_on_the_tip_of_a_row_is_reached_from_a_scaffold_taken_away_after() {
    scaffold_comes_first("failed-on-the-tip-of-a-row");
}

#[test]
fn a_failed_robot_with_its_body_in_a_pocket_is_reached_from_a_scaffold_taken_away_after() {
    scaffold_comes_first("failed-in-a-pocket");
}

#[test]
fn a_failed_carrier_no_robot_can_stand_beside_gives_up_its_voxel_from_a_scaffold() {
    scaffold_comes_first("failed-carrier-out-of-reach");
}

/// In every information mode, the scaffold is up when robot 0 is dealt
/// with, and gone by the end.
fn scaffold_comes_first(name: &str) {
    for information in [Information::Gossip, Information::Local, Information::Oracle] {
        let (up, dealt) = run_with_robot_0_failed(name, information);
        assert!(up.contains(&(dealt - 1)), "{name} ({information:?}): dealt with at {dealt}, scaffold up at {up:?}");
    }
}

#[test]
fn without_the_failure_no_scaffold_goes_up() {
    for name in ["failed-on-the-tip-of-a-row", "failed-in-a-pocket", "failed-carrier-out-of-reach"] {
        let s = scenario(name);
        let map = compile(&s, Ordering::Auto);
        let out = simulate(&s, &map, &SimParams::default(), &mut |_| {});
        assert!(out.summary.complete, "{name}: {:?}", out.stopped);
        let to_fill = s.target.iter().filter(|&c| !s.initial.contains(c)).count() as u64;
        assert_eq!(out.summary.attaches, to_fill, "{name}: one attach per cell to fill");
    }
}

#[test]
fn with_four_in_ten_of_32_robots_killed_every_run_completes() {
    // A small sweep that CI runs (the full one, ten seeds of every
    // scenario whose robots move in three dimensions, is in the note of
    // the change and docs/results/campaign.md for processes).
    use rand::{Rng, SeedableRng};
    for name in ["test5-sand-timer-4robots-3dof.toml", "test7-cube-5robots.toml"] {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios").join(name);
        for seed in 0..2 {
            let s = Scenario::load(&p).unwrap().with_random_robots(32, seed).unwrap();
            let map = compile(&s, Ordering::Auto);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let mut ids: Vec<u32> = (0..32).collect();
            let mut kills = Vec::new();
            for _ in 0..13 {
                let id = ids.swap_remove(rng.gen_range(0..ids.len()));
                kills.push((id, rng.gen_range(10..150)));
            }
            let p = SimParams { seed, kills, stall_steps: 500, ..Default::default() };
            let out = simulate(&s, &map, &p, &mut |_| {});
            assert!(out.summary.complete, "{name} seed {seed}: {:?}", out.stopped);
        }
    }
}

#[test]
fn a_failed_robot_sealed_in_by_voxels_of_both_shapes_ends_the_run_at_once() {
    let s = scenario("failed-sealed-in");
    let map = compile(&s, Ordering::Auto);
    let p = SimParams { kills: vec![(0, 1)], stall_steps: 300, ..Default::default() };
    let out = simulate(&s, &map, &p, &mut |_| {});
    let why = out.stopped.expect("the run stops");
    assert!(why.contains("robot 0 failed at [1, 1, 1] and is in a cell still to fill, enclosed"), "{why}");
    assert_eq!(out.summary.makespan, 1, "at the step of the failure, not after the stall limit: {why}");
}
