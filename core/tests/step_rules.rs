//! One legal and one illegal step for every rule of docs/model.md's time step.

use trellis_core::{
    next_configuration, Action, Bounds, Cell, Configuration, Dir, Event, Lattice, Plane, Pose, Robot, RobotAction,
    Rules, StepError, Stepper,
};

use Action::*;
use Dir::*;

fn c(x: i32, y: i32, z: i32) -> Cell {
    Cell::new(x, y, z)
}

/// A 5 x 5 slab at z = 0 (x, y in 0..=4), minus `holes`, plus `extra`.
fn slab(holes: &[Cell], extra: &[Cell]) -> Lattice {
    let b = Bounds::new(c(-3, -3, -3), c(7, 7, 3));
    let mut l = Lattice::from_cells(b, Bounds::new(c(0, 0, 0), c(4, 4, 0)).cells()).unwrap();
    for h in holes {
        l.remove(*h);
    }
    for e in extra {
        l.insert(*e);
    }
    l
}

fn robot(id: u32, foot: Cell, n: Dir, carrying: bool) -> Robot {
    Robot::new(id, Pose::new(foot, n), carrying)
}

fn step(
    cfg: &Configuration,
    rules: Rules,
    acts: &[(u32, Action)],
    events: &[Event],
) -> Result<Configuration, StepError> {
    let acts: Vec<RobotAction> = acts.iter().map(|&(r, a)| RobotAction::new(r, a)).collect();
    next_configuration(cfg, &rules, &acts, events).map(|(c, _)| c)
}

fn free() -> Rules {
    Rules::default()
}

#[track_caller]
fn rejected(r: Result<Configuration, StepError>, rule: u8, robots: &[u32]) {
    match r {
        Err(StepError::Rule { rule: got, robots: who, detail }) => {
            assert_eq!(got, rule, "wrong rule: {detail}");
            assert_eq!(who, robots, "wrong robots: {detail}");
        }
        other => panic!("expected rule {rule}, got {other:?}"),
    }
}

fn pose(cfg: &Configuration, id: u32) -> Pose {
    cfg.robot(id).unwrap().pose
}

// Rule 1: preconditions, including the three move cases.
#[test]
fn rule1_move_flat_concave_convex() {
    let cfg = Configuration::new(
        slab(&[], &[c(2, 3, 1)]),
        vec![robot(0, c(1, 1, 0), PosZ, false), robot(1, c(1, 3, 0), PosZ, false), robot(2, c(4, 1, 0), PosZ, false)],
    );
    let next = step(&cfg, free(), &[(0, Move(PosX)), (1, Move(PosX)), (2, Move(PosX))], &[]).unwrap();
    assert_eq!(pose(&next, 0), Pose::new(c(2, 1, 0), PosZ), "flat");
    assert_eq!(pose(&next, 1), Pose::new(c(2, 3, 1), NegX), "concave: climbs the wall, body stays");
    assert_eq!(next.robot(1).unwrap().body(), c(1, 3, 1));
    assert_eq!(pose(&next, 2), Pose::new(c(4, 1, 0), PosX), "convex: wraps the edge");
}

#[test]
fn rule1_move_along_the_normal_is_refused() {
    let cfg = Configuration::new(slab(&[], &[]), vec![robot(0, c(1, 1, 0), PosZ, false)]);
    rejected(step(&cfg, free(), &[(0, Move(NegZ))], &[]), 1, &[0]);
}

#[test]
fn rule1_detach_and_attach_preconditions() {
    let cfg = Configuration::new(slab(&[], &[]), vec![robot(0, c(1, 1, 0), PosZ, false)]);
    let next = step(&cfg, free(), &[(0, Detach(PosX))], &[]).unwrap();
    assert!(!next.lattice.contains(c(2, 1, 0)));
    assert!(next.robot(0).unwrap().carrying);
    // Attaching it back is legal; attaching again is not (nothing carried, cell full).
    let back = step(&next, free(), &[(0, Attach(PosX))], &[]).unwrap();
    assert_eq!(back, cfg);
    rejected(step(&back, free(), &[(0, Attach(PosX))], &[]), 1, &[0]);
    // A detach while carrying, and of a voxel whose lifting cell is covered.
    rejected(step(&next, free(), &[(0, Detach(PosY))], &[]), 1, &[0]);
    let covered = Configuration::new(slab(&[], &[c(2, 1, 1)]), vec![robot(0, c(1, 1, 0), PosZ, false)]);
    rejected(step(&covered, free(), &[(0, Detach(PosX))], &[]), 1, &[0]);
}

