//! The dry run's way of acting on each cell it moved, kept in the map as a
//! certificate that the swarm can always finish, however its robots
//! interleave their work.
//!
//! The dry run removed voxel `x` (or filled cell `x`) standing on a foot,
//! with a body cell and a lifting cell free (a [`Way`]). Two local rules
//! keep every such way open while `x` is still to do:
//!
//! - a voxel is not removed while it is the foot of the way of work still
//!   to do next to it ([`holds_up`]);
//! - a cell is not filled while it is the body or lifting cell of the way
//!   of work still to do ([`blocks`]).
//!
//! Then the first work still to do in the dry run's sequence can always be
//! done: its foot is there (a voxel still to remove is held up by it, a
//! cell filled before it stays filled, the intersection stays), and its
//! body and lifting cells are free (voxels removed before it in the
//! sequence are gone, cells filled after it are kept empty by the second
//! rule, the void stays empty). So no interleaving of the robots' work,
//! parallel or not, reaches a dead end; robots in the way only delay. (One
//! gap: when that first work is a filling, some robot must hold a voxel,
//! and fillings made early may have used them all; the first removal left
//! is then doable too unless its foot is a cell still to fill, which the
//! dry run only uses where additions and removals meet.
//! `tests/ways_finish.rs` runs random robots with the voxels in hand
//! counted on every test scenario.) Both rules read the cells next to the one acted on, which a robot sees, and
//! the state before the step, so two robots acting in one step keep them
//! too. (The dead-end test of `trellis_core::dead_end` over a robot's view
//! cannot: it takes clusters reaching past the view for workable, and so
//! lets pieces of a wall be left that no robot can lift out.)

use serde::{Deserialize, Serialize};
use trellis_core::{Cell, Dir};

/// How a robot acts on a cell `x`: from the foot `x - toward`, with its
/// normal `normal` (the body cell `foot + normal`, the lifting cell
/// `x + normal`).
#[derive(Clone, Copy, PartialEq, Eq, Debug, Serialize, Deserialize)]
pub struct Way {
    /// From the foot to the cell acted on.
    pub toward: Dir,
    /// The robot's normal.
    pub normal: Dir,
}

impl Way {
    /// The voxel the robot stands on to act on `x`.
    pub fn foot(self, x: Cell) -> Cell {
        x.step(self.toward.opposite())
    }

    /// The robot's body cell.
    pub fn body(self, x: Cell) -> Cell {
        self.foot(x).step(self.normal)
    }

    /// The cell the voxel passes through.
    pub fn lift(self, x: Cell) -> Cell {
        x.step(self.normal)
    }

    /// One byte: 0 is "none", so a map's per-cell array holds `Option<Way>`.
    pub fn encode(w: Option<Way>) -> u8 {
        w.map_or(0, |w| 1 + (w.toward.index() * 6 + w.normal.index()) as u8)
    }

    /// The inverse of [`Way::encode`].
    pub fn decode(b: u8) -> Option<Way> {
        let i = b.checked_sub(1)? as usize;
        Some(Way { toward: Dir::from_index(i / 6), normal: Dir::from_index(i % 6) })
    }
}

/// Whether voxel `u` is the foot of the way of some work still to do next
/// to it. `pending(x)`: whether `x` is a voxel still to remove or a cell
/// still to fill (or cannot be seen, which counts as still to do); `way`:
/// the map's way at `x`.
pub fn holds_up(u: Cell, pending: &dyn Fn(Cell) -> bool, way: &dyn Fn(Cell) -> Option<Way>) -> bool {
    u.neighbours().any(|x| way(x).is_some_and(|w| w.foot(x) == u) && pending(x))
}

/// Whether cell `a` is the body or the lifting cell of the way of some work
/// still to do (see [`holds_up`]). Those are within one cell of `a` on
/// every axis.
pub fn blocks(a: Cell, pending: &dyn Fn(Cell) -> bool, way: &dyn Fn(Cell) -> Option<Way>) -> bool {
    (-1..=1).any(|dx| {
        (-1..=1).any(|dy| {
            (-1..=1).any(|dz| {
                let x = Cell::new(a.x + dx, a.y + dy, a.z + dz);
                x != a && way(x).is_some_and(|w| w.body(x) == a || w.lift(x) == a) && pending(x)
            })
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_way_round_trips_through_its_byte() {
        assert_eq!(Way::decode(Way::encode(None)), None);
        for toward in Dir::ALL {
            for normal in toward.tangents() {
                let w = Way { toward, normal };
                assert_eq!(Way::decode(Way::encode(Some(w))), Some(w));
            }
        }
    }

    #[test]
    fn a_way_holds_its_foot_and_blocks_its_body_and_lift_while_its_work_is_left() {
        let x = Cell::new(0, 0, 0);
        let w = Way { toward: Dir::PosX, normal: Dir::PosZ };
        let way = |c: Cell| (c == x).then_some(w);
        let (left, done) = (|_: Cell| true, |_: Cell| false);
        assert!(holds_up(Cell::new(-1, 0, 0), &left, &way));
        assert!(!holds_up(Cell::new(0, -1, 0), &left, &way));
        assert!(!holds_up(Cell::new(-1, 0, 0), &done, &way));
        assert!(blocks(Cell::new(-1, 0, 1), &left, &way), "the body cell");
        assert!(blocks(Cell::new(0, 0, 1), &left, &way), "the lifting cell");
        assert!(!blocks(Cell::new(1, 0, 1), &left, &way));
        assert!(!blocks(Cell::new(0, 0, 1), &done, &way));
    }
}
