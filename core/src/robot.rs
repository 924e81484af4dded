//! Robots and their poses on exposed faces.

use crate::cell::{Cell, Dir};
use crate::lattice::Lattice;
use serde::{Deserialize, Serialize};

/// A robot's unique identifier.
pub type RobotId = u32;

/// Where a robot stands: on the face of `foot` that looks toward `normal`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, Serialize, Deserialize)]
pub struct Pose {
    /// The voxel the robot stands on.
    pub foot: Cell,
    /// The face it stands on.
    pub normal: Dir,
}

impl Pose {
    /// The pose `(foot, normal)`.
    pub fn new(foot: Cell, normal: Dir) -> Self {
        Pose { foot, normal }
    }

    /// Every pose from which a robot could act on cell `c` (detach the
    /// voxel there, or attach into it) by docs/model.md's geometry, with the
    /// direction `d` of the action: the foot `c - d`, the normal `⊥ d`,
    /// both in `plane`. Whether the foot, the body and the lifting cell
    /// `c + normal` are as the action needs is the caller's to check.
    pub fn acting_on(c: Cell, plane: Option<crate::Plane>) -> impl Iterator<Item = (Dir, Pose)> {
        Self::feet_acting_on(c, plane)
            .flat_map(move |(d, foot)| Pose::new(foot, d).directions(plane).map(move |n| (d, Pose::new(foot, n))))
    }

    /// The feet of [`Pose::acting_on`], each once, with the direction of
    /// the action: a caller that checks the foot first checks it once for
    /// its four normals, which are the foot's pose toward `d`'s
    /// [`directions`](Pose::directions).
    #[inline]
    pub fn feet_acting_on(c: Cell, plane: Option<crate::Plane>) -> impl Iterator<Item = (Dir, Cell)> {
        Dir::ALL
            .into_iter()
            .filter(move |&d| plane.is_none_or(|p| p.contains(d)))
            .map(move |d| (d, c.step(d.opposite())))
    }

    /// The directions a robot in this pose moves, lifts and fills toward
    /// (docs/model.md): the tangents of its normal, those in `plane` when
    /// the run has one (rule 10).
    #[inline]
    pub fn directions(&self, plane: Option<crate::Plane>) -> impl Iterator<Item = Dir> {
        self.normal.tangents().into_iter().filter(move |&d| plane.is_none_or(|p| p.contains(d)))
    }

    /// The cell the robot's body occupies, `foot + normal`.
    #[inline]
    pub fn body(&self) -> Cell {
        self.foot.step(self.normal)
    }

    /// Valid in `l`: the foot holds a voxel and the body cell holds none.
    #[inline]
    pub fn is_valid_in(&self, l: &Lattice) -> bool {
        l.contains(self.foot) && !l.contains(self.body())
    }

    /// The pose after `move d` in `l` (docs/model.md: concave, flat, convex, in that order).
    /// `d` must be perpendicular to the normal.
    #[inline]
    pub fn moved(&self, d: Dir, l: &Lattice) -> (Pose, MoveKind) {
        let p = self.foot;
        let n = self.normal;
        let up_d = p.step(n).step(d);
        if l.contains(up_d) {
            (Pose::new(up_d, d.opposite()), MoveKind::Concave)
        } else if l.contains(p.step(d)) {
            (Pose::new(p.step(d), n), MoveKind::Flat)
        } else {
            (Pose::new(p, d), MoveKind::Convex)
        }
    }
}

/// Which of the three cases a move resolved to.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum MoveKind {
    /// Climbing onto the wall in front.
    Concave,
    /// Along the same plane of faces.
    Flat,
    /// Around the edge of the foot voxel.
    Convex,
}

/// One robot of a configuration.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, Serialize, Deserialize)]
pub struct Robot {
    /// Unique id.
    pub id: RobotId,
    /// Where it stands.
    pub pose: Pose,
    /// Whether it carries a voxel.
    pub carrying: bool,
    /// Whether it has failed (then it only waits, an obstacle).
    pub failed: bool,
}

impl Robot {
    /// A live robot.
    pub fn new(id: RobotId, pose: Pose, carrying: bool) -> Self {
        Robot { id, pose, carrying, failed: false }
    }

    /// Its body cell.
    #[inline]
    pub fn body(&self) -> Cell {
        self.pose.body()
    }
}
