//! The live guide: the map's distance fields recomputed over the current
//! lattice, toward the work that is next in a window of the order.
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
use crate::front::{next_in_order, Front};
use crate::GradientMap;
use trellis_core::{Cell, Lattice, Pose};

/// The live fields over one lattice.
#[derive(Clone, Debug)]
pub struct Guide {
    /// The lattice the fields were computed over (for face indices).
    lattice: Lattice,
    /// Per face: moves to the nearest face from which a voxel next in the
    /// removal order can be detached (or a failed robot's voxel taken).
    to_d: Vec<u16>,
    /// Per face: moves to the nearest face from which a cell next in the
    /// addition order can be filled.
    to_a: Vec<u16>,
}

impl Guide {
    /// The fields over `l`, toward the voxels and the empty cells that are
    /// next in the order ([`next_in_order`]: in the front's window, none
    /// lower-ranked left near them) and the bodies next to the cells in
    /// `stranded` (voxels held by failed robots). Leading robots to work
    /// of the window that must still wait brought them where they could do
    /// nothing (and on test1 the single robot took 405 steps, now 149).
    pub fn build(map: &GradientMap, l: &Lattice, front: Front, stranded: &[Cell]) -> Self {
        let acting = |p: Pose, pick: &dyn Fn(Cell) -> bool| {
            p.normal.tangents().into_iter().any(|d| {
                map.plane.is_none_or(|pl| pl.contains(d)) && {
                    let c = p.foot.step(d);
                    pick(c) && !l.contains(c.step(p.normal))
                }
            })
        };
        let filled = |c: Cell| Some(l.contains(c));
        let removable = |c: Cell| next_in_order(map, front, &filled, c, true);
        let fillable = |c: Cell| next_in_order(map, front, &filled, c, false);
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
