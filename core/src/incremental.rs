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

/// The farthest distance a field holds: the low half of a dense word
/// keeps its top bit for a node raised by a repair.
pub const MAX_RADIUS: u16 = 0x7ffe;

/// The low half of a word of a node raised (no longer held).
const RAISED: u32 = 0x8000;

/// The dense scratch a field is opened on ([`IncrementalBfs::open`]): one
/// word per index, the stamp of the field opened last in the high half
/// and the distance (or a mark of a raised node) in the low, as `crate::bfs::Bfs`
/// keeps its own; a word of an older stamp is not held. One per thread,
/// kept between fields, rather than one per field: a dense array per
/// field is bytes per node of the whole graph, and a hash map costs as
/// much per node as the search the repair saves.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    words: Vec<u32>,
    stamp: u32,
}

impl Scratch {
    /// An empty scratch.
    pub fn new() -> Self {
        Scratch::default()
    }

    /// A new stamp over `size` indices: every word is not held.
    fn begin(&mut self, size: usize) {
        crate::bfs::next_stamp(&mut self.words, &mut self.stamp, size);
    }

    #[inline]
    fn get(&self, i: usize) -> Option<u16> {
        let w = self.words[i];
        (w >> 16 == self.stamp && w & RAISED == 0).then_some(w as u16)
    }

    #[inline]
    fn set(&mut self, i: usize, d: u16) {
        self.words[i] = self.stamp << 16 | u32::from(d);
    }

    #[inline]
    fn raise(&mut self, i: usize) {
        self.words[i] = self.stamp << 16 | RAISED;
    }

    #[inline]
    fn raised(&self, i: usize) -> bool {
        self.words[i] == self.stamp << 16 | RAISED
    }
}

/// The field: every node within `radius` of the sources with its
/// distance, as a list; opened on a [`Scratch`] to be read, grown or
/// repaired.
#[derive(Clone, Debug, Default)]
pub struct IncrementalBfs<N> {
    /// Every node at most `radius` from the sources with its distance,
    /// each once, and no other.
    nodes: Vec<(N, u16)>,
    radius: u16,
    /// Whether no node lies beyond `radius`: every node reachable is held.
    complete: bool,
    /// The sources, by index, sorted.
    sources: Vec<(usize, N)>,
}

/// A field opened on a scratch: the scratch holds its distances by index,
/// and its list may hold stale entries (a node raised, or lowered again)
/// until it is tidied (as [`Open::nodes`], `extend` and `trim` do first).
pub struct Open<'a, N, G> {
    field: &'a mut IncrementalBfs<N>,
    dense: &'a mut Scratch,
    g: &'a G,
    /// Whether the list holds each node once, at its distance.
    tidy: bool,
}

/// Whether a move from `u` leads to the node at index `i` (a candidate
/// of [`Graph::predecessors`] tested).
fn leads_to<G: Graph>(g: &G, u: G::Node, i: usize) -> bool {
    let mut found = false;
    g.successors(u, |y| found |= g.index(y) == i);
    found
}

/// Whether two sorted source lists name the same nodes.
fn same_sources<N>(a: &[(usize, N)], b: &[(usize, N)]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.0 == y.0)
}

/// The sources' indices, sorted, each once.
fn sorted_sources<N: Copy, G: Graph<Node = N>>(g: &G, sources: &[N]) -> Vec<(usize, N)> {
    let mut s: Vec<(usize, N)> = sources.iter().map(|&n| (g.index(n), n)).collect();
    s.sort_unstable_by_key(|e| e.0);
    s.dedup_by_key(|e| e.0);
    s
}

impl<N: Copy> IncrementalBfs<N> {
    /// The field of `sources` (at distance 0) in `g`, to radius 0.
    pub fn new<G: Graph<Node = N>>(g: &G, sources: &[N]) -> Self {
        let sources = sorted_sources(g, sources);
        IncrementalBfs { nodes: sources.iter().map(|s| (s.1, 0)).collect(), radius: 0, complete: false, sources }
    }

    /// A field adopted from a fresh search of `sources` in `g` that reached
    /// exactly the nodes within `radius` (`reached`, each once, with its
    /// distance), and no other (`complete`: none is beyond).
    pub fn adopt<G: Graph<Node = N>>(g: &G, sources: &[N], reached: &[(N, u16)], radius: u16, complete: bool) -> Self {
        let radius = radius.min(MAX_RADIUS);
        let mut nodes = Vec::with_capacity(reached.len());
        nodes.extend(reached.iter().copied().filter(|e| e.1 <= radius));
        IncrementalBfs { nodes, radius, complete, sources: sorted_sources(g, sources) }
    }

    /// How far every node is held.
    pub fn radius(&self) -> u16 {
        self.radius
    }

