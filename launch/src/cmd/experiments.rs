//! `trellis experiments`: reproduces the reference study's comparison.

use crate::study::runs::{execute_run, plan_runs, Budget, Row, RunSpec, TESTS};
use crate::study::{charts, report};
use anyhow::Context;
use std::collections::{HashSet, VecDeque};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::{mpsc, Mutex};

/// `trellis experiments`.
#[derive(clap::Args, Debug)]
pub struct ExperimentsCmd {
    /// Where results.csv, results.md and the charts go.
    #[arg(long, default_value = "out/experiments")]
    pub out: PathBuf,
    /// Run again the runs whose results exist.
    #[arg(long)]
    pub force: bool,
    /// Seeds per distributed point.
    #[arg(long, default_value_t = 10)]
    pub seeds: u64,
    /// Seconds per planner search.
    #[arg(long, default_value_t = 60.0)]
    pub plan_time_limit: f64,
    /// Steps without progress before a swarm run counts as deadlocked.
    #[arg(long, default_value_t = 3_000)]
    pub stall_steps: u64,
    /// Worker threads (default: the cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    /// The swarm's information modes to run (comma-separated): local,
    /// gossip, oracle. The failure runs are gossip's.
    #[arg(long, value_name = "MODES", value_delimiter = ',', default_value = "local,gossip,oracle")]
    pub information: Vec<trellis_core::Information>,
    /// Instead of the study's comparison, the campaign of faults: tests 4,
    /// 5 and 7 as 32 agent processes, per seed (--seeds, say 5) without
    /// faults, with agents killed, the server killed twice, messages
    /// dropped, agents stalled and robots lying; into campaign.csv and
    /// campaign.md.
    #[arg(long)]
    pub campaign: bool,
}

/// Runs the subcommand.
pub fn run(a: &ExperimentsCmd) -> anyhow::Result<ExitCode> {
    let root = Path::new(".");
    for t in TESTS {
        anyhow::ensure!(root.join(t).exists(), "{t} not found: run trellis experiments from the repository root");
    }
    std::fs::create_dir_all(&a.out).with_context(|| a.out.display().to_string())?;
    if a.campaign {
        let md = crate::study::campaign::run(&a.out, a.seeds, a.force, a.quiet)?;
        let md_path = a.out.join("campaign.md");
        std::fs::write(&md_path, &md).with_context(|| md_path.display().to_string())?;
        println!("{md}");
        println!("wrote {} and {}", a.out.join("campaign.csv").display(), md_path.display());
        return Ok(ExitCode::SUCCESS);
    }
    let csv = a.out.join("results.csv");
    let mut rows: Vec<Row> = if a.force || !csv.exists() { Vec::new() } else { crate::study::read_rows(&csv)? };
    let done: HashSet<String> = rows.iter().map(|r| r.key.clone()).collect();
    let wanted = |r: &RunSpec| r.information.is_none_or(|i| a.information.contains(&i));
    let todo: VecDeque<RunSpec> =
        plan_runs(a.seeds).into_iter().filter(|r| wanted(r) && !done.contains(&r.key())).collect();
    let total = todo.len();
    let skipped = done.len();
    let budget = Budget { plan_time_limit: a.plan_time_limit, stall_steps: a.stall_steps };
    let bar = (!a.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr())).then(|| {
        let b = indicatif::ProgressBar::new(total as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {elapsed} ({eta} left) {msg}")
                .expect("valid template"),
        );
        b
    });
    if !a.quiet {
        eprintln!("{total} runs to do ({skipped} already in {})", csv.display());
    }
    let queue = Mutex::new(todo);
    let jobs = a.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get())).max(1);
    let (tx, rx) = mpsc::channel::<Row>();
    let mut writer = crate::study::open_csv(&csv, a.force)?;
    std::thread::scope(|scope| -> anyhow::Result<()> {
        for _ in 0..jobs {
            let tx = tx.clone();
            let queue = &queue;
            let budget = &budget;
            scope.spawn(move || loop {
                let Some(spec) = queue.lock().expect("queue").pop_front() else { break };
                if tx.send(execute_run(&spec, root, budget)).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        for row in rx {
            writer.serialize(&row).and_then(|_| writer.flush().map_err(Into::into)).context("results.csv")?;
            if let Some(b) = &bar {
                b.set_message(format!("{} {:?} seed {}", row.scenario, row.algorithm, row.seed));
                b.inc(1);
            }
            rows.push(row);
        }
        Ok(())
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let tests: Vec<String> =
        TESTS.iter().filter_map(|t| trellis_core::Scenario::load(&root.join(t)).ok().map(|s| s.name)).collect();
    let md = report::markdown(&rows, &tests);
    let md_path = a.out.join("results.md");
    std::fs::write(&md_path, &md).with_context(|| md_path.display().to_string())?;
    let charts = if charts::init_font() {
        charts::write_all(&a.out, &rows, &tests).map_err(|e| anyhow::anyhow!("charts: {e}"))?
    } else {
        eprintln!("warning: no DejaVu or Liberation font found; charts skipped (install fonts-dejavu-core)");
        Vec::new()
    };
    println!("{md}");
    println!("wrote {}, {} and {} charts", csv.display(), md_path.display(), charts.len());
    Ok(ExitCode::SUCCESS)
}
