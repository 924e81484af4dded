//! The parameters of a swarm run, whichever runtime runs it: the
//! in-process simulator (`trellis-simulator`), the lattice-server of a
//! process run, and the command lines that parse into them
//! (`args`, with the `process` feature).

use trellis_core::{FailureRates, Information, Liar, RobotId};

/// The step limit of a run when told none.
pub const DEFAULT_MAX_STEPS: u64 = 100_000;

/// Steps without a voxel moved after which a run stops as deadlocked,
/// when told nothing.
pub const DEFAULT_STALL_STEPS: u64 = 3_000;

/// How far robots' messages carry under gossip when told nothing (L∞
/// between body cells).
pub const DEFAULT_COMM_RADIUS: i32 = 4;

/// The largest view radius a run takes.
pub const MAX_RADIUS: i32 = 8;

/// The parameters of a swarm run, whichever runtime runs it (the options
/// of `trellis simulate`, `trellis run` and the lattice-server,
/// `crate::args::SimArgs`, are parsed into it).
#[derive(Clone, Debug)]
pub struct SimParams {
    /// The run's seed (robot generators and failure draws).
    pub seed: u64,
    /// Simulated failure rates.
    pub failures: FailureRates,
    /// Stop after this many steps.
    pub max_steps: u64,
    /// Stop (deadlock) when no voxel moved for this many steps.
    pub stall_steps: u64,
    /// The robots' view radius.
    pub radius: i32,
    /// What robots may know beyond their views.
    pub information: Information,
    /// How far robots' messages carry under gossip: L∞ between body cells.
    pub comm_radius: i32,
    /// Robots that fail at the start of a given step, as (robot, step): in
    /// one process, what killing the robot's agent is to a swarm of
    /// processes (`trellis simulate --kill`; a process run kills for real):
    /// the robot says nothing in that step's round 1, and fails in it.
    pub kills: Vec<(RobotId, u64)>,
    /// Robots whose digests lie (`trellis_robot_agent::liar` tells the
    /// lie); their moves stay honest.
    pub liars: Vec<Liar>,
    /// Whether the robots' own fields are repaired from their last ones
    /// where they can be rather than searched afresh: the same fields and
    /// trace either way, at another cost (`trellis bench simulate
    /// --repair-fields`); the in-process simulator's alone, not in the
    /// trace.
    pub repair_fields: bool,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            seed: 0,
            failures: FailureRates::none(),
            max_steps: DEFAULT_MAX_STEPS,
            stall_steps: DEFAULT_STALL_STEPS,
            radius: trellis_wire::view::DEFAULT_RADIUS,
            information: Information::Gossip,
            comm_radius: DEFAULT_COMM_RADIUS,
            kills: Vec::new(),
            liars: Vec::new(),
            repair_fields: false,
        }
    }
}

impl SimParams {
    /// Checks the options that depend on each other.
    pub fn check(&self) -> Result<(), String> {
        if self.radius < 1 {
            return Err(format!("--radius {}: a robot senses at least the cells next to it", self.radius));
        }
        let max = trellis_wire::gossip::MAX_COMM_RADIUS;
        if !(0..=max).contains(&self.comm_radius) {
            return Err(format!("--comm-radius {}: between 0 and {max} cells", self.comm_radius));
        }
        if self.radius > MAX_RADIUS {
            return Err(format!("--radius {}: at most {MAX_RADIUS} cells", self.radius));
        }
        Ok(())
    }
}
