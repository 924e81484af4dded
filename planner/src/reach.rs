//! How many moves a robot needs before it can act on a cell: breadth-first
//! distances over the pose graph of one lattice (every face a robot can
//! stand on, joined by docs/model.md's moves), from the poses that can detach a
//! given voxel or attach into a given cell.
//!
//! The L1 distance from the foot to the cell leaves the search on
//! plateaus: a robot next to the voxel to lift, but on the wrong face of
//! its foot (or on the voxel itself), is "there" for L1 yet several moves
//! from a pose that can lift it, and a bounded search may never get past
//! such states.
//!
//! Every move has a reverse move (flat `d` by flat `-d`; concave `d` from
//! normal `n` by concave `-n`; convex `d` by convex `n`), with both poses
//! inside the bounds and in the plane, so the graph is undirected and a
//! field is one breadth-first search from the acting poses; a test checks
//! the symmetry. Robots are not obstacles here: the fields depend on the
//! lattice only, so they are cached per lattice hash and cell, and shared by
//! every state with that lattice.

use rustc_hash::FxHashMap;
use std::rc::Rc;
use trellis_core::bfs::Bfs;
use trellis_core::{Cell, Dir, Lattice, MoveGraph, Plane, Pose};

/// Distance of a pose from which no acting pose is reachable.
pub const UNREACHABLE: u16 = trellis_core::bfs::UNSEEN;

/// What a robot is to do to the cell.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Goal {
    /// Detach the voxel in the cell.
    Detach,
    /// Attach a carried voxel into the empty cell.
    Attach,
}

/// No pose: an unused slot of [`Graph`].
const NONE: u32 = u32::MAX;

/// The pose graph of one lattice: per pose index, the poses one move away
/// (up to four, [`NONE`] filling the rest). Every field over the lattice
/// walks it, so its moves are resolved once a lattice rather than once a
/// field: with a field per robot's target, resolving them in each search
/// took most of a joint step's time.
type Graph = Vec<[u32; 4]>;

/// The cached distance fields of one search.
pub struct Reach {
    plane: Option<Plane>,
    /// The pose graph of the last lattice, by its hash.
    graph: Option<(u64, Graph)>,
    fields: FxHashMap<(u64, Cell, Goal), Rc<Vec<u16>>>,
    search: Bfs<u32>,
    bytes: usize,
    cap_bytes: usize,
}

/// The poses of `l` (inside its bounds and `plane`) from which `goal` on `c` is possible.
pub fn acting_poses(l: &Lattice, plane: Option<Plane>, c: Cell, goal: Goal) -> Vec<Pose> {
    if l.contains(c) != (goal == Goal::Detach) {
        return Vec::new();
    }
    Pose::acting_on(c, plane)
        .map(|(_, p)| p)
        .filter(|p| p.is_valid_in(l) && l.bounds().contains(p.body()) && !l.contains(c.step(p.normal)))
        .collect()
}

impl Reach {
    /// Fields for a scenario with `plane` (2 degrees of freedom) or none,
    /// holding at most about `cap_bytes` before the cache starts over.
    pub fn new(plane: Option<Plane>, cap_bytes: usize) -> Self {
        Reach { plane, graph: None, fields: FxHashMap::default(), search: Bfs::new(), bytes: 0, cap_bytes }
    }

    /// Bytes held by the cache and the pose graph.
    pub fn bytes(&self) -> usize {
        self.bytes + self.graph.as_ref().map_or(0, |(_, g)| g.capacity() * std::mem::size_of::<[u32; 4]>())
    }

    /// The pose graph of `l` (whose changeable cells hash to `lattice_hash`),
    /// built where the last one was of another lattice: over the valid
    /// poses only, since moves keep a pose valid and every field starts
    /// from valid poses.
    fn graph(&mut self, l: &Lattice, lattice_hash: u64) -> &Graph {
        if self.graph.as_ref().is_none_or(|(h, _)| *h != lattice_hash) {
            let mut g = self.graph.take().map(|(_, g)| g).unwrap_or_default();
            g.clear();
            g.resize(l.capacity() * 6, [NONE; 4]);
            for c in l.iter() {
                for n in Dir::ALL {
                    let p = Pose::new(c, n);
                    if !p.is_valid_in(l) || !l.bounds().contains(p.body()) {
                        continue;
                    }
                    let Some(i) = l.pose_index(p) else { continue };
                    for (k, q) in MoveGraph::of(l, self.plane).next(l, p).enumerate() {
                        g[i][k] = l.pose_index(q).map_or(NONE, |j| j as u32);
                    }
                }
            }
            self.graph = Some((lattice_hash, g));
        }
        &self.graph.as_ref().expect("just built").1
    }

