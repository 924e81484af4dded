//! The step rules with `clear` (docs/model.md (model v2)) against a brute-force
//! reference: a direct transcription of docs/model.md's "One time step" that
//! copies the lattice, checks every rule independently and collects all the
//! rules broken. The stepper must agree on legality, on the resulting
//! configuration, and name one of the rules the reference finds broken.

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeSet;
use trellis_core::connectivity::component_count;
use trellis_core::{
    Action, Bounds, Cell, Configuration, Dir, Event, Lattice, Pose, Robot, RobotAction, Rules, StepError, Stepper,
};

fn bounds() -> Bounds {
    Bounds::new(Cell::new(-4, -4, -3), Cell::new(4, 4, 3))
}

/// The reference: the next configuration, or every rule the step breaks.
fn reference(cfg: &Configuration, actions: &[RobotAction], events: &[Event]) -> Result<Configuration, BTreeSet<u8>> {
    let rs = cfg.robots();
    let n = rs.len();
    let idx = |id: u32| rs.iter().position(|r| r.id == id);
    let mut act = vec![Action::Wait; n];
    for a in actions {
        act[idx(a.robot).expect("known robot")] = a.action;
    }
    let mut failed: Vec<bool> = rs.iter().map(|r| r.failed).collect();
    let mut conn = vec![false; n];
    for e in events {
        match e {
            Event::RobotFailed { robot } => failed[idx(*robot).unwrap()] = true,
            Event::ConnectionFailed { robot } => conn[idx(*robot).unwrap()] = true,
            Event::Replan { .. } => {}
        }
    }
    let l = &cfg.lattice;
    let mut broken = BTreeSet::new();
    let mut end_pose: Vec<Pose> = rs.iter().map(|r| r.pose).collect();
    let mut end_carry: Vec<bool> = rs.iter().map(|r| r.carrying).collect();
    let mut cleared = vec![false; n];
    let (mut removed, mut added) = (Vec::new(), Vec::new());
    let (mut req_detach, mut req_attach, mut req_clear, mut takes_failed) = (vec![], vec![], vec![], vec![]);
    for i in 0..n {
        let r = rs[i];
        let (f, nrm) = (r.pose.foot, r.pose.normal);
        let a = act[i];
        if a == Action::Wait {
            continue;
        }
        if failed[i] {
            broken.insert(11);
            continue;
        }
        let adjacent = |j: usize| rs[j].body().is_adjacent(r.body());
        let ok = match a {
            Action::Wait => true,
            Action::Move(d) => {
                let ok = d.is_perpendicular(nrm);
                if ok {
                    end_pose[i] = r.pose.moved(d, l).0;
                    if !bounds().contains(end_pose[i].body()) {
                        broken.insert(9);
                    }
                }
                ok
            }
            Action::Detach(d) => {
                let c = f.step(d);
                let ok = d.is_perpendicular(nrm) && !r.carrying && l.contains(c) && !l.contains(c.step(nrm));
                if ok {
                    req_detach.push(c);
                    if !conn[i] {
                        removed.push(c);
                        end_carry[i] = true;
                    }
                }
                ok
            }
            Action::Attach(d) => {
                let c = f.step(d);
                let ok = d.is_perpendicular(nrm) && r.carrying && !l.contains(c) && !l.contains(c.step(nrm));
                if ok {
                    if !bounds().contains(c) {
                        broken.insert(9);
                    }
                    req_attach.push(c);
                    if !conn[i] {
                        added.push(c);
                        end_carry[i] = false;
                    }
                }
                ok
            }
            Action::Give(to) => idx(to).is_some_and(|j| {
                let ok = j != i && r.carrying && !rs[j].carrying && adjacent(j) && act[j] == Action::Take(r.id);
                if ok {
                    end_carry[i] = false;
                }
                ok
            }),
            Action::Take(from) => idx(from).is_some_and(|j| {
                let ok = j != i
                    && !r.carrying
                    && rs[j].carrying
                    && adjacent(j)
                    && (act[j] == Action::Give(r.id) || failed[j]);
                if ok {
                    end_carry[i] = true;
                    if failed[j] {
                        end_carry[j] = false;
                        takes_failed.push(j);
                    }
                }
                ok
            }),
            Action::Clear(who) => idx(who).is_some_and(|j| {
                let ok = j != i && !r.carrying && failed[j] && !rs[j].carrying && adjacent(j);
                if ok {
                    req_clear.push(j);
                    if !conn[i] {
                        cleared[j] = true;
                    }
                }
                ok
            }),
        };
        if !ok {
            broken.insert(1);
        }
    }
    if !broken.is_empty() {
        // Rules past the preconditions are only meaningful on well-formed requests.
        return Err(broken);
    }
    let stays = |i: usize| !cleared[i];
    // Rule 2.
    for i in (0..n).filter(|&i| stays(i)) {
        for j in (0..n).filter(|&j| j > i && stays(j)) {
            if end_pose[i].body() == end_pose[j].body() {
                broken.insert(2);
            }
            // Rule 3.
            let (si, sj) = (rs[i].body(), rs[j].body());
            if end_pose[i].body() == sj && end_pose[j].body() == si {
                broken.insert(3);
            }
        }
    }
    // Rule 4.
    let distinct = |v: &Vec<Cell>| v.iter().collect::<BTreeSet<_>>().len() == v.len();
    if !distinct(&req_detach)
        || !distinct(&req_attach)
        || req_clear.iter().collect::<BTreeSet<_>>().len() != req_clear.len()
        || takes_failed.iter().collect::<BTreeSet<_>>().len() != takes_failed.len()
    {
        broken.insert(4);
    }
    // Rules 5 and 6: S counts every robot, E only those that stay.
    let bodies: BTreeSet<Cell> =
        rs.iter().map(|r| r.body()).chain((0..n).filter(|&i| stays(i)).map(|i| end_pose[i].body())).collect();
    let feet: BTreeSet<Cell> =
        rs.iter().map(|r| r.pose.foot).chain((0..n).filter(|&i| stays(i)).map(|i| end_pose[i].foot)).collect();
    if added.iter().any(|c| bodies.contains(c)) {
        broken.insert(5);
    }
    if removed.iter().any(|c| feet.contains(c)) {
        broken.insert(6);
    }
    let mut e: Lattice = l.clone();
    for c in &removed {
        e.remove(*c);
    }
    for c in &added {
        e.insert(*c);
    }
    // Rule 7.
    if (0..n).filter(|&i| stays(i)).any(|i| !end_pose[i].is_valid_in(&e)) {
        broken.insert(7);
    }
    // Rule 8.
    if component_count(&e) > 1 {
        broken.insert(8);
    }
    if !broken.is_empty() {
        return Err(broken);
    }
    let robots: Vec<Robot> = (0..n)
        .filter(|&i| stays(i))
        .map(|i| Robot { id: rs[i].id, pose: end_pose[i], carrying: end_carry[i], failed: failed[i] })
        .collect();
    Ok(Configuration::new(e, robots))
}

