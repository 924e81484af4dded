//! The robot's own guide: distances over its believed lattice toward the
//! work its belief says is next in the order, the same rule the oracle's
//! live guide (`trellis_compiler::guide`) applies to the whole
//! configuration, computed by the robot alone and with bounded work.
//!
//! Each of the two fields (to removal work, to addition work) is a
//! breadth-first search over faces from the faces that act on work next in
//! order within [`SOURCE_REACH`] of the robot. It stops once the poses the
//! policy weighs this step are settled and [`MARGIN`] moves past them, or
//! after [`BUDGET`] faces. A field is kept until the belief changes within
//! the part of the lattice it covered, or the robot walks past what it
//! settled; so a robot away from the work that changes recomputes nothing.
//! Where a field has no value, the robot aims at the nearest work of the
//! window by distance ([`AIM_BASE`] plus the L1 distance): a direction
//! still, and always worse than a value the search found.

use crate::belief::Belief;
use crate::gossip::Stranded;
use crate::view::{Guidance, View};
use crate::worklist::WorkList;
use rustc_hash::{FxHashMap, FxHashSet};
use std::collections::VecDeque;
use trellis_compiler::fields::FAR;
use trellis_compiler::front::{next_in_order, Front};
use trellis_compiler::GradientMap;
use trellis_core::exposure::blocks_work;
use trellis_core::{Bounds, Cell, Dir, Lattice, Pose};

/// The most faces one search expands.
pub const BUDGET: usize = 16_384;

/// How far (L∞ from the robot's body) work is for a search to start from it.
pub const SOURCE_REACH: i32 = 24;

/// Moves settled past the farthest pose weighed, so that the next step's
/// poses are mostly settled already.
pub const MARGIN: u16 = 3;

/// The value of a pose a search did not settle, less its L1 distance to
/// the aimed-at work: above any value a search within [`BUDGET`] finds.
pub const AIM_BASE: u16 = 500;

/// How far (L∞) the robot walks from where it last searched before a
/// search cut short by the budget is made again.
const RESEARCH_AFTER: i32 = 4;

/// One field and what it covered.
#[derive(Clone, Debug, Default)]
struct Field {
    dist: FxHashMap<Pose, u16>,
    /// The feet of the faces settled (the part of the lattice searched).
    covered: Option<Bounds>,
    /// Whether the search ran out of faces (an absent face is unreachable).
    exhausted: bool,
    /// Whether the search stopped at the budget.
    cut: bool,
    /// Whether nothing it covered has changed since.
    valid: bool,
    /// The robot's body when it searched.
    origin: Cell,
    /// The nearest work of the window (L1), for the faces it has no value at.
    aim: Option<Cell>,
}

impl Field {
    fn value(&self, p: Pose) -> u16 {
        match (self.dist.get(&p), self.aim) {
            (Some(&d), _) => d,
            (None, Some(a)) => AIM_BASE.saturating_add((p.body() - a).manhattan().min(10_000) as u16).min(FAR - 1),
            (None, None) => FAR,
        }
    }

    fn answers(&self, queries: &[Pose], body: Cell) -> bool {
        let d = self.origin - body;
        let near = d.x.abs().max(d.y.abs()).max(d.z.abs()) < RESEARCH_AFTER;
        self.valid && (self.exhausted || (self.cut && near) || queries.iter().all(|q| self.dist.contains_key(q)))
    }
}

/// A robot's two fields and the work spent on them.
#[derive(Clone, Debug, Default)]
pub struct OwnGuide {
    /// 0: to addition work; 1: to removal work.
    fields: [Field; 2],
    /// Searches made.
    pub searches: u64,
    /// Faces expanded by them.
    pub expanded: u64,
}

impl OwnGuide {
    /// The robot's guidance for this step from its belief (which the view
    /// has already corrected, see [`Belief::sense`]).
    pub fn guidance(&mut self, belief: &mut Belief, view: &View, map: &GradientMap, work: &WorkList) -> Guidance {
        let (changes, rebuilt) = belief.take_changes();
        for f in &mut self.fields {
            // A search that covered nothing, or all it could reach, may
            // reach work anywhere once anything changes.
            let touched = |c: &Cell| f.exhausted || f.covered.is_none_or(|b| b.grown(3).contains(*c));
            if rebuilt || changes.iter().any(touched) {
                f.valid = false;
            }
        }
        let front = belief.front(work);
        let me = view.me.pose;
        let l = belief.lattice();
        let mut queries: Vec<Pose> = vec![me];
        for d in me.normal.tangents() {
            if map.plane.is_none_or(|pl| pl.contains(d)) {
                queries.push(me.moved(d, l).0);
            }
        }
        queries.extend(view.robots.iter().filter(|o| !o.failed).map(|o| o.pose));
        let body = me.body();
        for removal in [true, false] {
            if !self.fields[removal as usize].answers(&queries, body) {
                let f = search(belief, map, work, front, removal, body, &queries);
                self.searches += 1;
                self.expanded += f.dist.len() as u64;
                self.fields[removal as usize] = f;
            }
        }
        let guide = queries.iter().map(|&p| (p, self.fields[1].value(p), self.fields[0].value(p))).collect();
        Guidance { front, guide }
    }
}

