//! Clearing the way: the steps that bring one live robot beside a failed one
//! and take its voxel or clear it (a carrier attaches its own voxel first),
//! for a replan that the joint search cannot make.
//!
//! A failed robot on the work (standing on a voxel still to remove, in or
//! beside a cell still to fill) can leave bounded mode with no plan within
//! its budget: the compiler's order has the voxels under and around it next,
//! and none can go while it stands there. A single robot's walk to it is a
//! breadth-first search over that robot's poses on the lattice as it is,
//! the others standing still; then the joint search plans the rest. The walk
//! is not optimal for the swarm, only a way out.

use trellis_core::bfs::{Bfs, Visit};
use trellis_core::dead_end::Regions;
use trellis_core::foothold::{must_be_dealt_with, scaffolds_needed, serves};
use trellis_core::{Action, Cell, Configuration, Dir, MoveGraph, Pose, RobotAction, Scenario};

/// The poses a walk explores at most (a bound on the work of one call).
const MAX_POSES: usize = 1 << 20;

/// The steps (one robot action each) by which the nearest live robot walks
/// beside a failed robot, and then takes its voxel or clears it: one
/// that holds a voxel or stands in the way of work if there is one, else
/// any (each failed robot left is a robot more in the joint search, and an
/// obstacle); `None` when no failed robot is left or none can be reached on
/// the lattice as it is.
pub fn clear_way(s: &Scenario, cfg: &Configuration) -> Option<Vec<Vec<RobotAction>>> {
    let filled = |c| cfg.lattice.contains(c);
    let urgent: Vec<u32> = cfg.robots().iter().filter(|r| must_be_dealt_with(s, filled, r)).map(|r| r.id).collect();
    let any: Vec<u32> = cfg.robots().iter().filter(|r| r.failed).map(|r| r.id).collect();
    [urgent, any].into_iter().filter(|t| !t.is_empty()).find_map(|targets| {
        cfg.robots().iter().filter(|r| !r.failed).filter_map(|r| way_of(s, cfg, r.id, &targets)).min_by_key(Vec::len)
    })
}

/// Robot `me`'s way to one of `targets`: a carrier first walks to a cell
/// still to fill and attaches its voxel there (a robot with a voxel can
/// neither take one nor clear), then the shortest walk beside a target and
/// the take or the clear. Where no pose beside a target can be reached, it
/// builds one: an empty robot lifts a voxel first, and puts it where it
/// gives a cell beside the target a foot (a scaffold,
/// [`trellis_core::foothold`]); the joint search takes the scaffold away
/// again once the target is dealt with.
fn way_of(s: &Scenario, cfg: &Configuration, me: u32, targets: &[u32]) -> Option<Vec<Vec<RobotAction>>> {
    let carrying = cfg.robot(me)?.carrying;
    let direct = || {
        let mut walk = Walk { s, cfg: cfg.clone(), me, steps: Vec::new() };
        if carrying {
            walk.then(&|cfg, p| attach_where(s, cfg, p, &|c| s.is_assembly(c)))?;
        }
        walk.then(&|cfg, p| finish(cfg, targets, p))?;
        Some(walk.steps)
    };
    // No pose beside a target: a scaffold, with the voxel the robot holds
    // when it came with one, else with one it lifts.
    let scaffold = || {
        let mut walk = Walk { s, cfg: cfg.clone(), me, steps: Vec::new() };
        if !carrying {
            walk.then(&|cfg, p| borrow_at(s, cfg, p))?;
        }
        walk.then(&|cfg, p| {
            let cells = scaffolds_needed(s, cfg);
            attach_where(s, cfg, p, &|c| cells.contains(&c))
        })?;
        walk.then(&|cfg, p| finish(cfg, targets, p))?;
        Some(walk.steps)
    };
    direct().or_else(scaffold)
}

/// A walk of one robot being built, and the configuration it leads to.
struct Walk<'a> {
    s: &'a Scenario,
    cfg: Configuration,
    me: u32,
    steps: Vec<Vec<RobotAction>>,
}

impl Walk<'_> {
    /// The shortest walk on to a pose where `act` names an action, and the
    /// action, applied.
    fn then(&mut self, act: &dyn Fn(&Configuration, Pose) -> Option<Action>) -> Option<()> {
        let cfg = &self.cfg;
        let steps = path(self.s, cfg, self.me, &|p| act(cfg, p))?;
        let mut stepper = trellis_core::Stepper::new();
        for step in &steps {
            stepper.apply(&mut self.cfg, &self.s.rules(), step, &[]).ok()?;
        }
        self.steps.extend(steps);
        Some(())
    }
}

/// The take or the clear of a target robot from pose `p`, if one is beside it.
fn finish(cfg: &Configuration, targets: &[u32], p: Pose) -> Option<Action> {
    targets.iter().filter_map(|&t| cfg.robot(t)).find(|t| t.body().is_adjacent(p.body())).map(|t| {
        if t.carrying {
            Action::Take(t.id)
        } else {
            Action::Clear(t.id)
        }
    })
}

/// An attach from pose `p` into a free cell that `into` allows.
fn attach_where(s: &Scenario, cfg: &Configuration, p: Pose, into: &dyn Fn(Cell) -> bool) -> Option<Action> {
    let l = &cfg.lattice;
    p.directions(s.plane).find_map(|d| {
        let c = p.foot.step(d);
        let free = !l.contains(c) && !l.contains(c.step(p.normal)) && !cfg.robots().iter().any(|r| r.body() == c);
        (free && into(c) && s.bounds.contains(c)).then_some(Action::Attach(d))
    })
}