fn random_configuration(rng: &mut ChaCha8Rng) -> Configuration {
    let inner = bounds().grown(-1);
    let mut l = Lattice::new(bounds());
    let mut cells = vec![Cell::new(0, 0, 0)];
    l.insert(cells[0]);
    let n = rng.gen_range(3..24);
    for _ in 0..2_000 {
        if l.len() >= n {
            break;
        }
        let c = cells[rng.gen_range(0..cells.len())].step(Dir::from_index(rng.gen_range(0..6)));
        if inner.contains(c) && l.insert(c) {
            cells.push(c);
        }
    }
    let mut faces: Vec<Pose> =
        l.iter().flat_map(|c| Dir::ALL.map(|d| Pose::new(c, d))).filter(|p| !l.contains(p.body())).collect();
    // Bodies close together, so that clears, takes and followings are common.
    faces.sort_by_key(|p| p.body().x.abs() + p.body().y.abs() + p.body().z.abs());
    faces.truncate(14);
    let mut robots: Vec<Robot> = Vec::new();
    let k = rng.gen_range(2..7);
    while robots.len() < k && !faces.is_empty() {
        let p = faces.swap_remove(rng.gen_range(0..faces.len()));
        if robots.iter().all(|r| r.body() != p.body()) {
            let mut r = Robot::new(robots.len() as u32 * 2, p, rng.gen_bool(0.3));
            r.failed = rng.gen_bool(0.4);
            robots.push(r);
        }
    }
    Configuration::new(l, robots)
}

