//! The messages and their bincode form.
//!
//! Views, intents and step announcements are small and frequent, so they go
//! as bincode. A committed step travels as its trace line (JSON) inside
//! [`EventsMsg`]: the trace form of actions and events is tagged JSON that
//! bincode cannot carry, and a watcher wants exactly that line anyway.

use serde::{de::DeserializeOwned, Deserialize, Serialize};
use trellis_core::{Action, Bounds, Cell, Robot, RobotId, Summary};

/// The version of what the processes of a run say to each other: the keys
/// and the messages. Raised whenever a key or a message's form changes, as
/// a process of another build would otherwise put where no one listens or
/// send what no one decodes. The compiler's reply with the map carries it
/// ahead of the map (`trellis_compiler::process::map_reply`), so that
/// every process, which fetches the map first, refuses a run of another
/// version with a message that says so.
pub const PROTOCOL: u32 = 4;

/// The largest message a process decodes (a guard against garbage).
pub const MAX_MESSAGE: usize = 64 << 20;

/// A message that could not be decoded.
#[derive(Debug, thiserror::Error)]
#[error("undecodable {what}: {detail}")]
pub struct WireError {
    /// The message kind expected.
    pub what: &'static str,
    /// Why.
    pub detail: String,
}

/// Encodes a message.
pub fn encode<T: Serialize>(m: &T) -> Vec<u8> {
    bincode::serde::encode_to_vec(m, bincode::config::standard()).expect("wire messages always encode")
}

/// The bytes [`encode`] writes for `m`, counted without writing them.
pub fn encoded_len<T: Serialize>(m: &T) -> usize {
    let mut size = bincode::enc::write::SizeWriter::default();
    bincode::serde::encode_into_writer(m, &mut size, bincode::config::standard()).expect("wire messages always encode");
    size.bytes_written
}

/// Decodes a message of kind `what`: the whole payload, nothing left over
/// (a prefix that happens to decode is not a message).
pub fn decode<T: DeserializeOwned>(bytes: &[u8], what: &'static str) -> Result<T, WireError> {
    let cfg = bincode::config::standard().with_limit::<MAX_MESSAGE>();
    let (v, used) =
        bincode::serde::decode_from_slice(bytes, cfg).map_err(|e| WireError { what, detail: e.to_string() })?;
    if used != bytes.len() {
        let detail = format!("{} bytes left over after the message's {used}", bytes.len() - used);
        return Err(WireError { what, detail });
    }
    Ok(v)
}

/// On `trellis/R/step`.
#[derive(Clone, PartialEq, Debug, Serialize, Deserialize)]
pub enum StepMsg {
    /// The server begins at step `t` (its first step: the run's start, or
    /// after it resumed): views follow; round-2 intents are due within
    /// `deadline_ms` at this step and every later one. Later steps are not
    /// announced: each view says its step, and the events of step `t` say
    /// that step `t + 1` follows unless the run is over.
    Begin {
        /// The step.
        t: u64,
        /// How long the server waits for intents.
        deadline_ms: u64,
        /// The scenario hash the map must carry.
        scenario_hash: u64,
    },
    /// The run is over.
    End(EndMsg),
    /// Step `t` cleared these robots off the structure: their agents leave.
    Cleared {
        /// The step.
        t: u64,
        /// The robots, by id.
        robots: Vec<RobotId>,
    },
    /// These robots failed while their agents were away (stopped, cut off
    /// past the lease): (robot, the step it failed at). Their agents,
    /// back, leave.
    Failed {
        /// The robots and steps.
        robots: Vec<(RobotId, u64)>,
    },
}

/// How a run ended.
#[derive(Clone, PartialEq, Debug, Serialize, Deserialize)]
pub struct EndMsg {
    /// The last step.
    pub t: u64,
    /// Why it stopped before completing, if it did.
    pub stopped: Option<String>,
    /// The run's summary.
    pub summary: Summary,
}

/// On `trellis/R/robot/<id>/intent`.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Serialize, Deserialize)]
pub struct IntentMsg {
    /// The step.
    pub t: u64,
    /// 1: the proposal; 2: the final action after right-of-pass and handoff agreement.
    pub round: u8,
    /// Who.
    pub robot: RobotId,
    /// What.
    pub action: Action,
}

/// On `trellis/R/robot/<id>/intent/waiting`: a robot asked again for its
/// round 2 (its view sent once more) that still waits for the round-1
/// intents of `waits_for`. The server then asks those robots again, so a
/// lost round-1 intent costs one message to the server and one resend,
/// not every neighbour's round 1 again. A claim: the server asks only
/// robots the sender really waits for (in its view or radio range).
#[derive(Clone, PartialEq, Eq, Debug, Serialize, Deserialize)]
pub struct WaitingMsg {
    /// The step.
    pub t: u64,
    /// Who waits.
    pub robot: RobotId,
    /// For whose round-1 intents, by id.
    pub waits_for: Vec<RobotId>,
}

/// On `trellis/R/events`: one committed step.
#[derive(Clone, PartialEq, Debug, Serialize, Deserialize)]
pub struct EventsMsg {
    /// The step.
    pub t: u64,
    /// The step's trace line (JSON).
    pub record: String,
    /// Requests the server dropped: robot, action, the docs/model.md rule broken.
    pub rejected: Vec<(RobotId, Action, u8)>,
    /// Robots declared failed this step because their agent went away.
    pub lost: Vec<RobotId>,
    /// Round-2 intents missing at the deadline (those robots waited).
    pub missing: Vec<RobotId>,
    /// Whether the target is reached.
    pub complete: bool,
}

/// The answer of `trellis/R/state`.
#[derive(Clone, PartialEq, Debug, Serialize, Deserialize)]
pub struct StateMsg {
    /// Steps committed.
    pub t: u64,
    /// The lattice's bounds.
    pub bounds: Bounds,
    /// Every voxel.
    pub cells: Vec<Cell>,
    /// Every robot, by id.
    pub robots: Vec<Robot>,
    /// Whether the target is reached.
    pub complete: bool,
}

#[cfg(test)]
mod tests {
    use super::*;
    use trellis_core::{Dir, Pose};

    #[test]
    fn round_trips() {
        let i = IntentMsg { t: 3, round: 2, robot: 1, action: Action::Move(Dir::NegX) };
        assert_eq!(decode::<IntentMsg>(&encode(&i), "intent").unwrap(), i);
        let s = StepMsg::Begin { t: 9, deadline_ms: 500, scenario_hash: 42 };
        assert_eq!(decode::<StepMsg>(&encode(&s), "step").unwrap(), s);
        let r = Robot::new(4, Pose::new(Cell::new(1, 2, 3), Dir::PosZ), true);
        let st = StateMsg {
            t: 1,
            bounds: Bounds::new(Cell::new(0, 0, 0), Cell::new(3, 3, 3)),
            cells: vec![Cell::new(1, 1, 1)],
            robots: vec![r],
            complete: false,
        };
        assert_eq!(decode::<StateMsg>(&encode(&st), "state").unwrap(), st);
        let err = decode::<StateMsg>(&[0xff, 0xff, 0xff], "state").unwrap_err();
        assert!(err.to_string().starts_with("undecodable state"), "{err}");
        let mut long = encode(&s);
        long.push(0);
        let err = decode::<StepMsg>(&long, "step").unwrap_err();
        assert!(err.to_string().contains("1 bytes left over"), "{err}");
    }
}
