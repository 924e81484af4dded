//! The study's potential in the intersection region:
//! `Φ(v) = Σ_{c ∈ assembly} 1/d(v, c) − Σ_{c ∈ disassembly} 1/d(v, c)`, with
//! `d` the breadth-first distance over faces from the faces of cell `c` (1
//! on them) to face `v`.
//!
//! Summing over every charge is quadratic; each charge's contribution is
//! instead propagated by a breadth-first search cut off at `radius` faces
//! (beyond it `1/d` is below `1/radius` and only shifts Φ smoothly), so the
//! cost is the number of charges times the faces within the radius: linear
//! in the structure's size for a fixed radius.

use trellis_core::bfs::{Bfs, Visit};
use trellis_core::{Cell, Dir, Lattice, Pose};

/// The default cut-off radius, in faces.
pub const DEFAULT_RADIUS: u16 = 16;

/// Φ over the faces of `walk` whose foot satisfies `on`, from charges
/// `(cell, +1 or -1)`, cut off at `radius` (`u16::MAX`: no cut-off).
pub fn potential(walk: &Lattice, charges: &[(Cell, f32)], on: impl Fn(Cell) -> bool, radius: u16) -> Vec<f32> {
    let mut phi = vec![0.0f32; walk.pose_capacity()];
    let mut search = Bfs::new();
    let valid = |p: Pose| p.is_valid_in(walk);
    for &(c, sign) in charges {
        search.begin(walk.pose_capacity());
        // The faces of the charge's cell, or of its neighbours when the cell
        // is empty (an assembly cell still to be filled).
        let feet: Vec<Cell> =
            if walk.contains(c) { vec![c] } else { c.neighbours().filter(|x| walk.contains(*x)).collect() };
        for f in feet {
            for p in Dir::ALL.map(|nrm| Pose::new(f, nrm)).into_iter().filter(|&p| valid(p)) {
                search.source(walk.pose_index(p).expect("in bounds"), p, 1);
            }
        }
        let visit = |p: Pose, k: u16| {
            if on(p.foot) {
                phi[walk.pose_index(p).expect("in bounds")] += sign / k as f32;
            }
            if k >= radius {
                Visit::Skip
            } else {
                Visit::Expand
            }
        };
        // `d` is the study's face distance, over every tangent move
        // whatever the run's plane.
        search.run(usize::MAX, visit, |p, _, f| {
            for d in p.directions(None) {
                match walk.moved_indexed(p, d) {
                    Some((np, j, _)) if valid(np) => {
                        f.push(j, np);
                    }
                    _ => {}
                }
            }
        });
    }
    phi
}
