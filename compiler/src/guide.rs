//! The live guide: the map's distance fields recomputed over the current
//! lattice, toward the work that is left in a window of the order.
//!
//! The map's fields are compiled once, toward every voxel still to move at
//! the start, including the ones already moved later: on a large
//! structure a robot following them arrives where the work was, sees
//! nothing left in its small view, and has no direction. The authority
//! holds the whole configuration, so it recomputes the fields toward what
//! is left, step by step, and hands each robot the values at the faces it
//! can reach next: information like the map, computed from the same
//! rules, never a decision.

use crate::fields::{face_bfs, face_index, FAR};
use crate::map::NO_RANK;
use crate::GradientMap;
use serde::{Deserialize, Serialize};
use trellis_core::{Cell, Lattice, Pose};

/// Where the compiler's order stands globally: the lowest rank still to
/// remove and the lowest still to fill ([`NO_RANK`] when none is left),
/// and how many ranks from them robots may work on.
///
/// The window starts at the number of robots: one robot then follows the
/// compiler's checked sequence exactly, and a swarm has about one piece of
/// work each. The authority widens it when no voxel has moved for a while:
/// robots that worked out of order can leave work in the window that only
/// work past it can free (measured: the 40 x 40 x 4 slab with 200 robots
/// and a fixed window of 200 did not finish in 30,000 steps; with none it
/// did, but a single robot with a window of 8 then deadlocked test1).
#[derive(Clone, Copy, PartialEq, Eq, Debug, Serialize, Deserialize)]
pub struct Front {
    /// The lowest removal rank whose voxel is still there.
    pub remove: u32,
    /// The lowest addition rank whose cell is still empty.
    pub add: u32,
    /// Ranks from the front that robots may work on.
    pub window: u32,
}

impl Front {
    /// Whether removal rank `k` is within the window.
    pub fn may_remove(&self, k: u32) -> bool {
        k != NO_RANK && k >= self.remove && k - self.remove < self.window
    }

    /// Whether addition rank `k` is within the window.
    pub fn may_add(&self, k: u32) -> bool {
        k != NO_RANK && k >= self.add && k - self.add < self.window
    }
}

/// The live fields over one lattice.
#[derive(Clone, Debug)]
pub struct Guide {
    /// The lattice the fields were computed over (for face indices).
    lattice: Lattice,
    /// Per face: moves to the nearest face from which a voxel of the removal
    /// window can be detached (or a failed robot's voxel taken).
    to_d: Vec<u16>,
    /// Per face: moves to the nearest face from which a cell of the addition
    /// window can be filled.
    to_a: Vec<u16>,
}

impl Guide {
    /// The fields over `l`, toward the voxels with removal ranks in the
    /// front's window, the bodies next to the cells in `stranded` (voxels
    /// held by failed robots), and the empty cells with addition ranks in
    /// the window.
    pub fn build(map: &GradientMap, l: &Lattice, front: Front, stranded: &[Cell]) -> Self {
        let acting = |p: Pose, pick: &dyn Fn(Cell) -> bool| {
            p.normal.tangents().into_iter().any(|d| {
                map.plane.is_none_or(|pl| pl.contains(d)) && {
                    let c = p.foot.step(d);
                    pick(c) && !l.contains(c.step(p.normal))
                }
            })
        };
        let removable = |c: Cell| l.contains(c) && map.is_disassembly(c) && front.may_remove(map.remove_rank(c));
        let fillable = |c: Cell| !l.contains(c) && map.is_assembly(c) && front.may_add(map.add_rank(c));
        let to_d =
            face_bfs(l, map.plane, |p| acting(p, &removable) || stranded.iter().any(|s| s.is_adjacent(p.body())));
        let to_a = face_bfs(l, map.plane, |p| acting(p, &fillable));
        Guide { lattice: Lattice::new(*l.bounds()), to_d, to_a }
    }

    /// The (removal, addition) distances at face `p` (`FAR` where unknown).
    pub fn at(&self, p: Pose) -> (u16, u16) {
        match face_index(&self.lattice, p) {
            Some(i) => (self.to_d[i], self.to_a[i]),
            None => (FAR, FAR),
        }
    }
}
