//! Resuming a run from its durable step log: the trace's temporary, which
//! the server writes and fsyncs step by step.
//!
//! The authority is rebuilt by replaying every whole step of the log
//! ([`Authority::replay`]), so that the failure stream, the order's
//! progress and the metrics stand where the run left them, and the run
//! goes on with the next step as if it had never stopped.

use crate::authority::Authority;
use std::path::Path;
use trellis_core::trace::{Record, TraceError, TraceReader};
use trellis_core::{Event, Header, RobotId};

/// What the log held, once replayed into the authority.
#[derive(Debug, Default, PartialEq, Eq)]
pub struct Replayed {
    /// Steps replayed.
    pub steps: u64,
    /// The length of the log in whole lines: where appending goes on.
    pub whole: u64,
    /// Whether a torn last line (a write cut short by the crash) was dropped.
    pub torn: bool,
    /// Robots failed during the run: (robot, step).
    pub failed: Vec<(RobotId, u64)>,
}

/// Replays the log at `log` (the temporary of the trace a run writes) into
/// `auth`, a fresh authority of the same run, whose trace header is
/// `expected`. The log must be this run's: the same scenario, seed and
/// parameters, field for field.
pub fn replay(log: &Path, expected: &Header, auth: &mut Authority) -> Result<Replayed, String> {
    let name = log.display();
    let mut reader = TraceReader::open(log).map_err(|e| e.to_string())?;
    check_header(reader.header(), expected).map_err(|e| format!("{name}: not this run's log: {e}"))?;
    let mut out = Replayed { whole: reader.whole_bytes(), ..Replayed::default() };
    loop {
        let before = reader.whole_bytes();
        match reader.next_record() {
            Ok(None) => break,
            Ok(Some(Record::Summary(_))) => return Err(format!("{name}: the run is over (the log has its summary)")),
            Ok(Some(Record::Step(_))) if reader.whole_bytes() == before => {
                // A whole record without its newline: the crash came
                // before the step was durable, so the step is not taken.
                out.torn = true;
                break;
            }
            Ok(Some(Record::Step(rec))) => {
                auth.replay(&rec).map_err(|e| format!("{name}: line {}: {e}", reader.line_no()))?;
                for e in &rec.events {
                    if let Event::RobotFailed { robot } = e {
                        out.failed.push((*robot, rec.t));
                    }
                }
                out.steps += 1;
                out.whole = reader.whole_bytes();
            }
            Err(TraceError::Torn { .. }) => {
                out.torn = true;
                break;
            }
            Err(e) => return Err(e.to_string()),
        }
    }
    Ok(out)
}

/// Why header `got` is not `expected`, naming the first field that differs.
fn check_header(got: &Header, expected: &Header) -> Result<(), String> {
    if got.scenario != expected.scenario {
        return Err("another scenario".into());
    }
    if got.seed != expected.seed {
        return Err(format!("seed {} (this run: {})", got.seed, expected.seed));
    }
    if got.algorithm != expected.algorithm {
        return Err(format!("algorithm `{}`", got.algorithm));
    }
    let (g, e) = (got.params.as_object(), expected.params.as_object());
    let keys = e.into_iter().chain(g).flat_map(|m| m.keys());
    for k in keys {
        let (a, b) = (g.and_then(|m| m.get(k)), e.and_then(|m| m.get(k)));
        if a != b {
            let show = |v: Option<&serde_json::Value>| v.map_or("none".to_string(), |v| v.to_string());
            return Err(format!("params.{k} is {} (this run: {})", show(a), show(b)));
        }
    }
    Ok(())
}
