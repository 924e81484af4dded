//! The run metrics of docs/model.md, accumulated step by step.

use crate::step::StepStats;
use crate::trace::Summary;

/// Accumulates the metrics of a run; every runtime and the validator use it,
/// so they all count the same way.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub struct Metrics {
    /// Steps taken.
    pub steps: u64,
    /// The step since which the configuration has been complete.
    pub complete_since: Option<u64>,
    /// Sum of the steps' stats.
    pub totals: StepStats,
}

impl Metrics {
    /// Metrics of a run that starts complete (`true`) or not.
    pub fn new(complete_at_start: bool) -> Self {
        Metrics { complete_since: complete_at_start.then_some(0), ..Default::default() }
    }

    /// Counts step `t` and whether the configuration is complete after it.
    pub fn record(&mut self, t: u64, s: &StepStats, complete: bool) {
        self.steps = self.steps.max(t);
        let a = &mut self.totals;
        a.moves += s.moves;
        a.detaches += s.detaches;
        a.attaches += s.attaches;
        a.handoffs += s.handoffs;
        a.waits += s.waits;
        a.failed_actions += s.failed_actions;
        a.cleared += s.cleared;
        match (complete, self.complete_since) {
            (true, None) => self.complete_since = Some(t),
            (false, Some(_)) => self.complete_since = None,
            _ => {}
        }
    }

    /// The summary line: makespan is the step at which the run became (and
    /// stayed) complete, or the number of steps when it is not complete.
    pub fn summary(&self, wall_ms: u64) -> Summary {
        let a = &self.totals;
        Summary {
            complete: self.complete_since.is_some(),
            makespan: self.complete_since.unwrap_or(self.steps),
            distance: a.moves,
            detaches: a.detaches,
            attaches: a.attaches,
            handoffs: a.handoffs,
            cleared: a.cleared,
            waits: a.waits,
            failed_actions: a.failed_actions,
            wall_ms,
        }
    }
}
