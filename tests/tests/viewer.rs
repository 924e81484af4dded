//! The viewer page in a real headless Chromium (Debian's `chromium`, driven
//! by playwright-core from `tests/browser`). Without a browser the test says
//! it skipped; `.ci/run` installs one and sets TRELLIS_REQUIRE_BROWSER=1, so
//! there a missing browser fails.

use std::process::Command;
use trellis_tests::*;

fn browser_missing() -> Option<String> {
    let chromium = std::env::var("CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into());
    if !std::path::Path::new(&chromium).exists() {
        return Some(format!("no browser at {chromium} (apt-get install chromium)"));
    }
    if Command::new("node").arg("--version").output().is_err() {
        return Some("no node".into());
    }
    if !repo().join("tests/browser/node_modules/playwright-core").exists() {
        return Some("playwright-core is not installed (npm ci --prefix tests/browser)".into());
    }
    None
}

/// Writes the page of `trellis simulate ARGS`'s trace and checks it in
/// Chromium (`tests/browser/view-check.mjs`): `scaffold_at`, a step at
/// which a scaffold stands.
fn check_page(name: &str, args: &[&str], scenario: &str, scaffold_at: Option<u64>) {
    let dir = scratch(name);
    let trace = dir.join("run.jsonl");
    let html = dir.join("run.html");
    let out = trellis().arg("simulate").args(args).args(["-o", trace.to_str().unwrap()]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = trellis().args(["view", trace.to_str().unwrap(), "-o", html.to_str().unwrap()]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let steps = steps(&trace).len();
    let s = trellis_core::Scenario::load(&repo().join(scenario)).unwrap();
    let voxels = s.target.len();
    let shot = dir.join("viewer.png");
    let mut node = Command::new("node");
    node.arg(repo().join("tests/browser/view-check.mjs"));
    node.args([html.to_str().unwrap(), &steps.to_string(), &voxels.to_string(), shot.to_str().unwrap()]);
    if let Some(k) = scaffold_at.or_else(|| first_scaffold(&trace, &s)) {
        node.arg(k.to_string());
    }
    let out = node.output().unwrap();
    let report = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{report} {}", String::from_utf8_lossy(&out.stderr));
    assert!(report.contains("\"ok\":true"), "{report}");
    assert!(std::fs::metadata(&shot).map(|m| m.len() > 10_000).unwrap_or(false), "a screenshot at {}", shot.display());
    eprintln!("viewer checked: {report} screenshot {}", shot.display());
}

/// The first step after which a voxel stands in a cell of neither shape.
fn first_scaffold(trace: &std::path::Path, s: &trellis_core::Scenario) -> Option<u64> {
    let reader = trellis_core::TraceReader::open(trace).unwrap();
    let mut first = None;
    trellis_core::validate::replay(reader, |step, cfg| {
        let off = cfg.lattice.iter().any(|c| s.region(c) == trellis_core::Region::Void);
        if off && first.is_none() {
            first = Some(step.t);
        }
    })
    .unwrap();
    first
}

fn skipped(test: &str) -> bool {
    let Some(why) = browser_missing() else { return false };
    assert!(std::env::var("TRELLIS_REQUIRE_BROWSER").is_err(), "browser test required but {why}");
    eprintln!("SKIPPED {test}: {why}");
    true
}

#[test]
fn the_viewer_draws_the_regions_and_steps_to_the_end_in_chromium() {
    if skipped("the_viewer_draws_the_regions_and_steps_to_the_end_in_chromium") {
        return;
    }
    let scenario = "scenarios/test4-translation-4robots-3dof.toml";
    check_page("viewer", &[scenario], scenario, None);
}

#[test]
fn the_viewer_draws_a_scaffold_in_its_colour_while_it_stands() {
    if skipped("the_viewer_draws_a_scaffold_in_its_colour_while_it_stands") {
        return;
    }
    let scenario = "tests/scenarios/failed-on-the-tip-of-a-row.toml";
    check_page("viewer-scaffold", &[scenario, "--kill", "0@1"], scenario, None);
}