/// The search of one field from the work near `body`.
fn search(
    belief: &Belief,
    map: &GradientMap,
    work: &WorkList,
    front: Front,
    removal: bool,
    body: Cell,
    queries: &[Pose],
) -> Field {
    let l = belief.lattice();
    let near = |c: Cell| {
        let d = c - body;
        d.x.abs().max(d.y.abs()).max(d.z.abs()) <= SOURCE_REACH
    };
    let filled = |c: Cell| Some(l.contains(c));
    let mut aim: Option<(i32, Cell)> = None;
    let mut targets: Vec<Cell> = Vec::new();
    // The work beyond the reach is only aimed at: the nearest that is
    // next in order, looked for among the nearest first.
    let mut beyond: Vec<(i32, Cell)> = Vec::new();
    for c in belief.window_items(work, removal) {
        if !near(c) {
            beyond.push(((c - body).manhattan(), c));
        } else if next_in_order(map, front, &filled, c, removal) {
            let d = (c - body).manhattan();
            if aim.is_none_or(|a| (d, c) < a) {
                aim = Some((d, c));
            }
            targets.push(c);
        }
    }
    if aim.is_none() {
        beyond.sort_unstable();
        aim = beyond.into_iter().find(|&(_, c)| next_in_order(map, front, &filled, c, removal));
    }
    let mut sources: Vec<Pose> = targets
        .iter()
        .flat_map(|&c| Pose::acting_on(c, map.plane).map(|(_, p)| p).filter(move |p| !l.contains(c.step(p.normal))))
        .collect();
    let live_failed = belief.failed().iter().filter(|f| f.state != Stranded::Cleared);
    let mut obstacles: Vec<Cell> = live_failed.clone().map(|f| f.pose.body()).collect();
    obstacles.sort_unstable();
    if removal {
        // Failed robots holding a voxel, or in the way of work, are work for
        // the empty robots: the faces beside them (the oracle's rule).
        let stranded = live_failed
            .filter(|f| near(f.pose.body()))
            .filter(|f| f.state == Stranded::Holding || blocks_work(map, |c| l.contains(c), f.pose));
        sources.extend(stranded.flat_map(|f| {
            f.pose
                .body()
                .neighbours()
                .flat_map(|b| Dir::ALL.into_iter().map(move |n| Pose::new(b.step(n.opposite()), n)))
        }));
    }
    let mut f = bfs(l, map.plane, &sources, &obstacles, queries);
    f.origin = body;
    f.aim = aim.map(|a| a.1);
    f
}

/// Breadth-first search over the faces of `l` from `sources` (see
/// `trellis_compiler::fields::face_bfs_from`, whose moves and validity it
/// follows), until every face of `queries` is settled and [`MARGIN`] moves
/// past, or [`BUDGET`] faces.
fn bfs(
    l: &Lattice,
    plane: Option<trellis_core::Plane>,
    sources: &[Pose],
    obstacles: &[Cell],
    queries: &[Pose],
) -> Field {
    let bounds = *l.bounds();
    let clear = |p: Pose| obstacles.binary_search(&p.body()).is_err() && bounds.contains(p.body());
    let valid = |p: Pose| p.is_valid_in(l) && plane.is_none_or(|pl| pl.contains(p.normal)) && clear(p);
    let mut f = Field { valid: true, ..Field::default() };
    let mut q = VecDeque::new();
    let mut pending: FxHashSet<Pose> = queries.iter().copied().collect();
    let mut stop_after = FAR;
    let mut settle = |f: &mut Field, p: Pose, k: u16| -> bool {
        f.dist.insert(p, k);
        f.covered = Some(f.covered.map_or(Bounds::new(p.foot, p.foot), |b| b.union(&Bounds::new(p.foot, p.foot))));
        pending.remove(&p) && pending.is_empty()
    };
    for &p in sources {
        if valid(p) && !f.dist.contains_key(&p) {
            q.push_back(p);
            if settle(&mut f, p, 0) {
                stop_after = MARGIN;
            }
        }
    }
    let mut expanded = 0;
    while let Some(p) = q.pop_front() {
        let k = f.dist[&p];
        if k >= stop_after {
            break;
        }
        expanded += 1;
        if expanded > BUDGET {
            f.cut = true;
            break;
        }
        for d in p.normal.tangents() {
            if plane.is_some_and(|pl| !pl.contains(d)) {
                continue;
            }
            let np = p.moved(d, l).0;
            if clear(np) && !f.dist.contains_key(&np) {
                q.push_back(np);
                if settle(&mut f, np, k.saturating_add(1)) {
                    stop_after = k.saturating_add(1 + MARGIN);
                }
            }
        }
    }
    f.exhausted = q.is_empty() && !f.cut;
    f
}
