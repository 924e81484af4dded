//! `trellis run`: the launcher of a multi-process swarm run.
//!
//! It starts the lattice-server (the run's zenoh router, on a free loopback
//! port unless told otherwise), the compiler and one agent process per robot
//! (its own executable in the `server`, `compiler` and `agent` roles), follows
//! the start of each step to kill agents on schedule, and reaps every child
//! on every way out: the end of the run, an error, or Ctrl-C. On Linux the
//! children also die with the launcher (`PR_SET_PDEATHSIG`) should it be
//! killed itself. A server that dies before the end is started again,
//! resumed from the trace (`server`); `follow` injects the faults of
//! `--kill`, `--kill-rate` and `--chaos` ([`chaos`]).

pub mod chaos;
mod follow;
mod server;

use super::credentials::{Inputs, RunCredentials};
use anyhow::{anyhow, Context};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::{ExitCode, Stdio};
use std::str::FromStr;
use std::time::Duration;
use tokio::process::{Child, Command};
use trellis_core::RobotId;
use trellis_wire::{Identity, Keys, NetArgs, ScenarioArgs};

/// `trellis run`.
#[derive(clap::Args, Debug, Clone)]
pub struct RunCmd {
    /// The scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Agent processes, one per robot (default: the scenario's robots). Any
    /// other count places that many robots at random, as --robots N does.
    #[arg(long, value_name = "N")]
    pub agents: Option<usize>,
    /// Start only the agents of the first K robots here; the others join
    /// from other hosts (`robot-agent --connect ... --run R --robot ID`).
    #[arg(long, value_name = "K")]
    pub local_agents: Option<usize>,
    /// Where to write the trace (the summary goes beside it, as .summary.json).
    #[arg(short, long, value_name = "TRACE", default_value = "out/run.jsonl")]
    pub output: PathBuf,
    /// Crash agents when their view of a step arrives: ID@STEP, comma-separated
    /// (the agent ends abruptly, as a killed one does, at exactly that step).
    #[arg(long, value_name = "ID@STEP", value_delimiter = ',')]
    pub kill: Vec<KillAt>,
    /// At every step, SIGKILL each live agent with this probability (seeded by --seed).
    #[arg(long, value_name = "P", default_value_t = 0.0)]
    pub kill_rate: f64,
    /// Inject faults, drawn from --seed: kill=F (that fraction of the agents
    /// crashed), server=K (the server killed K times; server-at=T+T at
    /// those steps), stall=K:SECS (K agents stopped that long), drop=P (each
    /// agent drops that fraction of the messages it sends), window=A..B
    /// (the steps drawn faults fall in; default 10..200), delay=P:MS (each
    /// agent delays that fraction of its messages by MS), liar=ID:MODE
    /// (that robot's digests lie, as `trellis simulate --liars`; several as
    /// ID:MODE+ID:MODE). E.g. `kill=0.1,server=2`.
    #[arg(long, value_name = "SPEC")]
    pub chaos: Option<chaos::ChaosSpec>,
    /// The run's name (the key prefix trellis/RUN/); default: one per launcher.
    #[arg(long)]
    pub run: Option<String>,
    /// Join a zenoh router (e.g. a zenohd at tcp/HOST:7447) instead of making
    /// the lattice-server the router.
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// Where the lattice-server listens as the router (default: a free port on 127.0.0.1).
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// Seed, failures (drawn by the server), limits and view radius.
    #[command(flatten)]
    pub sim: trellis_lattice_server::args::SimArgs,
    /// The compiler's ordering: frontier, skeleton, frep, safe or auto.
    #[arg(long, default_value = "auto")]
    pub ordering: trellis_compiler::Ordering,
    /// How long a step waits for intents, in milliseconds.
    #[arg(long, value_name = "MS", default_value_t = trellis_lattice_server::process::DEFAULT_STEP_TIMEOUT_MS)]
    pub step_timeout_ms: u64,
    /// The run's secret (64 hexadecimal digits; see `trellis credentials`),
    /// for runs whose agents on other hosts hold credentials made from it.
    /// Default: a fresh one, which only this launcher's processes know.
    #[arg(long, value_name = "FILE")]
    pub secret: Option<PathBuf>,
    /// Run without credentials: nothing signed or checked, the router open
    /// to anyone who reaches it. A baseline to measure their cost.
    #[arg(long, conflicts_with = "secret")]
    pub insecure: bool,
    /// Write each step to the trace without waiting for the disk (see
    /// `trellis server --no-fsync`).
    #[arg(long)]
    pub no_fsync: bool,
    /// The lease and the server's grace, handed on to every process.
    #[command(flatten)]
    pub patience: trellis_wire::args::Patience,
    /// A lattice-server that dies before the run ends is started again,
    /// resumed from the trace, at most this many times.
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub server_restarts: u32,
    /// Go on with the run whose trace this is (its log, left by a run
    /// whose launcher or machine died), with the run's own options: the
    /// server rebuilds the structure from the log and continues with the
    /// next step; the agents start afresh, knowing only the map and what
    /// they see (so the steps that follow are not the ones the run would
    /// have taken, but they follow from its state). Replaces --output.
    #[arg(long, value_name = "TRACE")]
    pub resume: Option<PathBuf>,
    /// No progress display.
    #[arg(long, short)]
    pub quiet: bool,
}

