//! Shapes: the functional description of a voxel set used by scenario files.

use crate::cell::Cell;
use crate::isometry::{Axis, Iso};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// The most cells evaluating one shape may enumerate: its boxes' volumes,
/// its spheres' bounding boxes, its lists and grids, summed over every
/// part of a union, intersection or difference. Checked on the shape as
/// written, before anything is enumerated or allocated, so that a few
/// bytes of TOML (a union of large boxes, a large sphere) are refused at
/// once with this limit named, not after seconds and gigabytes. 2^21
/// cells take about 30 MiB as a sorted set: ten times the largest bundled
/// or benchmarked shape (the 100,000-voxel box is 20 times smaller).
pub const MAX_SHAPE_WORK: u64 = 1 << 21;

/// The largest number of cells one shape may produce.
pub const MAX_SHAPE_CELLS: usize = MAX_SHAPE_WORK as usize;

/// A set of cells, described functionally.
#[derive(Clone, PartialEq, Debug, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Shape {
    /// Every cell of the inclusive box `min..=max`.
    Box {
        /// Lowest corner.
        min: Cell,
        /// Highest corner.
        max: Cell,
    },
    /// An explicit list of cells.
    Cells(Vec<Cell>),
    /// ASCII art: `grid[k]` is z-layer `origin.z + k`, a list of rows, row 0
    /// the highest y; `#` is a voxel, `.` (or a space) none.
    Layers {
        /// The cell of the first character of the last row of layer 0.
        #[serde(default)]
        origin: Cell,
        /// The layers.
        grid: Vec<Vec<String>>,
    },
    /// Every cell whose centre is within `radius` of `center`.
    Sphere {
        /// The centre (may be fractional).
        center: [f64; 3],
        /// The radius.
        radius: f64,
    },
    /// Cells in any of the shapes.
    Union(Vec<Shape>),
    /// Cells in all of the shapes.
    Intersection(Vec<Shape>),
    /// Cells of the first shape not in any of the others.
    Difference(Vec<Shape>),
    /// The shape moved by `by`.
    Translate {
        /// The offset.
        by: Cell,
        /// The shape.
        shape: std::boxed::Box<Shape>,
    },
    /// The shape turned by `turns` quarter turns (right-hand rule) about the
    /// line through `about` parallel to `axis`.
    Rotate {
        /// The axis of rotation.
        axis: Axis,
        /// Quarter turns, counter-clockwise looking down the axis; may be negative.
        turns: i32,
        /// A point on the axis (half-integer coordinates are fine when they
        /// map cells onto cells).
        #[serde(default)]
        about: [f64; 3],
        /// The shape.
        shape: std::boxed::Box<Shape>,
    },
}

impl Shape {
    /// The cells of the shape, sorted and without repeats; an error says
    /// which part of the shape is wrong.
    pub fn cells(&self) -> Result<BTreeSet<Cell>, String> {
        let work = self.work();
        if work > MAX_SHAPE_WORK {
            return Err(format!(
                "evaluating the shape enumerates {work} cells or more, past the limit of {MAX_SHAPE_WORK}"
            ));
        }
        let out = self.eval()?;
        if out.len() > MAX_SHAPE_CELLS {
            return Err(format!("shape has {} cells, more than the limit of {MAX_SHAPE_CELLS}", out.len()));
        }
        Ok(out)
    }

    /// How many cells evaluating the shape enumerates, at most (saturating):
    /// what [`MAX_SHAPE_WORK`] bounds.
    pub fn work(&self) -> u64 {
        let span = |lo: f64, hi: f64| if hi >= lo { (hi - lo + 1.0).min(u32::MAX as f64) as u64 } else { 0 };
        match self {
            Shape::Box { min, max } => {
                let d = |a: i32, b: i32| if b >= a { (b as i64 - a as i64 + 1) as u64 } else { 0 };
                d(min.x, max.x).saturating_mul(d(min.y, max.y)).saturating_mul(d(min.z, max.z))
            }
            Shape::Cells(v) => v.len() as u64,
            Shape::Layers { grid, .. } => grid.iter().flatten().map(|row| row.chars().count() as u64).sum(),
            Shape::Sphere { center, radius } => {
                if !(radius.is_finite() && center.iter().all(|c| c.is_finite())) {
                    return 0; // refused by its evaluation, with its own message
                }
                let side = |c: f64| span((c - radius).floor(), (c + radius).ceil());
                side(center[0]).saturating_mul(side(center[1])).saturating_mul(side(center[2]))
            }
            Shape::Union(v) | Shape::Intersection(v) | Shape::Difference(v) => {
                v.iter().fold(0u64, |w, s| w.saturating_add(s.work()))
            }
            Shape::Translate { shape, .. } | Shape::Rotate { shape, .. } => shape.work(),
        }
    }

