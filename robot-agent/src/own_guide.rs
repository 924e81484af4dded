//! The robot's own guide: distances over its believed lattice toward the
//! work its belief says is next in the order, the same rule the oracle's
//! live guide (`trellis_lattice_server::oracle_guide`) applies to the whole
//! configuration, computed by the robot alone and with bounded work.
//!
//! Each of the two fields (to removal work, to addition work) is a
//! breadth-first search over faces from the faces that act on work next in
//! order within [`SOURCE_REACH`] of the robot. It stops once the poses the
//! policy weighs this step are settled and [`MARGIN`] moves past them, or
//! after [`BUDGET`] faces ([`crate::own_field`] makes it: searched, or
//! repaired from the last one to the same result). A field is kept until
//! the belief changes within the part of the lattice it covered, or the
//! robot walks past what it settled; so a robot away from the work that
//! changes recomputes nothing.
//! Where a field has no value and the belief still has such work somewhere,
//! the robot aims at it: [`AIM_BASE`], plus twice the map's static field
//! toward work of that kind, plus the L1 distance to the nearest such work.
//! That is a direction still, and always worse than a value the search
//! found. Each half alone has places where robots stall: by the L1
//! distance, a carrier behind a large structure stands on the face nearest
//! the cells left to fill (every way around leads away in L1 first); by the
//! static field, which leads to where work was at the start, carriers among
//! the cells already filled have no direction to the last ones. Doubled,
//! the static field's descent outweighs the L1 distance's rise on the way
//! around, and where it is flat the L1 distance leads on.

use crate::belief::Belief;
use crate::foothold::Scene;
use crate::own_field::{self, note_changes, Ask, Field, Kept};
#[cfg(doc)]
use crate::own_field::{AIM_BASE, BUDGET, KEPT, MARGIN};
use crate::worklist::WorkList;
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use trellis_compiler::in_order::{kept_work, next_in_order};
use trellis_compiler::GradientMap;
use trellis_core::exposure::blocks_work;
use trellis_core::front::Front;
use trellis_core::moves::FaceMoves;
use trellis_core::{Cell, Dir, Pose, Robot};
use trellis_wire::gossip::Stranded;
use trellis_wire::view::{Guidance, View};

/// How far (L∞ from the robot's body) work is for a search to start from it.
pub const SOURCE_REACH: i32 = 24;

/// The most pieces of work a search starts from: the nearest (L1) ones.
/// The search stops at the robot, so work farther than the nearest few
/// rarely changes a value it finds, and every source costs the faces
/// around it.
pub const SOURCES: usize = 8;

/// Steps a field is kept after the belief changed where it searched: what
/// changed near the robot its view shows it at once, and the rest moves
/// the field by little in a few steps, while searching again each time was
/// most of a robot's work per step.
pub const REFRESH: u64 = 4;

/// Steps before a search cut short by the budget is tried again.
pub const CUT_KEEP: u64 = 16;

/// How far (L∞) the robot walks from where it last searched before it
/// searches again, whatever the search found: the poses it weighs stay
/// within [`KEPT`] of where it searched until then.
const RESEARCH_AFTER: i32 = 3;

// The guide's rule of when a field still answers, beside the rule's
// other steps and bounds.
impl Field {
    fn answers(&self, queries: &[Pose], body: Cell, t: u64) -> bool {
        if self.cut {
            // The budget ran out before the robot's poses: they read the
            // aim, which needs no search, until another try.
            return t < self.made_at + CUT_KEEP;
        }
        let near = (self.origin - body).chebyshev() < RESEARCH_AFTER;
        // What it kept covers the robot's poses only while the robot is near
        // where it searched (see [`KEPT`]).
        let fresh = self.valid || t < self.made_at + REFRESH;
        fresh && near && (self.exhausted || queries.iter().all(|q| self.dist.contains_key(q)))
    }
}

/// The work spent on fields.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SearchWork {
    /// Fields made.
    pub searches: u64,
    /// Those read off a repaired field rather than searched afresh.
    pub repaired: u64,
    /// The faces their searches expanded (a repaired field counts those a
    /// search would have).
    pub faces: u64,
}

