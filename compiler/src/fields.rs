//! Distance fields over faces: breadth-first distances, over the move graph
//! of the union Γ0 ∪ Γf, from the faces where a robot can detach a
//! disassembly voxel or attach into an assembly cell. The union is the
//! largest structure there will ever be, so every face a robot can stand on
//! during the run has a value; faces over cells that are not there yet are
//! simply never reached by a real move.

use trellis_core::bfs::Bfs;
use trellis_core::{Cell, Dir, Lattice, Pose, Scenario};

/// "Unreachable" in a distance field.
pub use trellis_core::front::FAR;

/// The union lattice of a scenario.
pub fn union(s: &Scenario) -> Lattice {
    let mut u = s.initial.clone();
    for c in s.target.iter() {
        u.insert(c);
    }
    u
}

/// The intersection of a scenario (the voxels that stay for good).
pub fn intersection(s: &Scenario) -> Lattice {
    let mut l = s.initial.clone();
    for c in s.initial.iter() {
        if !s.target.contains(c) {
            l.remove(c);
        }
    }
    l
}

/// Multi-source BFS over the faces of `u` (moves treated as reversible),
/// from every face `p` for which `source(p)` holds.
pub fn face_bfs(u: &Lattice, plane: Option<trellis_core::Plane>, source: impl Fn(Pose) -> bool) -> Vec<u16> {
    let sources = every_face(u).filter(|&p| source(p));
    face_bfs_from(u, plane, sources, &[])
}

/// [`face_bfs`] from the faces `sources` (those not valid in `u` are
/// skipped): when the sources are few and known, as the live guide's are,
/// finding them by testing every face of the lattice cost more than the
/// search itself. No face with its body cell in `obstacles` (sorted) is
/// entered: the live guide's way around failed robots.
pub fn face_bfs_from(
    u: &Lattice,
    plane: Option<trellis_core::Plane>,
    sources: impl Iterator<Item = Pose>,
    obstacles: &[Cell],
) -> Vec<u16> {
    debug_assert!(obstacles.is_sorted());
    let clear = |p: Pose| obstacles.is_empty() || obstacles.binary_search(&p.body()).is_err();
    let valid = |p: Pose| {
        p.is_valid_in(u) && u.bounds().contains(p.body()) && plane.is_none_or(|pl| pl.contains(p.normal)) && clear(p)
    };
    // Distances are propagated along forward moves from the sources: the
    // move graph of a fixed lattice is symmetric but at concave corners, so
    // this is the distance to the sources up to those corners, which is all
    // a gradient needs.
    // A move from a valid face lands on a valid one but for the bounds:
    // a concave move keeps the body, a flat one puts it into the cell the
    // move found empty, a convex one into the cell in front, found empty
    // too; and the normal stays in the plane. So only the bounds are left
    // to check (two lattice reads fewer per move, in the search that is
    // a large part of a swarm step).
    let next_valid = |p: Pose| u.bounds().contains(p.body()) && clear(p);
    bfs(u, plane, &valid, &next_valid, sources, |p, d, out| out(p.moved(d, u).0))
}

/// Every face of `u`'s voxels.
fn every_face(u: &Lattice) -> impl Iterator<Item = Pose> + '_ {
    u.iter().flat_map(|c| Dir::ALL.into_iter().map(move |n| Pose::new(c, n)))
}

/// Multi-source BFS over every face that can exist at some point of the
/// run: the foot a cell of the union `u`, the body any cell outside the
/// intersection `fixed` (such a cell may be empty at some time), and every
/// move that some intermediate lattice allows (concave, flat and convex
/// alike). This over-approximates the move graph of every intermediate
/// lattice, whose faces the fields over the start, the end and the union
/// do not all cover; the map uses it only where those fields are `FAR`.
pub fn face_bfs_relaxed(
    u: &Lattice,
    fixed: &Lattice,
    plane: Option<trellis_core::Plane>,
    source: impl Fn(Pose) -> bool,
) -> Vec<u16> {
    let valid = |p: Pose| {
        u.bounds().contains(p.foot)
            && u.contains(p.foot)
            && !fixed.contains(p.body())
            && u.bounds().contains(p.body())
            && plane.is_none_or(|pl| pl.contains(p.normal))
    };
    let sources = every_face(u).filter(|&p| source(p));
    bfs(u, plane, &valid, &valid, sources, |p, d, out| p.landings(d).into_iter().for_each(&mut *out))
}

/// The BFS both fields share: from the `sources` that are `valid` faces of
/// `u`, along the tangent moves that `next` hands to its callback (not in
/// a `Vec`: an allocation per move was a tenth of a swarm step) to the
/// faces that are `next_valid`.
fn bfs(
    u: &Lattice,
    plane: Option<trellis_core::Plane>,
    valid: &dyn Fn(Pose) -> bool,
    next_valid: &dyn Fn(Pose) -> bool,
    sources: impl Iterator<Item = Pose>,
    next: impl Fn(Pose, Dir, &mut dyn FnMut(Pose)),
) -> Vec<u16> {
    let mut search = Bfs::new();
    search.begin(u.pose_capacity());
    for p in sources.filter(|&p| valid(p)) {
        search.source(u.pose_index(p).expect("in bounds"), p, 0);
    }
    search.run_all(|p, _, f| {
        for d in p.directions(plane) {
            next(p, d, &mut |np| {
                if next_valid(np) {
                    f.push(u.pose_index(np).expect("in bounds"), np);
                }
            });
        }
    });
    search.into_distances()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_search_goes_around_an_obstacle_and_never_through_it() {
        let mut l = Lattice::new(trellis_core::Bounds::new(Cell::new(-1, -2, -2), Cell::new(5, 2, 2)));
        for x in 0..5 {
            l.insert(Cell::new(x, 0, 0));
        }
        let top = |x: i32| Pose::new(Cell::new(x, 0, 0), Dir::PosZ);
        let at = |d: &[u16], p: Pose| d[l.pose_index(p).expect("in bounds")];
        let open = face_bfs_from(&l, None, std::iter::once(top(0)), &[]);
        assert_eq!(at(&open, top(4)), 4);
        // A failed robot on top of the middle voxel: the way along the top
        // goes over a side face instead (1, 2 and 3 on +y: two moves more).
        let blocked = face_bfs_from(&l, None, std::iter::once(top(0)), &[top(2).body()]);
        assert_eq!(at(&blocked, top(2)), FAR);
        assert_eq!(at(&blocked, top(4)), 6);
    }
}
