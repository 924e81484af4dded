//! Distances the heuristics need, precomputed once per scenario.
//!
//! Voxel transport distances are breadth-first distances over the cells of
//! Γ0 ∪ Γf (the structure a carried voxel travels along), from every
//! disassembly cell to every assembly cell. They never change during a
//! search, so one table serves every state.

use crate::relaxed::Relaxed;
use rustc_hash::FxHashMap;
use std::rc::Rc;
use trellis_core::bfs::{cell_hops, Bfs, UNSEEN};
use trellis_core::{Cell, Configuration, Lattice, Scenario};

/// The distance tables of one scenario.
#[derive(Clone, Debug)]
pub struct DistTable {
    /// The disassembly cells, in lattice order.
    pub d_cells: Vec<Cell>,
    /// The assembly cells, in lattice order.
    pub a_cells: Vec<Cell>,
    /// Index of each disassembly cell in `d_cells`.
    pub d_index: FxHashMap<Cell, usize>,
    /// Index of each assembly cell in `a_cells`.
    pub a_index: FxHashMap<Cell, usize>,
    /// `transport[d * a_cells.len() + a]`: BFS distance from `d_cells[d]` to `a_cells[a]`.
    pub transport: Vec<u32>,
    /// Robot moves that every lattice of the search needs (the admissible
    /// bound's distances), over the same cells and the scaffold room.
    pub relaxed: Rc<Relaxed>,
    /// The cells of neither shape that scaffolds for the failed robots of
    /// the search's start may fill ([`trellis_core::foothold::scaffold_room`]);
    /// a voxel in one is a scaffold still to take away.
    pub scaffold_room: Vec<Cell>,
}

impl DistTable {
    /// Builds the tables for a search of `s` from `start`.
    pub fn new(s: &Scenario, start: &Configuration) -> Self {
        let scaffold_room = trellis_core::foothold::scaffold_room(s, start);
        let mut d_cells = Vec::new();
        let mut a_cells = Vec::new();
        for c in s.initial.iter() {
            if !s.target.contains(c) {
                d_cells.push(c);
            }
        }
        for c in s.target.iter() {
            if !s.initial.contains(c) {
                a_cells.push(c);
            }
        }
        let d_index = d_cells.iter().enumerate().map(|(i, c)| (*c, i)).collect();
        let a_index: FxHashMap<Cell, usize> = a_cells.iter().enumerate().map(|(i, c)| (*c, i)).collect();
        let na = a_cells.len();
        let mut transport = vec![u32::MAX; d_cells.len() * na];
        let inside = |c: Cell| s.initial.contains(c) || s.target.contains(c);
        let mut search = Bfs::new();
        for (di, &d) in d_cells.iter().enumerate() {
            cell_hops(&mut search, &s.initial, [d], inside);
            for (ai, &a) in a_cells.iter().enumerate() {
                let k = s.initial.index(a).map_or(UNSEEN, |i| search.dist(i));
                transport[di * na + ai] = if k == UNSEEN { u32::MAX } else { u32::from(k) };
            }
        }
        let relaxed = Rc::new(Relaxed::new(s, &d_cells, &a_cells, &scaffold_room));
        DistTable { d_cells, a_cells, d_index, a_index, transport, relaxed, scaffold_room }
    }

    /// How many scaffolds stand in `l`: each is a detach and an attach more.
    pub fn scaffolds(&self, l: &Lattice) -> i64 {
        self.scaffold_room.iter().filter(|&&c| l.contains(c)).count() as i64
    }

    /// Transport distance between disassembly cell `d` and assembly cell `a` (indices).
    #[inline]
    pub fn transport(&self, d: usize, a: usize) -> u32 {
        self.transport[d * self.a_cells.len() + a]
    }
}

/// L1 distance.
#[inline]
pub fn l1(a: Cell, b: Cell) -> i64 {
    (a - b).manhattan() as i64
}
