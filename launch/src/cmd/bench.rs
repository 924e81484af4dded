//! `trellis bench`: performance measured by real runs (never by timed
//! tests), in the figures that move least with the machine's load.

use anyhow::{anyhow, Context};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};
use trellis_planner::replan::{execute, ExecParams};
use trellis_planner::{Mode, SearchParams};

/// `trellis bench`.
#[derive(clap::Args, Debug)]
pub struct BenchCmd {
    /// What to measure.
    #[command(subcommand)]
    pub what: BenchWhat,
}

/// The benchmarks.
#[derive(clap::Subcommand, Debug)]
pub enum BenchWhat {
    /// The multi-process swarm: steps/s, step latency and agent memory per agent count.
    Run(BenchRun),
    /// The centralized planner on the test scenarios.
    Planner(BenchPlanner),
    /// The in-process swarm at scale: compile time, steps/s and robot actions/s.
    Simulate(BenchSimulate),
}

/// `trellis bench simulate`.
#[derive(clap::Args, Debug)]
pub struct BenchSimulate {
    /// Steps of the 40 x 40 x 4 slab translation with 200 robots.
    #[arg(long, default_value_t = 1_000)]
    pub slab_steps: u64,
    /// Steps of the 100,000-voxel box translation with 2,000 robots.
    #[arg(long, default_value_t = 200)]
    pub large_steps: u64,
    /// What the robots may know (see `trellis simulate --information`).
    #[arg(long, value_name = "MODE", default_value_t = trellis_core::Information::Gossip)]
    pub information: trellis_core::Information,
    /// The robots' own fields repaired from their last ones where they can
    /// be, not searched afresh (the same runs; see the robot agent's
    /// `own_field`).
    #[arg(long)]
    pub repair_fields: bool,
    /// Also where a step's time goes, by stage (a table per scenario).
    #[arg(long)]
    pub profile: bool,
}

/// `trellis bench run`.
#[derive(clap::Args, Debug)]
pub struct BenchRun {
    /// The scenario (robots are placed at random, one per agent).
    #[arg(long, default_value = "scenarios/b-rectangle-translation.toml")]
    pub scenario: PathBuf,
    /// Agent counts, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "4,16,32")]
    pub agents: Vec<usize>,
    /// Steps per run.
    #[arg(long, default_value_t = 300)]
    pub steps: u64,
    /// Where the runs' traces go.
    #[arg(long, default_value = "out/bench")]
    pub out: PathBuf,
    /// What the robots may know (see `trellis run --information`).
    #[arg(long, value_name = "MODE", default_value_t = trellis_core::Information::Gossip)]
    pub information: trellis_core::Information,
    /// Runs per agent count and setting (the medians are reported: one
    /// run's steps per second vary by a tenth and more on a loaded machine).
    #[arg(long, value_name = "K", default_value_t = 3)]
    pub repeat: usize,
}

/// `trellis bench planner`.
#[derive(clap::Args, Debug)]
pub struct BenchPlanner {
    /// The scenarios (default: scenarios/test*.toml).
    pub scenarios: Vec<PathBuf>,
    /// Seconds per search.
    #[arg(long, default_value_t = 60.0)]
    pub time_limit: f64,
    /// Bounded mode's expansion limit.
    #[arg(long, default_value_t = 2_000)]
    pub expand_limit: usize,
    /// Exact mode (A* with the admissible bound) instead of bounded.
    #[arg(long)]
    pub exact: bool,
    /// Also the scale scenarios: the bundled 60-robot slab and a 40 x 40 x 4
    /// slab shifted by 10 with 200 robots (placement seed 0).
    #[arg(long)]
    pub scale: bool,
}

/// Runs the subcommand.
pub fn run(a: &BenchCmd) -> anyhow::Result<ExitCode> {
    match &a.what {
        BenchWhat::Run(r) => bench_run(r),
        BenchWhat::Planner(p) => bench_planner(p),
        BenchWhat::Simulate(p) => bench_simulate(p),
    }
}

