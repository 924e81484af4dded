//! What one robot knows of the world in one step.

use serde::{Deserialize, Serialize};
pub use trellis_compiler::front::Front;
use trellis_core::{Bounds, Cell, Configuration, Lattice, Pose, Robot};

/// The default view radius (L∞, around the body cell).
pub const DEFAULT_RADIUS: i32 = 2;

/// A robot's local view at the start of a step.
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
    /// Where the compiler's order stands globally, as the server says.
    ///
    /// The one thing in a view that is not local, with [`View::guide`]. The
    /// lattice-server has it (it holds the whole configuration) and it costs
    /// three numbers. Without it a robot can only guess the part of the order
    /// under way from its neighbourhood, and on large structures the
    /// guesses run ahead: robots whose surroundings look done move on, and
    /// the rest, out of everyone's sight, is left with no field leading
    /// anybody to it (measured on a 40 x 40 x 4 slab with 200 robots: the
    /// first of six stages still unfinished after 12,000 steps while most
    /// robots worked on stages 1 to 4).
    pub front: Front,
    /// The live guide (`trellis_compiler::guide`) at the robot's pose, at
    /// the pose each of its moves leads to, and at the pose of every robot
    /// in view: (pose, moves to removal work, moves to addition work).
    pub guide: Vec<(Pose, u16, u16)>,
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
    pub fn of(
        cfg: &Configuration,
        i: usize,
        radius: i32,
        t: u64,
        bodies: &rustc_hash::FxHashMap<Cell, usize>,
        front: Front,
        guide: Vec<(Pose, u16, u16)>,
    ) -> View {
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
        View { t, me, radius, cells, robots, front, guide }
    }
}
