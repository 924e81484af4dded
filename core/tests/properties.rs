//! Property tests: random legal steps on random connected lattices keep every
//! invariant; the incremental connectivity check agrees with a full flood;
//! traces round-trip.

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use trellis_core::connectivity::{component_count, connected_after_change, is_connected};
use trellis_core::trace::{Record, TraceReader, TraceWriter};
use trellis_core::{
    Action, Bounds, Cell, Configuration, Dir, Event, Header, Lattice, Pose, Robot, RobotAction, Rules, Scenario,
    StepRecord, Stepper, Summary,
};

fn bounds() -> Bounds {
    Bounds::new(Cell::new(-6, -6, -4), Cell::new(6, 6, 4))
}

/// A connected lattice grown at random from the origin.
fn random_lattice(rng: &mut ChaCha8Rng, n: usize, flat: bool) -> Lattice {
    let b = bounds().grown(-2);
    let mut l = Lattice::new(bounds());
    let mut cells = vec![Cell::new(0, 0, 0)];
    l.insert(cells[0]);
    let mut guard = 0;
    while l.len() < n && guard < 10_000 {
        guard += 1;
        let from = cells[rng.gen_range(0..cells.len())];
        let d = Dir::from_index(rng.gen_range(0..if flat { 4 } else { 6 }));
        let c = from.step(d);
        if b.contains(c) && l.insert(c) {
            cells.push(c);
        }
    }
    l
}

fn random_robots(rng: &mut ChaCha8Rng, l: &Lattice, k: usize) -> Vec<Robot> {
    let mut faces: Vec<Pose> = l
        .iter()
        .flat_map(|c| Dir::ALL.map(|n| Pose::new(c, n)))
        .filter(|p| !l.contains(p.body()) && bounds().contains(p.body()))
        .collect();
    let mut robots: Vec<Robot> = Vec::new();
    while robots.len() < k && !faces.is_empty() {
        let p = faces.swap_remove(rng.gen_range(0..faces.len()));
        if robots.iter().all(|r| r.body() != p.body()) {
            robots.push(Robot::new(robots.len() as u32, p, rng.gen_bool(0.3)));
        }
    }
    robots
}

fn random_request(rng: &mut ChaCha8Rng, cfg: &Configuration) -> Vec<RobotAction> {
    let robots = cfg.robots();
    let mut acts: Vec<Action> = robots
        .iter()
        .map(|r| {
            let t = r.pose.normal.tangents()[rng.gen_range(0..4)];
            match rng.gen_range(0..10) {
                0 => Action::Wait,
                1..=5 => Action::Move(t),
                6 | 7 => Action::Detach(t),
                _ => Action::Attach(t),
            }
        })
        .collect();
    // Pair up some handoffs between neighbours.
    for i in 0..robots.len() {
        for j in 0..robots.len() {
            if robots[i].carrying
                && !robots[j].carrying
                && robots[i].body().is_adjacent(robots[j].body())
                && rng.gen_bool(0.5)
            {
                acts[i] = Action::Give(robots[j].id);
                acts[j] = Action::Take(robots[i].id);
            }
        }
    }
    robots.iter().zip(acts).map(|(r, a)| RobotAction::new(r.id, a)).collect()
}

