//! One module a subcommand.

pub mod bench;
pub mod credentials;
pub mod experiments;
pub mod plan;
pub mod process;
pub mod run;
pub mod scenario;
pub mod simulate;
pub mod topics;
pub mod validate;
pub mod view;

use crate::cli::ScenarioArgs;
use trellis_core::Scenario;

/// Loads the scenario of `a`, applying `--robots` and `--placement-seed`.
pub fn load_scenario(a: &ScenarioArgs) -> anyhow::Result<Scenario> {
    Ok(a.load()?)
}

/// A spinner on stderr when it is a terminal and `quiet` is off.
pub fn spinner(quiet: bool) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let pb = indicatif::ProgressBar::new_spinner();
    pb.set_style(indicatif::ProgressStyle::with_template("{spinner} {elapsed} {msg}").expect("valid template"));
    Some(pb)
}
