//! Replaying a trace against the rules from its header.

use crate::action::Action;
use crate::config::Configuration;
use crate::exposure::Exposure;
use crate::metrics::Metrics;
use crate::scenario::{Scenario, ScenarioError};
use crate::step::{StepError, Stepper};
use crate::trace::{Header, Record, StepRecord, Summary, TraceError, TraceReader};
use std::io::BufRead;

/// Why a trace is not valid.
#[derive(Debug, thiserror::Error)]
pub enum ValidateError {
    /// It cannot be read.
    #[error(transparent)]
    Trace(#[from] TraceError),
    /// Its header's scenario is rejected.
    #[error("header scenario: {0}")]
    Scenario(#[from] ScenarioError),
    /// A step breaks a rule.
    #[error("{path}:{line}: t={t}: illegal step: {error}")]
    Illegal {
        /// The file.
        path: String,
        /// Its line.
        line: u64,
        /// The step.
        t: u64,
        /// The rule broken.
        error: StepError,
    },
    /// Steps out of order, or lines after the summary.
    #[error("{path}:{line}: {message}")]
    Structure {
        /// The file.
        path: String,
        /// Its line.
        line: u64,
        /// What is wrong.
        message: String,
    },
}

impl ValidateError {
    /// The docs/model.md rule broken, when a step was illegal.
    pub fn rule(&self) -> Option<u8> {
        match self {
            ValidateError::Illegal { error, .. } => error.rule(),
            _ => None,
        }
    }
}

/// A replayed trace.
#[derive(Debug)]
pub struct Validation {
    /// Its header.
    pub header: Header,
    /// The scenario resolved from the header.
    pub scenario: Scenario,
    /// The summary recomputed from the steps (`wall_ms` 0).
    pub recomputed: Summary,
    /// The trace's own summary line, if it has one (a trace without one
    /// was cut short: its writer stopped before the end).
    pub recorded: Option<Summary>,
    /// The last step replayed.
    pub last_t: u64,
    /// The line number of a torn last line (one being written when the
    /// writer stopped), left out of the replay.
    pub torn: Option<u64>,
    /// The configuration after the last step.
    pub last: Configuration,
    /// The robot-steps in which a robot failure would have ended the run
    /// for good (counted at each step's start).
    pub exposure: Exposure,
}

impl Validation {
    /// The fields where the recorded summary differs from the recomputed one
    /// (`wall_ms` is not compared); a missing summary line is one difference.
    pub fn mismatches(&self) -> Vec<String> {
        let Some(r) = &self.recorded else {
            return vec!["the trace has no summary line".into()];
        };
        let c = &self.recomputed;
        let mut out = Vec::new();
        let mut cmp = |name: &str, a: String, b: String| {
            if a != b {
                out.push(format!("{name}: trace says {a}, replay gives {b}"));
            }
        };
        cmp("complete", r.complete.to_string(), c.complete.to_string());
        cmp("makespan", r.makespan.to_string(), c.makespan.to_string());
        cmp("distance", r.distance.to_string(), c.distance.to_string());
        cmp("detaches", r.detaches.to_string(), c.detaches.to_string());
        cmp("attaches", r.attaches.to_string(), c.attaches.to_string());
        cmp("handoffs", r.handoffs.to_string(), c.handoffs.to_string());
        cmp("cleared", r.cleared.to_string(), c.cleared.to_string());
        cmp("waits", r.waits.to_string(), c.waits.to_string());
        cmp("failed_actions", r.failed_actions.to_string(), c.failed_actions.to_string());
        out
    }
}

/// Replays every step of `reader`, calling `each` with every step and the
/// configuration after it; stops at the first illegal step.
pub fn replay<R: BufRead>(
    mut reader: TraceReader<R>,
    mut each: impl FnMut(&StepRecord, &Configuration),
) -> Result<Validation, ValidateError> {
    let header = reader.header().clone();
    let scenario = Scenario::resolve(&header.scenario)?;
    let rules = scenario.rules();
    let mut cfg = scenario.configuration();
    let mut metrics = Metrics::new(cfg.is_complete(&scenario.target));
    let mut stepper = Stepper::new();
    let mut recorded = None;
    let mut expected_t = 1;
    let mut exposure = Exposure::default();
    let mut torn = None;
    loop {
        let rec = match reader.next_record() {
            Ok(Some(rec)) => rec,
            Ok(None) => break,
            Err(TraceError::Torn { line, .. }) => {
                torn = Some(line);
                break;
            }
            Err(e) => return Err(e.into()),
        };
        let structure = |message: String| ValidateError::Structure {
            path: reader.path().to_string(),
            line: reader.line_no(),
            message,
        };
        if recorded.is_some() {
            return Err(structure("a line follows the summary".into()));
        }
        match rec {
            Record::Summary(s) => recorded = Some(s),
            Record::Step(step) => {
                if step.t != expected_t {
                    return Err(structure(format!("step t={} where t={expected_t} was expected", step.t)));
                }
                expected_t += 1;
                if header.version < 2 {
                    if let Some(a) = step.actions.iter().find(|a| matches!(a.action, Action::Clear(_))) {
                        return Err(structure(format!(
                            "t={}: robot {} clears, but `clear` needs trace version 2 (the header says {})",
                            step.t, a.robot, header.version
                        )));
                    }
                }
                exposure.count(&scenario, &cfg);
                let stats = stepper.apply(&mut cfg, &rules, &step.actions, &step.events).map_err(|error| {
                    ValidateError::Illegal { path: reader.path().to_string(), line: reader.line_no(), t: step.t, error }
                })?;
                metrics.record(step.t, &stats, cfg.is_complete(&scenario.target));
                each(&step, &cfg);
            }
        }
    }
    Ok(Validation {
        header,
        scenario,
        recomputed: metrics.summary(0),
        recorded,
        last_t: expected_t - 1,
        torn,
        last: cfg,
        exposure,
    })
}

/// Replays a trace and recomputes its summary.
pub fn validate<R: BufRead>(reader: TraceReader<R>) -> Result<Validation, ValidateError> {
    replay(reader, |_, _| {})
}
