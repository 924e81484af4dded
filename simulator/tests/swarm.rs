//! The swarm in one process: determinism, the handoff, right-of-pass, the
//! compiler's potential against brute force, a detach of a high rank, and
//! the robots around work: taken work, and a voxel a robot stands on.

use std::path::Path;
use trellis_compiler::potential::potential;
use trellis_compiler::{compile, Ordering};
use trellis_core::{Action, Cell, Dir, Lattice, Pose, Robot, Scenario};
use trellis_lattice_server::SimParams;
use trellis_robot_agent::{policy, Proposal};
use trellis_simulator::simulate;
use trellis_wire::{Guidance, View, ViewMsg};

fn bundled(name: &str) -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios").join(name)).unwrap()
}

#[test]
fn same_seed_same_trace_and_it_completes() {
    let s = bundled("test4-translation-4robots-3dof.toml");
    let map = compile(&s, Ordering::Auto);
    let p = SimParams { seed: 3, ..Default::default() };
    let a = simulate(&s, &map, &p, &mut |_| {});
    let b = simulate(&s, &map, &p, &mut |_| {});
    assert_eq!(a.records, b.records);
    assert!(a.summary.complete, "{:?}", a.stopped);
    let c = simulate(&s, &map, &SimParams { seed: 4, ..Default::default() }, &mut |_| {});
    assert_ne!(a.records, c.records, "the seed matters");
}

#[test]
fn a_carrier_and_an_empty_robot_meeting_in_a_corridor_hand_over() {
    // A line along x; robots restricted to the xz plane walk its top like a
    // corridor. Robot 0 carries toward the assembly end (+x), robot 1 walks
    // empty toward the disassembly end (-x): they meet head-on.
    let src = r#"
        name = "corridor"
        plane = "xz"
        [initial]
        box = { min = [0, 0, 0], max = [9, 0, 0] }
        [target]
        box = { min = [1, 0, 0], max = [11, 0, 0] }
        [[robots]]
        id = 0
        foot = [3, 0, 0]
        normal = "+z"
        carrying = true
        [[robots]]
        id = 1
        foot = [6, 0, 0]
        normal = "+z"
    "#;
    let s = Scenario::from_toml(src, "corridor").unwrap();
    let map = compile(&s, Ordering::Auto);
    let out = simulate(&s, &map, &SimParams::default(), &mut |_| {});
    let pair = out.records.iter().find(|r| {
        r.actions.iter().any(|a| a.action == Action::Give(1)) && r.actions.iter().any(|a| a.action == Action::Take(0))
    });
    assert!(pair.is_some(), "a give/take pair in the trace");
    assert!(out.summary.handoffs >= 1);
}

/// The oracle's guidance in a message (the authority is the oracle unless told).
fn oracle(m: &ViewMsg) -> &Guidance {
    m.oracle.as_ref().expect("the authority is the oracle")
}

/// The policy's proposal from a message, under the oracle's guidance.
fn propose_msg(
    m: &ViewMsg,
    map: &trellis_compiler::GradientMap,
    mem: &trellis_robot_agent::Memory,
    rng: &mut rand_chacha::ChaCha8Rng,
) -> Proposal {
    policy::propose(&m.view, oracle(m), map, mem, rng)
}

fn robot(id: u32, foot: Cell, n: Dir) -> Robot {
    Robot::new(id, Pose::new(foot, n), false)
}