    /// Whether every reachable node is held.
    pub fn complete(&self) -> bool {
        self.complete
    }

    /// Whether its sources are `sources` (in any order).
    pub fn has_sources<G: Graph<Node = N>>(&self, g: &G, sources: &[N]) -> bool {
        same_sources(&sorted_sources(g, sources), &self.sources)
    }

    /// Opens the field over `g` on `dense` (which `size`, the graph's
    /// index count, sizes): its distances are written there.
    pub fn open<'a, G: Graph<Node = N>>(&'a mut self, dense: &'a mut Scratch, g: &'a G, size: usize) -> Open<'a, N, G> {
        dense.begin(size);
        for &(n, d) in &self.nodes {
            dense.set(g.index(n), d);
        }
        Open { field: self, dense, g, tidy: true }
    }
}

impl<N: Copy, G: Graph<Node = N>> Open<'_, N, G> {
    /// The distance of the node at index `i`, if it is within the radius.
    #[inline]
    pub fn get(&self, i: usize) -> Option<u16> {
        self.dense.get(i)
    }

    /// How far every node is held.
    pub fn radius(&self) -> u16 {
        self.field.radius
    }

    /// Whether every reachable node is held.
    pub fn complete(&self) -> bool {
        self.field.complete
    }

    /// The nodes held, with their distances, each once.
    pub fn nodes(&mut self) -> &[(N, u16)] {
        self.tidy();
        &self.field.nodes
    }

    /// Leaves each node once in the list, at its distance: a node raised
    /// and not lowered again is dropped, one lowered keeps its last entry.
    fn tidy(&mut self) {
        if self.tidy {
            return;
        }
        let (g, dense) = (self.g, &mut *self.dense);
        // The entries kept are marked by a new stamp: an entry whose word
        // has the old one is the first of its node.
        let old = dense.stamp;
        let new = (old + 1) & 0xffff;
        let new = if new == 0 { 1 } else { new };
        self.field.nodes.retain_mut(|e| {
            let i = g.index(e.0);
            let w = dense.words[i];
            if w >> 16 != old || w & RAISED != 0 {
                return false;
            }
            e.1 = w as u16;
            dense.words[i] = new << 16 | (w & 0xffff);
            true
        });
        // Words of the old stamp left over are raised nodes: with the new
        // stamp they read as not held, as they should.
        if new == 1 {
            // The stamp wrapped: words of stamp 1 from long ago would read
            // as held.
            let keep: Vec<usize> = self.field.nodes.iter().map(|e| g.index(e.0)).collect();
            dense.words.fill(0);
            for (k, i) in keep.into_iter().enumerate() {
                dense.words[i] = 1 << 16 | u32::from(self.field.nodes[k].1);
            }
        }
        dense.stamp = new;
        self.tidy = true;
    }

    /// Holds node `n` (index `i`) at `d`.
    #[inline]
    fn hold(&mut self, i: usize, n: N, d: u16) {
        if self.dense.get(i).is_some() || self.dense.raised(i) {
            self.tidy = false;
        }
        self.dense.set(i, d);
        self.field.nodes.push((n, d));
    }

    /// Grows the radius to `to` (or until every reachable node is held),
    /// one depth at a time; stops early, returning false, once more than
    /// `max_len` nodes are held (a budget: the caller then knows that many
    /// lie within the radius reached).
    pub fn extend(&mut self, to: u16, max_len: usize) -> bool {
        let to = to.min(MAX_RADIUS);
        self.tidy();
        let g = self.g;
        // Where the nodes at the radius may be: anywhere at first (a
        // repair leaves the list in no order), then the last depth added.
        let mut from = 0;
        while self.field.radius < to && !self.field.complete {
            if self.field.nodes.len() > max_len {
                return false;
            }
            let r = self.field.radius;
            let first_new = self.field.nodes.len();
            for k in from..first_new {
                let (n, d) = self.field.nodes[k];
                if d != r {
                    continue;
                }
                g.successors(n, |y| {
                    let j = g.index(y);
                    if self.dense.get(j).is_none() {
                        self.dense.set(j, r + 1);
                        self.field.nodes.push((y, r + 1));
                    }
                });
            }
            from = first_new;
            if self.field.nodes.len() == first_new {
                self.field.complete = true;
            } else {
                self.field.radius = r + 1;
            }
        }
        true
    }

    /// Forgets the nodes beyond `radius`, if it held any farther.
    pub fn trim(&mut self, radius: u16) {
        if radius < self.field.radius {
            self.tidy();
            let (g, dense) = (self.g, &mut *self.dense);
            self.field.nodes.retain(|e| {
                let keep = e.1 <= radius;
                if !keep {
                    dense.words[g.index(e.0)] = 0;
                }
                keep
            });
            self.field.radius = radius;
            self.field.complete = false;
        }
    }

    /// Repairs the field for `sources` (replacing the last ones) after the
    /// graph changed: `changed` holds every node whose successors changed
    /// and every node that was or is one of theirs (nodes not held may be
    /// among them, and are passed over). Afterwards it holds what a fresh
    /// search of the new sources over the graph finds within the same
    /// radius.
    pub fn repair(&mut self, sources: &[N], changed: impl IntoIterator<Item = N>) {
        let g = self.g;
        let new_sources = sorted_sources(g, sources);
        let changed: Vec<N> = changed.into_iter().filter(|&n| self.get(g.index(n)).is_some()).collect();
        if changed.is_empty() && same_sources(&new_sources, &self.field.sources) {
            return;
        }
        let is_source = |i: usize| new_sources.binary_search_by_key(&i, |s| s.0).is_ok();
        let old_sources = std::mem::take(&mut self.field.sources);
        let raised = self.raise(&is_source, &old_sources, &changed);
        self.lower(&new_sources, &raised, &changed);
        self.field.sources = new_sources;
        self.field.complete = false;
    }

    /// Whether `v` (index `i`, held at `d`) keeps distance `d`: a source at
    /// 0, or one move from a node held at `d - 1` (a raised one is not).
    fn supported(&self, v: N, i: usize, d: u16, is_source: &impl Fn(usize) -> bool) -> bool {
        if d == 0 {
            return is_source(i);
        }
        let g = self.g;
        let mut found = false;
        g.predecessors(v, |u| found = found || (self.dense.get(g.index(u)) == Some(d - 1) && leads_to(g, u, i)));
        found
    }

    /// The raise: the held nodes whose distance lost its support, taken in
    /// order of their old distance (a node's support is decided before
    /// any node it supports), marked raised; returns them.
    fn raise(&mut self, is_source: &impl Fn(usize) -> bool, old_sources: &[(usize, N)], changed: &[N]) -> Vec<N> {
        let g = self.g;
        let mut heap: BinaryHeap<Reverse<Queued<N>>> = BinaryHeap::new();
        let dense = &*self.dense;
        let push = |heap: &mut BinaryHeap<Reverse<Queued<N>>>, n: N| {
            let i = g.index(n);
            if let Some(d) = dense.get(i) {
                heap.push(Reverse(Queued { d, i, n }));
            }
        };
        for &(_, s) in old_sources.iter().filter(|s| !is_source(s.0)) {
            push(&mut heap, s);
        }
        for &x in changed {
            push(&mut heap, x);
        }
        let mut raised = Vec::new();
        while let Some(Reverse(Queued { d, i, n })) = heap.pop() {
            if self.dense.get(i) != Some(d) || self.supported(n, i, d, is_source) {
                continue;
            }
            self.dense.raise(i);
            self.tidy = false;
            raised.push(n);
            // The nodes it led to one farther may have lost their support:
            // its moves now (those a changed node had before the change
            // are among the changed nodes, queued above).
            let dense = &*self.dense;
            g.successors(n, |y| {
                let j = g.index(y);
                if dense.get(j) == Some(d + 1) {
                    heap.push(Reverse(Queued { d: d + 1, i: j, n: y }));
                }
            });
        }
        raised
    }

    /// The lowering: distances spread in order from the sources, from the
    /// raised nodes' held predecessors and along the changed nodes' moves,
    /// to the radius.
    fn lower(&mut self, sources: &[(usize, N)], raised: &[N], changed: &[N]) {
        let g = self.g;
        let mut heap: BinaryHeap<Reverse<Queued<N>>> = BinaryHeap::new();
        let push = |heap: &mut BinaryHeap<Reverse<Queued<N>>>, d: u16, n: N| {
            heap.push(Reverse(Queued { d, i: g.index(n), n }));
        };
        for &(_, s) in sources {
            push(&mut heap, 0, s);
        }
        for &v in raised {
            let i = g.index(v);
            let mut best = None::<u16>;
            g.predecessors(v, |u| {
                if let Some(du) = self.dense.get(g.index(u)) {
                    if best.is_none_or(|b| du + 1 < b) && leads_to(g, u, i) {
                        best = Some(du + 1);
                    }
                }
            });
            if let Some(b) = best {
                push(&mut heap, b, v);
            }
        }
        // A changed node raised is not held here, and spreads along its
        // moves once the lowering holds it again.
        for &x in changed {
            if let Some(dx) = self.dense.get(g.index(x)) {
                g.successors(x, |y| push(&mut heap, dx + 1, y));
            }
        }
        while let Some(Reverse(Queued { d, i, n })) = heap.pop() {
            if d > self.field.radius {
                break;
            }
            if self.dense.get(i).is_some_and(|held| held <= d) {
                continue;
            }
            self.hold(i, n, d);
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
    fn assert_fresh(
        f: &mut Open<'_, IndexedPose, FaceMoves<'_>>,
        g: &FaceMoves<'_>,
        sources: &[IndexedPose],
        what: &str,
    ) {
        let want = fresh(g, sources);
        for (i, &d) in want.iter().enumerate() {
            let expect = (d != UNSEEN && d <= f.radius()).then_some(d);
            assert_eq!(f.get(i), expect, "{what}: pose index {i}, radius {}", f.radius());
        }
        if f.complete() {
            assert!(want.iter().all(|&d| d == UNSEEN || d <= f.radius()), "{what}: complete yet a node lies beyond");
        }
        let r = f.radius();
        let listed = f.nodes();
        assert_eq!(listed.len(), want.iter().filter(|&&d| d != UNSEEN && d <= r).count(), "{what}: each once");
        assert!(listed.iter().all(|&(n, d)| want[n.index()] == d), "{what}: the list's distances");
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
        let mut dense = Scratch::new();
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
            let mut o = f.open(&mut dense, &g, l.pose_capacity());
            o.extend(rng.gen_range(2..12), usize::MAX);
            assert_fresh(&mut o, &g, &sources, &format!("seed {seed}, first"));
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
                // Opened afresh each time, as a robot's field is: another
                // robot's field may have used the scratch in between.
                let mut o = f.open(&mut dense, &g, l.pose_capacity());
                o.repair(&sources, faces);
                repairs += 1;
                let what = format!("seed {seed}, edit {edit}, cells {changed:?}");
                match rng.gen_range(0..3) {
                    0 => o.trim(rng.gen_range(0..8)),
                    1 => {
                        let to = o.radius() + rng.gen_range(1..6);
                        o.extend(to, usize::MAX);
                    }
                    _ => {}
                }
                assert_fresh(&mut o, &g, &sources, &format!("{what}, resized"));
                if rng.gen_bool(0.2) {
                    // Another field on the same scratch.
                    let mut other = IncrementalBfs::new(&g, &sources[..sources.len().min(1)]);
                    other.open(&mut dense, &g, l.pose_capacity()).extend(3, usize::MAX);
                }
            }
        }
        assert!(repairs >= 1000);
    }

    #[test]
    fn a_field_reopened_past_the_stamps_wrap_holds_what_it_held() {
        let b = Bounds::new(Cell::new(0, 0, 0), Cell::new(4, 3, 1));
        let l = Lattice::from_cells(b, b.cells().filter(|c| c.z == 0)).expect("in bounds");
        let g = FaceMoves { l: &l, plane: None, blocked: &[] };
        let s = l.indexed(Pose::new(Cell::new(0, 0, 0), Dir::PosZ)).expect("in bounds");
        let t = l.indexed(Pose::new(Cell::new(4, 3, 0), Dir::PosZ)).expect("in bounds");
        let mut f = IncrementalBfs::new(&g, &[s]);
        let mut dense = Scratch::new();
        f.open(&mut dense, &g, l.pose_capacity()).extend(4, usize::MAX);
        for k in 0..70_000 {
            // Sources moved back and forth: a repair and a tidy each time.
            let now = if k % 2 == 0 { t } else { s };
            let mut o = f.open(&mut dense, &g, l.pose_capacity());
            o.repair(&[now], std::iter::empty());
            o.nodes();
            if k % 9_999 == 0 || k >= 69_998 {
                assert_fresh(&mut o, &g, &[now], &format!("open {k}"));
            }
        }
    }

    #[test]
    fn extension_stops_at_its_budget_and_at_the_last_node() {
        let b = Bounds::new(Cell::new(0, 0, 0), Cell::new(9, 0, 1));
        let l = Lattice::from_cells(b, (0..10).map(|x| Cell::new(x, 0, 0))).expect("in bounds");
        let g = FaceMoves { l: &l, plane: Some(crate::Plane::Xz), blocked: &[] };
        let s = l.indexed(Pose::new(Cell::new(0, 0, 0), Dir::PosZ)).expect("in bounds");
        let mut f = IncrementalBfs::new(&g, &[s]);
        let mut dense = Scratch::new();
        let mut o = f.open(&mut dense, &g, l.pose_capacity());
        assert!(!o.extend(100, 3));
        assert!(o.nodes().len() > 3 && o.radius() < 100 && !o.complete());
        assert!(o.extend(100, usize::MAX));
        assert!(o.complete() && o.radius() < 100);
        assert_fresh(&mut o, &g, &[s], "a bar");
    }
}
