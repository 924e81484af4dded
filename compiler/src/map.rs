//! The gradient-field map: plain data, versioned, with a compact wire form.

use crate::fields::{face_bfs, face_bfs_relaxed, intersection, union, FAR};
use crate::ordering::{ranks, Ordering};
use crate::potential::{potential, DEFAULT_RADIUS};
use crate::way::Way;
use serde::{Deserialize, Serialize};
use trellis_core::{Bounds, Cell, Lattice, Pose, Scenario};

/// The map format version (8: the protocol version left to the reply that
/// serves the map; 7: the robots' ids; 5: the number of robots, the size
/// of the order's first window; 4: the dry run's ways, `crate::way`).
pub const MAP_VERSION: u32 = 8;

/// "No rank": the cell neither is removed nor added.
pub use trellis_core::front::NO_RANK;

/// What the compiler hands every robot.
#[derive(Clone, PartialEq, Debug, Serialize, Deserialize)]
pub struct GradientMap {
    /// [`MAP_VERSION`].
    pub version: u32,
    /// Hash of the resolved scenario the map was compiled from.
    pub scenario_hash: u64,
    /// The scenario's name.
    pub name: String,
    /// The bounds every dense array covers.
    pub bounds: Bounds,
    /// The ordering used (after `auto` chose).
    pub ordering: Ordering,
    /// The scenario's plane, if robots are restricted to one.
    pub plane: Option<trellis_core::Plane>,
    /// Per face: moves to the nearest face next to a disassembly voxel.
    pub to_d: Vec<u16>,
    /// Per face: moves to the nearest face next to an assembly cell.
    pub to_a: Vec<u16>,
    /// Per face of an intersection voxel: the study's potential Φ.
    pub phi: Vec<f32>,
    /// Per cell: removal rank (disassembly) or [`NO_RANK`].
    pub remove_rank: Vec<u32>,
    /// Per cell: addition rank (assembly) or [`NO_RANK`].
    pub add_rank: Vec<u32>,
    /// Per cell: 0 void, 1 assembly, 2 disassembly, 3 intersection.
    pub region: Vec<u8>,
    /// Per cell: the dry run's way of acting on it ([`Way::encode`]); all
    /// 0 when the order was not checked by a dry run.
    pub via: Vec<u8>,
    /// Whether the order comes with the dry run's ways (every moved cell
    /// has one then; see [`crate::way`]).
    pub ways: bool,
    /// The scenario's robots at the start: the order's window starts at
    /// one piece of work each (see [`trellis_core::front::Front`]).
    pub robots: u32,
    /// The ids of the run's robots, sorted: a fact about any other robot
    /// (a failed robot a digest names) is about no robot of the run.
    pub robot_ids: Vec<trellis_core::RobotId>,
}

/// FNV-1a over the resolved scenario's JSON: the map's version tag.
pub fn scenario_hash(s: &Scenario) -> u64 {
    let bytes = serde_json::to_vec(&s.to_file()).expect("scenarios serialise");
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ *b as u64).wrapping_mul(0x0100_0000_01b3))
}

impl GradientMap {
    /// Compiles `s`.
    pub fn build(s: &Scenario, ordering: Ordering) -> Self {
        // The order (its dry run) and the fields do not depend on each
        // other, and take similar times on large structures: one core each.
        std::thread::scope(|scope| {
            let order = scope.spawn(|| ranks(s, ordering));
            Self::build_with(s, move || order.join().expect("the order's dry run does not panic"))
        })
    }

    /// [`GradientMap::build`], the order coming from `order` once the
    /// fields are done.
    fn build_with(s: &Scenario, order: impl FnOnce() -> (crate::ordering::Ranks, Ordering)) -> Self {
        let u = union(s);
        let is_d = |c: Cell| s.initial.contains(c) && !s.target.contains(c);
        let is_a = |c: Cell| s.target.contains(c) && !s.initial.contains(c);
        let near = |p: Pose, f: &dyn Fn(Cell) -> bool| p.directions(None).any(|d| f(p.foot.step(d)));
        // Fields over the start, the end and the union, whichever is shorter:
        // a robot may stand on faces that exist in only one of them.
        let fixed = intersection(s);
        let field = |f: &dyn Fn(Cell) -> bool| {
            let mut best = face_bfs(&u, s.plane, |p| near(p, f));
            for l in [&s.initial, &s.target] {
                for (b, x) in best.iter_mut().zip(face_bfs(l, s.plane, |p| near(p, f))) {
                    *b = (*b).min(x);
                }
            }
            // Faces of intermediate lattices only: the relaxed distance, one
            // move dearer so that known faces are preferred on a tie.
            for (b, x) in best.iter_mut().zip(face_bfs_relaxed(&u, &fixed, s.plane, |p| near(p, f))) {
                if *b == FAR && x != FAR {
                    *b = x.saturating_add(1);
                }
            }
            best
        };
        let to_d = field(&is_d);
        let to_a = field(&is_a);
        let charges: Vec<(Cell, f32)> = u
            .iter()
            .filter_map(|c| {
                if is_a(c) {
                    Some((c, 1.0))
                } else if is_d(c) {
                    Some((c, -1.0))
                } else {
                    None
                }
            })
            .collect();
        let inter = |c: Cell| s.initial.contains(c) && s.target.contains(c);
        let phi = potential(&u, &charges, inter, DEFAULT_RADIUS);
        let (r, used) = order();
        let grid = Lattice::new(s.bounds);
        let cells = grid.capacity();
        let mut remove_rank = vec![NO_RANK; cells];
        let mut add_rank = vec![NO_RANK; cells];
        let mut region = vec![0u8; cells];
        for (i, slot) in region.iter_mut().enumerate() {
            let c = grid.cell_of(i);
            // 0 void, 1 assembly, 2 disassembly, 3 intersection.
            *slot = s.initial.contains(c) as u8 * 2 + s.target.contains(c) as u8;
        }
        for (c, k) in r.remove {
            remove_rank[grid.index(c).expect("in bounds")] = k;
        }
        for (c, k) in r.add {
            add_rank[grid.index(c).expect("in bounds")] = k;
        }
        let ways = !r.via.is_empty();
        let mut via = vec![0u8; cells];
        for (c, w) in r.via {
            via[grid.index(c).expect("in bounds")] = Way::encode(Some(w));
        }
        GradientMap {
            version: MAP_VERSION,
            scenario_hash: scenario_hash(s),
            name: s.name.clone(),
            bounds: s.bounds,
            ordering: used,
            plane: s.plane,
            to_d,
            to_a,
            phi,
            remove_rank,
            add_rank,
            region,
            via,
            ways,
            robots: s.robots.len() as u32,
            robot_ids: s.robots.iter().map(|r| r.id).collect(),
        }
    }

