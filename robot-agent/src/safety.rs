//! Local checks that keep the order's guarantees when robots depart from
//! it: a robot may remove (fill) any voxel (cell) of the order's window,
//! but not one after which some voxel still to go can never be lifted out,
//! or some cell still to fill never be filled: the dead-end test of
//! `trellis_core::dead_end`, which the planner prunes by, over what a
//! robot sees. When the map has the dry run's ways (`trellis_compiler::way`), the
//! checks are that module's instead: they prove that the rest can always
//! be finished, where the view's dead-end test could miss a dead end
//! reaching past the view; the test is kept for orders no dry run checked.

use trellis_compiler::way::{blocks, holds_up};
use trellis_compiler::GradientMap;
use trellis_core::dead_end::{dead_near, Regions, Sight};
use trellis_core::front::Front;
use trellis_core::{Bounds, Cell, Lattice, Plane};

/// The map's regions as the robots may remove voxels now: a voxel whose
/// rank is past the window stays until the front comes near, so the
/// dead-end test of a removal must take it as fixed. Without this,
/// robots that removed voxels of the window out of order left others of
/// the window that only voxels past it could free (a lone voxel on a wall
/// still to be removed), and the window never moved again.
struct InWindow<'a> {
    map: &'a GradientMap,
    front: Front,
}

impl Regions for InWindow<'_> {
    fn is_disassembly(&self, c: Cell) -> bool {
        self.map.is_disassembly(c) && self.front.may_remove(self.map.remove_rank(c))
    }

    fn is_assembly(&self, c: Cell) -> bool {
        self.map.is_assembly(c)
    }

    fn plane(&self) -> Option<Plane> {
        self.map.plane
    }
}

/// Whether turning cell `c` of `l` (a robot's view over `seen`) to
/// `now` leaves a dead end near it. Past the view the intersection's
/// voxels are known to be there and the void's cells to be empty (a check
/// that read the cells past the view as empty once let a robot strand a
/// voxel on a wall, seeing a way out through the wall); only the cells
/// still to move are unknown there.
fn dead_after(map: &GradientMap, front: Front, l: &Lattice, seen: Bounds, c: Cell, now: bool) -> bool {
    let filled = |x: Cell| {
        if x == c {
            now
        } else if seen.contains(x) {
            l.contains(x)
        } else {
            map.is_intersection(x)
        }
    };
    let known = |x: Cell| seen.contains(x) || !(map.is_disassembly(x) || map.is_assembly(x));
    let sight = Sight { filled: &filled, known: &known };
    if now {
        // A cell past the window is still to be filled, not a free place to
        // stand for good: fillings are checked against every cell still to
        // fill (taking those as empty for good would let a filling close a
        // pit whose cells the window has not reached yet).
        dead_near(map, &sight, &[c])
    } else {
        dead_near(&InWindow { map, front }, &sight, &[c])
    }
}

/// Whether `x` is, as far as the view shows, work still to do (what the
/// view does not show counts as still to do).
fn pending(map: &GradientMap, l: &Lattice, seen: Bounds, x: Cell) -> bool {
    !seen.contains(x) || (map.is_disassembly(x) && l.contains(x)) || (map.is_assembly(x) && !l.contains(x))
}

/// Whether removing voxel `c` may leave some voxel still to go that can
/// never be lifted out, or some cell never filled. With the dry run's ways
/// (`trellis_compiler::way`): whether `c` holds up the way of work still to do, which
/// proves the rest can always be finished. Without them: whether the view
/// (`l` over `seen`) shows such a dead end, with the order's window as
/// `front` says (a check that can miss dead ends past the view).
pub fn strands(map: &GradientMap, front: Front, l: &Lattice, seen: Bounds, c: Cell) -> bool {
    if map.ways {
        return holds_up(c, &|x| pending(map, l, seen, x), &|x| map.way(x));
    }
    dead_after(map, front, l, seen, c, false)
}

/// Whether filling cell `c` may leave some cell still to fill that can
/// never be filled, or some voxel never lifted out: with the dry run's
/// ways, whether `c` blocks the way of work still to do (as [`strands`]).
pub fn seals(map: &GradientMap, front: Front, l: &Lattice, seen: Bounds, c: Cell) -> bool {
    if map.ways {
        return blocks(c, &|x| pending(map, l, seen, x), &|x| map.way(x));
    }
    dead_after(map, front, l, seen, c, true)
}

#[cfg(test)]
mod tests {
    use super::*;
    use trellis_compiler::Ordering;

    const ALL: Front = Front::ALL;

