//! The command-line options of a swarm run, shared by `trellis simulate`,
//! `trellis run` and the lattice-server, parsed into the library's
//! [`SimParams`]: clap stays here, in the process part.

use crate::params::{SimParams, DEFAULT_COMM_RADIUS, DEFAULT_MAX_STEPS, DEFAULT_STALL_STEPS};
use trellis_core::FailureRates;
use trellis_core::Information;

/// The options of a swarm run.
#[derive(Clone, Debug, clap::Args)]
pub struct SimArgs {
    /// The run's seed (robot generators and failure draws).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Simulated failure rates, e.g. robot=0.002,connection=0.01.
    #[arg(long, default_value = "")]
    pub failures: FailureRates,
    /// Stop after this many steps.
    #[arg(long, value_name = "K", default_value_t = DEFAULT_MAX_STEPS)]
    pub max_steps: u64,
    /// Stop (deadlock) when no voxel moved for this many steps.
    #[arg(long, value_name = "K", default_value_t = DEFAULT_STALL_STEPS)]
    pub stall_steps: u64,
    /// The robots' view radius.
    #[arg(long, default_value_t = trellis_wire::view::DEFAULT_RADIUS)]
    pub radius: i32,
    /// What robots may know beyond their views: local (no messages),
    /// gossip (news relayed robot to robot) or oracle (the server's global
    /// front and guide: a central baseline).
    #[arg(long, value_name = "MODE", default_value_t = Information::Gossip)]
    pub information: Information,
    /// How far robots' messages carry under gossip: L∞ between body cells.
    #[arg(long, value_name = "CELLS", default_value_t = DEFAULT_COMM_RADIUS)]
    pub comm_radius: i32,
}

impl SimArgs {
    /// The run's parameters (no kills or liars: those are options of their
    /// own; the own fields searched afresh, as a robot agent makes them).
    pub fn params(&self) -> SimParams {
        SimParams {
            seed: self.seed,
            failures: self.failures,
            max_steps: self.max_steps,
            stall_steps: self.stall_steps,
            radius: self.radius,
            information: self.information,
            comm_radius: self.comm_radius,
            kills: Vec::new(),
            liars: Vec::new(),
            repair_fields: false,
        }
    }

    /// The same options as arguments, to hand to a child process.
    pub fn to_args(&self) -> Vec<String> {
        let mut v: Vec<String> = [
            "--seed",
            &self.seed.to_string(),
            "--max-steps",
            &self.max_steps.to_string(),
            "--stall-steps",
            &self.stall_steps.to_string(),
            "--radius",
            &self.radius.to_string(),
            "--information",
            self.information.name(),
            "--comm-radius",
            &self.comm_radius.to_string(),
        ]
        .map(String::from)
        .to_vec();
        if self.failures.any() {
            v.extend([
                "--failures".into(),
                format!("robot={},connection={}", self.failures.robot, self.failures.connection),
            ]);
        }
        v
    }
}
