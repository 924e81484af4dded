//! The move graph: the moves a robot could make from a pose, as every
//! policy, search, field and planner enumerates them.
//!
//! A move toward `d` resolves by docs/model.md's geometry (concave, flat,
//! convex, in that order: [`Pose::moved`]). What is enumerated here is
//! what *looks* legal from the pose alone: the direction in the run's
//! plane (rule 10), the body kept inside the bounds, the foot on a voxel.
//! Whether a move is legal in a step (other robots, swaps, handoffs) is the
//! step rules' alone to judge (`crate::step`).

use crate::cell::{Cell, Dir, Plane};
use crate::incremental::Graph;
use crate::lattice::{Bounds, Lattice};
use crate::robot::{MoveKind, Pose};

/// Index slots per voxel in a pose index: one per face normal.
pub const FACES_PER_CELL: usize = 6;

/// One move from a pose.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct Move {
    /// Its direction, a tangent of the pose's normal.
    pub dir: Dir,
    /// The direction's place among the normal's four tangents
    /// ([`Dir::tangents`]): a tie-break that does not depend on the plane.
    pub slot: usize,
    /// The pose it leads to.
    pub to: Pose,
    /// How it resolved.
    pub kind: MoveKind,
}

/// The moves of one run: its plane and the bounds a body stays in.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct MoveGraph {
    /// The plane of a run with two degrees of freedom (rule 10), or none.
    pub plane: Option<Plane>,
    /// The cells a robot's body may occupy.
    pub bounds: Bounds,
}

impl MoveGraph {
    /// The moves within `bounds` and `plane`.
    pub fn new(plane: Option<Plane>, bounds: Bounds) -> Self {
        MoveGraph { plane, bounds }
    }

    /// The moves within the bounds of `l` and `plane`.
    pub fn of(l: &Lattice, plane: Option<Plane>) -> Self {
        MoveGraph::new(plane, *l.bounds())
    }

    /// The moves from `p` in `l` that look legal: toward a direction in the
    /// plane, onto a foot that is a voxel of `l`, the body inside the
    /// bounds; in the order of the normal's tangents.
    #[inline]
    pub fn moves<'a>(&self, l: &'a Lattice, p: Pose) -> impl Iterator<Item = Move> + 'a {
        let bounds = self.bounds;
        p.all_moves(l, self.plane).filter(move |m| bounds.contains(m.to.body()) && l.contains(m.to.foot))
    }

    /// The poses one move away from `p` in `l` ([`MoveGraph::moves`]).
    #[inline]
    pub fn next<'a>(&self, l: &'a Lattice, p: Pose) -> impl Iterator<Item = Pose> + 'a {
        self.moves(l, p).map(|m| m.to)
    }
}

