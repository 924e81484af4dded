//! The runs of the reference study's comparison, as plain data, and how one
//! is executed (in this process: the planner, or the in-process swarm).

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use trellis_core::Information;
use trellis_core::{FailureRates, Scenario};
use trellis_lattice_server::SimParams;
use trellis_planner::replan::{execute, ExecParams};
use trellis_planner::{Mode, SearchParams};
use trellis_simulator::simulate;

/// Which algorithm a run uses.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Algorithm {
    /// Bounded A* (`trellis plan`).
    Centralized,
    /// The gradient swarm (`trellis simulate`).
    Distributed,
}

/// One run to do.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    /// `tests`, `sweep-b`, `sweep-d` or `failures`.
    pub experiment: &'static str,
    /// The scenario file.
    pub scenario: PathBuf,
    /// Random robots (placement seeded by `seed`), or the scenario's own.
    pub robots: Option<usize>,
    /// The run's seed.
    pub seed: u64,
    /// The algorithm.
    pub algorithm: Algorithm,
    /// The robot failure rate.
    pub rate: f64,
    /// What the swarm's robots may know (distributed runs only).
    pub information: Option<Information>,
}

impl RunSpec {
    /// The key that identifies the run in `results.csv` (for resuming).
    pub fn key(&self) -> String {
        let key = format!(
            "{}|{}|{}|{}|{:?}|{}",
            self.experiment,
            self.scenario.file_stem().and_then(|s| s.to_str()).unwrap_or("?"),
            self.robots.map_or("-".into(), |n| n.to_string()),
            self.seed,
            self.algorithm,
            self.rate
        );
        match self.information {
            Some(i) => format!("{key}|{i}"),
            None => key,
        }
    }
}

/// One row of `results.csv`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Row {
    /// The run's key.
    pub key: String,
    /// `tests`, `sweep-b`, `sweep-d` or `failures`.
    pub experiment: String,
    /// The scenario's name.
    pub scenario: String,
    /// Robots in the run.
    pub robots: usize,
    /// The seed.
    pub seed: u64,
    /// The algorithm.
    pub algorithm: Algorithm,
    /// Robot failure rate.
    pub rate: f64,
    /// The swarm's information mode (`local`, `gossip`, `oracle`); empty
    /// for the planner.
    #[serde(default)]
    pub information: String,
    /// Whether it completed.
    pub complete: bool,
    /// Whether a failure made completion impossible.
    pub infeasible: bool,
    /// Assembly time (steps).
    pub makespan: u64,
    /// Distance travelled (moves).
    pub distance: u64,
    /// Handoffs.
    pub handoffs: u64,
    /// Failed robots cleared off the structure.
    #[serde(default)]
    pub cleared: u64,
    /// Wall time of the run.
    pub wall_ms: u64,
    /// Why it did not complete, if it did not.
    pub note: String,
}

impl Row {
    /// Whether the run is of `alg` as the charts and the failure table
    /// compare them: the planner, or the swarm under gossip (the
    /// distributed algorithm).
    pub fn is(&self, alg: Algorithm) -> bool {
        self.algorithm == alg && (alg == Algorithm::Centralized || self.information == "gossip")
    }

    /// Takes in a finished run's summary and why it stopped short, if it did.
    fn record(&mut self, summary: &trellis_core::Summary, stopped: Option<String>) {
        self.complete = summary.complete;
        self.makespan = summary.makespan;
        self.distance = summary.distance;
        self.handoffs = summary.handoffs;
        self.cleared = summary.cleared;
        if let Some(why) = stopped {
            self.infeasible = why.starts_with("infeasible");
            self.note = why;
        }
    }
}

/// Options common to every run.
#[derive(Clone, Debug)]
pub struct Budget {
    /// Seconds per planner search.
    pub plan_time_limit: f64,
    /// Steps without progress before a swarm run counts as deadlocked.
    pub stall_steps: u64,
}

