//! Footholds beside failed robots: the geometry both algorithms share.
//!
//! A failed robot is dealt with by a live robot whose body is next to its
//! body (`take` its voxel, `clear` it; docs/model.md, rule 8). A body needs
//! a foot: a voxel next to it. At the tip of a row already taken apart, or
//! in a pocket, no cell beside a failed robot's body has one, and the work
//! it keeps would wait for good. Both algorithms then put a voxel, for now,
//! in a free cell that gives a cell beside the failed robot a foot: a
//! scaffold. This module says where a foothold is missing
//! ([`beyond_reach`]), where a scaffold can go ([`scaffold_cells`]), which
//! voxel is the last foothold of a failed robot ([`serves`]), and which
//! cells a run may ever fill with one ([`scaffold_room`]).

use crate::dead_end::Regions;
use crate::exposure::blocks_work;
use crate::{Cell, Configuration, Dir, Plane, Pose, Robot, Scenario};

/// Whether no robot could have its body next to the body of a robot in
/// pose `p`: every cell beside the body is a voxel, or beside no voxel a
/// robot could stand on, in the plane's directions, as far as `filled`
/// knows (`None`: unknown, which counts as a foothold).
pub fn beyond_reach(filled: &dyn Fn(Cell) -> Option<bool>, plane: Option<Plane>, p: Pose) -> bool {
    let b = p.body();
    !b.neighbours().filter(|&c| filled(c) != Some(true)).any(|c| {
        Dir::ALL
            .into_iter()
            .filter(|m| plane.is_none_or(|pl| pl.contains(*m)))
            .map(|m| c.step(m.opposite()))
            .any(|foot| foot != p.foot && filled(foot) != Some(false))
    })
}

/// Whether failed robot `o` must be dealt with before the work is done: it
/// holds a voxel, or it blocks work ([`blocks_work`]), by `filled`.
pub fn must_be_dealt_with(r: &impl Regions, filled: impl Fn(Cell) -> bool, o: &Robot) -> bool {
    o.failed && (o.carrying || blocks_work(r, filled, o.pose))
}

/// The cells where a voxel would give a foot to a cell beside `body` (the
/// body of a failed robot): cells that `free` allows (free, inside the
/// bounds, in no robot's body) and next to a voxel by `filled` (so that a
/// robot can attach there and the lattice stays connected), beside a free
/// cell beside the body, in the plane's directions. Sorted.
pub fn scaffold_cells(
    body: Cell,
    plane: Option<Plane>,
    free: &dyn Fn(Cell) -> bool,
    filled: &dyn Fn(Cell) -> bool,
) -> Vec<Cell> {
    let in_plane = |d: &Dir| plane.is_none_or(|p| p.contains(*d));
    let mut cells: Vec<Cell> = body
        .neighbours()
        .filter(|&b| free(b))
        .flat_map(|b| Dir::ALL.into_iter().filter(in_plane).map(move |m| b.step(m.opposite())))
        .filter(|&s| s != body && free(s) && s.neighbours().any(filled))
        .collect();
    cells.sort_unstable();
    cells.dedup();
    cells
}

/// Whether voxel `c` is the last foothold beside the failed robot in pose
/// `o`: with it, a robot could stand beside `o`; without it, none could.
/// Such a voxel stays until the robot is dealt with.
pub fn serves(filled: &dyn Fn(Cell) -> Option<bool>, plane: Option<Plane>, o: Pose, c: Cell) -> bool {
    let without = |x: Cell| if x == c { Some(false) } else { filled(x) };
    (o.body() - c).manhattan() <= 2 && !beyond_reach(filled, plane, o) && beyond_reach(&without, plane, o)
}

/// Every cell of neither shape, inside the bounds, that holds a scaffold
/// in `cfg` or that a scaffold for one of its failed robots could ever
/// fill: the cells two steps from a failed body ([`scaffold_cells`] lie
/// there). Robots that fail later add their own. Empty without a failed
/// robot or a scaffold. Sorted.
pub fn scaffold_room(s: &Scenario, cfg: &Configuration) -> Vec<Cell> {
    let neither = |c: &Cell| s.bounds.contains(*c) && !s.initial.contains(*c) && !s.target.contains(*c);
    let near_failed = cfg.robots().iter().filter(|r| r.failed).flat_map(|r| {
        let b = r.body();
        b.neighbours().flat_map(|n| n.neighbours())
    });
    let mut room: Vec<Cell> = near_failed.chain(cfg.lattice.iter()).filter(neither).collect();
    room.sort_unstable();
    room.dedup();
    room
}

/// The scaffold cells of `cfg` (its lattice as it is): for each failed
/// robot that must be dealt with and that no robot could stand beside,
/// the cells of [`scaffold_cells`]. Sorted.
pub fn scaffolds_needed(s: &Scenario, cfg: &Configuration) -> Vec<Cell> {
    let l = &cfg.lattice;
    let filled = |c: Cell| l.contains(c);
    let known = |c: Cell| Some(l.contains(c));
    let plane = s.rules().plane;
    let free = |c: Cell| s.bounds.contains(c) && !l.contains(c) && !cfg.robots().iter().any(|r| r.body() == c);
    let mut cells: Vec<Cell> = cfg
        .robots()
        .iter()
        .filter(|o| must_be_dealt_with(s, filled, o) && beyond_reach(&known, plane, o.pose))
        .flat_map(|o| scaffold_cells(o.body(), plane, &free, &filled))
        .collect();
    cells.sort_unstable();
    cells.dedup();
    cells
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Bounds, Lattice};

    #[test]
    fn the_outer_face_of_a_lone_protrusion_is_beyond_reach_and_a_scaffold_gives_it_a_foothold() {
        // A 3 x 3 wall at x = 0 with one voxel sticking out at [-1, 0, 0].
        let mut l = Lattice::new(Bounds::new(Cell::new(-5, -5, -5), Cell::new(5, 5, 5)));
        for y in -1..=1 {
            for z in -1..=1 {
                l.insert(Cell::new(0, y, z));
            }
        }
        l.insert(Cell::new(-1, 0, 0));
        let known = |c: Cell| Some(l.contains(c));
        let tip = Pose::new(Cell::new(-1, 0, 0), Dir::NegX);
        assert!(beyond_reach(&known, None, tip));
        assert!(!beyond_reach(&known, None, Pose::new(Cell::new(-1, 0, 0), Dir::PosY)));
        // Unknown cells count as footholds.
        assert!(!beyond_reach(&|c| (c.x > -2).then(|| l.contains(c)), None, tip));
        let free = |c: Cell| l.bounds().contains(c) && !l.contains(c);
        let cells = scaffold_cells(tip.body(), None, &free, &|c| l.contains(c));
        // Beside the body [-2, 0, 0]: [-2, +-1, 0] and [-2, 0, +-1] touch no
        // voxel; [-1, +-1, 0] and [-1, 0, +-1] do, next to the tip.
        assert_eq!(cells.len(), 4, "{cells:?}");
        for s in cells {
            let mut with = l.clone();
            with.insert(s);
            let known = |c: Cell| Some(with.contains(c));
            assert!(!beyond_reach(&known, None, tip), "a scaffold at {s} gives a foothold");
            assert!(serves(&known, None, tip, s), "and it is the last one");
        }
    }
}