fn random_step(rng: &mut ChaCha8Rng, cfg: &Configuration) -> (Vec<RobotAction>, Vec<Event>) {
    let rs = cfg.robots();
    // A partner: mostly a neighbour (failed ones first for clears), else anyone.
    let partner = |rng: &mut ChaCha8Rng, r: &Robot, failed_first: bool| {
        let near: Vec<&Robot> = rs
            .iter()
            .filter(|o| o.id != r.id && o.body().is_adjacent(r.body()) && (!failed_first || o.failed))
            .collect();
        if !near.is_empty() && rng.gen_bool(0.9) {
            near[rng.gen_range(0..near.len())].id
        } else {
            rs[rng.gen_range(0..rs.len())].id
        }
    };
    // Often only a few robots act, so that legal steps are common.
    let busy = rng.gen_range(0.2..1.0);
    let actions = rs
        .iter()
        .map(|r| {
            let d = r.pose.normal.tangents()[rng.gen_range(0..4)];
            if !rng.gen_bool(busy) {
                return RobotAction::new(r.id, Action::Wait);
            }
            let a = match rng.gen_range(0..14) {
                0..=3 => Action::Wait,
                5..=7 => Action::Move(d),
                8 => Action::Detach(d),
                9 => Action::Attach(d),
                10 => Action::Take(partner(rng, r, false)),
                11 => Action::Give(partner(rng, r, false)),
                _ => Action::Clear(partner(rng, r, true)),
            };
            // Mostly legal-looking: failed robots mostly wait.
            let a = if r.failed && rng.gen_bool(0.9) { Action::Wait } else { a };
            RobotAction::new(r.id, a)
        })
        .collect();
    let pick = |rng: &mut ChaCha8Rng| rs[rng.gen_range(0..rs.len())].id;
    let mut events = Vec::new();
    if rng.gen_bool(0.15) {
        events.push(Event::RobotFailed { robot: pick(rng) });
    }
    if rng.gen_bool(0.15) {
        events.push(Event::ConnectionFailed { robot: pick(rng) });
    }
    (actions, events)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(6_000))]

    #[test]
    fn the_stepper_agrees_with_the_reference_on_steps_with_clears(seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let cfg = random_configuration(&mut rng);
        let (actions, events) = random_step(&mut rng, &cfg);
        let mut got = cfg.clone();
        let ours = Stepper::new().apply(&mut got, &Rules::default(), &actions, &events);
        match (reference(&cfg, &actions, &events), ours) {
            (Ok(want), Ok(_)) => prop_assert_eq!(got, want),
            (Err(rules), Err(StepError::Rule { rule, .. })) => {
                prop_assert!(rules.contains(&rule), "stepper says rule {rule}, reference {rules:?}");
                prop_assert_eq!(&got, &cfg, "a rejected step changes nothing");
            }
            (want, ours) => prop_assert!(false, "reference {want:?}, stepper {ours:?} on {actions:?} {events:?}"),
        }
    }
}

/// A 2 x 1 x 1 floor with robots 0 and 1 side by side on top, robot 1
/// failed; and the voxel under robot 1.
fn pair(carrying: bool) -> Configuration {
    let mut l = Lattice::new(bounds());
    for x in 0..3 {
        l.insert(Cell::new(x, 0, 0));
    }
    let mut dead = Robot::new(1, Pose::new(Cell::new(1, 0, 0), Dir::PosZ), carrying);
    dead.failed = true;
    Configuration::new(l, vec![Robot::new(0, Pose::new(Cell::new(0, 0, 0), Dir::PosZ), false), dead])
}

