//! Failure exposure: the robot-steps in which a robot failure ends a run for good.
//!
//! A failed robot never moves again (MODEL.md, Failures). Standing on a
//! voxel still to remove, it keeps that voxel from ever being detached
//! (rule 6); with its body in a cell still to fill, it keeps that cell from
//! ever being filled (rule 5). Every live robot fails at the start of each
//! step with the run's rate `p`, independently of all that came before, so
//! a run that passes through `F` robot-steps in such [`Hazard`]s completes
//! with probability at most `(1 - p)^F`.
//!
//! [`bound`] is a lower bound on `F` over every complete run of a scenario,
//! whatever the algorithm. It counts the foot hazard alone, and only what
//! each voxel still to remove forces on its own:
//!
//! - The robot that detaches voxel `v` stands on a neighbour `u` of it. If
//!   `u` is itself to be removed, that step is one.
//! - After the detach the voxel rides in a carrier's body cell, first at
//!   `b0 = u + normal`. It moves at most one cell (L∞) a step: a flat or
//!   convex move and a handoff each shift the body by one in L∞, a concave
//!   move not at all. While the carrier's foot is not a voxel to remove, it
//!   stands on a cell of the target, so its body is next to one. Until then
//!   every step is a hazard: at least the L∞ distance from `b0` to the
//!   cells next to the target. Or the voxel is attached first, from a foot
//!   still to remove, by a body within L∞ 1 of the filled cell: at least the
//!   L∞ distance from `b0` to the target.
//!
//! Each voxel's steps are its own: a robot carries one voxel at a time, and
//! the detaching robot carries none at the start of its step. The bound
//! leaves out the walks of empty robots to their work, which robots that
//! stay among the voxels to remove can share, so it is far from tight:
//! test5's is 140 robot-steps, its swarm runs spend about 600.

use crate::cell::Cell;
use crate::config::Configuration;
use crate::lattice::{Bounds, Lattice};
use crate::robot::{Pose, Robot};
use crate::scenario::Scenario;
use std::collections::VecDeque;

/// A pose in which a failure makes the target unreachable.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Hazard {
    /// The foot is this voxel, still to remove.
    OnVoxelToRemove(Cell),
    /// The body is in this cell, still to fill.
    InCellToFill(Cell),
}

/// The hazard of a robot in `pose` on `lattice` (the current one) of `s`.
pub fn hazard(s: &Scenario, lattice: &Lattice, pose: Pose) -> Option<Hazard> {
    let (f, b) = (pose.foot, pose.body());
    if lattice.contains(f) && s.initial.contains(f) && !s.target.contains(f) {
        Some(Hazard::OnVoxelToRemove(f))
    } else if s.target.contains(b) && !s.initial.contains(b) && !lattice.contains(b) {
        Some(Hazard::InCellToFill(b))
    } else {
        None
    }
}

/// The live robots of `cfg` in a hazard (a run's exposure is this summed
/// over its steps, each counted at the configuration the step starts from).
/// A complete configuration exposes no one: nothing is left to block.
pub fn exposed<'a>(s: &'a Scenario, cfg: &'a Configuration) -> impl Iterator<Item = (&'a Robot, Hazard)> + 'a {
    let done = cfg.is_complete(&s.target);
    cfg.robots()
        .iter()
        .filter(move |r| !done && !r.failed)
        .filter_map(move |r| hazard(s, &cfg.lattice, r.pose).map(|h| (r, h)))
}

/// A run's exposure so far: its robot-steps in each kind of [`Hazard`].
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub struct Exposure {
    /// Live robots standing on a voxel still to remove.
    pub on_voxels_to_remove: u64,
    /// Live robots with their body in a cell still to fill.
    pub in_cells_to_fill: u64,
}

impl Exposure {
    /// Counts the step that starts from `cfg`.
    pub fn count(&mut self, s: &Scenario, cfg: &Configuration) {
        for (_, h) in exposed(s, cfg) {
            match h {
                Hazard::OnVoxelToRemove(_) => self.on_voxels_to_remove += 1,
                Hazard::InCellToFill(_) => self.in_cells_to_fill += 1,
            }
        }
    }

    /// Both kinds.
    pub fn total(&self) -> u64 {
        self.on_voxels_to_remove + self.in_cells_to_fill
    }
}

/// The least number of robot-steps with a live robot standing on a voxel
/// still to remove that any complete run of `s` has (see the module doc).
pub fn bound(s: &Scenario) -> u64 {
    let area = s.bounds;
    let to_remove: Vec<Cell> = s.initial.iter().filter(|c| !s.target.contains(*c)).collect();
    if to_remove.is_empty() {
        return 0;
    }
    let target: Vec<Cell> = s.target.iter().collect();
    let next_to_target: Vec<Cell> =
        target.iter().flat_map(|c| c.neighbours()).filter(|c| area.contains(*c) && !s.target.contains(*c)).collect();
    let to_target = Chebyshev::from(area, &target);
    let to_next = Chebyshev::from(area, next_to_target.iter().chain(&target));
    let mut total = 0;
    for v in to_remove {
        let least = Pose::acting_on(v, s.plane)
            .filter(|(_, p)| s.initial.contains(p.foot) || s.target.contains(p.foot))
            .filter(|(_, p)| area.contains(p.body()) && p.body() != v)
            .map(|(_, p)| {
                let on_removable = u64::from(!s.target.contains(p.foot));
                let b0 = p.body();
                on_removable + to_next.at(b0).min(to_target.at(b0))
            })
            .min();
        // A voxel that no pose can act on cannot be removed at all: no run
        // completes, and every bound holds; it adds nothing.
        total += least.unwrap_or(0);
    }
    total
}

