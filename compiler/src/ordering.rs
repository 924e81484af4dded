//! The order of removals and additions: a rank per disassembly voxel and per
//! assembly cell (lower first). Robots enforce it locally: a voxel is
//! removed, or a cell filled, only when no lower-ranked one in view remains.
//!
//! - `frontier`: breadth-first distance from the intersection; removals from
//!   the far end inward, additions from the intersection outward.
//! - `skeleton`: inside-out along the shapes' distance transform; additions
//!   from the deepest cells of Γf (its skeleton) outward, removals from the
//!   surface of Γ0 inward.
//! - `frep`: values of a functional representation, the projection on the
//!   axis from the disassembly centroid to the assembly centroid.
//! - `safe` (Trellis's own): the frontier order repaired by a dry run, a
//!   depth-first search with backtracking for one robot that removes a
//!   voxel, fills a cell, and so on, lowest rank first; a removal keeps the
//!   structure connected and can be lifted out, and no choice strands a
//!   voxel or seals a cell still to fill. The ranks are the dry run's
//!   sequence. By construction it never disconnects the structure and never
//!   seals a cell that is still to be filled.
//! - `auto`: the first of safe, frontier, skeleton, frep whose dry run
//!   completes in rank order; above [`DRY_RUN_MAX_CELLS`] moved cells (a
//!   bound on memory, far above the bundled scenarios), frontier unchecked.

use crate::way::Way;
use rustc_hash::FxHashMap;
use trellis_core::bfs::{cell_hops, Bfs, UNSEEN};
use trellis_core::connectivity::connected_after_change;
use trellis_core::{Cell, Lattice, Pose, Scenario};

/// How ranks are computed.
#[derive(Clone, Copy, PartialEq, Eq, Debug, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "process", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Ordering {
    /// Breadth-first from the intersection.
    Frontier,
    /// Inside-out along the distance transform.
    Skeleton,
    /// Functional-representation values.
    Frep,
    /// Frontier repaired by a dry run: never disconnects, never seals.
    Safe,
    /// The first that passes the dry run.
    Auto,
}

/// Ranks of the cells that change.
#[derive(Clone, Debug, Default)]
pub struct Ranks {
    /// Removal rank of each disassembly voxel.
    pub remove: FxHashMap<Cell, u32>,
    /// Addition rank of each assembly cell.
    pub add: FxHashMap<Cell, u32>,
    /// The dry run's way of acting on each cell it moved (empty when the
    /// ranks were not checked by one; see [`crate::way`]).
    pub via: FxHashMap<Cell, Way>,
}

/// A dry run's sequence: the removals and the additions in the order made,
/// and the way each was made.
#[derive(Clone, Debug, Default)]
pub struct Sequence {
    /// The voxels removed, in order.
    pub removed: Vec<Cell>,
    /// The cells filled, in order.
    pub added: Vec<Cell>,
    /// How each was acted on.
    pub via: FxHashMap<Cell, Way>,
}

/// Hop distances over the cells of `s`'s bounds that are `inside`, from
/// `seeds`.
struct Hops {
    space: Lattice,
    search: Bfs<Cell>,
}

impl Hops {
    fn get(&self, c: Cell) -> Option<u32> {
        let k = self.search.dist(self.space.index(c)?);
        (k != UNSEEN).then_some(u32::from(k))
    }
}

fn bfs_from(s: &Scenario, seeds: impl Iterator<Item = Cell>, inside: impl Fn(Cell) -> bool) -> Hops {
    let space = Lattice::new(s.bounds);
    let mut search = Bfs::new();
    cell_hops(&mut search, &space, seeds, inside);
    Hops { space, search }
}

fn disassembly(s: &Scenario) -> Vec<Cell> {
    s.initial.iter().filter(|c| !s.target.contains(*c)).collect()
}

fn assembly(s: &Scenario) -> Vec<Cell> {
    s.target.iter().filter(|c| !s.initial.contains(*c)).collect()
}

