//! Simulated failures: per-step probabilities drawn with a seeded generator.
//!
//! Every runtime draws them through [`FailureDraw::draw`] in the same fixed
//! order (two numbers per robot per step, in id order, whatever the rates
//! and actions), so the simulator, the planner's executor and the
//! lattice-server agree draw for draw.

use crate::action::{Action, Event, RobotAction};
use crate::config::Configuration;
use crate::exposure::{hazard, Hazard};
use crate::scenario::Scenario;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::str::FromStr;

/// Per-step failure probabilities.
#[derive(Clone, Copy, PartialEq, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct FailureRates {
    /// Probability that a live robot fails in a step.
    pub robot: f64,
    /// Probability that an attach, detach or clear has no effect.
    pub connection: f64,
}

impl FailureRates {
    /// No failures.
    pub fn none() -> Self {
        FailureRates::default()
    }

    /// Whether any rate is above zero.
    pub fn any(&self) -> bool {
        self.robot > 0.0 || self.connection > 0.0
    }
}

impl FromStr for FailureRates {
    type Err = String;
    /// `robot=0.001,connection=0.01` (either part may be left out).
    fn from_str(s: &str) -> Result<Self, String> {
        let mut f = FailureRates::none();
        let form = "robot=P or connection=P";
        for (k, v) in crate::key_values::split(s, form, "failure kind", &["robot", "connection"])? {
            let p: f64 = v.parse().map_err(|_| format!("`{k}={v}`: not a number"))?;
            if !(0.0..=1.0).contains(&p) {
                return Err(format!("`{k}={v}`: a probability is between 0 and 1"));
            }
            if k == "robot" {
                f.robot = p;
            } else {
                f.connection = p;
            }
        }
        Ok(f)
    }
}

/// The failure generator of one run.
pub struct FailureDraw {
    rates: FailureRates,
    rng: ChaCha8Rng,
}

impl FailureDraw {
    /// A generator for `rates`, seeded by the run's seed.
    pub fn new(rates: FailureRates, seed: u64) -> Self {
        // A stream of its own, so that adding failures does not shift any
        // other draw seeded by the same run seed.
        FailureDraw { rates, rng: ChaCha8Rng::seed_from_u64(seed ^ 0xFA11_0000_0000_0000) }
    }

    /// The events of the step about to run on `cfg` with `requested`
    /// actions: robot failures first, then connection failures of requested
    /// attaches, detaches and clears, each in robot id order.
    pub fn draw(&mut self, cfg: &Configuration, requested: &[RobotAction]) -> Vec<Event> {
        let mut failed = Vec::new();
        let mut conn = Vec::new();
        for r in cfg.robots() {
            let u_robot: f64 = self.rng.gen();
            let u_conn: f64 = self.rng.gen();
            if r.failed {
                continue;
            }
            if u_robot < self.rates.robot {
                failed.push(Event::RobotFailed { robot: r.id });
                continue;
            }
            let acts = requested.iter().find(|a| a.robot == r.id).map(|a| a.action);
            let latching = matches!(acts, Some(Action::Attach(_) | Action::Detach(_) | Action::Clear(_)));
            if latching && u_conn < self.rates.connection {
                conn.push(Event::ConnectionFailed { robot: r.id });
            }
        }
        failed.extend(conn);
        failed
    }
}

