//! The run goes on when its processes fail: a lattice-server killed
//! mid-run is resumed by the launcher from the trace, and an agent stopped
//! past its lease has its robot failed and is told so when it comes back.

use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};
use trellis_tests::*;

const TEST4: &str = "scenarios/test4-translation-4robots-3dof.toml";
const TEST7: &str = "scenarios/test7-cube-5robots.toml";

fn validate(trace: &Path) {
    let out = trellis().args(["validate", trace.to_str().unwrap()]).output().unwrap();
    assert!(out.status.success(), "{} does not validate: {}", trace.display(), String::from_utf8_lossy(&out.stdout));
}

/// The launcher's summary file beside `trace`.
fn report(trace: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(trace.with_extension("summary.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// The child of `launcher` that runs the lattice-server.
fn server_of(launcher: u32) -> Option<u32> {
    children(launcher).into_iter().find(|&p| {
        let cmd = std::fs::read(format!("/proc/{p}/cmdline")).unwrap_or_default();
        cmd.split(|&b| b == 0).nth(1) == Some(b"server")
    })
}

/// Lines in file `p` (0 when it is not there).
fn lines(p: &Path) -> usize {
    std::fs::read(p).map(|b| b.iter().filter(|&&c| c == b'\n').count()).unwrap_or(0)
}

#[test]
fn a_server_killed_mid_run_is_resumed_and_writes_the_trace_of_the_run_never_killed() {
    let dir = scratch("resume");
    let (run, sim) = (dir.join("run.jsonl"), dir.join("sim.jsonl"));
    // Robot failures drawn by the server: the resumed server must draw on
    // from where the failure stream stood.
    let args = ["--seed", "2", "--failures", "robot=0.005"];
    let mut launcher = trellis()
        .args(["run", TEST4, "-o"])
        .arg(&run)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let log = dir.join("run.jsonl.partial");
    let start = Instant::now();
    while lines(&log) < 40 && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(2));
    }
    let server = server_of(launcher.id()).expect("the server runs");
    // SAFETY: signalling a child of our child, by the pid just read.
    unsafe { libc::kill(server as i32, libc::SIGKILL) };
    let killed_at = lines(&log);
    let st = wait_for(&mut launcher, Duration::from_secs(120), "the launcher");
    let mut err = String::new();
    std::io::Read::read_to_string(launcher.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert!(st.success(), "the resumed run completes: {err}");
    assert!(err.contains("resumed from"), "the launcher says it resumed the server: {err}");
    assert!(!exists(server), "the killed server was reaped");
    validate(&run);
    let rep = report(&run);
    assert_eq!(rep["server_restarts"].as_array().unwrap().len(), 1, "{rep}");
    assert!(rep["server"]["resumed_after"].as_u64().unwrap() + 2 >= killed_at as u64);
    let out = trellis().args(["simulate", TEST4, "-o"]).arg(&sim).args(args).output().unwrap();
    assert!(out.status.success());
    let (a, b) = (steps(&run), steps(&sim));
    assert!(a.len() as u64 > rep["server"]["resumed_after"].as_u64().unwrap(), "the kill came mid-run");
    // No step lost, none applied twice: t runs 1, 2, ... and each step is
    // the one the uninterrupted run commits.
    for (k, line) in a.iter().enumerate() {
        let t = serde_json::from_str::<serde_json::Value>(line).unwrap()["t"].as_u64().unwrap();
        assert_eq!(t, k as u64 + 1, "line {} of the trace", k + 2);
    }
    assert_eq!(a, b, "the trace is the uninterrupted run's");
    assert!(a.join("\n").contains("robot_failed"), "failures were drawn");
}

#[test]
fn an_agent_stopped_past_its_lease_has_its_robot_failed_and_is_told_when_it_comes_back() {
    let dir = scratch("stall");
    let run = dir.join("run.jsonl");
    // Stopped for 3 s, past the 2 s lease, at step 20 of about 900.
    let out = trellis()
        .args(["run", TEST7, "--seed", "0", "--chaos", "stall=1:3,window=20..20", "-o"])
        .arg(&run)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "the run completes without the robot: {text}");
    validate(&run);
    let rep = report(&run);
    let (robot, t) = (rep["stalls"][0][0].as_u64().unwrap(), rep["stalls"][0][1].as_u64().unwrap());
    assert_eq!(t, 20);
    let lost = rep["server"]["lost"].as_array().unwrap();
    assert!(lost.iter().any(|l| l[0] == robot), "robot {robot} failed: {rep}");
    let agent_log = std::fs::read_to_string(dir.join(format!("run.logs/agent-{robot}.log"))).unwrap();
    assert!(
        agent_log.contains("the server says the robot failed at step"),
        "the agent, back, was told and left: {agent_log}"
    );
}