#[test]
fn right_of_pass_lets_the_lower_id_go_first_on_a_head_on_conflict() {
    // Two robots on a line both want the cell between them.
    let cells: Vec<Cell> = (0..5).map(|x| Cell::new(x, 0, 0)).collect();
    let r0 = robot(0, Cell::new(1, 0, 0), Dir::PosZ);
    let r1 = robot(1, Cell::new(3, 0, 0), Dir::PosZ);
    let view = |me: Robot, other: Robot| View { t: 1, me, radius: 2, cells: cells.clone(), robots: vec![other] };
    let p0 = Proposal { ranked: vec![Action::Move(Dir::PosX), Action::Wait] };
    let p1 = Proposal { ranked: vec![Action::Move(Dir::NegX), Action::Move(Dir::PosY), Action::Wait] };
    let intents = [(0, p0.first()), (1, p1.first())];
    assert_eq!(policy::resolve(&view(r0, r1), &p0, &intents), Action::Move(Dir::PosX), "lower id keeps");
    assert_eq!(
        policy::resolve(&view(r1, r0), &p1, &intents),
        Action::Move(Dir::PosY),
        "higher id takes its next choice"
    );
}

#[test]
fn potential_matches_a_brute_force_sum() {
    // An L of voxels, charges at both ends; Φ from all-pairs face distances.
    let b = trellis_core::Bounds::new(Cell::new(-3, -3, -3), Cell::new(6, 6, 3));
    let cells = [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0], [3, 1, 0], [3, 2, 0]];
    let walk = Lattice::from_cells(b, cells.iter().map(|&c| Cell::from(c))).unwrap();
    let charges = [(Cell::new(0, 0, 0), -1.0f32), (Cell::new(3, 2, 0), 1.0)];
    let fast = potential(&walk, &charges, |_| true, u16::MAX - 1);
    // Brute force: Floyd-Warshall over the faces and their moves.
    let faces: Vec<Pose> =
        walk.iter().flat_map(|c| Dir::ALL.map(|n| Pose::new(c, n))).filter(|p| p.is_valid_in(&walk)).collect();
    let idx = |p: Pose| faces.iter().position(|&q| q == p);
    let n = faces.len();
    let inf = u32::MAX / 4;
    let mut d = vec![vec![inf; n]; n];
    for (i, p) in faces.iter().enumerate() {
        d[i][i] = 0;
        for t in p.normal.tangents() {
            if let Some(j) = idx(p.moved(t, &walk).0) {
                d[i][j] = d[i][j].min(1);
            }
        }
    }
    for k in 0..n {
        for i in 0..n {
            for j in 0..n {
                if d[i][k] + d[k][j] < d[i][j] {
                    d[i][j] = d[i][k] + d[k][j];
                }
            }
        }
    }
    for (j, p) in faces.iter().enumerate() {
        let mut want = 0.0f32;
        for &(c, sign) in &charges {
            let best = faces.iter().enumerate().filter(|(_, q)| q.foot == c).map(|(i, _)| d[i][j]).min().unwrap();
            if best < inf {
                want += sign / (best + 1) as f32;
            }
        }
        let got = fast[walk.index(p.foot).unwrap() * 6 + p.normal.index()];
        assert!((got - want).abs() < 1e-5, "face {:?}: {got} vs {want}", p);
    }
}

#[test]
fn a_robot_next_to_a_removable_voxel_detaches_it_whatever_its_rank() {
    // Three voxels in a row, the last to go; the robot stands on the middle
    // one. With the order's ranks moved past 1,000 (as on any structure of
    // that many voxels) the detach must still come before walking: the
    // ranking once keyed it -1000 + rank, and robots walked past.
    let src = "name = \"row\"\n[initial]\ncells = [[0, 0, 0], [1, 0, 0], [2, 0, 0]]\n\
               [target]\ncells = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\n\
               [[robots]]\nid = 0\nfoot = [1, 0, 0]\nnormal = \"+z\"\n";
    let s = Scenario::from_toml(src, "row").unwrap();
    let mut map = compile(&s, Ordering::Auto);
    for k in map.remove_rank.iter_mut().chain(map.add_rank.iter_mut()) {
        if *k != trellis_compiler::map::NO_RANK {
            *k += 5000;
        }
    }
    let mut auth = trellis_lattice_server::Authority::new(s.clone(), &map, Default::default(), 0, 2);
    let views = auth.views();
    assert_eq!(oracle(&views[0]).front.remove, 5000, "the front follows the map's ranks");
    let mem = trellis_robot_agent::Memory::default();
    let p = propose_msg(&views[0], &map, &mem, &mut trellis_robot_agent::robot_rng(0, 0));
    assert_eq!(p.first(), Action::Detach(Dir::PosX), "{:?}", p.ranked);
}

