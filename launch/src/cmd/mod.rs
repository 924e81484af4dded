//! One module a subcommand.

pub mod scenario;
pub mod validate;

use crate::cli::ScenarioArgs;
use trellis_core::Scenario;

/// Loads the scenario of `a`, applying `--robots` and `--placement-seed`.
pub fn load_scenario(a: &ScenarioArgs) -> anyhow::Result<Scenario> {
    let s = Scenario::load(&a.scenario)?;
    match a.robots {
        None => Ok(s),
        Some(n) => s.with_random_robots(n, a.placement_seed).map_err(|mut e| {
            e.source_name = a.scenario.display().to_string();
            e.field = format!("--robots {n}: {}", e.field);
            e.into()
        }),
    }
}