    fn eval(&self) -> Result<BTreeSet<Cell>, String> {
        match self {
            Shape::Box { min, max } => {
                if min.x > max.x || min.y > max.y || min.z > max.z {
                    return Err(format!("box: min {min} is above max {max} on some axis"));
                }
                let b = crate::lattice::Bounds::new(*min, *max);
                if b.volume() > MAX_SHAPE_CELLS {
                    return Err(format!("box: {} cells, more than the limit of {MAX_SHAPE_CELLS}", b.volume()));
                }
                Ok(b.cells().collect())
            }
            Shape::Cells(v) => Ok(v.iter().copied().collect()),
            Shape::Layers { origin, grid } => layers(origin, grid),
            Shape::Sphere { center, radius } => {
                if !(radius.is_finite() && *radius >= 0.0 && center.iter().all(|c| c.is_finite())) {
                    return Err("sphere: center and radius must be finite, radius >= 0".into());
                }
                let lo = |c: f64| (c - radius).floor() as i32;
                let hi = |c: f64| (c + radius).ceil() as i32;
                let mut out = BTreeSet::new();
                for z in lo(center[2])..=hi(center[2]) {
                    for y in lo(center[1])..=hi(center[1]) {
                        for x in lo(center[0])..=hi(center[0]) {
                            let d2 = (x as f64 - center[0]).powi(2)
                                + (y as f64 - center[1]).powi(2)
                                + (z as f64 - center[2]).powi(2);
                            if d2 <= radius * radius + 1e-9 {
                                out.insert(Cell::new(x, y, z));
                            }
                        }
                    }
                }
                Ok(out)
            }
            Shape::Union(v) => {
                let mut out = BTreeSet::new();
                for s in v {
                    out.extend(s.eval()?);
                    if out.len() > MAX_SHAPE_CELLS {
                        return Err(format!("union: more than the limit of {MAX_SHAPE_CELLS} cells"));
                    }
                }
                Ok(out)
            }
            Shape::Intersection(v) => {
                let Some((first, rest)) = v.split_first() else {
                    return Err("intersection: needs at least one shape".into());
                };
                let mut out = first.eval()?;
                for s in rest {
                    let o = s.eval()?;
                    out.retain(|c| o.contains(c));
                }
                Ok(out)
            }
            Shape::Difference(v) => {
                let Some((first, rest)) = v.split_first() else {
                    return Err("difference: needs at least one shape".into());
                };
                let mut out = first.eval()?;
                for s in rest {
                    for c in s.eval()? {
                        out.remove(&c);
                    }
                }
                Ok(out)
            }
            Shape::Translate { by, shape } => Ok(shape.eval()?.into_iter().map(|c| c + *by).collect()),
            Shape::Rotate { axis, turns, about, shape } => rotate(shape.eval()?, *axis, *turns, *about),
        }
    }
}

/// The cells of a `layers` grid (`#` a voxel, `.` or a space none; row 0
/// on top) placed at `origin`.
fn layers(origin: &Cell, grid: &[Vec<String>]) -> Result<BTreeSet<Cell>, String> {
    let mut out = BTreeSet::new();
    for (k, layer) in grid.iter().enumerate() {
        let rows = layer.len() as i32;
        for (r, row) in layer.iter().enumerate() {
            for (col, ch) in row.chars().enumerate() {
                match ch {
                    '#' => {
                        out.insert(Cell::new(
                            origin.x + col as i32,
                            origin.y + rows - 1 - r as i32,
                            origin.z + k as i32,
                        ));
                    }
                    '.' | ' ' => {}
                    other => {
                        return Err(format!(
                            "layers: grid[{k}][{r}] has `{other}`; use `#` for a voxel and `.` for none"
                        ))
                    }
                }
            }
        }
    }
    Ok(out)
}

