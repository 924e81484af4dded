//! The compiler's safe order (a dry run's removal and addition sequence) as
//! a guide for bounded search: only the next few voxels in that order may
//! be detached and the next few cells filled, and the heuristic's fronts
//! are those. The joint search otherwise drowns in dead ends (lifting a
//! voxel whose cell cannot be filled yet, filling a cell that seals
//! another), which is why bounded mode solved only the two smallest tests
//! without it. Exact mode never uses it: it would cut optimal plans.

use trellis_compiler::ordering::{ranks, Ordering};
use trellis_core::{Cell, Lattice, Scenario};

/// The removal and addition sequences of a scenario.
#[derive(Clone, Debug)]
pub struct Order {
    removals: Vec<Cell>,
    additions: Vec<Cell>,
}

impl Order {
    /// The safe order of `s`.
    pub fn new(s: &Scenario) -> Self {
        let (r, _) = ranks(s, Ordering::Safe);
        let mut removals: Vec<(u32, Cell)> = r.remove.into_iter().map(|(c, k)| (k, c)).collect();
        let mut additions: Vec<(u32, Cell)> = r.add.into_iter().map(|(c, k)| (k, c)).collect();
        removals.sort_unstable();
        additions.sort_unstable();
        Order {
            removals: removals.into_iter().map(|x| x.1).collect(),
            additions: additions.into_iter().map(|x| x.1).collect(),
        }
    }

    /// The `k` first voxels still to remove and cells still to fill in `l`.
    pub fn next(&self, l: &Lattice, k: usize) -> (Vec<Cell>, Vec<Cell>) {
        (
            self.removals.iter().copied().filter(|&c| l.contains(c)).take(k).collect(),
            self.additions.iter().copied().filter(|&c| !l.contains(c)).take(k).collect(),
        )
    }
}
