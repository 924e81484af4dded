//! The dry run's ways (`trellis_compiler::way`) as the swarm keeps them:
//! whatever the robots do, in whatever order and however many at once,
//! some work is always left that can be done, until none is left.

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use trellis_compiler::way::{blocks, holds_up};
use trellis_compiler::{compile, GradientMap, Ordering};
use trellis_core::{Cell, Dir, Lattice, Scenario};

/// One removal or filling a robot could make now: (the cell, its foot,
/// body and lifting cells).
type Act = (Cell, Cell, Cell, Cell);

/// Every removal (or filling) of `x` physically possible in `l`.
fn ways_now(s: &Scenario, l: &Lattice, x: Cell, removal: bool) -> Vec<Act> {
    let mut out = Vec::new();
    for toward in Dir::ALL {
        let foot = x.step(toward.opposite());
        if !l.contains(foot) || l.contains(x) != removal {
            continue;
        }
        for n in toward.tangents() {
            let (body, lift) = (foot.step(n), x.step(n));
            let in_plane = s.plane.is_none_or(|p| p.contains(n) && p.contains(toward));
            if in_plane && s.bounds.contains(body) && !l.contains(body) && !l.contains(lift) {
                out.push((x, foot, body, lift));
            }
        }
    }
    out
}

/// Runs robots that keep the two rules and otherwise act at random, up to
/// `batch` in one step (acts checked against the state before the step, as
/// the lattice-server does), and returns the work left when nothing more
/// could be done.
fn run(s: &Scenario, map: &GradientMap, seed: u64, batch: usize) -> usize {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut l = s.initial.clone();
    let d: Vec<Cell> = s.initial.iter().filter(|c| !s.target.contains(*c)).collect();
    let a: Vec<Cell> = s.target.iter().filter(|c| !s.initial.contains(*c)).collect();
    let mut carried = s.robots.iter().filter(|r| r.carrying).count();
    loop {
        let pending = |x: Cell| (map.is_disassembly(x) && l.contains(x)) || (map.is_assembly(x) && !l.contains(x));
        let left = d.iter().chain(&a).filter(|c| pending(**c)).count();
        if left == 0 {
            return 0;
        }
        let way = |x: Cell| map.way(x);
        let mut acts: Vec<(bool, Act)> = Vec::new();
        for &x in &d {
            if l.contains(x) && !holds_up(x, &pending, &way) {
                acts.extend(ways_now(s, &l, x, true).into_iter().map(|w| (true, w)));
            }
        }
        if carried > 0 {
            for &x in &a {
                if !l.contains(x) && !blocks(x, &pending, &way) {
                    acts.extend(ways_now(s, &l, x, false).into_iter().map(|w| (false, w)));
                }
            }
        }
        if acts.is_empty() {
            return left;
        }
        acts.shuffle(&mut rng);
        let k = rng.gen_range(1..=batch);
        let mut step: Vec<(bool, Act)> = Vec::new();
        let mut fills = 0;
        for (rem, w) in acts {
            // Two acts of one step never touch each other's cells.
            let cells = [w.0, w.1, w.2, w.3];
            let apart = step.iter().all(|(_, v)| [v.0, v.1, v.2, v.3].iter().all(|c| !cells.contains(c)));
            if step.len() < k && apart && (rem || fills < carried) {
                fills += !rem as usize;
                step.push((rem, w));
            }
        }
        for (rem, w) in step {
            if rem {
                l.remove(w.0);
                carried += 1;
            } else {
                l.insert(w.0);
                carried -= 1;
            }
        }
    }
}

#[test]
fn robots_that_keep_the_ways_open_always_finish_every_test_scenario() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).expect("the bundled scenarios") {
        let path = entry.expect("a directory entry").path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default().to_string();
        if !name.starts_with("test") {
            continue;
        }
        let s = Scenario::load(&path).expect("a bundled scenario loads");
        let map = compile(&s, Ordering::Auto);
        assert!(map.ways, "{name}: the order comes with its ways");
        for seed in 0..20 {
            for batch in [1, 4] {
                assert_eq!(run(&s, &map, seed, batch), 0, "{name}, seed {seed}, up to {batch} at once: stuck");
            }
        }
        checked += 1;
    }
    assert_eq!(checked, 7);
}
