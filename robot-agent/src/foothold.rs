//! Footholds beside failed robots: whether a live robot could stand beside
//! one at all, the work a failed robot beyond reach keeps, and the
//! temporary voxels (scaffolds) that make a foothold where none is.
//!
//! A failed robot is dealt with by a live robot whose body is next to its
//! body (`take` its voxel, `clear` it). A body needs a foot: a voxel next
//! to it. At the tip of a row already taken apart, or in a pocket, no cell
//! beside a failed robot's body has one, and the work it keeps (the voxel
//! it stands on, the cell its body is in, the voxel it holds) would wait
//! for good. A carrier that sees such a robot puts its voxel, for now, in
//! a free cell next to the lattice that gives a cell beside the failed
//! robot a foot: the scaffold ([`Scene::scaffold_goal`]); with no carrier
//! in view, an empty robot lifts a voxel for it first
//! ([`Scene::needs_borrowing`]). A scaffold in a cell still to fill stays
//! there; one in a cell of the disassembly is a voxel still to remove like
//! the others (the map ranks it, beliefs and digests carry it); one in
//! neither shape is removed before any work near it
//! ([`in_order::removal_rank`]).
//! Each is held only while it is the last foothold beside a failed robot
//! that must be dealt with ([`Scene::serves`]).

use trellis_compiler::in_order::{self, must_be_dealt_with};
use trellis_compiler::GradientMap;
pub use trellis_core::foothold::beyond_reach;
use trellis_core::foothold::{scaffold_cells, serves};
use trellis_core::front::Front;
use trellis_core::{Bounds, Cell, Lattice, Plane, Pose, Robot};

/// [`beyond_reach`] over a view: the lattice `l` as far as `seen` shows it.
pub fn out_of_reach(l: &Lattice, seen: Bounds, plane: Option<Plane>, p: Pose) -> bool {
    beyond_reach(&|c| seen.contains(c).then(|| l.contains(c)), plane, p)
}

/// What a robot knows around it, for the decisions of this module: its
/// view's lattice `l` over `seen`, the robots in view, the map and the
/// front of the order as its guidance has it.
pub struct Scene<'a> {
    /// The map.
    pub map: &'a GradientMap,
    /// The view's voxels.
    pub l: &'a Lattice,
    /// The view's window.
    pub seen: Bounds,
    /// The robots in view (the robot itself not among them).
    pub robots: &'a [Robot],
    /// The front of the order.
    pub front: Front,
}

