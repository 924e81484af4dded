//! Beliefs and gossip: news travels only robot to robot, and a digest
//! stays within its caps whatever a robot has learned.

use rustc_hash::FxHashMap;
use trellis_compiler::{compile, GradientMap, Ordering};
use trellis_core::{Cell, Configuration, Scenario};
use trellis_robot_agent::{Mind, WorkList};
use trellis_wire::gossip::{Claim, Digest, MAX_DIGEST_BYTES, MAX_DONE, MAX_FAILED};
use trellis_wire::{View, ViewMsg};

/// A row x = 0..12 whose last voxel goes to x = -1; robots 0, 1 and 2 on
/// top of x = 2, 6 and 10: four cells apart, so with a communication range
/// of four each hears only the next, and only robot 2 sees x = 12.
fn row() -> (Scenario, GradientMap) {
    let src = "name = \"row\"\nbounds = { min = [-3, -3, -3], max = [15, 3, 3] }\n\
               [initial]\nbox = { min = [0, 0, 0], max = [12, 0, 0] }\n\
               [target]\nbox = { min = [-1, 0, 0], max = [11, 0, 0] }\n\
               [[robots]]\nid = 0\nfoot = [2, 0, 0]\nnormal = \"+z\"\n\
               [[robots]]\nid = 1\nfoot = [6, 0, 0]\nnormal = \"+z\"\n\
               [[robots]]\nid = 2\nfoot = [10, 0, 0]\nnormal = \"+z\"\n";
    let s = Scenario::from_toml(src, "row").expect("the row scenario");
    let map = compile(&s, Ordering::Safe);
    (s, map)
}

/// Robot `i`'s message of step `t` in `cfg`, hearing `hears`.
fn msg(cfg: &Configuration, i: usize, t: u64, hears: &[u32]) -> ViewMsg {
    let bodies: FxHashMap<Cell, usize> = cfg.robots().iter().enumerate().map(|(k, r)| (r.body(), k)).collect();
    ViewMsg { view: View::of(cfg, i, 2, t, &bodies), hears: hears.to_vec(), comm_radius: 4, oracle: None }
}

#[test]
fn a_robot_learns_of_work_done_out_of_its_sight_only_through_a_chain_of_neighbours() {
    let (s, map) = row();
    let work = WorkList::new(&map);
    let far = Cell::new(12, 0, 0);
    // The voxel at x = 12 has been lifted (by no one in this test).
    let mut cfg = s.configuration();
    cfg.lattice.remove(far);
    let hears: [&[u32]; 3] = [&[1], &[0, 2], &[1]];
    let mut minds: Vec<Mind> = (0..3).map(|id| Mind::new(id, 0, &map, &work)).collect();
    let mut knows = Vec::new();
    for t in 1..=4 {
        let msgs: Vec<ViewMsg> = (0..3).map(|i| msg(&cfg, i, t, hears[i])).collect();
        let said: Vec<Digest> = minds.iter_mut().zip(&msgs).map(|(m, v)| m.propose(v, &map, &work).1).collect();
        for (i, m) in minds.iter_mut().enumerate() {
            for &from in hears[i] {
                m.hear(&msgs[i], from, said[from as usize].clone(), &map, &work).expect("a digest within the caps");
            }
            // A robot out of range is not heard, whatever it says.
            let stranger = if i == 0 { 2 } else { 0 };
            if !hears[i].contains(&stranger) {
                m.hear(&msgs[i], stranger, said[stranger as usize].clone(), &map, &work).unwrap();
            }
        }
        knows.push(minds.iter().map(|m| !m.belief().lattice().contains(far)).collect::<Vec<bool>>());
    }
    // Step by step: robot 2 sees it at step 1 and says so; robot 1 takes it
    // in at step 2 and relays it; robot 0, which never sees x = 12, at step 3.
    assert_eq!(knows[0], [false, false, true]);
    assert_eq!(knows[1], [false, true, true]);
    assert_eq!(knows[2], [true, true, true]);
    assert_eq!(knows[3], [true, true, true]);
    // Without messages robot 0 never learns it.
    let mut alone = Mind::new(0, 0, &map, &work);
    for t in 1..=4 {
        let mut m = msg(&cfg, 0, t, &[]);
        m.comm_radius = 0;
        alone.propose(&m, &map, &work);
    }
    assert!(alone.belief().lattice().contains(far));
}

