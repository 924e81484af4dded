//! Helpers of the cross-process tests: locating the workspace's binaries,
//! scratch folders, trace lines, and processes by parent.

use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

/// The workspace root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A binary of the workspace, built by the same `cargo test` run (cargo
/// builds the binaries of every package that has integration tests, and
/// each binary's package has some).
pub fn bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("the test knows its path");
    // target/<profile>/deps/<test> -> target/<profile>/<name>
    let dir = exe.parent().and_then(Path::parent).expect("a target folder");
    let p = dir.join(name);
    assert!(p.exists(), "{} is not built: run the tests with `cargo test --workspace`", p.display());
    p
}

/// A fresh scratch folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("trellis-tests-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("a scratch folder");
    d
}

/// The step lines of a trace (its header and summary left out).
pub fn steps(trace: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(trace).unwrap_or_else(|e| panic!("{}: {e}", trace.display()));
    let lines: Vec<String> = text.lines().map(String::from).collect();
    assert!(lines.len() >= 2, "{}: no header and summary", trace.display());
    lines[1..lines.len() - 1].to_vec()
}

/// The summary object of a trace.
pub fn summary(trace: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(trace).unwrap_or_else(|e| panic!("{}: {e}", trace.display()));
    let last = text.lines().last().expect("a summary line");
    serde_json::from_str::<serde_json::Value>(last).expect("JSON")["summary"].clone()
}

/// Whether process `pid` exists (a zombie counts: it has not been reaped).
pub fn exists(pid: u32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
}

/// The processes whose parent is `pid`.
pub fn children(pid: u32) -> Vec<u32> {
    let mut v = Vec::new();
    let Ok(dir) = std::fs::read_dir("/proc") else { return v };
    for e in dir.flatten() {
        let Some(child) = e.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else { continue };
        let Ok(stat) = std::fs::read_to_string(e.path().join("stat")) else { continue };
        // pid (comm) state ppid ...: comm may hold spaces, so split after ')'.
        let Some(rest) = stat.rsplit_once(')').map(|x| x.1) else { continue };
        if rest.split_whitespace().nth(1).and_then(|p| p.parse::<u32>().ok()) == Some(pid) {
            v.push(child);
        }
    }
    v
}

/// Waits for `child` to exit within `limit`; kills it and panics otherwise.
pub fn wait_for(child: &mut Child, limit: Duration, what: &str) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(st) = child.try_wait().expect("try_wait") {
            return st;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Kills every process given, for the clean-up of a failed test.
pub struct Reaper(pub Vec<Child>);

impl Drop for Reaper {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// `trellis` with `args` in the repository root.
pub fn trellis() -> Command {
    let mut c = Command::new(bin("trellis"));
    c.current_dir(repo());
    c
}

/// A free loopback TCP port.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).expect("a free port").port()
}

/// The credentials of a run of `scenario` named `run` in
/// `dir/credentials`, from a new secret in `dir/secret` (`trellis
/// credentials`).
pub fn credentials(dir: &Path, scenario: &str, run: &str) -> PathBuf {
    let out = dir.join("credentials");
    let st = trellis()
        .args(["credentials", scenario, "--run", run, "--secret"])
        .arg(dir.join("secret"))
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .status()
        .expect("trellis credentials runs");
    assert!(st.success(), "trellis credentials");
    out
}

/// `trellis router` on `endpoint`, admitting the processes of the
/// credentials in `creds`, with the run's access control or without.
pub fn router(endpoint: &str, creds: &Path, acl: bool) -> Child {
    let mut c = trellis();
    c.args(["router", "--listen", endpoint]).arg("--zenoh-users").arg(creds.join("zenoh-users.txt"));
    if acl {
        c.arg("--acl").arg(creds.join("zenoh-acl.json5"));
    }
    c.stderr(std::process::Stdio::null()).spawn().expect("trellis router starts")
}

/// `trellis run` of `scenario` joining the router at `endpoint` as run
/// `run`, with the secret in `dir` and the trace at `trace`, quiet, with
/// `extra` options.
pub fn run_joining(scenario: &str, endpoint: &str, run: &str, dir: &Path, trace: &Path, extra: &[&str]) -> Child {
    trellis()
        .args(["run", scenario, "--connect", endpoint, "--run", run, "-q", "--secret"])
        .arg(dir.join("secret"))
        .arg("-o")
        .arg(trace)
        .args(extra)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("trellis run starts")
}