fn check_invariants(cfg: &Configuration, total: usize) -> Result<(), TestCaseError> {
    for r in cfg.robots() {
        prop_assert!(r.pose.is_valid_in(&cfg.lattice), "robot {} pose {:?} invalid", r.id, r.pose);
        prop_assert!(bounds().contains(r.body()));
    }
    let mut bodies: Vec<Cell> = cfg.robots().iter().map(|r| r.body()).collect();
    bodies.sort();
    bodies.dedup();
    prop_assert_eq!(bodies.len(), cfg.robots().len(), "body cells distinct");
    prop_assert!(is_connected(&cfg.lattice), "lattice connected");
    prop_assert_eq!(cfg.voxel_total(), total, "voxels conserved");
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn random_legal_steps_keep_every_invariant(seed in any::<u64>(), n in 3usize..50, k in 1usize..7, flat in any::<bool>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let l = random_lattice(&mut rng, n, flat);
        let robots = random_robots(&mut rng, &l, k);
        let mut cfg = Configuration::new(l, robots);
        let total = cfg.voxel_total();
        let rules = Rules::default();
        let mut stepper = Stepper::new();
        let mut changed = 0;
        for _ in 0..40 {
            let before = cfg.clone();
            let req = random_request(&mut rng, &cfg);
            let mut events = Vec::new();
            if rng.gen_bool(0.1) {
                events.push(Event::ConnectionFailed { robot: rng.gen_range(0..cfg.robots().len() as u32) });
            }
            let arb = stepper.arbitrate(&mut cfg, &rules, &req, &events).unwrap();
            check_invariants(&cfg, total)?;
            // The arbitrated step is itself legal, and gives the same result.
            let mut again = before.clone();
            stepper.apply(&mut again, &rules, &arb.accepted, &events).unwrap();
            prop_assert_eq!(&again, &cfg);
            if cfg != before { changed += 1; }
        }
        // Not a vacuous run: something happened in most runs (asserted loosely).
        prop_assume!(changed > 0);
    }

    #[test]
    fn incremental_connectivity_agrees_with_a_full_flood(seed in any::<u64>(), n in 2usize..80, k in 1usize..4, a in 0usize..3) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let flat = rng.gen_bool(0.5);
        let s = random_lattice(&mut rng, n, flat);
        let cells: Vec<Cell> = s.iter().collect();
        let mut e = s.clone();
        let mut removed = Vec::new();
        for _ in 0..k.min(cells.len() - 1) {
            let c = cells[rng.gen_range(0..cells.len())];
            if e.remove(c) { removed.push(c); }
        }
        let mut added = Vec::new();
        for _ in 0..a {
            let c = cells[rng.gen_range(0..cells.len())].step(Dir::from_index(rng.gen_range(0..6)));
            if !s.contains(c) && bounds().contains(c) && e.insert(c) { added.push(c); }
        }
        prop_assert_eq!(connected_after_change(&e, &removed, &added), component_count(&e) <= 1);
    }

    #[test]
    fn traces_round_trip(seed in any::<u64>(), steps in 0usize..30) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let src = r#"
            name = "tiny"
            [initial]
            box = { min = [0, 0, 0], max = [3, 0, 0] }
            [target]
            box = { min = [2, 0, 0], max = [5, 0, 0] }
            [[robots]]
            id = 0
            foot = [0, 0, 0]
            normal = "+z"
        "#;
        let s = Scenario::from_toml(src, "tiny").unwrap();
        let header = Header::new(s.to_file(), "hand", serde_json::json!({"k": seed % 7}), seed);
        let mut records = Vec::new();
        for t in 1..=steps as u64 {
            let mut actions = Vec::new();
            for r in 0..rng.gen_range(0..4u32) {
                let d = Dir::from_index(rng.gen_range(0..6));
                let a = match rng.gen_range(0..6) {
                    0 => Action::Move(d), 1 => Action::Detach(d), 2 => Action::Attach(d),
                    3 => Action::Give(rng.gen_range(0..9)), 4 => Action::Take(rng.gen_range(0..9)), _ => Action::Wait,
                };
                actions.push(RobotAction::new(r, a));
            }
            let events = if rng.gen_bool(0.2) { vec![Event::RobotFailed { robot: 1 }, Event::ConnectionFailed { robot: 2 }] } else { vec![] };
            records.push(StepRecord { t, actions, events });
        }
        let summary = Summary { complete: rng.gen(), makespan: rng.gen_range(0..100), distance: rng.gen_range(0..1000), wall_ms: 12, ..Default::default() };
        let mut w = TraceWriter::new(Vec::new(), &header).unwrap();
        for r in &records { w.step(r).unwrap(); }
        let bytes = w.finish(&summary).unwrap();
        let mut reader = TraceReader::new(&bytes[..], "mem").unwrap();
        prop_assert_eq!(reader.header(), &header);
        let mut back = Vec::new();
        let mut got_summary = None;
        while let Some(rec) = reader.next_record().unwrap() {
            match rec { Record::Step(s) => back.push(s), Record::Summary(s) => got_summary = Some(s) }
        }
        prop_assert_eq!(back, records);
        prop_assert_eq!(got_summary, Some(summary));
    }
}
