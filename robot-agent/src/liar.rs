//! Byzantine robots, as a fault to inject: a robot that moves honestly but
//! whose digests lie (`trellis simulate --liars ID:MODE`, `trellis run
//! --chaos liar=ID:MODE`). What the others make of its word is
//! [`crate::belief`]'s to weigh.

use crate::worklist::WorkList;
use trellis_compiler::GradientMap;
use trellis_core::RobotId;
use trellis_wire::gossip::{Claim, Digest, FailedFact, Stranded, MAX_DONE, MAX_FAILED};
use trellis_wire::view::View;

/// What a lying robot's digests say.
#[derive(Clone, Copy, PartialEq, Eq, Debug, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Lie {
    /// [`MAX_DONE`] work items claimed done each step, cycling through all
    /// the work, done or not.
    Done,
    /// [`MAX_FAILED`] failed robots with ids the run does not have.
    Phantom,
    /// The live robots in its view claimed failed.
    Neighbours,
    /// All of them in every digest.
    All,
}

impl Lie {
    /// The mode as the command line spells it.
    pub fn as_arg(self) -> &'static str {
        match self {
            Lie::Done => "done",
            Lie::Phantom => "phantom",
            Lie::Neighbours => "neighbours",
            Lie::All => "all",
        }
    }
}

impl std::str::FromStr for Lie {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "done" => Ok(Lie::Done),
            "phantom" => Ok(Lie::Phantom),
            "neighbours" => Ok(Lie::Neighbours),
            "all" => Ok(Lie::All),
            _ => Err(format!("lie mode {s:?}: one of done, phantom, neighbours, all")),
        }
    }
}

/// A liar and its lie, as `ID:MODE` on the command line.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct Liar {
    /// The lying robot.
    pub robot: RobotId,
    /// What it says.
    pub lie: Lie,
}

impl std::str::FromStr for Liar {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let (id, mode) = s.split_once(':').ok_or_else(|| format!("liar {s:?}: expected ID:MODE"))?;
        let robot = id.parse().map_err(|_| format!("liar {s:?}: {id:?} is no robot id"))?;
        Ok(Liar { robot, lie: mode.parse()? })
    }
}

/// The digest robot `view.me` sends in place of its honest one under `lie`.
pub fn lie(lie: Lie, view: &View, map: &GradientMap, work: &WorkList) -> Digest {
    let me = view.me.id;
    let mut d = Digest::default();
    if matches!(lie, Lie::Done | Lie::All) {
        let all: Vec<_> = work.items(true).iter().chain(work.items(false)).map(|i| i.1).collect();
        let start = (view.t as usize).wrapping_mul(MAX_DONE) % all.len().max(1);
        d.done = all
            .iter()
            .cycle()
            .skip(start)
            .take(MAX_DONE.min(all.len()))
            .map(|&cell| Claim { cell, origin: me })
            .collect();
    }
    let fact = |id, pose| FailedFact { id, pose, state: Stranded::Empty, origin: me };
    if matches!(lie, Lie::Neighbours | Lie::All) {
        let live = view.robots.iter().filter(|r| !r.failed).take(MAX_FAILED);
        d.failed.extend(live.map(|r| fact(r.id, r.pose)));
    }
    if matches!(lie, Lie::Phantom | Lie::All) {
        let past = map.robot_ids.iter().max().map_or(0, |m| m.saturating_add(1));
        let room = MAX_FAILED - d.failed.len();
        d.failed.extend((0..room as u32).map(|k| fact(past.saturating_add(k), view.me.pose)));
    }
    d
}
