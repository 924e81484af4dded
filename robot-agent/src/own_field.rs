//! One field of the robot's own guide ([`crate::own_guide`]) and how it is
//! made: a breadth-first search over the believed lattice's faces from
//! the work's faces, until the poses the robot weighs are settled and
//! [`MARGIN`] moves past, or [`BUDGET`] faces; or the same field read off
//! the distances kept from the last search and repaired where the belief
//! changed ([`IncrementalBfs`]), which gives exactly what the search would.
//!
//! Why the two agree: a search that the budget does not cut settles
//! exactly the faces at most `H` moves from its sources, `H` being the
//! farthest query's distance plus [`MARGIN`] (unbounded when a query can
//! never be settled); it expands those nearer than `H`, is cut when they
//! are more than [`BUDGET`], and ends with an empty queue when at most one
//! face is at `H` (the one it stops at is the last). All of that is a
//! function of the distances alone, which the kept field holds to its
//! radius. Where the budget cuts, what a search settled depends on the
//! order of its queue: that field is searched afresh; so is one whose
//! sources changed, where a repair's raise spreads over most of the field
//! and costs more than the search.

use rustc_hash::FxHashMap;
use trellis_compiler::fields::FAR;
use trellis_core::bfs::{Bfs, Pushed, Visit};
use trellis_core::incremental::{IncrementalBfs, Open, Scratch};
use trellis_core::moves::{step_clear, FaceMoves, IndexedPose};
use trellis_core::{Bounds, Cell, Pose};

/// The most faces one search expands.
pub const BUDGET: usize = 16_384;

/// How far (L∞ from the robot's body) a search keeps what it settled: the
/// poses the robot weighs until it walks `RESEARCH_AFTER` cells (see
/// [`crate::own_guide`]).
pub const KEPT: i32 = 6;

/// Moves settled past the farthest pose weighed, so that the next step's
/// poses are mostly settled already.
pub const MARGIN: u16 = 3;

/// The value of a pose a search did not settle, less its aim (see
/// [`crate::own_guide`]): above any value a search within [`BUDGET`] finds.
pub const AIM_BASE: u16 = 500;

/// Depths a kept field holds past the last field read off it, before the
/// farther ones are forgotten: the robot walks a little and needs them
/// again, but a field kept far past its use costs a repair of faces
/// nobody reads.
const TRIM_AFTER: u16 = 4;

/// Cells changed in the belief since a kept field was repaired, past which
/// it is dropped and the next field searched afresh: a repair of that many
/// costs more than a search.
const CHANGES_KEPT: usize = 256;

/// One field and what it covered.
#[derive(Clone, Debug, Default)]
pub struct Field {
    /// The distances of the settled faces within [`KEPT`] of the robot.
    pub dist: FxHashMap<Pose, u16>,
    /// The feet of the faces settled (the part of the lattice searched).
    pub covered: Option<Bounds>,
    /// Whether the search ran out of faces (an absent face is unreachable).
    pub exhausted: bool,
    /// Whether the search stopped at the budget.
    pub cut: bool,
    /// Whether nothing it covered has changed since.
    pub valid: bool,
    /// The step it was made at.
    pub made_at: u64,
    /// The robot's body when it searched.
    pub origin: Cell,
    /// The nearest work of the window (L1), for the faces it has no value at.
    pub aim: Option<Cell>,
    /// Faces the search expanded.
    pub settled: u64,
    /// Whether it was read off a repaired field, not searched.
    pub repaired: bool,
}

impl Field {
    /// The value at `p`; `fixed` is the map's static field toward this
    /// field's kind of work.
    pub fn value(&self, p: Pose, fixed: u16) -> u16 {
        match (self.dist.get(&p), self.aim) {
            (Some(&d), _) => d,
            (None, Some(a)) => {
                let l1 = (p.body() - a).manhattan().min(10_000) as u16;
                let fixed = if fixed == FAR { 0 } else { fixed.min(10_000) };
                AIM_BASE.saturating_add(fixed.saturating_mul(2)).saturating_add(l1).min(FAR - 1)
            }
            (None, None) => FAR,
        }
    }
}

/// The distances of a field's last search, kept to be repaired: over the
/// faces with the failed robots `blocked` then, and the belief's cells
/// changed since (`changes`).
#[derive(Clone, Debug)]
pub struct Kept {
    field: IncrementalBfs<IndexedPose>,
    blocked: Vec<Cell>,
    changes: Vec<Cell>,
    /// The feet's extent of the faces it holds (`None`: it holds none): a
    /// cell changed more than one out of it is read by none of them.
    extent: Option<Bounds>,
}

