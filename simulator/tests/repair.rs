//! The robots' own fields repaired from their last ones give the runs that
//! fields searched afresh give, step for step: in every information mode,
//! with failures and with a kill. Held over the runs themselves, so any
//! field that differed and changed a decision shows.

use std::path::Path;
use trellis_compiler::{compile, Ordering};
use trellis_core::{FailureRates, Information, Scenario};
use trellis_lattice_server::SimParams;
use trellis_simulator::simulate;

fn bundled(name: &str) -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios").join(name)).unwrap()
}

#[test]
fn repaired_fields_give_the_same_runs_as_searched_ones() {
    let mut repaired = 0;
    for name in ["b-rectangle-translation.toml", "test5-sand-timer-4robots-3dof.toml", "test7-cube-5robots.toml"] {
        let s = bundled(name);
        let map = compile(&s, Ordering::Auto);
        let runs = [
            SimParams { seed: 0, information: Information::Gossip, ..Default::default() },
            SimParams { seed: 1, information: Information::Local, ..Default::default() },
            SimParams { seed: 3, failures: FailureRates { robot: 0.01, connection: 0.02 }, ..Default::default() },
            SimParams { seed: 1, kills: vec![(0, 5)], ..Default::default() },
        ];
        for p in runs {
            let searched = simulate(&s, &map, &p, &mut |_| {});
            let p = SimParams { repair_fields: true, ..p };
            let fixed = simulate(&s, &map, &p, &mut |_| {});
            assert_eq!(searched.records, fixed.records, "{name}, seed {}, {}", p.seed, p.information);
            assert_eq!(searched.summary, fixed.summary);
            assert_eq!(searched.gossip.fields.repaired, 0);
            let (a, b) = (searched.gossip.fields, fixed.gossip.fields);
            assert_eq!((a.searches, a.faces), (b.searches, b.faces), "the same fields, the same faces counted");
            repaired += b.repaired;
        }
    }
    assert!(repaired > 100, "the runs repair fields: {repaired}");
}