/// Why `cfg` can no longer reach the target of `s`, if it cannot.
///
/// A failed robot is an obstacle only until a live neighbour clears it
/// (docs/model.md (model v2)), so a failure ends a run in two ways only:
///
/// - no live robot is left to do the work;
/// - a failed robot that must be dealt with (it carries a voxel the target
///   needs, stands on a voxel still to remove, or has its body in a cell
///   still to fill) can never have a live robot beside it: every cell next
///   to its body is outside the bounds, or, in a `plane` scenario, outside
///   the planes of the live robots' bodies (a robot restricted to a plane
///   keeps its body in the plane's layer it starts in, so it can reach a
///   body cell in its own layer or the layers just above and below).
///
/// Anything else is a question of the algorithm, not of luck, and runtimes
/// catch it as a stall.
pub fn infeasibility(s: &Scenario, cfg: &Configuration) -> Option<String> {
    if cfg.is_complete(&s.target) {
        return None;
    }
    let live: Vec<&crate::Robot> = cfg.robots().iter().filter(|r| !r.failed).collect();
    if live.is_empty() {
        return Some("infeasible: no live robot is left".into());
    }
    if live.iter().all(|r| walled_in(s, cfg, r)) {
        let ids: Vec<String> = live.iter().map(|r| r.id.to_string()).collect();
        return Some(format!(
            "infeasible: no live robot can ever act again: robot(s) {} walled in by failed robots and the bounds, \
             with no voxel to lift, no cell to fill and no failed robot to clear",
            ids.join(", ")
        ));
    }
    let filled = |c| cfg.lattice.contains(c);
    cfg.robots().iter().filter(|r| crate::foothold::must_be_dealt_with(s, filled, r)).find_map(|r| {
        let needs = match (r.carrying, hazard(s, &cfg.lattice, r.pose)) {
            (true, _) => "carries a voxel",
            (false, Some(Hazard::OnVoxelToRemove(_))) => "stands on a voxel still to remove",
            (false, Some(Hazard::InCellToFill(_))) => "is in a cell still to fill",
            (false, None) => "is beside a voxel or cell still to change",
        };
        let (id, body) = (r.id, r.body());
        if !reachable(s, &live, body) {
            Some(format!(
                "infeasible: robot {id} failed at {body} and {needs}, but no live robot can ever stand next to it"
            ))
        } else {
            enclosed(s, cfg, body).then(|| {
                format!(
                    "infeasible: robot {id} failed at {body} and {needs}, enclosed by voxels of both shapes \
                     (which no robot takes away) and the bounds, with no live robot inside"
                )
            })
        }
    })
}

/// Whether live robot `r` has no action whose precondition holds
/// (docs/model.md): every move ends with its body outside the bounds or in
/// a failed robot's body cell, and it can neither lift, fill, hand over,
/// take nor clear. A move into a live robot's body counts as possible
/// (that robot may leave in the same step). When every live robot is so,
/// no step can change anything again: failed robots never move, and only
/// live ones act.
fn walled_in(s: &Scenario, cfg: &Configuration, r: &crate::Robot) -> bool {
    let l = &cfg.lattice;
    let bodies = |c: crate::Cell, failed: bool| cfg.robots().iter().any(|o| o.failed == failed && o.body() == c);
    let any_body = |c: crate::Cell| cfg.robots().iter().any(|o| o.body() == c);
    let beside = |pred: &dyn Fn(&crate::Robot) -> bool| {
        cfg.robots().iter().any(|o| o.id != r.id && pred(o) && o.body().is_adjacent(r.body()))
    };
    let n = r.pose.normal;
    let acts = r.pose.directions(s.plane).any(|d| {
        let body = r.pose.moved(d, l).0.body();
        let moves = s.bounds.contains(body) && !bodies(body, true);
        let (c, lift) = (r.pose.foot.step(d), r.pose.foot.step(d).step(n));
        let lifts = !r.carrying && l.contains(c) && !l.contains(lift);
        let fills = r.carrying && s.bounds.contains(c) && !l.contains(c) && !l.contains(lift) && !any_body(c);
        moves || lifts || fills
    });
    let hands = if r.carrying { beside(&|o| !o.failed && !o.carrying) } else { beside(&|o| o.failed) };
    !acts && !hands
}

/// The most free cells a pocket around a failed robot may have for
/// [`enclosed`] to judge it (a bound on the cost of a check made every
/// step): a larger one is taken to be open.
const MAX_POCKET: usize = 64;

