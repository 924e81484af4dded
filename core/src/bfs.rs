//! The one breadth-first search: over any graph whose nodes have dense
//! indices (the poses of a lattice's bounds, its cells, a pose graph's
//! slots), with distances in a dense array and a budget in expansions.
//!
//! Not `pathfinding`'s `bfs`/`dijkstra_all`: they keep what they saw in a
//! hash map and allocate per search, where every field here is over a
//! dense index a search fills again and again (a robot's own guide, a
//! step); and they have no budget, which a robot's search needs so that a
//! step costs a bounded amount whatever the structure. The scratch here is
//! kept between searches and begins a search in constant time.

use crate::cell::Cell;
use crate::lattice::Lattice;

/// The distance of a node not reached.
pub const UNSEEN: u16 = u16::MAX;

/// What to do with a node just taken from the queue.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Visit {
    /// Expand it: its neighbours are pushed at one more.
    Expand,
    /// Keep its distance but do not expand it (a horizon).
    Skip,
    /// End the search here, before it is expanded.
    Stop,
}

/// How a search ended.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub struct Ended {
    /// The nodes expanded.
    pub expanded: usize,
    /// Whether the budget ended it (the node past it was not expanded).
    pub cut: bool,
    /// Whether no node was left in the queue when it ended, and no budget
    /// cut it: with no [`Visit::Stop`], every node reachable through
    /// expanded ones has its distance.
    pub exhausted: bool,
}

/// What a push or a source found at its index.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Pushed {
    /// Reached before: nothing changed.
    Already,
    /// Reached now.
    New,
    /// Reached now, and marked awaited ([`Bfs::mark`]) before.
    Awaited,
}

impl Pushed {
    /// Whether the node was reached now.
    #[inline]
    pub fn is_new(self) -> bool {
        self != Pushed::Already
    }
}

/// The low half of a word that is marked awaited and not reached.
const MARK: u32 = 0xffff;

/// A breadth-first search's scratch, kept between searches so that a warm
/// one allocates nothing and begins in constant time.
///
/// Per index one word: the stamp of the search that last touched it in the
/// high half, its distance (or a mark of an awaited node) in the low. A word of an older
/// stamp is unreached, so a search forgets the last one by taking a new
/// stamp, and one load tells whether and how far a node is reached.
///
/// The queue is a list read from its front (`head`), not a ring: a search
/// keeps every node it reached in it until the next begins, which costs
/// no more than the words it set, and a push or a take is then a store or
/// a load with no wrap-around to test.
#[derive(Clone, Debug)]
pub struct Bfs<N> {
    words: Vec<u32>,
    stamp: u32,
    queue: Vec<(N, u16)>,
    head: usize,
}

impl<N> Default for Bfs<N> {
    fn default() -> Self {
        Bfs { words: Vec::new(), stamp: 0, queue: Vec::new(), head: 0 }
    }
}

/// Where an expansion pushes the neighbours of the node it expands.
pub struct Frontier<'a, N> {
    words: &'a mut [u32],
    stamp: u32,
    queue: &'a mut Vec<(N, u16)>,
    next: u16,
}

/// Takes a new `stamp` for `words`, sized to `size` indices: afterwards
/// no word holds it, so every index reads as untouched. Stamps are 16
/// bits (the high half of a word): when they wrap, every word is cleared
/// once. The stamped scratches' one rule of beginning (this search's, and
/// `crate::incremental`'s).
pub(crate) fn next_stamp(words: &mut Vec<u32>, stamp: &mut u32, size: usize) {
    if words.len() != size {
        words.clear();
        words.resize(size, 0);
        *stamp = 0;
    }
    *stamp = (*stamp + 1) & 0xffff;
    if *stamp == 0 {
        words.fill(0);
        *stamp = 1;
    }
}

/// The distance word `w` holds for search `stamp` ([`UNSEEN`] if it holds
/// none: an older stamp, or a mark).
#[inline]
fn distance(w: u32, stamp: u32) -> u16 {
    if w >> 16 == stamp && w & 0xffff != MARK {
        w as u16
    } else {
        UNSEEN
    }
}

