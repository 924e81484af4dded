//! Reconfigurations that fall apart into one-robot parts.
//!
//! Where each robot's part of the work goes to a part of its own (test2:
//! each arm to an arm), the joint search finds long plans, while copies of
//! one part's plan run side by side are short
//! (docs/results/test2-mirrored.jsonl).
//!
//! So, where the work falls apart, this module plans the parts apart. The
//! condition: the voxels left to remove form as many connected groups as
//! there are robots, and so do the cells left to fill, with sizes that pair
//! up. Each robot then gets one group of each (nearest first), and its part
//! is planned alone, with the other groups left out of the lattice. The
//! parts never see one another, so nothing vouches for them together: the
//! plans run side by side are kept only when core's step rules accept
//! every joint step and the target is reached ([`side_by_side`]). A part
//! that is the image of another also tries that one's plans, carried over
//! ([`by_parts`]).

use crate::outcome::Plan;
use pathfinding::kuhn_munkres::kuhn_munkres_min;
use pathfinding::matrix::Matrix;
use trellis_core::bfs::Bfs;
use trellis_core::scenario::{RobotSpec, RobotsSpec};
use trellis_core::{Bounds, Cell, Configuration, Lattice, Scenario, ScenarioFile, Shape, Stepper};

/// At most this many choices of the parts' plans are run side by side.
const MAX_CHOICES: usize = 64;

/// Stands for "cannot pair" in the pairings (far above any distance).
const NO: i64 = 1 << 40;

/// One robot's part of `scenario` from `start`, for every live robot, when
/// the work falls apart into as many parts as robots (see the module);
/// `None` when it does not, or when a robot carries a voxel or has failed.
pub fn parts(scenario: &Scenario, start: &Configuration) -> Option<Vec<Scenario>> {
    let robots = start.robots();
    if robots.len() < 2 || robots.iter().any(|r| r.failed || r.carrying) {
        return None;
    }
    let l = &start.lattice;
    let remove: Vec<Cell> = l.iter().filter(|&c| !scenario.target.contains(c)).collect();
    let fill: Vec<Cell> = scenario.target.iter().filter(|&c| !l.contains(c)).collect();
    let (d, a) = (groups(&remove), groups(&fill));
    let k = robots.len();
    if d.len() != k || a.len() != k {
        return None;
    }
    let near =
        |x: &[Cell], y: &[Cell]| x.iter().flat_map(|&p| y.iter().map(move |&q| (p - q).manhattan() as i64)).min();
    // Robots to the groups to remove, nearest first overall; those to the
    // groups to fill of the same size.
    let (_, robot_d) =
        kuhn_munkres_min(&Matrix::from_fn(k, k, |(r, g)| near(&[robots[r].pose.foot], &d[g]).unwrap_or(NO)));
    let (cost, d_a) = kuhn_munkres_min(&Matrix::from_fn(k, k, |(g, h)| {
        if d[g].len() == a[h].len() {
            near(&d[g], &a[h]).unwrap_or(NO)
        } else {
            NO
        }
    }));
    if cost >= NO {
        return None;
    }
    // What stays whatever the parts do: the lattice without the voxels to
    // remove (the intersection, and the cells already filled).
    let base: Vec<Cell> = l.iter().filter(|&c| scenario.target.contains(c)).collect();
    let with = |extra: &[Cell]| Shape::Cells(base.iter().chain(extra).copied().collect());
    (0..k)
        .map(|r| {
            let g = robot_d[r];
            let robot = robots[r];
            let f = ScenarioFile {
                name: format!("{}-part{}", scenario.name, robot.id),
                description: format!("robot {}'s part of {}", robot.id, scenario.name),
                plane: scenario.plane,
                bounds: Some(scenario.bounds),
                initial: with(&d[g]),
                target: with(&a[d_a[g]]),
                robots: RobotsSpec::List(vec![RobotSpec {
                    id: robot.id,
                    foot: robot.pose.foot,
                    normal: robot.pose.normal,
                    carrying: false,
                }]),
            };
            Scenario::resolve(&f).ok()
        })
        .collect()
}

