//! Edge costs: the duration of one step, with optional weights per action kind.

use std::str::FromStr;
use trellis_core::Action;

/// The duration of each action kind. A step lasts as long as its slowest
/// action (robots act in parallel), so with all weights 1 the cost of a plan
/// is its makespan.
#[derive(Clone, Copy, PartialEq, Eq, Debug, serde::Serialize)]
pub struct Weights {
    /// `move`.
    pub moves: u32,
    /// `detach`.
    pub detach: u32,
    /// `attach`.
    pub attach: u32,
    /// `take` (from a failed robot; the planner uses no other handoff).
    pub take: u32,
    /// `clear` (pushing a failed robot off the structure).
    pub clear: u32,
    /// `wait`.
    pub wait: u32,
}

impl Default for Weights {
    fn default() -> Self {
        Weights { moves: 1, detach: 1, attach: 1, take: 1, clear: 1, wait: 1 }
    }
}

impl Weights {
    /// The weight of one action.
    #[inline]
    pub fn of(&self, a: &Action) -> u32 {
        match a {
            Action::Wait => self.wait,
            Action::Move(_) => self.moves,
            Action::Detach(_) => self.detach,
            Action::Attach(_) => self.attach,
            Action::Give(_) | Action::Take(_) => self.take,
            Action::Clear(_) => self.clear,
        }
    }

    /// The cost of a step: its slowest action.
    pub fn step_cost(&self, actions: impl IntoIterator<Item = Action>) -> u32 {
        actions.into_iter().map(|a| self.of(&a)).max().unwrap_or(self.wait)
    }

    /// Whether every weight is 1 (cost = makespan).
    pub fn is_unit(&self) -> bool {
        *self == Weights::default()
    }
}

impl FromStr for Weights {
    type Err = String;
    /// `move=1,detach=2,attach=2,take=1,clear=1,wait=1`; kinds left out keep weight 1.
    fn from_str(s: &str) -> Result<Self, String> {
        let mut w = Weights::default();
        let kinds = ["move", "detach", "attach", "take", "clear", "wait"];
        for (k, v) in trellis_core::key_values::split(s, "KIND=WEIGHT", "action kind", &kinds)? {
            let n: u32 = v.parse().map_err(|_| format!("`{k}={v}`: the weight must be a whole number"))?;
            if n == 0 {
                return Err(format!("`{k}={v}`: weights must be at least 1"));
            }
            let slot = match k {
                "move" => &mut w.moves,
                "detach" => &mut w.detach,
                "attach" => &mut w.attach,
                "take" => &mut w.take,
                "clear" => &mut w.clear,
                _ => &mut w.wait,
            };
            *slot = n;
        }
        Ok(w)
    }
}