/// Claims that `cells` are done, as robot 1 saw them.
fn claims(cells: &[Cell]) -> Vec<Claim> {
    cells.iter().map(|&cell| Claim { cell, origin: 1 }).collect()
}

#[test]
fn a_flood_of_news_keeps_every_digest_within_its_caps() {
    // A 30 x 30 plate moved 15 along x: 450 voxels to go, news at once.
    let src = "name = \"plate\"\n[initial]\nbox = { min = [0, 0, 0], max = [29, 29, 0] }\n\
               [target]\nbox = { min = [15, 0, 0], max = [44, 29, 0] }\n\
               [[robots]]\nid = 0\nfoot = [20, 0, 0]\nnormal = \"-z\"\n\
               [[robots]]\nid = 1\nfoot = [29, 29, 0]\nnormal = \"-z\"\n";
    let s = Scenario::from_toml(src, "plate").expect("the plate");
    let map = compile(&s, Ordering::Safe);
    let work = WorkList::new(&map);
    let mut mind = Mind::new(0, 0, &map, &work);
    // True news: the voxels are gone (robot 0, on the intersection, sees
    // the nearest go; had it seen them still there, it would take robot 1
    // for a liar).
    let everything: Vec<Cell> = s.initial.iter().filter(|&c| map.is_disassembly(c)).collect();
    assert_eq!(everything.len(), 450);
    let mut cfg = s.configuration();
    for &c in &everything {
        cfg.lattice.remove(c);
    }
    let mut flood = ViewMsg { view: msg(&cfg, 0, 1, &[1]).view, hears: vec![1], comm_radius: 4, oracle: None };
    for (t, chunk) in everything.chunks(MAX_DONE).enumerate() {
        let d = Digest { done: claims(chunk), ..Default::default() };
        flood.view.t = t as u64 + 1;
        mind.hear(&flood, 1, d, &map, &work).expect("a full digest is within the caps");
    }
    let mut sent = 0;
    for t in 2..200 {
        flood.view.t = t;
        let (_, d) = mind.propose(&flood, &map, &work);
        assert!(d.done.len() <= MAX_DONE && d.failed.len() <= MAX_FAILED);
        let bytes = bincode::serde::encode_to_vec(&d, bincode::config::standard()).unwrap();
        assert!(bytes.len() <= MAX_DIGEST_BYTES, "{} bytes", bytes.len());
        // All of it is robot 1's word: the outbox keeps its quota of it.
        assert!(mind.belief().outbox_len() <= trellis_robot_agent::belief::OUTBOX_QUOTA);
        sent += d.done.len();
    }
    // Everything heard was taken in; what is relayed is bounded by the
    // outbox's quota of one originator.
    assert!(everything.iter().all(|&c| !mind.belief().lattice().contains(c)));
    assert!(sent > 0 && sent <= trellis_robot_agent::belief::OUTBOX_QUOTA, "{sent} relayed");
    // Over the cap, or naming a cell that is no work: refused, and its
    // sender caught lying.
    let over = Digest { done: claims(&everything[..MAX_DONE + 1]), ..Default::default() };
    assert!(mind.hear(&flood, 1, over, &map, &work).unwrap_err().contains("exceeds the caps"));
    let bogus = Digest { done: claims(&[Cell::new(0, 0, 5)]), ..Default::default() };
    assert!(mind.hear(&flood, 1, bogus, &map, &work).unwrap_err().contains("not work"));
    assert!(mind.belief().is_suspect(1));
}

