//! The compiler's order as a list: every voxel to remove and every cell to
//! fill, in rank order, with each cell's place in it. Derived once from the
//! map (plain data every robot of a run can share), it is what a robot's
//! [`Belief`](crate::belief::Belief) walks to find the front of the order.

use rustc_hash::FxHashMap;
use trellis_compiler::map::NO_RANK;
use trellis_compiler::GradientMap;
use trellis_core::{Cell, Lattice};

/// The work of a map in rank order, by kind (0: additions, 1: removals).
#[derive(Clone, Debug)]
pub struct WorkList {
    /// Per kind: (rank, cell), sorted.
    items: [Vec<(u32, Cell)>; 2],
    /// Cell -> (kind, position in `items[kind]`).
    place: FxHashMap<Cell, (bool, u32)>,
    /// The start shape as the map has it (every belief starts from it).
    start: Lattice,
    /// Work cell -> the work that must be done once it is (see
    /// [`WorkList::implied_by`]).
    implied: FxHashMap<Cell, Vec<Cell>>,
}

impl WorkList {
    /// The work of `map`.
    pub fn new(map: &GradientMap) -> Self {
        let mut items: [Vec<(u32, Cell)>; 2] = [Vec::new(), Vec::new()];
        let mut start = Lattice::new(map.bounds);
        for c in map.bounds.cells() {
            if map.is_disassembly(c) || map.is_intersection(c) {
                start.insert(c);
            }
            if map.is_disassembly(c) && map.remove_rank(c) != NO_RANK {
                items[1].push((map.remove_rank(c), c));
            } else if map.is_assembly(c) && map.add_rank(c) != NO_RANK {
                items[0].push((map.add_rank(c), c));
            }
        }
        let mut place = FxHashMap::default();
        for (kind, v) in items.iter_mut().enumerate() {
            v.sort_unstable();
            for (i, &(_, c)) in v.iter().enumerate() {
                place.insert(c, (kind == 1, i as u32));
            }
        }
        let implied = if map.ways { implications(map, &place) } else { FxHashMap::default() };
        WorkList { items, place, start, implied }
    }

    /// The work that must be done once work `c` is, by the two rules that
    /// keep the dry run's ways open (`trellis_compiler::way`), which every
    /// robot's policy keeps over what it sees: a cell is not filled while
    /// it is the body or the lifting cell of the way of work still to do,
    /// and a voxel is not removed while it is the foot of one. So a cell
    /// found filled (a voxel found removed) tells that the work whose way
    /// it is in was done before; and news of the last cells of a region,
    /// which robots on its surface see, tells of the cells under them that
    /// no robot can see any more. Empty for a map without ways.
    pub fn implied_by(&self, c: Cell) -> &[Cell] {
        self.implied.get(&c).map_or(&[], Vec::as_slice)
    }

    /// The start shape: the voxels of the map's intersection and disassembly regions.
    pub fn start(&self) -> &Lattice {
        &self.start
    }

    /// The items of one kind (`removal` or not), in rank order.
    pub fn items(&self, removal: bool) -> &[(u32, Cell)] {
        &self.items[removal as usize]
    }

    /// Whether `c` is work, of which kind (`true`: a removal), and its place.
    pub fn place(&self, c: Cell) -> Option<(bool, u32)> {
        self.place.get(&c).copied()
    }

    /// How many items of each kind: (additions, removals).
    pub fn len(&self) -> (usize, usize) {
        (self.items[0].len(), self.items[1].len())
    }

    /// Whether there is no work at all.
    pub fn is_empty(&self) -> bool {
        self.place.is_empty()
    }
}

/// The implications of [`WorkList::implied_by`]: for each work cell, the
/// work whose way has it as body or lifting cell (when it is a cell to
/// fill) or as foot (when it is a voxel to remove).
fn implications(map: &GradientMap, place: &FxHashMap<Cell, (bool, u32)>) -> FxHashMap<Cell, Vec<Cell>> {
    let mut implied: FxHashMap<Cell, Vec<Cell>> = FxHashMap::default();
    let mut imply = |by: Cell, removal: bool, x: Cell| {
        if place.get(&by).is_some_and(|p| p.0 == removal) {
            implied.entry(by).or_default().push(x);
        }
    };
    let mut work: Vec<Cell> = place.keys().copied().collect();
    work.sort_unstable();
    for x in work {
        let Some(w) = map.way(x) else { continue };
        imply(w.body(x), false, x);
        imply(w.lift(x), false, x);
        imply(w.foot(x), true, x);
    }
    implied
}
