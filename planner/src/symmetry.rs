//! The rotations and reflections of the cubic lattice (48, each with a
//! shift), for carrying one robot's plan over to a part that is its image.
//!
//! Why [`crate::split`] needs this: test2's two parts are point images of
//! each other. Planned apart, their optimal plans both walk under the
//! middle and meet head-on there, which no wait undoes. The image of one
//! part's plan walks on the other face instead. The two then run side by
//! side, shorter than any joint plan found.

use trellis_core::isometry::Iso;
use trellis_core::{Action, RobotAction, Scenario};

/// The image of action `a` under `iso` (robot ids unchanged).
pub fn action(iso: &Iso, a: Action) -> Action {
    match a {
        Action::Move(d) => Action::Move(iso.dir(d)),
        Action::Detach(d) => Action::Detach(iso.dir(d)),
        Action::Attach(d) => Action::Attach(iso.dir(d)),
        other => other,
    }
}

/// The image of one robot's step `acts` under `iso`, done by robot `id`.
pub fn step(iso: &Iso, acts: &[RobotAction], id: trellis_core::RobotId) -> Vec<RobotAction> {
    acts.iter().map(|a| RobotAction::new(id, action(iso, a.action))).collect()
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
        let iso = turn.taking(ra.pose.foot, rb.pose.foot);
        (iso.pose(ra.pose) == rb.pose && same(&a.initial, &b.initial, &iso) && same(&a.target, &b.target, &iso))
            .then_some(iso)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use trellis_core::{Cell, Dir};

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
        assert_eq!(action(&iso, Action::Detach(Dir::NegX)), Action::Detach(Dir::PosX));
        let c = part("[0, 0, 0], [1, 0, 0], [2, 0, 0]", "[1, 0, 0], [2, 0, 0], [3, 0, 0]", "1, 0, 0", "+z");
        assert!(onto(&a, &c).is_none());
    }
}
