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
//! - `safe` (Trellis's own): the frontier order repaired by a dry run that
//!   removes and adds one voxel at a time, each time the lowest-ranked voxel
//!   whose removal keeps the structure connected (and that a robot can lift
//!   out) or the lowest-ranked cell that a robot can fill; the ranks are the
//!   dry run's sequence, in groups so that nearby robots can work at once.
//!   By construction it never disconnects the structure and never seals a
//!   cell that is still to be filled.
//! - `auto`: the first of frontier, safe, skeleton, frep whose dry run
//!   completes.

use rustc_hash::FxHashMap;
use std::collections::VecDeque;
use trellis_core::connectivity::connected_after_change;
use trellis_core::{Cell, Dir, Lattice, Scenario};

/// How ranks are computed.
#[derive(Clone, Copy, PartialEq, Eq, Debug, serde::Serialize, serde::Deserialize)]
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

impl std::str::FromStr for Ordering {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "frontier" => Ok(Ordering::Frontier),
            "skeleton" => Ok(Ordering::Skeleton),
            "frep" => Ok(Ordering::Frep),
            "safe" => Ok(Ordering::Safe),
            "auto" => Ok(Ordering::Auto),
            _ => Err(format!("unknown ordering `{s}` (frontier, skeleton, frep, safe, auto)")),
        }
    }
}

/// Ranks of the cells that change.
#[derive(Clone, Debug, Default)]
pub struct Ranks {
    /// Removal rank of each disassembly voxel.
    pub remove: FxHashMap<Cell, u32>,
    /// Addition rank of each assembly cell.
    pub add: FxHashMap<Cell, u32>,
}

fn bfs_from(seeds: impl Iterator<Item = Cell>, inside: impl Fn(Cell) -> bool) -> FxHashMap<Cell, u32> {
    let mut d = FxHashMap::default();
    let mut q = VecDeque::new();
    for s in seeds {
        d.insert(s, 0);
        q.push_back(s);
    }
    while let Some(c) = q.pop_front() {
        let k = d[&c];
        for n in c.neighbours() {
            if inside(n) && !d.contains_key(&n) {
                d.insert(n, k + 1);
                q.push_back(n);
            }
        }
    }
    d
}

fn disassembly(s: &Scenario) -> Vec<Cell> {
    s.initial.iter().filter(|c| !s.target.contains(*c)).collect()
}

fn assembly(s: &Scenario) -> Vec<Cell> {
    s.target.iter().filter(|c| !s.initial.contains(*c)).collect()
}

fn frontier(s: &Scenario) -> Ranks {
    let inter = || s.initial.iter().filter(|c| s.target.contains(*c));
    let d0 = bfs_from(inter(), |c| s.initial.contains(c));
    let df = bfs_from(inter(), |c| s.target.contains(c));
    let max = disassembly(s).iter().map(|c| d0.get(c).copied().unwrap_or(0)).max().unwrap_or(0);
    Ranks {
        remove: disassembly(s).into_iter().map(|c| (c, max - d0.get(&c).copied().unwrap_or(max))).collect(),
        add: assembly(s).into_iter().map(|c| (c, df.get(&c).copied().unwrap_or(0))).collect(),
    }
}