/// Reaches index `i` at `d` in `words` of search `stamp`, if it is not yet.
#[inline]
fn reach(words: &mut [u32], stamp: u32, i: usize, d: u16) -> Pushed {
    let w = words[i];
    let found = if w >> 16 != stamp {
        Pushed::New
    } else if w & 0xffff == MARK {
        Pushed::Awaited
    } else {
        return Pushed::Already;
    };
    words[i] = stamp << 16 | u32::from(d);
    found
}

impl<N: Copy> Frontier<'_, N> {
    /// Reaches node `n` at index `i` one move past the node expanded, if
    /// it was not reached yet.
    #[inline]
    pub fn push(&mut self, i: usize, n: N) -> Pushed {
        let found = reach(self.words, self.stamp, i, self.next);
        if found.is_new() {
            self.queue.push((n, self.next));
        }
        found
    }

    /// The distance of the nodes pushed now.
    #[inline]
    pub fn depth(&self) -> u16 {
        self.next
    }
}

impl<N: Copy> Bfs<N> {
    /// An empty scratch.
    pub fn new() -> Self {
        Bfs::default()
    }

    /// Begins a search over the indices `0..size`, forgetting the last.
    pub fn begin(&mut self, size: usize) {
        next_stamp(&mut self.words, &mut self.stamp, size);
        self.queue.clear();
        self.head = 0;
    }

    /// A source: node `n` at index `i`, at distance `d` (below
    /// [`UNSEEN`]), unless `i` is reached already.
    #[inline]
    pub fn source(&mut self, i: usize, n: N, d: u16) -> Pushed {
        let d = d.min(UNSEEN - 1);
        let found = reach(&mut self.words, self.stamp, i, d);
        if found.is_new() {
            self.queue.push((n, d));
        }
        found
    }

    /// Marks index `i` awaited, so that reaching it says so
    /// ([`Pushed::Awaited`]); whether it was neither marked nor reached.
    #[inline]
    pub fn mark(&mut self, i: usize) -> bool {
        if self.words[i] >> 16 == self.stamp {
            return false;
        }
        self.words[i] = self.stamp << 16 | MARK;
        true
    }

