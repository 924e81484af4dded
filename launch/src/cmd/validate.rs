//! `trellis validate`: replay a trace and check its summary.

use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;
use trellis_core::exposure;
use trellis_core::trace::TraceReader;
use trellis_core::validate::validate;

/// `trellis validate`.
#[derive(Args, Debug)]
pub struct ValidateCmd {
    /// The trace file (JSON Lines).
    pub trace: PathBuf,
}

/// The exit status of a trace whose every step is legal but that has no
/// summary line: its writer stopped before the end.
pub const CUT_SHORT: u8 = 3;

/// Runs the subcommand: exit 0 when every step is legal and the summary
/// line matches the replay, [`CUT_SHORT`] when every step present is legal
/// but the trace has no summary line, 1 otherwise.
pub fn run(a: &ValidateCmd) -> anyhow::Result<ExitCode> {
    let reader = TraceReader::open(&a.trace)?;
    let v = validate(reader)?;
    let s = &v.recomputed;
    println!("trace      {}", a.trace.display());
    println!("scenario   {}  (algorithm {}, seed {})", v.header.scenario.name, v.header.algorithm, v.header.seed);
    println!("complete   {}", s.complete);
    println!("makespan   {}", s.makespan);
    println!("distance   {}", s.distance);
    println!(
        "counts     detaches {}  attaches {}  handoffs {}  cleared {}  waits {}  failed_actions {}",
        s.detaches, s.attaches, s.handoffs, s.cleared, s.waits, s.failed_actions
    );
    let e = &v.exposure;
    println!(
        "exposure   {} where a robot failure would block work until it is cleared: {} on voxels still to remove (at least {} in any complete run), {} in cells still to fill",
        super::count(e.total(), "robot-step"),
        e.on_voxels_to_remove,
        exposure::bound(&v.scenario),
        e.in_cells_to_fill
    );
    if v.recorded.is_none() {
        if let Some(line) = v.torn {
            println!("torn       line {line} was being written when the writer stopped: left out");
        }
        eprintln!("error: {}: cut short after t={}: every step present is legal", a.trace.display(), v.last_t);
        return Ok(ExitCode::from(CUT_SHORT));
    }
    let mismatches = v.mismatches();
    if mismatches.is_empty() {
        println!("summary    matches the trace's summary line");
        Ok(ExitCode::SUCCESS)
    } else {
        for m in &mismatches {
            eprintln!("error: summary mismatch: {m}");
        }
        Ok(ExitCode::FAILURE)
    }
}