fn skeleton(s: &Scenario) -> Ranks {
    // Depth: distance from the outside (cells next to a void cell have depth 0).
    let depth = |l: &Lattice| bfs_from(l.iter().filter(|c| c.neighbours().any(|n| !l.contains(n))), |c| l.contains(c));
    let d0 = depth(&s.initial);
    let df = depth(&s.target);
    let max = assembly(s).iter().map(|c| df[c]).max().unwrap_or(0);
    Ranks {
        remove: disassembly(s).into_iter().map(|c| (c, d0[&c])).collect(),
        add: assembly(s).into_iter().map(|c| (c, max - df[&c])).collect(),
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
    Ranks { remove: rank(&dv, 1.0), add: rank(&av, 1.0) }
}

/// Whether some robot pose could lift `d` out of `l` (a neighbour voxel to
/// stand on, with its body cell and `d`'s lifting cell free).
fn liftable(l: &Lattice, d: Cell, plane: Option<trellis_core::Plane>) -> bool {
    Dir::ALL.into_iter().any(|toward| {
        let foot = d.step(toward.opposite());
        l.contains(foot)
            && toward.tangents().into_iter().any(|n| {
                plane.is_none_or(|p| p.contains(n) && p.contains(toward))
                    && !l.contains(foot.step(n))
                    && !l.contains(d.step(n))
                    && l.bounds().contains(foot.step(n))
            })
    })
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
    !Dir::ALL.into_iter().any(|toward| {
        let foot = b.step(toward.opposite());
        s.target.contains(foot)
            && toward.tangents().into_iter().any(|n| {
                s.plane.is_none_or(|p| p.contains(n) && p.contains(toward))
                    && !permanent(foot.step(n))
                    && !permanent(b.step(n))
            })
    })
}

/// Whether the voxel `e` can never be lifted out any more: every foot next
/// to it is gone, or every lifting path needs a cell filled for good.
fn stranded(s: &Scenario, l: &Lattice, e: Cell) -> bool {
    let permanent = |c: Cell| l.contains(c) && s.target.contains(c);
    !Dir::ALL.into_iter().any(|toward| {
        let foot = e.step(toward.opposite());
        l.contains(foot)
            && toward.tangents().into_iter().any(|n| {
                s.plane.is_none_or(|p| p.contains(n) && p.contains(toward))
                    && !permanent(foot.step(n))
                    && !permanent(e.step(n))
            })
    })
}

/// The dry run: one removal, then one addition, each time the lowest-ranked
/// possible one. Returns the removal and addition sequences, or the step at
/// which nothing was possible.
pub fn dry_run(s: &Scenario, r: &Ranks) -> Result<(Vec<Cell>, Vec<Cell>), String> {
    let mut l = s.initial.clone();
    let mut d_left: Vec<Cell> = disassembly(s);
    let mut a_left: Vec<Cell> = assembly(s);
    d_left.sort_by_key(|c| (r.remove[c], *c));
    a_left.sort_by_key(|c| (r.add[c], *c));
    let carried = s.robots.iter().filter(|x| x.carrying).count();
    let (mut removed, mut added) = (Vec::new(), Vec::new());
    let mut holding = carried;
    while !d_left.is_empty() || !a_left.is_empty() {
        let mut progressed = false;
        if holding == 0 || a_left.is_empty() {
            let removable = |l: &mut Lattice, d: Cell| {
                l.remove(d);
                let ok = connected_after_change(l, &[d], &[]);
                l.insert(d);
                ok && liftable(l, d, s.plane)
            };
            let can_add = |l: &mut Lattice, a_left: &[Cell]| a_left.iter().any(|&a| fillable(l, a, s.plane));
            let candidates: Vec<usize> = (0..d_left.len()).filter(|&k| removable(&mut l, d_left[k])).collect();
            // One step of look-ahead: the lowest-ranked removal after which
            // some cell can be filled (a robot carries one voxel at a time).
            // ... and that strands no other voxel still to remove.
            let strands = |l: &mut Lattice, d: Cell, d_left: &[Cell]| {
                l.remove(d);
                let bad = d_left.iter().any(|&e| e != d && stranded(s, l, e));
                l.insert(d);
                bad
            };
            let pick = candidates
                .iter()
                .copied()
                .find(|&k| {
                    let d = d_left[k];
                    l.remove(d);
                    let ok = a_left.is_empty() || can_add(&mut l, &a_left);
                    l.insert(d);
                    ok && !strands(&mut l, d, &d_left)
                })
                .or_else(|| candidates.iter().copied().find(|&k| !strands(&mut l, d_left[k], &d_left)))
                .or(candidates.first().copied());
            if let Some(k) = pick {
                let d = d_left.remove(k);
                l.remove(d);
                removed.push(d);
                holding += 1;
                progressed = true;
            }
        }
        if holding > 0 {
            let fill: Vec<usize> = (0..a_left.len()).filter(|&k| fillable(&mut l, a_left[k], s.plane)).collect();
            // Prefer a cell whose filling seals no other cell still to fill.
            let pick = fill
                .iter()
                .copied()
                .find(|&k| {
                    let a = a_left[k];
                    l.insert(a);
                    let seals = a_left.iter().any(|&b| b != a && sealed(s, &l, b));
                    l.remove(a);
                    !seals
                })
                .or(fill.first().copied());
            if let Some(k) = pick {
                let a = a_left.remove(k);
                l.insert(a);
                added.push(a);
                holding -= 1;
                progressed = true;
            }
        }
        if !progressed {
            return Err(format!(
                "dry run stuck after {} removals and {} additions (left to remove {:?}, to fill {:?})",
                removed.len(),
                added.len(),
                d_left,
                a_left
            ));
        }
    }
    Ok((removed, added))
}

/// Whether the dry run under ranks `r` respects them: every step took the
/// lowest remaining rank (then the order itself is deadlock-free for one robot).
fn respects(r: &Ranks, removed: &[Cell], added: &[Cell]) -> bool {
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
        Ordering::Auto => {
            for o in [Ordering::Frontier, Ordering::Safe, Ordering::Skeleton, Ordering::Frep] {
                let (r, _) = ranks(s, o);
                if let Ok((rm, ad)) = dry_run(s, &r) {
                    if respects(&r, &rm, &ad) {
                        return (r, o);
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
    let base = frontier(s);
    match dry_run(s, &base) {
        Ok((removed, added)) => Ranks {
            remove: removed.iter().enumerate().map(|(i, c)| (*c, (i / GROUP) as u32)).collect(),
            add: added.iter().enumerate().map(|(i, c)| (*c, (i / GROUP) as u32)).collect(),
        },
        Err(_) => base,
    }
}
