//! Dead ends: states from which some voxel can never be removed or some
//! cell never filled, whatever the robots do. Pruning them is sound (no
//! plan passes through them), and a bounded search that keeps them can
//! spend its whole budget under states that cannot finish; the swarm's
//! robots check the same over their views before they remove or fill out
//! of the compiler's order.

use crate::{Cell, Dir, Lattice, Plane, Scenario};
use rustc_hash::FxHashSet;

/// What the dead-end test needs to know of a scenario: which cells are
/// still to be emptied or filled, and the plane robots keep to.
pub trait Regions {
    /// Whether `c` is in the initial shape and not in the target.
    fn is_disassembly(&self, c: Cell) -> bool;
    /// Whether `c` is in the target and not in the initial shape.
    fn is_assembly(&self, c: Cell) -> bool;
    /// The plane robots keep to, if any.
    fn plane(&self) -> Option<Plane>;
    /// Whether a voxel at `c` is a scaffold to take away again (in neither
    /// shape, [`crate::foothold`]). By default none is: a test that counts
    /// a scaffold as there for good never lets one seal work, which is
    /// what the swarm's checks before placing one want.
    fn is_scaffold(&self, _c: Cell) -> bool {
        false
    }
}

/// What is known of a lattice: `filled(c)`, for the cells where `known(c)`.
pub struct Sight<'a> {
    /// Whether a cell is filled.
    pub filled: &'a dyn Fn(Cell) -> bool,
    /// Whether `filled` is to be trusted at a cell (a robot's view ends).
    pub known: &'a dyn Fn(Cell) -> bool,
}

impl Sight<'_> {
    /// Everything known: the whole lattice `l`.
    pub fn whole(l: &Lattice, f: impl FnOnce(&Sight<'_>) -> bool) -> bool {
        f(&Sight { filled: &|c| l.contains(c), known: &|_| true })
    }
}

/// The dead-end test of one scenario.
pub struct DeadEnds {
    scenario: Scenario,
}

impl Regions for Scenario {
    fn is_disassembly(&self, c: Cell) -> bool {
        self.initial.contains(c) && !self.target.contains(c)
    }

    fn is_assembly(&self, c: Cell) -> bool {
        self.target.contains(c) && !self.initial.contains(c)
    }

    fn plane(&self) -> Option<Plane> {
        self.plane
    }

    /// The planner's search takes scaffolds away like voxels to remove.
    fn is_scaffold(&self, c: Cell) -> bool {
        !self.initial.contains(c) && !self.target.contains(c)
    }
}

impl DeadEnds {
    /// The test for `s`.
    pub fn new(s: &Scenario) -> Self {
        DeadEnds { scenario: s.clone() }
    }

    /// Whether the step that changed `changed` left work that no later
    /// step can do in `l` (see [`dead_near`]).
    pub fn seals(&self, l: &Lattice, changed: &[Cell]) -> bool {
        Sight::whole(l, |sight| dead_near(&self.scenario, sight, changed))
    }
}

/// Whether the step that changed `changed` left work that no later step can
/// do, so that the state is a dead end however long it is searched: a
/// bounded search that does not know it can spend its whole budget under
/// a sealed cell or a lone voxel stuck to a flat wall.
///
/// Only disassembly voxels (and scaffolds, where `r` says so) are ever
/// detached and only assembly cells filled, so any other voxel stays and
/// any other empty cell stays empty (a scaffold that could open a way is
/// not counted on: scaffolds go up only for failed robots).
/// Acting on `c` in direction `d` needs a foot voxel at `c - d`, its face
/// `n ⊥ d` free (the body) and `c + n` free (the lift). Take a cluster of
/// voxels still to remove (adjacent ones); the last of it to go has every
/// other gone, so its foot must be outside the cluster; and of a cluster of
/// cells still to fill, the last to be filled has every other filled, so
/// its body and lift cells must be outside. When no member of a cluster can
/// be that last one, the cluster can never be finished. Only clusters
/// within two cells of a change can have become so. Where the sight ends,
/// a cluster is taken to be workable (the test only says "dead" for sure).
pub fn dead_near(r: &impl Regions, sight: &Sight<'_>, changed: &[Cell]) -> bool {
    // The members of clusters already found workable: the cells near a
    // change mostly share one cluster, and flooding it again for each of
    // them made the compiler's dry run four times slower.
    let mut workable = FxHashSet::default();
    changed.iter().any(|&x| {
        (-2..=2i32).any(|dx| {
            (-2..=2i32).any(|dy| {
                (-2..=2i32).any(|dz| {
                    let c = Cell::new(x.x + dx, x.y + dy, x.z + dz);
                    dx.abs() + dy.abs() + dz.abs() <= 2
                        && (has_no_way(r, sight, c)
                            || (!workable.contains(&c) && is_dead_cluster(r, sight, c, &mut workable)))
                })
            })
        })
    })
}