/// A scheduled kill: robot `robot`'s agent when step `step` begins.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KillAt {
    /// The robot.
    pub robot: RobotId,
    /// The step.
    pub step: u64,
}

impl FromStr for KillAt {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (r, t) = s.split_once('@').ok_or_else(|| format!("`{s}`: expected ID@STEP, e.g. 2@20"))?;
        Ok(KillAt {
            robot: r.trim().parse().map_err(|_| format!("`{s}`: `{r}` is not a robot id"))?,
            step: t.trim().parse().map_err(|_| format!("`{s}`: `{t}` is not a step"))?,
        })
    }
}

/// The server's report (as it prints it) and what the launcher saw.
#[derive(Debug, Serialize)]
pub struct LaunchReport {
    /// The server's report.
    pub server: serde_json::Value,
    /// Agent processes started here.
    pub local_agents: usize,
    /// Agents killed: robot, step, milliseconds from the kill until the
    /// server's events recorded the robot as failed (None if never).
    pub kills: Vec<(RobotId, u64, Option<u64>)>,
    /// Largest resident memory of an agent process seen, in MiB.
    pub agent_rss_mib_max: f64,
    /// Mean of the agents' largest resident memory, in MiB.
    pub agent_rss_mib_mean: f64,
    /// Largest own memory of an agent process seen (its proportional set
    /// size: shared pages split among the processes that map them), in MiB.
    pub agent_pss_mib_max: f64,
    /// Mean of the agents' largest own memory, in MiB.
    pub agent_pss_mib_mean: f64,
    /// What `--chaos` injected, in words.
    pub chaos: Option<String>,
    /// Agents stopped: robot, step, seconds.
    pub stalls: Vec<(RobotId, u64, f64)>,
    /// The server's deaths before the end of the run, each followed by a
    /// restart resumed from the trace: the last step it had begun.
    pub server_restarts: Vec<u64>,
    /// Process ids: server, compiler, agents by robot.
    pub pids: Vec<(String, u32)>,
    /// Where the processes' logs are.
    pub logs: String,
    /// CPU milliseconds and context switches of the launcher and every
    /// process it started when the first step began: the start-up, which
    /// `trellis bench run` reports apart from the steps.
    pub at_start: Option<(f64, u64)>,
    /// Per robot: its facts that the agents found false, and how many
    /// agents suspect it, as their logs say at the end (robots' lies).
    pub contradicted: std::collections::BTreeMap<RobotId, (u64, u32)>,
    /// The robots that two agents or more caught lying.
    pub suspects: Vec<RobotId>,
}

struct Proc {
    role: String,
    robot: Option<RobotId>,
    child: Child,
    pid: u32,
    rss_max_kib: u64,
    pss_max_kib: u64,
}