impl SearchWork {
    /// Adds `o`'s counts.
    pub fn add(&mut self, o: SearchWork) {
        self.searches += o.searches;
        self.repaired += o.repaired;
        self.faces += o.faces;
    }
}

/// A robot's two fields and the work spent on them.
#[derive(Clone, Debug, Default)]
pub struct OwnGuide {
    /// 0: to addition work; 1: to removal work.
    fields: [Field; 2],
    /// The distances each was last made from, to be repaired.
    kept: [Option<Kept>; 2],
    /// The work spent on its fields.
    pub work: SearchWork,
    /// Whether its fields are repaired where they can be, rather than
    /// searched afresh (the same fields either way).
    pub repair: bool,
    /// Work the robot's own searches found out of its reach, by when it
    /// found so: left out of its searches and its aim for [`SHUNNED_FOR`]
    /// steps (see [`shun`]).
    shunned: Vec<(Cell, u64)>,
}

/// Steps work found out of reach is left out of a robot's searches.
pub const SHUNNED_FOR: u64 = 500;

/// The most pieces of work a robot keeps as out of its reach.
const SHUNNED_MAX: usize = 64;

/// Notes `targets` as out of reach at step `t`: a search from them ran out
/// of faces before it came to the robot. Work the robot believes still to
/// do but that is done, deep in the structure where no robot sees it and
/// news of it went astray, is such work: in the believed lattice its faces
/// form a pocket no real face leads into. Aimed at, it holds carriers over
/// it for good; shunned, the robot goes for other work.
fn shun(shunned: &mut Vec<(Cell, u64)>, targets: &[Cell], t: u64) {
    shunned.retain(|s| s.1 + SHUNNED_FOR > t && !targets.contains(&s.0));
    shunned.extend(targets.iter().map(|&c| (c, t)));
    let over = shunned.len().saturating_sub(SHUNNED_MAX);
    shunned.drain(..over);
}

impl OwnGuide {
    /// The robot's guidance for this step from its belief (which the view
    /// has already corrected, see [`Belief::sense`]).
    pub fn guidance(&mut self, belief: &mut Belief, view: &View, map: &GradientMap, work: &WorkList) -> Guidance {
        let (changes, rebuilt) = belief.take_changes();
        for k in &mut self.kept {
            note_changes(k, &changes);
        }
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
        queries.extend(me.all_moves(l, map.plane).map(|m| m.to));
        queries.extend(view.robots.iter().filter(|o| !o.failed).map(|o| o.pose));
        let body = me.body();
        for removal in [true, false] {
            if !self.fields[removal as usize].answers(&queries, body, view.t) {
                let t = view.t;
                self.shunned.retain(|s| s.1 + SHUNNED_FOR > t);
                let kept = &mut self.kept[removal as usize];
                let at = (body, view.radius);
                let repair = (kept, self.repair);
                let (mut f, targets) = search(belief, map, work, front, removal, at, &queries, &self.shunned, repair);
                // A pocket: the search had faces to start from and ran out
                // of faces without coming to the robot (with none to start
                // from, the work is only not ready yet). Failed robots wall
                // off ways until they are cleared, so with any known the
                // work is not shunned: it may be reachable once they are,
                // and shunned it could be left undone for good.
                let walled = belief.failed().iter().any(|k| k.state != trellis_wire::gossip::Stranded::Cleared);
                if f.exhausted && f.covered.is_some() && !walled && !f.dist.contains_key(&me) {
                    shun(&mut self.shunned, &targets, t);
                }
                f.made_at = t;
                self.work.add(SearchWork { searches: 1, repaired: f.repaired as u64, faces: f.settled });
                self.fields[removal as usize] = f;
            }
        }
        let guide = queries
            .iter()
            .map(|&p| (p, self.fields[1].value(p, map.to_disassembly(p)), self.fields[0].value(p, map.to_assembly(p))))
            .collect();
        Guidance { front, guide }
    }
}

