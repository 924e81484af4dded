//! A breadth-first field kept between searches and repaired where its
//! graph or its sources changed (dynamic breadth-first repair, the
//! unit-weight case of LPA*): the distances it holds are exactly those a
//! fresh search ([`crate::bfs::Bfs`]) from the same sources over the same
//! graph finds, to the radius it has reached.
//!
//! It holds every node within its radius and no other, so what a fresh
//! search truncated at a depth would settle is what it holds to that
//! depth. A repair raises the nodes that lost their support (taken in
//! order of their old distance: one keeps its distance while a node one
//! nearer that kept its own still leads to it), then lowers from the
//! sources, the changed nodes' moves and the raised nodes' remaining
//! predecessors, in order of distance. It costs in proportion to the
//! nodes whose distance changed and their neighbours, not to the field.
//!
//! Not `pathfinding`: it has no incremental search; and the graph is
//! directed (a concave corner is climbed one way), so a repair needs each
//! node's predecessors, which the [`Graph`] gives.

use rustc_hash::{FxHashMap, FxHashSet};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// A directed graph with dense node indices, as a repair walks it.
pub trait Graph {
    /// A node, with what its moves need.
    type Node: Copy;

    /// The node's dense index.
    fn index(&self, n: Self::Node) -> usize;

    /// Calls `f` with every node one move from `n`.
    fn successors(&self, n: Self::Node, f: impl FnMut(Self::Node));

    /// Calls `f` with every node from which one move may lead to `n`: at
    /// least those whose [`successors`](Graph::successors) hold `n` (the
    /// repair tests each candidate by its successors).
    fn predecessors(&self, n: Self::Node, f: impl FnMut(Self::Node));
}

/// A node and its distance, ordered by distance then index (the node
/// itself is carried, not compared).
#[derive(Clone, Copy, Debug)]
struct Queued<N> {
    d: u16,
    i: usize,
    n: N,
}

impl<N> PartialEq for Queued<N> {
    fn eq(&self, o: &Self) -> bool {
        (self.d, self.i) == (o.d, o.i)
    }
}
impl<N> Eq for Queued<N> {}
impl<N> PartialOrd for Queued<N> {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl<N> Ord for Queued<N> {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        (self.d, self.i).cmp(&(o.d, o.i))
    }
}

/// The field: every node within `radius` of the sources with its distance.
#[derive(Clone, Debug)]
pub struct IncrementalBfs<N> {
    /// By index: the node and its distance, for every node at most
    /// `radius` from the sources, and no other.
    dist: FxHashMap<usize, (N, u16)>,
    radius: u16,
    /// Whether no node lies beyond `radius`: every node reachable is held.
    complete: bool,
    /// The nodes at `radius`, while known (a repair forgets them).
    frontier: Option<Vec<N>>,
    /// The sources' indices, sorted.
    sources: Vec<usize>,
}

impl<N: Copy> IncrementalBfs<N> {
    /// The field of `sources` (at distance 0) in `g`, to radius 0.
    pub fn new<G: Graph<Node = N>>(g: &G, sources: &[N]) -> Self {
        let mut f = IncrementalBfs {
            dist: FxHashMap::default(),
            radius: 0,
            complete: false,
            frontier: None,
            sources: Vec::new(),
        };
        for &s in sources {
            f.dist.insert(g.index(s), (s, 0));
        }
        f.sources = f.dist.keys().copied().collect();
        f.sources.sort_unstable();
        f
    }

    /// A field adopted from a fresh search of `sources` in `g` that reached
    /// exactly the nodes within `radius` (`reached`, with their distances),
    /// and no other (`complete`: none is beyond).
    pub fn adopt<G: Graph<Node = N>>(
        g: &G,
        sources: &[N],
        reached: impl IntoIterator<Item = (N, u16)>,
        radius: u16,
        complete: bool,
    ) -> Self {
        let mut f = IncrementalBfs::new(g, sources);
        let reached = reached.into_iter();
        f.dist.clear();
        f.dist.reserve(reached.size_hint().0);
        f.dist.extend(reached.into_iter().map(|(n, d)| (g.index(n), (n, d))));
        f.radius = radius;
        f.complete = complete;
        f
    }

    /// The distance of the node at index `i`, if it is within the radius.
    #[inline]
    pub fn get(&self, i: usize) -> Option<u16> {
        self.dist.get(&i).map(|e| e.1)
    }

    /// How far every node is held.
    pub fn radius(&self) -> u16 {
        self.radius
    }

