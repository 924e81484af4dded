//! `trellis experiments --campaign`: the swarm as processes under faults.
//!
//! Every test of [`TESTS_CAMPAIGN`] runs with [`AGENTS`] agent processes,
//! per seed, first without faults and then under each fault of
//! [`CONDITIONS`], as `trellis run --chaos` injects it. Drawn faults fall
//! within the first 80% of the fault-free run's steps, so that each one
//! strikes a run still going (a fault planned after the end would measure
//! nothing). Each trace is then checked: its steps must run 1, 2, ... with
//! none lost or repeated, and every voxel must be on the structure or
//! carried at the end.

use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::collections::HashSet;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use trellis_core::trace::{Record, TraceReader};

/// The tests of the campaign.
pub const TESTS_CAMPAIGN: [&str; 3] = [
    "scenarios/test4-translation-4robots-3dof.toml",
    "scenarios/test5-sand-timer-4robots-3dof.toml",
    "scenarios/test7-cube-5robots.toml",
];

/// Agent processes per run.
pub const AGENTS: usize = 32;

/// How long a step waits for intents in the campaign, in milliseconds: a
/// dropped intent costs a step this long, and round 1 waits half of it.
pub const STEP_TIMEOUT_MS: u64 = 200;

/// Steps without a voxel moving after which a run of the campaign counts
/// as deadlocked: more than twice the longest fault-free run of its tests.
pub const STALL_STEPS: u64 = 500;

/// The most steps of a run of the campaign: more than ten times the
/// longest fault-free run of its tests.
pub const MAX_STEPS: u64 = 3_000;

/// A run that takes longer than this is stopped and counted as not
/// completed (a safety stop; the report says it fired).
pub const RUN_LIMIT: Duration = Duration::from_secs(900);

/// The faults: a name, and the `--chaos` spec (the window is added).
pub const CONDITIONS: [(&str, Option<&str>); 10] = [
    ("no faults", None),
    ("10% of agents killed", Some("kill=0.1")),
    ("25% of agents killed", Some("kill=0.25")),
    ("40% of agents killed", Some("kill=0.4")),
    ("server killed twice", Some("server=2")),
    ("1% of messages dropped", Some("drop=0.01")),
    ("5% of messages dropped", Some("drop=0.05")),
    ("3 agents stalled 3 s", Some("stall=3:3")),
    ("1 robot lying (work done)", Some("liar=1:done")),
    ("2 robots lying (work done, neighbours failed)", Some("liar=1:done+2:neighbours")),
];

/// One run's outcome, a row of `campaign.csv`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct CampaignRow {
    /// The scenario's file stem.
    pub test: String,
    /// The fault's name.
    pub condition: String,
    /// The seed.
    pub seed: u64,
    /// The `--chaos` spec given.
    pub chaos: String,
    /// Whether the run reached the target.
    pub completed: bool,
    /// Steps of the trace.
    pub makespan: u64,
    /// Steps missing from the run of t (a gap in 1, 2, ...).
    pub steps_lost: u64,
    /// Steps present more than once.
    pub steps_repeated: u64,
    /// Voxels neither on the structure nor carried at the end.
    pub voxels_lost: i64,
    /// Whether the trace replays under the model's rules.
    pub valid: bool,
    /// Server restarts (resumed from the trace).
    pub restarts: u64,
    /// Robots failed during the run.
    pub failed: u64,
    /// Voxels put in a cell of neither shape (scaffolds) during the run.
    #[serde(default)]
    pub scaffolds: u64,
    /// Wall time, in seconds.
    pub wall_s: f64,
    /// Why the run did not complete, when it did not.
    pub note: String,
}

impl CampaignRow {
    fn key(&self) -> String {
        format!("{}|{}|{}", self.test, self.condition, self.seed)
    }
}

/// Runs the campaign over `seeds` seeds into `out`; the rows already in
/// `out/campaign.csv` are kept unless `force`. Returns the markdown table.
pub fn run(out: &Path, seeds: u64, force: bool, quiet: bool) -> anyhow::Result<String> {
    let runs = out.join("campaign-runs");
    std::fs::create_dir_all(&runs).with_context(|| runs.display().to_string())?;
    let csv = out.join("campaign.csv");
    let mut rows: Vec<CampaignRow> = if force || !csv.exists() { Vec::new() } else { super::read_rows(&csv)? };
    let mut writer = super::open_csv(&csv, force)?;
    let done: HashSet<String> = rows.iter().map(CampaignRow::key).collect();
    let exe = std::env::current_exe().context("locating the trellis executable")?;
    for test in TESTS_CAMPAIGN {
        let stem = Path::new(test).file_stem().and_then(|s| s.to_str()).unwrap_or("?").to_string();
        for seed in 0..seeds {
            // The fault-free run first: its length places the faults.
            let mut window_end = None;
            for (name, spec) in CONDITIONS {
                let key = format!("{stem}|{name}|{seed}");
                let existing = rows.iter().find(|r| r.key() == key && done.contains(&key)).cloned();
                let row = match existing {
                    Some(r) => r,
                    None => {
                        let chaos = spec.map(|s| format!("{s},window=10..{}", window_end.unwrap_or(200)));
                        let row = one(&exe, test, &stem, name, seed, chaos.as_deref(), &runs)?;
                        if !quiet {
                            eprintln!("{} {} seed {}: {}", stem, name, seed, outcome(&row));
                        }
                        writer
                            .serialize(&row)
                            .and_then(|_| writer.flush().map_err(Into::into))
                            .context("campaign.csv")?;
                        rows.push(row.clone());
                        row
                    }
                };
                if spec.is_none() {
                    window_end = Some((row.makespan * 4 / 5).max(11));
                }
            }
        }
    }
    let same: Vec<bool> = rows.iter().map(|r| as_without_faults(&runs, r)).collect();
    Ok(markdown(&rows, &same))
}

