//! Failure exposure: the robot-steps in which a robot failure blocks work.
//!
//! A failed robot stays where it is until a live neighbour clears it
//! (docs/model.md (model v2)). Standing on a voxel still to remove, it keeps that voxel
//! from being detached (rule 6) until then; with its body in a cell still
//! to fill, it keeps that cell from being filled (rule 5). Such a failure no
//! longer ends a run, but it costs the swarm a detour and a clear: the
//! exposure says how often a run risks that, and [`lifetimes_suffice`]
//! what luck allows at all.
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
//! stay among the voxels to remove can share, so it is far from tight (a
//! swarm's runs spend several times the bound).

use crate::bfs::{Bfs, UNSEEN};
use crate::cell::Cell;
use crate::config::Configuration;
use crate::lattice::{Bounds, Lattice};
use crate::robot::{Pose, Robot};
use crate::scenario::Scenario;

/// A pose in which a failure makes the target unreachable.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Hazard {
    /// The foot is this voxel, still to remove.
    OnVoxelToRemove(Cell),
    /// The body is in this cell, still to fill.
    InCellToFill(Cell),
}

/// Whether a failed robot in `pose` blocks work, by `filled` (whether a
/// cell holds a voxel): it stands on a voxel still to remove (rule 6 keeps
/// that voxel), its body is in a cell still to fill (rule 5), or its body
/// is next to either (it holds the lifting cell, or the body cell of a pose
/// that acts on it). Such a robot must be cleared before that work is done.
pub fn blocks_work(r: &impl crate::dead_end::Regions, filled: impl Fn(Cell) -> bool, pose: Pose) -> bool {
    let work = |c: Cell| if filled(c) { r.is_disassembly(c) } else { r.is_assembly(c) };
    let (foot, body) = (pose.foot, pose.body());
    (filled(foot) && r.is_disassembly(foot)) || r.is_assembly(body) || body.neighbours().any(work)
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

/// The chance that `robots` robots, each failing at the start of every
/// step with chance `p`, live `work` robot-steps or more between them: the
/// chance that their summed lifetimes reach the robot-steps a run needs
/// (for example, what the failure-free run spent). Every lifetime is
/// geometric, so the sum reaches `work` exactly when fewer than `robots`
/// failures come in the first `work + robots - 1` robot-steps drawn: a
/// binomial tail, summed in logs so that long runs do not underflow.
pub fn lifetimes_suffice(robots: u32, work: u64, p: f64) -> f64 {
    if robots == 0 {
        return if work == 0 { 1.0 } else { 0.0 };
    }
    if p <= 0.0 {
        return 1.0;
    }
    if p >= 1.0 {
        return if work == 0 { 1.0 } else { 0.0 };
    }
    let n = work + u64::from(robots) - 1;
    let (lp, lq) = (p.ln(), (1.0 - p).ln());
    let mut ln_choose = 0.0; // ln C(n, k), k from 0
    let mut sum = 0.0;
    for k in 0..u64::from(robots) {
        if k > n {
            break;
        }
        if k > 0 {
            ln_choose += ((n - k + 1) as f64).ln() - (k as f64).ln();
        }
        sum += (ln_choose + k as f64 * lp + (n - k) as f64 * lq).exp();
    }
    sum.min(1.0)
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
    search: Bfs<Cell>,
}

impl Chebyshev {
    fn from<'a>(area: Bounds, sources: impl IntoIterator<Item = &'a Cell>) -> Chebyshev {
        let mut search = Bfs::new();
        search.begin(area.volume());
        for &c in sources {
            if area.contains(c) {
                search.source(Self::index(&area, c), c, 0);
            }
        }
        search.run_all(|c, _, f| {
            for dz in -1..=1 {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let n = c + Cell::new(dx, dy, dz);
                        if area.contains(n) {
                            f.push(Self::index(&area, n), n);
                        }
                    }
                }
            }
        });
        Chebyshev { area, search }
    }

    /// The index of `c` (inside the box).
    fn index(area: &Bounds, c: Cell) -> usize {
        let [sx, sy, _] = area.dims();
        let d = c - area.min;
        d.x as usize + sx * (d.y as usize + sy * d.z as usize)
    }

    /// The distance at `c` (inside the box).
    fn at(&self, c: Cell) -> u64 {
        match self.search.dist(Self::index(&self.area, c)) {
            UNSEEN => u64::MAX,
            k => u64::from(k),
        }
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
    }

    #[test]
    fn lifetimes_suffice_is_the_negative_binomial_tail() {
        // One robot: it must survive `work` steps.
        assert!((lifetimes_suffice(1, 50, 0.002) - 0.998f64.powi(50)).abs() < 1e-12);
        // Two robots, work 2: fewer than 2 failures in 3 draws.
        let (p, q) = (0.3f64, 0.7f64);
        assert!((lifetimes_suffice(2, 2, p) - (q.powi(3) + 3.0 * p * q * q)).abs() < 1e-12);
        assert_eq!(lifetimes_suffice(4, 1_000, 0.0), 1.0);
        assert_eq!(lifetimes_suffice(0, 1, 0.1), 0.0);
        // By simulation: 4 robots, work 1,500, p = 0.005 (mean life 200).
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let runs = 20_000;
        let ok = (0..runs)
            .filter(|_| {
                let mut total = 0u64;
                for _ in 0..4 {
                    while !rng.gen_bool(0.005) {
                        total += 1;
                    }
                }
                total >= 1_500
            })
            .count();
        let want = lifetimes_suffice(4, 1_500, 0.005);
        assert!((ok as f64 / runs as f64 - want).abs() < 0.01, "simulated {ok}/{runs}, computed {want}");
    }
}