/// Whether `body` lies in a pocket no live robot can ever enter: the free
/// cells connected to it (face to face, as bodies move: a convex move
/// passes the free corner) hold no live robot, and every voxel around them
/// is of both shapes, which neither algorithm ever lifts (nothing would
/// fill its cell again), or the bounds. A body leaves its free cells only
/// where a voxel next to them is lifted, from inside. docs/model.md would
/// allow lifting any voxel; the claim is about Trellis's algorithms.
fn enclosed(s: &Scenario, cfg: &Configuration, body: crate::Cell) -> bool {
    let l = &cfg.lattice;
    let live: Vec<crate::Cell> = cfg.robots().iter().filter(|r| !r.failed).map(|r| r.body()).collect();
    let mut pocket = vec![body];
    let mut k = 0;
    while k < pocket.len() {
        let c = pocket[k];
        k += 1;
        if live.contains(&c) {
            return false;
        }
        for n in c.neighbours().filter(|&n| s.bounds.contains(n)) {
            if l.contains(n) {
                if !(s.initial.contains(n) && s.target.contains(n)) {
                    return false;
                }
            } else if !pocket.contains(&n) {
                if pocket.len() == MAX_POCKET {
                    return false;
                }
                pocket.push(n);
            }
        }
    }
    true
}

/// Whether some live robot could ever have its body next to `body`.
fn reachable(s: &Scenario, live: &[&crate::Robot], body: crate::Cell) -> bool {
    body.neighbours().filter(|c| s.bounds.contains(*c)).any(|c| match s.plane {
        None => true,
        Some(p) => {
            // The axis no direction of the plane moves along.
            let fixed = (0..3).find(|&a| !p.contains(crate::Dir::ALL[2 * a])).expect("a plane leaves one axis out");
            live.iter().any(|l| l.body().get(fixed) == c.get(fixed))
        }
    })
}

#[cfg(test)]
mod infeasibility_tests {
    use super::*;

    /// A row x = 0..=3 moved one cell along x: [0, 0, 0] is to remove, [4, 0, 0] to fill.
    fn row() -> Scenario {
        let src = "name = \"row\"\n[initial]\nbox = { min = [0, 0, 0], max = [3, 0, 0] }\n\
                   [target]\nbox = { min = [1, 0, 0], max = [4, 0, 0] }\n\
                   [[robots]]\nid = 0\nfoot = [0, 0, 0]\nnormal = \"+z\"\n\
                   [[robots]]\nid = 1\nfoot = [2, 0, 0]\nnormal = \"+z\"\n";
        Scenario::from_toml(src, "row").expect("a valid scenario")
    }

    #[test]
    fn only_the_loss_of_every_live_robot_ends_a_run_in_three_dimensions() {
        let s = row();
        let mut cfg = s.configuration();
        assert_eq!(infeasibility(&s, &cfg), None);
        cfg.robots_mut()[0].failed = true; // on [0, 0, 0], still to remove: robot 1 can clear it
        assert_eq!(infeasibility(&s, &cfg), None);
        cfg.robots_mut()[1].failed = true;
        let why = infeasibility(&s, &cfg).expect("infeasible");
        assert!(why.contains("no live robot is left"), "{why}");
        cfg.retain_robots(|r| r.id == 0);
        assert!(infeasibility(&s, &cfg).expect("infeasible").contains("no live robot"));
    }

    #[test]
    fn a_failed_robot_sealed_in_the_intersection_ends_a_run_and_an_open_pocket_does_not() {
        // A 3 x 3 x 3 cube with its centre empty and to fill, one voxel to
        // remove on top; robot 0's body is in the centre.
        let src = "name = \"sealed\"\n\
                   [initial]\nunion = [{ difference = [{ box = { min = [0, 0, 0], max = [2, 2, 2] } }, \
                   { cells = [[1, 1, 1]] }] }, { cells = [[1, 1, 3]] }]\n\
                   [target]\nbox = { min = [0, 0, 0], max = [2, 2, 2] }\n\
                   [[robots]]\nid = 0\nfoot = [1, 1, 0]\nnormal = \"+z\"\n\
                   [[robots]]\nid = 1\nfoot = [0, 0, 2]\nnormal = \"+z\"\n";
        let s = Scenario::from_toml(src, "sealed").expect("a valid scenario");
        let mut cfg = s.configuration();
        assert_eq!(infeasibility(&s, &cfg), None);
        cfg.robots_mut()[0].failed = true;
        let why = infeasibility(&s, &cfg).expect("sealed in");
        assert!(why.contains("robot 0 failed at [1, 1, 1] and is in a cell still to fill, enclosed"), "{why}");
        // With a voxel of the wall still to remove, the pocket can open.
        let mut open = s.clone();
        open.target.remove(crate::Cell::new(1, 1, 2));
        open.target.insert(crate::Cell::new(1, 1, 3));
        assert_eq!(infeasibility(&open, &cfg), None);
    }

