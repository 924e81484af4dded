//! The local policy: propose (round 1), resolve (round 2), observe.
//!
//! Robots act as charges: an empty robot descends its guide toward
//! the voxels still to remove in the order's window (its [`Guidance`]: the
//! window's front and the guide's values at the faces the robot can reach,
//! from its own belief, see `crate::own_guide`), a carrying one the
//! guide toward the cells still to fill, with the intersection's potential
//! Φ breaking ties the way the study's field lines run. A removal (filling)
//! that could leave some other work undoable is not proposed
//! (`crate::safety`: with the dry run's ways, a voxel that is
//! the foot of the way of work still to do, or a cell on such a way, is
//! left as it is), and two close ones of the same kind are not made in one
//! step (right-of-pass). Work is taken by the nearest robot next to it; a
//! robot with no untaken work in view keeps away from taken work. An empty
//! robot with nothing left to remove parks away from the cells still to
//! fill, and steps aside for carriers. Near its front a
//! robot removes (or fills) only a voxel (cell) that is next in the order
//! where it is: none lower-ranked is still to go within
//! `trellis_compiler::in_order::ORDER_REACH` of it (the guide leads to those
//! only), so the compiler's order holds locally and robots far apart work
//! at once. A robot keeps its body out of the lifting cells of such work
//! when another robot is next to it. A robot beside its goal that only
//! live robots keep from acting (standing on the voxel, or in the cell or
//! its lifting cell) waits by it for a while, and a robot on a voxel is
//! never the one that takes it. A robot that keeps another from the work
//! that one stands ready to do walks the shortest way out of it, and no
//! robot walks into such a pose ([`escape`]).
//! Without a direction from the field it picks at random; its memory of
//! visited faces keeps it from circling; when it has made no progress for a
//! while it flips its charge for a few steps to get out of local deadlocks.
//! A carrying robot that meets an empty one nearer the cells to fill (by
//! the live guide) hands its voxel over (the bucket brigade). A failed
//! robot in view is work: an empty neighbour takes its voxel, then one
//! clears it off the structure (`trellis_core::exposure::blocks_work` says which failed robots
//! an empty robot heads for; a harmless one is cleared only by a robot
//! that happens to be beside it). Where no robot could stand beside it, a
//! carrier puts up a scaffold that gives it a foothold, taken away after
//! (`crate::foothold`). Conflicts
//! among neighbours are resolved by right-of-pass: the lower id keeps its
//! proposal.

use crate::escape;
use crate::foothold;
use crate::memory::{Memory, STUCK_AFTER, VISITED};
use crate::safety;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use trellis_compiler::fields::FAR;
use trellis_compiler::in_order::{self, next_in_order};
use trellis_compiler::map::NO_RANK;
use trellis_compiler::GradientMap;
use trellis_core::exposure::blocks_work;
use trellis_core::{Action, Cell, Dir, Lattice, Pose, Robot, RobotId};
use trellis_wire::view::{Guidance, View};

/// The ranking keys of handoffs (less the partner's id) and of attaches and
/// detaches (plus the rank): below every move's value, whatever the number
/// of robots and ranks (a key that a rank could reach would rank a detach
/// below moving past that rank, and robots next to removable voxels of a
/// large structure would walk on).
const HANDOFF: i64 = -(1 << 42);
const ACT: i64 = -(1 << 40);

/// The ranking keys of clearing a failed neighbour (less its id). One that
/// blocks work ([`blocks_work`]) goes before acting on work: the work it
/// blocks cannot be done at all until it has gone, and a robot beside it
/// is the one that can push it off. A harmless one goes after acting on
/// work and before every move: a failed robot is an obstacle for good, and
/// the order's later stages may need the faces it holds, which no robot can
/// tell from its view now; clearing costs one step of a robot that happens
/// to be beside it, at most once per failure, and no robot walks to a
/// harmless one to clear it.
const CLEAR_BLOCKING: i64 = -(1 << 41);
const CLEAR_HARMLESS: i64 = -(1 << 39);

/// What acting out of order adds to [`ACT`] (lifting a voxel for a scaffold,
/// [`foothold::Scene::may_borrow`], or putting one down to free the hands,
/// [`foothold::Scene::needs_unloading`]): after every piece of work next in
/// order, which serves as well, and before clearing a harmless robot.
const BORROW: i64 = 1 << 38;

