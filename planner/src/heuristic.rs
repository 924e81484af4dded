//! Heuristics over planner states.
//!
//! - `matching` (the study's, the default): action counts plus a min-cost
//!   matching of remaining disassembly voxels to empty assembly cells
//!   (transport), plus min-cost matchings of carrying robots to the assembly
//!   front and of empty robots to the disassembly front, in moves to a pose
//!   that can act on the cell ([`crate::reach`]). The study solves one
//!   matching over B(U, V); splitting it in three keeps the large
//!   voxel-to-cell part independent of the robots, so it is solved once per
//!   lattice (cached by the lattice's hash) while robots move, and only the
//!   small robot matchings are solved per state. Solved with `pathfinding`'s
//!   Hungarian algorithm (`kuhn_munkres_min`).
//! - `com`: the study's first heuristic, centre-of-mass distance between the
//!   remaining voxels and the empty assembly cells.
//! - `gradient`: the study's second, every voxel and robot following its
//!   nearest target as a gradient field would.
//! - `lower-bound`: admissible (never above the true remaining cost), for
//!   exact mode; see [`Heuristic::lower_bound`].
//!
//! All are zero exactly at the goal.

use crate::assignment::Assignment;
use crate::cost::Weights;
use crate::dist_table::{l1, DistTable};
use crate::reach::{self, Goal, Reach, UNREACHABLE};
use pathfinding::kuhn_munkres::kuhn_munkres_min;
use pathfinding::matrix::Matrix;
use rustc_hash::FxHashMap;
use smallvec::SmallVec;
use std::rc::Rc;
use trellis_core::{Cell, Configuration, Robot};

/// Which heuristic guides the search.
#[derive(Clone, Copy, PartialEq, Eq, Debug, serde::Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum HeuristicKind {
    /// The study's dynamic bipartite matching.
    Matching,
    /// Centre-of-mass distance.
    Com,
    /// Nearest-target gradient.
    Gradient,
    /// Admissible lower bound.
    LowerBound,
}

/// A heuristic with its tables and caches.
pub struct Heuristic {
    kind: HeuristicKind,
    table: DistTable,
    w: Weights,
    da_cache: FxHashMap<u64, i64>,
    bound_cache: FxHashMap<u64, Rc<BoundBase>>,
    scratch: Assignment,
    pairs: PairRows,
    /// The robots' rows of the bound's matchings (scratch).
    rows: Vec<i64>,
    bound_bytes: usize,
    /// Rank of each assembly cell (index into the table's `a_cells`) in the
    /// order the cells are to be filled.
    add_rank: Vec<u32>,
    d_left: Vec<usize>,
    a_left: Vec<usize>,
    d_front: Vec<Cell>,
    a_front: Vec<Cell>,
    /// When set, the fronts are these (bounded mode's order guide).
    pub fronts: Option<(Vec<Cell>, Vec<Cell>)>,
    /// Pose distances to acting poses (the matching heuristic's robot
    /// costs; the successor ranking shares them).
    pub reach: Reach,
}

/// A min-cost matching of the smaller side completely into the larger.
fn min_matching(rows: usize, cols: usize, cost: impl Fn(usize, usize) -> i64) -> (i64, Vec<usize>) {
    if rows == 0 || cols == 0 {
        return (0, Vec::new());
    }
    if rows <= cols {
        kuhn_munkres_min(&Matrix::from_fn(rows, cols, |(r, c)| cost(r, c)))
    } else {
        let (total, assign) = kuhn_munkres_min(&Matrix::from_fn(cols, rows, |(c, r)| cost(r, c)));
        // Invert: for each row, the column matched to it, or usize::MAX.
        let mut inv = vec![usize::MAX; rows];
        for (c, r) in assign.into_iter().enumerate() {
            inv[r] = c;
        }
        (total, inv)
    }
}

/// Moves for a robot to be in position to act on cell `c` (a guiding estimate).
#[inline]
fn l1_reach(r: &Robot, c: Cell) -> i64 {
    (l1(r.pose.foot, c) - 1).max(0)
}

impl Heuristic {
    /// A heuristic of `kind` over `table`, with pose distances from `reach`.
    pub fn new(kind: HeuristicKind, table: DistTable, w: Weights, reach: Reach) -> Self {
        let a_count = table.a_cells.len();
        Heuristic {
            reach,
            kind,
            table,
            w,
            add_rank: (0..a_count as u32).collect(),
            da_cache: FxHashMap::default(),
            bound_cache: FxHashMap::default(),
            scratch: Assignment::default(),
            pairs: PairRows::default(),
            rows: Vec::new(),
            bound_bytes: 0,
            d_left: Vec::new(),
            a_left: Vec::new(),
            d_front: Vec::new(),
            a_front: Vec::new(),
            fronts: None,
        }
    }