    /// Takes nodes in order of distance: `visit` says what to do with each,
    /// and `expand` pushes the neighbours of those to expand. At most
    /// `budget` are expanded: the one past it ends the search, cut.
    pub fn run(
        &mut self,
        budget: usize,
        mut visit: impl FnMut(N, u16) -> Visit,
        mut expand: impl FnMut(N, u16, &mut Frontier<'_, N>),
    ) -> Ended {
        let mut ended = Ended::default();
        while let Some(&(n, d)) = self.queue.get(self.head) {
            self.head += 1;
            match visit(n, d) {
                Visit::Skip => continue,
                Visit::Stop => break,
                Visit::Expand if ended.expanded == budget => {
                    ended.cut = true;
                    break;
                }
                Visit::Expand => {}
            }
            ended.expanded += 1;
            let mut f = Frontier {
                words: &mut self.words,
                stamp: self.stamp,
                queue: &mut self.queue,
                // Past the bound a distance stays at it, never at
                // `UNSEEN`: a node reached is not reached again.
                next: d.saturating_add(1).min(UNSEEN - 1),
            };
            expand(n, d, &mut f);
        }
        ended.exhausted = self.head == self.queue.len() && !ended.cut;
        ended
    }

    /// Every node reached (with `visit` always [`Visit::Expand`]) and no
    /// budget.
    pub fn run_all(&mut self, expand: impl FnMut(N, u16, &mut Frontier<'_, N>)) -> Ended {
        self.run(usize::MAX, |_, _| Visit::Expand, expand)
    }

    /// The distance at index `i` ([`UNSEEN`] if not reached).
    #[inline]
    pub fn dist(&self, i: usize) -> u16 {
        distance(self.words[i], self.stamp)
    }

    /// Every node the last search reached, with its distance, in the order
    /// reached (so by distance).
    pub fn reached(&self) -> &[(N, u16)] {
        &self.queue
    }

    /// The distances by index ([`UNSEEN`] where not reached), the scratch
    /// given up.
    pub fn into_distances(self) -> Vec<u16> {
        self.words.iter().map(|&w| distance(w, self.stamp)).collect()
    }
}

/// Hop distances over the cells of `space`'s bounds for which `inside`
/// holds, joined by shared faces, from `sources` (those inside): left in
/// `search`, by `space`'s cell index.
pub fn cell_hops(
    search: &mut Bfs<Cell>,
    space: &Lattice,
    sources: impl IntoIterator<Item = Cell>,
    inside: impl Fn(Cell) -> bool,
) {
    search.begin(space.capacity());
    for c in sources.into_iter().filter(|&c| inside(c)) {
        if let Some(i) = space.index(c) {
            search.source(i, c, 0);
        }
    }
    search.run_all(|c, _, f| {
        for n in c.neighbours().filter(|&n| inside(n)) {
            if let Some(j) = space.index(n) {
                f.push(j, n);
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A path graph 0 - 1 - ... - 9.
    fn line(n: usize, i: usize, f: &mut Frontier<'_, usize>) {
        for j in [i.wrapping_sub(1), i + 1] {
            if j < n {
                f.push(j, j);
            }
        }
    }

    #[test]
    fn distances_are_hops_and_a_second_search_forgets_the_first() {
        let mut b = Bfs::new();
        b.begin(10);
        b.source(0, 0, 0);
        let e = b.run_all(|i, _, f| line(10, i, f));
        assert_eq!(e, Ended { expanded: 10, cut: false, exhausted: true });
        assert_eq!((0..10).map(|i| b.dist(i)).collect::<Vec<_>>(), [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]);
        b.begin(10);
        b.source(9, 9, 0);
        b.source(0, 0, 0);
        b.run_all(|i, _, f| line(10, i, f));
        assert_eq!(b.clone().into_distances(), [0, 1, 2, 3, 4, 4, 3, 2, 1, 0]);
    }

    #[test]
    fn a_marked_node_says_so_when_reached_and_stamps_wrap_cleanly() {
        let mut b = Bfs::new();
        for _ in 0..70_000 {
            b.begin(10);
            assert!(b.mark(4) && !b.mark(4));
            b.source(0, 0, 0);
            let mut awaited = Vec::new();
            b.run_all(|i: usize, _, f| {
                for j in [i.wrapping_sub(1), i + 1].into_iter().filter(|&j| j < 10) {
                    if f.push(j, j) == Pushed::Awaited {
                        awaited.push(j);
                    }
                }
            });
            assert_eq!(awaited, [4]);
            assert_eq!(b.dist(4), 4);
        }
    }

    #[test]
    fn the_budget_cuts_before_the_node_past_it_and_a_horizon_is_not_expanded() {
        let mut b = Bfs::new();
        b.begin(10);
        b.source(0, 0, 0);
        let e = b.run(3, |_, _| Visit::Expand, |i, _, f| line(10, i, f));
        assert_eq!(e, Ended { expanded: 3, cut: true, exhausted: false });
        assert_eq!(b.dist(3), 3);
        assert_eq!(b.dist(4), UNSEEN);
        b.begin(10);
        b.source(0, 0, 0);
        let e = b.run(usize::MAX, |_, d| if d >= 2 { Visit::Skip } else { Visit::Expand }, |i, _, f| line(10, i, f));
        assert_eq!(e, Ended { expanded: 2, cut: false, exhausted: true });
        assert_eq!((b.dist(2), b.dist(3)), (2, UNSEEN));
        b.begin(10);
        b.source(0, 0, 0);
        b.source(9, 9, 0);
        let e = b.run(usize::MAX, |i, _| if i == 2 { Visit::Stop } else { Visit::Expand }, |i, _, f| line(10, i, f));
        assert_eq!(e, Ended { expanded: 4, cut: false, exhausted: false });
        assert_eq!(b.dist(7), 2);
    }
}