/// What standing in the way of work next in order costs a pose: as much as
/// two moves farther along the guide. Much more, and two robots in a plane
/// can keep giving way to each other for good; much less, and robots stand
/// in the way of work instead of stepping off it.
const BLOCKING: i64 = 8;

/// How many moves from the fill work a parked robot is far enough away.
/// Without a bound, every parked robot makes for the one region farthest
/// from the work and packs it, and a carrier handed a voxel there cannot
/// get out.
const PARKED_AWAY: u16 = 12;

/// What a pose with its body within two cells of a carrier's costs a parked
/// robot: more than the distance from the fill work is worth, so that
/// parked robots step aside for carriers.
const YIELD_TO_CARRIER: i64 = 4 * PARKED_AWAY as i64 + 8;

/// What each move still needed to get out of the way costs a robot in the
/// way ([`escape`]): more than any other term of a pose's value.
const ESCAPE: i64 = 20_000;

/// The moves counted for a pose from which no way out is in view.
const ESCAPE_UNKNOWN: i64 = 10;

/// What a pose out of every other robot's reach ([`foothold::out_of_reach`]) costs a
/// robot that carries a voxel or stands on one still to remove (unless it
/// is where its own work is done): one move. A failure there could never
/// be mended: no live robot could take the voxel or clear the robot (both
/// need the bodies adjacent), so the voxel it holds, or the one it stands
/// on, would stay for good. In a planar (2-DOF) run only a tie-breaker
/// among ways of equal length: there many edge poses are out of reach, and
/// a larger cost kept carriers off the only ways along the edges. In three
/// dimensions a way over a face is nearly always at hand, so it costs four
/// moves ([`OUT_OF_REACH_3D`]): a carrier that fails in such a pose leaves
/// its voxel where no robot can take it, for good.
const OUT_OF_REACH: i64 = 4;

/// [`OUT_OF_REACH`] where robots move in three dimensions.
const OUT_OF_REACH_3D: i64 = 16;

/// A robot's round-1 proposal: its actions, best first (the last is `Wait`).
#[derive(Clone, PartialEq, Eq, Debug, serde::Serialize, serde::Deserialize)]
pub struct Proposal {
    /// Ranked actions.
    pub ranked: Vec<Action>,
}

impl Proposal {
    /// The first choice.
    pub fn first(&self) -> Action {
        self.ranked.first().copied().unwrap_or(Action::Wait)
    }
}

/// The map's static field toward the work of one kind (the robot's own
/// yardstick of progress, see [`observe`]).
fn field(map: &GradientMap, p: Pose, carrying: bool) -> u16 {
    if carrying {
        map.to_assembly(p)
    } else {
        map.to_disassembly(p)
    }
}

/// The work in view next in the order ([`next_in_order`]): the
/// voxel still to remove and the cell still to fill with the lowest rank
/// (the nearest to `from` on a tie) that no other robot has taken (see
/// [`taken_by_another`]), and every such voxel and cell.
struct LocalFronts {
    remove: Option<Cell>,
    add: Option<Cell>,
    next: Vec<Cell>,
}

/// How far (L1) from its foot a robot has taken work: next to it, where it
/// can act on it (from the right face) or reach a face that can in a move.
/// (A robot standing on the voxel, which cannot act on it, taking it kept
/// others waiting behind it.)
const TAKING: i32 = 1;

/// How far (L1) from work another robot has taken a robot without work of
/// its own keeps: past the cells where the robots that must step off it
/// step to (two cells away), so that it does not pack them in.
const KEEP_OFF: i32 = 3;

/// What a pose near work another robot has taken costs a robot that has no
/// work of its own in view, per cell nearer than [`KEEP_OFF`] + 1: five
/// moves, so that it keeps stepping away. Without it, every empty robot
/// descends the guide to the last voxels still to remove, and those around
/// the last one stand on it and in its lifting cell, boxed in; with one
/// flat cost, those standing on it have no reason to step off.
const CROWDING: i64 = 20;

