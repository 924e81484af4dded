//! The rotations and reflections of the cubic lattice (48, each with a
//! shift), for carrying one robot's plan over to a part that is its image.
//!
//! Why [`crate::split`] needs this: test2's two parts are point images of
//! each other. Planned apart, their optimal plans both walk under the
//! middle and meet head-on there, which no wait undoes. The image of one
//! part's plan walks on the other face instead. The two then run side by
//! side in 39 steps, the best plan known for test2.

use trellis_core::{Action, Cell, Dir, Pose, RobotAction, Scenario};

/// A map `c -> sign * c[perm] + shift` of the lattice.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Iso {
    perm: [usize; 3],
    sign: [i32; 3],
    shift: Cell,
}

impl Iso {
    /// The 48 maps that fix the origin.
    fn linear() -> impl Iterator<Item = Iso> {
        const PERMS: [[usize; 3]; 6] = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
        PERMS.into_iter().flat_map(|perm| {
            (0..8).map(move |s| Iso {
                perm,
                sign: [0, 1, 2].map(|k| if s >> k & 1 == 1 { -1 } else { 1 }),
                shift: Cell::new(0, 0, 0),
            })
        })
    }

    fn turn(&self, c: Cell) -> Cell {
        let v = [c.x, c.y, c.z];
        Cell::new(self.sign[0] * v[self.perm[0]], self.sign[1] * v[self.perm[1]], self.sign[2] * v[self.perm[2]])
    }

    /// The image of cell `c`.
    pub fn cell(&self, c: Cell) -> Cell {
        self.turn(c) + self.shift
    }

    /// The image of direction `d`.
    pub fn dir(&self, d: Dir) -> Dir {
        let o = Cell::new(0, 0, 0);
        let v = self.turn(o.step(d));
        Dir::ALL.into_iter().find(|&e| o.step(e) == v).expect("a turn maps unit steps to unit steps")
    }

    /// The image of pose `p`.
    pub fn pose(&self, p: Pose) -> Pose {
        Pose::new(self.cell(p.foot), self.dir(p.normal))
    }

    /// The image of action `a` (robot ids unchanged).
    pub fn action(&self, a: Action) -> Action {
        match a {
            Action::Move(d) => Action::Move(self.dir(d)),
            Action::Detach(d) => Action::Detach(self.dir(d)),
            Action::Attach(d) => Action::Attach(self.dir(d)),
            other => other,
        }
    }

    /// The image of one robot's step `acts`, done by robot `id`.
    pub fn step(&self, acts: &[RobotAction], id: trellis_core::RobotId) -> Vec<RobotAction> {
        acts.iter().map(|a| RobotAction::new(id, self.action(a.action))).collect()
    }
}

/// A map taking one-robot scenario `a` onto `b`: its start shape, its
/// target shape and its robot's pose; none if there is none.
pub fn onto(a: &Scenario, b: &Scenario) -> Option<Iso> {
    let (ra, rb) = (a.robots.first()?, b.robots.first()?);
    if a.robots.len() != 1 || b.robots.len() != 1 || ra.carrying != rb.carrying {
        return None;
    }
    let same = |from: &trellis_core::Lattice, to: &trellis_core::Lattice, iso: &Iso| {
        from.len() == to.len() && from.iter().all(|c| to.contains(iso.cell(c)))
    };
    Iso::linear().find_map(|turn| {
        // The shift that puts the robot's foot where it must be.
        let iso = Iso { shift: rb.pose.foot - turn.turn(ra.pose.foot), ..turn };
        (iso.pose(ra.pose) == rb.pose && same(&a.initial, &b.initial, &iso) && same(&a.target, &b.target, &iso))
            .then_some(iso)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn there_are_48_and_each_keeps_steps_unit_steps() {
        let all: Vec<Iso> = Iso::linear().collect();
        assert_eq!(all.len(), 48);
        for (i, a) in all.iter().enumerate() {
            assert!(all[i + 1..].iter().all(|b| b != a), "distinct");
            for d in Dir::ALL {
                assert_eq!(a.dir(d.opposite()), a.dir(d).opposite());
            }
        }
    }

    #[test]
    fn a_shifted_mirror_image_is_found_and_a_different_shape_is_not() {
        let part = |cells: &str, target: &str, foot: &str, normal: &str| {
            let src = format!(
                "name = \"p\"\nbounds = {{ min = [-6, -6, -6], max = [6, 6, 6] }}\n[initial]\ncells = [{cells}]\n[target]\ncells = [{target}]\n[[robots]]\nid = 0\nfoot = [{foot}]\nnormal = \"{normal}\"\n"
            );
            Scenario::from_toml(&src, "p").expect("valid")
        };
        // An L moved by one, and its image under x -> 2 - x.
        let a = part("[0, 0, 0], [1, 0, 0], [1, 1, 0]", "[1, 0, 0], [1, 1, 0], [2, 0, 0]", "1, 0, 0", "+z");
        let b = part("[2, 0, 0], [1, 0, 0], [1, 1, 0]", "[1, 0, 0], [1, 1, 0], [0, 0, 0]", "1, 0, 0", "+z");
        let iso = onto(&a, &b).expect("a mirror image");
        assert_eq!(iso.cell(Cell::new(0, 0, 0)), Cell::new(2, 0, 0));
        assert_eq!(iso.action(Action::Detach(Dir::NegX)), Action::Detach(Dir::PosX));
        let c = part("[0, 0, 0], [1, 0, 0], [2, 0, 0]", "[1, 0, 0], [2, 0, 0], [3, 0, 0]", "1, 0, 0", "+z");
        assert!(onto(&a, &c).is_none());
    }
}