impl Pose {
    /// Every move from this pose in `l` toward a direction in `plane`,
    /// resolved against `l` whatever the bounds and the foot: the moves
    /// of [`MoveGraph::moves`] before its filters.
    #[inline]
    pub fn all_moves(self, l: &Lattice, plane: Option<Plane>) -> impl Iterator<Item = Move> + '_ {
        self.normal.tangents().into_iter().enumerate().filter(move |(_, d)| plane.is_none_or(|pl| pl.contains(*d))).map(
            move |(slot, dir)| {
                let (to, kind) = self.moved(dir, l);
                Move { dir, slot, to, kind }
            },
        )
    }

    /// The three poses a move toward `d` may end on, whatever the lattice
    /// holds: concave, flat and convex ([`Pose::moved`] picks one of them).
    /// What a search over lattices not known yet walks.
    #[inline]
    pub fn landings(self, d: Dir) -> [Pose; 3] {
        [
            Pose::new(self.body().step(d), d.opposite()),
            Pose::new(self.foot.step(d), self.normal),
            Pose::new(self.foot, d),
        ]
    }

    /// Every pose and direction whose move may end on this pose, whatever
    /// the lattice holds: the inverse of [`Pose::landings`]. With `g` the
    /// foot, `m` the normal and `n` each tangent of `m`: a concave move
    /// from `(g + m - n, n)` toward `-m`, a flat one from `(g - n, m)`
    /// toward `n`, a convex one from `(g, n)` toward `m`.
    #[inline]
    pub fn departures(self) -> [(Pose, Dir); 12] {
        let (g, m, b) = (self.foot, self.normal, self.body());
        let mut out = [(self, m); 12];
        for (k, n) in m.tangents().into_iter().enumerate() {
            out[3 * k] = (Pose::new(b.step(n.opposite()), n), m.opposite());
            out[3 * k + 1] = (Pose::new(g.step(n.opposite()), m), n);
            out[3 * k + 2] = (Pose::new(g, n), m);
        }
        out
    }

    /// The poses whose validity or moves read cell `c` (see
    /// [`Pose::moved`]: a pose `(g, n)` reads `g`, `g + n`, and toward each
    /// tangent `d`, `g + d` and `g + n + d`): when `c` changes, these are
    /// the poses whose moves may have changed, and they hold every pose
    /// such a move led or leads to (a concave landing has its foot at `c`,
    /// a flat one its foot, a convex one its body), as a repair of a field
    /// needs ([`crate::incremental::Open::repair`]).
    pub fn readers(c: Cell) -> impl Iterator<Item = Pose> {
        Dir::ALL.into_iter().flat_map(move |n| {
            let g = c.step(n.opposite());
            [Pose::new(c, n), Pose::new(g, n)].into_iter().chain(
                n.tangents()
                    .into_iter()
                    .flat_map(move |d| [Pose::new(c.step(d.opposite()), n), Pose::new(g.step(d.opposite()), n)]),
            )
        })
    }
}

impl Lattice {
    /// The index of pose `p` among the faces of this lattice's bounds
    /// (`foot index × 6 + normal`), or `None` when its foot is outside.
    #[inline]
    pub fn pose_index(&self, p: Pose) -> Option<usize> {
        self.index(p.foot).map(|i| i * FACES_PER_CELL + p.normal.index())
    }

    /// How many pose indices there are: [`Lattice::pose_index`] is below it.
    #[inline]
    pub fn pose_capacity(&self) -> usize {
        self.capacity() * FACES_PER_CELL
    }

    /// [`Pose::moved`] from `p` toward `d`, with the index of the pose it
    /// leads to, or `None` when that pose's foot is outside the bounds.
    /// Each cell is looked up once: the inner loop of the searches over
    /// faces, where computing a cell's index again per test showed.
    #[inline]
    pub fn moved_indexed(&self, p: Pose, d: Dir) -> Option<(Pose, usize, MoveKind)> {
        let up_d = p.body().step(d);
        if let Some(u) = self.index(up_d).filter(|&u| self.contains_index(u)) {
            let n = d.opposite();
            return Some((Pose::new(up_d, n), u * FACES_PER_CELL + n.index(), MoveKind::Concave));
        }
        let ahead = p.foot.step(d);
        match self.index(ahead).filter(|&a| self.contains_index(a)) {
            Some(a) => Some((Pose::new(ahead, p.normal), a * FACES_PER_CELL + p.normal.index(), MoveKind::Flat)),
            None => {
                let q = Pose::new(p.foot, d);
                Some((q, self.pose_index(q)?, MoveKind::Convex))
            }
        }
    }
}

/// A face with the dense indices of its foot and its body cell, both in
/// the bounds: what a search over faces carries, so that each move costs
/// one bounds test along its axis instead of three cells' indices
/// ([`Lattice::step_indexed`]), and its pose index no lookup at all.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct IndexedPose {
    /// The face.
    pub pose: Pose,
    /// The dense index of its foot.
    pub foot: usize,
    /// The dense index of its body cell.
    pub body: usize,
}

impl IndexedPose {
    /// Its index among the faces of the bounds ([`Lattice::pose_index`]).
    #[inline]
    pub fn index(&self) -> usize {
        self.foot * FACES_PER_CELL + self.pose.normal.index()
    }
}

