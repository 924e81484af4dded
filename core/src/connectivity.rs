//! 6-connectivity of the lattice: a full check for scenarios and validation,
//! and the incremental check that every step needs (rule 8).
//!
//! The incremental check rests on one fact: if `S` is connected and `E` is `S`
//! with the voxels `D` removed and `A` added, then `E` is connected when, for
//! every adjacency cluster `K` of `D`, the voxels of `E` next to `K` are
//! connected in `E`, and every added voxel touches a surviving voxel of `S`
//! (any path of `S` crosses a cluster of `D` from one of its neighbours to
//! another). So a removal is first checked inside a small window around its
//! cluster, which settles the common case in a few hundred cell visits. When
//! the window cannot reconnect the neighbours, a bounded search floods from
//! every neighbour at once, one cell per flood in turn, merging floods that
//! meet: it stops as soon as they are all merged (connected) or one flood runs
//! dry (that piece is cut off), so it costs about the size of the smaller
//! piece, never a flood of the whole lattice when a small piece breaks off.

use crate::cell::Cell;
use crate::lattice::{Bounds, Lattice};
use rustc_hash::FxHashMap;
use std::collections::VecDeque;

/// How far around a removed cluster the local check looks.
pub const LOCAL_RADIUS: i32 = 2;

/// Whether the whole lattice is one 6-connected component (an empty lattice is).
pub fn is_connected(l: &Lattice) -> bool {
    component_count(l) <= 1
}

/// Number of 6-connected components.
///
/// A depth-first flood with a bit per cell rather than
/// [`crate::bfs::Bfs`]: it asks only whether a cell is reached, never how
/// far, and a bit per cell is a thirty-second of the search's words over a lattice's
/// capacity.
pub fn component_count(l: &Lattice) -> usize {
    let mut seen = vec![0u64; l.capacity().div_ceil(64)];
    let mut stack = Vec::new();
    let mut comps = 0;
    for c in l.iter() {
        let i = l.index(c).expect("lattice cells are in bounds");
        if seen[i >> 6] >> (i & 63) & 1 == 1 {
            continue;
        }
        comps += 1;
        seen[i >> 6] |= 1 << (i & 63);
        stack.push(c);
        while let Some(p) = stack.pop() {
            for n in p.neighbours() {
                if let Some(j) = l.index(n) {
                    if l.contains_index(j) && seen[j >> 6] >> (j & 63) & 1 == 0 {
                        seen[j >> 6] |= 1 << (j & 63);
                        stack.push(n);
                    }
                }
            }
        }
    }
    comps
}

/// Whether `e` is connected, given that `e` with `added` taken out and
/// `removed` put back was connected. `e` is the lattice after the change.
pub fn connected_after_change(e: &Lattice, removed: &[Cell], added: &[Cell]) -> bool {
    if e.is_empty() {
        return true;
    }
    if local_check(e, removed, added) {
        return true;
    }
    global_check(e, removed, added)
}

/// Whether `e` (a lattice after `removed` was taken out of a connected
/// one) is proven connected within a window of radius 2 around the
/// removed voxels: false means "not proven", not "disconnected". For a
/// robot's check over its view, where the rest of the lattice is unknown.
pub fn proven_connected_nearby(e: &Lattice, removed: &[Cell]) -> bool {
    local_check(e, removed, &[])
}

fn in_list(list: &[Cell], c: Cell) -> bool {
    list.contains(&c)
}

/// The local proof of connectivity; false means "not proven", not "disconnected".
fn local_check(e: &Lattice, removed: &[Cell], added: &[Cell]) -> bool {
    // Every added voxel must touch a voxel that was already there.
    for &a in added {
        if !a.neighbours().any(|n| e.contains(n) && !in_list(added, n)) {
            return false;
        }
    }
    let mut done = vec![false; removed.len()];
    let mut cluster = Vec::new();
    for start in 0..removed.len() {
        if done[start] {
            continue;
        }
        // Gather the adjacency cluster of removed cells containing `start`.
        cluster.clear();
        cluster.push(removed[start]);
        done[start] = true;
        let mut k = 0;
        while k < cluster.len() {
            let c = cluster[k];
            for (j, &r) in removed.iter().enumerate() {
                if !done[j] && r.is_adjacent(c) {
                    done[j] = true;
                    cluster.push(r);
                }
            }
            k += 1;
        }
        let seeds: Vec<Cell> = cluster.iter().flat_map(|c| c.neighbours()).filter(|&n| e.contains(n)).collect();
        if seeds.len() <= 1 {
            continue;
        }
        let window = Bounds::around(cluster.iter().copied()).expect("cluster is non-empty").grown(LOCAL_RADIUS);
        if !window_connects(e, &window, &seeds) {
            return false;
        }
    }
    true
}

/// Whether every seed is reached from the first by a path of `e` inside `window`.
/// A flood over the window alone (a few hundred cells), not
/// [`crate::bfs::Bfs`], whose scratch spans the lattice's bounds: this runs
/// for every robot's check of a removal over its view.
fn window_connects(e: &Lattice, window: &Bounds, seeds: &[Cell]) -> bool {
    let d = window.dims();
    let idx = |c: Cell| {
        (c.x - window.min.x) as usize
            + (c.y - window.min.y) as usize * d[0]
            + (c.z - window.min.z) as usize * d[0] * d[1]
    };
    let mut seen = vec![false; window.volume()];
    let mut missing: Vec<Cell> = seeds[1..].to_vec();
    missing.sort_unstable();
    missing.dedup();
    missing.retain(|&c| c != seeds[0]);
    let mut stack = vec![seeds[0]];
    seen[idx(seeds[0])] = true;
    while let Some(p) = stack.pop() {
        for n in p.neighbours() {
            if window.contains(n) && e.contains(n) {
                let i = idx(n);
                if !seen[i] {
                    seen[i] = true;
                    if let Ok(pos) = missing.binary_search(&n) {
                        missing.remove(pos);
                        if missing.is_empty() {
                            return true;
                        }
                    }
                    stack.push(n);
                }
            }
        }
    }
    missing.is_empty()
}