/// A 7 x 3 plate whose voxel at the +x edge's middle, [6, 1, 0], is to go
/// (to [0, 3, 0]); robot 0 stands next to it, robot 1 at `foot`, `normal`;
/// the map and the first step's views.
fn plate_with_robot_1_at(foot: &str, normal: &str) -> (Scenario, trellis_compiler::GradientMap, Vec<ViewMsg>) {
    let plate: Vec<String> = (0..7).flat_map(|x| (0..3).map(move |y| format!("[{x}, {y}, 0]"))).collect();
    let target: Vec<&String> = plate.iter().filter(|c| c.as_str() != "[6, 1, 0]").collect();
    let src = format!(
        "name = \"plate\"\n[initial]\ncells = [{}]\n[target]\ncells = [{}, [0, 3, 0]]\n\
         [[robots]]\nid = 0\nfoot = [5, 1, 0]\nnormal = \"+z\"\n\
         [[robots]]\nid = 1\nfoot = {foot}\nnormal = \"{normal}\"\n",
        plate.join(", "),
        target.iter().map(|c| c.as_str()).collect::<Vec<_>>().join(", ")
    );
    let s = Scenario::from_toml(&src, "plate").unwrap();
    let map = compile(&s, Ordering::Auto);
    let mut auth = trellis_lattice_server::Authority::new(s.clone(), &map, Default::default(), 0, 2);
    let views = auth.views();
    (s, map, views)
}

#[test]
fn a_robot_without_work_of_its_own_keeps_off_work_another_has_taken() {
    // A 7 x 3 plate, the voxel at its +x edge's middle to go. Robot 0 stands
    // next to it; robot 1, three cells from it, sees it and has nothing else
    // to do: the live guide leads it in, but the voxel is robot 0's, and on
    // the 100,000-voxel box robots led in so boxed in the last voxel.
    let (s, map, views) = plate_with_robot_1_at("[4, 0, 0]", "+z");
    let propose = |i: usize| {
        let mem = trellis_robot_agent::Memory::default();
        propose_msg(&views[i], &map, &mem, &mut trellis_robot_agent::robot_rng(0, i as u32))
    };
    assert_eq!(propose(0).first(), Action::Detach(Dir::PosX));
    let voxel = Cell::new(6, 1, 0);
    let (here, guide_here) = (views[1].view.me.pose, oracle(&views[1]).guide[0].1);
    assert!(oracle(&views[1]).guide.iter().any(|g| g.1 < guide_here), "the guide leads robot 1 in");
    let first = propose(1).first();
    let end = match first {
        Action::Move(d) => here.moved(d, &s.initial).0,
        _ => here,
    };
    assert!(
        (end.foot - voxel).manhattan() >= (here.foot - voxel).manhattan(),
        "robot 1 went for the taken voxel: {first:?}"
    );
}

