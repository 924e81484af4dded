//! Simulated failures: per-step probabilities drawn with a seeded generator.
//!
//! Every runtime draws them through [`FailureDraw::draw`] in the same fixed
//! order (two numbers per robot per step, in id order, whatever the rates
//! and actions), so the simulator, the planner's executor and the
//! lattice-server agree draw for draw.

use crate::action::{Action, Event, RobotAction};
use crate::config::Configuration;
use crate::exposure::{hazard, Hazard};
use crate::scenario::Scenario;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::str::FromStr;

/// Per-step failure probabilities.
#[derive(Clone, Copy, PartialEq, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct FailureRates {
    /// Probability that a live robot fails in a step.
    pub robot: f64,
    /// Probability that an attach or detach has no effect.
    pub connection: f64,
}

impl FailureRates {
    /// No failures.
    pub fn none() -> Self {
        FailureRates::default()
    }

    /// Whether any rate is above zero.
    pub fn any(&self) -> bool {
        self.robot > 0.0 || self.connection > 0.0
    }
}

impl FromStr for FailureRates {
    type Err = String;
    /// `robot=0.001,connection=0.01` (either part may be left out).
    fn from_str(s: &str) -> Result<Self, String> {
        let mut f = FailureRates::none();
        for part in s.split(',').filter(|p| !p.trim().is_empty()) {
            let (k, v) = part.split_once('=').ok_or_else(|| format!("`{part}`: expected robot=P or connection=P"))?;
            let p: f64 = v.trim().parse().map_err(|_| format!("`{part}`: not a number"))?;
            if !(0.0..=1.0).contains(&p) {
                return Err(format!("`{part}`: a probability is between 0 and 1"));
            }
            match k.trim() {
                "robot" => f.robot = p,
                "connection" => f.connection = p,
                other => return Err(format!("unknown failure kind `{other}` (robot, connection)")),
            }
        }
        Ok(f)
    }
}

/// The failure generator of one run.
pub struct FailureDraw {
    rates: FailureRates,
    rng: ChaCha8Rng,
}

impl FailureDraw {
    /// A generator for `rates`, seeded by the run's seed.
    pub fn new(rates: FailureRates, seed: u64) -> Self {
        // A stream of its own, so that adding failures does not shift any
        // other draw seeded by the same run seed.
        FailureDraw { rates, rng: ChaCha8Rng::seed_from_u64(seed ^ 0xFA11_0000_0000_0000) }
    }

    /// The events of the step about to run on `cfg` with `requested`
    /// actions: robot failures first, then connection failures of requested
    /// attaches and detaches, each in robot id order.
    pub fn draw(&mut self, cfg: &Configuration, requested: &[RobotAction]) -> Vec<Event> {
        let mut failed = Vec::new();
        let mut conn = Vec::new();
        for r in cfg.robots() {
            let u_robot: f64 = self.rng.gen();
            let u_conn: f64 = self.rng.gen();
            if r.failed {
                continue;
            }
            if u_robot < self.rates.robot {
                failed.push(Event::RobotFailed { robot: r.id });
                continue;
            }
            let acts = requested.iter().find(|a| a.robot == r.id).map(|a| a.action);
            if matches!(acts, Some(Action::Attach(_) | Action::Detach(_))) && u_conn < self.rates.connection {
                conn.push(Event::ConnectionFailed { robot: r.id });
            }
        }
        failed.extend(conn);
        failed
    }
}

/// Why `cfg` can no longer reach the target of `s`, if it cannot: a failed
/// robot never moves again, so one standing on a voxel still to remove
/// (rule 6 forbids detaching a foot) or with its body in a cell still to
/// fill (rule 5) blocks completion for good. MODEL.md does not say so;
/// every runtime stops such runs early and says why.
/// So does the failure of every robot.
pub fn infeasibility(s: &Scenario, cfg: &Configuration) -> Option<String> {
    if cfg.is_complete(&s.target) {
        return None;
    }
    if cfg.robots().iter().all(|r| r.failed) {
        return Some("infeasible: every robot has failed".into());
    }
    cfg.robots().iter().filter(|r| r.failed).find_map(|r| match hazard(s, &cfg.lattice, r.pose)? {
        Hazard::OnVoxelToRemove(f) => {
            Some(format!("infeasible: robot {} failed standing on {:?}, a voxel still to remove", r.id, f))
        }
        Hazard::InCellToFill(b) => Some(format!("infeasible: robot {} failed in {:?}, a cell still to fill", r.id, b)),
    })
}

#[cfg(test)]
mod infeasibility_tests {
    use super::*;

    /// A row x = 0..=3 moved one cell along x: [0, 0, 0] is to remove, [4, 0, 0] to fill.
    fn row() -> Scenario {
        let src = "name = \"row\"\n[initial]\nbox = { min = [0, 0, 0], max = [3, 0, 0] }\n\
                   [target]\nbox = { min = [1, 0, 0], max = [4, 0, 0] }\n\
                   [[robots]]\nid = 0\nfoot = [0, 0, 0]\nnormal = \"+z\"\n\
                   [[robots]]\nid = 1\nfoot = [2, 0, 0]\nnormal = \"+z\"\n";
        Scenario::from_toml(src, "row").expect("a valid scenario")
    }

    #[test]
    fn a_robot_failed_on_a_voxel_to_remove_ends_the_run_one_elsewhere_does_not() {
        let s = row();
        let mut cfg = s.configuration();
        assert_eq!(infeasibility(&s, &cfg), None);
        cfg.robots_mut()[1].failed = true; // on [2, 0, 0], which stays
        assert_eq!(infeasibility(&s, &cfg), None);
        cfg.robots_mut()[0].failed = true; // on [0, 0, 0], still to remove
        let why = infeasibility(&s, &cfg).expect("infeasible");
        assert!(why.contains("every robot has failed"), "{why}");
        cfg.robots_mut()[1].failed = false;
        let why = infeasibility(&s, &cfg).expect("infeasible");
        assert!(why.contains("robot 0 failed standing on [0, 0, 0]"), "{why}");
    }

    #[test]
    fn a_robot_failed_in_a_cell_to_fill_ends_the_run() {
        let s = row();
        let mut cfg = s.configuration();
        // Robot 1 on the end voxel's +x face: its body is in [4, 0, 0].
        cfg.robots_mut()[1].pose = crate::robot::Pose::new(crate::cell::Cell::new(3, 0, 0), crate::cell::Dir::PosX);
        cfg.robots_mut()[1].failed = true;
        let why = infeasibility(&s, &cfg).expect("infeasible");
        assert!(why.contains("robot 1 failed in [4, 0, 0], a cell still to fill"), "{why}");
    }
}
