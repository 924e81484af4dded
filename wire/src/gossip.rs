//! The news robots tell each other: a digest of what each learned, relayed
//! hop by hop among robots within the communication range.
//!
//! Everything a digest says is monotone under the swarm's policy: a voxel
//! to remove is detached once and a cell to fill filled once (the policy
//! acts on nothing else), and a failed robot only goes from holding a
//! voxel to empty to cleared. So news never conflicts, a belief is the
//! union of what was seen and heard, and the order in which digests arrive
//! does not matter.

use serde::{Deserialize, Serialize};
use trellis_core::{Bounds, Cell, Pose, RobotId};

/// The most work items one digest reports done.
pub const MAX_DONE: usize = 32;

/// The most failed robots one digest reports.
pub const MAX_FAILED: usize = 8;

/// The bound on a digest's encoded size (bincode, standard config), which
/// holds whatever the structure: [`MAX_DONE`] cells of at most 15 bytes
/// (three varints), [`MAX_FAILED`] robot facts of at most 24 bytes and two
/// lengths (a test checks the largest digest against it).
pub const MAX_DIGEST_BYTES: usize = 2 + MAX_DONE * 15 + MAX_FAILED * 24;

/// How far a failed robot has been dealt with.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Debug, Serialize, Deserialize)]
pub enum Stranded {
    /// It still holds a voxel.
    Holding,
    /// It holds none; it is still on the structure.
    Empty,
    /// It was cleared off the structure.
    Cleared,
}

/// What is known of a failed robot.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Serialize, Deserialize)]
pub struct FailedFact {
    /// The robot.
    pub id: RobotId,
    /// Where it failed (a failed robot never moves).
    pub pose: Pose,
    /// How far it has been dealt with.
    pub state: Stranded,
}

/// One robot's news of one step, sent with its round-1 intent.
#[derive(Clone, PartialEq, Eq, Debug, Default, Serialize, Deserialize)]
pub struct Digest {
    /// Work found done: voxels found removed, cells found filled.
    pub done: Vec<Cell>,
    /// Failed robots, as far as they have been dealt with.
    pub failed: Vec<FailedFact>,
}

impl Digest {
    /// Whether there is no news.
    pub fn is_empty(&self) -> bool {
        self.done.is_empty() && self.failed.is_empty()
    }

    /// Checks a digest from the network: within the caps, every cell one of
    /// the map's work items (`is_work`), every failed robot one of the
    /// run's (`is_robot`) and its pose within `bounds`.
    pub fn check(
        &self,
        is_work: impl Fn(Cell) -> bool,
        is_robot: impl Fn(RobotId) -> bool,
        bounds: &Bounds,
    ) -> Result<(), String> {
        if self.done.len() > MAX_DONE || self.failed.len() > MAX_FAILED {
            return Err(format!(
                "digest of {} cells and {} robots exceeds the caps of {MAX_DONE} and {MAX_FAILED}",
                self.done.len(),
                self.failed.len()
            ));
        }
        if let Some(c) = self.done.iter().find(|c| !is_work(**c)) {
            return Err(format!("digest: cell {c} is not work of this map"));
        }
        if let Some(f) = self.failed.iter().find(|f| !is_robot(f.id)) {
            return Err(format!("digest: failed robot {} is no robot of this run", f.id));
        }
        if let Some(f) = self.failed.iter().find(|f| !bounds.contains(f.pose.foot) || !bounds.contains(f.pose.body())) {
            return Err(format!("digest: failed robot {} stands outside the map's bounds", f.id));
        }
        Ok(())
    }
}

/// The largest communication range a run takes (L∞ between body cells):
/// it bounds the robots one robot hears, and so the digests it takes in
/// per step.
pub const MAX_COMM_RADIUS: i32 = 8;

/// Round 1 between agents, on the sender's zone key: its proposal's first
/// choice and its digest.
#[derive(Clone, PartialEq, Eq, Debug, Serialize, Deserialize)]
pub struct Round1Msg {
    /// The step.
    pub t: u64,
    /// Who.
    pub robot: RobotId,
    /// Its first choice.
    pub action: trellis_core::Action,
    /// Its news.
    pub news: Digest,
}