    /// The order in which the assembly cells are to be filled (the
    /// compiler's safe order); without one, the table's order.
    pub fn set_addition_order(&mut self, additions: &[Cell]) {
        for (k, c) in additions.iter().enumerate() {
            if let Some(&i) = self.table.a_index.get(c) {
                self.add_rank[i] = k as u32;
            }
        }
    }

    /// Which heuristic this is.
    pub fn kind(&self) -> HeuristicKind {
        self.kind
    }

    /// Bytes held by the voxel-matching cache and the pose distances.
    pub fn cache_bytes(&self) -> usize {
        self.da_cache.capacity() * 17 + self.reach.bytes() + self.bound_bytes
    }

    fn scan(&mut self, cfg: &Configuration) {
        let l = &cfg.lattice;
        self.d_left.clear();
        self.a_left.clear();
        self.d_front.clear();
        self.a_front.clear();
        for (i, &c) in self.table.d_cells.iter().enumerate() {
            if l.contains(c) {
                self.d_left.push(i);
                if c.neighbours().any(|n| !l.contains(n)) {
                    self.d_front.push(c);
                }
            }
        }
        for (i, &c) in self.table.a_cells.iter().enumerate() {
            if !l.contains(c) {
                self.a_left.push(i);
                if c.neighbours().any(|n| l.contains(n)) {
                    self.a_front.push(c);
                }
            }
        }
        if let Some((d, a)) = &self.fronts {
            self.d_front.clone_from(d);
            self.a_front.clone_from(a);
        }
        // Scaffolds standing are work to undo, in any order.
        self.d_front.extend(self.table.scaffold_room.iter().filter(|&&c| l.contains(c)));
    }