/// Notes that the belief's cells `changed`: a kept field that has seen too
/// many changes since it was repaired is dropped.
pub fn note_changes(kept: &mut Option<Kept>, changed: &[Cell]) {
    if let Some(k) = kept {
        k.changes.extend_from_slice(changed);
        if k.changes.len() > CHANGES_KEPT {
            *kept = None;
        }
    }
}

/// What a field is made for: the robot's body and the poses it weighs.
pub struct Ask<'a> {
    /// The robot's body.
    pub body: Cell,
    /// The poses weighed: the robot's, its moves' and its neighbours'.
    pub queries: &'a [Pose],
}

/// The field over `g` from `sources`, for `ask`: read off `kept` repaired
/// when it was kept over the same blocked cells and sources and the
/// budget does not cut it, else searched afresh; `kept` holds the
/// distances for the next, if `repair` (else it stays empty).
pub fn make(g: &FaceMoves<'_>, sources: &[Pose], ask: &Ask<'_>, kept: &mut Option<Kept>, repair: bool) -> Field {
    let starts: Vec<IndexedPose> = sources
        .iter()
        .filter(|&&p| g.startable(p))
        .map(|&p| g.l.indexed(p).expect("a startable face is in bounds"))
        .collect();
    if let Some(k) = kept.as_mut().filter(|k| k.blocked == g.blocked && k.field.has_sources(g, &starts)) {
        let made = REPAIRS.with(|cell| {
            let dense = &mut *cell.borrow_mut();
            let mut open = k.field.open(dense, g, g.l.pose_capacity());
            let near = k.extent.map(|b| b.grown(1));
            let changed = k
                .changes
                .drain(..)
                .filter(|&c| near.is_some_and(|b| b.contains(c)))
                .flat_map(Pose::readers)
                .filter_map(|p| g.l.indexed(p));
            open.repair(&starts, changed);
            let made = read_off(&mut open, g, ask);
            k.extent = Bounds::around(open.nodes().iter().map(|e| e.0.pose.foot));
            made
        });
        if let Some(f) = made {
            return Field { repaired: true, ..f };
        }
    }
    let (f, adopted) = search(g, &starts, ask, repair);
    let extent = f.covered;
    *kept = adopted.map(|field| Kept { field, blocked: g.blocked.to_vec(), changes: Vec::new(), extent });
    f
}

/// The field a search from `k`'s sources would make for `ask`, read off
/// its distances (grown as far as it needs), or `None` where the budget
/// would cut that search.
fn read_off(k: &mut Open<'_, IndexedPose, FaceMoves<'_>>, g: &FaceMoves<'_>, ask: &Ask<'_>) -> Option<Field> {
    let queries: Option<Vec<usize>> = ask.queries.iter().map(|&q| g.l.pose_index(q).filter(|_| g.clear(q))).collect();
    // The depth the search would stop at: `None` runs it to its end.
    let horizon = loop {
        let farthest = queries.as_ref().and_then(|q| q.iter().map(|&i| k.get(i)).collect::<Option<Vec<u16>>>());
        if let Some(ds) = farthest {
            break Some(ds.into_iter().max().unwrap_or(0) + MARGIN);
        }
        if k.complete() {
            break None;
        }
        let next = k.radius() + 1;
        if !k.extend(next, BUDGET) {
            return None;
        }
    };
    if let Some(h) = horizon {
        if !k.extend(h, BUDGET) {
            return None;
        }
    }
    let within = |d: u16| horizon.is_none_or(|h| d <= h);
    let mut s = Settling::new(ask.body);
    let (mut nearer, mut at) = (0usize, 0usize);
    for &(n, d) in k.nodes().iter().filter(|e| within(e.1)) {
        s.settled(Pushed::New, n.pose, d);
        if horizon.is_some_and(|h| d == h) {
            at += 1;
        } else {
            nearer += 1;
        }
    }
    if nearer > BUDGET {
        return None;
    }
    if let Some(h) = horizon {
        k.trim(h + TRIM_AFTER);
    }
    Some(s.field(nearer, horizon.is_none() || at <= 1, false))
}

thread_local! {
    /// The repairs' scratch, dense over the faces of the map's bounds, one
    /// per thread as the search's (a robot's kept field is a list, opened
    /// here to be repaired).
    static REPAIRS: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::new());

    /// The search's scratch, dense over the faces of the map's bounds, one
    /// per thread rather than per robot: a dense field per robot is bytes
    /// per face of the bounds (megabytes each on a large structure), and a
    /// hash map per search would cost more than the search.
    static SCRATCH: std::cell::RefCell<Bfs<IndexedPose>> = std::cell::RefCell::new(Bfs::new());
}