#[test]
fn digests_keep_their_byte_bound_at_the_largest_coordinates_and_ids() {
    use trellis_core::{Dir, Pose};
    use trellis_robot_agent::belief::Belief;
    use trellis_wire::gossip::{FailedFact, Stranded};
    // A plate moved along x as far from the origin as a scenario may lie,
    // and robots whose ids take the most bytes: a claim takes 20 bytes, a
    // failed robot's fact 29, so full caps would take more than the bound.
    let (o, id) = (trellis_core::scenario::MAX_COORD - 40, u32::MAX - 20);
    let mut src = format!(
        "name = \"far\"\n[initial]\nbox = {{ min = [{o}, {o}, {o}], max = [{}, {}, {o}] }}\n\
         [target]\nbox = {{ min = [{}, {o}, {o}], max = [{}, {}, {o}] }}\n",
        o + 9,
        o + 9,
        o + 5,
        o + 14,
        o + 9
    );
    for k in 0..10 {
        src += &format!("[[robots]]\nid = {}\nfoot = [{}, {o}, {o}]\nnormal = \"-z\"\n", id + k, o + k as i32);
    }
    let s = Scenario::from_toml(&src, "far").expect("the far plate");
    let map = compile(&s, Ordering::Safe);
    let work = WorkList::new(&map);
    // Robot 1 tells robot 0 of 32 voxels gone (its own and robot 2's
    // sightings) and of 8 failed robots.
    let gone: Vec<Cell> = s.initial.iter().filter(|&c| map.is_disassembly(c)).take(MAX_DONE).collect();
    assert_eq!(gone.len(), MAX_DONE);
    let done = gone.iter().enumerate().map(|(k, &cell)| Claim { cell, origin: id + 1 + (k % 2) as u32 }).collect();
    let failed = (2..10)
        .map(|k| FailedFact {
            id: id + k,
            pose: Pose::new(Cell::new(o + k as i32, o, o), Dir::NegZ),
            state: Stranded::Holding,
            origin: id + 1,
        })
        .collect();
    let told = Digest { done, failed, accused: vec![] };
    let is_robot = |r| map.robot_ids.binary_search(&r).is_ok();
    let all = trellis_wire::msg::encoded_len(&told);
    assert!(all > MAX_DIGEST_BYTES, "{all} bytes: the test must outgrow the bound");
    assert!(told.check(|c| work.place(c).is_some(), is_robot, &map.bounds).unwrap_err().contains("exceeds the bound"));
    let mut b = Belief::new(id, &map, &work);
    let half = Digest { done: told.done[..MAX_DONE / 2].to_vec(), failed: told.failed.clone(), accused: vec![] };
    let rest = Digest { done: told.done[MAX_DONE / 2..].to_vec(), ..Default::default() };
    assert!(b.absorb(&half, id + 1, &work, 1) && b.absorb(&rest, id + 1, &work, 1));
    // Robot 0 relays it all within the bound: what does not fit waits.
    let (mut claims_sent, mut facts_sent, mut digests) = (0, 0, 0);
    while claims_sent + facts_sent < MAX_DONE + MAX_FAILED && digests < 4 {
        let d = b.digest(&work);
        let bytes = trellis_wire::msg::encoded_len(&d);
        assert!(bytes <= MAX_DIGEST_BYTES, "{bytes} > {MAX_DIGEST_BYTES}");
        d.check(|c| work.place(c).is_some(), is_robot, &map.bounds).expect("its own digest passes the check");
        claims_sent += d.done.len();
        facts_sent += d.failed.len();
        digests += 1;
    }
    assert_eq!((claims_sent, facts_sent, digests), (MAX_DONE, MAX_FAILED, 2), "all of it, in two digests");
}