    /// The heuristic value of `cfg`, whose changeable cells hash to `lattice_hash`.
    pub fn eval(&mut self, cfg: &Configuration, lattice_hash: u64) -> i64 {
        if self.kind == HeuristicKind::LowerBound {
            return self.lower_bound(cfg, lattice_hash);
        }
        self.scan(cfg);
        let live = || cfg.robots().iter().filter(|r| !r.failed);
        let carried_live = live().filter(|r| r.carrying).count() as i64;
        let carried_failed = cfg.robots().iter().filter(|r| r.failed && r.carrying).count() as i64;
        let w = self.w;
        let (wm, wd, wa, wt) = (w.moves as i64, w.detach as i64, w.attach as i64, w.take as i64);
        let nd = self.d_left.len() as i64;
        let scaffolds = self.table.scaffolds(&cfg.lattice);
        if nd == 0 && carried_live == 0 && carried_failed == 0 && scaffolds == 0 {
            return 0;
        }
        let base = (wd + wa) * (nd + scaffolds) + wa * carried_live + (wt + wa) * carried_failed;
        match self.kind {
            HeuristicKind::LowerBound => self.lower_bound(cfg, lattice_hash),
            HeuristicKind::Matching => {
                let da = self.voxel_matching(lattice_hash, carried_live + carried_failed);
                let carriers: Vec<&Robot> = live().filter(|r| r.carrying).collect();
                let empties: Vec<&Robot> = live().filter(|r| !r.carrying).collect();
                let l = &cfg.lattice;
                let fields = |reach: &mut Reach, front: &[Cell], goal| -> Vec<_> {
                    front.iter().map(|&c| reach.field(l, lattice_hash, c, goal)).collect()
                };
                let fa = fields(&mut self.reach, &self.a_front, Goal::Attach);
                let fd = fields(&mut self.reach, &self.d_front, Goal::Detach);
                // Moves to a pose that can act on the cell; where none is
                // reachable in this lattice (it opens up later), a detour
                // estimate.
                let cost = |f: &[u16], r: &Robot, c: Cell| match reach::at(f, l, r.pose) {
                    UNREACHABLE => l1_reach(r, c) + 16,
                    k => k as i64,
                };
                // A cell a robot's body stands in needs that robot to step
                // off first.
                let bodies: Vec<Cell> = cfg.robots().iter().map(|r| r.body()).collect();
                let cost_a = |r: &Robot, i: usize| {
                    let c = self.a_front[i];
                    cost(&fa[i], r, c) + if bodies.contains(&c) { 2 } else { 0 }
                };
                let (ma, _) = min_matching(carriers.len(), self.a_front.len(), |r, c| cost_a(carriers[r], c));
                // Likewise a voxel that another robot stands on.
                let feet: Vec<Cell> = cfg.robots().iter().map(|r| r.pose.foot).collect();
                let cost_d = |r: &Robot, i: usize| {
                    let c = self.d_front[i];
                    cost(&fd[i], r, c) + if r.pose.foot != c && feet.contains(&c) { 2 } else { 0 }
                };
                let (md, _) = min_matching(empties.len(), self.d_front.len(), |r, c| cost_d(empties[r], c));
                // Walks back from the assembly to the disassembly front: one
                // for every voxel still to remove beyond one per empty robot.
                // Without them an attach looks like a loss (the empty robot's
                // walk to the front appears from nowhere after it).
                let gap = self
                    .a_front
                    .iter()
                    .flat_map(|&a| self.d_front.iter().map(move |&d| (l1(a, d) - 1).max(0)))
                    .min()
                    .unwrap_or(0);
                let returns = (nd - empties.len() as i64).max(0) * gap;
                // Attaches and detaches count four times over: a guide, not
                // a bound; off-by-one walking estimates must not hide the
                // progress of a step that moves a voxel.
                4 * base + wm * (da + ma + md + returns)
            }
            HeuristicKind::Com | HeuristicKind::Gradient => {
                let transport = if self.kind == HeuristicKind::Com {
                    let com = |cells: &mut dyn Iterator<Item = Cell>| {
                        let (mut s, mut n) = ([0i64; 3], 0i64);
                        for c in cells {
                            s[0] += c.x as i64;
                            s[1] += c.y as i64;
                            s[2] += c.z as i64;
                            n += 1;
                        }
                        s.map(|v| if n == 0 { 0 } else { v / n })
                    };
                    let cd = com(&mut self.d_left.iter().map(|&i| self.table.d_cells[i]));
                    let ca = com(&mut self.a_left.iter().map(|&i| self.table.a_cells[i]));
                    nd * ((cd[0] - ca[0]).abs() + (cd[1] - ca[1]).abs() + (cd[2] - ca[2]).abs())
                } else {
                    self.d_left
                        .iter()
                        .map(|&d| self.a_left.iter().map(|&a| self.table.transport(d, a) as i64).min().unwrap_or(0))
                        .sum()
                };
                let nearest = |r: &Robot, front: &[Cell]| front.iter().map(|&c| l1_reach(r, c)).min().unwrap_or(0);
                let robots: i64 = live()
                    .map(|r| if r.carrying { nearest(r, &self.a_front) } else { nearest(r, &self.d_front) })
                    .sum();
                base + wm * (transport + robots)
            }
        }
    }

    /// The voxels still to remove, matched at least cost into the cells
    /// still to fill, less the first `carried` of those in the order (the
    /// carried voxels' cells).
    ///
    /// Why those columns: the carriers' own way is counted by their
    /// matching to the assembly front, so the voxels must not be matched
    /// into the cells the carriers take, or each attach would push them
    /// toward farther cells and look like a loss, and the search stall in
    /// front of every attach; nor into cells already filled, or a voxel
    /// next to a filled cell looks nearly delivered and its detach, after
    /// which its carrier's real walk counts, looks like a loss. With the
    /// order's first cells set aside, an
    /// attach into one of them leaves the voxels' columns as they were.
    fn voxel_matching(&mut self, lattice_hash: u64, carried: i64) -> i64 {
        let key = lattice_hash ^ crate::hash::mix(carried as u64);
        if let Some(&v) = self.da_cache.get(&key) {
            return v;
        }
        let t = &self.table;
        let d = &self.d_left;
        let mut cols = self.a_left.clone();
        cols.sort_unstable_by_key(|&a| self.add_rank[a]);
        let cols = &cols[(carried.max(0) as usize).min(cols.len())..];
        let (v, _) = min_matching(d.len(), cols.len(), |r, c| t.transport(d[r], cols[c]).min(1 << 20) as i64);
        self.da_cache.insert(key, v);
        v
    }