#[test]
fn the_robot_beside_a_voxel_another_stands_on_does_not_flip_and_the_other_gets_off() {
    // The plate again; robot 0 beside the voxel to go, robot 1
    // standing on its far face (docs/model.md rule 6: it cannot be lifted
    // then). On the 100,000-voxel box such robots stood on the last voxels
    // for thousands of steps, each counting itself the nearest, while the
    // one beside gave up, flipped its charge and walked off.
    let (s, map, views) = plate_with_robot_1_at("[6, 1, 0]", "+x");
    let voxel = Cell::new(6, 1, 0);
    let end = |i: usize, p: &Proposal| match p.first() {
        Action::Move(d) => views[i].view.me.pose.moved(d, &s.initial).0,
        _ => views[i].view.me.pose,
    };
    // Robot 0 has been stuck long enough to flip its charge, which would
    // take it away up the field; held up by robot 1 at its goal, it does
    // as it would unflipped and stays within a move of acting on it.
    let fresh = trellis_robot_agent::Memory::default();
    let flipped = trellis_robot_agent::Memory { flipped: 3, ..Default::default() };
    let rng = || trellis_robot_agent::robot_rng(0, 0);
    let p0 = propose_msg(&views[0], &map, &flipped, &mut rng());
    assert!(!p0.ranked.iter().any(|a| matches!(a, Action::Detach(_))), "rule 6: {:?}", p0.ranked);
    assert_eq!(p0, propose_msg(&views[0], &map, &fresh, &mut rng()), "the flip counts while held up");
    let guide = |p: Pose| oracle(&views[0]).guide.iter().find(|g| g.0 == p).map(|g| g.1);
    assert!(guide(end(0, &p0)).is_some_and(|d| d <= 1), "robot 0 walked off: {:?}", p0.ranked);
    let p1 = propose_msg(&views[1], &map, &fresh, &mut trellis_robot_agent::robot_rng(0, 1));
    assert_ne!(end(1, &p1).foot, voxel, "robot 1 stayed on the voxel: {:?}", p1.ranked);
}

#[test]
fn a_parked_robot_in_a_pit_still_to_fill_takes_the_way_out() {
    // A 3 x 3 x 2 block with a pit in its top middle, [1, 1, 1]; the pit
    // and the cross above it are to be filled. Robot 0, with nothing left
    // to remove, stands on one of the pit's walls, its body in the pit:
    // every move but one keeps its body in cells still to fill for two more
    // moves (all of them are concave), and only +z leads out, in two. On
    // the 100,000-voxel box parked robots so sat in a pit still to fill,
    // judged every move alike, and the carriers around waited for thousands
    // of steps.
    let block: Vec<String> = (0..3)
        .flat_map(|x| (0..3).flat_map(move |y| (0..2).map(move |z| [x, y, z])))
        .filter(|c| *c != [1, 1, 1])
        .map(|[x, y, z]| format!("[{x}, {y}, {z}]"))
        .collect();
    let fill = "[1, 1, 1], [1, 1, 2], [0, 1, 2], [2, 1, 2], [1, 0, 2], [1, 2, 2]";
    let carriers: String = [[0, 0], [1, 0], [2, 0], [0, 2], [1, 2], [2, 2]]
        .iter()
        .enumerate()
        .map(|(k, [x, y])| {
            format!("[[robots]]\nid = {}\nfoot = [{x}, {y}, 0]\nnormal = \"-z\"\ncarrying = true\n", k + 1)
        })
        .collect();
    let src = format!(
        "name = \"pit\"\n[initial]\ncells = [{}]\n[target]\ncells = [{}, {fill}]\n\
         [[robots]]\nid = 0\nfoot = [2, 1, 1]\nnormal = \"-x\"\n{carriers}",
        block.join(", "),
        block.join(", ")
    );
    let s = Scenario::from_toml(&src, "pit").unwrap();
    let map = compile(&s, Ordering::Auto);
    let walls = [([2, 1, 1], Dir::NegX), ([0, 1, 1], Dir::PosX), ([1, 2, 1], Dir::NegY), ([1, 0, 1], Dir::PosY)];
    for ([x, y, z], n) in walls {
        let mut s = s.clone();
        s.robots[0].pose = Pose::new(Cell::new(x, y, z), n);
        let mut auth = trellis_lattice_server::Authority::new(s, &map, Default::default(), 0, 2);
        let views = auth.views();
        assert_eq!(views[0].view.me.body(), Cell::new(1, 1, 1));
        let mem = trellis_robot_agent::Memory::default();
        for seed in 0..8 {
            let p = propose_msg(&views[0], &map, &mem, &mut trellis_robot_agent::robot_rng(seed, 0));
            assert_eq!(p.first(), Action::Move(Dir::PosZ), "wall {n:?}, seed {seed}: {:?}", p.ranked);
        }
    }
}