fn bench_run(a: &BenchRun) -> anyhow::Result<ExitCode> {
    let exe = std::env::current_exe()?;
    std::fs::create_dir_all(&a.out).with_context(|| a.out.display().to_string())?;
    println!(
        "information: {}; per robot and step an agent sends one round-1 message (its intent and a digest of at most \
         {} bytes, whatever the structure) and one round-2 intent, and takes in one round-1 message per robot in \
         radio range; `trellis bench simulate` counts the digests, which are the same in both runtimes",
        a.information,
        trellis_wire::gossip::MAX_DIGEST_BYTES
    );
    println!(
        "Each count runs {} times in each setting, alternating, and the figures are the medians: as `trellis run` \
         does (credentials: messages sealed and checked, the router admitting the run's processes only and \
         filtering what each may say; each step fsynced to the trace before its events go out), with \
         --insecure (nothing sealed or checked), and with --no-fsync (each step flushed, not fsynced).",
        a.repeat
    );
    println!(
        "CPU is that of all the run's processes (user and system, the launcher's included): over the whole run \
         per step; until step 1 began (the start-up: sessions, key agreements, the map) per agent; and over the \
         steps alone per agent and step. The context switches likewise, per agent and step, which move least with \
         the machine's load."
    );
    println!(
        "| agents | steps | steps/s | step p50 ms | step p99 ms | CPU ms per step | switches per agent-step | \
         start-up CPU ms per agent | steps' CPU ms per agent-step | steps' switches per agent-step | \
         agent RSS mean MiB | agent RSS max MiB | agent own MiB mean | agent own MiB max | steps/s insecure | with / insecure | steps/s no fsync | \
         with / no fsync |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for &n in &a.agents {
        let (mut secure, mut open, mut unsynced) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..a.repeat.max(1) {
            secure.push(one_run(&exe, a, n, "")?);
            open.push(one_run(&exe, a, n, "--insecure")?);
            unsynced.push(one_run(&exe, a, n, "--no-fsync")?);
        }
        // The median of a figure (a JSON pointer into the summaries).
        let median = |runs: &[serde_json::Value], at: &str| {
            let mut v: Vec<f64> =
                runs.iter().map(|r| r.pointer(at).and_then(|x| x.as_f64()).unwrap_or(f64::NAN)).collect();
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let sps = "/server/steps_per_s";
        let (with, insecure, no_fsync) = (median(&secure, sps), median(&open, sps), median(&unsynced, sps));
        println!(
            "| {n} | {} | {with:.0} | {:.2} | {:.2} | {:.1} | {:.1} | {:.1} | {:.2} | {:.1} | {:.1} | {:.1} | {:.1} | \
             {:.1} | {insecure:.0} | {:.2} | {no_fsync:.0} | {:.2} |",
            secure[0]["server"]["summary"]["makespan"],
            median(&secure, "/server/step_ms_p50"),
            median(&secure, "/server/step_ms_p99"),
            median(&secure, "/bench/cpu_ms_per_step"),
            median(&secure, "/bench/switches_per_agent_step"),
            median(&secure, "/bench/startup_cpu_ms_per_agent"),
            median(&secure, "/bench/steps_cpu_ms_per_agent_step"),
            median(&secure, "/bench/steps_switches_per_agent_step"),
            median(&secure, "/agent_rss_mib_mean"),
            median(&secure, "/agent_rss_mib_max"),
            median(&secure, "/agent_pss_mib_mean"),
            median(&secure, "/agent_pss_mib_max"),
            with / insecure,
            with / no_fsync,
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// One `trellis run` of `n` agents with the option `setting` (or none); its
/// summary, with what the run's processes used under `bench`.
fn one_run(exe: &std::path::Path, a: &BenchRun, n: usize, setting: &str) -> anyhow::Result<serde_json::Value> {
    let tag = if setting.is_empty() { String::new() } else { format!("-{}", setting.trim_start_matches('-')) };
    let trace = a.out.join(format!("run-{n}{tag}.jsonl"));
    let mut c = std::process::Command::new(exe);
    c.arg("run")
        .arg(&a.scenario)
        .args(["--information", a.information.name()])
        .args(["--agents", &n.to_string(), "--max-steps", &a.steps.to_string(), "-q", "-o"])
        .arg(&trace);
    if !setting.is_empty() {
        c.arg(setting);
    }
    let before = children_usage();
    let st = c
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .context("starting trellis run")?;
    let after = children_usage();
    let summary = trace.with_extension("summary.json");
    let text = std::fs::read_to_string(&summary)
        .with_context(|| format!("{} (trellis run exited with {st})", summary.display()))?;
    let mut v: serde_json::Value = serde_json::from_str(&text).with_context(|| summary.display().to_string())?;
    let steps = v.pointer("/server/summary/makespan").and_then(|x| x.as_f64()).unwrap_or(0.0).max(1.0);
    let agents = n.max(1) as f64;
    let (cpu_ms, switches) = ((after.0 - before.0) * 1e3, (after.1 - before.1) as f64);
    // What every process had used when step 1 began: the start-up.
    let start_cpu = v.pointer("/at_start/0").and_then(|x| x.as_f64()).unwrap_or(0.0);
    let start_sw = v.pointer("/at_start/1").and_then(|x| x.as_f64()).unwrap_or(0.0);
    v["bench"] = serde_json::json!({
        "cpu_ms_per_step": cpu_ms / steps,
        "switches_per_agent_step": switches / steps / agents,
        "startup_cpu_ms_per_agent": start_cpu / agents,
        "steps_cpu_ms_per_agent_step": (cpu_ms - start_cpu).max(0.0) / steps / agents,
        "steps_switches_per_agent_step": (switches - start_sw).max(0.0) / steps / agents,
    });
    Ok(v)
}

/// The CPU seconds (user and system) and context switches of this
/// process's descendants reaped so far: `trellis run` reaps every process
/// it starts, so once it is reaped they all count.
fn children_usage() -> (f64, u64) {
    // SAFETY: getrusage only writes the struct it is handed, which is a
    // plain C struct for which all zeroes is a valid value.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut u) } != 0 {
        return (0.0, 0);
    }
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 / 1e6;
    (secs(u.ru_utime) + secs(u.ru_stime), (u.ru_nvcsw + u.ru_nivcsw).max(0) as u64)
}

fn bench_planner(a: &BenchPlanner) -> anyhow::Result<ExitCode> {
    let mut files = a.scenarios.clone();
    if files.is_empty() {
        for e in std::fs::read_dir("scenarios").context("scenarios/")? {
            let p = e?.path();
            if p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("test") && n.ends_with(".toml")) {
                files.push(p);
            }
        }
        files.sort();
    }
    if files.is_empty() {
        return Err(anyhow!("no scenarios: give some, or run from the repository root"));
    }
    let mut scenarios = files.iter().map(|f| trellis_core::Scenario::load(f)).collect::<Result<Vec<_>, _>>()?;
    if a.scale {
        scenarios.push(trellis_core::Scenario::load(std::path::Path::new("scenarios/slab-shift-60robots.toml"))?);
        scenarios.push(trellis_core::Scenario::load(std::path::Path::new(SLAB))?);
    }
    println!(
        "| scenario | robots | complete | makespan | distance | expanded | nodes/s | search MiB | peak RSS MiB | wall s | \
         makespan / lower bound | plan by | proven optimal |"
    );
    println!("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|");
    for s in &scenarios {
        reset_peak_rss();
        let search = SearchParams {
            mode: if a.exact { Mode::Exact } else { Mode::Bounded { expand_limit: a.expand_limit } },
            time_limit: Some(Duration::from_secs_f64(a.time_limit)),
            ..SearchParams::default()
        };
        let params = ExecParams {
            search,
            failures: Default::default(),
            kills: Vec::new(),
            seed: 0,
            window: None,
            max_steps: 100_000,
        };
        let t0 = Instant::now();
        let r = execute(s, &params, &mut |_| {});
        let wall = t0.elapsed().as_secs_f64();
        match r {
            Ok(x) => {
                let st = &x.searches[0];
                let nps = st.expanded as f64 / (st.wall_ms.max(1) as f64 / 1e3);
                println!(
                    "| {} | {} | {} | {} | {} | {} | {:.0} | {:.1} | {:.1} | {:.2} | {:.2} | {} | {} |",
                    s.name,
                    s.robots.len(),
                    x.summary.complete,
                    x.summary.makespan,
                    x.summary.distance,
                    st.expanded,
                    nps,
                    st.peak_memory as f64 / 1048576.0,
                    peak_rss_kib() as f64 / 1024.0,
                    wall,
                    x.summary.makespan as f64 / st.lower_bound.max(1) as f64,
                    st.engine.name(),
                    if st.proven_optimal { "yes" } else { "no" },
                );
            }
            // Expansions per second are worth reporting for a search that
            // ran out of time too.
            Err(e @ trellis_planner::SearchError::Time { expanded, .. }) => {
                println!(
                    "| {} | {} | no plan: {e} | | | {expanded} | {:.0} | | | {wall:.2} | | | |",
                    s.name,
                    s.robots.len(),
                    expanded as f64 / wall
                )
            }
            Err(e) => println!("| {} | {} | no plan: {e} | | | | | | | {wall:.2} | | | |", s.name, s.robots.len()),
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Resets this process's peak resident memory (Linux: `clear_refs` 5), so
/// that each scenario's row reports its own; where it cannot, the peak is
/// the process's so far.
fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// This process's peak resident memory since the last reset, from /proc (0
/// where there is none).
fn peak_rss_kib() -> u64 {
    super::status_kib("self", "VmHWM:")
}

/// The swarm-size slab, as `trellis run` and `bench run --scenario` take it.
const SLAB: &str = "scenarios/slab-40x40x4-200robots.toml";

/// A box of `size` cells translated by `by` along x, with `robots` robots
/// placed at random (placement seed 0).
fn translation(name: &str, size: [i32; 3], by: i32, robots: usize) -> anyhow::Result<trellis_core::Scenario> {
    let [x, y, z] = size.map(|v| v - 1);
    let src = format!(
        "name = \"{name}\"\nrobots = {{ count = {robots}, seed = 0 }}\n[initial]\nbox = {{ min = [0, 0, 0], max = [{x}, {y}, {z}] }}\n\
         [target]\ntranslate = {{ by = [{by}, 0, 0], shape = {{ box = {{ min = [0, 0, 0], max = [{x}, {y}, {z}] }} }} }}\n"
    );
    Ok(trellis_core::Scenario::from_toml(&src, name)?)
}

fn bench_simulate(a: &BenchSimulate) -> anyhow::Result<ExitCode> {
    let cases = [
        (trellis_core::Scenario::load(std::path::Path::new(SLAB))?, a.slab_steps),
        (translation("box-100x100x10-2000robots", [100, 100, 10], 10, 2000)?, a.large_steps),
    ];
    println!("information: {}; own fields {}", a.information, if a.repair_fields { "repaired" } else { "searched" });
    println!(
        "| scenario | voxels | robots | compile ms | steps | complete | steps/s | robot decisions/s | robot actions/s \
         | digests per robot-step | bytes per robot-step | largest digest (bytes) | fields per robot-step \
         | repaired | faces per field |"
    );
    println!("|---|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut profiles = Vec::new();
    for (s, steps) in cases {
        let t0 = Instant::now();
        let map = trellis_compiler::compile(&s, trellis_compiler::Ordering::Auto);
        let compile_ms = t0.elapsed().as_secs_f64() * 1e3;
        let p = trellis_lattice_server::SimParams {
            max_steps: steps,
            information: a.information,
            repair_fields: a.repair_fields,
            ..Default::default()
        };
        let mut actions = 0u64;
        let t1 = Instant::now();
        let out = trellis_simulator::simulate(&s, &map, &p, &mut |rec| actions += rec.actions.len() as u64);
        let secs = t1.elapsed().as_secs_f64().max(1e-9);
        let done = out.records.len() as f64;
        let (g, w) = (out.gossip, out.gossip.fields);
        let per = |x: u64| x as f64 / g.robot_steps.max(1) as f64;
        println!(
            "| {} | {} | {} | {:.0} | {} | {} | {:.1} | {:.0} | {:.0} | {:.3} | {:.1} | {} | {:.3} | {:.0}% | {:.0} |",
            s.name,
            s.initial.len(),
            s.robots.len(),
            compile_ms,
            out.records.len(),
            out.summary.complete,
            done / secs,
            done * s.robots.len() as f64 / secs,
            actions as f64 / secs,
            per(g.digests),
            per(g.bytes),
            g.max_bytes,
            per(w.searches),
            100.0 * w.repaired as f64 / w.searches.max(1) as f64,
            w.faces as f64 / w.searches.max(1) as f64,
        );
        profiles.push((s.name.clone(), out.records.len().max(1), out.profile));
    }
    if a.profile {
        for (name, steps, p) in profiles {
            print_profile(&name, steps, &p);
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The table of `trellis bench simulate --profile` for one scenario: each
/// stage's wall-clock time per step and its share of the steps' time, and
/// within round 1 the robots' own time per step summed over robots (CPU
/// time on whichever threads ran them).
fn print_profile(name: &str, steps: usize, p: &trellis_simulator::profile::Profile) {
    let stages = [
        ("views", p.views),
        ("round 1: propose", p.propose),
        ("round 2: resolve", p.resolve),
        ("digests delivered", p.deliver),
        ("commit (arbitration, step)", p.commit),
        ("observe", p.observe),
    ];
    let total: f64 = stages.iter().map(|s| s.1.as_secs_f64()).sum::<f64>().max(1e-9);
    let per_step = |d: Duration| d.as_secs_f64() * 1e3 / steps as f64;
    println!("\n{name}: where a step's time goes ({steps} steps)\n");
    println!("| stage | ms per step | share |");
    println!("|---|---:|---:|");
    for (stage, d) in stages {
        println!("| {stage} | {:.3} | {:.0}% |", per_step(d), 100.0 * d.as_secs_f64() / total);
    }
    let m = p.minds;
    for (part, d) in [("beliefs", m.belief), ("own guides", m.guide), ("policy and digests", m.policy)] {
        println!("| in round 1, robots' {part} (CPU, all robots) | {:.3} | |", per_step(d));
    }
}