#[test]
fn rule1_handoff_needs_both_halves() {
    let cfg =
        Configuration::new(slab(&[], &[]), vec![robot(0, c(1, 1, 0), PosZ, true), robot(1, c(2, 1, 0), PosZ, false)]);
    let next = step(&cfg, free(), &[(0, Give(1)), (1, Take(0))], &[]).unwrap();
    assert!(!next.robot(0).unwrap().carrying && next.robot(1).unwrap().carrying);
    rejected(step(&cfg, free(), &[(0, Give(1))], &[]), 1, &[0, 1]);
    // Not adjacent.
    let far =
        Configuration::new(slab(&[], &[]), vec![robot(0, c(1, 1, 0), PosZ, true), robot(1, c(3, 1, 0), PosZ, false)]);
    rejected(step(&far, free(), &[(0, Give(1)), (1, Take(0))], &[]), 1, &[0, 1]);
}

// Rule 2: distinct body cells at the end; following is fine.
#[test]
fn rule2_two_robots_into_one_cell() {
    let cfg =
        Configuration::new(slab(&[], &[]), vec![robot(0, c(1, 1, 0), PosZ, false), robot(1, c(3, 1, 0), PosZ, false)]);
    rejected(step(&cfg, free(), &[(0, Move(PosX)), (1, Move(NegX))], &[]), 2, &[0, 1]);
    let next = step(&cfg, free(), &[(0, Move(PosX)), (1, Move(PosX))], &[]).unwrap();
    assert_eq!(next.robot(0).unwrap().body(), c(2, 1, 1));
}

// Rule 3: no swaps; following into a cell being left is allowed.
#[test]
fn rule3_swap_refused_following_allowed() {
    let cfg =
        Configuration::new(slab(&[], &[]), vec![robot(0, c(1, 1, 0), PosZ, false), robot(1, c(2, 1, 0), PosZ, false)]);
    rejected(step(&cfg, free(), &[(0, Move(PosX)), (1, Move(NegX))], &[]), 3, &[0, 1]);
    let next = step(&cfg, free(), &[(0, Move(PosX)), (1, Move(PosX))], &[]).unwrap();
    assert_eq!(next.robot(0).unwrap().body(), c(2, 1, 1));
    assert_eq!(next.robot(1).unwrap().body(), c(3, 1, 1));
}

// Rule 4: one detach per voxel, one attach per cell.
#[test]
fn rule4_double_detach_and_double_attach() {
    let cfg =
        Configuration::new(slab(&[], &[]), vec![robot(0, c(1, 1, 0), PosZ, false), robot(1, c(3, 1, 0), PosZ, false)]);
    rejected(step(&cfg, free(), &[(0, Detach(PosX)), (1, Detach(NegX))], &[]), 4, &[0, 1]);
    let holed = Configuration::new(
        slab(&[c(2, 1, 0), c(2, 3, 0)], &[]),
        vec![robot(0, c(1, 1, 0), PosZ, true), robot(1, c(3, 1, 0), PosZ, true)],
    );
    rejected(step(&holed, free(), &[(0, Attach(PosX)), (1, Attach(NegX))], &[]), 4, &[0, 1]);
    // Two different voxels at once are fine.
    step(&cfg, free(), &[(0, Detach(NegX)), (1, Detach(PosX))], &[]).unwrap();
}

