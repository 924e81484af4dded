//! `trellis scenario`: load, check and show a scenario.

use clap::Args;
use std::process::ExitCode;
use trellis_core::{exposure, render};
use trellis_wire::ScenarioArgs;

/// `trellis scenario`.
#[derive(Args, Debug)]
pub struct ScenarioCmd {
    /// The scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Leave out the layer drawings.
    #[arg(long)]
    pub no_layers: bool,
}

/// Runs the subcommand.
pub fn run(a: &ScenarioCmd) -> anyhow::Result<ExitCode> {
    let s = super::load_scenario(&a.scenario)?;
    let c = s.region_counts();
    println!("scenario   {}", s.name);
    if !s.description.is_empty() {
        println!("           {}", s.description);
    }
    println!("regions    assembly {}  disassembly {}  intersection {}", c.assembly, c.disassembly, c.intersection);
    println!("voxels     initial {}  target {}", s.initial.len(), s.target.len());
    let carrying = s.robots.iter().filter(|r| r.carrying).count();
    println!("robots     {} ({carrying} carrying)", s.robots.len());
    println!("bounds     {} .. {}", s.bounds.min, s.bounds.max);
    println!("plane      {}", s.plane.map_or("none (full surface, 3 degrees of freedom)", |p| p.as_str()));
    let bound = exposure::bound(&s);
    println!(
        "exposure   every complete run has a live robot on a voxel still to remove for at least {}",
        super::count(bound, "robot-step")
    );
    println!("           (a failure there blocks the voxel until a live neighbour clears the failed robot)");
    if !a.no_layers {
        println!("\nlegend: I intersection, D disassembly, A assembly, . void, digit or @ robot (in its body cell)\n");
        print!("{}", render::layers(&s, &s.robots));
    }
    println!("\nrobots, where they stand:");
    print!("{}", render::robots(&s, &s.robots));
    Ok(ExitCode::SUCCESS)
}
