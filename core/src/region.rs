//! Region classification: assembly, disassembly, intersection, void.

use crate::lattice::Lattice;
use serde::{Deserialize, Serialize};

/// The type of a cell given Γ0 and Γf.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Region {
    /// In Γf, not in Γ0: to be filled.
    Assembly,
    /// In Γ0, not in Γf: to be removed.
    Disassembly,
    /// In both.
    Intersection,
    /// In neither.
    Void,
}

impl Region {
    /// The region of a cell in Γ0 (`initial`) and Γf (`target`).
    #[inline]
    pub fn classify(initial: bool, target: bool) -> Region {
        match (initial, target) {
            (false, true) => Region::Assembly,
            (true, false) => Region::Disassembly,
            (true, true) => Region::Intersection,
            (false, false) => Region::Void,
        }
    }
}

/// How many cells of each kind.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default, Serialize, Deserialize)]
pub struct RegionCounts {
    /// Cells to fill.
    pub assembly: usize,
    /// Voxels to remove.
    pub disassembly: usize,
    /// Cells in both shapes.
    pub intersection: usize,
}

impl RegionCounts {
    /// Counts the regions of two lattices over the same bounds, word by word.
    pub fn of(initial: &Lattice, target: &Lattice) -> RegionCounts {
        assert_eq!(initial.bounds(), target.bounds(), "lattices over different bounds");
        let mut c = RegionCounts::default();
        for (a, b) in initial.words().iter().zip(target.words()) {
            c.assembly += (!a & b).count_ones() as usize;
            c.disassembly += (a & !b).count_ones() as usize;
            c.intersection += (a & b).count_ones() as usize;
        }
        c
    }
}
