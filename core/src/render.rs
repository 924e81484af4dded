//! Text renderings of a scenario for terminals.

use crate::cell::Cell;
use crate::lattice::Bounds;
use crate::region::Region;
use crate::robot::Robot;
use crate::scenario::Scenario;
use std::fmt::Write;

/// The letter for a region: `I` intersection, `A` assembly (to fill), `D`
/// disassembly (to remove), `.` void.
pub fn region_char(r: Region) -> char {
    match r {
        Region::Intersection => 'I',
        Region::Assembly => 'A',
        Region::Disassembly => 'D',
        Region::Void => '.',
    }
}

/// Each z-layer of the shapes' box (grown by one so robots on top and below
/// show), highest y first; robots are drawn in their body cells as their id
/// (0 to 9) or `@`.
pub fn layers(s: &Scenario, robots: &[Robot]) -> String {
    let cells = s.initial.iter().chain(s.target.iter());
    let b = Bounds::around(cells).expect("scenarios are never empty").grown(1);
    let b = Bounds::new(
        Cell::new(b.min.x.max(s.bounds.min.x), b.min.y.max(s.bounds.min.y), b.min.z.max(s.bounds.min.z)),
        Cell::new(b.max.x.min(s.bounds.max.x), b.max.y.min(s.bounds.max.y), b.max.z.min(s.bounds.max.z)),
    );
    let mut out = String::new();
    for z in b.min.z..=b.max.z {
        let _ = writeln!(out, "z = {z}  (x {}..{}, y {} at the top)", b.min.x, b.max.x, b.max.y);
        for y in (b.min.y..=b.max.y).rev() {
            let mut row = String::with_capacity(b.dims()[0]);
            for x in b.min.x..=b.max.x {
                let c = Cell::new(x, y, z);
                let ch = match robots.iter().find(|r| r.body() == c) {
                    Some(r) if r.id < 10 => char::from_digit(r.id, 10).unwrap_or('@'),
                    Some(_) => '@',
                    None => region_char(s.region(c)),
                };
                row.push(ch);
            }
            let _ = writeln!(out, "  {row}");
        }
    }
    out
}