/// `cells` turned by `turns` quarter turns about the line through `about`
/// parallel to `axis`.
fn rotate(cells: BTreeSet<Cell>, axis: Axis, turns: i32, about: [f64; 3]) -> Result<BTreeSet<Cell>, String> {
    if turns.rem_euclid(4) == 0 {
        return Ok(cells);
    }
    // In doubled coordinates a half-integer `about` is an integer
    // one; a turn maps cells onto cells exactly when `about` is
    // half-integer on the two axes it turns.
    let along = match axis {
        Axis::X => 0,
        Axis::Y => 1,
        Axis::Z => 2,
    };
    let twice = about.map(|a| (2.0 * a).round());
    let aligned = (0..3).all(|k| k == along || (2.0 * about[k] - twice[k]).abs() <= 1e-6);
    let a2 = Cell::new(twice[0] as i32, twice[1] as i32, twice[2] as i32);
    let a2 = Cell::new(
        if along == 0 { 0 } else { a2.x },
        if along == 1 { 0 } else { a2.y },
        if along == 2 { 0 } else { a2.z },
    );
    let turn = Iso::quarter_turns(axis, turns);
    let mut out = BTreeSet::new();
    for c in cells {
        let w = turn.turn(c + c - a2) + a2;
        if !aligned || [w.x, w.y, w.z].iter().any(|v| v.rem_euclid(2) != 0) {
            return Err(format!("rotate: `about` {about:?} does not map cell {c} onto a cell"));
        }
        out.insert(Cell::new(w.x / 2, w.y / 2, w.z / 2));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Shape {
        #[derive(Deserialize)]
        struct W {
            s: Shape,
        }
        toml::from_str::<W>(s).unwrap().s
    }

    #[test]
    fn combinators() {
        let b = parse("[s]\nbox = { min = [0,0,0], max = [2,1,0] }");
        assert_eq!(b.cells().unwrap().len(), 6);
        let d = parse("[s]\ndifference = [ { box = { min = [0,0,0], max = [2,2,0] } }, { cells = [[1,1,0]] } ]");
        assert_eq!(d.cells().unwrap().len(), 8);
        let t = parse("[s]\ntranslate = { by = [5,0,0], shape = { cells = [[0,0,0]] } }");
        assert_eq!(t.cells().unwrap().into_iter().next(), Some(Cell::new(5, 0, 0)));
        let i = parse("[s]\nintersection = [ { box = { min = [0,0,0], max = [3,3,0] } }, { box = { min = [2,2,0], max = [5,5,0] } } ]");
        assert_eq!(i.cells().unwrap().len(), 4);
        let s = parse("[s]\nsphere = { center = [0,0,0], radius = 1.0 }");
        assert_eq!(s.cells().unwrap().len(), 7);
    }

    #[test]
    fn layers_put_row_zero_on_top() {
        let l = parse("[s]\nlayers = { origin = [0,0,0], grid = [[ \"#.\", \"##\" ]] }");
        let c: Vec<Cell> = l.cells().unwrap().into_iter().collect();
        assert_eq!(c, vec![Cell::new(0, 0, 0), Cell::new(0, 1, 0), Cell::new(1, 0, 0)]);
        let bad = parse("[s]\nlayers = { grid = [[ \"#x\" ]] }");
        assert!(bad.cells().unwrap_err().contains("`x`"));
    }

    #[test]
    fn rotation_about_the_centre_of_a_rectangle() {
        // 3 x 7 rectangle centred at (1, 3): a quarter turn gives 7 x 3 around the same centre.
        let r = parse("[s]\nrotate = { axis = \"z\", turns = 1, about = [1,3,0], shape = { box = { min = [0,0,0], max = [2,6,0] } } }");
        let cells = r.cells().unwrap();
        let b = crate::lattice::Bounds::around(cells.iter().copied()).unwrap();
        assert_eq!((b.min, b.max), (Cell::new(-2, 2, 0), Cell::new(4, 4, 0)));
        let half = parse("[s]\nrotate = { axis = \"z\", turns = 1, about = [0.5,0,0], shape = { cells = [[0,0,0]] } }");
        assert!(half.cells().is_err());
        let four = parse("[s]\nrotate = { axis = \"x\", turns = 4, shape = { cells = [[1,2,3]] } }");
        assert_eq!(four.cells().unwrap().into_iter().next(), Some(Cell::new(1, 2, 3)));
    }
}