/// Runs the subcommand.
pub fn run(a: &RunCmd) -> anyhow::Result<ExitCode> {
    trellis_wire::runtime(2)?.block_on(launch(a))
}

async fn launch(a: &RunCmd) -> anyhow::Result<ExitCode> {
    // Listening from the start: a signal that comes while children are
    // being started is kept for the loop below.
    let mut shutdown = trellis_wire::Shutdown::listen().context("listening for Ctrl-C")?;
    a.sim.params().check().map_err(|e| anyhow!(e))?;
    let (scenario_args, scenario) = scenario_of(a)?;
    let ids: Vec<RobotId> = scenario.robots.iter().map(|r| r.id).collect();
    if let Some(k) = a.kill.iter().find(|k| !ids.contains(&k.robot)) {
        return Err(anyhow!("--kill {}@{}: the scenario has no robot {}", k.robot, k.step, k.robot));
    }
    let plan = a.chaos.as_ref().map(|c| c.plan(&ids, a.sim.seed)).unwrap_or_default();
    if let Some(l) = plan.liars.iter().find(|l| !ids.contains(&l.robot)) {
        return Err(anyhow!("--chaos liar={}: the scenario has no robot {}", l.robot, l.robot));
    }
    if a.chaos.is_some() {
        eprintln!("chaos: {}", plan.describe());
    }
    // The planned crashes are kills at a step, as --kill asks for.
    let mut with_plan = a.clone();
    with_plan.kill.extend(plan.kills.iter().map(|&(robot, step)| KillAt { robot, step }));
    if let Some(r) = &a.resume {
        with_plan.output = trellis_lattice_server::process::finished_path(r);
    }
    let a = &with_plan;
    let run = a.run.clone().unwrap_or_else(|| format!("r{}", std::process::id()));
    let keys = Keys::new(&run).map_err(|e| anyhow!("--run: {e}"))?;
    let nets = endpoints(a, &run)?;
    let join = &nets.1;
    trellis_core::trace::create_parent(&a.output)?;
    let logs = a.output.with_extension("logs");
    std::fs::create_dir_all(&logs).with_context(|| logs.display().to_string())?;
    let credentials = RunCredentials::make(a.insecure, a.secret.as_deref(), &ids, &run)?;
    let mut started = start(a, &scenario_args, &nets, &ids, &logs, &credentials, &plan)?;
    if !a.quiet {
        eprintln!(
            "run {run}: server pid {}, compiler and {} agent processes started; logs in {}",
            started.server.pid,
            started.local,
            logs.display()
        );
    }
    let mut watcher = credentials.watcher()?;
    let f = follow::Follow { a, keys: &keys, join, ids: &ids, guard: &mut watcher, plan: &plan };
    let outcome = follow::follow(f, &mut started.server, &mut started.procs, &mut shutdown).await;
    // Every way out reaps every child.
    let followed = match outcome {
        Ok(x) => x,
        Err(e) => {
            let _ = started.server.child.start_kill();
            reap(&mut started.procs, Duration::from_millis(0)).await;
            let _ = started.server.child.wait().await;
            return Err(e);
        }
    };
    let Some(ended) = followed.ended.as_ref() else {
        stop_all(&mut started).await;
        eprintln!("interrupted: every process of run {run} stopped");
        return Ok(ExitCode::from(130));
    };
    let Some(line) = ended.report() else {
        reap(&mut started.procs, Duration::from_secs(5)).await;
        return Err(anyhow!(
            "the lattice-server exited ({}) without a report; see {}",
            ended.status,
            logs.join(format!("server.{}.log", started.server.restarts.len())).display()
        ));
    };
    let server_report: serde_json::Value = serde_json::from_str(line).context("the server's report")?;
    let mut report = finish(started, server_report, &followed, &logs).await;
    let end = report.server["summary"]["makespan"].as_u64();
    report.chaos = a.chaos.as_ref().map(|_| plan.describe_until(end));
    record(a, &scenario.name, &report, ended.status)
}