/// Whether work `c` (for a robot carrying or not as `me` is) is taken by
/// another robot of the same kind in view: one [`TAKING`] from it and
/// nearer than `me` (the lower id on a tie). Distances are the robots'
/// own, so the nearest robot of those in view is the same for all of them
/// and never gives way.
fn taken_by_another(view: &View, c: Cell) -> bool {
    let me = view.me;
    // A robot standing on the voxel cannot lift it (docs/model.md rule 6): it is
    // farther from the work than any robot beside it. Counted as nearest,
    // a robot on a voxel keeps it as its goal and stays on it, while the
    // one beside, which could lift it, waits.
    let mine = if me.pose.foot == c { (i32::MAX, me.id) } else { ((me.pose.foot - c).manhattan(), me.id) };
    view.robots.iter().any(|o| {
        let theirs = ((o.pose.foot - c).manhattan(), o.id);
        !o.failed && o.carrying == me.carrying && theirs.0 == TAKING && theirs < mine
    })
}

fn local_fronts(view: &View, front: trellis_wire::Front, l: &Lattice, map: &GradientMap, from: Cell) -> LocalFronts {
    let seen = view.window();
    let filled = |x: Cell| seen.contains(x).then(|| l.contains(x));
    let kept = foothold::Scene { map, l, seen, robots: &view.robots, front }.kept_work();
    let next_in_order = |c: Cell, removal: bool| next_in_order(map, front, &filled, &kept, c, removal);
    let mut r = (NO_RANK, None, i32::MAX);
    let mut a = (NO_RANK, None, i32::MAX);
    let mut next = Vec::new();
    for c in seen.cells() {
        let dist = (c - from).manhattan();
        if l.contains(c) {
            if let Some(k) = in_order::removal_rank(map, c).filter(|_| next_in_order(c, true)) {
                next.push(c);
                if (k, dist) < (r.0, r.2) && (view.me.carrying || !taken_by_another(view, c)) {
                    r = (k, Some(c), dist);
                }
            }
        } else if map.is_assembly(c) && next_in_order(c, false) {
            next.push(c);
            let k = map.add_rank(c);
            if (k, dist) < (a.0, a.2) && (!view.me.carrying || !taken_by_another(view, c)) {
                a = (k, Some(c), dist);
            }
        }
    }
    LocalFronts { remove: r.1, add: a.1, next }
}

/// What a robot reads off its view and guidance in one step: what every
/// stage of [`propose`] weighs.
struct Reading<'a> {
    view: &'a View,
    guidance: &'a Guidance,
    map: &'a GradientMap,
    /// The view's voxels.
    l: Lattice,
    /// The work in view next in order.
    fronts: LocalFronts,
    /// The work the robot heads for, if it sees any.
    goal: Option<Cell>,
    /// With nothing left to remove that the guide knows of, an empty robot
    /// only gets in the carriers' way: it parks, away from the cells still
    /// to fill.
    parking: bool,
    /// For a carrier: the cell where its voxel would give a failed robot
    /// out of reach a foothold ([`foothold::Scene::scaffold_goal`]).
    scaffold: Option<Cell>,
    /// For an empty robot: no carrier in view can make the scaffold a
    /// failed robot out of reach needs, so it lifts a voxel for it
    /// ([`foothold::Scene::needs_borrowing`]).
    borrowing: bool,
    /// For a carrier: it puts its voxel down out of order to free its hands
    /// ([`foothold::Scene::needs_unloading`]).
    unloading: bool,
    /// The goal is a failed robot's body: a robot deals with it from a
    /// body next to it.
    to_body: bool,
}

impl<'a> Reading<'a> {
    fn new(view: &'a View, guidance: &'a Guidance, map: &'a GradientMap) -> Self {
        let me = view.me;
        let l = view.lattice();
        let fronts = local_fronts(view, guidance.front, &l, map, me.pose.foot);
        // A failed robot's voxel is already detached: an empty robot that sees
        // one heads for it before anything else (it takes it when adjacent),
        // and then for a failed robot that blocks work (it clears it when
        // adjacent).
        let stranded_voxel = view.robots.iter().filter(|o| o.failed && o.carrying).map(|o| o.body()).next();
        let blocker = || {
            view.robots
                .iter()
                .filter(|o| o.failed && blocks_work(map, |c| l.contains(c), o.pose))
                .map(|o| o.body())
                .next()
        };
        let seen = view.window();
        let scene = foothold::Scene { map, l: &l, seen, robots: &view.robots, front: guidance.front };
        let allowed = |c: Cell| !safety::seals(map, guidance.front, &l, seen, c);
        let (scaffold, borrowing, unloading) = if me.carrying {
            (scene.scaffold_goal(me.pose.foot, &allowed), false, scene.needs_unloading())
        } else {
            (None, scene.needs_borrowing(&allowed), false)
        };
        let failed_goal = if me.carrying { None } else { stranded_voxel.or_else(blocker) };
        let goal = if me.carrying { scaffold.or(fronts.add) } else { failed_goal.or(fronts.remove) };
        let mut r = Reading {
            view,
            guidance,
            map,
            l,
            fronts,
            goal,
            parking: false,
            scaffold,
            borrowing,
            unloading,
            to_body: failed_goal.is_some(),
        };
        r.parking = !me.carrying && goal.is_none() && r.live(me.pose) == FAR;
        r
    }

