//! Robots that lie in their digests (their moves honest): the swarm
//! completes, catches them, and suspects no honest robot.

use std::path::Path;
use trellis_compiler::{compile, Ordering};
use trellis_core::Liar;
use trellis_core::Scenario;
use trellis_lattice_server::SimParams;
use trellis_simulator::simulate;

fn bundled(name: &str) -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios").join(name)).unwrap()
}

/// Runs `name` with `liars` (as `--liars` takes them) and checks the
/// outcome: complete, every liar a suspect, no honest robot one.
fn caught(name: &str, liars: &str) {
    let s = bundled(name);
    let map = compile(&s, Ordering::Auto);
    let liars: Vec<Liar> = liars.split(',').map(|l| l.parse().unwrap()).collect();
    let p = SimParams { liars: liars.clone(), ..Default::default() };
    let out = simulate(&s, &map, &p, &mut |_| {});
    let what = format!("{name} with liars {liars:?}");
    assert!(out.summary.complete, "{what}: {:?}", out.stopped);
    let mut expected: Vec<u32> = liars.iter().map(|l| l.robot).collect();
    expected.sort_unstable();
    assert_eq!(out.suspicion.suspects(), expected, "{what}: {:?}", out.suspicion);
}

#[test]
fn one_liar_in_each_mode_is_caught_and_the_run_completes() {
    for mode in ["done", "phantom", "neighbours", "all"] {
        caught("test4-translation-4robots-3dof.toml", &format!("1:{mode}"));
    }
}

#[test]
fn two_liars_are_caught_and_the_run_completes() {
    caught("test5-sand-timer-4robots-3dof.toml", "1:done,2:neighbours");
    caught("slab-shift-60robots.toml", "1:all,2:all");
}