impl Lattice {
    /// `p` with its indices, if its foot and body are in the bounds.
    #[inline]
    pub fn indexed(&self, p: Pose) -> Option<IndexedPose> {
        Some(IndexedPose { pose: p, foot: self.index(p.foot)?, body: self.index(p.body())? })
    }

    /// [`Pose::moved`] from `f` toward `d`, when the pose it leads to has
    /// its body in the bounds too (a concave move keeps the body; a flat
    /// one takes it to the cell the concave test found empty, a convex one
    /// to the cell ahead): that pose with its indices, and how the move
    /// resolved. The move's rules over indices once more (see
    /// [`Lattice::moved_indexed`], which keeps landings whose body is out
    /// of the bounds, as the potential needs), for the inner loop of the
    /// robots' searches; a test holds both equal to [`Pose::moved`].
    /// Always inlined: the searches' inner loop, where the compiler left
    /// it outlined once the loop's callers grew.
    #[inline(always)]
    pub fn step_indexed(&self, f: IndexedPose, d: Dir) -> Option<(IndexedPose, MoveKind)> {
        let p = f.pose;
        let up = self.neighbour_index(p.body(), f.body, d);
        if let Some((c, u)) = up.filter(|&(_, u)| self.contains_index(u)) {
            let n = d.opposite();
            return Some((IndexedPose { pose: Pose::new(c, n), foot: u, body: f.body }, MoveKind::Concave));
        }
        match self.neighbour_index(p.foot, f.foot, d) {
            Some((c, a)) if self.contains_index(a) => {
                let (_, body) = up?;
                Some((IndexedPose { pose: Pose::new(c, p.normal), foot: a, body }, MoveKind::Flat))
            }
            ahead => {
                let (_, body) = ahead?;
                Some((IndexedPose { pose: Pose::new(p.foot, d), foot: f.foot, body }, MoveKind::Convex))
            }
        }
    }
}

/// The faces of a lattice as the robots' searches walk them: moves in the
/// run's plane, the body kept in the bounds and off the `blocked` cells
/// (sorted: failed robots' bodies). A move from a valid face ends on a
/// valid face (docs/model.md's geometry), so a search from valid faces
/// meets no other and tests no face's validity.
#[derive(Clone, Copy, Debug)]
pub struct FaceMoves<'a> {
    /// The lattice walked.
    pub l: &'a Lattice,
    /// The run's plane (rule 10), if any.
    pub plane: Option<Plane>,
    /// Cells no body may enter, sorted.
    pub blocked: &'a [Cell],
}

impl FaceMoves<'_> {
    /// Whether a body may be where `p` puts it: in the bounds, and not on
    /// a blocked cell. For the sources and the queries; a move's landing
    /// is tested by [`FaceMoves::step`].
    #[inline]
    pub fn clear(&self, p: Pose) -> bool {
        let b = p.body();
        self.l.bounds().contains(b) && unblocked(self.blocked, b)
    }

    /// Whether `p` is a face a search may start from: valid, its normal in
    /// the plane, its body [`clear`](FaceMoves::clear).
    #[inline]
    pub fn startable(&self, p: Pose) -> bool {
        p.is_valid_in(self.l) && self.plane.is_none_or(|pl| pl.contains(p.normal)) && self.clear(p)
    }

    /// The face the move from `f` toward `d` leads to, if its body is in
    /// the bounds and not blocked ([`step_clear`]).
    #[inline]
    pub fn step(&self, f: IndexedPose, d: Dir) -> Option<IndexedPose> {
        step_clear(self.l, self.blocked, f, d)
    }
}

/// Whether no cell of `blocked` (sorted) is `b`. Always inlined: the
/// searches' inner loop asks it for most faces.
#[inline(always)]
fn unblocked(blocked: &[Cell], b: Cell) -> bool {
    blocked.is_empty() || blocked.binary_search(&b).is_err()
}

