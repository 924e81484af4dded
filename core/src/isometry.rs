//! The isometries of the cubic lattice: an integer 3 × 3 matrix (a signed
//! permutation: one of the 48 rotations and reflections that fix the
//! origin) and a shift, `c -> M c + shift`, as `nalgebra` integer matrices.
//! They turn shapes (`crate::shape`'s `rotate`) and carry plans onto parts
//! that are images of each other (the planner's symmetry).
//!
//! Plain integer code stays where a cell is only added to or stepped by
//! one unit vector (`Cell`'s arithmetic, every step rule): a matrix there
//! would cost a multiplication for an addition.

use crate::cell::{Cell, Dir};
use crate::robot::Pose;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// A coordinate axis (a scenario's `rotate` names one).
#[derive(Clone, Copy, PartialEq, Eq, Debug, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// The x axis.
    X,
    /// The y axis.
    Y,
    /// The z axis.
    Z,
}

/// A map `c -> m c + shift` of the lattice, `m` a signed permutation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Iso {
    m: Matrix3<i32>,
    shift: Vector3<i32>,
}

fn vector(c: Cell) -> Vector3<i32> {
    Vector3::new(c.x, c.y, c.z)
}

fn cell(v: Vector3<i32>) -> Cell {
    Cell::new(v.x, v.y, v.z)
}

impl Iso {
    /// The 48 maps that fix the origin, each once.
    pub fn linear() -> impl Iterator<Item = Iso> {
        const PERMS: [[usize; 3]; 6] = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
        PERMS.into_iter().flat_map(|perm| {
            (0..8).map(move |s| {
                let mut m = Matrix3::zeros();
                for (row, &col) in perm.iter().enumerate() {
                    m[(row, col)] = if s >> row & 1 == 1 { -1 } else { 1 };
                }
                Iso { m, shift: Vector3::zeros() }
            })
        })
    }

    /// `turns` quarter turns about `axis` (right-hand rule), fixing the origin.
    pub fn quarter_turns(axis: Axis, turns: i32) -> Iso {
        let one: Matrix3<i32> = match axis {
            Axis::X => Matrix3::new(1, 0, 0, 0, 0, -1, 0, 1, 0),
            Axis::Y => Matrix3::new(0, 0, 1, 0, 1, 0, -1, 0, 0),
            Axis::Z => Matrix3::new(0, -1, 0, 1, 0, 0, 0, 0, 1),
        };
        let m = (0..turns.rem_euclid(4)).fold(Matrix3::identity(), |acc, _| one * acc);
        Iso { m, shift: Vector3::zeros() }
    }

    /// The same map followed by a shift, so that it takes `from` to `to`.
    pub fn taking(self, from: Cell, to: Cell) -> Iso {
        Iso { shift: vector(to) - self.m * vector(from), ..self }
    }

    /// The image of cell `c` under the map without its shift.
    pub fn turn(&self, c: Cell) -> Cell {
        cell(self.m * vector(c))
    }

    /// The image of cell `c`.
    pub fn cell(&self, c: Cell) -> Cell {
        cell(self.m * vector(c) + self.shift)
    }

    /// The image of direction `d`.
    pub fn dir(&self, d: Dir) -> Dir {
        let o = Cell::new(0, 0, 0);
        let v = self.turn(o.step(d));
        Dir::ALL.into_iter().find(|&e| o.step(e) == v).expect("a signed permutation maps unit steps to unit steps")
    }

    /// The image of pose `p`.
    pub fn pose(&self, p: Pose) -> Pose {
        Pose::new(self.cell(p.foot), self.dir(p.normal))
    }
}

#[cfg(test)]
mod tests {
    use super::Axis;
    use super::*;

    #[test]
    fn there_are_48_and_each_keeps_unit_steps_and_opposites() {
        let all: Vec<Iso> = Iso::linear().collect();
        assert_eq!(all.len(), 48);
        for (i, a) in all.iter().enumerate() {
            assert!(all[i + 1..].iter().all(|b| b != a), "distinct");
            assert_eq!(a.m * a.m.transpose(), Matrix3::identity(), "orthogonal");
            for d in Dir::ALL {
                assert_eq!(a.dir(d.opposite()), a.dir(d).opposite());
            }
        }
    }

    #[test]
    fn quarter_turns_follow_the_right_hand_rule_and_four_are_none() {
        let x = Cell::new(1, 0, 0);
        assert_eq!(Iso::quarter_turns(Axis::Z, 1).turn(x), Cell::new(0, 1, 0));
        assert_eq!(Iso::quarter_turns(Axis::Z, -1).turn(x), Cell::new(0, -1, 0));
        assert_eq!(Iso::quarter_turns(Axis::Y, 1).turn(Cell::new(0, 0, 1)), x);
        assert_eq!(Iso::quarter_turns(Axis::X, 1).turn(Cell::new(0, 1, 0)), Cell::new(0, 0, 1));
        for axis in [Axis::X, Axis::Y, Axis::Z] {
            assert_eq!(Iso::quarter_turns(axis, 4), Iso::quarter_turns(axis, 0));
            assert!(Iso::linear().any(|i| i == Iso::quarter_turns(axis, 1)));
        }
    }

    #[test]
    fn a_map_taking_one_cell_to_another_does() {
        let iso = Iso::quarter_turns(Axis::Z, 1).taking(Cell::new(2, 0, 0), Cell::new(5, 5, 5));
        assert_eq!(iso.cell(Cell::new(2, 0, 0)), Cell::new(5, 5, 5));
        assert_eq!(iso.cell(Cell::new(3, 0, 0)), Cell::new(5, 6, 5));
    }
}
