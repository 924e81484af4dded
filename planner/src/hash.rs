//! Zobrist hashing of planner states.
//!
//! The lattice part is the XOR of one key per occupied changeable cell
//! (assembly and disassembly cells, and where a search has failed robots the
//! cells their scaffolds may fill; the rest never change), so
//! a detach or attach updates it with one XOR. The robot part mixes each
//! robot's index, pose, carrying and failed bits.

use trellis_core::{Cell, Lattice, Robot};

/// SplitMix64: a fast, well-mixed 64-bit hash of one word.
#[inline]
pub fn mix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// Keys for the cells of one scenario's bounds.
#[derive(Clone, Debug)]
pub struct Zobrist {
    bounds_lattice: Lattice,
}

impl Zobrist {
    /// Keys over the bounds of `l`.
    pub fn new(l: &Lattice) -> Self {
        Zobrist { bounds_lattice: Lattice::new(*l.bounds()) }
    }

    /// The key of a cell.
    #[inline]
    pub fn cell_key(&self, c: Cell) -> u64 {
        mix(self.bounds_lattice.index(c).map_or(u64::MAX, |i| i as u64) ^ 0xA5A5_0000_0000_0000)
    }

    /// The lattice part over the changeable cells.
    pub fn lattice_hash(&self, l: &Lattice, changeable: &[Cell]) -> u64 {
        changeable.iter().filter(|c| l.contains(**c)).fold(0, |h, c| h ^ self.cell_key(*c))
    }

    /// The key of robot number `i` in its state.
    #[inline]
    pub fn robot_key(&self, i: usize, r: &Robot) -> u64 {
        let foot = self.bounds_lattice.index(r.pose.foot).map_or(u64::MAX >> 8, |x| x as u64);
        let code = (foot * 6 + r.pose.normal.index() as u64) << 2 | (r.carrying as u64) << 1 | r.failed as u64;
        mix(code ^ ((i as u64) << 52) ^ 0x5A5A)
    }

    /// The whole state's hash.
    pub fn state_hash(&self, lattice_hash: u64, robots: &[Robot]) -> u64 {
        robots.iter().enumerate().fold(lattice_hash, |h, (i, r)| h ^ self.robot_key(i, r))
    }
}

/// The cells a plan of `scenario` from `start` changes (to empty, then to
/// fill, and the room of its scaffolds,
/// [`trellis_core::foothold::scaffold_room`]): the only ones whose contents
/// differ between its lattices, so the only ones a lattice hash and a
/// cached configuration need.
pub fn changeable(scenario: &trellis_core::Scenario, start: &trellis_core::Configuration) -> Vec<Cell> {
    let (initial, target) = (&scenario.initial, &scenario.target);
    let moved = initial.iter().filter(|c| !target.contains(*c)).chain(target.iter().filter(|c| !initial.contains(*c)));
    moved.chain(trellis_core::foothold::scaffold_room(scenario, start)).collect()
}
