//! The live guide: the map's distance fields recomputed over the current
//! lattice, toward the work that is next in a window of the order.
//!
//! The map's fields are compiled once, toward every voxel still to move at
//! the start, including the ones already moved later: on a large
//! structure a robot following them arrives where the work was, sees
//! nothing left in its small view, and has no direction. Under the oracle
//! baseline (`--information oracle`) the lattice-server recomputes these
//! fields over the whole configuration toward what is left, step by step,
//! and hands each robot the values at the faces it can reach next; the
//! robots' own guide (`trellis_robot_agent::own_guide`) applies the same
//! rule to what each robot believes.

use trellis_compiler::fields::{face_bfs_from, FAR};
use trellis_compiler::in_order::next_in_order;
use trellis_compiler::GradientMap;
use trellis_core::front::Front;
use trellis_core::{Cell, Dir, Lattice, Pose};

/// The live fields over one lattice.
#[derive(Clone, Debug)]
pub struct Guide {
    /// The lattice the fields were computed over (for face indices).
    lattice: Lattice,
    /// Per face: moves to the nearest face from which a voxel next in the
    /// removal order can be detached (or a failed robot taken from or cleared).
    to_d: Vec<u16>,
    /// Per face: moves to the nearest face from which a cell next in the
    /// addition order can be filled.
    to_a: Vec<u16>,
}

impl Guide {
    /// The fields over `l`, toward the voxels and the empty cells that are
    /// next in the order ([`next_in_order`]: in the front's window, none
    /// lower-ranked left near them) and the bodies next to the cells in
    /// `stranded` (the bodies of failed robots that hold a voxel or block
    /// work: the ones a neighbour must take a voxel from or clear). Work of
    /// the window that must still wait is no source: leading robots to it
    /// brings them where they can do nothing.
    /// `work`: the window's voxels still to remove and cells still to fill
    /// (no other cell is next in the order), from which the sources are
    /// found, instead of testing every face of the lattice for being one
    /// (most of a step on a large structure).
    /// `obstacles`: the body cells of failed robots (sorted), which the
    /// fields lead around: led through one, a carrier can walk into a
    /// failed robot on the only edge the field shows, back and forth, while
    /// the way around the other side is open.
    /// `kept`: the work failed robots beyond reach keep
    /// (`trellis_compiler::in_order::kept_work`).
    pub fn build(
        map: &GradientMap,
        l: &Lattice,
        front: Front,
        stranded: &[Cell],
        work: &[Cell],
        obstacles: &[Cell],
        kept: &[Cell],
    ) -> Self {
        let filled = |c: Cell| Some(l.contains(c));
        // The faces from which `c` can be acted on, lifting through a free
        // cell (the foot and the body are checked by the search).
        let acting =
            |c: Cell| Pose::acting_on(c, map.plane).map(|(_, p)| p).filter(move |p| !l.contains(c.step(p.normal)));
        let next = |removal: bool| {
            work.iter()
                .copied()
                .filter(move |&c| l.contains(c) == removal && next_in_order(map, front, &filled, kept, c, removal))
        };
        let beside = stranded
            .iter()
            .flat_map(|s| s.neighbours())
            .flat_map(|b| Dir::ALL.into_iter().map(move |n| Pose::new(b.step(n.opposite()), n)));
        // The two searches are independent: one core each.
        let (to_d, to_a) = std::thread::scope(|scope| {
            let to_a = scope.spawn(|| face_bfs_from(l, map.plane, next(false).flat_map(acting), obstacles));
            let to_d = face_bfs_from(l, map.plane, next(true).flat_map(acting).chain(beside), obstacles);
            (to_d, to_a.join().expect("the guide's search does not panic"))
        });
        Guide { lattice: Lattice::new(*l.bounds()), to_d, to_a }
    }

    /// The (removal, addition) distances at face `p` (`FAR` where unknown).
    pub fn at(&self, p: Pose) -> (u16, u16) {
        match self.lattice.pose_index(p) {
            Some(i) => (self.to_d[i], self.to_a[i]),
            None => (FAR, FAR),
        }
    }
}
