//! The lattice: the set of cells that hold a voxel, as a dense bit grid over
//! the scenario's bounds.
//!
//! Every scenario has bounds (explicit or derived), and rule 9 keeps every
//! voxel inside them, so a dense grid is always available: membership is one
//! shift and mask, with no hashing. Cells outside the bounds simply hold no
//! voxel.

use crate::cell::{Cell, Dir};
use serde::{Deserialize, Serialize};

/// Inclusive axis-aligned box `min..=max`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Lowest corner (inclusive).
    pub min: Cell,
    /// Highest corner (inclusive).
    pub max: Cell,
}

impl Bounds {
    /// The box `min..=max`.
    pub fn new(min: Cell, max: Cell) -> Self {
        Bounds { min, max }
    }

    /// Whether `c` lies inside.
    #[inline]
    pub fn contains(&self, c: Cell) -> bool {
        c.x >= self.min.x
            && c.y >= self.min.y
            && c.z >= self.min.z
            && c.x <= self.max.x
            && c.y <= self.max.y
            && c.z <= self.max.z
    }

    /// Whether `min <= max` on every axis.
    pub fn is_valid(&self) -> bool {
        self.min.x <= self.max.x && self.min.y <= self.max.y && self.min.z <= self.max.z
    }

    /// Side lengths.
    #[inline]
    pub fn dims(&self) -> [usize; 3] {
        // In i64: a box spanning the whole i32 range has 2^32 cells a side.
        let side = |lo: i32, hi: i32| (hi as i64 - lo as i64 + 1).max(0) as usize;
        [side(self.min.x, self.max.x), side(self.min.y, self.max.y), side(self.min.z, self.max.z)]
    }

    /// Number of cells (saturating: a volume past `usize` is past every limit).
    pub fn volume(&self) -> usize {
        let d = self.dims();
        d[0].saturating_mul(d[1]).saturating_mul(d[2])
    }

    /// The box grown by `k` on every side.
    pub fn grown(&self, k: i32) -> Bounds {
        Bounds::new(self.min - Cell::new(k, k, k), self.max + Cell::new(k, k, k))
    }

    /// The smallest box holding both.
    pub fn union(&self, o: &Bounds) -> Bounds {
        Bounds::new(
            Cell::new(self.min.x.min(o.min.x), self.min.y.min(o.min.y), self.min.z.min(o.min.z)),
            Cell::new(self.max.x.max(o.max.x), self.max.y.max(o.max.y), self.max.z.max(o.max.z)),
        )
    }

    /// The smallest box holding every cell of `cells`, or `None` when empty.
    pub fn around(cells: impl IntoIterator<Item = Cell>) -> Option<Bounds> {
        let mut it = cells.into_iter();
        let first = it.next()?;
        let mut b = Bounds::new(first, first);
        for c in it {
            b = b.union(&Bounds::new(c, c));
        }
        Some(b)
    }

    /// Every cell, x fastest, then y, then z.
    pub fn cells(&self) -> impl Iterator<Item = Cell> + '_ {
        let b = *self;
        (b.min.z..=b.max.z).flat_map(move |z| {
            (b.min.y..=b.max.y).flat_map(move |y| (b.min.x..=b.max.x).map(move |x| Cell::new(x, y, z)))
        })
    }
}

/// A set of cells over fixed bounds, one bit a cell.
#[derive(Clone, PartialEq, Eq, Hash)]
pub struct Lattice {
    bounds: Bounds,
    sx: usize,
    sxy: usize,
    bits: Vec<u64>,
    count: usize,
}

impl std::fmt::Debug for Lattice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Lattice").field("bounds", &self.bounds).field("count", &self.count).finish()
    }
}

impl Lattice {
    /// An empty lattice over `bounds`.
    pub fn new(bounds: Bounds) -> Self {
        let d = bounds.dims();
        let n = d[0] * d[1] * d[2];
        Lattice { bounds, sx: d[0], sxy: d[0] * d[1], bits: vec![0; n.div_ceil(64)], count: 0 }
    }

    /// A lattice over `bounds` holding `cells`; cells outside are returned as `Err`.
    pub fn from_cells(bounds: Bounds, cells: impl IntoIterator<Item = Cell>) -> Result<Self, Cell> {
        let mut l = Lattice::new(bounds);
        for c in cells {
            if !l.insert(c) && !bounds.contains(c) {
                return Err(c);
            }
        }
        Ok(l)
    }

    /// The bounds this lattice lives in.
    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    /// Number of voxels.
    pub fn len(&self) -> usize {
        self.count
    }

    /// Whether there is no voxel.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Dense index of an in-bounds cell.
    #[inline]
    pub fn index(&self, c: Cell) -> Option<usize> {
        if !self.bounds.contains(c) {
            return None;
        }
        let m = self.bounds.min;
        Some((c.x - m.x) as usize + (c.y - m.y) as usize * self.sx + (c.z - m.z) as usize * self.sxy)
    }

