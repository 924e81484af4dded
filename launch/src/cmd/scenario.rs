//! `trellis scenario`: load, check and show a scenario.

use crate::cli::ScenarioCmd;
use std::process::ExitCode;
use trellis_core::{exposure, render};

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
    let ceiling = |p: f64| exposure::completion_ceiling(bound, p);
    println!(
        "exposure   every complete run has a live robot on a voxel still to remove for at least {bound} robot-steps,"
    );
    println!(
        "           so with robot failures it completes with chance at most {:.3} (robot=0.001), {:.3} (robot=0.002)",
        ceiling(0.001),
        ceiling(0.002)
    );
    println!(
        "           and 9 runs of 10 with chance at most {:.2} (robot=0.001), {:.2} (robot=0.002)",
        exposure::at_least(9, 10, ceiling(0.001)),
        exposure::at_least(9, 10, ceiling(0.002))
    );
    if !a.no_layers {
        println!("\nlegend: I intersection, D disassembly, A assembly, . void, digit or @ robot\n");
        print!("{}", render::layers(&s, &s.robots));
    }
    Ok(ExitCode::SUCCESS)
}