    /// What the robot knows around it, for the footholds beside failed robots.
    fn scene(&self) -> foothold::Scene<'_> {
        foothold::Scene {
            map: self.map,
            l: &self.l,
            seen: self.view.window(),
            robots: &self.view.robots,
            front: self.guidance.front,
        }
    }

    /// The guide at `p` toward the robot's own kind of work.
    fn live(&self, p: Pose) -> u16 {
        let (d, a) = self.guidance.at(p);
        if self.view.me.carrying {
            a
        } else {
            d
        }
    }

    /// Which of two poses is nearer the cells to fill: by the guide where
    /// it knows both, else by the map's static field. (By the static field
    /// alone, two robots beside the last cell can both read 0, and the
    /// empty one, standing where the cell is filled from, never takes the
    /// voxel from the carrier below it.)
    fn nearer_fill(&self, a: Pose, b: Pose) -> bool {
        match (self.guidance.at(a).1, self.guidance.at(b).1) {
            (x, y) if x != FAR && y != FAR => x < y,
            _ => self.map.to_assembly(a) < self.map.to_assembly(b),
        }
    }

    fn occupied(&self, c: Cell) -> bool {
        self.view.robots.iter().any(|r| r.body() == c)
    }
}

/// Handoffs and clearing, with their ranking keys: a give to an empty
/// neighbour nearer the assembly front or a take from a carrying neighbour
/// farther from it (or failed), the lowest-id partner only, so that both
/// sides of a pair pick each other; and for an empty robot, pushing off a
/// failed neighbour with empty hands: one that blocks work first, then the
/// lowest id (see [`CLEAR_BLOCKING`]).
fn exchanges(r: &Reading) -> Vec<(i64, Action)> {
    let me = r.view.me;
    let mut ranked: Vec<(i64, Action)> = Vec::new();
    for o in r.view.robots.iter().filter(|o| o.body().is_adjacent(me.body())) {
        // A carrier making for a scaffold keeps its voxel for it.
        if me.carrying && r.scaffold.is_none() && !o.carrying && !o.failed && r.nearer_fill(o.pose, me.pose) {
            ranked.push((HANDOFF - o.id as i64, Action::Give(o.id)));
        }
        if !me.carrying && o.carrying && (o.failed || r.nearer_fill(me.pose, o.pose)) {
            ranked.push((HANDOFF - o.id as i64, Action::Take(o.id)));
        }
    }
    ranked.sort_by_key(|(k, _)| std::cmp::Reverse(*k));
    ranked.truncate(1);
    if !me.carrying {
        let clear = r
            .view
            .robots
            .iter()
            .filter(|o| o.failed && !o.carrying && o.body().is_adjacent(me.body()))
            .map(|o| {
                let key = if blocks_work(r.map, |c| r.l.contains(c), o.pose) { CLEAR_BLOCKING } else { CLEAR_HARMLESS };
                (key + o.id as i64, Action::Clear(o.id))
            })
            .min_by_key(|(k, _)| *k);
        ranked.extend(clear);
    }
    ranked
}