/// The parts' plans (one robot each) run side by side from `start`: the
/// shorter of two runs, one with the lower ids first and one with the
/// higher, or `None` when neither is legal to the end and reaches the
/// target.
///
/// In a run, every robot takes the next step of its own plan at once;
/// where that joint step breaks a rule (two bodies into one cell, say),
/// the robots first in the order go and the rest wait a step; where even
/// the first alone cannot go, the first one that can goes alone.
pub fn side_by_side(scenario: &Scenario, start: &Configuration, plans: &[Plan]) -> Option<Plan> {
    let up: Vec<usize> = (0..plans.len()).collect();
    let down: Vec<usize> = up.iter().rev().copied().collect();
    [up, down].iter().filter_map(|order| run(scenario, start, plans, order)).min_by_key(|p| p.steps.len())
}

fn run(scenario: &Scenario, start: &Configuration, plans: &[Plan], order: &[usize]) -> Option<Plan> {
    let rules = scenario.rules();
    let mut stepper = Stepper::new();
    let mut cfg = start.clone();
    let mut next = vec![0usize; plans.len()];
    let mut steps = Vec::new();
    // Every pass moves some robot on in its plan, or gives up.
    loop {
        let pending: Vec<usize> = order.iter().copied().filter(|&i| next[i] < plans[i].steps.len()).collect();
        if pending.is_empty() {
            break;
        }
        // Everyone, then fewer from the back of the order, then each alone.
        let tries =
            (1..=pending.len()).rev().map(|k| pending[..k].to_vec()).chain(pending.iter().skip(1).map(|&i| vec![i]));
        let mut moved = false;
        for going in tries {
            let mut step: Vec<_> = going.iter().flat_map(|&i| plans[i].steps[next[i]].iter().copied()).collect();
            step.sort_by_key(|a| a.robot);
            let mut trial = cfg.clone();
            if stepper.apply(&mut trial, &rules, &step, &[]).is_ok() {
                cfg = trial;
                for &i in &going {
                    next[i] += 1;
                }
                steps.push(step);
                moved = true;
                break;
            }
        }
        if !moved {
            return None;
        }
    }
    cfg.is_complete(&scenario.target).then_some(Plan { steps })
}

/// A plan of `scenario` from `start` by parts (see the module), if the
/// work falls apart and some choice of the parts' plans runs side by side:
/// the shortest such. `solve` gives each part's candidate plans (say, an
/// exact one and a bounded one); a part that is the image of another
/// ([`crate::symmetry`]) also gets the images of that one's candidates.
pub fn by_parts(
    scenario: &Scenario,
    start: &Configuration,
    mut solve: impl FnMut(&Scenario) -> Vec<Plan>,
) -> Option<Plan> {
    let parts = parts(scenario, start)?;
    let own: Vec<Vec<Plan>> = parts.iter().map(&mut solve).collect();
    let mut candidates = own.clone();
    for (j, b) in parts.iter().enumerate() {
        for (i, a) in parts.iter().enumerate() {
            let Some(iso) = (i != j).then(|| crate::symmetry::onto(a, b)).flatten() else { continue };
            let id = b.robots[0].id;
            candidates[j].extend(
                own[i]
                    .iter()
                    .map(|p| Plan { steps: p.steps.iter().map(|s| crate::symmetry::step(&iso, s, id)).collect() }),
            );
        }
    }
    if candidates.iter().any(|c| c.is_empty()) {
        return None;
    }
    // Every choice of one candidate per part (a few tens), but not
    // thousands: with many parts, the last images go first.
    while candidates.iter().map(|c| c.len()).product::<usize>() > MAX_CHOICES {
        let widest = (0..candidates.len()).max_by_key(|&k| candidates[k].len()).expect("some part");
        candidates[widest].pop();
    }
    let mut best: Option<Plan> = None;
    let mut pick = vec![0usize; parts.len()];
    loop {
        let plans: Vec<Plan> = pick.iter().enumerate().map(|(k, &c)| candidates[k][c].clone()).collect();
        if let Some(p) = side_by_side(scenario, start, &plans) {
            if best.as_ref().is_none_or(|b| p.steps.len() < b.steps.len()) {
                best = Some(p);
            }
        }
        // The next choice, as an odometer.
        let mut k = 0;
        while k < pick.len() {
            pick[k] += 1;
            if pick[k] < candidates[k].len() {
                break;
            }
            pick[k] = 0;
            k += 1;
        }
        if k == pick.len() {
            return best;
        }
    }
}