#[test]
fn a_carrier_hands_over_to_the_empty_robot_standing_where_the_cell_is_filled_from() {
    // A 2 x 5 plate in the xy plane (2 DOF) with one cell still to fill,
    // [1, 3, 0], walled on three sides. Robot 1, empty and with nothing
    // to remove, stands where that cell is filled from; robot 0 carries
    // the voxel from below it, and the only way up is through robot 1.
    // The live guide reads 0 for robot 1 and 1 for robot 0: the voxel goes
    // to robot 1. The map's static field is made to read 0 everywhere, as
    // it did for both robots beside the last cell of test3, seed 0 (their
    // feet were on cells filled during the run, each next to another such
    // cell), where the two waited for each other for 3,000 steps.
    let plate: Vec<String> = (0..2)
        .flat_map(|x| (0..5).map(move |y| [x, y]))
        .filter(|c| *c != [1, 3])
        .map(|[x, y]| format!("[{x}, {y}, 0]"))
        .collect();
    let src = format!(
        "name = \"last cell\"\nplane = \"xy\"\n[initial]\ncells = [{}]\n[target]\ncells = [{}, [1, 3, 0]]\n\
         [[robots]]\nid = 0\nfoot = [1, 1, 0]\nnormal = \"+x\"\ncarrying = true\n\
         [[robots]]\nid = 1\nfoot = [1, 2, 0]\nnormal = \"+x\"\n",
        plate.join(", "),
        plate.join(", ")
    );
    let s = Scenario::from_toml(&src, "last cell").unwrap();
    let mut map = compile(&s, Ordering::Auto);
    map.to_a.iter_mut().for_each(|v| *v = 0);
    let out = simulate(&s, &map, &SimParams::default(), &mut |_| {});
    assert!(out.summary.complete, "{:?}", out.stopped);
    let first = &out.records[0].actions;
    assert!(
        first.iter().any(|a| a.action == Action::Give(1)) && first.iter().any(|a| a.action == Action::Take(0)),
        "the first step hands the voxel over: {first:?}"
    );
    assert_eq!(out.summary.makespan, 2, "then robot 1 fills the cell");
}

#[test]
fn the_swarm_spends_at_least_the_exposure_bound_on_voxels_to_remove() {
    use trellis_core::exposure::{bound, Exposure};
    for name in ["test4-translation-4robots-3dof.toml", "test5-sand-timer-4robots-3dof.toml"] {
        let s = bundled(name);
        let map = compile(&s, Ordering::Auto);
        let out = simulate(&s, &map, &SimParams::default(), &mut |_| {});
        assert!(out.summary.complete, "{name}: {:?}", out.stopped);
        let (mut cfg, mut e, mut stepper) = (s.configuration(), Exposure::default(), trellis_core::Stepper::new());
        for r in &out.records {
            e.count(&s, &cfg);
            stepper.apply(&mut cfg, &s.rules(), &r.actions, &r.events).unwrap();
        }
        assert!(cfg.is_complete(&s.target));
        let least = bound(&s);
        assert!(
            least > 0 && e.on_voxels_to_remove >= least,
            "{name}: {} robot-steps, bound {least}",
            e.on_voxels_to_remove
        );
    }
}

/// The scenario of `tests/scenarios`: robot 0 carries the missing voxel,
/// stands on the one voxel to remove and, hemmed in, fails there at step 1.
fn failed_on_the_last_voxel() -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/scenarios/failed-on-the-last-voxel.toml");
    Scenario::load(&p).unwrap()
}

