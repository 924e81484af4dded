//! The `trellis` binary on the bundled scenarios, the malformed scenarios and
//! the hand-written traces.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn trellis(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_trellis")).args(args).current_dir(repo()).output().expect("trellis runs")
}

fn files(dir: &str, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(repo().join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    v.sort();
    v
}

#[test]
fn scenario_succeeds_on_every_bundled_scenario() {
    let all = files("scenarios", "toml");
    assert!(all.len() >= 11);
    for f in all {
        let out = trellis(&["scenario", f.to_str().unwrap()]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{}: {}", f.display(), String::from_utf8_lossy(&out.stderr));
        assert!(stdout.contains("regions    assembly"), "{stdout}");
        assert!(stdout.contains("z = 0"), "layers drawn: {stdout}");
    }
}

#[test]
fn scenario_fails_clearly_on_every_malformed_file() {
    let bad = files("core/tests/data/bad", "toml");
    assert!(bad.len() >= 10);
    for f in bad {
        let out = trellis(&["scenario", f.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{}: {stderr}", f.display());
        assert_eq!(stderr.trim().lines().count(), 1, "one line: {stderr}");
        let name = f.file_name().unwrap().to_str().unwrap();
        assert!(stderr.starts_with("error: ") && stderr.contains(name), "names the file: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(!stderr.chars().any(|c| c.is_control() && c != '\n'), "control bytes escaped: {stderr:?}");
    }
}

/// `trellis scenario` under a 256 MiB address-space limit: it must refuse
/// these before it allocates for them, naming the limit, or it aborts.
fn scenario_within_256_mib(path: &Path) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_trellis"));
    c.args(["scenario", path.to_str().unwrap()]).current_dir(repo());
    #[cfg(unix)]
    // SAFETY: setrlimit in the child before exec touches no parent memory.
    unsafe {
        use std::os::unix::process::CommandExt;
        c.pre_exec(|| {
            let lim = libc::rlimit { rlim_cur: 256 << 20, rlim_max: 256 << 20 };
            libc::setrlimit(libc::RLIMIT_AS, &lim);
            Ok(())
        });
    }
    c.output().expect("trellis runs")
}

#[test]
fn scenarios_past_the_budgets_are_refused_before_they_are_built() {
    let dir = std::env::temp_dir().join(format!("trellis-budgets-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let tail = "[target]\nbox = { min = [2, 0, 0], max = [5, 0, 0] }\n";
    let small = "[initial]\nbox = { min = [0, 0, 0], max = [3, 0, 0] }\n";
    let boxes: Vec<String> = (0..200)
        .map(|i| format!("{{ box = {{ min = [0, 0, {}], max = [266, 266, {}] }} }}", 300 * i, 300 * i + 266))
        .collect();
    let cells: Vec<String> = (0..1_000_000).map(|i| format!("[{i}, 0, 0]")).collect();
    let cases = [
        (
            "bounds",
            format!("name = \"b\"\nbounds = {{ min = [0, 0, 0], max = [999, 999, 999] }}\n{small}{tail}"),
            "past the limit of 16777216",
        ),
        (
            "union",
            format!("name = \"u\"\n[initial]\nunion = [ {} ]\n{tail}", boxes.join(", ")),
            "past the limit of 2097152",
        ),
        (
            "sphere",
            format!("name = \"s\"\n[initial]\nsphere = {{ center = [0, 0, 0], radius = 200 }}\n{tail}"),
            "past the limit of 2097152",
        ),
        (
            "list",
            format!("name = \"l\"\n[initial]\ncells = [ {} ]\n{tail}", cells.join(", ")),
            "past the limit of 4194304",
        ),
    ];
    for (name, text, limit) in cases {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        let out = scenario_within_256_mib(&path);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}: {stderr}");
        assert!(stderr.contains(limit) && stderr.trim().lines().count() == 1, "{name}: {stderr}");
    }
    // The budgets leave room for what runs: the bundled scenarios load within it.
    let out = scenario_within_256_mib(&repo().join("scenarios/slab-shift-60robots.toml"));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn robots_option_replaces_the_robots() {
    let out = trellis(&["scenario", "scenarios/d-cube-translation.toml", "--robots", "9", "--placement-seed", "3"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("robots     9 (0 carrying)"));
    let out = trellis(&["scenario", "scenarios/test1-rotation-1robot-2dof.toml", "--robots", "500"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--robots 500"));
    // A count past any memory: one line, exit 1, for every command taking it.
    let huge = "18446744073709551615";
    for args in [vec!["scenario", "--robots", huge], vec!["simulate", "--robots", huge], vec!["run", "--agents", huge]]
    {
        let mut a = vec![args[0], "scenarios/test1-rotation-1robot-2dof.toml"];
        a.extend(&args[1..]);
        let out = trellis(&a);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "one line: {stderr}");
        assert!(stderr.contains(huge) && !stderr.contains("panicked"), "{stderr}");
    }
    // As many refinement runs: refused by clap, naming the flag.
    let out = trellis(&["plan", "scenarios/test1-rotation-1robot-2dof.toml", "--refine-runs", huge]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--refine-runs") && !stderr.contains("panicked"), "{stderr}");
}

#[test]
fn validate_accepts_legal_traces() {
    for f in ["legal-handoff", "legal-failures"] {
        let out = trellis(&["validate", &format!("core/tests/data/traces/{f}.jsonl")]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{f}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(stdout.contains("complete   true"), "{stdout}");
        assert!(stdout.contains("matches the trace's summary line"), "{stdout}");
    }
}

#[test]
fn validate_rejects_each_illegal_trace_with_its_rule() {
    let illegal: Vec<PathBuf> = files("core/tests/data/traces", "jsonl")
        .into_iter()
        .filter(|p| p.file_name().unwrap().to_str().unwrap().starts_with("illegal-rule"))
        .collect();
    assert_eq!(illegal.len(), 10, "every rule but 7 (see the README) has an illegal trace");
    for f in illegal {
        let name = f.file_name().unwrap().to_str().unwrap();
        let rule: u32 = name["illegal-rule".len()..][..2].parse().unwrap();
        let out = trellis(&["validate", f.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}: {stderr}");
        assert!(stderr.contains(&format!("illegal step: rule {rule}:")), "{name}: {stderr}");
        assert!(stderr.contains("t=1") || stderr.contains("t=2"), "{name} names the step: {stderr}");
        assert!(stderr.contains("(robots ["), "{name} names the robots: {stderr}");
    }
}

#[test]
fn validate_reports_a_summary_mismatch() {
    let out = trellis(&["validate", "core/tests/data/traces/summary-mismatch.jsonl"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("makespan: trace says 3, replay gives 4"));
}

#[test]
fn validate_says_a_trace_without_its_summary_was_cut_short_and_exits_3() {
    let whole = std::fs::read_to_string(repo().join("core/tests/data/traces/legal-handoff.jsonl")).unwrap();
    let lines: Vec<&str> = whole.lines().collect();
    let dir = std::env::temp_dir().join(format!("trellis-cli-cut-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The summary line gone, then half of the last step's line gone too.
    let steps = lines.len() - 2;
    let cut = lines[..lines.len() - 1].join("\n") + "\n";
    let last = lines[lines.len() - 2];
    let torn = lines[..lines.len() - 2].join("\n") + "\n" + &last[..last.len() / 2];
    for (name, text, t) in [("cut.jsonl", cut, steps), ("torn.jsonl", torn, steps - 1)] {
        let f = dir.join(name);
        std::fs::write(&f, text).unwrap();
        let out = trellis(&["validate", f.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(3), "{name}: {stderr}");
        assert!(stderr.contains(&format!("cut short after t={t}")), "{name}: {stderr}");
    }
    let out = trellis(&["validate", dir.join("torn.jsonl").to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("torn       line"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn validate_fails_clearly_on_a_missing_or_garbled_file() {
    let out = trellis(&["validate", "no/such/trace.jsonl"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such/trace.jsonl"));
    let dir = std::env::temp_dir().join(format!("trellis-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let garbled = dir.join("garbled.jsonl");
    let good = std::fs::read_to_string(repo().join("core/tests/data/traces/legal-handoff.jsonl")).unwrap();
    let mut lines: Vec<&str> = good.lines().collect();
    lines[2] = r#"{"t":2,"actions":[{"robot":0,"op":"fly","dir":"+x"}]}"#;
    std::fs::write(&garbled, lines.join("\n")).unwrap();
    let out = trellis(&["validate", garbled.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr.contains("garbled.jsonl:3") && stderr.contains("unknown op `fly`"), "{stderr}");
    assert!(!stderr.contains("at line 1"), "one line number, the file's: {stderr}");
    // Files that are no trace at all say so, not what JSON expected.
    let summary = dir.join("run.summary.json");
    std::fs::write(&summary, "{\n  \"server\": {}\n}\n").unwrap();
    for f in [repo().join("scenarios/test1-rotation-1robot-2dof.toml"), summary] {
        let out = trellis(&["validate", f.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert!(stderr.contains(":1: not a Trellis trace"), "{stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "one line: {stderr}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_closed_pipe_ends_validate_quietly() {
    // `trellis validate T | head -1`: once `head` has gone, the rest of the
    // report hits a closed pipe, which must end the process as SIGPIPE
    // does, not in a panic. Here the pipe is closed before the first line.
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_trellis"))
        .args(["validate", "docs/results/test2-mirrored.jsonl"])
        .current_dir(repo())
        .stdout(writer)
        .stderr(std::process::Stdio::piped())
        .output()
        .expect("trellis runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        assert_eq!(out.status.signal(), Some(libc::SIGPIPE), "{:?}", out.status);
    }
}

#[test]
fn test2_has_a_plan_of_39_steps() {
    // Two mirrored copies of the one-robot half's proven plan
    // (docs/results/test2-half.toml), one per robot: legal together, and
    // shorter than the joint search's 48 (bounded mode now finds it by parts).
    let out = trellis(&["validate", "docs/results/test2-mirrored.jsonl"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("complete   true") && stdout.contains("makespan   39"), "{stdout}");
}

#[test]
fn test2_s_proven_optimal_plan_takes_29_steps() {
    // Written by `trellis plan scenarios/test2-rotation-2robots-3dof.toml
    // --exact --memory 8GiB --time-limit 900` (17 M expansions, 5.3 min):
    // no plan takes fewer steps.
    let out = trellis(&["validate", "docs/results/test2-optimal.jsonl"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("complete   true") && stdout.contains("makespan   29"), "{stdout}");
}

#[test]
fn plan_finds_test2_in_29_steps_on_any_machine_and_the_trace_validates() {
    let dir = std::env::temp_dir().join(format!("trellis-cli-parts-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let trace = dir.join("test2.jsonl");
    let out =
        trellis(&["plan", "scenarios/test2-rotation-2robots-3dof.toml", "--quiet", "-o", trace.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // The pair's weighted exact search finds 29 within its budget of
    // expansions, whatever the build's or the machine's speed.
    let steps: u64 = stdout
        .split("complete in ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no makespan in {stdout}"));
    assert_eq!(steps, 29, "{stdout}");
    let check = trellis(&["validate", trace.to_str().unwrap()]);
    assert!(check.status.success(), "{}", String::from_utf8_lossy(&check.stderr));
    // Without refinement, only the joint search: longer.
    let out = trellis(&[
        "plan",
        "scenarios/test2-rotation-2robots-3dof.toml",
        "--quiet",
        "--no-refine",
        "-o",
        trace.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && !stdout.contains("(by parts)"), "{stdout}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn plan_rejects_a_suboptimality_below_one_and_proves_its_bound_with_one() {
    let out = trellis(&["plan", "scenarios/test1-rotation-1robot-2dof.toml", "--exact", "--suboptimality", "0.5"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && stderr.contains("--suboptimality") && stderr.contains("at least 1"), "{stderr}");
    let dir = std::env::temp_dir().join(format!("trellis-cli-weighted-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let trace = dir.join("test1.jsonl");
    let out = trellis(&[
        "plan",
        "scenarios/test1-rotation-1robot-2dof.toml",
        "--exact",
        "--suboptimality",
        "2",
        "--quiet",
        "-o",
        trace.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // Test1's optimum is 119: within a factor 2 of it, and the bound it
    // proves (the plan's cost over 2, rounded up) at most the optimum.
    let number = |after: &str| -> u64 {
        stdout.split(after).nth(1).and_then(|r| r.split(' ').next()).and_then(|n| n.parse().ok()).unwrap()
    };
    let (steps, bound) = (number("complete in "), number("against a lower bound of "));
    assert!((119..=238).contains(&steps) && bound <= 119 && 2 * bound >= steps, "{stdout}");
    assert!(stdout.contains("not proven optimal"), "{stdout}");
    let check = trellis(&["validate", trace.to_str().unwrap()]);
    assert!(check.status.success(), "{}", String::from_utf8_lossy(&check.stderr));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn simulate_names_its_trace_after_the_scenario_and_says_when_it_replaces_one() {
    let dir = std::env::temp_dir().join(format!("trellis-default-out-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = repo().join("scenarios/test1-rotation-1robot-2dof.toml");
    let run = || {
        Command::new(env!("CARGO_BIN_EXE_trellis"))
            .args(["simulate", scenario.to_str().unwrap()])
            .current_dir(&dir)
            .output()
            .expect("trellis runs")
    };
    let first = run();
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    assert!(dir.join("out/test1-rotation-1robot-2dof.simulate.jsonl").exists());
    assert!(!String::from_utf8_lossy(&first.stderr).contains("replacing"));
    let second = run();
    assert!(String::from_utf8_lossy(&second.stderr).contains("replacing out/test1-rotation-1robot-2dof.simulate.jsonl"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bench_help_names_every_benchmark() {
    let out = trellis(&["bench", "--help"]);
    let text = String::from_utf8_lossy(&out.stdout);
    for b in ["run", "planner", "simulate"] {
        assert!(text.contains(&format!("  {b}")), "{text}");
    }
    let top = String::from_utf8_lossy(&trellis(&["--help"]).stdout).to_string();
    assert!(top.contains("bench simulate"), "{top}");
}
