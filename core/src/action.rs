//! The actions a robot can take in one time step, and their trace form.

use crate::cell::Dir;
use crate::robot::RobotId;
use serde::{Deserialize, Serialize};
use std::fmt;

/// One robot's action for one step (its serde form is for the wire; traces
/// use [`RobotAction`]'s form).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, Default, Serialize, Deserialize)]
pub enum Action {
    /// Stay put.
    #[default]
    Wait,
    /// Walk one face along the tangent direction.
    Move(Dir),
    /// Pull out the voxel at `foot + d`.
    Detach(Dir),
    /// Place the carried voxel at `foot + d`.
    Attach(Dir),
    /// Hand the carried voxel to that robot (which must `Take` in the same step).
    Give(RobotId),
    /// Receive a voxel from that robot (which must `Give`, or have failed).
    Take(RobotId),
    /// Push that failed, empty-handed neighbour off the structure: it leaves
    /// the run at the end of the step (trace version 2).
    Clear(RobotId),
}

impl Action {
    /// The tangent direction used, for `move`, `detach` and `attach`.
    pub fn dir(&self) -> Option<Dir> {
        match *self {
            Action::Move(d) | Action::Detach(d) | Action::Attach(d) => Some(d),
            _ => None,
        }
    }

    /// The operation name as in traces.
    pub fn op(&self) -> &'static str {
        match self {
            Action::Wait => "wait",
            Action::Move(_) => "move",
            Action::Detach(_) => "detach",
            Action::Attach(_) => "attach",
            Action::Give(_) => "give",
            Action::Take(_) => "take",
            Action::Clear(_) => "clear",
        }
    }
}

impl fmt::Display for Action {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Action::Wait => write!(f, "wait"),
            Action::Move(d) | Action::Detach(d) | Action::Attach(d) => write!(f, "{} {d}", self.op()),
            Action::Give(r) => write!(f, "give {r}"),
            Action::Take(r) => write!(f, "take {r}"),
            Action::Clear(r) => write!(f, "clear {r}"),
        }
    }
}

/// A robot's action as one entry of a step line:
/// `{"robot":0,"op":"move","dir":"+x"}`, `{"robot":2,"op":"give","to":3}`,
/// `{"robot":5,"op":"clear","target":6}`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, Serialize, Deserialize)]
#[serde(try_from = "RawAction", into = "RawAction")]
pub struct RobotAction {
    /// Who acts.
    pub robot: RobotId,
    /// What it does.
    pub action: Action,
}

impl RobotAction {
    /// `robot` does `action`.
    pub fn new(robot: RobotId, action: Action) -> Self {
        RobotAction { robot, action }
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAction {
    robot: RobotId,
    op: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    dir: Option<Dir>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    to: Option<RobotId>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    from: Option<RobotId>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    target: Option<RobotId>,
}

impl TryFrom<RawAction> for RobotAction {
    type Error = String;
    fn try_from(r: RawAction) -> Result<Self, String> {
        let need_dir = |what: &str| r.dir.ok_or_else(|| format!("robot {}: `{what}` needs `dir`", r.robot));
        let action = match r.op.as_str() {
            "wait" => Action::Wait,
            "move" => Action::Move(need_dir("move")?),
            "detach" => Action::Detach(need_dir("detach")?),
            "attach" => Action::Attach(need_dir("attach")?),
            "give" => Action::Give(r.to.ok_or_else(|| format!("robot {}: `give` needs `to`", r.robot))?),
            "take" => Action::Take(r.from.ok_or_else(|| format!("robot {}: `take` needs `from`", r.robot))?),
            "clear" => Action::Clear(r.target.ok_or_else(|| format!("robot {}: `clear` needs `target`", r.robot))?),
            other => {
                return Err(format!(
                    "robot {}: unknown op `{other}` (expected wait, move, detach, attach, give, take or clear)",
                    r.robot
                ))
            }
        };
        Ok(RobotAction { robot: r.robot, action })
    }
}

impl From<RobotAction> for RawAction {
    fn from(a: RobotAction) -> Self {
        let mut raw = RawAction {
            robot: a.robot,
            op: a.action.op().to_string(),
            dir: a.action.dir(),
            to: None,
            from: None,
            target: None,
        };
        match a.action {
            Action::Give(r) => raw.to = Some(r),
            Action::Take(r) => raw.from = Some(r),
            Action::Clear(r) => raw.target = Some(r),
            _ => {}
        }
        raw
    }
}

/// Something that happens at the start of a step.
#[derive(Clone, PartialEq, Eq, Hash, Debug, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Event {
    /// From this step on the robot only waits.
    RobotFailed {
        /// The robot.
        robot: RobotId,
    },
    /// The robot's attach, detach or clear has no effect in this step.
    ConnectionFailed {
        /// The robot.
        robot: RobotId,
    },
    /// A centralized run replanned from this step on (no effect on the rules;
    /// a Trellis addition so that a trace shows where plans changed).
    Replan {
        /// Why: the failures seen, or the end of a planning window.
        reason: String,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trace_form_round_trips() {
        let all = [
            RobotAction::new(0, Action::Move(Dir::PosX)),
            RobotAction::new(1, Action::Detach(Dir::NegY)),
            RobotAction::new(2, Action::Give(3)),
            RobotAction::new(3, Action::Take(2)),
            RobotAction::new(4, Action::Attach(Dir::PosZ)),
            RobotAction::new(5, Action::Clear(6)),
        ];
        let s = serde_json::to_string(&all).unwrap();
        assert_eq!(
            s,
            r#"[{"robot":0,"op":"move","dir":"+x"},{"robot":1,"op":"detach","dir":"-y"},{"robot":2,"op":"give","to":3},{"robot":3,"op":"take","from":2},{"robot":4,"op":"attach","dir":"+z"},{"robot":5,"op":"clear","target":6}]"#
        );
        let back: Vec<RobotAction> = serde_json::from_str(&s).unwrap();
        assert_eq!(back, all);
        let err = serde_json::from_str::<RobotAction>(r#"{"robot":0,"op":"move"}"#).unwrap_err();
        assert!(err.to_string().contains("needs `dir`"), "{err}");
        let err = serde_json::from_str::<RobotAction>(r#"{"robot":0,"op":"clear"}"#).unwrap_err();
        assert!(err.to_string().contains("needs `target`"), "{err}");
        let e: Event = serde_json::from_str(r#"{"kind":"robot_failed","robot":4}"#).unwrap();
        assert_eq!(e, Event::RobotFailed { robot: 4 });
    }
}