fn frontier(s: &Scenario) -> Ranks {
    let inter = || s.initial.iter().filter(|c| s.target.contains(*c));
    let d0 = bfs_from(s, inter(), |c| s.initial.contains(c));
    let df = bfs_from(s, inter(), |c| s.target.contains(c));
    let max = disassembly(s).iter().map(|&c| d0.get(c).unwrap_or(0)).max().unwrap_or(0);
    Ranks {
        remove: disassembly(s).into_iter().map(|c| (c, max - d0.get(c).unwrap_or(max))).collect(),
        add: assembly(s).into_iter().map(|c| (c, df.get(c).unwrap_or(0))).collect(),
        via: FxHashMap::default(),
    }
}

fn skeleton(s: &Scenario) -> Ranks {
    // Depth: distance from the outside (cells next to a void cell have depth 0).
    let depth =
        |l: &Lattice| bfs_from(s, l.iter().filter(|c| c.neighbours().any(|n| !l.contains(n))), |c| l.contains(c));
    let d0 = depth(&s.initial);
    let df = depth(&s.target);
    let max = assembly(s).iter().map(|&c| df.get(c).expect("in the target")).max().unwrap_or(0);
    Ranks {
        remove: disassembly(s).into_iter().map(|c| (c, d0.get(c).expect("in the start"))).collect(),
        add: assembly(s).into_iter().map(|c| (c, max - df.get(c).expect("in the target"))).collect(),
        via: FxHashMap::default(),
    }
}

fn frep(s: &Scenario) -> Ranks {
    let centroid = |v: &[Cell]| {
        let n = v.len().max(1) as f64;
        let sum = v.iter().fold([0.0; 3], |a, c| [a[0] + c.x as f64, a[1] + c.y as f64, a[2] + c.z as f64]);
        sum.map(|x| x / n)
    };
    let (dv, av) = (disassembly(s), assembly(s));
    let (cd, ca) = (centroid(&dv), centroid(&av));
    let axis = [ca[0] - cd[0], ca[1] - cd[1], ca[2] - cd[2]];
    let proj = |c: &Cell| c.x as f64 * axis[0] + c.y as f64 * axis[1] + c.z as f64 * axis[2];
    let rank = |v: &[Cell], sign: f64| -> FxHashMap<Cell, u32> {
        let lo = v.iter().map(|c| sign * proj(c)).fold(f64::INFINITY, f64::min);
        v.iter().map(|c| (*c, (sign * proj(c) - lo).round().max(0.0) as u32)).collect()
    };
    // Remove first what is farthest from the assembly side; add first what is nearest the disassembly side.
    Ranks { remove: rank(&dv, 1.0), add: rank(&av, 1.0), via: FxHashMap::default() }
}

/// Whether some robot pose could lift `d` out of `l` (a neighbour voxel to
/// stand on, with its body cell and `d`'s lifting cell free).
fn liftable(l: &Lattice, d: Cell, plane: Option<trellis_core::Plane>) -> bool {
    Pose::acting_on(d, plane).any(|(_, p)| {
        l.contains(p.foot) && !l.contains(p.body()) && !l.contains(d.step(p.normal)) && l.bounds().contains(p.body())
    })
}

/// The way a robot could lift `x` out of `l` now (or lower it into `l`, if
/// `x` is already in it), the one that holds the least up: a foot that
/// stays rather than one still to remove, and body and lifting cells that
/// are never filled rather than cells still to fill (see [`crate::way`]:
/// the swarm keeps each way open until its work is done).
fn best_way(s: &Scenario, l: &Lattice, x: Cell) -> Option<Way> {
    let is_d = |c: Cell| s.initial.contains(c) && !s.target.contains(c);
    let is_a = |c: Cell| s.target.contains(c) && !s.initial.contains(c);
    let mut best: Option<(u8, Way)> = None;
    for (toward, p) in Pose::acting_on(x, s.plane) {
        let w = Way { toward, normal: p.normal };
        let (foot, body, lift) = (p.foot, w.body(x), w.lift(x));
        if !l.contains(foot) || l.contains(body) || l.contains(lift) || !l.bounds().contains(body) {
            continue;
        }
        let cost = 4 * is_d(foot) as u8 + is_a(body) as u8 + is_a(lift) as u8;
        if best.is_none_or(|(b, _)| cost < b) {
            best = Some((cost, w));
        }
    }
    best.map(|(_, w)| w)
}

