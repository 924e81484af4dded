//! What one robot knows of the world in one step.

use serde::{Deserialize, Serialize};
use trellis_core::{Bounds, Cell, Configuration, Lattice, Robot};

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