fn apply(cfg: &Configuration, actions: &[RobotAction], events: &[Event]) -> Result<Configuration, StepError> {
    let mut c = cfg.clone();
    Stepper::new().apply(&mut c, &Rules::default(), actions, events).map(|_| c)
}

#[test]
fn a_clear_removes_the_failed_robot_for_good() {
    let cfg = pair(false);
    let next = apply(&cfg, &[RobotAction::new(0, Action::Clear(1))], &[]).unwrap();
    assert_eq!(next.robots().iter().map(|r| r.id).collect::<Vec<_>>(), vec![0]);
    assert!(next.robot(1).is_none());
    // The summary counts it.
    let mut c = cfg.clone();
    let stats = Stepper::new().apply(&mut c, &Rules::default(), &[RobotAction::new(0, Action::Clear(1))], &[]).unwrap();
    assert_eq!(stats.cleared, 1);
}

#[test]
fn a_neighbour_may_follow_into_the_cell_of_a_robot_cleared_in_the_same_step() {
    // Robot 2 stands on the third voxel and moves -x into robot 1's cell
    // while robot 0 clears robot 1.
    let mut cfg = pair(false);
    let mut robots = cfg.robots().to_vec();
    robots.push(Robot::new(2, Pose::new(Cell::new(2, 0, 0), Dir::PosZ), false));
    cfg = Configuration::new(cfg.lattice.clone(), robots);
    let steps = [RobotAction::new(0, Action::Clear(1)), RobotAction::new(2, Action::Move(Dir::NegX))];
    let next = apply(&cfg, &steps, &[]).unwrap();
    assert_eq!(next.robot(2).unwrap().body(), Cell::new(1, 0, 1));
    // Without the clear, the same move breaks rule 2.
    let err = apply(&cfg, &steps[1..], &[]).unwrap_err();
    assert_eq!(err.rule(), Some(2), "{err}");
}

#[test]
fn illegal_clears_name_their_rule_and_robots() {
    let cfg = pair(false);
    // A live robot cannot be cleared (rule 1).
    let mut live = cfg.clone();
    live.robots_mut()[1].failed = false;
    let err = apply(&live, &[RobotAction::new(0, Action::Clear(1))], &[]).unwrap_err();
    assert!(matches!(&err, StepError::Rule { rule: 1, robots, .. } if robots == &vec![0, 1]), "{err}");
    assert!(err.to_string().contains("robot 1 has not failed"), "{err}");
    // One that carries a voxel must give it up first (rule 1).
    let err = apply(&pair(true), &[RobotAction::new(0, Action::Clear(1))], &[]).unwrap_err();
    assert!(err.to_string().contains("still carries a voxel"), "{err}");
    // A carrying robot cannot clear (rule 1).
    let mut full = cfg.clone();
    full.robots_mut()[0].carrying = true;
    let err = apply(&full, &[RobotAction::new(0, Action::Clear(1))], &[]).unwrap_err();
    assert_eq!(err.rule(), Some(1), "{err}");
    // A failed robot cannot clear (rule 11).
    let err = apply(&cfg, &[RobotAction::new(1, Action::Clear(0))], &[]).unwrap_err();
    assert_eq!(err.rule(), Some(11), "{err}");
    // Not adjacent (rule 1).
    let mut far = cfg.clone();
    far.robots_mut()[0].pose = Pose::new(Cell::new(0, 0, 0), Dir::NegX);
    let err = apply(&far, &[RobotAction::new(0, Action::Clear(1))], &[]).unwrap_err();
    assert!(err.to_string().contains("not adjacent"), "{err}");
}