/// Whether `c` is a voxel still to remove or a cell still to fill that no
/// way is left to at all, whatever is done first: every foot is gone for
/// good, or every body or lift cell is filled for good. (The cluster test
/// only looks at the last member; a cell can be sealed before that.)
fn has_no_way(r: &impl Regions, sight: &Sight<'_>, c: Cell) -> bool {
    let (filled, known) = (sight.filled, sight.known);
    if !known(c) || !((r.is_disassembly(c) && filled(c)) || (r.is_assembly(c) && !filled(c))) {
        return false;
    }
    let plane = r.plane();
    let in_plane = |d: &Dir| plane.is_none_or(|p| p.contains(*d));
    let stays_full = |x: Cell| filled(x) && !r.is_disassembly(x) && !r.is_scaffold(x);
    let stays_empty = |x: Cell| !filled(x) && !r.is_assembly(x);
    !Dir::ALL.iter().filter(|d| in_plane(d)).any(|&d| {
        let foot = c.step(d.opposite());
        (!known(foot) || !stays_empty(foot))
            && d.tangents().iter().filter(|n| in_plane(n)).any(|&n| {
                let (body, lift) = (foot.step(n), c.step(n));
                !known(body) || !known(lift) || (!stays_full(body) && !stays_full(lift))
            })
    })
}