// Rule 5: an attached cell is nobody's body cell (in S or in E).
#[test]
fn rule5_attach_into_a_body_cell() {
    let holed = slab(&[c(2, 1, 0)], &[]);
    let cfg =
        Configuration::new(holed.clone(), vec![robot(0, c(1, 1, 0), PosZ, true), robot(1, c(2, 0, 0), PosY, false)]);
    rejected(step(&cfg, free(), &[(0, Attach(PosX))], &[]), 5, &[0, 1]);
    // Leaving the cell in the same step does not help: it is a body cell in S.
    rejected(step(&cfg, free(), &[(0, Attach(PosX)), (1, Move(NegX))], &[]), 5, &[0, 1]);
    let alone = Configuration::new(holed, vec![robot(0, c(1, 1, 0), PosZ, true)]);
    step(&alone, free(), &[(0, Attach(PosX))], &[]).unwrap();
}

// Rule 6: a detached voxel is nobody's foot (in S or in E).
#[test]
fn rule6_detach_under_a_robot() {
    let cfg =
        Configuration::new(slab(&[], &[]), vec![robot(0, c(1, 1, 0), PosZ, false), robot(1, c(2, 1, 0), NegZ, false)]);
    rejected(step(&cfg, free(), &[(0, Detach(PosX))], &[]), 6, &[0, 1]);
    // A robot stepping onto the voxel being removed.
    let cfg2 =
        Configuration::new(slab(&[], &[]), vec![robot(0, c(1, 1, 0), PosZ, false), robot(1, c(3, 1, 0), NegZ, false)]);
    rejected(step(&cfg2, free(), &[(0, Detach(PosX)), (1, Move(NegX))], &[]), 6, &[0, 1]);
    let cfg3 =
        Configuration::new(slab(&[], &[]), vec![robot(0, c(1, 1, 0), PosZ, false), robot(1, c(3, 3, 0), NegZ, false)]);
    step(&cfg3, free(), &[(0, Detach(PosX))], &[]).unwrap();
}

// Rule 7: every pose valid after the step. Rules 1, 5 and 6 already imply it
// for a valid start, so the illegal case starts from an invalid pose built by hand.
#[test]
fn rule7_poses_must_be_valid_after_the_step() {
    let bad = Configuration::new(slab(&[], &[c(1, 1, 1)]), vec![robot(0, c(1, 1, 0), PosZ, false)]);
    rejected(step(&bad, free(), &[], &[]), 7, &[0]);
    let good = Configuration::new(slab(&[], &[]), vec![robot(0, c(1, 1, 0), PosZ, false)]);
    step(&good, free(), &[], &[]).unwrap();
}

// Rule 8: the structure stays connected.
#[test]
fn rule8_detach_that_splits_the_structure() {
    let b = Bounds::new(c(-3, -3, -3), c(7, 7, 3));
    let line = Lattice::from_cells(b, (0..5).map(|x| c(x, 0, 0))).unwrap();
    let cfg = Configuration::new(line, vec![robot(0, c(1, 0, 0), PosZ, false), robot(1, c(3, 0, 0), PosZ, false)]);
    rejected(step(&cfg, free(), &[(0, Detach(PosX))], &[]), 8, &[0]);
    let next = step(&cfg, free(), &[(1, Detach(PosX))], &[]).unwrap();
    assert_eq!(next.lattice.len(), 4);
}

// Rule 9: bounds.
#[test]
fn rule9_bounds() {
    let b = Bounds::new(c(0, 0, -1), c(4, 4, 1));
    let l = Lattice::from_cells(b, Bounds::new(c(0, 0, 0), c(4, 4, 0)).cells()).unwrap();
    let cfg = Configuration::new(l, vec![robot(0, c(4, 1, 0), PosZ, false)]);
    rejected(step(&cfg, free(), &[(0, Move(PosX))], &[]), 9, &[0]);
    step(&cfg, free(), &[(0, Move(NegX))], &[]).unwrap();
}

// Rule 10: the plane.
#[test]
fn rule10_plane() {
    let b = Bounds::new(c(-3, -3, -3), c(7, 7, 3));
    let line = Lattice::from_cells(b, (0..5).map(|x| c(x, 0, 0))).unwrap();
    let xy = Rules { plane: Some(Plane::Xy) };
    let cfg = Configuration::new(line, vec![robot(0, c(1, 0, 0), PosY, false)]);
    let next = step(&cfg, xy, &[(0, Move(PosX))], &[]).unwrap();
    assert_eq!(pose(&next, 0), Pose::new(c(2, 0, 0), PosY));
    rejected(step(&cfg, xy, &[(0, Move(PosZ))], &[]), 10, &[0]);
    // The same move is fine with three degrees of freedom.
    step(&cfg, free(), &[(0, Move(PosZ))], &[]).unwrap();
}