/// Whether a robot could fill the empty cell `a` of `l` now.
fn fillable(l: &mut Lattice, a: Cell, plane: Option<trellis_core::Plane>) -> bool {
    if !a.neighbours().any(|n| l.contains(n)) {
        return false;
    }
    l.insert(a);
    let ok = liftable(l, a, plane);
    l.remove(a);
    ok
}

/// Whether the empty cell `b` can never be filled any more: every way to
/// lower a voxel into it needs a cell that is filled for good (filled now
/// and part of the target).
fn sealed(s: &Scenario, l: &Lattice, b: Cell) -> bool {
    let permanent = |c: Cell| l.contains(c) && s.target.contains(c);
    !Pose::acting_on(b, s.plane)
        .any(|(_, p)| s.target.contains(p.foot) && !permanent(p.body()) && !permanent(b.step(p.normal)))
}

/// Whether the voxel `e` can never be lifted out any more: every foot next
/// to it is gone, or every lifting path needs a cell filled for good.
fn stranded(s: &Scenario, l: &Lattice, e: Cell) -> bool {
    let permanent = |c: Cell| l.contains(c) && s.target.contains(c);
    !Pose::acting_on(e, s.plane)
        .any(|(_, p)| l.contains(p.foot) && !permanent(p.body()) && !permanent(e.step(p.normal)))
}

/// Above this many moved cells (removed plus added), `auto` takes the
/// frontier order without a dry run.
pub const DRY_RUN_MAX_CELLS: usize = 4_000_000;

/// How many states the dry run may visit before it gives up, beyond the
/// one state per moved cell that a run without backtracking needs.
pub const DRY_RUN_BUDGET: usize = 20_000;

/// The dry run: a single robot that carries one voxel at a time removes a
/// voxel, then fills a cell, and so on, taking the lowest-ranked possible
/// choice first and backtracking (depth first, visited lattices remembered)
/// when a choice leads to a state where nothing is possible. A removal must
/// keep the structure connected and be liftable; choices that strand a
/// voxel still to remove or seal a cell still to fill are never taken
/// (both are dead for good; `trellis_core::dead_end`, the planner's and the
/// robots' test, decides it together with the one-cell tests here). Among
/// cells of one base rank it prefers them `interleaved` (the swarm's
/// order; see [`dry_run_along_rows`] for the planner's). Returns the
/// removal and addition sequences, or why none was found within
/// [`DRY_RUN_BUDGET`] states more than cells to move.
pub fn dry_run(s: &Scenario, r: &Ranks) -> Result<Sequence, String> {
    dry_run_by(s, r, interleaved)
}

/// [`dry_run`] taking the cells of one base rank in plain cell order, so
/// that consecutive ranks are neighbours: the planner's bounded search
/// takes the next few in the sequence, which the interleaved order puts
/// far apart.
pub fn dry_run_along_rows(s: &Scenario, r: &Ranks) -> Result<Sequence, String> {
    dry_run_by(s, r, |_| (0, 0, 0))
}

