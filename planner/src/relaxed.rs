//! Moves that every lattice of a run needs at least: breadth-first
//! distances over the relaxed move graph (`trellis_compiler::fields::
//! face_bfs_relaxed`: a foot on any cell of Γ0 ∪ Γf or of the room that
//! scaffolds of the search's failed robots may fill, a body on any cell
//! outside the intersection, every concave, flat and convex move), which
//! holds every move of every lattice the search can pass through. So they are
//! lower bounds on the moves between two poses whatever is built or taken
//! away meanwhile, which exact mode's admissible bound needs; L∞
//! distances (less two for the reach of a foot) call most carries free,
//! and give bounds far below the plans.
//!
//! The graph is undirected (every relaxed move has its reverse, as in
//! [`crate::reach`]), so one search from the poses that can act on a cell
//! gives the distance of every pose to them.

use trellis_compiler::fields::{face_bfs_relaxed, intersection, union, FAR};
use trellis_core::{Cell, Lattice, Pose, Scenario};

/// Stands for "no way at all" in the bound (far above any real distance,
/// far below an overflow when summed).
const NONE: i64 = 1 << 20;

/// The relaxed distances of one scenario.
#[derive(Clone, Debug)]
pub struct Relaxed {
    union: Lattice,
    /// Per assembly cell (the distance table's order): moves from each face
    /// to a pose that can fill it.
    to_a: Vec<Vec<u16>>,
    /// Per disassembly cell: moves from each face to a pose that can lift it.
    to_d: Vec<Vec<u16>>,
    /// `carry[d * a_count + a]`: moves from a pose that can lift `d` to one
    /// that can fill `a`.
    carry: Vec<i64>,
    a_count: usize,
}

impl Relaxed {
    /// The distances for `s`, over its disassembly cells `d_cells` and
    /// assembly cells `a_cells`; a foot may also stand on the cells of
    /// `room`, which scaffolds may fill ([`trellis_core::foothold::scaffold_room`]).
    pub fn new(s: &Scenario, d_cells: &[Cell], a_cells: &[Cell], room: &[Cell]) -> Self {
        let (mut u, fixed) = (union(s), intersection(s));
        for &c in room {
            u.insert(c);
        }
        let plane = s.rules().plane;
        // A pose acts on `c` from a foot next to it, lifting through a cell
        // that is not filled for good.
        let field = |c: Cell| {
            face_bfs_relaxed(&u, &fixed, plane, |p: Pose| {
                !fixed.contains(c.step(p.normal)) && p.directions(plane).any(|t| p.foot.step(t) == c)
            })
        };
        let to_a: Vec<Vec<u16>> = a_cells.iter().map(|&a| field(a)).collect();
        let to_d: Vec<Vec<u16>> = d_cells.iter().map(|&d| field(d)).collect();
        let mut carry = Vec::with_capacity(d_cells.len() * a_cells.len());
        for &d in d_cells {
            for f in &to_a {
                carry.push(Pose::acting_on(d, plane).map(|(_, p)| at(&u, f, p)).min().unwrap_or(NONE));
            }
        }
        Relaxed { union: u, to_a, to_d, carry, a_count: a_cells.len() }
    }

    /// Where `p`'s distances are in the fields (none: out of bounds): found
    /// once per pose, then read for many cells.
    #[inline]
    pub fn face(&self, p: Pose) -> Option<usize> {
        self.union.pose_index(p)
    }

    /// Moves from the pose at `face` ([`Relaxed::face`]) to one that can
    /// fill assembly cell number `a`.
    #[inline]
    pub fn to_assembly_at(&self, a: usize, face: Option<usize>) -> i64 {
        far(face.map(|i| self.to_a[a][i]))
    }

    /// Moves from the pose at `face` to one that can lift disassembly voxel
    /// number `d`.
    #[inline]
    pub fn to_disassembly_at(&self, d: usize, face: Option<usize>) -> i64 {
        far(face.map(|i| self.to_d[d][i]))
    }

    /// Moves between a pose that can lift voxel `d` and one that can fill
    /// cell `a` (either way).
    pub fn carry(&self, d: usize, a: usize) -> i64 {
        self.carry[d * self.a_count + a]
    }
}

fn at(u: &Lattice, field: &[u16], p: Pose) -> i64 {
    far(u.pose_index(p).map(|i| field[i]))
}

#[inline]
fn far(k: Option<u16>) -> i64 {
    match k {
        Some(FAR) | None => NONE,
        Some(k) => k as i64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use trellis_core::Dir;

    #[test]
    fn a_carry_along_a_row_costs_at_least_the_moves_between_its_ends() {
        // A row of five: the voxel at x = 0 goes to x = 5. A robot lifting
        // it stands on x = 1 and filling x = 5 it stands on x = 4, three
        // flat moves apart, which no lattice on the way can shorten.
        let src = "name = \"row\"\n[initial]\ncells = [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0], [4, 0, 0]]\n\
                   [target]\ncells = [[1, 0, 0], [2, 0, 0], [3, 0, 0], [4, 0, 0], [5, 0, 0]]\n\
                   [[robots]]\nid = 0\nfoot = [2, 0, 0]\nnormal = \"+z\"\n";
        let s = Scenario::from_toml(src, "row").expect("a valid scenario");
        let r = Relaxed::new(&s, &[Cell::new(0, 0, 0)], &[Cell::new(5, 0, 0)], &[]);
        assert_eq!(r.carry(0, 0), 3);
        let at = r.face(Pose::new(Cell::new(2, 0, 0), Dir::PosZ));
        assert_eq!(r.to_assembly_at(0, at), 2);
        assert_eq!(r.to_disassembly_at(0, at), 1);
    }
}
