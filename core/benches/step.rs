//! Step application and connectivity micro benchmarks.
//!
//! - `apply/d-cube-5robots`: replaying recorded legal steps (random requests
//!   arbitrated once, up front) on d-cube-translation with 5 robots.
//! - `arbitrate/d-cube-5robots`: arbitrating random requests (most are legal
//!   moves, some conflict and are dropped).
//! - `connectivity/50^3`: the rule-8 check after detaching one surface voxel
//!   of a 50 x 50 x 50 cube, against a full flood of the same lattice.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use trellis_core::connectivity::{component_count, connected_after_change};
use trellis_core::{Action, Bounds, Cell, Configuration, Lattice, RobotAction, Scenario, Stepper};

fn random_request(rng: &mut ChaCha8Rng, cfg: &Configuration) -> Vec<RobotAction> {
    cfg.robots()
        .iter()
        .map(|r| {
            let t = r.pose.normal.tangents()[rng.gen_range(0..4)];
            let a = match rng.gen_range(0..8) {
                0..=4 => Action::Move(t),
                5 | 6 => Action::Detach(t),
                _ => Action::Attach(t),
            };
            RobotAction::new(r.id, a)
        })
        .collect()
}

fn bench_steps(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/d-cube-translation.toml");
    let s = Scenario::load(&path).expect("bundled scenario").with_random_robots(5, 1).expect("placement");
    let rules = s.rules();
    let start = s.configuration();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut stepper = Stepper::new();
    // Record 1000 legal steps.
    let mut cfg = start.clone();
    let mut legal = Vec::new();
    for _ in 0..1000 {
        let req = random_request(&mut rng, &cfg);
        let arb = stepper.arbitrate(&mut cfg, &rules, &req, &[]).expect("arbitration");
        legal.push(arb.accepted);
    }
    let mut g = c.benchmark_group("step");
    g.throughput(Throughput::Elements(legal.len() as u64));
    g.bench_function("apply/d-cube-5robots (1000 steps)", |b| {
        b.iter_batched(
            || start.clone(),
            |mut cfg| {
                for step in &legal {
                    stepper.apply(&mut cfg, &rules, step, &[]).expect("recorded steps are legal");
                }
                cfg
            },
            BatchSize::SmallInput,
        )
    });
    let requests: Vec<Vec<RobotAction>> = {
        let mut cfg = start.clone();
        (0..1000)
            .map(|_| {
                let r = random_request(&mut rng, &cfg);
                stepper.arbitrate(&mut cfg, &rules, &r, &[]).expect("arbitration");
                r
            })
            .collect()
    };
    g.bench_function("arbitrate/d-cube-5robots (1000 steps)", |b| {
        b.iter_batched(
            || start.clone(),
            |mut cfg| {
                for r in &requests {
                    stepper.arbitrate(&mut cfg, &rules, r, &[]).expect("arbitration");
                }
                cfg
            },
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

fn bench_connectivity(c: &mut Criterion) {
    let cube = Bounds::new(Cell::new(0, 0, 0), Cell::new(49, 49, 49));
    let mut l = Lattice::from_cells(cube.grown(1), cube.cells()).expect("in bounds");
    let surface = [Cell::new(0, 20, 30), Cell::new(49, 0, 0), Cell::new(25, 49, 25), Cell::new(10, 10, 0)];
    let mut g = c.benchmark_group("connectivity");
    g.throughput(Throughput::Elements(1));
    g.bench_function("after detach, 50^3 cube", |b| {
        let mut k = 0;
        b.iter(|| {
            let v = surface[k % surface.len()];
            k += 1;
            l.remove(v);
            let ok = connected_after_change(&l, &[v], &[]);
            l.insert(v);
            assert!(ok);
        })
    });
    g.sample_size(10);
    g.bench_function("full flood, 50^3 cube", |b| b.iter(|| assert_eq!(component_count(&l), 1)));
    g.finish();
}

criterion_group!(benches, bench_steps, bench_connectivity);
criterion_main!(benches);