/// Executes one run.
pub fn execute_run(spec: &RunSpec, root: &Path, budget: &Budget) -> Row {
    let t0 = Instant::now();
    let mut row = Row {
        key: spec.key(),
        experiment: spec.experiment.to_string(),
        scenario: String::new(),
        robots: 0,
        seed: spec.seed,
        algorithm: spec.algorithm,
        rate: spec.rate,
        information: spec.information.map_or(String::new(), |i| i.to_string()),
        complete: false,
        infeasible: false,
        makespan: 0,
        distance: 0,
        handoffs: 0,
        cleared: 0,
        wall_ms: 0,
        note: String::new(),
    };
    let loaded =
        Scenario::load(&root.join(&spec.scenario)).map_err(|e| e.to_string()).and_then(|s| match spec.robots {
            Some(n) => s.with_random_robots(n, spec.seed).map_err(|e| e.to_string()),
            None => Ok(s),
        });
    let s = match loaded {
        Ok(s) => s,
        Err(e) => {
            row.note = e;
            return row;
        }
    };
    row.scenario = s.name.clone();
    row.robots = s.robots.len();
    let failures = FailureRates { robot: spec.rate, connection: 0.0 };
    match spec.algorithm {
        Algorithm::Distributed => {
            let map = trellis_compiler::compile(&s, trellis_compiler::Ordering::Auto);
            let p = SimParams {
                seed: spec.seed,
                failures,
                stall_steps: budget.stall_steps,
                information: spec.information.unwrap_or_default(),
                ..SimParams::default()
            };
            let out = simulate(&s, &map, &p, &mut |_| {});
            row.record(&out.summary, out.stopped);
        }
        Algorithm::Centralized => {
            let search = SearchParams {
                mode: Mode::Bounded { expand_limit: 2_000 },
                time_limit: Some(Duration::from_secs_f64(budget.plan_time_limit)),
                ..SearchParams::default()
            };
            let params =
                ExecParams { search, failures, kills: Vec::new(), seed: spec.seed, window: None, max_steps: 100_000 };
            match execute(&s, &params, &mut |_| {}) {
                Ok(x) => row.record(&x.summary, x.stopped),
                Err(e) => row.note = format!("no plan: {e}"),
            }
        }
    }
    row.wall_ms = t0.elapsed().as_millis() as u64;
    row
}

/// The seven test scenarios, in order.
pub const TESTS: [&str; 7] = [
    "scenarios/test1-rotation-1robot-2dof.toml",
    "scenarios/test2-rotation-2robots-3dof.toml",
    "scenarios/test3-translation-2robots-2dof.toml",
    "scenarios/test4-translation-4robots-3dof.toml",
    "scenarios/test5-sand-timer-4robots-3dof.toml",
    "scenarios/test6-cube-3robots.toml",
    "scenarios/test7-cube-5robots.toml",
];

/// The failure rates compared (0 is the tests experiment itself).
pub const RATES: [f64; 4] = [0.001, 0.002, 0.005, 0.01];

/// Every run of the study with `seeds` seeds for the distributed runs: the
/// tests and the sweeps under each information mode, the failures under
/// gossip (the distributed algorithm).
pub fn plan_runs(seeds: u64) -> Vec<RunSpec> {
    let mut v = Vec::new();
    let run = |experiment, scenario: &str, robots, seed, algorithm, rate, information| RunSpec {
        experiment,
        scenario: PathBuf::from(scenario),
        robots,
        seed,
        algorithm,
        rate,
        information,
    };
    let swarm = |experiment, scenario: &str, robots, seed, rate, information| {
        run(experiment, scenario, robots, seed, Algorithm::Distributed, rate, Some(information))
    };
    // The centralized runs go first: they are the longest.
    for t in TESTS {
        v.push(run("tests", t, None, 0, Algorithm::Centralized, 0.0, None));
    }
    for info in Information::ALL {
        for t in TESTS {
            for seed in 0..seeds {
                v.push(swarm("tests", t, None, seed, 0.0, info));
            }
        }
        for n in 1..=5 {
            for seed in 0..seeds {
                v.push(swarm("sweep-d", "scenarios/d-cube-translation.toml", Some(n), seed, 0.0, info));
            }
        }
        for n in 1..=8 {
            for seed in 0..seeds {
                v.push(swarm("sweep-b", "scenarios/b-rectangle-translation.toml", Some(n), seed, 0.0, info));
            }
        }
    }
    for rate in RATES {
        for t in TESTS {
            for seed in 0..seeds {
                v.push(swarm("failures", t, None, seed, rate, Information::Gossip));
            }
        }
        // The planner with replanning, on the tests it plans in a few
        // seconds (each failure costs a search; tests 5 to 7 take tens of
        // seconds a search, which would make the experiments take hours).
        for t in &TESTS[..4] {
            for seed in 0..seeds {
                v.push(run("failures", t, None, seed, Algorithm::Centralized, rate, None));
            }
        }
    }
    v
}