    /// Whether every reachable node is held.
    pub fn complete(&self) -> bool {
        self.complete
    }

    /// How many nodes are held.
    pub fn len(&self) -> usize {
        self.dist.len()
    }

    /// Whether none is (no source).
    pub fn is_empty(&self) -> bool {
        self.dist.is_empty()
    }

    /// Whether its sources are `sources` (in any order).
    pub fn has_sources<G: Graph<Node = N>>(&self, g: &G, sources: &[N]) -> bool {
        let mut s: Vec<usize> = sources.iter().map(|&n| g.index(n)).collect();
        s.sort_unstable();
        s.dedup();
        s == self.sources
    }

    /// The nodes held, with their distances, in no order.
    pub fn iter(&self) -> impl Iterator<Item = (N, u16)> + '_ {
        self.dist.values().copied()
    }

    /// Grows the radius to `to` (or until every reachable node is held),
    /// one depth at a time; stops early, returning false, once more than
    /// `max_len` nodes are held (a budget: the caller then knows that many
    /// lie within the radius reached).
    pub fn extend<G: Graph<Node = N>>(&mut self, g: &G, to: u16, max_len: usize) -> bool {
        while self.radius < to && !self.complete {
            if self.dist.len() > max_len {
                return false;
            }
            let r = self.radius;
            let frontier = match self.frontier.take() {
                Some(f) => f,
                None => self.dist.values().filter(|e| e.1 == r).map(|e| e.0).collect(),
            };
            let mut next = Vec::new();
            for n in frontier {
                g.successors(n, |y| {
                    if let std::collections::hash_map::Entry::Vacant(v) = self.dist.entry(g.index(y)) {
                        v.insert((y, r + 1));
                        next.push(y);
                    }
                });
            }
            if next.is_empty() {
                self.complete = true;
            } else {
                self.radius = r + 1;
                self.frontier = Some(next);
            }
        }
        true
    }

    /// Forgets the nodes beyond `radius`, if it held any farther.
    pub fn trim(&mut self, radius: u16) {
        if radius < self.radius {
            self.dist.retain(|_, e| e.1 <= radius);
            self.radius = radius;
            self.complete = false;
            self.frontier = None;
        }
    }

    /// Repairs the field for `sources` (replacing the last ones) after `g`
    /// changed: `changed` holds every node whose successors changed and
    /// every node that was or is one of theirs (nodes not held may be
    /// among them, and are passed over). Afterwards it holds what a fresh
    /// search of the new sources over `g` finds within the same radius.
    pub fn repair<G: Graph<Node = N>>(&mut self, g: &G, sources: &[N], changed: impl IntoIterator<Item = N>) {
        let mut new_sources: Vec<(usize, N)> = sources.iter().map(|&s| (g.index(s), s)).collect();
        new_sources.sort_unstable_by_key(|s| s.0);
        new_sources.dedup_by_key(|s| s.0);
        let is_source = |i: usize| new_sources.binary_search_by_key(&i, |s| s.0).is_ok();
        let changed: Vec<N> = changed.into_iter().filter(|&n| self.dist.contains_key(&g.index(n))).collect();
        let same_sources =
            self.sources.len() == new_sources.len() && self.sources.iter().zip(&new_sources).all(|(a, b)| *a == b.0);
        if changed.is_empty() && same_sources {
            return;
        }
        let affected = self.raise(g, &is_source, &changed);
        self.lower(g, &new_sources, &affected, &changed);
        self.sources = new_sources.iter().map(|s| s.0).collect();
        self.complete = false;
        self.frontier = None;
    }

    /// Whether `v` (index `i`, held at `d`) keeps distance `d`: a source at
    /// 0, or one move from a node held at `d - 1` and not `raised`.
    fn supported<G: Graph<Node = N>>(
        &self,
        g: &G,
        v: N,
        i: usize,
        d: u16,
        is_source: &impl Fn(usize) -> bool,
        raised: &FxHashSet<usize>,
    ) -> bool {
        if d == 0 {
            return is_source(i);
        }
        let mut found = false;
        g.predecessors(v, |u| {
            let j = g.index(u);
            if !found && self.get(j) == Some(d - 1) && !raised.contains(&j) {
                g.successors(u, |y| found |= g.index(y) == i);
            }
        });
        found
    }

    /// The raise: the held nodes whose distance lost its support, taken in
    /// order of their old distance (a node's support is decided before
    /// any node it supports).
    fn raise<G: Graph<Node = N>>(&self, g: &G, is_source: &impl Fn(usize) -> bool, changed: &[N]) -> FxHashSet<usize> {
        let mut heap: BinaryHeap<Reverse<Queued<N>>> = BinaryHeap::new();
        let push = |heap: &mut BinaryHeap<Reverse<Queued<N>>>, i: usize| {
            if let Some(&(n, d)) = self.dist.get(&i) {
                heap.push(Reverse(Queued { d, i, n }));
            }
        };
        for &i in self.sources.iter().filter(|&&i| !is_source(i)) {
            push(&mut heap, i);
        }
        for &x in changed {
            push(&mut heap, g.index(x));
        }
        let mut raised = FxHashSet::default();
        while let Some(Reverse(Queued { d, i, n })) = heap.pop() {
            if raised.contains(&i) || self.supported(g, n, i, d, is_source, &raised) {
                continue;
            }
            raised.insert(i);
            // The nodes it led to one farther may have lost their support:
            // its moves now (those a changed node had before the change
            // are among the changed nodes, queued above).
            g.successors(n, |y| {
                let j = g.index(y);
                if self.get(j) == Some(d + 1) {
                    push(&mut heap, j);
                }
            });
        }
        raised
    }

    /// The lowering: the raised nodes are forgotten, then distances spread
    /// in order from the sources, from the raised nodes' held predecessors
    /// and along the changed nodes' moves, to the radius.
    fn lower<G: Graph<Node = N>>(&mut self, g: &G, sources: &[(usize, N)], raised: &FxHashSet<usize>, changed: &[N]) {
        let raised: Vec<N> = raised.iter().filter_map(|i| self.dist.remove(i)).map(|e| e.0).collect();
        let mut heap: BinaryHeap<Reverse<Queued<N>>> = BinaryHeap::new();
        let push = |heap: &mut BinaryHeap<Reverse<Queued<N>>>, d: u16, n: N| {
            heap.push(Reverse(Queued { d, i: g.index(n), n }));
        };
        for &(_, s) in sources {
            push(&mut heap, 0, s);
        }
        for &v in &raised {
            let i = g.index(v);
            let mut best = None::<u16>;
            g.predecessors(v, |u| {
                if let Some(du) = self.get(g.index(u)) {
                    if best.is_none_or(|b| du + 1 < b) {
                        let mut leads = false;
                        g.successors(u, |y| leads |= g.index(y) == i);
                        if leads {
                            best = Some(du + 1);
                        }
                    }
                }
            });
            if let Some(b) = best {
                push(&mut heap, b, v);
            }
        }
        // A changed node raised is forgotten here, and spreads along its
        // moves once the lowering sets it again.
        for &x in changed {
            if let Some(dx) = self.get(g.index(x)) {
                g.successors(x, |y| push(&mut heap, dx + 1, y));
            }
        }
        while let Some(Reverse(Queued { d, i, n })) = heap.pop() {
            if d > self.radius {
                break;
            }
            if self.get(i).is_some_and(|held| held <= d) {
                continue;
            }
            self.dist.insert(i, (n, d));
            g.successors(n, |y| push(&mut heap, d + 1, y));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bfs::{Bfs, UNSEEN};
    use crate::cell::{Cell, Dir};
    use crate::lattice::{Bounds, Lattice};
    use crate::moves::{FaceMoves, IndexedPose};
    use crate::robot::Pose;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The fresh search: every face's distance from `sources` (UNSEEN if
    /// not reached), by pose index.
    fn fresh(g: &FaceMoves<'_>, sources: &[IndexedPose]) -> Vec<u16> {
        let mut b = Bfs::new();
        b.begin(g.l.pose_capacity());
        for &s in sources {
            b.source(s.index(), s, 0);
        }
        b.run_all(|n, _, f| {
            g.successors(n, |y| {
                f.push(y.index(), y);
            })
        });
        (0..g.l.pose_capacity()).map(|i| b.dist(i)).collect()
    }

    /// Holds `f` equal to the fresh search within its radius, and holding
    /// nothing beyond (and, complete, everything reachable).
    fn assert_fresh(f: &IncrementalBfs<IndexedPose>, g: &FaceMoves<'_>, sources: &[IndexedPose], what: &str) {
        let want = fresh(g, sources);
        for (i, &d) in want.iter().enumerate() {
            let expect = (d != UNSEEN && d <= f.radius()).then_some(d);
            assert_eq!(f.get(i), expect, "{what}: pose index {i}, radius {}", f.radius());
        }
        if f.complete() {
            assert!(want.iter().all(|&d| d == UNSEEN || d <= f.radius()), "{what}: complete yet a node lies beyond");
        }
        assert_eq!(f.len(), want.iter().filter(|&&d| d != UNSEEN && d <= f.radius()).count());
    }

    fn random_sources(g: &FaceMoves<'_>, rng: &mut ChaCha8Rng, k: usize) -> Vec<IndexedPose> {
        let cells: Vec<Cell> = g.l.iter().collect();
        let mut out = Vec::new();
        for _ in 0..40 * k {
            if out.len() == k || cells.is_empty() {
                break;
            }
            let p = Pose::new(cells[rng.gen_range(0..cells.len())], Dir::ALL[rng.gen_range(0..6)]);
            if g.startable(p) {
                out.push(g.l.indexed(p).expect("a startable face is in bounds"));
            }
        }
        out
    }

    /// Random lattices, random sources and random edits (cells toggled,
    /// sources moved, both at once): after each repair and extension the
    /// field is the fresh search's, in every radius reached.
    #[test]
    fn a_repaired_field_is_the_fresh_search_on_random_edit_sequences() {
        let b = Bounds::new(Cell::new(0, 0, 0), Cell::new(6, 5, 3));
        let mut repairs = 0;
        for seed in 0..40u64 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut l = Lattice::new(b);
            for c in b.cells() {
                if c.z == 0 || (rng.gen_bool(0.35) && c.z < 3) {
                    l.insert(c);
                }
            }
            let blocked: Vec<Cell> = if seed % 3 == 0 { vec![Cell::new(3, 3, 1)] } else { Vec::new() };
            let plane = if seed % 5 == 4 { Some(crate::Plane::Xz) } else { None };
            let mut sources = random_sources(&FaceMoves { l: &l, plane, blocked: &blocked }, &mut rng, 3);
            let g = FaceMoves { l: &l, plane, blocked: &blocked };
            let mut f = IncrementalBfs::new(&g, &sources);
            f.extend(&g, rng.gen_range(2..12), usize::MAX);
            assert_fresh(&f, &g, &sources, &format!("seed {seed}, first"));
            for edit in 0..25 {
                let mut changed = Vec::new();
                for _ in 0..rng.gen_range(0..4) {
                    let c = Cell::new(rng.gen_range(0..7), rng.gen_range(0..6), rng.gen_range(0..4));
                    if l.contains(c) {
                        l.remove(c);
                    } else {
                        l.insert(c);
                    }
                    changed.push(c);
                }
                let g = FaceMoves { l: &l, plane, blocked: &blocked };
                if rng.gen_bool(0.4) || sources.iter().any(|s| !g.startable(s.pose)) {
                    sources.retain(|s| g.startable(s.pose) && rng.gen_bool(0.7));
                    let k = rng.gen_range(0..3);
                    sources.extend(random_sources(&g, &mut rng, k));
                }
                let faces = changed.iter().flat_map(|&c| Pose::readers(c)).filter_map(|p| l.indexed(p));
                f.repair(&g, &sources, faces);
                repairs += 1;
                let what = format!("seed {seed}, edit {edit}, cells {changed:?}");
                assert_fresh(&f, &g, &sources, &what);
                match rng.gen_range(0..3) {
                    0 => f.trim(rng.gen_range(0..8)),
                    1 => drop(f.extend(&g, f.radius() + rng.gen_range(1..6), usize::MAX)),
                    _ => {}
                }
                assert_fresh(&f, &g, &sources, &format!("{what}, resized"));
            }
        }
        assert!(repairs >= 1000);
    }

    #[test]
    fn extension_stops_at_its_budget_and_at_the_last_node() {
        let b = Bounds::new(Cell::new(0, 0, 0), Cell::new(9, 0, 1));
        let l = Lattice::from_cells(b, (0..10).map(|x| Cell::new(x, 0, 0))).expect("in bounds");
        let g = FaceMoves { l: &l, plane: Some(crate::Plane::Xz), blocked: &[] };
        let s = l.indexed(Pose::new(Cell::new(0, 0, 0), Dir::PosZ)).expect("in bounds");
        let mut f = IncrementalBfs::new(&g, &[s]);
        assert!(!f.extend(&g, 100, 3));
        assert!(f.len() > 3 && f.radius() < 100 && !f.complete());
        assert!(f.extend(&g, 100, usize::MAX));
        assert!(f.complete() && f.radius() < 100);
        assert_fresh(&f, &g, &[s], "a bar");
    }
}
