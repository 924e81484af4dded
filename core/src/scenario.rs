//! Scenario files: parsing, resolution into lattices and robots, and the
//! checks every scenario must pass before anything runs on it.

use crate::cell::{Cell, Dir, Plane};
use crate::config::Configuration;
use crate::connectivity::component_count;
use crate::lattice::{Bounds, Lattice};
use crate::region::{Region, RegionCounts};
use crate::robot::{Pose, Robot, RobotId};
use crate::shape::Shape;
use crate::step::Rules;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

/// How far the default bounds reach beyond the initial and target shapes.
pub const DEFAULT_MARGIN: i32 = 3;

/// How far from the origin a cell or a corner of the bounds may lie on any
/// axis: far inside `i32`, so that growing a box by a margin or a view
/// radius, and every difference of two coordinates, stays exact.
pub const MAX_COORD: i32 = 1 << 24;

/// The largest bounds volume accepted: 2^24 cells. A lattice is a bit a
/// cell (2 MiB), but a run keeps tables a cell or a face (the compiler's
/// fields, the searches' scratch, a connectivity check's marks), and a
/// scenario must not make any of them reach gigabytes; the largest
/// benchmarked bounds (the 100,000-voxel box's) are about 40 times
/// smaller.
pub const MAX_BOUNDS_VOLUME: usize = 1 << 24;

/// The largest scenario file read: 4 MiB. A shape that fits the cell
/// budget is a few lines (boxes, a layers grid); a longer file is refused
/// before it is parsed, since TOML's parser keeps the whole document.
pub const MAX_SCENARIO_BYTES: u64 = 4 << 20;

/// A scenario as written in a file (TOML) or a trace header (JSON).
#[derive(Clone, PartialEq, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Short name.
    pub name: String,
    /// One line on what it is.
    #[serde(default)]
    pub description: String,
    /// Restricts robots to a plane (two degrees of freedom).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plane: Option<Plane>,
    /// The space everything must stay in; default: the shapes' box grown by 3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounds: Option<Bounds>,
    /// Γ0.
    pub initial: Shape,
    /// Γf.
    pub target: Shape,
    /// The robots: a list, or a count placed at random.
    #[serde(default)]
    pub robots: RobotsSpec,
}

/// One robot of a scenario file.
#[derive(Clone, PartialEq, Eq, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Unique id.
    pub id: RobotId,
    /// The voxel it stands on.
    pub foot: Cell,
    /// The face it stands on.
    pub normal: Dir,
    /// Whether it starts with a voxel.
    #[serde(default)]
    pub carrying: bool,
}

/// The robots of a scenario file.
#[derive(Clone, PartialEq, Eq, Debug)]
pub enum RobotsSpec {
    /// Given one by one (`[[robots]]`).
    List(Vec<RobotSpec>),
    /// `robots = { count = N, seed = S }`: placed on distinct valid faces of Γ0.
    Random {
        /// How many.
        count: usize,
        /// The placement seed.
        seed: u64,
    },
}

impl Default for RobotsSpec {
    fn default() -> Self {
        RobotsSpec::List(Vec::new())
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RandomRobots {
    count: usize,
    #[serde(default)]
    seed: u64,
}

impl Serialize for RobotsSpec {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            RobotsSpec::List(v) => v.serialize(s),
            RobotsSpec::Random { count, seed } => RandomRobots { count: *count, seed: *seed }.serialize(s),
        }
    }
}

// A hand-written visitor rather than `#[serde(untagged)]`, so that a mistake
// inside one robot is reported as itself and not as "matched no variant".
impl<'de> Deserialize<'de> for RobotsSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = RobotsSpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a list of robots, or { count = N, seed = S }")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> Result<RobotsSpec, A::Error> {
                Vec::<RobotSpec>::deserialize(serde::de::value::SeqAccessDeserializer::new(seq)).map(RobotsSpec::List)
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<RobotsSpec, A::Error> {
                let r = RandomRobots::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
                Ok(RobotsSpec::Random { count: r.count, seed: r.seed })
            }
        }
        d.deserialize_any(V)
    }
}

/// A rejected scenario: which file, which field, what is wrong.
#[derive(Clone, PartialEq, Eq, Debug, thiserror::Error)]
pub struct ScenarioError {
    /// The file (or other source) it came from.
    pub source_name: String,
    /// The field, as a path such as `robots[2].foot`, or a line and column.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.source_name.is_empty() {
            write!(f, "{}: {}", self.field, self.message)
        } else {
            write!(f, "{}: {}: {}", self.source_name, self.field, self.message)
        }
    }
}