#[test]
fn two_clears_of_one_robot_break_rule_four() {
    let mut cfg = pair(false);
    let mut robots = cfg.robots().to_vec();
    robots.push(Robot::new(2, Pose::new(Cell::new(2, 0, 0), Dir::PosZ), false));
    cfg = Configuration::new(cfg.lattice.clone(), robots);
    let err =
        apply(&cfg, &[RobotAction::new(0, Action::Clear(1)), RobotAction::new(2, Action::Clear(1))], &[]).unwrap_err();
    assert!(matches!(&err, StepError::Rule { rule: 4, robots, .. } if robots == &vec![0, 2]), "{err}");
    // The server's arbitration keeps the lower id's clear.
    let mut c = cfg.clone();
    let arb = Stepper::new()
        .arbitrate(
            &mut c,
            &Rules::default(),
            &[RobotAction::new(0, Action::Clear(1)), RobotAction::new(2, Action::Clear(1))],
            &[],
        )
        .unwrap();
    assert_eq!(arb.accepted, vec![RobotAction::new(0, Action::Clear(1))]);
    assert_eq!(arb.rejected.len(), 1);
    assert_eq!((arb.rejected[0].robot, arb.rejected[0].rule), (2, 4));
}

#[test]
fn a_clear_and_a_detach_of_the_cleared_robots_foot_break_rule_six() {
    // Robot 0 on [0,0,0] +z clears robot 1 (on [1,0,0]); robot 2 on [2,0,0]
    // facing +z detaches -x, the voxel [1,0,0] that is robot 1's foot in S.
    let mut cfg = pair(false);
    let mut robots = cfg.robots().to_vec();
    robots.push(Robot::new(2, Pose::new(Cell::new(2, 0, 0), Dir::PosZ), false));
    cfg.lattice.insert(Cell::new(3, 0, 0));
    cfg = Configuration::new(cfg.lattice.clone(), robots);
    let steps = [RobotAction::new(0, Action::Clear(1)), RobotAction::new(2, Action::Detach(Dir::NegX))];
    let err = apply(&cfg, &steps, &[]).unwrap_err();
    assert_eq!(err.rule(), Some(6), "{err}");
}

#[test]
fn a_clear_hit_by_a_connection_failure_has_no_effect() {
    let cfg = pair(false);
    let mut c = cfg.clone();
    let stats = Stepper::new()
        .apply(
            &mut c,
            &Rules::default(),
            &[RobotAction::new(0, Action::Clear(1))],
            &[Event::ConnectionFailed { robot: 0 }],
        )
        .unwrap();
    assert_eq!((stats.cleared, stats.failed_actions), (0, 1));
    assert_eq!(c, cfg);
}

#[test]
fn a_failed_robots_voxel_is_taken_before_it_is_cleared() {
    let cfg = pair(true);
    let taken = apply(&cfg, &[RobotAction::new(0, Action::Take(1))], &[]).unwrap();
    assert!(taken.robot(0).unwrap().carrying && !taken.robot(1).unwrap().carrying);
    // Carrying now, robot 0 cannot clear; it places the voxel, then clears.
    let err = apply(&taken, &[RobotAction::new(0, Action::Clear(1))], &[]).unwrap_err();
    assert!(err.to_string().contains("carrying"), "{err}");
    let placed = apply(&taken, &[RobotAction::new(0, Action::Attach(Dir::NegX))], &[]).unwrap();
    let next = apply(&placed, &[RobotAction::new(0, Action::Clear(1))], &[]).unwrap();
    assert_eq!(next.robots().len(), 1);
    assert_eq!(next.voxel_total(), cfg.voxel_total(), "no voxel is lost");
}