/// Whether `c` is a voxel still to remove or a cell still to fill whose
/// cluster (see [`dead_near`]) has no member that can be its last; when it
/// is not, the members it looked at go into `workable` (their clusters are
/// the same one).
fn is_dead_cluster(r: &impl Regions, sight: &Sight<'_>, c: Cell, workable: &mut FxHashSet<Cell>) -> bool {
    /// Larger clusters are taken to be workable (a bound on the cost).
    const MAX_CLUSTER: usize = 64;
    let filled = sight.filled;
    let known = sight.known;
    if !known(c) {
        return false;
    }
    let removing = r.is_disassembly(c) && filled(c);
    let filling = r.is_assembly(c) && !filled(c);
    if !removing && !filling {
        return false;
    }
    let member = |x: Cell| {
        if removing {
            r.is_disassembly(x) && filled(x)
        } else {
            r.is_assembly(x) && !filled(x)
        }
    };
    let plane = r.plane();
    let in_plane = |d: &Dir| plane.is_none_or(|p| p.contains(*d));
    let stays_full = |x: Cell| filled(x) && !r.is_disassembly(x) && !r.is_scaffold(x);
    let stays_empty = |x: Cell| !filled(x) && !r.is_assembly(x);
    // `inside(x)`: whether `x` belongs to the cluster. Cells next to a
    // member are in it exactly when they are members themselves; only
    // the body cell, two steps away, needs the cluster itself.
    let can_be_last = |v: Cell, inside: &dyn Fn(Cell) -> bool| {
        Dir::ALL.iter().filter(|d| in_plane(d)).any(|&d| {
            let foot = v.step(d.opposite());
            if !known(foot) {
                return true;
            }
            if stays_empty(foot) || (removing && member(foot)) {
                return false;
            }
            d.tangents().iter().filter(|n| in_plane(n)).any(|&n| {
                let (body, lift) = (foot.step(n), v.step(n));
                if !known(body) || !known(lift) {
                    return true;
                }
                !stays_full(body) && !stays_full(lift) && (removing || (!member(lift) && !inside(body)))
            })
        })
    };
    // A flood that stops at the first member that can be last, taking
    // every other member as inside (which can only say "no" more often).
    let mut cluster = vec![c];
    let mut inside: FxHashSet<Cell> = std::iter::once(c).collect();
    let mut k = 0;
    let alive = 'flood: {
        while k < cluster.len() {
            let v = cluster[k];
            k += 1;
            if can_be_last(v, &member) {
                break 'flood true;
            }
            for n in v.neighbours() {
                if !known(n) {
                    // The cluster may go on beyond the sight.
                    break 'flood true;
                }
                if member(n) && !inside.contains(&n) {
                    if cluster.len() >= MAX_CLUSTER {
                        break 'flood true;
                    }
                    cluster.push(n);
                    inside.insert(n);
                }
            }
        }
        cluster.iter().any(|&v| can_be_last(v, &|x| inside.contains(&x)))
    };
    if alive {
        workable.extend(cluster);
    }
    !alive
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cells(v: &[[i32; 3]]) -> String {
        v.iter().map(|c| format!("[{}, {}, {}]", c[0], c[1], c[2])).collect::<Vec<_>>().join(", ")
    }

    fn scenario(initial: &[[i32; 3]], target: &[[i32; 3]]) -> Scenario {
        let src = format!(
            "name = \"t\"\nrobots = {{ count = 1, seed = 0 }}\nbounds = {{ min = [-3, -3, -3], max = [5, 5, 5] }}\n[initial]\ncells = [{}]\n[target]\ncells = [{}]\n",
            cells(initial),
            cells(target)
        );
        Scenario::from_toml(&src, "t").expect("a valid scenario")
    }

    /// A 3 x 3 wall at x = 0 and the cells given.
    fn wall(extra: &[[i32; 3]]) -> Vec<[i32; 3]> {
        let mut v: Vec<[i32; 3]> = (0..3).flat_map(|y| (0..3).map(move |z| [0, y, z])).collect();
        v.extend_from_slice(extra);
        v
    }

    fn dead(initial: &[[i32; 3]], target: &[[i32; 3]], changed: [i32; 3]) -> bool {
        let s = scenario(initial, target);
        DeadEnds::new(&s).seals(&s.initial, &[Cell::new(changed[0], changed[1], changed[2])])
    }

    #[test]
    fn a_lone_voxel_on_the_middle_of_a_wall_can_never_go() {
        // Standing on the wall beside it, every face next to it is covered.
        assert!(dead(&wall(&[[-1, 1, 1]]), &wall(&[[1, 1, 1]]), [-1, 1, 1]));
        // At the wall's corner a robot stands on the wall's edge face.
        assert!(!dead(&wall(&[[-1, 0, 0]]), &wall(&[[1, 1, 1]]), [-1, 0, 0]));
    }

    #[test]
    fn a_pair_on_a_wall_is_dead_but_a_pair_off_its_edge_is_not() {
        // The outer voxel can go first (its carrier stands on the inner
        // one), but the inner one is then a lone mid-wall voxel.
        let target = wall(&[[1, 1, 1], [1, 1, 2]]);
        assert!(dead(&wall(&[[-1, 1, 1], [-2, 1, 1]]), &target, [-1, 1, 1]));
        assert!(!dead(&wall(&[[0, 3, 1], [0, 4, 1]]), &target, [0, 3, 1]));
    }

    #[test]
    fn a_cell_walled_in_on_every_side_can_never_be_filled() {
        // A cup: the 3 x 3 floor and four sides around [1, 1, 1].
        let mut cup: Vec<[i32; 3]> = (0..3).flat_map(|x| (0..3).map(move |y| [x, y, 0])).collect();
        cup.extend_from_slice(&[[0, 1, 1], [2, 1, 1], [1, 0, 1], [1, 2, 1]]);
        let with = |extra: &[[i32; 3]]| [cup.clone(), extra.to_vec()].concat();
        // Open at the top: a robot on a rim voxel attaches into it.
        assert!(!dead(&with(&[[3, 0, 0]]), &with(&[[1, 1, 1]]), [1, 1, 2]));
        // With a lid, never.
        let lid = [[0, 1, 2], [1, 1, 2]];
        assert!(dead(&with(&[lid[0], lid[1], [3, 0, 0]]), &with(&[lid[0], lid[1], [1, 1, 1]]), [1, 1, 2]));
    }
}
