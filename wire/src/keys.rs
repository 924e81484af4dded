//! The key space of one run `R`: everything lives under `trellis/R/`.

use trellis_core::{Cell, RobotId};

/// The edge of a zone, in cells: round-1 intents are published per zone.
/// An agent hears the zones its view and radio range reach (a box 11 cells
/// wide at the default radii), so it also hears the robots of the rest of
/// those zones; smaller zones hear fewer of those, but the subscriptions
/// follow a moving robot more often, and each change is a round of
/// routing in the router (see docs/protocol.md for the measurements).
pub const ZONE: i32 = 16;

/// The zone of cell `c`.
pub fn zone_of(c: Cell) -> [i32; 3] {
    c.cube(ZONE)
}

/// The keys of one run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Keys {
    run: String,
}

impl Keys {
    /// The keys of run `run` (a single key chunk: no `/`, `*`, `$`, `?` or `#`).
    pub fn new(run: &str) -> Result<Self, String> {
        if run.is_empty() || run.contains(['/', '*', '$', '?', '#']) {
            return Err(format!("run name `{run}`: a single key chunk without / * $ ? #"));
        }
        Ok(Keys { run: run.to_string() })
    }

    /// The run's name.
    pub fn run(&self) -> &str {
        &self.run
    }

    /// `trellis/R/map`: the compiler's queryable.
    pub fn map(&self) -> String {
        format!("trellis/{}/map", self.run)
    }

    /// `trellis/R/step`: the server's step announcements.
    pub fn step(&self) -> String {
        format!("trellis/{}/step", self.run)
    }

    /// Every robot's view.
    pub fn view_all(&self) -> String {
        format!("trellis/{}/robot/*/view", self.run)
    }

    /// `trellis/R/robot/<id>/view`.
    pub fn view(&self, id: RobotId) -> String {
        format!("trellis/{}/robot/{id}/view", self.run)
    }

    /// `trellis/R/zone/<x>/<y>/<z>/intent`: round 1, the proposal, for the
    /// neighbours, keyed by the [`ZONE`]-sized chunk of the proposer's body
    /// cell so that a robot hears only the chunks its view can reach.
    pub fn zone_intent(&self, zone: [i32; 3]) -> String {
        format!("trellis/{}/zone/{}/{}/{}/intent", self.run, zone[0], zone[1], zone[2])
    }

    /// Every zone's round-1 intents.
    pub fn zone_intents(&self) -> String {
        format!("trellis/{}/zone/*/*/*/intent", self.run)
    }

    /// `trellis/R/robot/<id>/intent/final`: round 2, the final action, for
    /// the server (a key of its own, so that agents do not receive it).
    pub fn final_intent(&self, id: RobotId) -> String {
        format!("trellis/{}/robot/{id}/intent/final", self.run)
    }

    /// `trellis/R/robot/<id>/intent/waiting`: the robot's answer to a
    /// server that asks again for its round 2 while it still waits for
    /// neighbours' round-1 intents ([`crate::WaitingMsg`]).
    pub fn waiting(&self, id: RobotId) -> String {
        format!("trellis/{}/robot/{id}/intent/waiting", self.run)
    }

    /// Every robot's round-2 intents and waiting notes, which the server
    /// reads (one subscription: each is a round of routing).
    pub fn to_server(&self) -> String {
        format!("trellis/{}/robot/*/intent/*", self.run)
    }

    /// `trellis/R/robot/<id>/alive`: the agent's liveliness token.
    pub fn alive(&self, id: RobotId) -> String {
        format!("trellis/{}/robot/{id}/alive", self.run)
    }

    /// Every agent's liveliness token.
    pub fn alives(&self) -> String {
        format!("trellis/{}/robot/*/alive", self.run)
    }

    /// `trellis/R/server/alive`: the server's liveliness token (the other
    /// processes leave when it goes).
    pub fn server_alive(&self) -> String {
        format!("trellis/{}/server/alive", self.run)
    }

    /// `trellis/R/state`: the server's queryable of the full configuration.
    pub fn state(&self) -> String {
        format!("trellis/{}/state", self.run)
    }

    /// `trellis/R/events`: committed steps, rejections, failures, the end.
    pub fn events(&self) -> String {
        format!("trellis/{}/events", self.run)
    }

    /// The robot id in a `trellis/R/robot/<id>/...` key.
    pub fn robot_of(key: &str) -> Option<RobotId> {
        let mut parts = key.split('/');
        while let Some(p) = parts.next() {
            if p == "robot" {
                return parts.next()?.parse().ok();
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_and_ids() {
        let k = Keys::new("r1").unwrap();
        assert_eq!(k.final_intent(7), "trellis/r1/robot/7/intent/final");
        assert_eq!(Keys::robot_of(&k.waiting(7)), Some(7));
        assert_eq!(k.zone_intent(zone_of(Cell::new(-1, 16, 31))), "trellis/r1/zone/-1/1/1/intent");
        assert_eq!(Keys::robot_of(&k.view(12)), Some(12));
        assert_eq!(Keys::robot_of(&k.step()), None);
        assert!(Keys::new("a/b").is_err());
        assert!(Keys::new("").is_err());
    }
}
