//! Getting out of the way: the work neighbours are about to do, and the
//! short walk out of the cells that block it.
//!
//! A robot in a pose to act on work sees the cells that must stay clear for
//! it: the lifting cell, and the voxel itself (a robot on it keeps it from
//! being lifted, docs/model.md rule 6) or the cell (a body there keeps it from
//! being filled, rule 5). A robot can block such work for good: an empty
//! robot on the last voxel to remove, or a parked robot in a pit still to
//! fill, where every single move keeps the body in the pit (they are all
//! concave), so that a one-move lookahead never sees the way out; hence a
//! short walk, not a step.

use std::collections::VecDeque;
use trellis_compiler::in_order::removal_rank;
use trellis_compiler::GradientMap;
use trellis_core::{Bounds, Cell, Lattice, MoveGraph, Pose};
use trellis_wire::view::View;

/// How many moves an escape may take. The search stays within the view
/// (beyond it the lattice is unknown), so this only bounds its cost.
const ESCAPE_DEPTH: u16 = 8;

/// Work that a robot in view is in a pose to do now.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Claim {
    /// The voxel to remove or the cell to fill.
    pub work: Cell,
    /// Where the voxel is lifted out or lowered in.
    pub lift: Cell,
    /// A removal (else a filling).
    pub removal: bool,
}

impl Claim {
    /// Whether a robot in pose `p` keeps this work from being done: its
    /// body in the lifting cell, and its foot on the voxel (rule 6 keeps it
    /// from being lifted) or its body in the cell (an attach there would
    /// break rule 5).
    pub fn blocked_by(&self, p: Pose) -> bool {
        p.body() == self.lift || if self.removal { p.foot == self.work } else { p.body() == self.work }
    }
}

/// The work that the other live robots in view could do from where they
/// stand, of the cells `next` (the work next in order in view). Whether
/// the neighbour's own safety check (`crate::safety`) would let
/// it is not asked: a robot may step out of the way of work that waits.
pub fn claims(view: &View, l: &Lattice, map: &GradientMap, next: &[Cell]) -> Vec<Claim> {
    let mut out = Vec::new();
    for o in view.robots.iter().filter(|o| !o.failed) {
        let n = o.pose.normal;
        for d in o.pose.directions(map.plane) {
            let work = o.pose.foot.step(d);
            let lift = work.step(n);
            if !next.contains(&work) || l.contains(lift) {
                continue;
            }
            let removal = l.contains(work);
            let able = if removal {
                !o.carrying && removal_rank(map, work).is_some()
            } else {
                o.carrying && map.is_assembly(work)
            };
            if able {
                out.push(Claim { work, lift, removal });
            }
        }
    }
    out
}

/// The least number of moves from `start` to a pose that is not `bad`,
/// walking only on voxels of `l` within `window` and never into a body cell
/// that is `occupied`; `None` when none is within `ESCAPE_DEPTH`.
///
/// Written out rather than with [`trellis_core::bfs::Bfs`]: within
/// `ESCAPE_DEPTH` moves it sees a few dozen poses, which a list holds for
/// less than setting up a dense array over every face of the bounds; and
/// it ends at the first pose that is not bad, as it is found.
pub fn moves_out(
    start: Pose,
    l: &Lattice,
    window: &Bounds,
    plane: Option<trellis_core::Plane>,
    occupied: &dyn Fn(Cell) -> bool,
    bad: &dyn Fn(Pose) -> bool,
) -> Option<u16> {
    if !bad(start) {
        return Some(0);
    }
    let graph = MoveGraph::new(plane, *window);
    let mut seen = vec![start];
    let mut queue = VecDeque::from([(start, 0u16)]);
    while let Some((p, k)) = queue.pop_front() {
        if k == ESCAPE_DEPTH {
            continue;
        }
        for q in graph.next(l, p) {
            if occupied(q.body()) || seen.contains(&q) {
                continue;
            }
            if !bad(q) {
                return Some(k + 1);
            }
            seen.push(q);
            queue.push_back((q, k + 1));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use trellis_core::Dir;

    /// A pit: a cell walled on five sides, open toward +x. A robot with its
    /// body in it needs two moves to get its body out.
    #[test]
    fn the_way_out_of_a_pit_takes_two_moves_and_no_single_move_leaves_it() {
        let b = Bounds::new(Cell::new(-3, -3, -3), Cell::new(3, 3, 3));
        let mut l = Lattice::new(b);
        for x in -2..=0 {
            for y in -1..=1 {
                for z in -1..=1 {
                    l.insert(Cell::new(x, y, z));
                }
            }
        }
        let pit = Cell::new(0, 0, 0);
        l.remove(pit);
        let start = Pose::new(Cell::new(-1, 0, 0), Dir::PosX);
        assert_eq!(start.body(), pit);
        let bad = |p: Pose| p.body() == pit;
        let none = |_: Cell| false;
        for m in start.all_moves(&l, None) {
            assert_eq!(m.to.body(), pit, "every single move keeps the body in the pit");
        }
        assert_eq!(moves_out(start, &l, &b, None, &none, &bad), Some(2));
        // With the mouth of the pit taken by robots on every side, there is no way out.
        let mouth = |c: Cell| c.x == 1;
        assert_eq!(moves_out(start, &l, &b, None, &mouth, &bad), None);
    }

    #[test]
    fn a_removal_is_blocked_by_a_robot_on_the_voxel_or_in_the_lifting_cell() {
        let c = Claim { work: Cell::new(0, 0, 0), lift: Cell::new(0, 0, 1), removal: true };
        assert!(c.blocked_by(Pose::new(Cell::new(0, 0, 0), Dir::PosY)));
        assert!(c.blocked_by(Pose::new(Cell::new(1, 0, 1), Dir::NegX)));
        assert!(!c.blocked_by(Pose::new(Cell::new(1, 0, 0), Dir::PosZ)));
        let f = Claim { work: Cell::new(0, 0, 0), lift: Cell::new(0, 0, 1), removal: false };
        assert!(f.blocked_by(Pose::new(Cell::new(-1, 0, 0), Dir::PosX)));
        assert!(!f.blocked_by(Pose::new(Cell::new(0, 0, -1), Dir::PosX)));
    }
}
