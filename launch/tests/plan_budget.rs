//! The planner's memory budget holds for the whole process: a search made
//! to exceed it ends with a clear message and a valid partial trace, and
//! the process's peak resident memory stays within the budget. In a test
//! binary of its own, because the peak is read for all the children the
//! process has waited for.

use std::path::PathBuf;
use std::process::Command;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The largest peak resident memory of the children waited for, in bytes.
fn children_peak_rss() -> u64 {
    // SAFETY: getrusage only writes the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    assert_eq!(unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut u) }, 0);
    u.ru_maxrss as u64 * 1024
}

#[test]
fn a_search_past_its_memory_budget_stops_within_it_and_writes_a_valid_partial_trace() {
    let dir = std::env::temp_dir().join(format!("trellis-plan-budget-{}", std::process::id()));
    let trace = dir.join("plan.jsonl");
    let budget: u64 = 64 << 20;
    // 12 robots walking the rim of a rectangle in its plane: LaCAM, which
    // holds every node's configuration, and whose single-file robots
    // (none can pass another on the rim) send it through many nodes.
    let out = Command::new(env!("CARGO_BIN_EXE_trellis"))
        .args(["plan", "scenarios/test3-translation-2robots-2dof.toml", "--robots", "12", "--memory", "64MiB"])
        .args(["--quiet", "-o"])
        .arg(&trace)
        .current_dir(repo())
        .output()
        .unwrap();
    let peak = children_peak_rss();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}{stderr}");
    assert!(stderr.contains("ran out of the memory budget"), "{stderr}");
    assert!(stderr.contains("partial plan"), "{stderr}");
    assert!(stdout.contains("NOT complete") && stdout.contains("by LaCAM"), "{stdout}");
    // The budget holds to within a tenth (docs/testing.md): the search
    // counts its own structures, not the allocator's slack or the process.
    assert!(peak <= budget + budget / 10, "peak resident memory {} KiB over the budget of 64 MiB", peak >> 10);
    let v = Command::new(env!("CARGO_BIN_EXE_trellis")).arg("validate").arg(&trace).output().unwrap();
    let vout = String::from_utf8_lossy(&v.stdout);
    assert!(v.status.success(), "{vout}{}", String::from_utf8_lossy(&v.stderr));
    assert!(vout.contains("matches the trace's summary line"), "{vout}");
    // The partial plan did some of the work: a step of it detaches a voxel.
    let text = std::fs::read_to_string(&trace).unwrap();
    let detaches = text.lines().filter(|l| l.starts_with("{\"t\":") && l.contains("\"op\":\"detach\"")).count();
    assert!(detaches > 0, "no step of the partial plan detaches a voxel");
    let _ = std::fs::remove_dir_all(&dir);
}
