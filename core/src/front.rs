//! Where the compiler's order stands (the oracle's guidance carries it, a
//! robot's belief keeps its own), and the sentinels of ranks and
//! distances that the compiler's map and the wire share.

use serde::{Deserialize, Serialize};

/// The rank of a cell that is not work of its kind, or of no work left.
pub const NO_RANK: u32 = u32::MAX;

/// The distance of a face no field reaches.
pub const FAR: u16 = u16::MAX;

/// Where the compiler's order stands globally: the lowest rank still to
/// remove and the lowest still to fill ([`NO_RANK`] when none is left),
/// and, for each, the rank past the window of work robots may do now:
/// the first `window` voxels (cells) still to do in rank order.
///
/// The window starts at the number of robots: one robot then follows the
/// compiler's checked sequence exactly, and a swarm has about one piece of
/// work each. (What follows is said of the oracle's window; a robot's
/// belief applies the same rules to what it knows, `trellis_robot_agent::belief`.)
/// It counts the work still to do, not ranks from the front: a window of
/// ranks from the lowest left holds a large swarm to the few voxels near
/// one straggler, which they then crowd around. The authority widens it
/// when no voxel has moved for a while: robots that worked out of order
/// can leave work in the window that only work past it can free, while
/// without a window a lone robot can take work that deadlocks it.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Serialize, Deserialize)]
pub struct Front {
    /// The lowest removal rank whose voxel is still there.
    pub remove: u32,
    /// The lowest addition rank whose cell is still empty.
    pub add: u32,
    /// The first removal rank past the window.
    pub remove_end: u32,
    /// The first addition rank past the window.
    pub add_end: u32,
}

impl Front {
    /// Every rank in the window.
    pub const ALL: Front = Front { remove: 0, add: 0, remove_end: NO_RANK, add_end: NO_RANK };

    /// Whether removal rank `k` is within the window.
    pub fn may_remove(&self, k: u32) -> bool {
        k != NO_RANK && k >= self.remove && k < self.remove_end
    }

    /// Whether addition rank `k` is within the window.
    pub fn may_add(&self, k: u32) -> bool {
        k != NO_RANK && k >= self.add && k < self.add_end
    }
}