/// The scenario as the run's processes load it: `--agents` re-places the
/// robots when it changes their number.
fn scenario_of(a: &RunCmd) -> anyhow::Result<(ScenarioArgs, trellis_core::Scenario)> {
    let mut scenario_args = a.scenario.clone();
    let base = scenario_args.load()?;
    if let Some(n) = a.agents.filter(|&n| n != base.robots.len() || scenario_args.robots.is_some()) {
        scenario_args.robots = Some(n);
    }
    let scenario = scenario_args.load()?;
    Ok((scenario_args, scenario))
}

/// Where the server hosts the run and where the others join it: a router
/// given by --connect, or the server itself listening (on a free loopback
/// port unless --listen says where).
fn endpoints(a: &RunCmd, run: &str) -> anyhow::Result<(NetArgs, NetArgs)> {
    let net = |connect: Vec<String>, listen: Vec<String>| NetArgs {
        run: run.to_string(),
        connect,
        listen,
        patience: a.patience.clone(),
    };
    if !a.connect.is_empty() {
        let n = net(a.connect.clone(), vec![]);
        return Ok((n.clone(), n));
    }
    let listen = if a.listen.is_empty() {
        vec![format!("tcp/127.0.0.1:{}", trellis_wire::free_port().context("finding a free port")?)]
    } else {
        a.listen.clone()
    };
    Ok((net(vec![], listen.clone()), net(listen, vec![])))
}

/// The processes of a run, once started.
struct Started {
    server: server::Server,
    /// The compiler and the local agents.
    procs: Vec<Proc>,
    /// Agents started here.
    local: usize,
    /// (role, pid) of every process.
    pids: Vec<(String, u32)>,
}

/// Starts the server, the compiler and the local agents, each running this
/// executable (so the processes of one run are built from the same sources),
/// the server hosting the run as `nets.0` says and the others joining it as
/// `nets.1` says; each agent drops and delays its messages as `plan` says.
fn start(
    a: &RunCmd,
    scenario_args: &ScenarioArgs,
    nets: &(NetArgs, NetArgs),
    ids: &[RobotId],
    logs: &Path,
    credentials: &RunCredentials,
    plan: &chaos::ChaosPlan,
) -> anyhow::Result<Started> {
    let (host, join) = nets;
    let exe = std::env::current_exe().context("locating the trellis executable")?;
    let scen = scenario_args.to_args();
    let mut server_args = vec!["server".to_string()];
    server_args.extend(scen.iter().cloned());
    server_args.extend(host.to_args());
    server_args.extend(
        ["-o", &a.output.display().to_string(), "--step-timeout-ms", &a.step_timeout_ms.to_string()].map(String::from),
    );
    server_args.extend(a.sim.to_args());
    if a.resume.is_some() {
        server_args.extend(["--resume".to_string(), a.output.display().to_string()]);
    }
    server_args.extend(credentials.args());
    if a.no_fsync {
        server_args.push("--no-fsync".into());
    }
    let users = credentials.users_args(host);
    server_args.extend(users.iter().cloned());
    let server_inputs = credentials.inputs(Identity::Server, !users.is_empty());
    let server = server::Server::start(&exe, server_args, logs, server_inputs)?;
    let mut compiler_args = vec!["compiler".to_string()];
    compiler_args.extend(scen.iter().cloned());
    compiler_args.extend(join.to_args());
    compiler_args.extend(["--ordering".into(), format!("{:?}", a.ordering).to_lowercase()]);
    compiler_args.extend(credentials.args());
    let compiler =
        spawn(&exe, &compiler_args, &logs.join("compiler.log"), false, credentials.inputs(Identity::Compiler, false))?;
    let mut procs = vec![Proc {
        role: "compiler".into(),
        robot: None,
        pid: compiler.id().unwrap_or(0),
        child: compiler,
        rss_max_kib: 0,
        pss_max_kib: 0,
    }];
    let local = a.local_agents.unwrap_or(ids.len()).min(ids.len());
    for &id in &ids[..local] {
        let mut args =
            vec!["agent".to_string(), "--robot".into(), id.to_string(), "--seed".into(), a.sim.seed.to_string()];
        args.extend(join.to_args());
        args.extend(credentials.args());
        // A scheduled kill is the agent's own crash at that step, so that
        // the failure lands on the step asked for however loaded the machine.
        if let Some(k) = a.kill.iter().find(|k| k.robot == id) {
            args.extend(["--crash-at".to_string(), k.step.to_string()]);
        }
        if plan.drop > 0.0 {
            args.extend(["--drop".to_string(), plan.drop.to_string()]);
        }
        if plan.delay.0 > 0.0 {
            args.extend(["--delay".to_string(), format!("{}:{}", plan.delay.0, plan.delay.1)]);
        }
        if let Some(l) = plan.liars.iter().find(|l| l.robot == id) {
            args.extend(["--lie".to_string(), l.lie.as_arg().to_string()]);
        }
        let inputs = credentials.inputs(Identity::Robot(id), false);
        let c = spawn(&exe, &args, &logs.join(format!("agent-{id}.log")), false, inputs)?;
        procs.push(Proc {
            role: format!("agent {id}"),
            robot: Some(id),
            pid: c.id().unwrap_or(0),
            child: c,
            rss_max_kib: 0,
            pss_max_kib: 0,
        });
    }
    let mut pids = vec![("server".to_string(), server.pid)];
    pids.extend(procs.iter().map(|p| (p.role.clone(), p.pid)));
    for (role, pid) in &pids {
        tracing::debug!("{role}: pid {pid}");
    }
    Ok(Started { server, procs, local, pids })
}

