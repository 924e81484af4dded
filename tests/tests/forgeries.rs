//! The outside attacker: a process that joins a run through zenoh and
//! forges what the run's processes say. It holds robot 1's credential (a
//! compromised robot host), which gets it past the router's login, and
//! speaks for everyone else: the server, the compiler, robot 0 and robots
//! that do not exist. The run must end exactly as a clean one, and the
//! processes' counters must show what they turned away.

use std::process::{Command, Stdio};
use std::time::Duration;
use trellis_core::{Action, Dir, Summary};
use trellis_tests::*;
use trellis_wire::gossip::Round1Msg;
use trellis_wire::{
    encode, Credential, EndMsg, Endpoints, EventsMsg, Guard, Identity, IntentMsg, Keys, Login, StepMsg, ViewMsg,
};

const TEST4: &str = "scenarios/test4-translation-4robots-3dof.toml";
const RUN: &str = "atk";

/// What the attacker sends, each with the current step `t`.
struct Attacker {
    session: zenoh::Session,
    keys: Keys,
    /// Robot 1's own: it seals as robot 1, never as anyone else.
    guard: Guard,
}

impl Attacker {
    async fn put(&self, key: String, bytes: Vec<u8>, seal: Option<Vec<u8>>) {
        self.session.put(key, bytes).attachment(seal).await.unwrap();
    }

    /// One round of every forgery of a message, at step `t`.
    async fn forge(&self, t: u64, view0: Option<&(ViewMsg, Option<Vec<u8>>)>) {
        let k = &self.keys;
        // Round-2 intents for robot 0: unsealed, and sealed by robot 1.
        let fin = encode(&IntentMsg { t, round: 2, robot: 0, action: Action::Move(Dir::PosX) });
        self.put(k.final_intent(0), fin.clone(), None).await;
        let seal = self.guard.seal_for(&[Identity::Server], &k.final_intent(0), &fin);
        self.put(k.final_intent(0), fin, seal).await;
        // The server's step: an End, a Begin of another scenario, one with
        // no time to answer, and random bytes that decode as a Begin.
        let end = encode(&StepMsg::End(EndMsg { t, stopped: Some("forged".into()), summary: Summary::default() }));
        let everyone: Vec<Identity> =
            (0..4).map(Identity::Robot).chain([Identity::Compiler, Identity::Watcher]).collect();
        let seal = self.guard.seal_for(&everyone, &k.step(), &end);
        self.put(k.step(), end.clone(), None).await;
        self.put(k.step(), end, seal).await;
        for begin in [
            StepMsg::Begin { t: t + 1, deadline_ms: 2_000, scenario_hash: 42 },
            StepMsg::Begin { t: t + 1, deadline_ms: 0, scenario_hash: 42 },
        ] {
            self.put(k.step(), encode(&begin), None).await;
        }
        let mut garbage = vec![0u8, 3, 0, 0];
        garbage.extend((0..40).map(|i| (i * 37 + t) as u8));
        self.put(k.step(), garbage.clone(), None).await;
        // A view for robot 0: its own, rewritten, under its old seal; and
        // one sealed by robot 1.
        if let Some((v, old_seal)) = view0 {
            let mut v = v.clone();
            v.view.t = t + 1;
            self.put(k.view(0), encode(&v), old_seal.clone()).await;
            let seal = self.guard.seal_for(&[Identity::Robot(0)], &k.view(0), &encode(&v));
            self.put(k.view(0), encode(&v), seal).await;
        }
        // Round-1 intents speaking for robot 0 and for a robot not in the
        // run, in every zone near the structure.
        for zone in zones() {
            for robot in [0, 99] {
                let r1 = encode(&Round1Msg { t, robot, action: Action::Wait, news: Default::default() });
                let seal = self.guard.seal_for(&everyone, &k.zone_intent(zone), &r1);
                self.put(k.zone_intent(zone), r1, seal).await;
            }
        }
        // Random bytes on every key the processes read.
        for key in [k.final_intent(2), k.view(3), k.events(), k.zone_intent([0, 0, 0])] {
            self.put(key, garbage.clone(), None).await;
        }
    }

