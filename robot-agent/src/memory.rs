//! A robot's short memory: where it has been, whether it is stuck, and the
//! voxels it failed to move.

use std::collections::VecDeque;
use trellis_core::{Action, Cell};

/// How many recent feet a robot remembers.
pub const VISITED: usize = 12;
/// Steps without progress before a robot flips its charge.
pub const STUCK_AFTER: u32 = 6;

/// The short memory of one robot.
#[derive(Clone, PartialEq, Eq, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Memory {
    /// The last feet, newest last.
    pub visited: VecDeque<Cell>,
    /// Steps since the field value last improved.
    pub stuck: u32,
    /// Steps left with the charge flipped (moving against the field).
    pub flipped: u32,
    /// The best field value seen since the last progress.
    pub best: u16,
    /// Whether it carried at the last step (to tell progress).
    pub carrying: bool,
    /// Cells where an attach or detach just failed, with the step to retry after.
    pub avoid: Vec<(Cell, u64)>,
    /// The action it last chose.
    pub last: Action,
}

impl Memory {
    /// How often `c` was visited recently.
    pub fn visits(&self, c: Cell) -> usize {
        self.visited.iter().filter(|&&v| v == c).count()
    }

    /// Whether acting on `c` should be avoided at step `t`.
    pub fn avoids(&self, c: Cell, t: u64) -> bool {
        self.avoid.iter().any(|&(a, until)| a == c && t < until)
    }
}
