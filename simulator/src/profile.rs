//! Where a simulated step's time goes, by stage: wall-clock time of each
//! stage of the step loop (all threads at once), and the robots' own time
//! in their minds summed over robots (the CPU time the decisions took, on
//! whichever threads). A measurement for `trellis bench simulate
//! --profile`, not part of a run's result: the trace does not hold it.

use std::time::{Duration, Instant};
use trellis_robot_agent::mind::MindTimes;

/// The time of a run's stages.
#[derive(Clone, Copy, Debug, Default)]
pub struct Profile {
    /// The authority's views and messages for the step.
    pub views: Duration,
    /// Round 1: the robots' beliefs, guides and proposals.
    pub propose: Duration,
    /// Round 2: each robot's final action from its neighbours' intents.
    pub resolve: Duration,
    /// The digests delivered to the robots that hear them.
    pub deliver: Duration,
    /// The authority's arbitration and the step applied.
    pub commit: Duration,
    /// The robots' memories of what their actions did, and the robots
    /// cleared off the structure.
    pub observe: Duration,
    /// Within round 1, the robots' own time, summed over robots.
    pub minds: MindTimes,
}

/// Runs `f`, adding the time it took to `slot`.
pub fn timed<R>(slot: &mut Duration, f: impl FnOnce() -> R) -> R {
    let t = Instant::now();
    let r = f();
    *slot += t.elapsed();
    r
}