/// Detaches and attaches of work next in order from where the robot
/// stands, ranked by the work's rank, that no robot is in the way of; and
/// whether live robots alone keep it from acting on its goal from here
/// (held up).
fn work_here(r: &Reading, mem: &Memory) -> (Vec<(i64, Action)>, bool) {
    let (me, map, l) = (r.view.me, r.map, &r.l);
    let (foot, n) = (me.pose.foot, me.pose.normal);
    let (front, seen) = (r.guidance.front, r.view.window());
    let mut ranked = Vec::new();
    let mut held_up = false;
    for d in me.pose.directions(map.plane) {
        let c = foot.step(d);
        let lift = c.step(n);
        if l.contains(lift) || mem.avoids(c, r.view.t) {
            continue;
        }
        // The cells a robot can act on are in its view: `fronts` has them.
        let next = r.fronts.next.contains(&c);
        let removal_rank = in_order::removal_rank(map, c);
        let removable = !me.carrying
            && l.contains(c)
            && removal_rank.is_some()
            && next
            && !safety::strands(map, front, l, seen, c)
            && !r.scene().serves(c);
        // A carrier making for a scaffold keeps its voxel for it: filling
        // the cell a voxel was borrowed from put it straight back.
        let fillable = me.carrying
            && r.scaffold.is_none()
            && !l.contains(c)
            && map.is_assembly(c)
            && (next || r.unloading)
            && !safety::seals(map, front, l, seen, c);
        // The scaffold was chosen among the cells the way rules let fill.
        let scaffolding = r.scaffold == Some(c) && !r.occupied(c);
        let borrowed = r.borrowing
            && !removable
            && l.contains(c)
            && (removal_rank.is_some() || map.is_assembly(c))
            && !safety::strands(map, front, l, seen, c)
            && r.scene().may_borrow(c);
        if !removable && !fillable && !scaffolding && !borrowed {
            continue;
        }
        // The robots in the way of acting on `c` (see [`escape::Claim`]).
        let claim = escape::Claim { work: c, lift, removal: removable || borrowed };
        let mut in_the_way = r.view.robots.iter().filter(|o| claim.blocked_by(o.pose)).peekable();
        if in_the_way.peek().is_none() {
            // The order's rank; acting out of order after all work next in
            // order; a scaffold before any work (the work a failed robot
            // out of reach keeps waits for it).
            let rank = match removal_rank {
                Some(k) if removable => k as i64,
                _ if borrowed || (fillable && !next) => BORROW,
                _ if scaffolding => -1,
                _ => map.add_rank(c) as i64,
            };
            let lift_out = removable || borrowed;
            ranked.push((ACT + rank, if lift_out { Action::Detach(d) } else { Action::Attach(d) }));
        } else if r.goal == Some(c) && !in_the_way.any(|o| o.failed) && mem.visits(foot) < VISITED {
            held_up = true;
        }
    }
    (ranked, held_up)
}

/// How a robot values the poses it may take this step (lower is better).
struct Values<'r, 'a> {
    r: &'r Reading<'a>,
    mem: &'r Memory,
    held_up: bool,
    /// The robot's charge is flipped (see [`Memory::flipped`]).
    flip: bool,
    /// Work of the robot's kind that another robot has taken: with none of
    /// its own in view, a robot keeps away from it (see [`CROWDING`]).
    taken: Vec<Cell>,
}

impl<'r, 'a> Values<'r, 'a> {
    fn new(r: &'r Reading<'a>, mem: &'r Memory, held_up: bool) -> Self {
        let me = r.view.me;
        // A robot that only waits for robots to clear its goal stays by it
        // for a while: neither its flipped charge nor its memory of the
        // faces it visited drives it off, until it has stood there for all
        // the faces it remembers; it waits there while the robots in the
        // way get out of it ([`escape`]). Failed robots never clear, so they
        // hold up nobody. (Stepping off and back instead of waiting, or
        // waiting before the robots in the way got out of it, can deadlock
        // a crowded swarm.)
        let flip = mem.flipped > 0 && !held_up;
        let taken = r
            .fronts
            .next
            .iter()
            .copied()
            .filter(|&c| r.l.contains(c) != me.carrying && taken_by_another(r.view, c))
            .collect();
        Values { r, mem, held_up, flip, taken }
    }

    fn crowding_at(&self, p: Pose) -> i64 {
        self.taken.iter().map(|c| (KEEP_OFF + 1 - (p.foot - *c).manhattan()).max(0) as i64).max().unwrap_or(0)
    }