/// The connected groups of `cells` (neighbours share a face), each in the
/// order found.
fn groups(cells: &[Cell]) -> Vec<Vec<Cell>> {
    let Some(bounds) = Bounds::around(cells.iter().copied()) else { return Vec::new() };
    let space = Lattice::from_cells(bounds, cells.iter().copied()).expect("the cells are inside their box");
    // One search over all groups: what an earlier group reached stays
    // reached, so each group starts at a cell of no earlier one.
    let mut search = Bfs::new();
    search.begin(space.capacity());
    let mut out = Vec::new();
    for &c in cells {
        let i = space.index(c).expect("inside");
        if !search.source(i, c, 0).is_new() {
            continue;
        }
        let mut group = vec![c];
        search.run_all(|x, _, f| {
            for n in x.neighbours().filter(|&n| space.contains(n)) {
                if f.push(space.index(n).expect("inside"), n).is_new() {
                    group.push(n);
                }
            }
        });
        out.push(group);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{Mode, SearchParams};
    use crate::search::search;
    use trellis_core::{Action, Dir, RobotAction};

    fn test2() -> Scenario {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/test2-rotation-2robots-3dof.toml");
        Scenario::load(&path).expect("the bundled test2")
    }

    #[test]
    fn test2_falls_apart_into_one_arm_to_another_per_robot() {
        let s = test2();
        let parts = parts(&s, &s.configuration()).expect("two parts");
        assert_eq!(parts.len(), 2);
        for p in &parts {
            assert_eq!(p.robots.len(), 1);
            let counts = p.region_counts();
            assert_eq!((counts.disassembly, counts.assembly), (6, 6), "{}: {counts:?}", p.name);
            // The robot's arm is the one it stands on.
            let r = p.robots[0];
            assert!(p.initial.contains(r.pose.foot));
            assert!(!p.target.contains(r.pose.foot), "robot {} starts on its own arm", r.id);
        }
    }

    #[test]
    fn one_connected_region_does_not_split() {
        let src = "name = \"shift\"\n[initial]\nbox = { min = [0, 0, 0], max = [3, 0, 0] }\n[target]\nbox = { min = [1, 0, 0], max = [4, 0, 0] }\n[[robots]]\nid = 0\nfoot = [1, 0, 0]\nnormal = \"+z\"\n[[robots]]\nid = 1\nfoot = [2, 0, 0]\nnormal = \"+z\"\n";
        let s = Scenario::from_toml(src, "shift").expect("valid");
        assert!(parts(&s, &s.configuration()).is_none());
    }

    #[test]
    fn test2_by_parts_takes_39_steps_with_one_part_s_plan_mirrored() {
        let s = test2();
        let start = s.configuration();
        let exact = SearchParams { mode: Mode::Exact, ..Default::default() };
        let solve = |p: &Scenario| search(p, &p.configuration(), &exact, &mut |_| {}).expect("a part is solved").0;
        let ps = parts(&s, &start).expect("two parts");
        let plans: Vec<Plan> = ps.iter().map(solve).collect();
        assert_eq!(plans.iter().map(|p| p.steps.len()).collect::<Vec<_>>(), vec![39, 39]);
        // Planned apart, both walk under the middle and meet head-on there,
        // which no wait undoes.
        assert!(side_by_side(&s, &start, &plans).is_none());
        // One robot's plan alone does not reach the target.
        assert!(side_by_side(&s, &start, &plans[..1]).is_none());
        // With the other part's plan mirrored as a candidate, they pass.
        let joint = by_parts(&s, &start, |p| vec![solve(p)]).expect("a plan by parts");
        assert_eq!(joint.steps.len(), 39);
        // Robot 1's plan and its image for robot 0 run side by side; with a
        // step that breaks a rule (a detach along the normal) they do not.
        let iso = crate::symmetry::onto(&ps[1], &ps[0]).expect("the parts are images of each other");
        let image = Plan {
            steps: plans[1].steps.iter().map(|st| crate::symmetry::step(&iso, st, ps[0].robots[0].id)).collect(),
        };
        let mut good = vec![image, plans[1].clone()];
        assert_eq!(run(&s, &start, &good, &[0, 1]).map(|p| p.steps.len()), Some(39));
        good[0].steps[0] = vec![RobotAction::new(ps[0].robots[0].id, Action::Detach(Dir::PosZ))];
        assert!(run(&s, &start, &good, &[0, 1]).is_none());
    }
}