/// The face the move from `f` toward `d` in `l` leads to, if its body is in
/// the bounds ([`Lattice::step_indexed`]) and not on a cell of `blocked`
/// (sorted): [`FaceMoves::step`] for a search's inner loop, which holds
/// the lattice and the cells itself. A concave move keeps the body where
/// it is, so it is not tested again. Always inlined: outlined, it cost a
/// search half as much again.
#[inline(always)]
pub fn step_clear(l: &Lattice, blocked: &[Cell], f: IndexedPose, d: Dir) -> Option<IndexedPose> {
    let (to, kind) = l.step_indexed(f, d)?;
    (kind == MoveKind::Concave || unblocked(blocked, to.pose.body())).then_some(to)
}

impl Graph for FaceMoves<'_> {
    type Node = IndexedPose;

    #[inline]
    fn index(&self, n: IndexedPose) -> usize {
        n.index()
    }

    #[inline]
    fn successors(&self, n: IndexedPose, mut f: impl FnMut(IndexedPose)) {
        for d in n.pose.directions(self.plane) {
            if let Some(to) = self.step(n, d) {
                f(to);
            }
        }
    }

    fn predecessors(&self, n: IndexedPose, mut f: impl FnMut(IndexedPose)) {
        for (p, d) in n.pose.departures() {
            if self.plane.is_none_or(|pl| pl.contains(d)) {
                if let Some(from) = self.l.indexed(p) {
                    f(from);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_indexed_step_is_the_move_whose_landing_body_is_in_bounds() {
        let b = Bounds::new(Cell::new(-2, -1, -2), Cell::new(2, 2, 1));
        let l = half_filled(b, 0x2545_f491);
        let mut steps = 0;
        for c in b.cells() {
            for n in crate::cell::Dir::ALL {
                let p = Pose::new(c, n);
                let Some(f) = l.indexed(p) else { continue };
                for d in n.tangents() {
                    let expected = Some(p.moved(d, &l)).filter(|(q, _)| b.contains(q.body()));
                    let got = l.step_indexed(f, d);
                    assert_eq!(got.map(|(q, k)| (q.pose, k)), expected, "{p:?} toward {d:?}");
                    if let Some((q, _)) = got {
                        assert_eq!(Some(q), l.indexed(q.pose));
                        assert_eq!(Some(q.index()), l.pose_index(q.pose));
                        steps += 1;
                    }
                }
            }
        }
        assert!(steps > 100, "the lattice gives moves of every kind to compare: {steps}");
    }

    #[test]
    fn a_move_resolves_to_one_of_its_landings_and_stays_in_bounds_and_plane() {
        let b = Bounds::new(Cell::new(-2, -2, -2), Cell::new(2, 2, 2));
        let mut l = Lattice::new(b);
        for x in -2..=1 {
            l.insert(Cell::new(x, 0, 0));
        }
        l.insert(Cell::new(1, 0, 1));
        let p = Pose::new(Cell::new(0, 0, 0), Dir::PosZ);
        let g = MoveGraph::of(&l, None);
        let moves: Vec<Move> = g.moves(&l, p).collect();
        assert_eq!(moves.len(), 4);
        for m in &moves {
            assert!(p.landings(m.dir).contains(&m.to));
            assert!(m.to.is_valid_in(&l));
            assert_eq!(p.normal.tangents()[m.slot], m.dir);
        }
        let toward = |d: Dir| moves.iter().find(|m| m.dir == d).map(|m| (m.to, m.kind));
        assert_eq!(toward(Dir::PosX), Some((Pose::new(Cell::new(1, 0, 1), Dir::NegX), MoveKind::Concave)));
        assert_eq!(toward(Dir::NegX), Some((Pose::new(Cell::new(-1, 0, 0), Dir::PosZ), MoveKind::Flat)));
        assert_eq!(toward(Dir::PosY), Some((Pose::new(Cell::new(0, 0, 0), Dir::PosY), MoveKind::Convex)));
        let xz = MoveGraph::of(&l, Some(Plane::Xz));
        assert!(xz.moves(&l, p).all(|m| m.dir.axis() == 0));
        // At the edge of the bounds the move whose body would leave is not one.
        let edge = Pose::new(Cell::new(-2, 0, 0), Dir::PosZ);
        assert!(g.moves(&l, edge).all(|m| m.dir != Dir::NegX));
    }

    /// A pseudo-random fill of about half the cells of `b`, fixed by `seed`.
    fn half_filled(b: Bounds, seed: u32) -> Lattice {
        let mut l = Lattice::new(b);
        let mut x = seed;
        for c in b.cells() {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            if x & 1 == 1 {
                l.insert(c);
            }
        }
        l
    }

    #[test]
    fn departures_are_the_inverse_of_landings() {
        let b = Bounds::new(Cell::new(-2, -2, -2), Cell::new(2, 2, 2));
        let l = half_filled(b, 0x9e37_79b9);
        let mut moves = 0;
        for c in b.cells() {
            for n in Dir::ALL {
                let p = Pose::new(c, n);
                for d in n.tangents() {
                    for q in p.landings(d) {
                        assert!(q.departures().contains(&(p, d)), "{p:?} toward {d:?} to {q:?}");
                    }
                    let (q, _) = p.moved(d, &l);
                    assert!(q.departures().contains(&(p, d)));
                    moves += 1;
                }
            }
        }
        // And no more: each departure lands where it says.
        let q = Pose::new(Cell::new(0, 0, 0), Dir::PosZ);
        assert!(q.departures().iter().all(|&(p, d)| p.landings(d).contains(&q)));
        assert!(moves > 1000);
    }

    #[test]
    fn a_cell_changes_the_moves_and_validity_of_its_readers_alone() {
        let b = Bounds::new(Cell::new(-3, -3, -3), Cell::new(3, 3, 3));
        let l = half_filled(b, 0x9e37_79b9);
        let inner = Bounds::new(Cell::new(-2, -2, -2), Cell::new(2, 2, 2));
        let look = |l: &Lattice, p: Pose| {
            let moves: Vec<(Pose, MoveKind)> = p.normal.tangents().into_iter().map(|d| p.moved(d, l)).collect();
            (p.is_valid_in(l), moves)
        };
        let mut differ = 0;
        for c in [Cell::new(0, 0, 0), Cell::new(1, -1, 0), Cell::new(0, 1, 1)] {
            let mut k = l.clone();
            if !k.remove(c) {
                k.insert(c);
            }
            let readers: Vec<Pose> = Pose::readers(c).collect();
            for g in inner.cells() {
                for n in Dir::ALL {
                    let p = Pose::new(g, n);
                    if look(&l, p) != look(&k, p) {
                        assert!(readers.contains(&p), "{p:?} changed with {c:?}");
                        differ += 1;
                    }
                }
            }
        }
        assert!(differ > 20, "toggling changes some poses: {differ}");
    }

    #[test]
    fn pose_indices_are_distinct_and_below_the_capacity() {
        let l = Lattice::new(Bounds::new(Cell::new(0, 0, 0), Cell::new(1, 1, 1)));
        let mut seen = std::collections::BTreeSet::new();
        for c in l.bounds().cells() {
            for n in Dir::ALL {
                let i = l.pose_index(Pose::new(c, n)).expect("inside");
                assert!(i < l.pose_capacity() && seen.insert(i));
            }
        }
        assert_eq!(l.pose_index(Pose::new(Cell::new(5, 0, 0), Dir::PosX)), None);
    }

    #[test]
    fn an_indexed_move_is_the_move_with_its_index() {
        let b = Bounds::new(Cell::new(-2, -2, -2), Cell::new(2, 2, 2));
        let mut l = Lattice::new(b);
        for c in [Cell::new(0, 0, 0), Cell::new(1, 0, 0), Cell::new(0, 1, 1), Cell::new(-1, -1, 0)] {
            l.insert(c);
        }
        for c in l.iter().collect::<Vec<_>>() {
            for n in Dir::ALL {
                let p = Pose::new(c, n);
                for d in n.tangents() {
                    let (q, kind) = p.moved(d, &l);
                    assert_eq!(l.moved_indexed(p, d), l.pose_index(q).map(|i| (q, i, kind)));
                }
            }
        }
    }
}