    /// The field of `goal` on `c` in `l` (whose changeable cells hash to `lattice_hash`).
    pub fn field(&mut self, l: &Lattice, lattice_hash: u64, c: Cell, goal: Goal) -> Rc<Vec<u16>> {
        if let Some(f) = self.fields.get(&(lattice_hash, c, goal)) {
            return f.clone();
        }
        // The distances go into the cache, so the scratch is given up.
        let mut search = std::mem::take(&mut self.search);
        search.begin(l.pose_capacity());
        for i in acting_poses(l, self.plane, c, goal).into_iter().filter_map(|p| l.pose_index(p)) {
            search.source(i, i as u32, 0);
        }
        let graph = self.graph(l, lattice_hash);
        search.run_all(|i, _, f| {
            for &j in graph[i as usize].iter().filter(|&&j| j != NONE) {
                f.push(j as usize, j);
            }
        });
        let dist = search.into_distances();
        let size = dist.len() * 2 + 64;
        if self.bytes + size > self.cap_bytes {
            self.fields.clear();
            self.bytes = 0;
        }
        self.bytes += size;
        let f = Rc::new(dist);
        self.fields.insert((lattice_hash, c, goal), f.clone());
        f
    }

    /// Moves from pose `p` until `goal` on `c` is possible in `l`, or [`UNREACHABLE`].
    pub fn distance(&mut self, l: &Lattice, lattice_hash: u64, p: Pose, c: Cell, goal: Goal) -> u16 {
        let f = self.field(l, lattice_hash, c, goal);
        at(&f, l, p)
    }
}

/// The value of field `f` (over `l`) at pose `p`.
#[inline]
pub fn at(f: &[u16], l: &Lattice, p: Pose) -> u16 {
    l.pose_index(p).map_or(UNREACHABLE, |i| f[i])
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use trellis_core::Bounds;

    fn lattice(bits: u64) -> Lattice {
        // A 4 x 4 x 2 block of cells inside 6 x 6 x 4 bounds.
        let b = Bounds::new(Cell::new(-1, -1, -1), Cell::new(4, 4, 2));
        let cells = (0..32).filter(|k| bits >> k & 1 == 1).map(|k| Cell::new(k % 4, (k / 4) % 4, k / 16));
        Lattice::from_cells(b, cells).expect("inside the bounds")
    }

    fn valid_poses(l: &Lattice) -> Vec<Pose> {
        l.iter()
            .flat_map(|c| Dir::ALL.map(|n| Pose::new(c, n)))
            .filter(|p| p.is_valid_in(l) && l.bounds().contains(p.body()))
            .collect()
    }

    proptest! {
        // The breadth-first search from the acting poses is only right if
        // every move can be undone.
        #[test]
        fn every_move_has_a_reverse(bits in any::<u32>(), planar in any::<bool>()) {
            let l = lattice(bits as u64);
            let plane = planar.then_some(Plane::Xy);
            for p in valid_poses(&l) {
                if plane.is_some_and(|pl| !pl.contains(p.normal)) {
                    continue;
                }
                for q in MoveGraph::of(&l, plane).next(&l, p) {
                    prop_assert!(q.is_valid_in(&l));
                    prop_assert!(MoveGraph::of(&l, plane).next(&l, q).any(|b| b == p), "{:?} -> {:?} has no way back", p, q);
                }
            }
        }
    }

    #[test]
    fn a_robot_on_the_wrong_face_is_not_there() {
        // A row of three voxels; detach the end one at x = 2.
        let b = Bounds::new(Cell::new(-1, -1, -1), Cell::new(3, 1, 1));
        let l = Lattice::from_cells(b, (0..3).map(|x| Cell::new(x, 0, 0))).expect("inside");
        let mut r = Reach::new(None, 1 << 20);
        let c = Cell::new(2, 0, 0);
        // On top of the middle voxel: lifts it at once.
        assert_eq!(r.distance(&l, 0, Pose::new(Cell::new(1, 0, 0), Dir::PosZ), c, Goal::Detach), 0);
        // On the voxel itself: one move back onto the middle one.
        assert_eq!(r.distance(&l, 0, Pose::new(c, Dir::PosZ), c, Goal::Detach), 1);
        // On the far end's outer face: around the edge, then two flat moves.
        assert_eq!(r.distance(&l, 0, Pose::new(Cell::new(0, 0, 0), Dir::NegX), c, Goal::Detach), 2);
        // Nothing to attach into a full cell.
        assert_eq!(r.distance(&l, 0, Pose::new(Cell::new(1, 0, 0), Dir::PosZ), c, Goal::Attach), UNREACHABLE);
    }
}