impl Scene<'_> {
    /// Whether cell `c` holds a voxel, as far as the robot can tell: in
    /// view, what it sees; past it, the intersection's voxels are there,
    /// the void's cells empty, and of the cells still to move those before
    /// the front are done (the front is the lowest rank still to do); only
    /// the rest is unknown (`None`).
    pub fn known(&self, c: Cell) -> Option<bool> {
        let map = self.map;
        if self.seen.contains(c) {
            Some(self.l.contains(c))
        } else if map.is_intersection(c) {
            Some(true)
        } else if map.is_disassembly(c) {
            (map.remove_rank(c) < self.front.remove).then_some(false)
        } else if map.is_assembly(c) {
            (map.add_rank(c) < self.front.add).then_some(true)
        } else {
            Some(false)
        }
    }

    /// [`beyond_reach`] by what the robot knows ([`Scene::known`]).
    pub fn beyond_reach(&self, p: Pose) -> bool {
        beyond_reach(&|c| self.known(c), self.map.plane, p)
    }

    fn occupied(&self, c: Cell) -> bool {
        self.robots.iter().any(|r| r.body() == c)
    }

    /// The failed robots in view that must be dealt with and are out of
    /// reach: the ones a scaffold is for.
    pub fn stranded(&self) -> impl Iterator<Item = &Robot> + '_ {
        self.robots.iter().filter(|o| must_be_dealt_with(self.map, self.l, o) && self.beyond_reach(o.pose))
    }

    /// The cells where a voxel would give a foot to a cell beside the body
    /// of failed robot `o`: free cells inside the bounds and the view, next
    /// to a voxel (so that a robot can attach there and the lattice stays
    /// connected), in no robot's body. Sorted.
    pub fn scaffolds_for(&self, o: &Robot) -> Vec<Cell> {
        let map = self.map;
        let free =
            |c: Cell| self.seen.contains(c) && map.bounds.contains(c) && !self.l.contains(c) && !self.occupied(c);
        scaffold_cells(o.body(), map.plane, &free, &|x| self.l.contains(x))
    }

    /// The scaffold a carrying robot at `from` makes for: of the cells of
    /// [`Scene::scaffolds_for`] a failed robot in view that must be dealt
    /// with and is out of reach, whose filling the way rules allow
    /// (`allowed`), a cell still to fill first (the voxel is then where it
    /// belongs for good), then the nearest, then the lowest.
    pub fn scaffold_goal(&self, from: Cell, allowed: &dyn Fn(Cell) -> bool) -> Option<Cell> {
        self.scaffolds(allowed).min_by_key(|&s| (!self.map.is_assembly(s), (s - from).manhattan(), s))
    }

    /// Every cell of [`Scene::scaffolds_for`] a robot of
    /// [`Scene::stranded`] whose filling `allowed` allows.
    fn scaffolds<'s>(&'s self, allowed: &'s dyn Fn(Cell) -> bool) -> impl Iterator<Item = Cell> + 's {
        self.stranded().flat_map(|o| self.scaffolds_for(o)).filter(move |&s| allowed(s))
    }

    /// Whether an empty robot lifts a voxel to make a scaffold of it
    /// (borrows it): a scaffold could be placed for a failed robot in view,
    /// and no live robot in view carries a voxel that could be it.
    pub fn needs_borrowing(&self, allowed: &dyn Fn(Cell) -> bool) -> bool {
        !self.robots.iter().any(|r| r.carrying && !r.failed) && self.scaffolds(allowed).next().is_some()
    }

    /// Whether a carrying robot puts its voxel down out of order, where the
    /// way rules let it, so that its hands are free: a failed robot in view
    /// that holds a voxel could be reached, and no live robot in view has
    /// empty hands to take it. (With every live robot carrying, failed
    /// carriers in the cells still to fill kept the fill work from going
    /// on, and the swarm stood still for good.)
    pub fn needs_unloading(&self) -> bool {
        !self.robots.iter().any(|r| !r.carrying && !r.failed)
            && self.robots.iter().any(|o| o.failed && o.carrying && !self.beyond_reach(o.pose))
    }

    /// Whether voxel `c` may be borrowed for a scaffold: not of the
    /// intersection (an intersection cell is never work to fill again), no
    /// failed robot's foot, not a foothold beside a failed robot
    /// ([`Scene::serves`]), and its removal proven to keep the view's
    /// lattice connected. A voxel of the target so borrowed is a cell to
    /// fill again, by its rank.
    pub fn may_borrow(&self, c: Cell) -> bool {
        let under_failed = self.robots.iter().any(|o| o.failed && o.pose.foot == c);
        if self.map.is_intersection(c) || under_failed || self.serves(c) {
            return false;
        }
        let mut after = self.l.clone();
        after.remove(c);
        trellis_core::connectivity::proven_connected_nearby(&after, &[c])
    }

    /// Whether voxel `c` is the last foothold beside a failed robot in
    /// view that must be dealt with: without it, that robot would be out
    /// of reach. Such a voxel stays until the robot is dealt with.
    pub fn serves(&self, c: Cell) -> bool {
        let known = |x: Cell| self.known(x);
        let dealt_with = |o: &&Robot| must_be_dealt_with(self.map, self.l, o);
        self.robots.iter().filter(dealt_with).any(|o| serves(&known, self.map.plane, o.pose, c))
    }

    /// The work failed robots in view that are out of reach keep
    /// ([`in_order::kept_work`]).
    pub fn kept_work(&self) -> Vec<Cell> {
        in_order::kept_work(self.map, &|c| self.known(c), self.robots.iter().filter(|o| o.failed).map(|o| o.pose))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use trellis_core::Dir;

    #[test]
    fn the_outer_face_of_a_lone_protrusion_is_out_of_reach_and_the_faces_beside_it_are_not() {
        // A 3 x 3 wall at x = 0 with one voxel sticking out at [-1, 0, 0].
        let seen = Bounds::new(Cell::new(-5, -5, -5), Cell::new(5, 5, 5));
        let mut l = Lattice::new(seen.grown(1));
        for y in -1..=1 {
            for z in -1..=1 {
                l.insert(Cell::new(0, y, z));
            }
        }
        l.insert(Cell::new(-1, 0, 0));
        let tip = Pose::new(Cell::new(-1, 0, 0), Dir::NegX);
        assert!(out_of_reach(&l, seen, None, tip));
        // Its side faces touch bodies on the wall's face.
        assert!(!out_of_reach(&l, seen, None, Pose::new(Cell::new(-1, 0, 0), Dir::PosY)));
        assert!(!out_of_reach(&l, seen, None, Pose::new(Cell::new(0, 1, 0), Dir::NegX)));
        // Beyond the view, a cell counts as a foothold.
        let small = Bounds::new(Cell::new(-3, -1, -1), Cell::new(-1, 1, 1));
        assert!(!out_of_reach(&l, small, None, tip));
    }
}