    /// A body next to work that is next in order stands in its lifting
    /// cell (or on the voxel itself), where a robot waiting keeps the one
    /// in place to act from acting. Only work another robot is next to
    /// counts: alone, a robot is in no one's way, and avoiding such cells
    /// would only lengthen its path.
    fn in_the_way_of_work(&self, p: Pose) -> bool {
        // A failed robot does no work: it is in nobody's way.
        let others_near =
            |c: &Cell| self.r.view.robots.iter().any(|o| !o.failed && (o.pose.foot - *c).manhattan() <= 2);
        self.r.fronts.next.iter().any(|c| c.is_adjacent(p.body()) && others_near(c))
    }

    /// A parked robot's value of `p`: away from the fill work, out of the
    /// cells still to fill, aside for carriers.
    fn parked(&self, p: Pose) -> i64 {
        let (r, map) = (self.r, self.r.map);
        // Unknown counts as next to the work: the faces the guide does not
        // reach include the pits that are still to be filled.
        let away = match r.guidance.at(p).1 {
            FAR => 0,
            f => f.min(PARKED_AWAY) as i64,
        };
        let in_the_way = if map.is_assembly(p.body()) { 8000 } else { 0 };
        let carrier_near =
            r.view.robots.iter().any(|o| o.carrying && !o.failed && (o.body() - p.body()).manhattan() <= 2);
        in_the_way + if carrier_near { YIELD_TO_CARRIER } else { 0 } - 4 * away
    }

    fn value(&self, p: Pose) -> i64 {
        let (r, map, me) = (self.r, self.r.map, self.r.view.me);
        if r.parking {
            return self.parked(p);
        }
        let f = r.live(p);
        let f = if f == u16::MAX { 4000 } else { f as i64 * 4 };
        let f = if self.flip { -f } else { f };
        // Φ: positive toward assembly, negative toward disassembly.
        let phi = map.potential(p);
        let phi = if me.carrying { -phi } else { phi };
        // Φ is defined on the intersection only (0 elsewhere): it only breaks
        // ties, or its step at the region's border outweighs a step of the
        // guide and holds carriers back.
        let phi = phi.clamp(-1.5, 1.5);
        // In sight of its front, a robot heads for the voxel (cell) next in
        // order. A failed robot's body is reached with a body next to it
        // (on a scaffold, the foot is as far from it as from poses that
        // are not). Standing on a scaffold, a robot cannot lift it: it
        // counts as two cells away (the guide knows only the order's work,
        // so nothing else leads a robot off it).
        let near = if r.to_body { p.body() } else { p.foot };
        let pull = r.goal.map_or(0, |g| {
            let d = (near - g).manhattan() as i64;
            3 * if d == 0 && in_order::is_scaffold(map, g) { 2 } else { d }
        });
        let blocking = if self.in_the_way_of_work(p) { BLOCKING } else { 0 };
        let crowding = if r.goal.is_none() { CROWDING * self.crowding_at(p) } else { 0 };
        let visits = if self.held_up && p == me.pose { 0 } else { 3 * self.mem.visits(p.foot) as i64 };
        // Not where the robot's own work is done: it must stand there to act.
        let at_work = r.goal.is_some_and(|g| (p.foot - g).manhattan() <= 1);
        let risky = !at_work && (me.carrying || (r.l.contains(p.foot) && map.is_disassembly(p.foot)));
        let unreachable = risky && foothold::out_of_reach(&r.l, r.view.window(), map.plane, p);
        let cost = if map.plane.is_some() { OUT_OF_REACH } else { OUT_OF_REACH_3D };
        let out_of_reach = if unreachable { cost } else { 0 };
        f + pull + blocking + crowding + (phi * 2.0) as i64 + visits + out_of_reach
    }
}