    #[inline]
    fn cell_index(&self, c: Cell) -> Option<usize> {
        if !self.bounds.contains(c) {
            return None;
        }
        let d = self.bounds.dims();
        let m = self.bounds.min;
        Some((c.x - m.x) as usize + (c.y - m.y) as usize * d[0] + (c.z - m.z) as usize * d[0] * d[1])
    }

    #[inline]
    fn face(&self, p: Pose) -> Option<usize> {
        self.cell_index(p.foot).map(|i| i * 6 + p.normal.index())
    }

    /// Moves from face `p` to the disassembly front (`FAR` if unknown).
    #[inline]
    pub fn to_disassembly(&self, p: Pose) -> u16 {
        self.face(p).map_or(FAR, |i| self.to_d[i])
    }

    /// Moves from face `p` to the assembly front.
    #[inline]
    pub fn to_assembly(&self, p: Pose) -> u16 {
        self.face(p).map_or(FAR, |i| self.to_a[i])
    }

    /// Φ at face `p` (0 off the intersection).
    #[inline]
    pub fn potential(&self, p: Pose) -> f32 {
        self.face(p).map_or(0.0, |i| self.phi[i])
    }

    /// The removal rank of `c` ([`NO_RANK`] if it is not removed).
    #[inline]
    pub fn remove_rank(&self, c: Cell) -> u32 {
        self.cell_index(c).map_or(NO_RANK, |i| self.remove_rank[i])
    }

    /// The addition rank of `c` ([`NO_RANK`] if it is not added).
    #[inline]
    pub fn add_rank(&self, c: Cell) -> u32 {
        self.cell_index(c).map_or(NO_RANK, |i| self.add_rank[i])
    }

    /// The dry run's way of acting on `c`, if the order was checked by one.
    #[inline]
    pub fn way(&self, c: Cell) -> Option<Way> {
        self.cell_index(c).and_then(|i| Way::decode(self.via[i]))
    }

    /// Whether `c` is to be removed.
    #[inline]
    pub fn is_disassembly(&self, c: Cell) -> bool {
        self.cell_index(c).is_some_and(|i| self.region[i] == 2)
    }

    /// Whether `c` is in both the initial and the target shape.
    #[inline]
    pub fn is_intersection(&self, c: Cell) -> bool {
        self.cell_index(c).is_some_and(|i| self.region[i] == 3)
    }

    /// Whether `c` is to be filled.
    #[inline]
    pub fn is_assembly(&self, c: Cell) -> bool {
        self.cell_index(c).is_some_and(|i| self.region[i] == 1)
    }

    /// The compact wire form (bincode 2, standard configuration).
    pub fn to_bytes(&self) -> Vec<u8> {
        bincode::serde::encode_to_vec(self, bincode::config::standard()).expect("maps encode")
    }

    /// Decodes the wire form (at most 1 GiB). The version, its first
    /// field, is checked before the rest is decoded, which another version
    /// may lay out otherwise.
    pub fn from_bytes(b: &[u8]) -> Result<Self, String> {
        let cfg = bincode::config::standard().with_limit::<{ 1 << 30 }>();
        let (version, _): (u32, usize) = bincode::serde::decode_from_slice(b, cfg).map_err(|e| e.to_string())?;
        if version != MAP_VERSION {
            return Err(format!("map version {version} is not supported (expected {MAP_VERSION})"));
        }
        let (m, used): (GradientMap, usize) = bincode::serde::decode_from_slice(b, cfg).map_err(|e| e.to_string())?;
        if used != b.len() {
            return Err(format!("{} bytes left over after the map's {used}", b.len() - used));
        }
        Ok(m)
    }
}

/// The map's regions, as the dead-end test reads them.
impl trellis_core::dead_end::Regions for GradientMap {
    fn is_disassembly(&self, c: Cell) -> bool {
        GradientMap::is_disassembly(self, c)
    }

    fn is_assembly(&self, c: Cell) -> bool {
        GradientMap::is_assembly(self, c)
    }

    fn plane(&self) -> Option<trellis_core::Plane> {
        self.plane
    }
}
