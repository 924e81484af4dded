//! The news robots tell each other: a digest of what each learned, relayed
//! hop by hop among robots within the communication range.
//!
//! Everything an honest digest says is monotone under the swarm's policy:
//! a voxel to remove is detached once and a cell to fill filled once (the
//! policy acts on nothing else), and a failed robot only goes from holding
//! a voxel to empty to cleared. So honest news never conflicts, and the
//! order in which digests arrive does not matter. A digest is still a
//! claim, not a truth: each fact names the robot that saw it (its
//! originator), which relays keep, so that a belief can weigh it by who
//! said it, and each digest names the robots its sender caught lying
//! (docs/security.md, "Robots that lie").

use serde::{Deserialize, Serialize};
use trellis_core::{Bounds, Cell, Pose, RobotId};

/// The most work items one digest reports done.
pub const MAX_DONE: usize = 32;

/// The most failed robots one digest reports.
pub const MAX_FAILED: usize = 8;

/// The most robots one digest accuses.
pub const MAX_ACCUSED: usize = 8;

/// The most bytes a digest encodes to (bincode, standard config). A
/// sender fills its digest up to it, what does not fit waiting for the
/// next, and a receiver refuses a digest past it, so it holds whatever the
/// structure. It is what [`MAX_DONE`] bare cells of the largest coordinates
/// (15 bytes each) and [`MAX_FAILED`] robot facts without originators (24)
/// take with two lengths: with the coordinates and ids of a structure of
/// up to 125 cells a side and 250 robots (a claim of 4 bytes), the caps on
/// counts bind long before it does.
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
    /// The robot that saw it so.
    pub origin: RobotId,
}

/// A claim that a work item is done: its cell, and the robot that saw it.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Serialize, Deserialize)]
pub struct Claim {
    /// The work item's cell.
    pub cell: Cell,
    /// The robot that saw it done.
    pub origin: RobotId,
}

/// One robot's news of one step, sent with its round-1 intent.
#[derive(Clone, PartialEq, Eq, Debug, Default, Serialize, Deserialize)]
pub struct Digest {
    /// Work found done: voxels found removed, cells found filled.
    pub done: Vec<Claim>,
    /// Failed robots, as far as they have been dealt with.
    pub failed: Vec<FailedFact>,
    /// Robots whose claims the sender's own sensing found false.
    pub accused: Vec<RobotId>,
}

impl Digest {
    /// Whether there is no news.
    pub fn is_empty(&self) -> bool {
        self.done.is_empty() && self.failed.is_empty() && self.accused.is_empty()
    }

    /// Checks a digest from the network: within the caps and
    /// [`MAX_DIGEST_BYTES`], every cell one of
    /// the map's work items (`is_work`), every robot it names (failed,
    /// originators, accused) one of the run's (`is_robot`) and every pose
    /// within `bounds`.
    pub fn check(
        &self,
        is_work: impl Fn(Cell) -> bool,
        is_robot: impl Fn(RobotId) -> bool,
        bounds: &Bounds,
    ) -> Result<(), String> {
        if self.done.len() > MAX_DONE || self.failed.len() > MAX_FAILED || self.accused.len() > MAX_ACCUSED {
            return Err(format!(
                "digest of {} cells, {} robots and {} accused exceeds the caps of {MAX_DONE}, {MAX_FAILED} and \
                 {MAX_ACCUSED}",
                self.done.len(),
                self.failed.len(),
                self.accused.len()
            ));
        }
        let bytes = crate::msg::encoded_len(self);
        if bytes > MAX_DIGEST_BYTES {
            return Err(format!("digest of {bytes} bytes exceeds the bound of {MAX_DIGEST_BYTES}"));
        }
        if let Some(c) = self.done.iter().find(|c| !is_work(c.cell)) {
            return Err(format!("digest: cell {} is not work of this map", c.cell));
        }
        if let Some(f) = self.failed.iter().find(|f| !is_robot(f.id)) {
            return Err(format!("digest: failed robot {} is no robot of this run", f.id));
        }
        let origins = self.done.iter().map(|c| c.origin).chain(self.failed.iter().map(|f| f.origin));
        if let Some(o) = origins.chain(self.accused.iter().copied()).find(|&o| !is_robot(o)) {
            return Err(format!("digest: robot {o} is no robot of this run"));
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
