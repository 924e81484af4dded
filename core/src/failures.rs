//! Simulated failures: per-step probabilities drawn with a seeded generator.
//!
//! Every runtime draws them through [`FailureDraw::draw`] in the same fixed
//! order (two numbers per robot per step, in id order, whatever the rates
//! and actions), so the simulator, the planner's executor and the
//! lattice-server agree draw for draw.

use crate::action::{Action, Event, RobotAction};
use crate::config::Configuration;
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