/// The moves and the wait, with their values (`noise` breaks ties among
/// moves); and whether waiting can change something: a live robot is
/// where the robot would go, or holds up its work, or it is parked
/// (standing is what a parked robot is for; always taking its best move, a
/// parked robot beside the last cell to fill stepped back and forth across
/// the only way a carrier had to it). Alone, waiting only loses time.
fn moves_and_wait(r: &Reading, v: &Values, noise: &[f32; 4]) -> (Vec<(i64, Action)>, bool) {
    let (me, map, l) = (r.view.me, r.map, &r.l);
    // Poses a robot must not take, and must leave: those that keep another
    // robot from the work it stands ready to do, and for a parked robot the
    // cells still to fill.
    let claims = escape::claims(r.view, l, map, &r.fronts.next);
    let blocks_work = |p: Pose| claims.iter().any(|c| c.blocked_by(p));
    let bad = |p: Pose| blocks_work(p) || (r.parking && map.is_assembly(p.body()) && !l.contains(p.body()));
    let escaping = bad(me.pose);
    let mut waits_for_robot = v.held_up || r.parking;
    let mut moves: Vec<(usize, Dir, Pose)> = Vec::new();
    for m in me.pose.all_moves(l, map.plane) {
        let (k, d, np) = (m.slot, m.dir, m.to);
        if r.view.robots.iter().any(|o| !o.failed && o.body() == np.body()) {
            waits_for_robot = true;
        }
        if r.occupied(np.body()) || !map.bounds.contains(np.body()) || !l.contains(np.foot) || (!escaping && bad(np)) {
            continue;
        }
        moves.push((k, d, np));
    }
    // The way out: out of every bad pose if the view shows one, else at
    // least out of the way of the work next to it (a parked robot in the
    // cells still to fill of the box's far wall saw none of the first kind
    // within its view, and stood in the cell a carrier waited to fill).
    let mut ways_out: Vec<Option<u16>> = vec![None; moves.len()];
    if escaping {
        let seen = r.view.window();
        let occupied = |c: Cell| r.occupied(c);
        for bad in [&bad as &dyn Fn(Pose) -> bool, &blocks_work] {
            ways_out = moves.iter().map(|m| escape::moves_out(m.2, l, &seen, map.plane, &occupied, bad)).collect();
            if ways_out.iter().any(Option::is_some) {
                break;
            }
        }
    }
    let mut ranked = Vec::new();
    for (&(k, d, np), way_out) in moves.iter().zip(&ways_out) {
        let getting_out = if escaping { ESCAPE * way_out.map_or(ESCAPE_UNKNOWN, i64::from) } else { 0 };
        ranked.push((getting_out + v.value(np) + (noise[k] * 3.0) as i64, Action::Move(d)));
    }
    let stay = v.value(me.pose) + if r.parking { -2 } else { 1 } + if escaping { ESCAPE * ESCAPE_UNKNOWN } else { 0 };
    ranked.push((stay, Action::Wait));
    (ranked, waits_for_robot)
}

/// The proposal from every ranked action: best first, and past the wait
/// only the next move, as a fallback for when a lower id takes the robot's
/// cell. Where waiting can change nothing (`waits_for_robot` false) the
/// fallback goes before the wait: a robot that can move does. Where a robot
/// is in the way, waiting goes first: held up beside their work, robots
/// that always moved stepped off and back, and another came in. Waiting
/// pays because robots in the way get out of it ([`escape`]).
fn ranked_proposal(mut ranked: Vec<(i64, Action)>, waits_for_robot: bool) -> Proposal {
    ranked.sort_by_key(|(k, _)| *k);
    let mut out: Vec<Action> = ranked.into_iter().map(|(_, a)| a).collect();
    if let Some(w) = out.iter().position(|a| *a == Action::Wait) {
        out.truncate((w + 2).min(out.len()));
        if out.last() != Some(&Action::Wait) {
            if !waits_for_robot {
                out.retain(|a| *a != Action::Wait);
            }
            out.push(Action::Wait);
        }
    }
    Proposal { ranked: out }
}

/// Round 1: the robot's ranked actions from its view and its guidance
/// (its own, from its belief, or the oracle's).
pub fn propose(view: &View, guidance: &Guidance, map: &GradientMap, mem: &Memory, rng: &mut ChaCha8Rng) -> Proposal {
    // Drawn every step whatever happens, so that every runtime consumes the
    // generator identically.
    let noise: [f32; 4] = [rng.gen(), rng.gen(), rng.gen(), rng.gen()];
    if view.me.failed {
        return Proposal { ranked: vec![Action::Wait] };
    }
    let r = Reading::new(view, guidance, map);
    let mut ranked = exchanges(&r);
    let (work, held_up) = work_here(&r, mem);
    ranked.extend(work);
    let values = Values::new(&r, mem, held_up);
    let (moves, waits_for_robot) = moves_and_wait(&r, &values, &noise);
    ranked.extend(moves);
    ranked_proposal(ranked, waits_for_robot)
}