fn err(field: impl Into<String>, message: impl Into<String>) -> ScenarioError {
    ScenarioError { source_name: String::new(), field: field.into(), message: message.into() }
}

/// A resolved, checked scenario: the lattices, the robots, the rules.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct Scenario {
    /// Short name.
    pub name: String,
    /// One line on what it is.
    pub description: String,
    /// Restricts robots to a plane.
    pub plane: Option<Plane>,
    /// The bounds in force.
    pub bounds: Bounds,
    /// Γ0.
    pub initial: Lattice,
    /// Γf.
    pub target: Lattice,
    /// The robots, sorted by id.
    pub robots: Vec<Robot>,
}

impl Scenario {
    /// Loads and checks a TOML scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let name = path.display().to_string();
        let file_err = |message: String| ScenarioError { source_name: name.clone(), field: "file".into(), message };
        // At most one byte past the limit is read, whatever the file holds.
        let file = std::fs::File::open(path).map_err(|e| file_err(e.to_string()))?;
        let mut src = String::new();
        std::io::Read::read_to_string(&mut std::io::Read::take(file, MAX_SCENARIO_BYTES + 1), &mut src)
            .map_err(|e| file_err(e.to_string()))?;
        if src.len() as u64 > MAX_SCENARIO_BYTES {
            return Err(file_err(format!("past the limit of {MAX_SCENARIO_BYTES} bytes for a scenario file")));
        }
        Scenario::from_toml(&src, &name)
    }

    /// Parses and checks TOML scenario text; `source_name` names it in errors.
    pub fn from_toml(src: &str, source_name: &str) -> Result<Scenario, ScenarioError> {
        let with_source = |mut e: ScenarioError| {
            e.source_name = source_name.to_string();
            e
        };
        let file: ScenarioFile = toml::from_str(src).map_err(|e| {
            let e = misplaced_key(src).unwrap_or_else(|| toml_error(src, &e));
            with_source(e)
        })?;
        Scenario::resolve(&file).map_err(with_source)
    }

    /// Resolves shapes and robots and checks every docs/model.md rejection.
    pub fn resolve(f: &ScenarioFile) -> Result<Scenario, ScenarioError> {
        if f.name.trim().is_empty() {
            return Err(err("name", "must not be empty"));
        }
        let initial_cells = f.initial.cells().map_err(|m| err("initial", m))?;
        let target_cells = f.target.cells().map_err(|m| err("target", m))?;
        if initial_cells.is_empty() {
            return Err(err("initial", "shape is empty"));
        }
        if target_cells.is_empty() {
            return Err(err("target", "shape is empty"));
        }
        let shapes_box = Bounds::around(initial_cells.iter().chain(&target_cells).copied()).expect("non-empty");
        let far = |b: &Bounds| {
            [b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z].iter().any(|v| v.unsigned_abs() > MAX_COORD as u32)
        };
        for (field, cells) in [("initial", &initial_cells), ("target", &target_cells)] {
            if cells.iter().any(|c| far(&Bounds::new(*c, *c))) {
                return Err(err(field, format!("a cell lies farther than {MAX_COORD} from the origin on some axis")));
            }
        }
        let bounds = match f.bounds {
            Some(b) => {
                if !b.is_valid() {
                    return Err(err("bounds", format!("min {} is above max {} on some axis", b.min, b.max)));
                }
                if far(&b) {
                    return Err(err("bounds", format!("a corner lies farther than {MAX_COORD} from the origin")));
                }
                b
            }
            None => shapes_box.grown(DEFAULT_MARGIN),
        };
        if bounds.volume() > MAX_BOUNDS_VOLUME {
            return Err(err("bounds", format!("{} cells, past the limit of {MAX_BOUNDS_VOLUME}", bounds.volume())));
        }
        let initial = Lattice::from_cells(bounds, initial_cells.iter().copied())
            .map_err(|c| err("initial", format!("cell {c} is outside the bounds {}..{}", bounds.min, bounds.max)))?;
        let target = Lattice::from_cells(bounds, target_cells.iter().copied())
            .map_err(|c| err("target", format!("cell {c} is outside the bounds {}..{}", bounds.min, bounds.max)))?;
        for (field, l) in [("initial", &initial), ("target", &target)] {
            let k = component_count(l);
            if k != 1 {
                return Err(err(field, format!("shape is not connected ({k} separate pieces)")));
            }
        }
        let mut scenario = Scenario {
            name: f.name.clone(),
            description: f.description.clone(),
            plane: f.plane,
            bounds,
            initial,
            target,
            robots: Vec::new(),
        };
        let counts = scenario.region_counts();
        if counts.intersection == 0 {
            return Err(err("target", "initial and target do not intersect"));
        }
        scenario.robots = match &f.robots {
            RobotsSpec::List(list) => {
                list.iter().map(|r| Robot::new(r.id, Pose::new(r.foot, r.normal), r.carrying)).collect()
            }
            RobotsSpec::Random { count, seed } => {
                scenario.random_robots(*count, *seed).map_err(|m| err("robots.count", m))?
            }
        };
        scenario.check_robots()?;
        let carried = scenario.robots.iter().filter(|r| r.carrying).count();
        if counts.assembly != counts.disassembly + carried {
            return Err(err(
                "target",
                format!(
                    "voxel count is not conserved: {} assembly cells, but {} disassembly voxels + {carried} carried",
                    counts.assembly, counts.disassembly
                ),
            ));
        }
        if scenario.robots.is_empty() {
            return Err(err(
                "robots",
                "no robots: list them as [[robots]] tables, or write `robots = { count = N, seed = S }` \
                 above the first [table] header",
            ));
        }
        Ok(scenario)
    }

    /// Checks the robots: unique ids, valid poses inside the bounds and the
    /// plane, distinct body cells.
    fn check_robots(&mut self) -> Result<(), ScenarioError> {
        let mut bodies = rustc_hash::FxHashMap::default();
        let mut ids = rustc_hash::FxHashMap::default();
        for (k, r) in self.robots.iter().enumerate() {
            let f = |name: &str| format!("robots[{k}].{name}");
            if let Some(other) = ids.insert(r.id, k) {
                return Err(err(f("id"), format!("id {} is already used by robots[{other}]", r.id)));
            }
            if !self.bounds.contains(r.pose.foot) || !self.bounds.contains(r.body()) {
                return Err(err(
                    f("foot"),
                    format!("robot {} at {} {} is outside the bounds", r.id, r.pose.foot, r.pose.normal),
                ));
            }
            if !self.initial.contains(r.pose.foot) {
                return Err(err(
                    f("foot"),
                    format!("robot {}: no voxel at {} in the initial shape", r.id, r.pose.foot),
                ));
            }
            if self.initial.contains(r.body()) {
                return Err(err(
                    f("normal"),
                    format!("robot {}: face {} of {} is covered by a voxel", r.id, r.pose.normal, r.pose.foot),
                ));
            }
            if let Some(p) = self.plane {
                if !p.contains(r.pose.normal) {
                    return Err(err(
                        f("normal"),
                        format!("robot {}: normal {} is outside plane {}", r.id, r.pose.normal, p.as_str()),
                    ));
                }
            }
            if let Some(other) = bodies.insert(r.body(), k) {
                return Err(err(
                    f("foot"),
                    format!("robot {} shares body cell {} with robots[{other}]", r.id, r.body()),
                ));
            }
        }
        self.robots.sort_by_key(|r| r.id);
        Ok(())
    }

    /// Every valid face of Γ0 a robot could start on, in a fixed order.
    pub fn free_faces(&self) -> Vec<Pose> {
        let mut out = Vec::new();
        for c in self.initial.iter() {
            for n in Dir::ALL {
                let body = c.step(n);
                if !self.initial.contains(body)
                    && self.bounds.contains(body)
                    && self.plane.is_none_or(|p| p.contains(n))
                {
                    out.push(Pose::new(c, n));
                }
            }
        }
        out
    }

    /// `count` robots with ids `0..count` on distinct valid faces of Γ0, drawn
    /// with a ChaCha generator seeded by `seed`.
    pub fn random_robots(&self, count: usize, seed: u64) -> Result<Vec<Robot>, String> {
        let mut faces = self.free_faces();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        faces.shuffle(&mut rng);
        let mut used = rustc_hash::FxHashSet::default();
        // At most one robot per free face: a count past them fails below,
        // and must not size the vector first.
        let mut robots = Vec::with_capacity(count.min(faces.len()));
        for p in faces {
            if robots.len() == count {
                break;
            }
            if used.insert(p.body()) {
                robots.push(Robot::new(robots.len() as RobotId, p, false));
            }
        }
        if robots.len() < count {
            return Err(format!("only {} distinct free faces for {count} robots", robots.len()));
        }
        Ok(robots)
    }

    /// The same scenario with its robots replaced by `count` random ones
    /// (the `--robots N --placement-seed S` option). Voxels carried by the
    /// old robots are not carried any more, so a scenario whose balance
    /// needed them is rejected.
    pub fn with_random_robots(&self, count: usize, seed: u64) -> Result<Scenario, ScenarioError> {
        let mut f = self.to_file();
        f.robots = RobotsSpec::Random { count, seed };
        Scenario::resolve(&f)
    }

    /// The resolved form written into trace headers: cells listed, robots
    /// explicit, bounds always present.
    pub fn to_file(&self) -> ScenarioFile {
        ScenarioFile {
            name: self.name.clone(),
            description: self.description.clone(),
            plane: self.plane,
            bounds: Some(self.bounds),
            initial: Shape::Cells(self.initial.iter().collect()),
            target: Shape::Cells(self.target.iter().collect()),
            robots: RobotsSpec::List(
                self.robots
                    .iter()
                    .map(|r| RobotSpec { id: r.id, foot: r.pose.foot, normal: r.pose.normal, carrying: r.carrying })
                    .collect(),
            ),
        }
    }

    /// The configuration at t = 0.
    pub fn configuration(&self) -> Configuration {
        Configuration::new(self.initial.clone(), self.robots.clone())
    }

    /// The static step rules.
    pub fn rules(&self) -> Rules {
        Rules { plane: self.plane }
    }

    /// The region type of a cell.
    pub fn region(&self, c: Cell) -> Region {
        Region::classify(self.initial.contains(c), self.target.contains(c))
    }

    /// How many cells of each region.
    pub fn region_counts(&self) -> RegionCounts {
        RegionCounts::of(&self.initial, &self.target)
    }
}