/// Stops every process of an interrupted run: SIGTERM, then SIGKILL for
/// what has not gone within 3 s.
async fn stop_all(started: &mut Started) {
    signal(started.server.pid, libc::SIGTERM);
    for p in &started.procs {
        signal(p.pid, libc::SIGTERM);
    }
    let server = &mut started.server.child;
    if tokio::time::timeout(Duration::from_secs(3), server.wait()).await.is_err() {
        let _ = server.start_kill();
        let _ = server.wait().await;
    }
    reap(&mut started.procs, Duration::from_secs(3)).await;
}

/// After the server's last exit: every child reaped, and the launcher's
/// report.
async fn finish(
    mut started: Started,
    server: serde_json::Value,
    followed: &follow::Followed,
    logs: &Path,
) -> LaunchReport {
    reap(&mut started.procs, Duration::from_secs(5)).await;
    let mib = |of: fn(&Proc) -> u64| -> Vec<f64> {
        started.procs.iter().filter(|p| p.robot.is_some() && of(p) > 0).map(|p| of(p) as f64 / 1024.0).collect()
    };
    let (rss, pss) = (mib(|p| p.rss_max_kib), mib(|p| p.pss_max_kib));
    let mean = |v: &[f64]| if v.is_empty() { 0.0 } else { v.iter().sum::<f64>() / v.len() as f64 };
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    let suspicion = suspicion(&started.procs, logs);
    LaunchReport {
        contradicted: suspicion
            .contradicted
            .iter()
            .map(|(&o, &n)| (o, (n, suspicion.suspected_by.get(&o).copied().unwrap_or(0))))
            .collect(),
        suspects: suspicion.suspects(),
        server,
        local_agents: started.local,
        kills: followed.kills.clone(),
        agent_rss_mib_max: max(&rss),
        agent_rss_mib_mean: mean(&rss),
        agent_pss_mib_max: max(&pss),
        agent_pss_mib_mean: mean(&pss),
        chaos: None,
        stalls: followed.stalls.clone(),
        server_restarts: started.server.restarts.clone(),
        pids: started.pids,
        logs: logs.display().to_string(),
        at_start: followed.at_start,
    }
}

/// What the agents' logs say they found of each other's word.
fn suspicion(procs: &[Proc], logs: &Path) -> trellis_simulator::Suspicion {
    let mut s = trellis_simulator::Suspicion::default();
    for id in procs.iter().filter_map(|p| p.robot) {
        let Ok(log) = std::fs::read_to_string(logs.join(format!("agent-{id}.log"))) else { continue };
        let Some((found, suspects)) = trellis_robot_agent::process::read_suspicion(&log) else { continue };
        for (o, n) in found {
            *s.contradicted.entry(o).or_default() += n;
        }
        for o in suspects {
            *s.suspected_by.entry(o).or_default() += 1;
        }
    }
    s
}