/// The bounded search: floods from every seed in turn until all floods merge
/// (true) or one runs dry while others remain (false).
///
/// Written out rather than with [`crate::bfs::Bfs`]: it runs one queue per
/// seed, in turn, merging queues as floods meet, so that it ends as soon
/// as the smallest part is cut off or all have met; a single breadth-first
/// order would flood the whole structure before telling either.
fn global_check(e: &Lattice, removed: &[Cell], added: &[Cell]) -> bool {
    let mut seeds: Vec<usize> = removed
        .iter()
        .flat_map(|c| c.neighbours())
        .chain(added.iter().copied())
        .filter_map(|n| e.index(n).filter(|&i| e.contains_index(i)))
        .collect();
    // The anchor: some surviving old voxel, so that the old part of the
    // structure has a seed even when no removal touches it.
    if !seeds.iter().any(|&i| !in_list(added, e.cell_of(i))) {
        if let Some(c) = e.iter().find(|c| !in_list(added, *c)) {
            seeds.push(e.index(c).expect("in bounds"));
        }
    }
    seeds.sort_unstable();
    seeds.dedup();
    if seeds.len() <= 1 {
        return true;
    }
    let n = seeds.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    let mut owner: FxHashMap<usize, usize> = FxHashMap::default();
    let mut queues: Vec<VecDeque<usize>> = Vec::with_capacity(n);
    for (g, &s) in seeds.iter().enumerate() {
        owner.insert(s, g);
        queues.push(VecDeque::from([s]));
    }
    let mut roots = n;
    loop {
        let mut progressed = false;
        for g in 0..n {
            if find(&mut parent, g) != g {
                continue;
            }
            let Some(i) = queues[g].pop_front() else {
                // This flood has run dry with others still apart: cut off.
                return false;
            };
            progressed = true;
            let c = e.cell_of(i);
            for nb in c.neighbours() {
                let Some(j) = e.index(nb) else { continue };
                if !e.contains_index(j) {
                    continue;
                }
                match owner.get(&j) {
                    None => {
                        owner.insert(j, g);
                        let r = find(&mut parent, g);
                        queues[r].push_back(j);
                    }
                    Some(&h) => {
                        let (a, b) = (find(&mut parent, g), find(&mut parent, h));
                        if a != b {
                            // Merge the smaller queue into the larger.
                            let (keep, gone) = if queues[a].len() >= queues[b].len() { (a, b) } else { (b, a) };
                            let moved = std::mem::take(&mut queues[gone]);
                            queues[keep].extend(moved);
                            parent[gone] = keep;
                            roots -= 1;
                            if roots == 1 {
                                return true;
                            }
                        }
                    }
                }
            }
        }
        if !progressed {
            return roots == 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lat(cells: &[[i32; 3]]) -> Lattice {
        let b = Bounds::new(Cell::new(-5, -5, -5), Cell::new(10, 10, 10));
        Lattice::from_cells(b, cells.iter().map(|&c| Cell::from(c))).unwrap()
    }

    #[test]
    fn full_check_counts_components() {
        assert!(is_connected(&lat(&[[0, 0, 0], [1, 0, 0], [1, 1, 0]])));
        assert_eq!(component_count(&lat(&[[0, 0, 0], [2, 0, 0]])), 2);
        assert!(!is_connected(&lat(&[[0, 0, 0], [1, 1, 0]])));
    }

    #[test]
    fn removing_a_bridge_disconnects() {
        let mut e = lat(&[[0, 0, 0], [1, 0, 0], [2, 0, 0]]);
        e.remove(Cell::new(1, 0, 0));
        assert!(!connected_after_change(&e, &[Cell::new(1, 0, 0)], &[]));
    }

    #[test]
    fn removing_from_a_ring_stays_connected_through_the_far_side() {
        // A 6x6 ring: the two neighbours of a removed voxel meet only far away.
        let mut cells = Vec::new();
        for i in 0..6 {
            cells.extend([[i, 0, 0], [i, 5, 0], [0, i, 0], [5, i, 0]]);
        }
        let mut e = lat(&cells);
        e.remove(Cell::new(3, 0, 0));
        assert!(!local_check(&e, &[Cell::new(3, 0, 0)], &[]));
        assert!(connected_after_change(&e, &[Cell::new(3, 0, 0)], &[]));
        // A second cut on the far side splits the ring.
        e.remove(Cell::new(3, 5, 0));
        assert!(!connected_after_change(&e, &[Cell::new(3, 0, 0), Cell::new(3, 5, 0)], &[]));
    }

    #[test]
    fn an_added_voxel_can_bridge_a_removal() {
        // Remove the middle of a line while adding a bypass over it.
        let mut e = lat(&[[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [2, 1, 0]]);
        e.remove(Cell::new(1, 0, 0));
        e.insert(Cell::new(1, 1, 0));
        assert!(connected_after_change(&e, &[Cell::new(1, 0, 0)], &[Cell::new(1, 1, 0)]));
    }

    #[test]
    fn an_isolated_addition_is_caught() {
        let mut e = lat(&[[0, 0, 0], [1, 0, 0]]);
        e.insert(Cell::new(5, 5, 5));
        assert!(!connected_after_change(&e, &[], &[Cell::new(5, 5, 5)]));
    }
}