fn dry_run_by(s: &Scenario, r: &Ranks, tie: fn(Cell) -> (i32, i32, i32)) -> Result<Sequence, String> {
    let mut d_all: Vec<Cell> = disassembly(s);
    let mut a_all: Vec<Cell> = assembly(s);
    d_all.sort_by_key(|c| (r.remove[c], tie(*c), *c));
    a_all.sort_by_key(|c| (r.add[c], tie(*c), *c));
    let carried = s.robots.iter().filter(|x| x.carrying).count();
    let mut l = s.initial.clone();
    // The path: (is a removal, index into d_all/a_all, the way). Choices are tried
    // lowest rank first and found lazily, so a state costs about the cells
    // skipped to reach its first possible choice, and backtracking resumes
    // after the choice undone.
    let dead_ends = trellis_core::dead_end::DeadEnds::new(s);
    let mut path: Vec<(bool, usize, Way)> = Vec::new();
    let mut seen: rustc_hash::FxHashSet<u64> = Default::default();
    let hash = |l: &Lattice| {
        use std::hash::{Hash, Hasher};
        let mut h = rustc_hash::FxHasher::default();
        l.hash(&mut h);
        h.finish()
    };
    let (mut removed, mut added) = (0usize, 0usize);
    let budget = DRY_RUN_BUDGET + d_all.len() + a_all.len();
    let mut visited = 0;
    let mut best = (0, 0);
    let mut from = 0;
    let (mut d_lo, mut a_lo) = (0usize, 0usize);
    loop {
        best = best.max((removed + added, removed));
        if removed == d_all.len() && added == a_all.len() {
            let seq = |rem: bool, all: &[Cell]| path.iter().filter(|p| p.0 == rem).map(|p| all[p.1]).collect();
            let via = path.iter().map(|&(rem, k, w)| (if rem { d_all[k] } else { a_all[k] }, w)).collect();
            return Ok(Sequence { removed: seq(true, &d_all), added: seq(false, &a_all), via });
        }
        visited += 1;
        if visited > budget {
            return Err(format!(
                "dry run gave up after {budget} states (got as far as {} removals and {} additions)",
                best.1,
                best.0 - best.1
            ));
        }
        // Fill a cell when a voxel is held, else remove one.
        let rem = !(carried + removed > added && added < a_all.len());
        // Every cell before these indices is done (removed, filled).
        while d_lo < d_all.len() && !l.contains(d_all[d_lo]) {
            d_lo += 1;
        }
        while a_lo < a_all.len() && l.contains(a_all[a_lo]) {
            a_lo += 1;
        }
        match next_choice(s, &dead_ends, &mut l, (&d_all, d_lo), (&a_all, a_lo), rem, from) {
            Some(k) => {
                let c = if rem { d_all[k] } else { a_all[k] };
                // A removal's way in the lattice before it, a filling's after.
                let before = if rem { best_way(s, &l, c) } else { None };
                apply(&mut l, rem, c);
                if !seen.insert(hash(&l)) {
                    undo(&mut l, rem, c);
                    from = k + 1;
                    continue;
                }
                let Some(w) = before.or_else(|| best_way(s, &l, c)) else {
                    unreachable!("a choice is only made when some way to act on it exists")
                };
                path.push((rem, k, w));
                if rem {
                    removed += 1;
                } else {
                    added += 1;
                }
                from = 0;
            }
            None => {
                let Some((rem, k, _)) = path.pop() else {
                    return Err(format!(
                        "no sequence for one robot: every choice dead-ends (got as far as {} removals and {} additions)",
                        best.1,
                        best.0 - best.1
                    ));
                };
                undo(&mut l, rem, if rem { d_all[k] } else { a_all[k] });
                if rem {
                    removed -= 1;
                    d_lo = d_lo.min(k);
                } else {
                    added -= 1;
                    a_lo = a_lo.min(k);
                }
                from = k + 1;
            }
        }
    }
}

/// The stride of the dry run's tie-break (see `interleaved`): cells of
/// one pass are this far apart, just past the robots'
/// [`ORDER_REACH`](crate::in_order::ORDER_REACH), so none waits for another; farther
/// apart, fewer cells of a region are in one pass, and fewer robots can
/// work at once.
pub const INTERLEAVE: i32 = 3;

