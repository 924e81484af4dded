//! The swarm as real processes on loopback: the launcher, the lattice-server,
//! the compiler and the agents, spawned from the built binaries.

use std::process::{Command, Stdio};
use std::time::Duration;
use trellis_tests::*;

const TEST4: &str = "scenarios/test4-translation-4robots-3dof.toml";
const TEST5: &str = "scenarios/test5-sand-timer-4robots-3dof.toml";

fn validate(trace: &std::path::Path) {
    let out = trellis().args(["validate", trace.to_str().unwrap()]).output().unwrap();
    assert!(
        out.status.success(),
        "{} does not validate: {}{}",
        trace.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn four_agent_processes_complete_test4_and_match_the_simulator_step_for_step() {
    let dir = scratch("match");
    let run = dir.join("run.jsonl");
    let sim = dir.join("sim.jsonl");
    let out = trellis()
        .args([
            "run",
            TEST4,
            "--agents",
            "4",
            "--seed",
            "3",
            "--information",
            "gossip",
            "-q",
            "-o",
            run.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "trellis run: {}", String::from_utf8_lossy(&out.stderr));
    validate(&run);
    assert_eq!(summary(&run)["complete"], true);
    let out = trellis().args(["simulate", TEST4, "--seed", "3", "-o", sim.to_str().unwrap()]).output().unwrap();
    assert!(out.status.success(), "trellis simulate: {}", String::from_utf8_lossy(&out.stderr));
    let (a, b) = (steps(&run), steps(&sim));
    assert!(a.len() > 100, "a real run: {} steps", a.len());
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(x, y, "step {} differs", k + 1);
    }
    assert_eq!(a.len(), b.len());
    let mut sa = summary(&run);
    let mut sb = summary(&sim);
    sa["wall_ms"] = 0.into();
    sb["wall_ms"] = 0.into();
    assert_eq!(sa, sb);
    // The launcher's summary sits beside the trace and names every process.
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run.summary.json")).unwrap()).unwrap();
    assert_eq!(rep["local_agents"], 4);
    assert_eq!(rep["pids"].as_array().unwrap().len(), 6, "server, compiler, 4 agents");
    for p in rep["pids"].as_array().unwrap() {
        assert!(!exists(p[1].as_u64().unwrap() as u32), "{p} was left behind");
    }
}

/// A seed and the robot to kill at step `t` of test4: one in the way of
/// work, standing on a voxel still to remove or with its body in a cell
/// still to fill (under trace version 1, which had no `clear`, such a loss
/// ended the run), carrying if possible.
fn blocking_victim(t: u64) -> (u64, u32) {
    (0..20)
        .find_map(|seed| victim_for(seed, t).map(|v| (seed, v)))
        .expect("a seed with a robot in the way of work at that step")
}

fn victim_for(seed: u64, t: u64) -> Option<u32> {
    let dir = scratch("victim");
    let sim = dir.join("sim.jsonl");
    let out =
        trellis().args(["simulate", TEST4, "--seed", &seed.to_string(), "-o", sim.to_str().unwrap()]).output().unwrap();
    assert!(out.status.success());
    let s = trellis_core::Scenario::load(&repo().join(TEST4)).unwrap();
    let mut cfg = s.configuration();
    for line in steps(&sim).iter().take(t as usize - 1) {
        let rec: trellis_core::StepRecord = serde_json::from_str(line).unwrap();
        cfg = trellis_core::next_configuration(&cfg, &s.rules(), &rec.actions, &rec.events).unwrap().0;
    }
    let ok = |r: &trellis_core::Robot| {
        let removable = s.initial.contains(r.pose.foot) && !s.target.contains(r.pose.foot);
        let fillable = s.target.contains(r.body()) && !s.initial.contains(r.body());
        removable || fillable
    };
    let mut c: Vec<&trellis_core::Robot> = cfg.robots().iter().filter(|r| ok(r)).collect();
    c.sort_by_key(|r| (!r.carrying, r.id));
    c.first().map(|r| r.id)
}

#[test]
fn killing_an_agent_in_the_way_of_work_at_step_20_still_completes_and_the_swarm_clears_it() {
    let dir = scratch("kill");
    let run = dir.join("run.jsonl");
    let (seed, victim) = blocking_victim(20);
    let out = trellis()
        .args(["run", TEST4, "--seed", &seed.to_string(), "--kill", &format!("{victim}@20"), "-q", "-o"])
        .arg(&run)
        .output()
        .unwrap();
    assert!(out.status.success(), "trellis run: {}", String::from_utf8_lossy(&out.stderr));
    validate(&run);
    assert_eq!(summary(&run)["complete"], true);
    // The victim fails in the trace, after step 20 began and never before.
    let lines = steps(&run);
    let failed = failures(&lines);
    assert_eq!(failed.len(), 1, "one failure: {failed:?}");
    assert_eq!(failed[0].1, victim as u64);
    assert!(failed[0].0 >= 20, "recorded at step {}", failed[0].0);
    // ...and no later than 2 s after the kill.
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run.summary.json")).unwrap()).unwrap();
    let kill = &rep["kills"][0];
    assert_eq!(kill[0], victim);
    assert_eq!(kill[1], 20);
    let ms = kill[2].as_u64().expect("the server recorded the failure");
    assert!(ms <= 2000, "recorded {ms} ms after the kill");
    // A live neighbour cleared it, and the launcher says so.
    let cleared: Vec<&String> =
        lines.iter().filter(|l| l.contains(&format!(r#""op":"clear","target":{victim}"#))).collect();
    assert_eq!(cleared.len(), 1, "robot {victim} is cleared once");
    assert_eq!(rep["server"]["summary"]["cleared"], 1);
    assert_eq!(rep["server"]["failed"], 1);
    let closing = String::from_utf8_lossy(&out.stdout);
    assert!(closing.contains("1 agent killed, 1 robot failed, 1 cleared"), "{closing}");
    // The victim never acts after its failure step; someone takes its voxel
    // if it held one.
    let t_fail = failed[0].0;
    for l in &lines {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        if v["t"].as_u64().unwrap() >= t_fail {
            assert!(
                v["actions"].as_array().unwrap().iter().all(|a| a["robot"] != victim),
                "robot {victim} acts after failing: {l}"
            );
        }
    }
}

/// The robots each trace records failing, as (step, robot), in its order.
fn failures(lines: &[String]) -> Vec<(u64, u64)> {
    let mut out = Vec::new();
    for l in lines {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        for e in v["events"].as_array().into_iter().flatten().filter(|e| e["kind"] == "robot_failed") {
            out.push((v["t"].as_u64().unwrap(), e["robot"].as_u64().unwrap()));
        }
    }
    out
}

#[test]
fn killed_agents_among_32_say_nothing_in_their_last_step_as_the_simulators_killed_robots() {
    let dir = scratch("kills-32");
    let (run, sim) = (dir.join("run.jsonl"), dir.join("sim.jsonl"));
    // Two crowded steps of test4 with 32 robots: the victims' neighbours
    // resolve their moves without the victims' word.
    let out = trellis()
        .args(["run", TEST4, "--agents", "32", "--seed", "0", "--kill", "6@12,4@14", "-q", "-o"])
        .arg(&run)
        .output()
        .unwrap();
    assert!(out.status.success(), "trellis run: {}", String::from_utf8_lossy(&out.stderr));
    validate(&run);
    let lines = steps(&run);
    let failed = failures(&lines);
    assert_eq!(failed.len(), 2, "two failures: {failed:?}");
    // Killed in the simulator at the steps the server recorded.
    let kills: Vec<String> = failed.iter().map(|(t, r)| format!("{r}@{t}")).collect();
    let out = trellis()
        .args(["simulate", TEST4, "--robots", "32", "--seed", "0", "--kill", &kills.join(","), "-o"])
        .arg(&sim)
        .output()
        .unwrap();
    assert!(out.status.success(), "trellis simulate: {}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(lines, steps(&sim), "the same steps as the simulator's with the same kills");
}

#[test]
fn a_late_agent_fetches_the_map_from_the_queryable() {
    let dir = scratch("late");
    let trace = dir.join("run.jsonl");
    let port = free_port();
    let listen = format!("tcp/127.0.0.1:{port}");
    let log = |name: &str| std::fs::File::create(dir.join(name)).unwrap();
    let creds = credentials(&dir, TEST4, "late");
    let cred = |who: &str| creds.join(format!("{who}.toml")).display().to_string();
    let mut procs = Reaper(Vec::new());
    let spawn = |exe: &str, args: &[&str], logname: &str| {
        Command::new(bin(exe))
            .args(args)
            .current_dir(repo())
            .stdout(Stdio::null())
            .stderr(log(logname))
            .spawn()
            .unwrap_or_else(|e| panic!("{exe}: {e}"))
    };
    let users = creds.join("zenoh-users.txt").display().to_string();
    let server = Command::new(bin("lattice-server"))
        .args([TEST4, "--run", "late", "--listen", &listen, "-o", trace.to_str().unwrap()])
        .args(["--credential", &cred("server"), "--zenoh-users", &users])
        .current_dir(repo())
        .stdout(Stdio::piped())
        .stderr(log("server.log"))
        .spawn()
        .unwrap();
    procs.0.push(server);
    procs.0.push(spawn(
        "compiler",
        &[TEST4, "--run", "late", "--connect", &listen, "--credential", &cred("compiler")],
        "compiler.log",
    ));
    let agent = |id: &str| {
        let c = cred(&format!("robot-{id}"));
        let args = ["--run", "late", "--robot", id, "--connect", &listen, "--credential", &c];
        spawn("robot-agent", &args, &format!("agent{id}.log"))
    };
    for id in ["0", "1", "2"] {
        procs.0.push(agent(id));
    }
    // The map was served long before this agent starts: it can only have it
    // from the queryable.
    std::thread::sleep(Duration::from_millis(1500));
    procs.0.push(agent("3"));
    let st = wait_for(&mut procs.0[0], Duration::from_secs(60), "the lattice-server");
    let mut report = String::new();
    std::io::Read::read_to_string(procs.0[0].stdout.as_mut().unwrap(), &mut report).unwrap();
    assert!(st.success(), "server: {report} {}", std::fs::read_to_string(dir.join("server.log")).unwrap());
    let rep: serde_json::Value = serde_json::from_str(report.trim()).unwrap();
    assert_eq!(rep["summary"]["complete"], true);
    validate(&trace);
    let late = std::fs::read_to_string(dir.join("agent3.log")).unwrap();
    assert!(late.contains("fetched from trellis/late/map"), "agent 3 log: {late}");
    // Every agent leaves by itself when the run ends.
    for k in 1..procs.0.len() {
        let st = wait_for(&mut procs.0[k], Duration::from_secs(10), "a process of the run");
        assert!(st.success(), "process {k} exited with {st}");
    }
}

/// A launcher of a long run (shape d with 5 agents takes about 2,000
/// steps, seconds) writing `run`, once its server, compiler and agents all
/// run and steps are being written; with its children's pids.
fn a_long_run_going(run: &std::path::Path) -> (std::process::Child, Vec<u32>) {
    let launcher = trellis()
        .args(["run", "scenarios/d-cube-translation.toml", "--agents", "5", "--stall-steps", "1000000", "-q", "-o"])
        .arg(run)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let pid = launcher.id();
    let start = std::time::Instant::now();
    let mut kids = Vec::new();
    let partial = run.with_extension("jsonl.partial");
    while start.elapsed() < Duration::from_secs(30) {
        kids = children(pid);
        if kids.len() == 7 && partial.exists() && std::fs::metadata(&partial).unwrap().len() > 2000 {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(kids.len(), 7, "server, compiler and 5 agents running");
    (launcher, kids)
}

#[test]
fn ctrl_c_on_the_launcher_leaves_no_child_behind() {
    let dir = scratch("ctrlc");
    let run = dir.join("run.jsonl");
    let (mut launcher, kids) = a_long_run_going(&run);
    let pid = launcher.id();
    // SAFETY: signalling our own child.
    unsafe { libc::kill(pid as i32, libc::SIGINT) };
    let st = wait_for(&mut launcher, Duration::from_secs(15), "the interrupted launcher");
    assert_eq!(st.code(), Some(130), "the launcher reports the interruption");
    for k in kids {
        assert!(!exists(k), "child {k} of the launcher is left behind");
    }
    // The server closed its trace on the way out: it validates and says
    // the run did not complete.
    validate(&run);
    assert_eq!(summary(&run)["complete"], false);
}

#[test]
fn a_run_joins_an_outside_router_with_connect() {
    let dir = scratch("router");
    let run = dir.join("run.jsonl");
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    // The hosts share the run's secret; the router admits the processes
    // whose credentials it makes, and lets each say only what is its own.
    let creds = credentials(&dir, TEST4, "hosts");
    let mut guard = Reaper(vec![router(&endpoint, &creds, true)]);
    // Two agents here, two started by hand as if on another host.
    let mut launcher = run_joining(TEST4, &endpoint, "hosts", &dir, &run, &["--local-agents", "2"]);
    let mut remote = Vec::new();
    for id in ["2", "3"] {
        remote.push(
            Command::new(bin("robot-agent"))
                .args(["--run", "hosts", "--robot", id, "--connect", &endpoint])
                .arg("--credential")
                .arg(creds.join(format!("robot-{id}.toml")))
                .stderr(Stdio::null())
                .spawn()
                .unwrap(),
        );
    }
    let st = wait_for(&mut launcher, Duration::from_secs(60), "the launcher");
    for mut r in remote {
        assert!(wait_for(&mut r, Duration::from_secs(10), "a remote agent").success());
    }
    assert!(st.success(), "the run through the router completes");
    validate(&run);
    assert_eq!(summary(&run)["complete"], true);
    // SAFETY: signalling our own child.
    unsafe { libc::kill(guard.0[0].id() as i32, libc::SIGTERM) };
    assert!(wait_for(&mut guard.0[0], Duration::from_secs(10), "the router").success());
}

#[test]
fn a_robot_killed_on_the_last_voxel_is_relieved_of_its_voxel_and_cleared_by_the_agent_beside_it() {
    let dir = scratch("last-voxel");
    let run = dir.join("run.jsonl");
    let out = trellis()
        .args(["run", "tests/scenarios/failed-on-the-last-voxel.toml", "--kill", "0@1", "-q", "-o"])
        .arg(&run)
        .output()
        .unwrap();
    assert!(out.status.success(), "trellis run: {}", String::from_utf8_lossy(&out.stderr));
    validate(&run);
    let s = summary(&run);
    assert_eq!(s["complete"], true);
    assert_eq!(s["cleared"], 1);
    let lines: Vec<serde_json::Value> = steps(&run).iter().map(|l| serde_json::from_str(l).unwrap()).collect();
    let t_of = |pred: &dyn Fn(&serde_json::Value) -> bool| {
        lines.iter().find(|v| v["actions"].as_array().unwrap().iter().any(pred)).map(|v| v["t"].as_u64().unwrap())
    };
    // Killed when step 1 began, robot 0 fails at the start of step 1 or 2
    // (when its agent's token goes before or after step 1's commit).
    let failed = lines
        .iter()
        .find(|v| {
            v["events"].as_array().is_some_and(|e| e.iter().any(|e| e["kind"] == "robot_failed" && e["robot"] == 0))
        })
        .map(|v| v["t"].as_u64().unwrap())
        .expect("robot 0 fails");
    assert!(failed <= 2, "robot 0 failed at step {failed}");
    let took = t_of(&|a| a["robot"] == 1 && a["op"] == "take" && a["from"] == 0);
    let cleared = t_of(&|a| a["robot"] == 1 && a["op"] == "clear" && a["target"] == 0).expect("robot 1 clears robot 0");
    let lifted = t_of(&|a| a["op"] == "detach").expect("the last voxel is lifted");
    // Robot 0 may have handed its voxel over itself in step 1, before it failed.
    let handed = t_of(&|a| a["robot"] == 0 && a["op"] == "give");
    assert!(took.is_some() || handed.is_some(), "robot 1 gets robot 0's voxel");
    assert!(took.or(handed).unwrap() < cleared && cleared < lifted);
    assert!(lines.iter().filter(|v| v["t"].as_u64().unwrap() >= failed).all(|v| v["actions"]
        .as_array()
        .unwrap()
        .iter()
        .all(|a| a["robot"] != 0)));
    // The server's report names the robot cleared.
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run.summary.json")).unwrap()).unwrap();
    assert_eq!(rep["server"]["cleared"][0][0], 0);
}

#[test]
fn agents_put_up_a_scaffold_beside_a_robot_killed_out_of_reach_as_the_simulator_does() {
    for name in ["failed-on-the-tip-of-a-row", "failed-in-a-pocket", "failed-carrier-out-of-reach"] {
        let dir = scratch(name);
        let (run, sim) = (dir.join("run.jsonl"), dir.join("sim.jsonl"));
        let scenario = format!("tests/scenarios/{name}.toml");
        let out = trellis().args(["run", &scenario, "--kill", "0@1", "-q", "-o"]).arg(&run).output().unwrap();
        assert!(out.status.success(), "{name}: trellis run: {}", String::from_utf8_lossy(&out.stderr));
        validate(&run);
        let s = summary(&run);
        assert_eq!(s["complete"], true, "{name}");
        // Robot 0 fails at step 1 or 2 (its agent's token goes before or
        // after step 1's commit): the simulator is told the step it did.
        let failed = steps(&run)
            .iter()
            .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
            .find(|v| v["events"].as_array().is_some_and(|e| e.iter().any(|e| e["kind"] == "robot_failed")))
            .map(|v| v["t"].as_u64().unwrap())
            .expect("robot 0 fails");
        let kill = format!("0@{failed}");
        let out = trellis().args(["simulate", &scenario, "--kill", &kill, "-o"]).arg(&sim).output().unwrap();
        assert!(out.status.success(), "{name}: trellis simulate: {}", String::from_utf8_lossy(&out.stderr));
        assert_eq!(steps(&run), steps(&sim), "{name}: the same steps, scaffold included, in both runtimes");
        // Each scenario lacks two cells or one; the scaffold is one attach
        // more. (Failed only at step 2, robot 0 has stepped off the tip.)
        let to_fill = if name == "failed-in-a-pocket" { 1 } else { 2 };
        if failed == 1 {
            assert_eq!(s["attaches"], to_fill + 1, "{name}");
        }
    }
}

#[test]
fn gossiping_agents_on_test5_give_the_simulators_trace_which_news_changed() {
    let dir = scratch("gossip-test5");
    let (run, sim, local) = (dir.join("run.jsonl"), dir.join("sim.jsonl"), dir.join("local.jsonl"));
    let args = ["--seed", "1", "--information", "gossip"];
    let out = trellis().args(["run", TEST5, "-q", "-o"]).arg(&run).args(args).output().unwrap();
    assert!(out.status.success(), "trellis run: {}", String::from_utf8_lossy(&out.stderr));
    let out = trellis().args(["simulate", TEST5, "-o"]).arg(&sim).args(args).output().unwrap();
    assert!(out.status.success(), "trellis simulate: {}", String::from_utf8_lossy(&out.stderr));
    validate(&run);
    assert_eq!(summary(&run)["complete"], true);
    assert_eq!(steps(&run), steps(&sim), "the same steps in both runtimes");
    // The digests changed what robots did: without them the run differs.
    let out = trellis()
        .args(["simulate", TEST5, "--seed", "1", "--information", "local", "-o"])
        .arg(&local)
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_ne!(steps(&local), steps(&sim), "gossip made no difference");
}

#[test]
fn a_lying_agent_gives_the_simulators_trace_with_the_same_liar() {
    let dir = scratch("liar");
    let (run, sim, clean) = (dir.join("run.jsonl"), dir.join("sim.jsonl"), dir.join("clean.jsonl"));
    let out =
        trellis().args(["run", TEST5, "--seed", "1", "--chaos", "liar=1:all", "-q", "-o"]).arg(&run).output().unwrap();
    assert!(out.status.success(), "trellis run: {}", String::from_utf8_lossy(&out.stderr));
    let out = trellis().args(["simulate", TEST5, "--seed", "1", "--liars", "1:all", "-o"]).arg(&sim).output().unwrap();
    assert!(out.status.success(), "trellis simulate: {}", String::from_utf8_lossy(&out.stderr));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(said.contains("suspects (caught by two robots or more): 1\n"), "{said}");
    validate(&run);
    assert_eq!(summary(&run)["complete"], true);
    assert_eq!(steps(&run), steps(&sim), "the same steps in both runtimes");
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run.summary.json")).unwrap()).unwrap();
    assert_eq!(rep["suspects"], serde_json::json!([1]), "the launcher's summary names the liar");
    // The lie changed what the robots did.
    let out = trellis().args(["simulate", TEST5, "--seed", "1", "-o"]).arg(&clean).output().unwrap();
    assert!(out.status.success());
    assert_ne!(steps(&clean), steps(&sim), "the liar made no difference");
}

#[test]
fn with_failures_drawn_by_the_server_the_process_run_matches_the_simulator_step_for_step() {
    let dir = scratch("match-failures");
    let run = dir.join("run.jsonl");
    let sim = dir.join("sim.jsonl");
    let args = ["--seed", "0", "--failures", "robot=0.005", "--information", "gossip"];
    let out = trellis().args(["run", TEST4, "-q", "-o"]).arg(&run).args(args).output().unwrap();
    assert!(out.status.success(), "trellis run: {}", String::from_utf8_lossy(&out.stderr));
    let out = trellis().args(["simulate", TEST4, "-o"]).arg(&sim).args(args).output().unwrap();
    assert!(out.status.success(), "trellis simulate: {}", String::from_utf8_lossy(&out.stderr));
    validate(&run);
    let (a, b) = (steps(&run), steps(&sim));
    assert_eq!(a, b, "the same steps, failures and clears");
    let text = a.join("\n");
    assert!(text.contains("robot_failed") && text.contains(r#""op":"clear""#), "a run with failures and clears");
}

#[test]
fn lost_messages_cost_resends_and_leave_the_trace_as_without_loss() {
    let dir = scratch("lossy");
    let (clean, lossy) = (dir.join("clean.jsonl"), dir.join("lossy.jsonl"));
    let args = ["--robots", "8", "--seed", "4"];
    let out = trellis().args(["run", TEST5, "-q", "-o"]).arg(&clean).args(args).output().unwrap();
    assert!(out.status.success(), "trellis run: {}", String::from_utf8_lossy(&out.stderr));
    // One message in ten lost, round 1, round 2 and the resends alike.
    let out =
        trellis().args(["run", TEST5, "-q", "--chaos", "drop=0.1", "-o"]).arg(&lossy).args(args).output().unwrap();
    assert!(out.status.success(), "trellis run --chaos drop=0.1: {}", String::from_utf8_lossy(&out.stderr));
    validate(&lossy);
    assert_eq!(steps(&lossy), steps(&clean), "every lost message was sent again in time");
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("lossy.summary.json")).unwrap()).unwrap();
    let server = &rep["server"];
    assert!(server["asking_steps"].as_u64().unwrap() > 0, "the server asked again: {server}");
    assert_eq!(server["late_steps"], 0, "no step waited for its deadline: {server}");
    let dropped: u64 = (0..8)
        .map(|id| std::fs::read_to_string(dir.join(format!("lossy.logs/agent-{id}.log"))).unwrap())
        .filter_map(|log| {
            let at = log.find("of the messages it sent, ")?;
            log[at + 25..].split_whitespace().next()?.parse::<u64>().ok()
        })
        .sum();
    assert!(dropped > 10, "messages were lost: {dropped}");
}

#[test]
fn a_launcher_killed_with_sigkill_leaves_no_secret_on_the_disk_nor_a_child() {
    let dir = scratch("sigkill");
    let run = dir.join("run.jsonl");
    let (mut launcher, kids) = a_long_run_going(&run);
    let pid = launcher.id();
    // The children were handed their keys on descriptors, not as files
    // or arguments.
    for k in &kids {
        let cmdline = std::fs::read_to_string(format!("/proc/{k}/cmdline")).unwrap_or_default();
        assert!(cmdline.contains("--credential\0/dev/fd/3\0"), "{cmdline:?}");
    }
    // SAFETY: signalling our own child.
    unsafe { libc::kill(pid as i32, libc::SIGKILL) };
    let _ = launcher.wait();
    let until = std::time::Instant::now() + Duration::from_secs(10);
    while kids.iter().any(|&k| exists(k)) && std::time::Instant::now() < until {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(kids.iter().all(|&k| !exists(k)), "children outlived the launcher");
    // Nothing written beside the trace holds a key.
    let mut files = vec![dir.clone()];
    while let Some(d) = files.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                files.push(p);
            } else {
                let text = String::from_utf8_lossy(&std::fs::read(&p).unwrap()).to_string();
                assert!(
                    !text.contains("zenoh_password") && !text.contains("agreement = "),
                    "{} holds secrets",
                    p.display()
                );
            }
        }
    }
}
