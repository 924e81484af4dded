//! What one robot's sensors show it at the start of a step, and the
//! message that carries it.

use crate::front::{Front, FAR};
use serde::{Deserialize, Serialize};
use trellis_core::{Bounds, Cell, Configuration, Lattice, Pose, Robot};

/// The default view radius (L∞, around the body cell).
pub const DEFAULT_RADIUS: i32 = 2;

/// A robot's local view at the start of a step: what its sensors see, and
/// nothing else. Every field is the robot's own state or lies within its
/// window, so a change anywhere outside the window leaves it as it is.
#[derive(Clone, PartialEq, Eq, Debug, Serialize, Deserialize)]
pub struct View {
    /// The step.
    pub t: u64,
    /// The robot itself.
    pub me: Robot,
    /// The view radius.
    pub radius: i32,
    /// The voxels within the radius.
    pub cells: Vec<Cell>,
    /// The other robots whose body cells are within the radius, by id.
    pub robots: Vec<Robot>,
}

impl View {
    /// The box the view covers.
    pub fn window(&self) -> Bounds {
        let r = self.radius;
        let b = self.me.body();
        Bounds::new(b - Cell::new(r, r, r), b + Cell::new(r, r, r))
    }

    /// The view's voxels as a lattice over its window grown by one (cells
    /// beyond the window are unknown and read as empty).
    pub fn lattice(&self) -> Lattice {
        let mut l = Lattice::new(self.window().grown(1));
        for &c in &self.cells {
            l.insert(c);
        }
        l
    }

    /// Builds the view of robot number `i` of `cfg`; `bodies` maps body cells
    /// to robot indices (one map serves every view of a step).
    pub fn of(cfg: &Configuration, i: usize, radius: i32, t: u64, bodies: &rustc_hash::FxHashMap<Cell, usize>) -> View {
        let me = cfg.robots()[i];
        let b = me.body();
        let r = radius;
        let window = Bounds::new(b - Cell::new(r, r, r), b + Cell::new(r, r, r));
        let mut cells = Vec::new();
        let mut robots = Vec::new();
        for c in window.cells() {
            if cfg.lattice.contains(c) {
                cells.push(c);
            } else if let Some(&j) = bodies.get(&c) {
                if j != i {
                    robots.push(cfg.robots()[j]);
                }
            }
        }
        robots.sort_by_key(|r| r.id);
        View { t, me, radius, cells, robots }
    }
}

/// Where the order stands and the distances to the work next in it, at the
/// poses a robot weighs in one step: what the policy steers by. A robot
/// computes it from its own belief (`trellis_robot_agent::belief`,
/// `trellis_robot_agent::own_guide`);
/// under `--information oracle` the lattice-server computes it over the
/// whole configuration instead, a central oracle kept as a baseline.
#[derive(Clone, PartialEq, Eq, Debug, Serialize, Deserialize)]
pub struct Guidance {
    /// Where the compiler's order stands (the lowest ranks left and the
    /// window of work robots may do).
    pub front: Front,
    /// (pose, moves to removal work, moves to addition work), at the
    /// robot's pose, the poses its moves lead to and its neighbours' poses.
    pub guide: Vec<(Pose, u16, u16)>,
}

impl Guidance {
    /// The (removal, addition) distances at `p` (`FAR` where not given).
    pub fn at(&self, p: Pose) -> (u16, u16) {
        self.guide.iter().find(|g| g.0 == p).map_or((FAR, FAR), |g| (g.1, g.2))
    }
}

/// What the lattice-server sends a robot at the start of a step.
#[derive(Clone, PartialEq, Debug, Serialize, Deserialize)]
pub struct ViewMsg {
    /// What its sensors see.
    pub view: View,
    /// The live robots within radio range (L∞ between body cells at most
    /// the run's `--comm-radius`), by id: whose round-1 digests the robot
    /// hears this step. Empty under `--information local` and `oracle`.
    /// The radio channel is part of the physical world the server stands
    /// for, like the sensors: who is in range is what a receiver would pick
    /// up, not a computation made for the robot.
    pub hears: Vec<trellis_core::RobotId>,
    /// How far messages carry this run (L∞ between body cells; 0: none,
    /// under `local` and `oracle`): the robot sends digests when it is
    /// above 0, and listens to the zones within it.
    pub comm_radius: i32,
    /// The central oracle's guidance (`--information oracle` only).
    pub oracle: Option<Guidance>,
}