/// The dry run's preference among cells of one base rank: by their place
/// in a block of [`INTERLEAVE`]³ cells first, so that the sequence visits
/// one cell of every block, then the next, and so on. Robots keep the order
/// only among cells within `ORDER_REACH` of each other, so
/// consecutive ranks far apart are work that many robots can do at once;
/// in plain cell order the sequence runs along rows, and every voxel waits
/// for its neighbour.
fn interleaved(c: Cell) -> (i32, i32, i32) {
    (c.x.rem_euclid(INTERLEAVE), c.y.rem_euclid(INTERLEAVE), c.z.rem_euclid(INTERLEAVE))
}

fn apply(l: &mut Lattice, removal: bool, c: Cell) {
    if removal {
        l.remove(c);
    } else {
        l.insert(c);
    }
}

fn undo(l: &mut Lattice, removal: bool, c: Cell) {
    apply(l, !removal, c);
}

/// The cells within two steps (L1) of `c`: the only ones whose `sealed` or
/// `stranded` can change when `c` does (both look at most two cells away),
/// so a choice is checked there instead of over every cell still to move,
/// which would make the dry run cubic in the cells moved.
fn near(c: Cell) -> impl Iterator<Item = Cell> {
    (-2..=2i32).flat_map(move |dx| {
        (-2..=2i32).flat_map(move |dy| {
            (-2..=2i32)
                .filter(move |dz| dx.abs() + dy.abs() + dz.abs() <= 2)
                .map(move |dz| Cell::new(c.x + dx, c.y + dy, c.z + dz))
        })
    })
}

fn is_present_disassembly(s: &Scenario, l: &Lattice, c: Cell) -> bool {
    l.contains(c) && s.initial.contains(c) && !s.target.contains(c)
}

fn is_empty_assembly(s: &Scenario, l: &Lattice, c: Cell) -> bool {
    !l.contains(c) && s.target.contains(c) && !s.initial.contains(c)
}

/// The first possible choice in `l` from index `from` on, in rank order: a
/// removal (index into `d_all`) when `removal`, else a fill (into `a_all`).
/// Every cell of `d_all` before `d_lo` is removed, every cell of `a_all`
/// before `a_lo` filled.
fn next_choice(
    s: &Scenario,
    dead_ends: &trellis_core::dead_end::DeadEnds,
    l: &mut Lattice,
    (d_all, d_lo): (&[Cell], usize),
    (a_all, a_lo): (&[Cell], usize),
    removal: bool,
    from: usize,
) -> Option<usize> {
    if removal {
        // After a removal some cell must still be fillable, if any is left.
        let any_fillable = |l: &mut Lattice| {
            a_lo == a_all.len() || a_all[a_lo..].iter().any(|&a| !l.contains(a) && fillable(l, a, s.plane))
        };
        (from.max(d_lo)..d_all.len()).find(|&k| {
            let d = d_all[k];
            if !l.contains(d) {
                return false;
            }
            l.remove(d);
            let ok = connected_after_change(l, &[d], &[]);
            l.insert(d);
            if !(ok && liftable(l, d, s.plane)) {
                return false;
            }
            l.remove(d);
            let dead = near(d).any(|c| is_present_disassembly(s, l, c) && stranded(s, l, c))
                || near(d).any(|c| is_empty_assembly(s, l, c) && sealed(s, l, c))
                // The cluster test as well: the one-cell tests above miss a
                // pair of voxels left on a wall, which no later step can
                // remove.
                || dead_ends.seals(l, &[d])
                || !any_fillable(l);
            l.insert(d);
            !dead
        })
    } else {
        (from.max(a_lo)..a_all.len()).find(|&k| {
            let a = a_all[k];
            if l.contains(a) || !fillable(l, a, s.plane) {
                return false;
            }
            l.insert(a);
            let dead = near(a).any(|c| c != a && is_empty_assembly(s, l, c) && sealed(s, l, c))
                || near(a).any(|c| is_present_disassembly(s, l, c) && stranded(s, l, c))
                || dead_ends.seals(l, &[a]);
            l.remove(a);
            !dead
        })
    }
}