    fn scenario(initial: &str, target: &str, foot: [i32; 3]) -> trellis_core::Scenario {
        let src = format!(
            "name = \"t\"\n[initial]\n{initial}\n[target]\n{target}\n[[robots]]\nid = 0\nfoot = {foot:?}\nnormal = \"+z\"\n"
        );
        trellis_core::Scenario::from_toml(&src, "t").expect("scenario")
    }

    #[test]
    fn a_removal_that_leaves_a_lone_voxel_on_a_wall_strands_it() {
        // A 3 x 3 x 3 cube to keep, with two voxels in a row on its -x wall
        // to remove, the outer one at the wall's edge: it can always be
        // lifted from the cube's side face, the inner one only from the
        // outer one (the wall's faces beside it are all cube).
        let s = scenario(
            "cells = [[0,0,0],[1,0,0],[2,0,0],[0,1,0],[1,1,0],[2,1,0],[0,2,0],[1,2,0],[2,2,0],\
             [0,0,1],[1,0,1],[2,0,1],[0,1,1],[1,1,1],[2,1,1],[0,2,1],[1,2,1],[2,2,1],\
             [0,0,2],[1,0,2],[2,0,2],[0,1,2],[1,1,2],[2,1,2],[0,2,2],[1,2,2],[2,2,2],[-1,1,1],[-1,2,1]]",
            "cells = [[0,0,0],[1,0,0],[2,0,0],[0,1,0],[1,1,0],[2,1,0],[0,2,0],[1,2,0],[2,2,0],\
             [0,0,1],[1,0,1],[2,0,1],[0,1,1],[1,1,1],[2,1,1],[0,2,1],[1,2,1],[2,2,1],\
             [0,0,2],[1,0,2],[2,0,2],[0,1,2],[1,1,2],[2,1,2],[0,2,2],[1,2,2],[2,2,2],[3,0,0],[4,0,0]]",
            [1, 1, 2],
        );
        let map = GradientMap::build(&s, Ordering::Frontier);
        let l = &s.initial;
        assert!(!strands(&map, ALL, l, s.bounds, Cell::new(-1, 1, 1)), "the inner one goes first safely");
        assert!(strands(&map, ALL, l, s.bounds, Cell::new(-1, 2, 1)), "the outer one first strands the inner one");
    }

    #[test]
    fn with_the_dry_runs_ways_a_voxel_holding_up_a_way_stays_until_its_work_is_done() {
        // A row of three to remove off a cube's edge: the dry run lifts the
        // outer ones standing on the inner ones.
        let s = scenario(
            "cells = [[0,0,0],[1,0,0],[0,1,0],[1,1,0],[2,0,0],[3,0,0],[4,0,0]]",
            "cells = [[0,0,0],[1,0,0],[0,1,0],[1,1,0],[0,2,0],[1,2,0],[0,3,0]]",
            [0, 0, 0],
        );
        let map = GradientMap::build(&s, Ordering::Safe);
        assert!(map.ways);
        let (x, u) = [2, 3, 4]
            .into_iter()
            .map(|k| Cell::new(k, 0, 0))
            .find_map(|x| map.way(x).map(|w| (x, w.foot(x))).filter(|(_, u)| map.is_disassembly(*u)))
            .expect("some removal stands on a voxel still to remove");
        let mut l = s.initial.clone();
        assert!(strands(&map, ALL, &l, s.bounds, u), "{u:?} holds up the way to {x:?}");
        l.remove(x);
        assert!(!strands(&map, ALL, &l, s.bounds, u), "once {x:?} is gone, {u:?} may go");
    }

    #[test]
    fn a_filling_that_takes_the_last_way_into_a_cell_seals_it() {
        // A 3 x 3 x 3 cube built on the end of a 9 x 3 plate, all filled but the centre
        // b and the two cells over b and over its -x neighbour: the only way
        // into b left is from that neighbour, standing in the cell over it
        // and lowering the voxel through the cell over b.
        let s = scenario(
            "box = { min = [0, 0, 0], max = [8, 2, 0] }",
            "box = { min = [0, 0, 0], max = [2, 2, 2] }",
            [5, 1, 0],
        );
        let map = GradientMap::build(&s, Ordering::Frontier);
        let b = Cell::new(1, 1, 1);
        let open = [b, Cell::new(0, 1, 2), Cell::new(1, 1, 2)];
        let mut l = s.target.clone();
        for c in open {
            l.remove(c);
        }
        assert!(seals(&map, ALL, &l, s.bounds, Cell::new(0, 1, 2)), "filling over the neighbour seals b");
        assert!(seals(&map, ALL, &l, s.bounds, Cell::new(1, 1, 2)), "filling over b seals it");
        assert!(!seals(&map, ALL, &l, s.bounds, b), "filling b itself seals nothing");
    }
}
