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

#[test]
fn the_viewer_draws_the_regions_and_steps_to_the_end_in_chromium() {
    if let Some(why) = browser_missing() {
        assert!(std::env::var("TRELLIS_REQUIRE_BROWSER").is_err(), "browser test required but {why}");
        eprintln!("SKIPPED the_viewer_draws_the_regions_and_steps_to_the_end_in_chromium: {why}");
        return;
    }
    let dir = scratch("viewer");
    let trace = dir.join("test4.jsonl");
    let html = dir.join("test4.html");
    let out = trellis()
        .args(["simulate", "scenarios/test4-translation-4robots-3dof.toml", "-o", trace.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success());
    let out = trellis().args(["view", trace.to_str().unwrap(), "-o", html.to_str().unwrap()]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let steps = steps(&trace).len();
    let s = trellis_core::Scenario::load(&repo().join("scenarios/test4-translation-4robots-3dof.toml")).unwrap();
    let voxels = s.target.len();
    let shot = dir.join("viewer.png");
    let out = Command::new("node")
        .arg(repo().join("tests/browser/view-check.mjs"))
        .args([html.to_str().unwrap(), &steps.to_string(), &voxels.to_string(), shot.to_str().unwrap()])
        .output()
        .unwrap();
    let report = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{report} {}", String::from_utf8_lossy(&out.stderr));
    assert!(report.contains("\"ok\":true"), "{report}");
    assert!(std::fs::metadata(&shot).map(|m| m.len() > 10_000).unwrap_or(false), "a screenshot at {}", shot.display());
    eprintln!("viewer checked: {report} screenshot {}", shot.display());
}