/// Marks the faces of `queries` awaited by the search `s` begins; returns
/// how many it awaits, or `usize::MAX` when one can never be settled (out
/// of bounds or blocked: the search then runs to its end).
fn await_queries(s: &mut Bfs<IndexedPose>, g: &FaceMoves<'_>, queries: &[Pose]) -> usize {
    let mut pending = 0usize;
    for &p in queries {
        match g.l.pose_index(p).filter(|_| g.clear(p)) {
            Some(i) => pending += s.mark(i) as usize,
            None => return usize::MAX,
        }
    }
    pending
}

/// What a search gathers as faces settle: the faces kept, the feet's
/// extent, and how many queries are still awaited.
struct Settling {
    body: Cell,
    /// The faces kept, gathered first and put in the map at once, sized
    /// once: inserting them as they settle grew the map several times.
    keep: Vec<(Pose, u16)>,
    lo: [i32; 3],
    hi: [i32; 3],
    pending: usize,
}

impl Settling {
    fn new(body: Cell) -> Self {
        Settling { body, keep: Vec::new(), lo: [i32::MAX; 3], hi: [i32::MIN; 3], pending: 0 }
    }

    /// Notes `p`, just settled at `k` as `found` says; whether it was the
    /// last query left. Inlined: it runs once per face a search reaches.
    #[inline]
    fn settled(&mut self, found: Pushed, p: Pose, k: u16) -> bool {
        for (a, v) in [p.foot.x, p.foot.y, p.foot.z].into_iter().enumerate() {
            self.lo[a] = self.lo[a].min(v);
            self.hi[a] = self.hi[a].max(v);
        }
        if (p.foot - self.body).chebyshev() <= KEPT {
            self.keep.push((p, k));
        }
        found == Pushed::Awaited && {
            self.pending -= 1;
            self.pending == 0
        }
    }

    /// The field of what settled.
    fn field(&self, expanded: usize, exhausted: bool, cut: bool) -> Field {
        let (lo, hi) = (self.lo, self.hi);
        let covered =
            (lo[0] <= hi[0]).then(|| Bounds::new(Cell::new(lo[0], lo[1], lo[2]), Cell::new(hi[0], hi[1], hi[2])));
        Field {
            dist: self.keep.iter().copied().collect(),
            covered,
            exhausted,
            cut,
            valid: true,
            settled: expanded as u64,
            ..Field::default()
        }
    }
}

/// Breadth-first search over `g` from `starts` (see
/// `trellis_compiler::fields::face_bfs_from`, whose moves and validity it
/// follows), until every face of `ask`'s queries is settled and [`MARGIN`]
/// moves past, or [`BUDGET`] faces; it keeps the faces within [`KEPT`] of
/// the body. Also the distances to keep for a repair, unless the budget
/// cut it (then what it settled depends on its queue's order), if `keep`.
fn search(
    g: &FaceMoves<'_>,
    starts: &[IndexedPose],
    ask: &Ask<'_>,
    keep: bool,
) -> (Field, Option<IncrementalBfs<IndexedPose>>) {
    SCRATCH.with(|cell| {
        let search = &mut *cell.borrow_mut();
        search.begin(g.l.pose_capacity());
        let mut s = Settling::new(ask.body);
        s.pending = await_queries(search, g, ask.queries);
        let mut stop_after = FAR;
        for &f in starts {
            let found = search.source(f.index(), f, 0);
            if found.is_new() && s.settled(found, f.pose, 0) {
                stop_after = MARGIN;
            }
        }
        let stop_after = std::cell::Cell::new(stop_after);
        let visit = |_, k| if k >= stop_after.get() { Visit::Stop } else { Visit::Expand };
        let (l, plane, blocked) = (g.l, g.plane, g.blocked);
        let ended = search.run(BUDGET, visit, |f, _, front| {
            for d in f.pose.directions(plane) {
                let Some(to) = step_clear(l, blocked, f, d) else { continue };
                let found = front.push(to.index(), to);
                if found.is_new() && s.settled(found, to.pose, front.depth()) {
                    stop_after.set(front.depth() + MARGIN);
                }
            }
        });
        let field = s.field(ended.expanded, ended.exhausted, ended.cut);
        // Uncut, it reached every face within the depth it stopped at, or
        // (its queue run dry before that depth) every face it could.
        let reached = search.reached();
        let deepest = reached.last().map_or(0, |e| e.1);
        let kept = (keep && !ended.cut).then(|| {
            let stopped = stop_after.get();
            let complete = ended.exhausted && deepest < stopped;
            let radius = if complete { deepest } else { stopped };
            IncrementalBfs::adopt(g, starts, reached, radius, complete)
        });
        (field, kept)
    })
}