/// The search of one field from the work near `body` but the `shunned`
/// (`at`: the robot's body and view radius), with the distances kept for
/// a repair and whether to repair (`repair`, see [`own_field::make`]);
/// also returns the work it started from.
#[allow(clippy::too_many_arguments)]
fn search(
    belief: &Belief,
    map: &GradientMap,
    work: &WorkList,
    front: Front,
    removal: bool,
    at: (Cell, i32),
    queries: &[Pose],
    shunned: &[(Cell, u64)],
    repair: (&mut Option<Kept>, bool),
) -> (Field, Vec<Cell>) {
    let (body, radius) = at;
    let l = belief.lattice();
    let near = |c: Cell| (c - body).chebyshev() <= SOURCE_REACH;
    let filled = |c: Cell| Some(l.contains(c));
    // The window's work by distance; the nearest [`SOURCES`] that are next
    // in order within the reach start the search, and the nearest next in
    // order anywhere is aimed at.
    // A heap, not a sort: a search looks at a few of the window's items,
    // and the window holds one per robot (thousands in a large swarm).
    let mut by_distance: BinaryHeap<Reverse<(i32, Cell)>> = belief
        .window_items(work, removal)
        .filter(|c| !shunned.iter().any(|s| s.0 == *c))
        .map(|c| Reverse(((c - body).manhattan(), c)))
        .collect();
    let live_failed = belief.failed().iter().filter(|f| f.state != Stranded::Cleared);
    let kept = kept_work(map, &filled, live_failed.clone().map(|f| f.pose));
    let mut next = std::iter::from_fn(|| by_distance.pop().map(|r| r.0))
        .filter(|&(_, c)| next_in_order(map, front, &filled, &kept, c, removal));
    let aim = next.next();
    let targets: Vec<Cell> =
        aim.into_iter().chain(next).take_while(|&(_, c)| near(c)).take(SOURCES).map(|(_, c)| c).collect();
    let mut sources: Vec<Pose> = targets
        .iter()
        .flat_map(|&c| Pose::acting_on(c, map.plane).map(|(_, p)| p).filter(move |p| !l.contains(c.step(p.normal))))
        .collect();
    let mut obstacles: Vec<Cell> = live_failed.clone().map(|f| f.pose.body()).collect();
    obstacles.sort_unstable();
    let scaffolds = if removal { Vec::new() } else { scaffold_cells(belief, map, front, &near) };
    if !scaffolds.is_empty() {
        // A failed robot out of reach keeps work that waits for it: the
        // carriers make for where a scaffold would reach it first, from a
        // pose that sees the failed robot (so that one believed there but
        // cleared long ago is found gone, not waited for).
        let sees = move |p: &Pose, failed: Cell| (p.body() - failed).chebyshev() <= radius;
        sources = scaffolds
            .iter()
            .flat_map(|&(c, failed)| {
                Pose::acting_on(c, map.plane)
                    .map(|(_, p)| p)
                    .filter(move |p| !l.contains(c.step(p.normal)) && sees(p, failed))
            })
            .collect();
    }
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
    let g = FaceMoves { l, plane: map.plane, blocked: &obstacles };
    let ask = Ask { body, queries };
    let mut f = own_field::make(&g, &sources, &ask, repair.0, repair.1);
    f.origin = body;
    f.aim = aim.map(|a| a.1);
    (f, targets)
}

/// The cells where a scaffold would reach a failed robot near the robot
/// (`near`) that the belief has out of reach and that must be dealt with
/// (`crate::foothold::Scene::scaffolds_for`, over the believed lattice),
/// each with that robot's body.
fn scaffold_cells(belief: &Belief, map: &GradientMap, front: Front, near: &dyn Fn(Cell) -> bool) -> Vec<(Cell, Cell)> {
    let stranded: Vec<Robot> = belief
        .failed()
        .iter()
        .filter(|f| f.state != Stranded::Cleared && near(f.pose.body()))
        .map(|f| Robot { id: f.id, pose: f.pose, carrying: f.state == Stranded::Holding, failed: true })
        .collect();
    if stranded.is_empty() {
        return Vec::new();
    }
    let scene = Scene { map, l: belief.lattice(), seen: map.bounds, robots: &stranded, front };
    let mut cells: Vec<(Cell, Cell)> =
        scene.stranded().flat_map(|o| scene.scaffolds_for(o).into_iter().map(move |c| (c, o.body()))).collect();
    cells.sort_unstable();
    cells.dedup();
    cells
}
