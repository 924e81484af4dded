//! What a robot infers from the ways' rules (`WorkList::implied_by`): only
//! work done before, and transitively.

use trellis_compiler::{compile, Ordering};
use trellis_core::{Cell, Scenario};
use trellis_robot_agent::belief::Belief;
use trellis_robot_agent::WorkList;
use trellis_wire::gossip::Digest;

fn cube() -> (Scenario, trellis_compiler::GradientMap) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let s = Scenario::load(&root.join("scenarios/test7-cube-5robots.toml")).expect("test7");
    let map = compile(&s, Ordering::Auto);
    assert!(map.ways, "the cube's map has the dry run's ways");
    (s, map)
}

#[test]
fn work_implied_by_work_of_its_kind_comes_earlier_in_the_order() {
    let (_, map) = cube();
    let work = WorkList::new(&map);
    let mut pairs = 0;
    for removal in [false, true] {
        for &(rank, by) in work.items(removal) {
            for &x in work.implied_by(by) {
                let (kind, _) = work.place(x).expect("implied work is work");
                if kind == removal {
                    let xr = if removal { map.remove_rank(x) } else { map.add_rank(x) };
                    assert!(xr < rank, "{x} (rank {xr}) is implied by {by} (rank {rank}), done after it");
                    pairs += 1;
                }
            }
        }
    }
    assert!(pairs > 100, "the cube has many implications ({pairs})");
}

#[test]
fn news_of_one_cell_marks_the_work_it_implies_done_transitively() {
    let (_, map) = cube();
    let work = WorkList::new(&map);
    // The cell to fill whose news implies the most, through chains.
    let closure = |c: Cell| {
        let mut all = vec![c];
        let mut k = 0;
        while k < all.len() {
            for &x in work.implied_by(all[k]) {
                if !all.contains(&x) {
                    all.push(x);
                }
            }
            k += 1;
        }
        all
    };
    let expect = work.items(false).iter().map(|&(_, c)| closure(c)).max_by_key(Vec::len).expect("cells to fill");
    let last = expect[0];
    assert!(expect.len() > 2, "a chain of more than one step");
    let mut belief = Belief::new(0, &map, &work);
    let claim = trellis_wire::gossip::Claim { cell: last, origin: 1 };
    assert!(belief.absorb(&Digest { done: vec![claim], ..Default::default() }, 1, &work, 1), "news");
    let l = belief.lattice();
    for x in expect {
        let (removal, _) = work.place(x).expect("work");
        assert_eq!(l.contains(x), !removal, "{x} believed done");
    }
}