/// Where the campaign writes the trace of one run.
fn trace_path(runs: &Path, stem: &str, condition: &str, seed: u64) -> std::path::PathBuf {
    let slug: String = condition.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '-' }).collect();
    runs.join(format!("{stem}-{slug}-{seed}.jsonl"))
}

/// Whether a run's trace has the very steps of the fault-free run of its
/// test and seed (what a server resumed from its log must give).
fn as_without_faults(runs: &Path, r: &CampaignRow) -> bool {
    let steps = |p: std::path::PathBuf| {
        let text = std::fs::read_to_string(p).ok()?;
        Some(text.lines().filter(|l| l.starts_with("{\"t\":")).map(String::from).collect::<Vec<_>>())
    };
    let (a, b) = (
        steps(trace_path(runs, &r.test, &r.condition, r.seed)),
        steps(trace_path(runs, &r.test, CONDITIONS[0].0, r.seed)),
    );
    a.is_some() && a == b
}

fn outcome(r: &CampaignRow) -> String {
    match r.completed {
        true => format!("complete in {} steps, {:.1} s", r.makespan, r.wall_s),
        false => format!("NOT complete after {} steps ({})", r.makespan, r.note),
    }
}

/// Runs `trellis run` once and checks its trace.
fn one(
    exe: &Path,
    test: &str,
    stem: &str,
    name: &str,
    seed: u64,
    chaos: Option<&str>,
    runs: &Path,
) -> anyhow::Result<CampaignRow> {
    let trace = trace_path(runs, stem, name, seed);
    let mut c = Command::new(exe);
    c.args(["run", test, "--agents", &AGENTS.to_string(), "--seed", &seed.to_string(), "-q"])
        .args(["--step-timeout-ms", &STEP_TIMEOUT_MS.to_string(), "--stall-steps", &STALL_STEPS.to_string()])
        .args(["--max-steps", &MAX_STEPS.to_string(), "-o"])
        .arg(&trace)
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    if let Some(spec) = chaos {
        c.args(["--chaos", spec]);
    }
    let start = Instant::now();
    let mut child = c.spawn().context("starting trellis run")?;
    let mut note = String::new();
    while child.try_wait()?.is_none() {
        if start.elapsed() > RUN_LIMIT {
            let _ = child.kill();
            note = format!("stopped by the campaign's {} s safety limit", RUN_LIMIT.as_secs());
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let _ = child.wait();
    let wall_s = start.elapsed().as_secs_f64();
    let report: serde_json::Value = std::fs::read_to_string(trace.with_extension("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default();
    let mut row = check(&trace);
    if let Some(why) = report["server"]["stopped"].as_str() {
        note = why.to_string();
    }
    row.test = stem.to_string();
    row.condition = name.to_string();
    row.seed = seed;
    row.chaos = chaos.unwrap_or("").to_string();
    row.restarts = report["server_restarts"].as_array().map_or(0, |v| v.len() as u64);
    row.failed = report["server"]["failed"].as_u64().unwrap_or(0);
    row.wall_s = wall_s;
    if !row.completed && row.note.is_empty() {
        row.note = if note.is_empty() { "no report".into() } else { note };
    }
    Ok(row)
}

/// The trace's steps and its end: lost and repeated steps counted from
/// the t of every line, then the replay (the finished trace, or the log of
/// a run that did not finish).
fn check(trace: &Path) -> CampaignRow {
    let path = if trace.exists() { trace.to_path_buf() } else { trellis_core::trace::partial_path(trace) };
    let mut row = CampaignRow::default();
    let (lost, repeated) = match step_numbers(&path) {
        Ok(ts) => count_gaps(&ts),
        Err(e) => {
            row.note = e;
            return row;
        }
    };
    (row.steps_lost, row.steps_repeated) = (lost, repeated);
    // One replay checks the trace and counts its scaffolds: voxels put in
    // a cell of neither shape.
    let mut scaffolds = 0;
    let counted = TraceReader::open(&path).map_err(|e| e.to_string()).and_then(|r| {
        let s = trellis_core::Scenario::resolve(&r.header().scenario).map_err(|e| e.to_string())?;
        let mut up = HashSet::new();
        trellis_core::validate::replay(r, |_, cfg| {
            let now: HashSet<trellis_core::Cell> =
                cfg.lattice.iter().filter(|&c| s.region(c) == trellis_core::Region::Void).collect();
            scaffolds += now.difference(&up).count() as u64;
            up = now;
        })
        .map_err(|e| e.to_string())
    });
    match counted {
        Ok(v) => {
            let initial = v.scenario.configuration();
            let voxels = |c: &trellis_core::Configuration| {
                c.lattice.len() as i64 + c.robots().iter().filter(|r| r.carrying).count() as i64
            };
            row.voxels_lost = voxels(&initial) - voxels(&v.last);
            row.scaffolds = scaffolds;
            row.makespan = v.last_t;
            row.completed = v.recorded.is_some_and(|s| s.complete);
            row.valid = true;
        }
        Err(e) => row.note = e,
    }
    row
}

/// The t of every step line of a trace.
fn step_numbers(path: &Path) -> Result<Vec<u64>, String> {
    let mut r = TraceReader::open(path).map_err(|e| e.to_string())?;
    let mut ts = Vec::new();
    loop {
        match r.next_record() {
            Ok(Some(Record::Step(s))) => ts.push(s.t),
            Ok(Some(Record::Summary(_))) | Ok(None) | Err(trellis_core::trace::TraceError::Torn { .. }) => break,
            Err(e) => return Err(e.to_string()),
        }
    }
    Ok(ts)
}

/// Steps missing from 1..=max(t) and steps present more than once.
fn count_gaps(ts: &[u64]) -> (u64, u64) {
    let mut seen = HashSet::new();
    let repeated = ts.iter().filter(|t| !seen.insert(**t)).count() as u64;
    let max = ts.iter().copied().max().unwrap_or(0);
    (max - seen.len() as u64, repeated)
}

/// The campaign's table: per test and fault, over the seeds; `same[i]`
/// says whether row `i`'s steps are those of the fault-free run.
pub fn markdown(rows: &[CampaignRow], same: &[bool]) -> String {
    let seeds = rows.iter().map(|r| r.seed + 1).max().unwrap_or(0);
    let mut md = format!(
        "## Faults in multi-process runs\n\n\
         `trellis experiments --campaign`: each test as {AGENTS} agent processes (`trellis run --agents {AGENTS}`, \
         credentials on, each step fsynced), seeds 0 to {}, a step deadline of {STEP_TIMEOUT_MS} ms and a deadlock \
         declared after {STALL_STEPS} steps without a voxel moving (at most {MAX_STEPS} steps); the faults (`--chaos`) fall at steps drawn within \
         the first 80% of the fault-free run of the same seed. \"Steps lost or repeated\" counts gaps and repeats in \
         the trace's t; \"voxels lost\", voxels neither on the structure nor carried at the end; \"steps as without \
         faults\", the runs whose trace has exactly the steps of the fault-free run of their seed.\n\n",
        seeds.saturating_sub(1)
    );
    md.push_str(
        "| test | faults | completed | makespan (mean of completed) | steps lost or repeated | voxels lost | \
         robots failed (mean) | scaffolds (per run) | server restarts | steps as without faults | invalid traces |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for test in TESTS_CAMPAIGN {
        let stem = Path::new(test).file_stem().and_then(|s| s.to_str()).unwrap_or("?");
        for (name, _) in CONDITIONS {
            let ks: Vec<usize> =
                (0..rows.len()).filter(|&k| rows[k].test == stem && rows[k].condition == name).collect();
            let rs: Vec<&CampaignRow> = ks.iter().map(|&k| &rows[k]).collect();
            let alike = ks.iter().filter(|&&k| same.get(k).copied().unwrap_or(false)).count();
            if rs.is_empty() {
                continue;
            }
            let done: Vec<&&CampaignRow> = rs.iter().filter(|r| r.completed).collect();
            let makespan = match done.len() {
                0 => "-".to_string(),
                n => format!("{:.0}", done.iter().map(|r| r.makespan as f64).sum::<f64>() / n as f64),
            };
            let steps: u64 = rs.iter().map(|r| r.steps_lost + r.steps_repeated).sum();
            let voxels: i64 = rs.iter().map(|r| r.voxels_lost).sum();
            let failed = rs.iter().map(|r| r.failed as f64).sum::<f64>() / rs.len() as f64;
            let restarts: u64 = rs.iter().map(|r| r.restarts).sum();
            let scaffolds = rs.iter().map(|r| r.scaffolds as f64).sum::<f64>() / rs.len() as f64;
            let invalid = rs.iter().filter(|r| !r.valid).count();
            md += &format!(
                "| {stem} | {name} | {}/{} | {makespan} | {steps} | {voxels} | {failed:.1} | {scaffolds:.1} | {restarts} | {alike}/{} | {invalid} |\n",
                done.len(),
                rs.len(),
                rs.len()
            );
        }
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_and_repeats_are_counted_from_the_steps_t() {
        assert_eq!(count_gaps(&[1, 2, 3]), (0, 0));
        assert_eq!(count_gaps(&[1, 3, 3, 4]), (1, 1));
        assert_eq!(count_gaps(&[]), (0, 0));
    }
}