/// A detach from pose `p` of a voxel to make a scaffold of: not of the
/// intersection (nothing would fill its cell again), no robot's foot, no
/// failed robot's last foothold, and the lattice connected without it.
fn borrow_at(s: &Scenario, cfg: &Configuration, p: Pose) -> Option<Action> {
    let l = &cfg.lattice;
    let known = |x: Cell| Some(l.contains(x));
    let plane = s.rules().plane;
    p.directions(plane).find_map(|d| {
        let c = p.foot.step(d);
        let movable =
            l.contains(c) && !(s.initial.contains(c) && s.target.contains(c)) && !l.contains(c.step(p.normal));
        let held = || cfg.robots().iter().any(|r| r.pose.foot == c || (r.failed && serves(&known, plane, r.pose, c)));
        let connected = || {
            let mut after = l.clone();
            after.remove(c);
            trellis_core::connectivity::is_connected(&after)
        };
        (movable && !held() && connected()).then_some(Action::Detach(d))
    })
}

/// The shortest walk of robot `me` (the others standing still) to a pose
/// where `finish` names an action, then that action; one step each.
fn path(
    s: &Scenario,
    cfg: &Configuration,
    me: u32,
    finish: &dyn Fn(Pose) -> Option<Action>,
) -> Option<Vec<Vec<RobotAction>>> {
    let l = &cfg.lattice;
    let robot = cfg.robot(me)?;
    let others: Vec<_> = cfg.robots().iter().filter(|r| r.id != me).map(|r| r.body()).collect();
    // The move that reached each pose, to walk back from the end.
    let mut came_by: rustc_hash::FxHashMap<Pose, (Pose, Dir)> = Default::default();
    let reached = std::cell::Cell::new(0usize);
    let start = robot.pose;
    let mut search = Bfs::new();
    search.begin(l.pose_capacity());
    search.source(l.pose_index(start)?, start, 0);
    let mut end = None;
    let visit = |p: Pose, _| {
        if let Some(last) = finish(p) {
            end = Some((p, last));
            Visit::Stop
        } else if reached.get() >= MAX_POSES {
            Visit::Stop
        } else {
            Visit::Expand
        }
    };
    let graph = MoveGraph::new(s.plane, s.bounds);
    search.run(usize::MAX, visit, |p, _, f| {
        for m in graph.moves(l, p).filter(|m| !others.contains(&m.to.body())) {
            if f.push(l.pose_index(m.to).expect("a foot of the lattice"), m.to).is_new() {
                came_by.insert(m.to, (p, m.dir));
                reached.set(reached.get() + 1);
            }
        }
    });
    let (mut at, last) = end?;
    let mut steps = vec![vec![RobotAction::new(me, last)]];
    while at != start {
        let (from, d) = came_by[&at];
        steps.push(vec![RobotAction::new(me, Action::Move(d))]);
        at = from;
    }
    steps.reverse();
    Some(steps)
}

#[cfg(test)]
mod tests {
    use super::*;
    use trellis_core::{Cell, Stepper};

    #[test]
    fn the_live_robot_walks_beside_the_failed_one_on_the_work_and_clears_it() {
        let src = r#"
            name = "row"
            [initial]
            box = { min = [0, 0, 0], max = [4, 0, 0] }
            [target]
            box = { min = [1, 0, 0], max = [5, 0, 0] }
            [[robots]]
            id = 0
            foot = [0, 0, 0]
            normal = "+z"
            [[robots]]
            id = 1
            foot = [4, 0, 0]
            normal = "+z"
        "#;
        let s = Scenario::from_toml(src, "row").unwrap();
        let mut cfg = s.configuration();
        cfg.robots_mut()[0].failed = true;
        let steps = clear_way(&s, &cfg).expect("robot 1 can reach robot 0");
        assert_eq!(steps.last().unwrap(), &vec![RobotAction::new(1, Action::Clear(0))]);
        assert_eq!(steps.len(), 4, "three moves along the top, then the clear");
        let mut stepper = Stepper::new();
        for step in &steps {
            stepper.apply(&mut cfg, &s.rules(), step, &[]).unwrap();
        }
        assert!(cfg.robot(0).is_none());
        assert_eq!(cfg.robot(1).unwrap().pose.foot, Cell::new(1, 0, 0));
        // With nobody failed there is nothing to clear.
        assert_eq!(clear_way(&s, &s.configuration()), None);
        // A carrier first puts its voxel into the cell still to fill beside it.
        let mut cfg = s.configuration();
        cfg.robots_mut()[0].failed = true;
        cfg.robots_mut()[1].carrying = true;
        let steps = clear_way(&s, &cfg).expect("robot 1 attaches, then reaches robot 0");
        assert_eq!(steps[0], vec![RobotAction::new(1, Action::Attach(trellis_core::Dir::PosX))]);
        assert_eq!(steps.last().unwrap(), &vec![RobotAction::new(1, Action::Clear(0))]);
        for step in &steps {
            stepper.apply(&mut cfg, &s.rules(), step, &[]).unwrap();
        }
        assert!(cfg.robot(0).is_none() && cfg.lattice.contains(Cell::new(5, 0, 0)));
    }
}
