//! How far the compiler's order has come over the whole configuration: the
//! lowest rank still to remove and still to fill, kept up to date step by
//! step from the voxels that change, for the oracle baseline (`--information
//! oracle`), which hands it to every robot (see `trellis_wire::Front`).

use std::collections::BTreeMap;
use trellis_compiler::map::NO_RANK;
use trellis_compiler::GradientMap;
use trellis_core::{Cell, Lattice};
use trellis_wire::Front;

/// Cells left per rank, for removals and additions.
#[derive(Clone, Debug, Default)]
pub struct Progress {
    /// Removal rank -> disassembly voxels of that rank still there.
    remove: BTreeMap<u32, u32>,
    /// Addition rank -> assembly cells of that rank still empty.
    add: BTreeMap<u32, u32>,
    /// Every disassembly voxel and every assembly cell, by rank.
    by_rank: [Vec<(u32, Cell)>; 2],
}

impl Progress {
    /// The progress of `lattice` along `map`'s order.
    pub fn new(map: &GradientMap, lattice: &Lattice) -> Self {
        let mut p = Progress::default();
        for c in map.bounds.cells() {
            if let Some((removal, rank)) = Self::rank_of(map, c) {
                let left = if removal { lattice.contains(c) } else { !lattice.contains(c) };
                if left {
                    *(if removal { &mut p.remove } else { &mut p.add }).entry(rank).or_default() += 1;
                }
                p.by_rank[removal as usize].push((rank, c));
            }
        }
        for v in &mut p.by_rank {
            v.sort_unstable();
        }
        p
    }

    /// The voxels still to remove and the cells still to fill in `lattice`
    /// whose ranks are in `front`'s window.
    pub fn window(&self, front: Front, lattice: &Lattice) -> Vec<Cell> {
        let mut out = Vec::new();
        for (removal, lo, hi) in [(true, front.remove, front.remove_end), (false, front.add, front.add_end)] {
            let all = &self.by_rank[removal as usize];
            let from = all.partition_point(|&(k, _)| k < lo);
            out.extend(
                all[from..]
                    .iter()
                    .take_while(|&&(k, _)| k < hi)
                    .map(|&(_, c)| c)
                    .filter(|&c| lattice.contains(c) == removal),
            );
        }
        out
    }

    /// Whether `c` is to be removed (or filled), and its rank, if it moves.
    fn rank_of(map: &GradientMap, c: Cell) -> Option<(bool, u32)> {
        let (removal, rank) = if map.is_disassembly(c) {
            (true, map.remove_rank(c))
        } else if map.is_assembly(c) {
            (false, map.add_rank(c))
        } else {
            return None;
        };
        (rank != NO_RANK).then_some((removal, rank))
    }

    /// Notes that `c` of `map` is now filled (`filled`) or empty.
    pub fn changed(&mut self, map: &GradientMap, c: Cell, filled: bool) {
        let Some((removal, rank)) = Self::rank_of(map, c) else { return };
        let counts = if removal { &mut self.remove } else { &mut self.add };
        // A removal is left while filled, an addition while empty.
        if filled == removal {
            *counts.entry(rank).or_default() += 1;
        } else if let Some(n) = counts.get_mut(&rank) {
            *n -= 1;
            if *n == 0 {
                counts.remove(&rank);
            }
        }
    }

    /// The lowest ranks left, with a window of the first `window` cells
    /// still to do of each kind.
    pub fn front(&self, window: u32) -> Front {
        let first = |m: &BTreeMap<u32, u32>| m.keys().next().copied().unwrap_or(NO_RANK);
        let end = |m: &BTreeMap<u32, u32>| {
            let mut left = window;
            for (&rank, &n) in m {
                if n >= left {
                    return rank.saturating_add(1);
                }
                left -= n;
            }
            NO_RANK
        };
        Front {
            remove: first(&self.remove),
            add: first(&self.add),
            remove_end: end(&self.remove),
            add_end: end(&self.add),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use trellis_compiler::Ordering;

    #[test]
    fn the_front_follows_the_voxels_that_change() {
        let src = "name = \"line\"\n[initial]\nbox = { min = [0, 0, 0], max = [3, 0, 0] }\n\
                   [target]\nbox = { min = [0, 0, 0], max = [1, 1, 0] }\n\
                   [[robots]]\nid = 0\nfoot = [0, 0, 0]\nnormal = \"+z\"\n";
        let s = trellis_core::Scenario::from_toml(src, "line").expect("scenario");
        let map = GradientMap::build(&s, Ordering::Safe);
        let mut p = Progress::new(&map, &s.initial);
        assert_eq!(p.front(1), Front { remove: 0, add: 0, remove_end: 1, add_end: 1 });
        let first = |removal: bool| {
            map.bounds
                .cells()
                .find(|&c| if removal { map.remove_rank(c) == 0 } else { map.add_rank(c) == 0 })
                .expect("rank 0")
        };
        let (d0, a0) = (first(true), first(false));
        p.changed(&map, d0, false);
        assert_eq!(p.front(1).remove, 1);
        p.changed(&map, a0, true);
        assert_eq!(p.front(1).add, 1);
        // A voxel put back sets the front back.
        p.changed(&map, d0, true);
        assert_eq!(p.front(1).remove, 0);
        p.changed(&map, d0, false);
        for c in map.bounds.cells() {
            if map.is_disassembly(c) && c != d0 {
                p.changed(&map, c, false);
            }
        }
        assert_eq!(p.front(1).remove, NO_RANK);
    }

    #[test]
    fn the_window_counts_the_work_left_not_ranks_from_the_front() {
        // Removal ranks 0 to 2 along a row; rank 1 goes first, out of order.
        let src = "name = \"row\"\n[initial]\nbox = { min = [0, 0, 0], max = [5, 0, 0] }\n\
                   [target]\nbox = { min = [0, 0, 0], max = [2, 1, 0] }\n\
                   [[robots]]\nid = 0\nfoot = [0, 0, 0]\nnormal = \"-z\"\n";
        let s = trellis_core::Scenario::from_toml(src, "row").expect("scenario");
        let map = GradientMap::build(&s, Ordering::Safe);
        let mut p = Progress::new(&map, &s.initial);
        let rank1 = map.bounds.cells().find(|&c| map.is_disassembly(c) && map.remove_rank(c) == 1).expect("rank 1");
        assert_eq!((p.front(2).remove, p.front(2).remove_end), (0, 2));
        p.changed(&map, rank1, false);
        // The two voxels left first are ranks 0 and 2: a straggler at rank 0
        // does not narrow the window.
        assert_eq!((p.front(2).remove, p.front(2).remove_end), (0, 3));
        assert!(p.front(2).may_remove(2) && !p.front(2).may_remove(3));
        assert_eq!(p.front(u32::MAX).remove_end, NO_RANK);
    }
}
