//! Robots that lie, as a fault a run injects: who, and what its digests
//! say (`trellis simulate --liars ID:MODE`, `trellis run --chaos
//! liar=ID:MODE`). The robot agent tells the lie (`liar`); the others'
//! beliefs weigh it; this is what the run's parameters name.

use crate::RobotId;

/// What a lying robot's digests say.
#[derive(Clone, Copy, PartialEq, Eq, Debug, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Lie {
    /// As many work items claimed done each step as a digest carries,
    /// cycling through all the work, done or not.
    Done,
    /// As many failed robots as a digest carries, with ids the run does
    /// not have.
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