    /// The neighbour of in-bounds cell `c` (dense index `i`) toward `d`
    /// with its index, if it is in bounds: one comparison along `d`'s
    /// axis instead of [`Lattice::index`]'s six and its products.
    #[inline]
    pub fn neighbour_index(&self, c: Cell, i: usize, d: Dir) -> Option<(Cell, usize)> {
        let n = c.step(d);
        let (v, lo, hi, stride) = match d.axis() {
            0 => (n.x, self.bounds.min.x, self.bounds.max.x, 1),
            1 => (n.y, self.bounds.min.y, self.bounds.max.y, self.sx),
            _ => (n.z, self.bounds.min.z, self.bounds.max.z, self.sxy),
        };
        if v < lo || v > hi {
            return None;
        }
        Some((n, if d.index() & 1 == 0 { i + stride } else { i - stride }))
    }

    /// The cell of a dense index.
    #[inline]
    pub fn cell_of(&self, i: usize) -> Cell {
        let m = self.bounds.min;
        let z = i / self.sxy;
        let r = i % self.sxy;
        Cell::new(m.x + (r % self.sx) as i32, m.y + (r / self.sx) as i32, m.z + z as i32)
    }

    /// Number of dense indices (the bounds' volume).
    pub fn capacity(&self) -> usize {
        self.bounds.volume()
    }

    /// Whether `c` holds a voxel.
    #[inline]
    pub fn contains(&self, c: Cell) -> bool {
        match self.index(c) {
            Some(i) => self.bits[i >> 6] >> (i & 63) & 1 == 1,
            None => false,
        }
    }

    /// Whether the cell with dense index `i` holds a voxel.
    #[inline]
    pub fn contains_index(&self, i: usize) -> bool {
        self.bits[i >> 6] >> (i & 63) & 1 == 1
    }

    /// Places a voxel; false when already there or out of bounds.
    pub fn insert(&mut self, c: Cell) -> bool {
        let Some(i) = self.index(c) else { return false };
        let w = &mut self.bits[i >> 6];
        let m = 1u64 << (i & 63);
        if *w & m != 0 {
            return false;
        }
        *w |= m;
        self.count += 1;
        true
    }

    /// Removes a voxel; false when there was none.
    pub fn remove(&mut self, c: Cell) -> bool {
        let Some(i) = self.index(c) else { return false };
        let w = &mut self.bits[i >> 6];
        let m = 1u64 << (i & 63);
        if *w & m == 0 {
            return false;
        }
        *w &= !m;
        self.count -= 1;
        true
    }

    /// Replaces the bits of word `i` under `mask` by those of `bits`, for
    /// callers that keep whole words (the cells of other words and of
    /// this one off the mask are unchanged; bits off the mask are ignored).
    #[inline]
    pub fn set_word_masked(&mut self, i: usize, mask: u64, bits: u64) {
        let w = &mut self.bits[i];
        let new = (*w & !mask) | (bits & mask);
        self.count = self.count + new.count_ones() as usize - w.count_ones() as usize;
        *w = new;
    }

    /// Every voxel, in dense-index order (x fastest, then y, then z).
    pub fn iter(&self) -> impl Iterator<Item = Cell> + '_ {
        self.bits.iter().enumerate().flat_map(move |(wi, &w)| {
            let mut w = w;
            std::iter::from_fn(move || {
                if w == 0 {
                    return None;
                }
                let b = w.trailing_zeros() as usize;
                w &= w - 1;
                Some(self.cell_of(wi * 64 + b))
            })
        })
    }

    /// The raw bit words (for hashing and fast comparisons).
    pub fn words(&self) -> &[u64] {
        &self.bits
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn insert_remove_iterate() {
        let b = Bounds::new(Cell::new(-2, -1, 0), Cell::new(3, 4, 2));
        let mut l = Lattice::new(b);
        assert!(l.insert(Cell::new(-2, -1, 0)));
        assert!(l.insert(Cell::new(3, 4, 2)));
        assert!(!l.insert(Cell::new(3, 4, 2)));
        assert!(!l.insert(Cell::new(9, 9, 9)));
        assert_eq!(l.len(), 2);
        let v: Vec<Cell> = l.iter().collect();
        assert_eq!(v, vec![Cell::new(-2, -1, 0), Cell::new(3, 4, 2)]);
        for c in b.cells() {
            assert_eq!(l.cell_of(l.index(c).unwrap()), c);
        }
        assert!(l.remove(Cell::new(-2, -1, 0)));
        assert!(!l.contains(Cell::new(-2, -1, 0)));
        assert_eq!(l.len(), 1);
    }
}