#[test]
fn the_random_steps_exercise_clears_and_every_kind_of_outcome() {
    // Guards the property above against a generator that only ever makes
    // illegal steps, or legal ones without a clear.
    let (mut legal_clears, mut followed, mut rules) = (0, 0, BTreeSet::new());
    for seed in 0..6_000u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let cfg = random_configuration(&mut rng);
        let (actions, events) = random_step(&mut rng, &cfg);
        match reference(&cfg, &actions, &events) {
            Ok(next) if next.robots().len() < cfg.robots().len() => {
                legal_clears += 1;
                let gone: Vec<Cell> =
                    cfg.robots().iter().filter(|r| next.robot(r.id).is_none()).map(|r| r.body()).collect();
                followed += usize::from(next.robots().iter().any(|r| gone.contains(&r.body())));
            }
            Ok(_) => {}
            Err(b) => rules.extend(b),
        }
    }
    assert!(legal_clears >= 30, "{legal_clears} legal steps with a clear");
    assert!(followed >= 1, "no step followed into a cleared cell");
    for r in [1, 2, 5, 6, 7, 8, 11] {
        assert!(rules.contains(&r), "rule {r} never broken: {rules:?}");
    }
}

/// A trace of the pair above, as text: the header (at `version`), a take,
/// an attach, a clear and the summary line (without `cleared`, as version
/// 1 wrote it, when `v1_summary`).
fn trace_text(version: u32, with_clear: bool, v1_summary: bool) -> String {
    use trellis_core::{Header, Scenario};
    let src = r#"
        name = "pair"
        bounds = { min = [-4, -4, -3], max = [4, 4, 3] }
        [initial]
        box = { min = [0, 0, 0], max = [2, 0, 0] }
        [target]
        box = { min = [-1, 0, 0], max = [2, 0, 0] }
        [[robots]]
        id = 0
        foot = [0, 0, 0]
        normal = "+z"
        [[robots]]
        id = 1
        foot = [1, 0, 0]
        normal = "+z"
        carrying = true
    "#;
    let s = Scenario::from_toml(src, "pair").unwrap();
    let mut h = Header::new(s.to_file(), "hand", serde_json::json!({}), 0);
    h.version = version;
    let mut out = serde_json::to_string(&h).unwrap() + "\n";
    out += r#"{"t":1,"actions":[{"robot":0,"op":"take","from":1}],"events":[{"kind":"robot_failed","robot":1}]}"#;
    out += "\n";
    out += r#"{"t":2,"actions":[{"robot":0,"op":"attach","dir":"-x"}]}"#;
    out += "\n";
    let cleared = if with_clear {
        out += r#"{"t":3,"actions":[{"robot":0,"op":"clear","target":1}]}"#;
        out += "\n";
        1
    } else {
        0
    };
    out += &if v1_summary {
        r#"{"summary":{"complete":true,"makespan":2,"distance":0,"detaches":0,"attaches":1,"handoffs":1,"waits":0,"failed_actions":0}}"#.to_string()
    } else {
        format!(
            r#"{{"summary":{{"complete":true,"makespan":2,"distance":0,"detaches":0,"attaches":1,"handoffs":1,"cleared":{cleared},"waits":0,"failed_actions":0}}}}"#
        )
    };
    out + "\n"
}

#[test]
fn version_one_traces_still_validate_and_a_clear_needs_version_two() {
    use trellis_core::trace::TraceReader;
    use trellis_core::validate::validate;
    let check = |text: String| validate(TraceReader::new(text.as_bytes(), "mem").unwrap());
    // Version 1, its summary without `cleared`: valid, cleared read as 0.
    let v = check(trace_text(1, false, true)).unwrap();
    assert!(v.mismatches().is_empty(), "{:?}", v.mismatches());
    assert_eq!(v.recomputed.cleared, 0);
    // Version 2 with a clear: valid, and the clear is counted.
    let v = check(trace_text(2, true, false)).unwrap();
    assert!(v.mismatches().is_empty(), "{:?}", v.mismatches());
    assert_eq!(v.recomputed.cleared, 1);
    assert!(v.last.robot(1).is_none());
    // A clear in a version 1 trace is refused, naming the step and the robot.
    let err = check(trace_text(1, true, true)).unwrap_err().to_string();
    assert!(err.contains("t=3: robot 0 clears") && err.contains("version 2"), "{err}");
    // Version 3 is not read.
    let err = TraceReader::new(trace_text(3, false, false).as_bytes(), "mem").err().unwrap().to_string();
    assert!(err.contains("version 3 is not supported"), "{err}");
}
