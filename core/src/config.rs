//! A configuration: the lattice and the robots at one time step.

use crate::lattice::Lattice;
use crate::robot::{Robot, RobotId};

/// The state of the lattice and the robots at one time step.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub struct Configuration {
    /// The voxels.
    pub lattice: Lattice,
    /// The robots, sorted by id (ids are unique).
    robots: Vec<Robot>,
}

impl Configuration {
    /// A configuration; the robots are sorted by id. Ids must be unique (the
    /// scenario loader checks that).
    pub fn new(lattice: Lattice, mut robots: Vec<Robot>) -> Self {
        robots.sort_by_key(|r| r.id);
        Configuration { lattice, robots }
    }

    /// The robots, sorted by id.
    pub fn robots(&self) -> &[Robot] {
        &self.robots
    }

    /// Mutable access to the robots (sorted by id; do not change ids).
    pub fn robots_mut(&mut self) -> &mut [Robot] {
        &mut self.robots
    }

    /// Keeps the robots for which `keep` is true (in id order): a cleared
    /// robot leaves the run for good.
    pub fn retain_robots(&mut self, keep: impl FnMut(&Robot) -> bool) {
        self.robots.retain(keep);
    }

    /// Index of robot `id` in `robots()`.
    #[inline]
    pub fn robot_index(&self, id: RobotId) -> Option<usize> {
        // Ids are usually 0..n, so try the direct slot first.
        if let Some(r) = self.robots.get(id as usize) {
            if r.id == id {
                return Some(id as usize);
            }
        }
        self.robots.binary_search_by_key(&id, |r| r.id).ok()
    }

    /// Robot `id`.
    pub fn robot(&self, id: RobotId) -> Option<&Robot> {
        self.robot_index(id).map(|i| &self.robots[i])
    }

    /// Number of voxels carried by robots.
    pub fn carried(&self) -> usize {
        self.robots.iter().filter(|r| r.carrying).count()
    }

    /// Voxels in the lattice plus carried voxels (conserved by every legal step).
    pub fn voxel_total(&self) -> usize {
        self.lattice.len() + self.carried()
    }

    /// Complete: the lattice equals the target and no robot carries a voxel.
    pub fn is_complete(&self, target: &Lattice) -> bool {
        self.lattice.len() == target.len()
            && self.lattice.words() == target.words()
            && !self.robots.iter().any(|r| r.carrying)
    }
}
