//! Cells, directions and planes of the simple cubic lattice.
//!
//! `Cell` is a small `Copy` type over `[i32; 3]` rather than a nalgebra
//! `Vector3<i32>`: the model only ever adds unit steps to integer cells, and
//! cells are hashed, ordered and (de)serialised as `[x, y, z]` millions of
//! times a second. A plain struct derives `Hash`/`Ord`, has `const`
//! constructors and serialises as the trace format's arrays with no adapter.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::ops::{Add, Sub};
use std::str::FromStr;

/// An integer lattice position `[x, y, z]`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, Default)]
#[serde(from = "[i32; 3]", into = "[i32; 3]")]
pub struct Cell {
    /// x coordinate.
    pub x: i32,
    /// y coordinate.
    pub y: i32,
    /// z coordinate.
    pub z: i32,
}

impl Cell {
    /// The cell `[x, y, z]`.
    pub const fn new(x: i32, y: i32, z: i32) -> Self {
        Cell { x, y, z }
    }

    /// The neighbour one step away along `d`.
    #[inline]
    pub fn step(self, d: Dir) -> Cell {
        self + d.vector()
    }

    /// The six face neighbours, in `Dir::ALL` order.
    #[inline]
    pub fn neighbours(self) -> impl Iterator<Item = Cell> {
        Dir::ALL.into_iter().map(move |d| self.step(d))
    }

    /// Whether `other` differs from `self` by exactly one direction.
    pub fn is_adjacent(self, other: Cell) -> bool {
        let d = other - self;
        d.x.abs() + d.y.abs() + d.z.abs() == 1
    }

    /// The coordinates as an array.
    pub const fn to_array(self) -> [i32; 3] {
        [self.x, self.y, self.z]
    }

    /// Component `axis` (0 = x, 1 = y, 2 = z).
    pub fn get(self, axis: usize) -> i32 {
        match axis {
            0 => self.x,
            1 => self.y,
            _ => self.z,
        }
    }

    /// Manhattan length of the vector.
    pub fn manhattan(self) -> i32 {
        self.x.abs() + self.y.abs() + self.z.abs()
    }

    /// L∞ (Chebyshev) length of the vector.
    #[inline]
    pub fn chebyshev(self) -> i32 {
        self.x.abs().max(self.y.abs()).max(self.z.abs())
    }

    /// The cube of edge `edge` (positive) the cell is in, in a grid of such
    /// cubes with one corner at the origin.
    #[inline]
    pub fn cube(self, edge: i32) -> [i32; 3] {
        [self.x.div_euclid(edge), self.y.div_euclid(edge), self.z.div_euclid(edge)]
    }
}

impl From<[i32; 3]> for Cell {
    fn from(a: [i32; 3]) -> Self {
        Cell::new(a[0], a[1], a[2])
    }
}

impl From<Cell> for [i32; 3] {
    fn from(c: Cell) -> Self {
        c.to_array()
    }
}

impl Add for Cell {
    type Output = Cell;
    #[inline]
    fn add(self, o: Cell) -> Cell {
        Cell::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl Sub for Cell {
    type Output = Cell;
    #[inline]
    fn sub(self, o: Cell) -> Cell {
        Cell::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl Add<Dir> for Cell {
    type Output = Cell;
    #[inline]
    fn add(self, d: Dir) -> Cell {
        self.step(d)
    }
}

impl fmt::Debug for Cell {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}, {}, {}]", self.x, self.y, self.z)
    }
}

impl fmt::Display for Cell {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// One of the six axis directions `+x -x +y -y +z -z`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Dir {
    /// `+x`
    PosX = 0,
    /// `-x`
    NegX = 1,
    /// `+y`
    PosY = 2,
    /// `-y`
    NegY = 3,
    /// `+z`
    PosZ = 4,
    /// `-z`
    NegZ = 5,
}

impl Dir {
    /// All six directions in a fixed order (the order of every enumeration).
    pub const ALL: [Dir; 6] = [Dir::PosX, Dir::NegX, Dir::PosY, Dir::NegY, Dir::PosZ, Dir::NegZ];

    /// The unit vector.
    #[inline]
    pub const fn vector(self) -> Cell {
        match self {
            Dir::PosX => Cell::new(1, 0, 0),
            Dir::NegX => Cell::new(-1, 0, 0),
            Dir::PosY => Cell::new(0, 1, 0),
            Dir::NegY => Cell::new(0, -1, 0),
            Dir::PosZ => Cell::new(0, 0, 1),
            Dir::NegZ => Cell::new(0, 0, -1),
        }
    }