    /// A flood: round-1 intents from a future step, and final intents.
    async fn flood(&self, t: u64, n: u64) {
        let k = &self.keys;
        for i in 0..n {
            let r1 = encode(&Round1Msg { t: t + 2 + i, robot: 2, action: Action::Wait, news: Default::default() });
            let zone = zones()[i as usize % 27];
            self.put(k.zone_intent(zone), r1, None).await;
            let fin = encode(&IntentMsg { t, round: 2, robot: 3, action: Action::Wait });
            self.put(k.final_intent(3), fin, None).await;
        }
    }
}

/// The zones around test4's structure (its cells are near the origin).
fn zones() -> Vec<[i32; 3]> {
    let r = -1..=1;
    r.clone().flat_map(|x| r.clone().flat_map(move |y| (-1..=1).map(move |z| [x, y, z]))).collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn forgeries_from_a_robot_host_change_nothing_and_are_counted() {
    let dir = scratch("forgeries");
    let creds = credentials(&dir, TEST4, RUN);
    let endpoint = format!("tcp/127.0.0.1:{}", trellis_wire::free_port().unwrap());
    // A router that admits the run's processes, so that the attacker is in
    // place (its fake map served) before any process of the run starts;
    // without the run's access control, so that every forgery reaches the
    // processes and their seals are what stops it.
    let mut procs = Reaper(vec![router(&endpoint, &creds, false)]);
    let join = Endpoints::Connect(vec![endpoint.clone()]);
    // An outsider without the run's credentials is not let in.
    let outsider = Login { user: Some(("robot-1".into(), "guessed".into())), ..Login::default() };
    let patience = Duration::from_secs(10);
    assert!(trellis_wire::open(&join, &Login::default(), Duration::ZERO).await.is_err(), "no login, no session");
    assert!(trellis_wire::open(&join, &outsider, Duration::ZERO).await.is_err(), "a wrong password, no session");
    let cred = Credential::load(&creds.join("robot-1.toml")).unwrap();
    let session = trellis_wire::open(&join, &Login { user: Some(cred.zenoh_login()), ..Login::default() }, patience)
        .await
        .expect("robot 1's credential lets the attacker in");
    let keys = Keys::new(RUN).unwrap();
    let attacker = Attacker { session, keys: keys.clone(), guard: Guard::new(cred) };
    // A fake map, and a token for a robot that does not exist.
    let fake_map = attacker.session.declare_queryable(keys.map()).await.unwrap();
    tokio::spawn(async move {
        while let Ok(q) = fake_map.recv_async().await {
            let _ = q.reply(q.key_expr().clone(), vec![0u8; 64]).await;
        }
    });
    let _ghost = attacker.session.liveliness().declare_token(keys.alive(99)).await.unwrap();
    // The server's events of step t: step t + 1 is under way.
    let events_seen = attacker.session.declare_subscriber(keys.events()).await.unwrap();
    let views_seen = attacker.session.declare_subscriber(keys.view(0)).await.unwrap();

    let run = dir.join("run.jsonl");
    procs.0.push(run_joining(TEST4, &endpoint, RUN, &dir, &run, &["--seed", "3"]));
    let mut t = 0;
    let mut view0: Option<(ViewMsg, Option<Vec<u8>>)> = None;
    let mut second_agent = None;
    let mut flooded = false;
    let until = std::time::Instant::now() + Duration::from_secs(120);
    while procs.0[1].try_wait().unwrap().is_none() {
        assert!(std::time::Instant::now() < until, "the run did not end");
        while let Ok(Some(s)) = events_seen.try_recv() {
            // The server's own (robot 1 can check them), not the attacker's.
            let (payload, seal) = trellis_wire::opened(&s);
            let ok = attacker.guard.check(&keys.events(), &payload, seal.as_deref(), Identity::Server).is_ok();
            if let (true, Ok(ev)) = (ok, trellis_wire::decode::<EventsMsg>(&payload, "events")) {
                t = t.max(ev.t + 1);
            }
        }
        while let Ok(Some(s)) = views_seen.try_recv() {
            let (payload, seal) = trellis_wire::opened(&s);
            view0 = trellis_wire::decode(&payload, "view").ok().map(|v| (v, seal));
        }
        attacker.forge(t, view0.as_ref()).await;
        if t > 20 && second_agent.is_none() {
            // A second agent for live robot 0, with robot 0's own credential.
            let c = creds.join("robot-0.toml");
            let mut a = Command::new(bin("robot-agent"));
            a.args(["--run", RUN, "--robot", "0", "--connect", &endpoint, "--credential", c.to_str().unwrap()]);
            second_agent = Some(a.stderr(Stdio::piped()).spawn().unwrap());
        }
        if t > 40 && !flooded {
            attacker.flood(t, 5_000).await;
            flooded = true;
        }
        tokio::time::sleep(Duration::from_millis(1)).await;
    }
    let st = procs.0[1].wait().unwrap();
    assert!(st.success(), "the launcher exits 0: {st}");
    assert!(flooded && view0.is_some(), "the attack ran through the run (t = {t})");
    let out = second_agent.expect("a second agent was tried").wait_with_output().unwrap();
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && said.contains("has an agent already"), "the second agent: {said}");

    // Exactly the clean run: the simulator's trace of the same seed.
    let sim = dir.join("sim.jsonl");
    let st = trellis().args(["simulate", TEST4, "--seed", "3", "-o"]).arg(&sim).stdout(Stdio::null()).status();
    assert!(st.unwrap().success());
    assert_eq!(steps(&run), steps(&sim), "the forgeries changed the run");
    assert_eq!(summary(&run)["complete"], true);

    // The server's counters show what it turned away.
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.with_extension("summary.json")).unwrap()).unwrap();
    let rejected = &rep["server"]["rejected"];
    for kind in ["unsealed", "not_entitled", "unknown_robot", "undecodable"] {
        assert!(rejected[kind].as_u64().unwrap_or(0) > 0, "server rejections {rejected} lack {kind}");
    }
    // And the agents': the forged steps, map, views and round-1 intents.
    let logs = run.with_extension("logs");
    let agent0 = std::fs::read_to_string(logs.join("agent-0.log")).unwrap();
    let totals = agent0.lines().find(|l| l.contains("messages rejected in all")).unwrap_or_else(|| panic!("{agent0}"));
    for kind in ["unsealed", "not_entitled", "bad_signature", "unknown_robot"] {
        assert!(totals.contains(kind), "agent 0's rejections lack {kind}: {totals}");
    }
    let all: String = (0..4).map(|i| std::fs::read_to_string(logs.join(format!("agent-{i}.log"))).unwrap()).collect();
    assert!(all.contains("ahead="), "no agent counted the flood from future steps");
    // One line per step at most, whatever came.
    let lines = agent0.lines().filter(|l| l.contains("messages rejected")).count() as u64;
    assert!(lines <= summary(&run)["makespan"].as_u64().unwrap() + 1, "{lines} log lines of rejections");
    let compiler = std::fs::read_to_string(logs.join("compiler.log")).unwrap();
    assert!(compiler.contains("messages rejected"), "the compiler ignored the forged End: {compiler}");
    drop(procs);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_routers_rules_let_a_robot_host_put_on_its_own_keys_only() {
    let dir = scratch("acl");
    let creds = credentials(&dir, TEST4, RUN);
    let endpoint = format!("tcp/127.0.0.1:{}", trellis_wire::free_port().unwrap());
    let _procs = Reaper(vec![router(&endpoint, &creds, true)]);
    let join = Endpoints::Connect(vec![endpoint]);
    let login = |who: &str| {
        let c = Credential::load(&creds.join(format!("{who}.toml"))).unwrap();
        Login { user: Some(c.zenoh_login()), ..Login::default() }
    };
    let patience = Duration::from_secs(10);
    let attacker = trellis_wire::open(&join, &login("robot-1"), patience).await.unwrap();
    let listener = trellis_wire::open(&join, &login("watcher"), patience).await.unwrap();
    let keys = Keys::new(RUN).unwrap();
    let heard = listener.declare_subscriber(format!("trellis/{RUN}/**")).await.unwrap();
    let tokens = listener.liveliness().declare_subscriber(format!("trellis/{RUN}/**")).await.unwrap();
    tokio::time::sleep(Duration::from_millis(300)).await;
    for key in [keys.step(), keys.events(), keys.view(0), keys.final_intent(0), keys.map(), keys.state()] {
        attacker.put(key, vec![1u8]).await.unwrap();
    }
    let _forged = attacker.liveliness().declare_token(keys.alive(0)).await.unwrap();
    // What is robot 1's to say goes through.
    attacker.put(keys.final_intent(1), vec![2u8]).await.unwrap();
    attacker.put(keys.zone_intent([0, 0, 0]), vec![3u8]).await.unwrap();
    let _own = attacker.liveliness().declare_token(keys.alive(1)).await.unwrap();
    tokio::time::sleep(Duration::from_millis(500)).await;
    let mut got = Vec::new();
    while let Ok(Some(s)) = heard.try_recv() {
        got.push(s.key_expr().as_str().to_string());
    }
    assert_eq!(got, [keys.final_intent(1), keys.zone_intent([0, 0, 0])], "the router let through {got:?}");
    let mut alive = Vec::new();
    while let Ok(Some(s)) = tokens.try_recv() {
        alive.push(s.key_expr().as_str().to_string());
    }
    assert_eq!(alive, [keys.alive(1)], "tokens the router let through");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_forged_reply_after_the_right_one_does_not_hide_it() {
    let endpoint = format!("tcp/127.0.0.1:{}", trellis_wire::free_port().unwrap());
    let patience = Duration::from_secs(10);
    let open = |e: Endpoints| async move { trellis_wire::open(&e, &Login::default(), patience).await.unwrap() };
    let router = open(Endpoints::Listen(vec![endpoint.clone()])).await;
    let join = Endpoints::Connect(vec![endpoint]);
    let (right, forger, asker) = (open(join.clone()).await, open(join.clone()).await, open(join).await);
    let key = "trellis/q/map";
    let right_q = right.declare_queryable(key).await.unwrap();
    tokio::spawn(async move {
        while let Ok(q) = right_q.recv_async().await {
            let _ = q.reply(key, b"right".to_vec()).await;
        }
    });
    // The forger answers the same key, later than the right queryable.
    let forged_q = forger.declare_queryable(key).await.unwrap();
    tokio::spawn(async move {
        while let Ok(q) = forged_q.recv_async().await {
            tokio::time::sleep(Duration::from_millis(300)).await;
            let _ = q.reply(key, b"forged".to_vec()).await;
        }
    });
    tokio::time::sleep(Duration::from_millis(300)).await;
    let got = trellis_wire::fetch(&asker, key, |p, _| p == b"right").await;
    assert_eq!(got.as_deref(), Some(&b"right"[..]), "the later forged reply hid the right one");
    drop(router);
}

/// docs/security.md, "Watching a run", as written: credentials of run
/// `demo`, the run listening on an endpoint, and `trellis topics` with the
/// watcher's credential and no `--run`.
#[test]
fn watching_a_secured_run_as_documented_prints_its_messages() {
    let dir = scratch("watch");
    let scenario = "scenarios/test4-translation-4robots-3dof.toml";
    let creds = credentials(&dir, scenario, "demo");
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let run = trellis()
        .args(["run", scenario, "--run", "demo", "-q", "--listen", &endpoint, "--secret"])
        .arg(dir.join("secret"))
        .arg("-o")
        .arg(dir.join("demo.jsonl"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let _reaper = Reaper(vec![run]);
    let topics = trellis()
        .args(["topics", "--connect", &endpoint, "--count", "300", "--credential"])
        .arg(creds.join("watcher.toml"))
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&topics.stdout);
    let err = String::from_utf8_lossy(&topics.stderr);
    assert!(topics.status.success(), "{err}");
    assert!(err.contains("listening on trellis/demo/**"), "the credential's run: {err}");
    assert_eq!(out.lines().count(), 300, "{out}\n{err}");
    assert!(out.contains("trellis/demo/step begin t=1") && out.contains("[sealed by server]"), "{out}");
    assert!(out.contains("/view t=") && out.contains("[not for the watcher"), "{out}");
    assert!(!out.contains("REJECTED"), "nothing here fails a check: {out}");
    // Another run than the credential's is refused, saying why.
    let other = trellis()
        .args(["topics", "--connect", &endpoint, "--run", "other", "--count", "1", "--credential"])
        .arg(creds.join("watcher.toml"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&other.stderr);
    assert_eq!(other.status.code(), Some(1), "{err}");
    assert!(err.contains("written for run demo"), "{err}");
}

/// A watcher of a run that is not up hears nothing and says so, naming
/// the run, within a few seconds.
#[test]
fn a_watcher_that_hears_nothing_says_why() {
    let dir = scratch("watch-nothing");
    let creds = credentials(&dir, "scenarios/test4-translation-4robots-3dof.toml", "ghost");
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let router = router(&endpoint, &creds, true);
    let _reaper = Reaper(vec![router]);
    let mut topics = trellis()
        .args(["topics", "--connect", &endpoint, "--credential"])
        .arg(creds.join("watcher.toml"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = topics.stderr.take().unwrap();
    let start = std::time::Instant::now();
    let mut text = String::new();
    let mut buf = [0u8; 4096];
    while !text.contains("nothing heard") && start.elapsed() < Duration::from_secs(20) {
        use std::io::Read;
        match stderr.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => text.push_str(&String::from_utf8_lossy(&buf[..n])),
        }
    }
    let _ = topics.kill();
    let _ = topics.wait();
    assert!(text.contains("nothing heard on trellis/ghost/**") && text.contains("no process of run ghost"), "{text}");
}

/// A watcher with a credential of another secret is refused by the
/// router, and says so within seconds.
#[test]
fn a_watcher_of_another_secret_is_told_that_the_router_refused_it() {
    let dir = scratch("watch-refused");
    let scenario = "scenarios/test4-translation-4robots-3dof.toml";
    let creds = credentials(&dir, scenario, "demo");
    let other = dir.join("other");
    std::fs::create_dir_all(&other).unwrap();
    let stranger = credentials(&other, scenario, "demo");
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let router = router(&endpoint, &creds, true);
    let _reaper = Reaper(vec![router]);
    let out = trellis()
        .args(["topics", "--connect", &endpoint, "--count", "1", "--credential"])
        .arg(stranger.join("watcher.toml"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("the router refused the login") && !err.contains(".cargo"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

/// Robot 1's host poisons the gossip: ahead of each step, a round-1
/// message for robot 1 sealed with its credential, which arrives before the
/// honest agent's (receivers keep the first of each robot and step). Its
/// digest claims 32 work items done that are not, cycling through all the
/// work, and the live robots failed; its intent says robot 1 waits. The
/// run completes within 1.15 times the clean run's makespan (the
/// simulator's, same seed), and its summary names robot 1.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_robot_host_that_poisons_the_gossip_stalls_no_one_and_is_named() {
    let (poisoned, clean) = poisoned_run("scenarios/test5-sand-timer-4robots-3dof.toml", 3).await;
    assert!(poisoned as f64 <= 1.15 * clean as f64, "{poisoned} steps poisoned, {clean} clean");
}

/// A run of `scenario` with `seed` poisoned as above: its makespan and the
/// clean one's.
async fn poisoned_run(scenario: &str, seed: u64) -> (u64, u64) {
    use trellis_core::Scenario;
    use trellis_wire::gossip::{Claim, Digest, FailedFact, Stranded, MAX_DONE};
    let dir = scratch(&format!("poison-{seed}"));
    let creds = credentials(&dir, scenario, RUN);
    let endpoint = format!("tcp/127.0.0.1:{}", trellis_wire::free_port().unwrap());
    // The run's own router, with its access control: a robot host may put
    // on the zones, as the honest agent does.
    let mut procs = Reaper(vec![router(&endpoint, &creds, true)]);
    let join = Endpoints::Connect(vec![endpoint.clone()]);
    let cred = Credential::load(&creds.join("robot-1.toml")).unwrap();
    let login = Login { user: Some(cred.zenoh_login()), ..Login::default() };
    let session = trellis_wire::open(&join, &login, Duration::from_secs(10)).await.expect("robot 1's login");
    let keys = Keys::new(RUN).unwrap();
    let attacker = Attacker { session, keys: keys.clone(), guard: Guard::new(cred) };
    let events_seen = attacker.session.declare_subscriber(keys.events()).await.unwrap();
    let s = Scenario::load(std::path::Path::new(&format!("{}/../{scenario}", env!("CARGO_MANIFEST_DIR")))).unwrap();
    let work: Vec<_> = s
        .initial
        .iter()
        .filter(|&c| !s.target.contains(c))
        .chain(s.target.iter().filter(|&c| !s.initial.contains(c)))
        .collect();
    let failed: Vec<FailedFact> = s
        .robots
        .iter()
        .filter(|r| r.id != 1)
        .map(|r| FailedFact { id: r.id, pose: r.pose, state: Stranded::Holding, origin: 1 })
        .collect();
    let everyone: Vec<Identity> = s.robots.iter().map(|r| Identity::Robot(r.id)).collect();
    let (lo, hi) = (trellis_wire::keys::zone_of(s.bounds.min), trellis_wire::keys::zone_of(s.bounds.max));
    let zones: Vec<[i32; 3]> = (lo[0]..=hi[0])
        .flat_map(|x| (lo[1]..=hi[1]).flat_map(move |y| (lo[2]..=hi[2]).map(move |z| [x, y, z])))
        .collect();

    let run = dir.join("run.jsonl");
    procs.0.push(run_joining(scenario, &endpoint, RUN, &dir, &run, &["--seed", &seed.to_string()]));
    let (mut t, mut sent) = (0u64, 0u64);
    let until = std::time::Instant::now() + Duration::from_secs(180);
    while procs.0[1].try_wait().unwrap().is_none() {
        assert!(std::time::Instant::now() < until, "the run did not end");
        let mut next = t;
        while let Ok(Some(m)) = events_seen.try_recv() {
            let (payload, seal) = trellis_wire::opened(&m);
            let ok = attacker.guard.check(&keys.events(), &payload, seal.as_deref(), Identity::Server).is_ok();
            if let (true, Ok(ev)) = (ok, trellis_wire::decode::<EventsMsg>(&payload, "events")) {
                // Step ev.t + 1 is under way: the next one's message goes now.
                next = next.max(ev.t + 2);
            }
        }
        if next > t {
            t = next;
            let start = (t as usize * MAX_DONE) % work.len();
            let done = (0..MAX_DONE).map(|k| Claim { cell: work[(start + k) % work.len()], origin: 1 }).collect();
            let news = Digest { done, failed: failed.clone(), accused: vec![] };
            let r1 = encode(&Round1Msg { t, robot: 1, action: Action::Wait, news });
            for &zone in &zones {
                let seal = attacker.guard.seal_for(&everyone, &keys.zone_intent(zone), &r1);
                attacker.put(keys.zone_intent(zone), r1.clone(), seal).await;
            }
            sent += 1;
        }
        tokio::time::sleep(Duration::from_millis(1)).await;
    }
    let st = procs.0[1].wait().unwrap();
    assert!(st.success(), "the launcher exits 0: {st}");
    assert!(sent > 20, "the poison went out ahead of {sent} steps only");
    assert_eq!(summary(&run)["complete"], true);
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.with_extension("summary.json")).unwrap()).unwrap();
    assert_eq!(rep["suspects"], serde_json::json!([1]), "the summary names robot 1: {rep}");
    drop(procs);
    let sim = dir.join("sim.jsonl");
    let st = trellis()
        .args(["simulate", scenario, "--seed", &seed.to_string(), "-o"])
        .arg(&sim)
        .stdout(Stdio::null())
        .status();
    assert!(st.unwrap().success());
    (summary(&run)["makespan"].as_u64().unwrap(), summary(&sim)["makespan"].as_u64().unwrap())
}
