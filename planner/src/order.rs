//! The compiler's safe order (a dry run's removal and addition sequence) as
//! a guide for bounded search: only the next few voxels in that order may
//! be detached and the next few cells filled, and the heuristic's fronts
//! are those. The joint search otherwise drowns in dead ends (lifting a
//! voxel whose cell cannot be filled yet, filling a cell that seals
//! another), which is why bounded mode solved only the two smallest tests
//! without it. Exact mode never uses it: it would cut optimal plans.

use crate::dead_end::DeadEnds;
use crate::reach::{acting_poses, Goal};
use rustc_hash::{FxHashMap, FxHashSet};
use std::cell::RefCell;
use trellis_compiler::ordering::safe_along_rows;
use trellis_compiler::way::{blocks, holds_up, Way};
use trellis_core::connectivity::connected_after_change;
use trellis_core::{Cell, Lattice, Plane, Scenario};

/// The voxels that may go next and the cells that may be filled next.
pub type Next = (Vec<Cell>, Vec<Cell>);

/// The removal and addition sequences of a scenario.
#[derive(Clone, Debug)]
pub struct Order {
    removals: Vec<Cell>,
    additions: Vec<Cell>,
    /// The dry run's way of acting on each cell (see `trellis_compiler::way`).
    via: FxHashMap<Cell, Way>,
    /// The voxels to remove and the cells to fill.
    removing: FxHashSet<Cell>,
    adding: FxHashSet<Cell>,
    next: RefCell<FxHashMap<u64, Next>>,
    workable: RefCell<FxHashMap<u64, Next>>,
}

impl Order {
    /// The safe order of `s`, along rows.
    pub fn new(s: &Scenario) -> Self {
        let r = safe_along_rows(s);
        let mut removals: Vec<(u32, Cell)> = r.remove.into_iter().map(|(c, k)| (k, c)).collect();
        let mut additions: Vec<(u32, Cell)> = r.add.into_iter().map(|(c, k)| (k, c)).collect();
        let removing = removals.iter().map(|x| x.1).collect();
        let adding = additions.iter().map(|x| x.1).collect();
        removals.sort_unstable();
        additions.sort_unstable();
        Order {
            removals: removals.into_iter().map(|x| x.1).collect(),
            additions: additions.into_iter().map(|x| x.1).collect(),
            via: r.via,
            removing,
            adding,
            next: RefCell::new(FxHashMap::default()),
            workable: RefCell::new(FxHashMap::default()),
        }
    }

    /// The cells to fill, in order.
    pub fn additions(&self) -> &[Cell] {
        &self.additions
    }

    /// The `k` first voxels still to remove that can go now without
    /// disconnecting the structure, and the `k` first cells still to fill,
    /// in `l` (whose changeable cells hash to `lattice_hash`).
    ///
    /// Voxels that cannot go yet are left out because they only look like
    /// work in reach: robots standing on a chain of voxels of which only the
    /// tip can go are each "next to its voxel", and no step looks like
    /// progress.
    ///
    /// Nor voxels whose removal now would leave a dead end (`dead`): on
    /// test7, a row of voxels on a wall can only go from its inner end.
    pub fn next(&self, l: &Lattice, lattice_hash: u64, k: usize, dead: &DeadEnds) -> Next {
        if let Some(n) = self.next.borrow().get(&lattice_hash) {
            return n.clone();
        }
        let removable = |c: Cell| {
            let mut e = l.clone();
            e.remove(c);
            connected_after_change(&e, &[c], &[]) && !dead.seals(&e, &[c])
        };
        let n = (
            self.removals.iter().copied().filter(|&c| l.contains(c) && removable(c)).take(k).collect(),
            self.additions.iter().copied().filter(|&c| !l.contains(c)).take(k).collect(),
        );
        let mut cache = self.next.borrow_mut();
        if cache.len() > 1 << 16 {
            cache.clear();
        }
        cache.insert(lattice_hash, n.clone());
        n
    }

    /// As [`Order::next`], but among the first `k` voxels and the first `k`
    /// cells still to do in the order, only those that some pose of `l` can
    /// act on now (a voxel with a face to lift it from, a cell beside the
    /// structure with room above it) and that keep the dry run's ways open
    /// (`trellis_compiler::way`). Robots given work that no pose can do yet
    /// only stand by it, which at scale leaves most of them idle; work taken
    /// further on in the order than its first `k` leaves the early work as
    /// thin rims and sealed cells.
    pub fn workable(&self, l: &Lattice, lattice_hash: u64, k: usize, dead: &DeadEnds, plane: Option<Plane>) -> Next {
        if let Some(n) = self.workable.borrow().get(&lattice_hash) {
            return n.clone();
        }
        let can = |c: Cell, goal| !acting_poses(l, plane, c, goal).is_empty();
        // The ways' rules keep the dry run's way of the work still to do
        // open, so that work done in any order can always be finished: a
        // voxel is not removed while it is the foot of such a way, a cell
        // not filled while it is the body or lifting cell of one.
        let pending = |x: Cell| {
            if l.contains(x) {
                self.removing.contains(&x)
            } else {
                self.adding.contains(&x)
            }
        };
        let way = |x: Cell| self.via.get(&x).copied();
        let removable = |c: Cell| {
            let mut e = l.clone();
            e.remove(c);
            connected_after_change(&e, &[c], &[]) && !dead.seals(&e, &[c])
        };
        let n = (
            self.removals
                .iter()
                .copied()
                .filter(|&c| l.contains(c))
                .take(k)
                .filter(|&c| can(c, Goal::Detach) && !holds_up(c, &pending, &way) && removable(c))
                .collect(),
            // Cells only within the order's first `k`: filling one further
            // on can seal a cell before it (the dead-end test drops such
            // steps, and the robots carrying to it would wait for good).
            self.additions
                .iter()
                .copied()
                .filter(|&c| !l.contains(c))
                .take(k)
                .filter(|&c| can(c, Goal::Attach) && !blocks(c, &pending, &way))
                .collect(),
        );
        let mut cache = self.workable.borrow_mut();
        // A few hundred lattices: the search moves on, and each entry holds
        // up to 2 k cells (uncounted by the search's budget).
        if cache.len() > 256 {
            cache.clear();
        }
        cache.insert(lattice_hash, n.clone());
        n
    }
}