    /// An admissible bound on the remaining cost of `cfg`, whose changeable
    /// cells hash to `lattice_hash` (the key of the part kept per lattice).
    /// Moves are counted over the
    /// relaxed move graph ([`crate::relaxed`]), which no lattice of the run
    /// can shorten: carrying a voxel from `d` to `a` takes at least the
    /// moves from a pose that can lift `d` to one that can fill `a`, and
    /// reaching work from a pose at least the moves to a pose that can do
    /// it. Every voxel still to remove needs a detach, an attach,
    /// a carry into its own empty cell (a min-cost matching, the carried
    /// voxels included) and a pick-up walk, from where an empty robot
    /// stands now or from an attach still to come, each used at most once
    /// (a second matching). Robots work in parallel and a step lasts as long
    /// as its slowest action, so the total work divided by the live robots
    /// bounds the cost; so does each carrying robot's own remaining work.
    /// (The planner uses no handoffs between live robots, so none shortens
    /// a carry.)
    pub fn lower_bound(&mut self, cfg: &Configuration, lattice_hash: u64) -> i64 {
        let w = self.w;
        let (wm, wd, wa, wt) = (w.moves as i64, w.detach as i64, w.attach as i64, w.take as i64);
        // On the stack: a heap allocation each was a twentieth of the
        // exact search's profile.
        let live: SmallVec<[&Robot; 8]> = cfg.robots().iter().filter(|r| !r.failed).collect();
        let base_key = bound_key(lattice_hash, live.len());
        let base = self.bound_base(cfg, lattice_hash, live.len());
        let relaxed = &*self.table.relaxed;
        let (d_left, a_left) = (&base.d_left, &base.a_left);
        let scaffolds = self.table.scaffolds(&cfg.lattice);
        if live.is_empty() {
            return if d_left.is_empty() && cfg.carried() == 0 && scaffolds == 0 { 0 } else { i64::MAX / 4 };
        }
        let (na, nd) = (a_left.len(), d_left.len());
        // The robots' poses as indices into the fields, found once each.
        let carriers: SmallVec<[Option<usize>; 8]> =
            live.iter().filter(|r| r.carrying).map(|r| relaxed.face(r.pose)).collect();
        let empties: SmallVec<[Option<usize>; 8]> =
            live.iter().filter(|r| !r.carrying).map(|r| relaxed.face(r.pose)).collect();
        // Moves: between a lift of voxel `d` and a filling of cell `a`
        // (indices into d_left, a_left), and from a robot's pose to either.
        let carry_m = &base.carry_moves;
        let carry_da = |d: usize, a: usize| carry_m[d * na + a];
        let to_a = |p: Option<usize>, a: usize| relaxed.to_assembly_at(a_left[a], p);
        let to_d = |p: Option<usize>, d: usize| relaxed.to_disassembly_at(d_left[d], p);
        // A scaffold standing is taken away and its voxel put into a cell
        // of the target: a detach and an attach that no other term counts.
        let mut work = (wd + wa) * (nd as i64 + scaffolds)
            + wa * carriers.len() as i64
            + (wt + wa) * cfg.robots().iter().filter(|r| r.failed && r.carrying).count() as i64;
        // Carries: every voxel still to remove and every carried one goes
        // into a distinct empty cell. Rows: the voxels (kept per lattice),
        // then the carriers.
        // The robots' rows are looked up once each (a pose's distances
        // cost more than the table's), then read as often as the solve needs.
        let mut rows = std::mem::take(&mut self.rows);
        rows.clear();
        rows.extend(carriers.iter().flat_map(|&p| (0..na).map(move |c| to_a(p, c))));
        let carry_cost = |r: usize, c: usize| if r < nd { carry_da(r, c) } else { rows[(r - nd) * na + c] };
        let carry = if nd + carriers.len() <= na {
            match carriers.len() {
                0 => base.carry_total,
                1 => base.carry.plus_one_row(base.carry_total, &base.carry_exits, |c| carry_cost(nd, c)),
                2 => {
                    let key = base_key ^ crate::hash::mix(0xCA_0000_0000 | face_key(carriers[0]));
                    self.pairs.two_rows(key, &base.carry, &carry_cost)
                }
                _ => self.scratch.complete_from(&base.carry, nd + carriers.len(), &carry_cost),
            }
        } else {
            min_matching(nd + carriers.len(), na, carry_cost).0
        };
        // Pick-ups: every voxel still to remove is lifted by a robot coming
        // either from where an empty robot stands now or from an attach
        // still to come, each at most once. Solved square, the other way
        // round: rows are the attaches (kept per lattice), then the live
        // robots; columns the voxels, then as many free columns as leave
        // it square. A carrier (not yet free to pick up) takes a free one.
        let pickup = if nd <= empties.len() + na {
            let at = rows.len();
            rows.extend(live.iter().flat_map(|r| {
                let face = relaxed.face(r.pose);
                (0..nd).map(move |c| if r.carrying { NONE } else { to_d(face, c) })
            }));
            let pickup_cost = |r: usize, c: usize| match (r.checked_sub(na), c < nd) {
                (_, false) => 0,
                (None, true) => carry_da(c, r),
                (Some(k), true) => rows[at + k * nd + c],
            };
            if live.len() == 1 {
                base.pickup.plus_one_row(base.pickup_total, &base.pickup_exits, |c| pickup_cost(na, c))
            } else if live.len() == 2 {
                let first = face_key(relaxed.face(live[0].pose)) | (live[0].carrying as u64) << 32;
                let key = base_key ^ crate::hash::mix(0x71_0000_0000_0000 | first);
                self.pairs.two_rows(key, &base.pickup, &pickup_cost)
            } else {
                self.scratch.complete_from(&base.pickup, na + live.len(), &pickup_cost)
            }
        } else {
            let cost = |r: usize, c: usize| {
                if c < empties.len() {
                    to_d(empties[c], r)
                } else {
                    carry_da(r, c - empties.len())
                }
            };
            min_matching(nd, empties.len() + na, cost).0
        };
        work += wm * (carry + pickup);
        let longest = (0..carriers.len())
            .map(|k| wa + wm * rows[k * na..(k + 1) * na].iter().copied().min().unwrap_or(0))
            .max()
            .unwrap_or(0);
        self.rows = rows;
        let n = live.len() as i64;
        ((work + n - 1) / n).max(longest)
    }

