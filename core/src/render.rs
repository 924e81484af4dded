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

/// One line a robot: its id, pose, whether it carries, and the region of
/// its body cell, which the drawing's digit hides.
pub fn robots(s: &Scenario, robots: &[Robot]) -> String {
    let mut out = String::new();
    for r in robots {
        let body = r.body();
        let region = match s.region(body) {
            Region::Void => "void",
            Region::Assembly => "A, to fill",
            Region::Disassembly => "D, to remove",
            Region::Intersection => "I",
        };
        let carrying = if r.carrying { ", carrying" } else { "" };
        let _ = writeln!(
            out,
            "  robot {}: on {} face {}, body in {body} ({region}){carrying}",
            r.id, r.pose.foot, r.pose.normal
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_robot_is_listed_with_its_pose_and_the_region_under_its_digit() {
        let src = "name = \"t\"\n[initial]\nbox = { min = [0, 0, 0], max = [3, 0, 0] }\n\
                   [target]\ncells = [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0], [1, 1, 0]]\n\
                   [[robots]]\nid = 7\nfoot = [1, 0, 0]\nnormal = \"+y\"\ncarrying = true\n";
        let s = Scenario::from_toml(src, "t").unwrap();
        assert_eq!(
            robots(&s, &s.robots),
            "  robot 7: on [1, 0, 0] face +y, body in [1, 1, 0] (A, to fill), carrying\n"
        );
        assert!(layers(&s, &s.robots).contains('7'));
    }
}
