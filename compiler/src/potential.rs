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

use crate::fields::{face_index, FAR};
use std::collections::VecDeque;
use trellis_core::{Cell, Dir, Lattice, Pose};

/// The default cut-off radius, in faces.
pub const DEFAULT_RADIUS: u16 = 16;

/// Φ over the faces of `walk` whose foot satisfies `on`, from charges
/// `(cell, +1 or -1)`, cut off at `radius` (`u16::MAX`: no cut-off).
pub fn potential(walk: &Lattice, charges: &[(Cell, f32)], on: impl Fn(Cell) -> bool, radius: u16) -> Vec<f32> {
    let n = walk.capacity() * 6;
    let mut phi = vec![0.0f32; n];
    let mut dist = vec![FAR; n];
    let mut touched: Vec<usize> = Vec::new();
    let mut q = VecDeque::new();
    let valid = |p: Pose| p.is_valid_in(walk);
    for &(c, sign) in charges {
        for i in touched.drain(..) {
            dist[i] = FAR;
        }
        q.clear();
        // The faces of the charge's cell, or of its neighbours when the cell
        // is empty (an assembly cell still to be filled).
        let feet: Vec<Cell> =
            if walk.contains(c) { vec![c] } else { c.neighbours().filter(|x| walk.contains(*x)).collect() };
        for f in feet {
            for nrm in Dir::ALL {
                let p = Pose::new(f, nrm);
                if valid(p) {
                    let i = face_index(walk, p).expect("in bounds");
                    if dist[i] == FAR {
                        dist[i] = 1;
                        touched.push(i);
                        q.push_back(p);
                    }
                }
            }
        }
        while let Some(p) = q.pop_front() {
            let i = face_index(walk, p).expect("in bounds");
            let k = dist[i];
            if on(p.foot) {
                phi[i] += sign / k as f32;
            }
            if k >= radius {
                continue;
            }
            for d in p.normal.tangents() {
                let (np, _) = p.moved(d, walk);
                if !valid(np) {
                    continue;
                }
                let Some(j) = face_index(walk, np) else { continue };
                if dist[j] == FAR {
                    dist[j] = k + 1;
                    touched.push(j);
                    q.push_back(np);
                }
            }
        }
    }
    phi
}