    #[test]
    fn a_carrier_walled_in_by_failed_robots_with_nowhere_to_put_its_voxel_ends_a_run() {
        // A row x = 0..=6 shifted by one; robot 1 carries on its middle,
        // between failed robots on the row (bodies beside its own) and on
        // both sides of it (in the cells its convex moves and attaches need).
        let robots = [(0, "[2, 0, 0]", "+z"), (1, "[3, 0, 0]", "+z"), (2, "[4, 0, 0]", "+z"), (3, "[3, 0, 0]", "+y")];
        let mut src = "name = \"walled\"\n[initial]\nbox = { min = [0, 0, 0], max = [6, 0, 0] }\n\
                       [target]\nbox = { min = [1, 0, 0], max = [8, 0, 0] }\n"
            .to_string();
        for (id, foot, normal) in robots.into_iter().chain([(4, "[3, 0, 0]", "-y")]) {
            let carrying = if id == 1 { "carrying = true\n" } else { "" };
            src += &format!("[[robots]]\nid = {id}\nfoot = {foot}\nnormal = \"{normal}\"\n{carrying}");
        }
        let s = Scenario::from_toml(&src, "walled").expect("a valid scenario");
        let mut cfg = s.configuration();
        for i in [0, 2, 3, 4] {
            cfg.robots_mut()[i].failed = true;
        }
        let why = infeasibility(&s, &cfg).expect("robot 1 can do nothing, ever");
        assert!(why.contains("no live robot can ever act again: robot(s) 1 walled in"), "{why}");
        // Empty-handed, it clears robot 0 or 2 (their bodies are beside its own).
        cfg.robots_mut()[1].carrying = false;
        assert_eq!(infeasibility(&s, &cfg), None);
        // Carrying, with robot 3 gone, it can put its voxel down beside the row.
        cfg.robots_mut()[1].carrying = true;
        cfg.retain_robots(|r| r.id != 3);
        assert_eq!(infeasibility(&s, &cfg), None);
    }

    #[test]
    fn a_failed_robot_out_of_every_live_robots_reach_ends_a_planar_run() {
        // A 2-DOF scenario in xy: robots keep their bodies in their own z layer.
        let src = "name = \"slab\"\nplane = \"xy\"\n\
                   bounds = { min = [-3, -3, 0], max = [6, 3, 3] }\n\
                   [initial]\nbox = { min = [0, 0, 0], max = [3, 0, 3] }\n\
                   [target]\nbox = { min = [1, 0, 0], max = [4, 0, 3] }\n\
                   [[robots]]\nid = 0\nfoot = [0, 0, 3]\nnormal = \"-x\"\n\
                   [[robots]]\nid = 1\nfoot = [3, 0, 0]\nnormal = \"+y\"\n";
        let s = Scenario::from_toml(src, "slab").expect("a valid scenario");
        let mut cfg = s.configuration();
        cfg.robots_mut()[0].failed = true; // on [0, 0, 3], still to remove, body in layer 3
        let why = infeasibility(&s, &cfg).expect("robot 1 lives in layer 0");
        assert!(why.contains("robot 0 failed at [-1, 0, 3] and stands on a voxel still to remove"), "{why}");
        cfg.robots_mut()[1].pose = crate::robot::Pose::new(crate::cell::Cell::new(3, 0, 2), crate::cell::Dir::PosY);
        assert_eq!(infeasibility(&s, &cfg), None, "a live body in layer 2 can stand below it");
    }
}