/// Whether the dry run under ranks `r` respects them: every step took the
/// lowest remaining rank (then the order itself is deadlock-free for one robot).
fn respects(r: &Ranks, seq: &Sequence) -> bool {
    let (removed, added) = (&seq.removed, &seq.added);
    let mono = |seq: &[Cell], rank: &FxHashMap<Cell, u32>| {
        let mut min_left: Vec<u32> = seq.iter().map(|c| rank[c]).collect();
        for i in (0..min_left.len().saturating_sub(1)).rev() {
            min_left[i] = min_left[i].min(min_left[i + 1]);
        }
        seq.iter().enumerate().all(|(i, c)| rank[c] <= min_left[i])
    };
    mono(removed, &r.remove) && mono(added, &r.add)
}

/// The ranks of `ordering` for `s`, and the ordering actually used (for `auto`).
pub fn ranks(s: &Scenario, ordering: Ordering) -> (Ranks, Ordering) {
    match ordering {
        Ordering::Frontier => (frontier(s), ordering),
        Ordering::Skeleton => (skeleton(s), ordering),
        Ordering::Frep => (frep(s), ordering),
        Ordering::Safe => (safe(s), ordering),
        Ordering::Auto if disassembly(s).len() + assembly(s).len() > DRY_RUN_MAX_CELLS => {
            // The dry run costs about a scan of the moved cells per state it
            // visits, which is minutes for 100,000 voxels: large scenarios
            // get the frontier order unchecked.
            (frontier(s), Ordering::Frontier)
        }
        Ordering::Auto => {
            // Safe first: its ranks are a dry run's own sequence, one rank per
            // voxel, which a single robot with a window of one rank follows
            // exactly; the coarser orders leave ties a local view resolves
            // badly (the swarm can deadlock under frontier where it
            // completes under safe).
            // Safe's ranks are its dry run's own sequence, so when that dry
            // run succeeds they pass the check by construction, and are not
            // checked again (it would double the compile time).
            if let Some(r) = safe_sequence(s, dry_run) {
                return (r, Ordering::Safe);
            }
            for o in [Ordering::Frontier, Ordering::Skeleton, Ordering::Frep] {
                let (r, _) = ranks(s, o);
                if let Ok(seq) = dry_run(s, &r) {
                    if respects(&r, &seq) {
                        return (Ranks { via: seq.via, ..r }, o);
                    }
                }
            }
            (safe(s), Ordering::Safe)
        }
    }
}

/// Ranks taken from the dry run's own sequence, in groups of `GROUP`.
pub const GROUP: usize = 1;

fn safe(s: &Scenario) -> Ranks {
    safe_by(s, dry_run)
}

/// The `safe` ranks from the dry run along rows (see [`dry_run_along_rows`]).
pub fn safe_along_rows(s: &Scenario) -> Ranks {
    safe_by(s, dry_run_along_rows)
}

type DryRun = fn(&Scenario, &Ranks) -> Result<Sequence, String>;

fn safe_by(s: &Scenario, run: DryRun) -> Ranks {
    safe_sequence(s, run).unwrap_or_else(|| frontier(s))
}

/// The ranks of `run`'s sequence from the frontier order, if it finds one.
fn safe_sequence(s: &Scenario, run: DryRun) -> Option<Ranks> {
    let seq = run(s, &frontier(s)).ok()?;
    Some(Ranks {
        remove: seq.removed.iter().enumerate().map(|(i, c)| (*c, (i / GROUP) as u32)).collect(),
        add: seq.added.iter().enumerate().map(|(i, c)| (*c, (i / GROUP) as u32)).collect(),
        via: seq.via,
    })
}