/// Where an action leaves a robot's body and foot, in the robot's view.
fn end_of(r: &Robot, a: Action, l: &Lattice) -> Pose {
    match a {
        Action::Move(d) => r.pose.moved(d, l).0,
        _ => r.pose,
    }
}

/// Round 2: the final action, given the round-1 first choices of the robots
/// in view (`intents`, by robot id). Right-of-pass: a proposal that
/// conflicts with a lower-id neighbour's gives way to the next one that
/// does not; a handoff stands only if the partner proposed its half; of
/// two clears of one failed robot the lower id's stands.
pub fn resolve(view: &View, mine: &Proposal, intents: &[(RobotId, Action)]) -> Action {
    let me = view.me;
    if me.failed {
        return Action::Wait;
    }
    let l = view.lattice();
    let intent_of = |id: RobotId| intents.iter().find(|(r, _)| *r == id).map(|(_, a)| *a).unwrap_or(Action::Wait);
    'candidates: for &a in &mine.ranked {
        let paired = match a {
            Action::Give(q) => intent_of(q) == Action::Take(me.id),
            Action::Take(q) => view.robots.iter().any(|r| r.id == q && r.failed) || intent_of(q) == Action::Give(me.id),
            _ => true,
        };
        if !paired {
            continue;
        }
        let end = end_of(&me, a, &l);
        let target = match a {
            Action::Detach(d) | Action::Attach(d) => Some(me.pose.foot.step(d)),
            _ => None,
        };
        for o in &view.robots {
            if o.id > me.id && !o.failed {
                continue;
            }
            let oa = if o.failed { Action::Wait } else { intent_of(o.id) };
            let oend = end_of(o, oa, &l);
            let otarget = match oa {
                Action::Detach(d) | Action::Attach(d) => Some(o.pose.foot.step(d)),
                _ => None,
            };
            let same_clear = matches!((a, oa), (Action::Clear(x), Action::Clear(y)) if x == y);
            let clash = same_clear
                || oend.body() == end.body()
                || (oend.body() == me.body() && end.body() == o.body())
                || target.is_some_and(|t| t == oend.body() || t == oend.foot || t == o.pose.foot || Some(t) == otarget)
                || otarget.is_some_and(|t| t == end.body() || t == end.foot)
                || close_work(a, oa, target, otarget);
            if clash {
                continue 'candidates;
            }
        }
        return a;
    }
    Action::Wait
}

/// Whether two removals (or two fillings) are close enough that the local
/// check of each ([`safety::strands`], [`safety::seals`]), made as if the
/// other did not happen, may not hold for both together.
fn close_work(a: Action, b: Action, ta: Option<Cell>, tb: Option<Cell>) -> bool {
    let same = matches!((a, b), (Action::Detach(_), Action::Detach(_)) | (Action::Attach(_), Action::Attach(_)));
    same && matches!((ta, tb), (Some(x), Some(y)) if (x - y).manhattan() <= 3)
}

/// After the step: updates the memory from the robot's new state.
pub fn observe(mem: &mut Memory, before: &Robot, after: &Robot, chose: Action, map: &GradientMap, t: u64) {
    mem.last = chose;
    mem.avoid.retain(|&(_, until)| until > t);
    match chose {
        Action::Detach(d) if !after.carrying => mem.avoid.push((before.pose.foot.step(d), t + 8)),
        Action::Attach(d) if after.carrying => mem.avoid.push((before.pose.foot.step(d), t + 8)),
        _ => {}
    }
    if mem.visited.len() == VISITED {
        mem.visited.pop_front();
    }
    mem.visited.push_back(after.pose.foot);
    let v = field(map, after.pose, after.carrying);
    let changed_charge = after.carrying != mem.carrying;
    mem.carrying = after.carrying;
    if changed_charge || v < mem.best {
        mem.best = v;
        mem.stuck = 0;
    } else {
        mem.stuck += 1;
    }
    if changed_charge {
        mem.flipped = 0;
    }
    if mem.flipped > 0 {
        mem.flipped -= 1;
        if mem.flipped == 0 {
            mem.best = v;
            mem.stuck = 0;
        }
    } else if mem.stuck >= STUCK_AFTER {
        mem.flipped = 3 + (after.id % 3);
        mem.stuck = 0;
    }
}