/// The keys of a scenario's top level, which a shape never has.
const TOP_LEVEL_KEYS: [&str; 5] = ["name", "description", "plane", "bounds", "robots"];

/// A top-level key written after a shape's table header (`[target]`,
/// `[initial.layers]`), where TOML puts it inside that table: the mistake
/// behind most "wanted exactly 1 element" errors, said as itself.
fn misplaced_key(src: &str) -> Option<ScenarioError> {
    let doc: toml::Table = toml::from_str(src).ok()?;
    for shape in ["initial", "target"] {
        let Some(toml::Value::Table(t)) = doc.get(shape) else { continue };
        // A key may sit in the shape's table or one level down (`[target.layers]`).
        let inner = t.values().filter_map(|v| v.as_table().map(|x| (true, x)));
        for (deep, table) in std::iter::once((false, t)).chain(inner) {
            if let Some(key) = TOP_LEVEL_KEYS.iter().find(|k| table.contains_key(**k)) {
                let field = if deep { format!("{shape}.*.{key}") } else { format!("{shape}.{key}") };
                let table_name = if deep { format!("[{shape}.…]") } else { format!("[{shape}]") };
                return Some(err(
                    field,
                    format!(
                        "`{key}` is inside {table_name}: a key written after a table header belongs to that \
                         table; put `{key} = ...` above the first [table] header"
                    ),
                ));
            }
        }
    }
    None
}

/// Turns a TOML error into a one-line error naming the line, column and key.
fn toml_error(src: &str, e: &toml::de::Error) -> ScenarioError {
    let message = e.message().trim().replace('\n', " ");
    let Some(span) = e.span() else {
        return err("file", message);
    };
    let start = span.start.min(src.len());
    let line_no = src[..start].matches('\n').count() + 1;
    let line_start = src[..start].rfind('\n').map_or(0, |i| i + 1);
    let col = src[line_start..start].chars().count() + 1;
    let line = src[line_start..].lines().next().unwrap_or("").trim();
    let key = line.split('=').next().unwrap_or("").trim();
    let field = if key.is_empty() || key.len() > 60 {
        format!("line {line_no}, column {col}")
    } else {
        format!("line {line_no}, column {col} (`{key}`)")
    };
    err(field, message)
}
