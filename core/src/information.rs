//! What a robot may know beyond its own sensors: the run's information mode.

use std::fmt;
use std::str::FromStr;

/// The information mode of a swarm run.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Information {
    /// No messages: each robot knows the compiler's static map and what it
    /// has seen itself (the study's automaton on the static map).
    Local,
    /// Robots also tell the robots within the communication range what
    /// they learned, relayed hop by hop (the distributed algorithm).
    #[default]
    Gossip,
    /// A central oracle: the lattice-server computes the front of the
    /// order and the guide over the whole configuration and hands them to
    /// every robot. A baseline, not a distributed algorithm.
    Oracle,
}

impl Information {
    /// Every mode, in the order the experiments report them.
    pub const ALL: [Information; 3] = [Information::Local, Information::Gossip, Information::Oracle];

    /// The mode's name, as `--information` takes it.
    pub fn name(self) -> &'static str {
        match self {
            Information::Local => "local",
            Information::Gossip => "gossip",
            Information::Oracle => "oracle",
        }
    }
}

impl fmt::Display for Information {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Information {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Information::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("`{s}`: the information mode is local, gossip or oracle"))
    }
}
