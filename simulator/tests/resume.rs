//! A run resumed from its log: the authority replayed from the trace's
//! steps stands where the run stood, its failure stream included, so the
//! steps after the cut are the ones the run went on to commit.

use std::path::{Path, PathBuf};
use trellis_compiler::{compile, GradientMap, Ordering};
use trellis_core::{Event, FailureRates, Header, Scenario, StepRecord};
use trellis_lattice_server::resume::replay;
use trellis_lattice_server::{Authority, SimParams};
use trellis_simulator::simulate;

fn bundled(name: &str) -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios").join(name)).unwrap()
}

/// A run with robot failures (drawn from the seed) and its steps.
fn run_with_failures() -> (Scenario, GradientMap, SimParams, Vec<StepRecord>) {
    let s = bundled("test4-translation-4robots-3dof.toml");
    let map = compile(&s, Ordering::Auto);
    let p = SimParams { seed: 2, failures: FailureRates { robot: 0.005, connection: 0.0 }, ..Default::default() };
    let out = simulate(&s, &map, &p, &mut |_| {});
    (s, map, p, out.records)
}

fn fresh(s: &Scenario, map: &GradientMap, p: &SimParams) -> Authority {
    Authority::new(s.clone(), map, p.failures, p.seed, p.radius).inform(p.information, p.comm_radius)
}

fn header(s: &Scenario, seed: u64) -> Header {
    Header::new(s.to_file(), "gradient", serde_json::json!({ "radius": 2 }), seed)
}

/// Where the test's log `name` goes.
fn log_path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("trellis-resume-{}-{name}.jsonl.partial", std::process::id()))
}

/// Writes a log of `header` and `steps`, then `tail` (a torn line, say).
fn log(name: &str, header: &Header, steps: &[StepRecord], tail: &str) -> PathBuf {
    let path = log_path(name);
    let mut text = serde_json::to_string(header).unwrap() + "\n";
    for r in steps {
        text += &(serde_json::to_string(r).unwrap() + "\n");
    }
    text += tail;
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn the_authority_replayed_from_a_cut_log_commits_the_steps_the_run_went_on_to_commit() {
    let (s, map, p, records) = run_with_failures();
    let failed_at: Vec<u64> = records
        .iter()
        .filter(|r| r.events.iter().any(|e| matches!(e, Event::RobotFailed { .. })))
        .map(|r| r.t)
        .collect();
    assert!(!failed_at.is_empty(), "the seed draws robot failures");
    // Cut before the first failure: what follows needs the failure stream
    // to stand exactly where it stood.
    let cut = (failed_at[0] as usize).saturating_sub(3).max(1);
    let torn = &serde_json::to_string(&records[cut]).unwrap()[..20];
    let path = log("cut", &header(&s, p.seed), &records[..cut], torn);
    let mut auth = fresh(&s, &map, &p);
    let r = replay(&path, &header(&s, p.seed), &mut auth).unwrap();
    assert_eq!((r.steps, r.torn), (cut as u64, true));
    assert_eq!(auth.t(), cut as u64);
    let whole: u64 = std::fs::metadata(&path).unwrap().len() - torn.len() as u64;
    assert_eq!(r.whole, whole, "appending goes on where the torn line began");
    for rec in &records[cut..] {
        assert_eq!(&auth.commit(&rec.actions), rec, "step {} after the resume", rec.t);
    }
    assert!(auth.is_complete());
    std::fs::remove_file(path).unwrap();
}

#[test]
fn a_log_of_another_run_or_that_does_not_replay_is_refused_with_the_reason() {
    let (s, map, p, records) = run_with_failures();
    let path = log("other", &header(&s, p.seed + 1), &records[..10], "");
    let err = replay(&path, &header(&s, p.seed), &mut fresh(&s, &map, &p)).unwrap_err();
    assert!(err.contains("not this run's log") && err.contains("seed"), "{err}");
    let mut params = header(&s, p.seed);
    params.params = serde_json::json!({ "radius": 3 });
    let path = log("params", &header(&s, p.seed), &records[..10], "");
    let err = replay(&path, &params, &mut fresh(&s, &map, &p)).unwrap_err();
    assert!(err.contains("params.radius"), "{err}");
    // A step skipped: the log does not replay.
    let mut gappy = records[..10].to_vec();
    gappy.remove(4);
    let path = log("gap", &header(&s, p.seed), &gappy, "");
    let err = replay(&path, &header(&s, p.seed), &mut fresh(&s, &map, &p)).unwrap_err();
    assert!(err.contains("step 6 follows step 4"), "{err}");
    // An action that the state refuses: the log is not this run's.
    let mut forged = records[..10].to_vec();
    forged[9].actions = records[40].actions.clone();
    let path = log("forged", &header(&s, p.seed), &forged, "");
    let err = replay(&path, &header(&s, p.seed), &mut fresh(&s, &map, &p)).unwrap_err();
    assert!(err.contains("line 11") && err.contains("t=10"), "{err}");
    for name in ["other", "params", "gap", "forged"] {
        let _ = std::fs::remove_file(log_path(name));
    }
}