#[test]
fn a_neighbour_takes_the_voxel_of_a_robot_failed_on_the_last_voxel_clears_it_and_finishes() {
    let s = failed_on_the_last_voxel();
    let map = compile(&s, Ordering::Auto);
    let p = SimParams { kills: vec![(0, 1)], ..Default::default() };
    let out = simulate(&s, &map, &p, &mut |_| {});
    assert!(out.summary.complete, "{:?}", out.stopped);
    assert_eq!((out.failed, out.summary.cleared), (1, 1));
    let t_of = |want: Action| {
        out.records.iter().find(|r| r.actions.iter().any(|a| a.robot == 1 && a.action == want)).map(|r| r.t)
    };
    let took = t_of(Action::Take(0)).expect("robot 1 takes robot 0's voxel");
    let cleared = t_of(Action::Clear(0)).expect("robot 1 clears robot 0");
    let lifted = out
        .records
        .iter()
        .find(|r| r.actions.iter().any(|a| matches!(a.action, Action::Detach(_))))
        .map(|r| r.t)
        .expect("the voxel under robot 0 is lifted");
    assert!(took < cleared && cleared < lifted, "take at {took}, clear at {cleared}, detach at {lifted}");
    // Robot 0 fails at step 1 and never acts; after its clear it is in no step.
    assert_eq!(out.records[0].events, vec![trellis_core::Event::RobotFailed { robot: 0 }]);
    assert!(out.records.iter().all(|r| r.actions.iter().all(|a| a.robot != 0)));
    // The trace replays under the rules.
    let mut cfg = s.configuration();
    for r in &out.records {
        cfg = trellis_core::next_configuration(&cfg, &s.rules(), &r.actions, &r.events).unwrap().0;
    }
    assert!(cfg.is_complete(&s.target) && cfg.robot(0).is_none());
    // Without the failure robot 0 does the work itself, and no one is cleared.
    let free = simulate(&s, &map, &SimParams::default(), &mut |_| {});
    assert!(free.summary.complete && free.summary.cleared == 0);
}

#[test]
fn with_failures_drawn_every_run_completes_or_loses_every_robot() {
    // A small sweep that CI runs (the README's figures come from the full one).
    for name in ["test2-rotation-2robots-3dof.toml", "test4-translation-4robots-3dof.toml"] {
        let s = bundled(name);
        let map = compile(&s, Ordering::Auto);
        for seed in 0..4 {
            let failures = "robot=0.005".parse().unwrap();
            let out = simulate(&s, &map, &SimParams { seed, failures, ..Default::default() }, &mut |_| {});
            let why = out.stopped.unwrap_or_default();
            assert!(out.summary.complete || why.contains("no live robot is left"), "{name} seed {seed}: {why}");
        }
    }
}

#[test]
fn a_robot_beside_a_failed_one_on_the_work_clears_it_first_and_of_two_the_lower_id_does() {
    // Robot 1 failed standing on the plate's voxel to remove; robot 0 beside it.
    let (_, map, views) = plate_with_robot_1_at("[6, 1, 0]", "+z");
    let mut v0 = views[0].clone();
    for o in &mut v0.view.robots {
        o.failed = true;
    }
    let mut rng = trellis_robot_agent::robot_rng(0, 0);
    let p0 = propose_msg(&v0, &map, &Default::default(), &mut rng);
    assert_eq!(p0.first(), Action::Clear(1), "{:?}", p0.ranked);
    // Two robots beside one failed robot both propose to clear it: the
    // lower id keeps its clear, the other takes its next choice.
    let dead = Robot { failed: true, ..robot(1, Cell::new(1, 0, 0), Dir::PosZ) };
    let cells: Vec<Cell> = (0..3).map(|x| Cell::new(x, 0, 0)).collect();
    let view = |me: Robot, other: Robot| View { t: 1, me, radius: 2, cells: cells.clone(), robots: vec![dead, other] };
    let (a, b) = (robot(0, Cell::new(0, 0, 0), Dir::PosZ), robot(2, Cell::new(2, 0, 0), Dir::PosZ));
    let p = Proposal { ranked: vec![Action::Clear(1), Action::Wait] };
    let intents = [(0, Action::Clear(1)), (1, Action::Wait), (2, Action::Clear(1))];
    assert_eq!(policy::resolve(&view(a, b), &p, &intents), Action::Clear(1));
    assert_eq!(policy::resolve(&view(b, a), &p, &intents), Action::Wait);
}