/// Writes the summary file and the replay page beside the trace, prints
/// the report, and says how the run went in the exit status.
fn record(a: &RunCmd, name: &str, report: &LaunchReport, status: std::process::ExitStatus) -> anyhow::Result<ExitCode> {
    let summary_path = a.output.with_extension("summary.json");
    std::fs::write(&summary_path, serde_json::to_string_pretty(report)? + "\n")
        .with_context(|| summary_path.display().to_string())?;
    print_report(name, report, &summary_path);
    // The replay page beside the trace, so the run can be watched at once.
    let html = a.output.with_extension("html");
    let trace_file = std::fs::File::open(&a.output).with_context(|| a.output.display().to_string())?;
    let view = crate::view::data::build(std::io::BufReader::new(trace_file), &a.output.display().to_string(), false)?;
    std::fs::write(&html, crate::view::page(&view)).with_context(|| html.display().to_string())?;
    say(format_args!("viewer: open {} in a browser", html.display()));
    // The report tells how the run ended; the exit path does not (a server
    // that reported a complete run and then closed its session badly still
    // ran it).
    let complete = report.server["summary"]["complete"].as_bool().unwrap_or(false);
    if complete && !status.success() {
        tracing::warn!("the lattice-server reported a complete run and exited with {status}");
    }
    Ok(if complete { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

/// Starts `exe` with `args`, its stderr in `log` (its stdout piped when
/// `piped`), each text of `inputs` on a pipe at its descriptor.
fn spawn(exe: &Path, args: &[String], log: &Path, piped: bool, inputs: Inputs) -> anyhow::Result<Child> {
    let log_file = std::fs::File::create(log).with_context(|| log.display().to_string())?;
    let mut c = Command::new(exe);
    c.args(args)
        .stdin(Stdio::null())
        .stdout(if piped { Stdio::piped() } else { Stdio::null() })
        .stderr(log_file)
        .kill_on_drop(true);
    // pre_exec may not allocate: the descriptors move through an array.
    const MAX_INPUTS: usize = 8;
    anyhow::ensure!(inputs.len() <= MAX_INPUTS, "at most {MAX_INPUTS} inputs for a child, not {}", inputs.len());
    let mut pipes = Vec::new();
    for (fd, text) in inputs {
        let (reader, writer) = std::io::pipe().context("a pipe for a child's credential")?;
        pipes.push((fd, reader, writer, text));
    }
    #[cfg(unix)]
    {
        use std::os::fd::AsRawFd;
        let moves: Vec<(i32, i32)> = pipes.iter().map(|(fd, r, _, _)| (r.as_raw_fd(), *fd)).collect();
        // SAFETY: fcntl, dup2, close and prctl are async-signal-safe and
        // touch no memory of the parent.
        unsafe {
            c.pre_exec(move || {
                // Each pipe's end first to a descriptor above every target,
                // so that no move overwrites an end still to be moved; the
                // copies at the targets are not close-on-exec (dup2 clears
                // it), the pipe's own ends are.
                let mut high = [0; MAX_INPUTS];
                for (k, &(from, _)) in moves.iter().enumerate() {
                    high[k] = libc::fcntl(from, libc::F_DUPFD_CLOEXEC, 64);
                    if high[k] < 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                }
                for (k, &(_, to)) in moves.iter().enumerate() {
                    if libc::dup2(high[k], to) < 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                }
                #[cfg(target_os = "linux")]
                {
                    // The child dies with the launcher, even when the launcher is SIGKILLed.
                    libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
                    // No transparent huge pages from its first allocation on
                    // (kept across exec; trellis_wire::without_huge_pages
                    // says why): set in the process itself, it comes after
                    // the allocator has taken its first ones.
                    libc::prctl(libc::PR_SET_THP_DISABLE, 1, 0, 0, 0);
                }
                Ok(())
            });
        }
    }
    let child = c.spawn().with_context(|| format!("starting {} {}", exe.display(), args.join(" ")))?;
    for (_, reader, mut writer, text) in pipes {
        drop(reader);
        // A thread, as the text may be larger than the pipe holds until
        // the child reads it; the end closes when it is written.
        std::thread::spawn(move || {
            use std::io::Write;
            let _ = writer.write_all(text.as_bytes());
        });
    }
    Ok(child)
}

/// Waits up to `grace` for the children to leave, then SIGKILLs and reaps the rest.
async fn reap(procs: &mut [Proc], grace: Duration) {
    let until = tokio::time::Instant::now() + grace;
    for p in procs.iter_mut() {
        if tokio::time::timeout_at(until, p.child.wait()).await.is_err() {
            tracing::warn!("{} (pid {}) did not leave: killed", p.role, p.pid);
            let _ = p.child.start_kill();
            let _ = p.child.wait().await;
        }
    }
}

fn signal(pid: u32, sig: i32) {
    if pid > 0 {
        // SAFETY: kill(2) on a child's pid; the worst case is ESRCH.
        unsafe {
            libc::kill(pid as i32, sig);
        }
    }
}

/// A line on stdout; a reader that has gone (a closed pipe) does not
/// stop the launcher, which still has its children to reap.
fn say(line: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let _ = writeln!(std::io::stdout(), "{line}");
}

fn print_report(name: &str, r: &LaunchReport, summary_path: &Path) {
    let s = &r.server;
    let sm = &s["summary"];
    let complete = sm["complete"].as_bool().unwrap_or(false);
    let n = |v: &serde_json::Value| v.as_u64().unwrap_or(0);
    use crate::cmd::{count, counted};
    say(format_args!(
        "{name}: {} in {} steps with {} as {} (distance {}, {}; \
         {} killed, {} failed, {} cleared); \
         {:.0} steps/s, step p50 {:.2} ms, p99 {:.2} ms; agent memory up to {:.1} MiB resident, {:.1} MiB its own; trace {}, summary {}",
        if complete { "complete" } else { "NOT complete" },
        sm["makespan"],
        count(n(&s["robots"]), "robot"),
        counted(r.local_agents as u64, "agent process", "agent processes"),
        sm["distance"],
        count(n(&sm["handoffs"]), "handoff"),
        count(r.kills.len() as u64, "agent"),
        count(n(&s["failed"]), "robot"),
        sm["cleared"],
        s["steps_per_s"].as_f64().unwrap_or(0.0),
        s["step_ms_p50"].as_f64().unwrap_or(0.0),
        s["step_ms_p99"].as_f64().unwrap_or(0.0),
        r.agent_rss_mib_max,
        r.agent_pss_mib_max,
        s["trace"].as_str().unwrap_or("?"),
        summary_path.display(),
    ));
    if !r.contradicted.is_empty() {
        let s = trellis_simulator::Suspicion {
            contradicted: r.contradicted.iter().map(|(&o, &(n, _))| (o, n)).collect(),
            suspected_by: r.contradicted.iter().map(|(&o, &(_, by))| (o, by)).collect(),
        };
        say(format_args!("{}", crate::cmd::suspicion_line(&s)));
    }
    for (id, t, ms) in &r.kills {
        match ms {
            Some(ms) => {
                say(format_args!("killed agent {id} at step {t}: the server recorded the failure {ms} ms later"))
            }
            None => say(format_args!("killed agent {id} at step {t}: the server never recorded the failure")),
        }
    }
    for t in &r.server_restarts {
        say(format_args!("the lattice-server died with step {t} begun and was resumed from the trace"));
    }
    for (id, t, secs) in &r.stalls {
        say(format_args!("stopped agent {id} at step {t} for {secs:.1} s"));
    }
    if let Some(c) = &r.chaos {
        say(format_args!("chaos injected: {c}"));
    }
    if let Some(why) = s["stopped"].as_str() {
        eprintln!("error: {name}: {why}");
    }
}
