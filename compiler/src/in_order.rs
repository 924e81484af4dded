//! What is next in the compiler's order where a robot stands: the one rule
//! ([`next_in_order`]) by which the robots keep the order from their
//! beliefs, and the oracle baseline over the whole configuration, with
//! what it needs: a voxel's removal rank (a scaffold's among them) and the
//! work that failed robots beyond reach keep, which holds nothing back.
//! It lives with the map because it defines what the map's order means at
//! run time, as [`crate::way`] holds the rules that keep the dry run's
//! ways; the judgement of which work a robot takes stays the policy's.

use crate::GradientMap;
use trellis_core::foothold::beyond_reach;
use trellis_core::front::Front;
use trellis_core::{Cell, Lattice, Pose, Robot};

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
/// failed robots beyond reach keep ([`kept_work`], sorted),
/// which holds nothing back either. Generic in `filled`, not `dyn`: it
/// reads some thirty cells a call, for each work item a robot weighs.
pub fn next_in_order(
    map: &GradientMap,
    front: Front,
    filled: &impl Fn(Cell) -> Option<bool>,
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
fn can_act_on(map: &GradientMap, filled: &impl Fn(Cell) -> Option<bool>, x: Cell) -> bool {
    // The foot first, once for its four normals: this runs for every cell
    // near work that the order is asked about.
    Pose::feet_acting_on(x, map.plane).any(|(d, foot)| {
        filled(foot) == Some(true)
            && Pose::new(foot, d)
                .directions(map.plane)
                .any(|n| filled(foot.step(n)) == Some(false) && filled(x.step(n)) == Some(false))
    })
}

/// Whether failed robot `o` must be dealt with before the work is done: it
/// holds a voxel, or it blocks work (`trellis_core::exposure::blocks_work`).
pub fn must_be_dealt_with(map: &GradientMap, l: &Lattice, o: &Robot) -> bool {
    trellis_core::foothold::must_be_dealt_with(map, |c| l.contains(c), o)
}

/// The work failed robots beyond reach keep from being done (the voxel one
/// stands on, the cell its body is in, and with the dry run's ways every
/// voxel still to remove that is the foot of the way of kept work, which
/// the way rules keep in turn): it can not be done now, so it holds back
/// no work near it ([`next_in_order`]). Without that, a
/// failed robot on the tip of a row held back the row, the row the work
/// around it, and so on over the whole structure.
pub fn kept_work(
    map: &GradientMap,
    filled: &dyn Fn(Cell) -> Option<bool>,
    failed: impl Iterator<Item = Pose>,
) -> Vec<Cell> {
    let mut kept = Vec::new();
    let to_remove = |c: Cell| filled(c) == Some(true) && map.is_disassembly(c);
    for p in failed.filter(|&p| beyond_reach(filled, map.plane, p)) {
        if to_remove(p.foot) {
            kept.push(p.foot);
        }
        if map.is_assembly(p.body()) {
            kept.push(p.body());
        }
    }
    // Each voxel is added once and a way has one foot: at most one pass
    // over the disassembly.
    let mut k = 0;
    while k < kept.len() {
        let x = kept[k];
        k += 1;
        if let Some(u) = map.way(x).map(|w| w.foot(x)).filter(|&u| to_remove(u) && !kept.contains(&u)) {
            kept.push(u);
        }
    }
    kept.sort_unstable();
    kept.dedup();
    kept
}

/// The rank by which a voxel at `c` is to be removed: its rank in the
/// order for a voxel of the disassembly, 0 for a scaffold (a voxel in
/// neither shape: it goes as soon as it no longer serves, before the work
/// near it), none for a cell of the target.
#[inline]
pub fn removal_rank(map: &GradientMap, c: Cell) -> Option<u32> {
    if map.is_disassembly(c) {
        Some(map.remove_rank(c))
    } else if is_scaffold(map, c) {
        Some(0)
    } else {
        None
    }
}

/// Whether a voxel at `c` would be a scaffold: in neither shape.
#[inline]
pub fn is_scaffold(map: &GradientMap, c: Cell) -> bool {
    !(map.is_disassembly(c) || map.is_assembly(c) || map.is_intersection(c))
}