    /// The lattice's part of the bound: the voxels and cells left, and
    /// their rows of the two matchings solved, kept per lattice.
    fn bound_base(&mut self, cfg: &Configuration, lattice_hash: u64, live: usize) -> Rc<BoundBase> {
        let key = bound_key(lattice_hash, live);
        if let Some(b) = self.bound_cache.get(&key) {
            return b.clone();
        }
        let l = &cfg.lattice;
        let t = &self.table;
        let d_left: Vec<usize> = (0..t.d_cells.len()).filter(|&i| l.contains(t.d_cells[i])).collect();
        let a_left: Vec<usize> = (0..t.a_cells.len()).filter(|&i| !l.contains(t.a_cells[i])).collect();
        let (na, nd) = (a_left.len(), d_left.len());
        let relaxed = &*t.relaxed;
        let carry_moves: Vec<i64> =
            d_left.iter().flat_map(|&d| a_left.iter().map(move |&a| relaxed.carry(d, a))).collect();
        let carry_da = |d: usize, a: usize| carry_moves[d * na + a];
        let mut carry = Assignment::new(na);
        if nd <= na {
            for _ in 0..nd {
                carry.add_row(&carry_da);
            }
        }
        let mut pickup = Assignment::new(na + live);
        let pickup_base = |r: usize, c: usize| if c < nd { carry_da(c, r) } else { 0 };
        if nd <= na + live {
            for _ in 0..na {
                pickup.add_row(&pickup_base);
            }
        }
        if self.bound_bytes > BOUND_CACHE_BYTES {
            self.bound_cache.clear();
            self.bound_bytes = 0;
        }
        self.bound_bytes += 64 + 8 * (nd + na + nd * na) + carry.bytes() + pickup.bytes();
        // One robot's row then costs O(cells) per state (`plus_one_row`).
        let (carry_total, carry_exits) = (carry.cost(&carry_da), carry.exits(&carry_da));
        let (pickup_total, pickup_exits) = (pickup.cost(&pickup_base), pickup.exits(&pickup_base));
        self.bound_bytes += 8 * (carry_exits.len() + pickup_exits.len());
        let b = Rc::new(BoundBase {
            d_left,
            a_left,
            carry_moves,
            carry,
            carry_total,
            carry_exits,
            pickup,
            pickup_total,
            pickup_exits,
        });
        self.bound_cache.insert(key, b.clone());
        b
    }
}

/// The key of a lattice's bound base with `live` robots.
fn bound_key(lattice_hash: u64, live: usize) -> u64 {
    lattice_hash ^ crate::hash::mix(0xB0_0000 | live as u64)
}