/// The most a run of `s` can hope to complete with robot failure rate `p`:
/// `(1 - p)^bound`.
pub fn completion_ceiling(bound: u64, p: f64) -> f64 {
    (1.0 - p).powf(bound as f64)
}

/// The chance of at least `k` successes in `n` independent runs that
/// each succeed with chance `q` (an upper bound where `q` is one).
pub fn at_least(k: u32, n: u32, q: f64) -> f64 {
    (k..=n).map(|i| binomial(n, i) * q.powi(i as i32) * (1.0 - q).powi((n - i) as i32)).sum()
}

fn binomial(n: u32, k: u32) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * f64::from(n - i) / f64::from(i + 1))
}

/// L∞ distances from a set of cells, over a box (a box is L∞-convex, so
/// the breadth-first distance over its 26-neighbourhood is the L∞ one).
struct Chebyshev {
    area: Bounds,
    dist: Vec<u64>,
}

impl Chebyshev {
    fn from<'a>(area: Bounds, sources: impl IntoIterator<Item = &'a Cell>) -> Chebyshev {
        let [sx, sy, _] = area.dims();
        let index = |c: Cell| {
            let d = c - area.min;
            d.x as usize + sx * (d.y as usize + sy * d.z as usize)
        };
        let mut dist = vec![u64::MAX; area.volume()];
        let mut queue = VecDeque::new();
        for &c in sources {
            if area.contains(c) && dist[index(c)] != 0 {
                dist[index(c)] = 0;
                queue.push_back(c);
            }
        }
        while let Some(c) = queue.pop_front() {
            let next = dist[index(c)] + 1;
            for dz in -1..=1 {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let n = c + Cell::new(dx, dy, dz);
                        if area.contains(n) && dist[index(n)] == u64::MAX {
                            dist[index(n)] = next;
                            queue.push_back(n);
                        }
                    }
                }
            }
        }
        Chebyshev { area, dist }
    }

    /// The distance at `c` (inside the box).
    fn at(&self, c: Cell) -> u64 {
        let [sx, sy, _] = self.area.dims();
        let d = c - self.area.min;
        self.dist[d.x as usize + sx * (d.y as usize + sy * d.z as usize)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(len: i32, by: i32) -> Scenario {
        let src = format!(
            "name = \"row\"\n[initial]\nbox = {{ min = [0, 0, 0], max = [{}, 0, 0] }}\n\
             [target]\nbox = {{ min = [{by}, 0, 0], max = [{}, 0, 0] }}\n\
             [[robots]]\nid = 0\nfoot = [{}, 0, 0]\nnormal = \"+z\"\n",
            len - 1,
            len - 1 + by,
            len - 1
        );
        Scenario::from_toml(&src, "row").expect("a valid scenario")
    }

    #[test]
    fn a_row_moved_by_three_forces_four_steps_on_voxels_to_remove() {
        // Voxels 0, 1, 2 go; 3 and on stay. Voxel 2 is lifted from 3: no
        // step. Voxel 1 is lifted from 2 (a step), and its carrier's body, at
        // L∞ 1 from the target, is not next to it: one more. Voxel 0 is lifted
        // from 1 (a step), and its carrier's body is at L∞ 1 from cell 2,
        // next to the target once voxel 2 has gone: one more.
        assert_eq!(bound(&row(5, 3)), 4);
        assert_eq!(bound(&row(5, 1)), 0);
    }

    #[test]
    fn exposure_counts_live_robots_in_a_hazard_until_complete() {
        let s = row(5, 3);
        let cfg = s.configuration();
        // The robot stands on voxel 4, which stays.
        assert_eq!(exposed(&s, &cfg).count(), 0);
        let mut on_removable = cfg.clone();
        on_removable.robots_mut()[0].pose = Pose::new(Cell::new(1, 0, 0), crate::Dir::PosZ);
        let hazards: Vec<Hazard> = exposed(&s, &on_removable).map(|(_, h)| h).collect();
        assert_eq!(hazards, vec![Hazard::OnVoxelToRemove(Cell::new(1, 0, 0))]);
        on_removable.robots_mut()[0].failed = true;
        assert_eq!(exposed(&s, &on_removable).count(), 0, "a failed robot is no longer exposed: it has failed");
    }

    #[test]
    fn the_chance_of_nine_runs_of_ten_is_the_binomial_tail() {
        assert!((at_least(10, 10, 0.5) - 1.0 / 1024.0).abs() < 1e-12);
        assert!((at_least(9, 10, 0.5) - 11.0 / 1024.0).abs() < 1e-12);
        assert!((at_least(0, 10, 0.3) - 1.0).abs() < 1e-12);
        assert!((completion_ceiling(50, 0.002) - 0.998f64.powi(50)).abs() < 1e-12);
    }
}
