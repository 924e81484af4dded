//! Where the order stands and what is next in it: the front (the lowest
//! ranks left and the window of work robots may do, as a robot's belief
//! has it, or over the whole configuration under the oracle baseline), and
//! the one rule, [`next_in_order`], by which the robots keep the
//! compiler's order locally and the guides pick their targets.

use crate::foothold::{is_scaffold, removal_rank};
use trellis_compiler::GradientMap;
use trellis_core::Cell;
pub use trellis_wire::front::Front;

/// How far (L1) the order binds: a voxel (cell) waits only for the
/// lower-ranked ones this close to it. Not the whole view: the dry run's
/// sequence runs along the structure, so binding a whole view would make
/// every voxel of it but the one next in sequence wait, and a swarm work
/// one voxel at a time. Within two cells is what the dead-end test looks at (see
/// `trellis_core::dead_end::dead_near`), so work farther apart does not
/// interact through it.
pub const ORDER_REACH: i32 = 2;

/// Whether `c` is next in the order where it is: a voxel still to remove
/// (`removal`) or a cell still to fill, in the front's window, with no
/// lower-ranked one of its kind within [`ORDER_REACH`] that could be
/// done now.
/// `filled` reads the lattice as far as it is known (`None` past a
/// robot's view: unknown cells hold nothing back); `kept` is the work that
/// failed robots beyond reach keep (`crate::foothold::kept_work`, sorted),
/// which holds nothing back either.
pub fn next_in_order(
    map: &GradientMap,
    front: Front,
    filled: &dyn Fn(Cell) -> Option<bool>,
    kept: &[Cell],
    c: Cell,
    removal: bool,
) -> bool {
    let todo = |x: Cell| -> Option<u32> {
        let f = filled(x)?;
        if removal && f {
            removal_rank(map, x)
        } else if !removal && !f && map.is_assembly(x) {
            Some(map.add_rank(x))
        } else {
            None
        }
    };
    let Some(k) = todo(c) else { return false };
    // A scaffold (rank 0 off the order) is always in the window.
    let scaffold = removal && is_scaffold(map, c);
    let in_window = if removal { scaffold || front.may_remove(k) } else { front.may_add(k) };
    if !in_window {
        return false;
    }
    let r = ORDER_REACH;
    // Only work that could be done now holds work near it back: a voxel
    // that waits for one that must itself wait for it (a lone voxel on a
    // wall still to go, freed only by the wall's voxels after it) would
    // wait for good, and with it the work that waits for it.
    let waits_for = |x: Cell| can_act_on(map, filled, x) && kept.binary_search(&x).is_err();
    !(-r..=r).any(|dx| {
        (-r..=r).any(|dy| {
            let rz = r - dx.abs() - dy.abs();
            rz >= 0
                && (-rz..=rz).any(|dz| {
                    let x = Cell::new(c.x + dx, c.y + dy, c.z + dz);
                    todo(x).is_some_and(|j| j < k) && waits_for(x)
                })
        })
    })
}

/// Whether some robot pose could act on cell `x` now (detach the voxel
/// there, or fill it): a foot voxel next to it, with its body cell and
/// `x`'s lifting cell free, as far as `filled` knows.
fn can_act_on(map: &GradientMap, filled: &dyn Fn(Cell) -> Option<bool>, x: Cell) -> bool {
    // The foot first, once for its four normals: this runs for every cell
    // near work that the order is asked about.
    trellis_core::Pose::feet_acting_on(x, map.plane).any(|(d, foot)| {
        filled(foot) == Some(true)
            && trellis_core::Pose::new(foot, d)
                .directions(map.plane)
                .any(|n| filled(foot.step(n)) == Some(false) && filled(x.step(n)) == Some(false))
    })
}