    /// Index in `Dir::ALL`.
    #[inline]
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The direction with this index in `Dir::ALL`.
    pub const fn from_index(i: usize) -> Dir {
        Dir::ALL[i % 6]
    }

    /// The opposite direction.
    #[inline]
    pub const fn opposite(self) -> Dir {
        Dir::ALL[(self as usize) ^ 1]
    }

    /// The axis, 0 = x, 1 = y, 2 = z.
    #[inline]
    pub const fn axis(self) -> usize {
        (self as usize) >> 1
    }

    /// `self ⊥ other`: neither equal nor opposite.
    #[inline]
    pub const fn is_perpendicular(self, other: Dir) -> bool {
        self.axis() != other.axis()
    }

    /// The four directions perpendicular to `self`, in `Dir::ALL` order.
    #[inline]
    pub const fn tangents(self) -> [Dir; 4] {
        // A table: every move, search and view asks for these, and the loop
        // over `ALL` was a thirtieth of a swarm step.
        const BY_AXIS: [[Dir; 4]; 3] = [
            [Dir::PosY, Dir::NegY, Dir::PosZ, Dir::NegZ],
            [Dir::PosX, Dir::NegX, Dir::PosZ, Dir::NegZ],
            [Dir::PosX, Dir::NegX, Dir::PosY, Dir::NegY],
        ];
        BY_AXIS[self.axis()]
    }

    /// The direction from `a` to the adjacent cell `b`, if they are adjacent.
    pub fn between(a: Cell, b: Cell) -> Option<Dir> {
        let v = b - a;
        Dir::ALL.into_iter().find(|d| d.vector() == v)
    }

    /// The text form, `"+x"` etc.
    pub const fn as_str(self) -> &'static str {
        match self {
            Dir::PosX => "+x",
            Dir::NegX => "-x",
            Dir::PosY => "+y",
            Dir::NegY => "-y",
            Dir::PosZ => "+z",
            Dir::NegZ => "-z",
        }
    }
}

impl fmt::Display for Dir {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Dir {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Dir::ALL
            .into_iter()
            .find(|d| d.as_str() == s)
            .ok_or_else(|| format!("unknown direction `{s}` (expected one of +x -x +y -y +z -z)"))
    }
}

impl TryFrom<String> for Dir {
    type Error = String;
    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl From<Dir> for String {
    fn from(d: Dir) -> Self {
        d.as_str().to_string()
    }
}

/// A coordinate plane that restricts robots to two degrees of freedom.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Plane {
    /// Only `±x ±y`.
    Xy,
    /// Only `±x ±z`.
    Xz,
    /// Only `±y ±z`.
    Yz,
}

impl Plane {
    /// Whether direction `d` lies in this plane.
    #[inline]
    pub const fn contains(self, d: Dir) -> bool {
        let a = d.axis();
        match self {
            Plane::Xy => a != 2,
            Plane::Xz => a != 1,
            Plane::Yz => a != 0,
        }
    }

    /// The text form.
    pub const fn as_str(self) -> &'static str {
        match self {
            Plane::Xy => "xy",
            Plane::Xz => "xz",
            Plane::Yz => "yz",
        }
    }
}

impl FromStr for Plane {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "xy" => Ok(Plane::Xy),
            "xz" => Ok(Plane::Xz),
            "yz" => Ok(Plane::Yz),
            _ => Err(format!("unknown plane `{s}` (expected xy, xz or yz)")),
        }
    }
}

impl TryFrom<String> for Plane {
    type Error = String;
    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl From<Plane> for String {
    fn from(p: Plane) -> Self {
        p.as_str().to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_round_trip_and_are_consistent() {
        for d in Dir::ALL {
            assert_eq!(d.as_str().parse::<Dir>().unwrap(), d);
            assert_eq!(d.opposite().opposite(), d);
            assert_eq!(d.vector() + d.opposite().vector(), Cell::default());
            assert!(!d.is_perpendicular(d.opposite()));
            assert_eq!(d.tangents().len(), 4);
            assert!(d.tangents().iter().all(|t| t.is_perpendicular(d)));
            assert!(d.tangents().windows(2).all(|w| w[0] < w[1]), "in ALL order");
            assert_eq!(Dir::between(Cell::default(), d.vector()), Some(d));
        }
        assert!("+w".parse::<Dir>().is_err());
    }

    #[test]
    fn plane_membership() {
        assert!(Plane::Xy.contains(Dir::NegY));
        assert!(!Plane::Xy.contains(Dir::PosZ));
        assert!(!Plane::Yz.contains(Dir::PosX));
    }
}