#[test]
fn a_digest_naming_a_failed_robot_of_no_run_is_refused() {
    let (s, map) = row();
    let work = WorkList::new(&map);
    let cfg = s.configuration();
    let mut mind = Mind::new(0, 0, &map, &work);
    let m = msg(&cfg, 0, 1, &[1]);
    let fact = |id| trellis_wire::gossip::FailedFact {
        id,
        pose: cfg.robots()[2].pose,
        state: trellis_wire::gossip::Stranded::Empty,
        origin: 1,
    };
    let phantom = Digest { failed: vec![fact(99)], ..Default::default() };
    let e = mind.hear(&m, 1, phantom, &map, &work).unwrap_err();
    assert!(e.contains("failed robot 99 is no robot of this run"), "{e}");
    // A claim about a robot of the run passes the check (what it is worth
    // is the belief's to weigh).
    mind.hear(&m, 1, Digest { failed: vec![fact(2)], ..Default::default() }, &map, &work).unwrap();
}

#[test]
fn a_robot_that_sees_two_claims_of_one_originator_false_drops_its_word() {
    use trellis_robot_agent::belief::{Belief, SUSPECT_AFTER};
    let (s, map) = row();
    let work = WorkList::new(&map);
    // Robot 1 claims all the work done: x = 12 lifted and x = -1 filled.
    let all: Vec<Cell> = work.items(true).iter().chain(work.items(false)).map(|i| i.1).collect();
    let lie = Digest { done: claims(&all), ..Default::default() };
    let (tip, far) = (Cell::new(12, 0, 0), Cell::new(-1, 0, 0));
    // Robot 0 stands on x = 11, where it sees x = 12 (still there) but not x = -1.
    let mut cfg = s.configuration();
    cfg.robots_mut()[0].pose = trellis_core::Pose::new(Cell::new(11, 0, 0), trellis_core::Dir::PosZ);
    let bodies: FxHashMap<Cell, usize> = cfg.robots().iter().enumerate().map(|(k, r)| (r.body(), k)).collect();
    let seeing = View::of(&cfg, 0, 2, 2, &bodies);
    let mut b = Belief::new(0, &map, &work);
    for k in 1..=SUSPECT_AFTER {
        assert!(b.absorb(&lie, 1, &work, k as u64), "taken in while robot 1 is no suspect");
        assert!(!b.lattice().contains(tip) && b.lattice().contains(far));
        assert!(!b.is_suspect(1));
        b.sense(&seeing, &work);
        assert!(b.lattice().contains(tip), "sensing wins");
        assert_eq!(b.contradicted().get(&1), Some(&k));
    }
    // Caught: what robot 0 believed on robot 1's word alone is undone, and
    // nothing more of it is taken in.
    assert!(b.is_suspect(1));
    assert!(!b.lattice().contains(far), "the fill it never saw is undone too");
    assert!(!b.absorb(&lie, 1, &work, 9));
    assert!(b.lattice().contains(tip) && !b.lattice().contains(far));
    // The same claims relayed by robot 2 under robot 1's name are refused.
    assert!(!b.absorb(&lie, 2, &work, 10));
}

#[test]
fn one_accuser_makes_no_suspect_and_two_do() {
    use trellis_robot_agent::belief::Belief;
    let (_, map) = row();
    let work = WorkList::new(&map);
    let accuse = Digest { accused: vec![2], ..Default::default() };
    let mut b = Belief::new(0, &map, &work);
    b.absorb(&accuse, 1, &work, 1);
    b.absorb(&accuse, 1, &work, 2);
    assert!(!b.is_suspect(2), "one accuser, twice");
    // (The belief takes digests already checked; robot 3 stands for a
    // second neighbour.)
    b.absorb(&accuse, 3, &work, 3);
    assert!(b.is_suspect(2), "two accusers");
    // Its claims are no longer taken in, nor what others relay in its name.
    let claim = Digest { done: vec![Claim { cell: Cell::new(12, 0, 0), origin: 2 }], ..Default::default() };
    assert!(!b.absorb(&claim, 1, &work, 4));
}