// Rule 11: failed robots only wait; their voxel may be taken.
#[test]
fn rule11_failed_robot() {
    let cfg =
        Configuration::new(slab(&[], &[]), vec![robot(0, c(1, 1, 0), PosZ, true), robot(1, c(2, 1, 0), PosZ, false)]);
    let fail0 = [Event::RobotFailed { robot: 0 }];
    rejected(step(&cfg, free(), &[(0, Move(NegX))], &fail0), 11, &[0]);
    let next = step(&cfg, free(), &[(1, Take(0))], &fail0).unwrap();
    assert!(next.robot(0).unwrap().failed);
    assert!(!next.robot(0).unwrap().carrying && next.robot(1).unwrap().carrying);
    // Still failed one step later: it may not act.
    rejected(step(&next, free(), &[(0, Move(NegX))], &[]), 11, &[0]);
}

#[test]
fn connection_failure_voids_attach_and_detach() {
    let cfg = Configuration::new(slab(&[], &[]), vec![robot(0, c(1, 1, 0), PosZ, false)]);
    let mut next = cfg.clone();
    let stats = Stepper::new()
        .apply(&mut next, &free(), &[RobotAction::new(0, Detach(PosX))], &[Event::ConnectionFailed { robot: 0 }])
        .unwrap();
    assert_eq!(next, cfg);
    assert_eq!((stats.detaches, stats.failed_actions), (0, 1));
}

#[test]
fn arbitration_keeps_the_lowest_id_on_a_head_on_conflict() {
    let mut cfg =
        Configuration::new(slab(&[], &[]), vec![robot(0, c(1, 1, 0), PosZ, false), robot(1, c(3, 1, 0), PosZ, false)]);
    let req = [RobotAction::new(1, Move(NegX)), RobotAction::new(0, Move(PosX))];
    let arb = Stepper::new().arbitrate(&mut cfg, &free(), &req, &[]).unwrap();
    assert_eq!(arb.accepted, vec![RobotAction::new(0, Move(PosX))]);
    assert_eq!(arb.rejected.len(), 1);
    assert_eq!((arb.rejected[0].robot, arb.rejected[0].rule), (1, 2));
    assert_eq!(pose(&cfg, 0).foot, c(2, 1, 0));
    assert_eq!(pose(&cfg, 1).foot, c(3, 1, 0));
}

#[test]
fn arbitration_drops_a_give_without_its_take_and_a_split() {
    let b = Bounds::new(c(-3, -3, -3), c(7, 7, 3));
    let line = Lattice::from_cells(b, (0..5).map(|x| c(x, 0, 0))).unwrap();
    let mut cfg = Configuration::new(
        line,
        vec![
            robot(0, c(0, 0, 0), PosZ, true),
            robot(1, c(1, 0, 0), PosZ, false),
            robot(2, c(3, 0, 0), NegZ, false),
            robot(3, c(0, 0, 0), NegZ, false),
        ],
    );
    let req = [
        RobotAction::new(0, Give(1)),
        RobotAction::new(1, Move(PosY)),
        RobotAction::new(2, Detach(NegX)),
        RobotAction::new(9, Move(PosX)),
    ];
    let before = cfg.clone();
    let arb = Stepper::new().arbitrate(&mut cfg, &free(), &req, &[]).unwrap();
    let rules: Vec<(u32, u8)> = arb.rejected.iter().map(|r| (r.robot, r.rule)).collect();
    assert!(rules.contains(&(9, 1)), "unknown robot dropped: {rules:?}");
    assert!(rules.contains(&(0, 1)), "give without take dropped: {rules:?}");
    assert!(rules.contains(&(2, 8)), "splitting detach dropped: {rules:?}");
    assert_eq!(arb.accepted, vec![RobotAction::new(1, Move(PosY))]);
    assert_eq!(cfg.lattice, before.lattice);
    assert_eq!(pose(&cfg, 1), Pose::new(c(1, 0, 0), PosY));
}