/// A robot's pose index as part of a cache key.
fn face_key(face: Option<usize>) -> u64 {
    face.map_or(0, |f| f as u64 + 1)
}

/// Kept solutions with the first of two robots' rows added, for two
/// robots: the children of one expansion mostly share the first robot's
/// row (they differ in the second's action), so with it kept, each adds
/// only the second, in O(cells) ([`Assignment::plus_one_row`]), instead of
/// adding both rows to a copy of the lattice's solution. A few slots,
/// direct-mapped by key.
#[derive(Default)]
struct PairRows {
    slots: Vec<Option<OneMore>>,
}

/// A kept solution with one more row: its key, the solution, its cost and
/// its exits.
struct OneMore {
    key: u64,
    with: Assignment,
    total: i64,
    exits: Vec<i64>,
}

impl PairRows {
    const SLOTS: usize = 64;

    /// The optimum of `kept` plus its next two rows, costs by `cost`
    /// (`key` stands for `kept` and the first of the two).
    fn two_rows(&mut self, key: u64, kept: &Assignment, cost: &impl Fn(usize, usize) -> i64) -> i64 {
        if self.slots.is_empty() {
            self.slots.resize_with(Self::SLOTS, || None);
        }
        let slot = &mut self.slots[(key as usize) % Self::SLOTS];
        if slot.as_ref().is_none_or(|s| s.key != key) {
            let mut with = kept.clone();
            with.add_row(cost);
            let (total, exits) = (with.cost(cost), with.exits(cost));
            *slot = Some(OneMore { key, with, total, exits });
        }
        let one = slot.as_ref().expect("filled above");
        let last = one.with.rows();
        let v = one.with.plus_one_row(one.total, &one.exits, |c| cost(last, c));
        debug_assert_eq!(v, {
            let mut b = kept.clone();
            b.add_row(cost);
            b.add_row(cost);
            b.cost(cost)
        });
        v
    }
}

/// Bytes of kept bound bases before the cache starts over (a base holds a
/// matrix of voxels left by cells left: a KiB or so for tens of voxels).
const BOUND_CACHE_BYTES: usize = 256 << 20;

/// Stands for "no way" in the pick-up matching (as in [`crate::relaxed`]).
const NONE: i64 = 1 << 20;

/// What the admissible bound keeps per lattice.
#[derive(Debug)]
struct BoundBase {
    /// The disassembly voxels left (indices into the table's `d_cells`).
    d_left: Vec<usize>,
    /// The assembly cells left empty (indices into `a_cells`).
    a_left: Vec<usize>,
    /// Moves between lifting each voxel left and filling each cell left
    /// (`[d * a_left.len() + a]`), read many times per solve.
    carry_moves: Vec<i64>,
    /// The carry matching with the voxels' rows solved, its cost and its
    /// exits ([`Assignment::exits`]).
    carry: Assignment,
    carry_total: i64,
    carry_exits: Vec<i64>,
    /// The pick-up matching with the attaches' rows solved, likewise.
    pickup: Assignment,
    pickup_total: i64,
    pickup_exits: Vec<i64>,
}

/// [`start_bound`] where its tables fit in `memory` bytes (the relaxed
/// move graph's fields, one per cell to change over every pose of the
/// bounds, are most of it: 100 MB for a 30 x 30 x 2 slab shifted by 6);
/// `None` where they do not.
pub fn start_bound_within(
    scenario: &trellis_core::Scenario,
    start: &Configuration,
    w: Weights,
    memory: usize,
) -> Option<u64> {
    let changing = crate::hash::changeable(scenario, start).len();
    let fields = changing.saturating_mul(start.lattice.capacity()).saturating_mul(6 * 2);
    (fields <= memory).then(|| start_bound(scenario, start, w))
}

/// The admissible bound (see [`Heuristic::lower_bound`]) on the cost of
/// every plan from `start`.
pub fn start_bound(scenario: &trellis_core::Scenario, start: &Configuration, w: Weights) -> u64 {
    let zob = crate::hash::Zobrist::new(&start.lattice);
    // The hash only keys the bound's cache, which this one call fills.
    let lh = zob.lattice_hash(&start.lattice, &[]);
    let reach = Reach::new(scenario.rules().plane, 0);
    let mut lb = Heuristic::new(HeuristicKind::LowerBound, DistTable::new(scenario, start), w, reach);
    lb.lower_bound(start, lh).max(0) as u64
}
