//! The bundled scenarios load with the expected regions; every malformed
//! scenario under `tests/data/bad` is refused with an error naming the file
//! and the field.

use std::path::{Path, PathBuf};
use trellis_core::Scenario;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[test]
fn bundled_scenarios_have_the_studys_regions() {
    // (file, moved voxels, intersection, robots, plane set)
    let expected = [
        ("a-rectangle-rotation", 12, 9, 2, false),
        ("b-rectangle-translation", 25, 25, 4, false),
        ("c-sand-timer", 50, 4, 4, false),
        ("d-cube-translation", 144, 72, 5, false),
        ("test1-rotation-1robot-2dof", 12, 9, 1, true),
        ("test2-rotation-2robots-3dof", 12, 9, 2, false),
        ("test3-translation-2robots-2dof", 25, 25, 2, true),
        ("test4-translation-4robots-3dof", 25, 25, 4, false),
        ("test5-sand-timer-4robots-3dof", 50, 4, 4, false),
        ("test6-cube-3robots", 144, 72, 3, false),
        ("test7-cube-5robots", 144, 72, 5, false),
        ("slab-shift-60robots", 360, 1440, 60, false),
        ("slab-40x40x4-200robots", 1600, 4800, 200, false),
    ];
    let mut files: Vec<_> = std::fs::read_dir(repo().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert_eq!(files.len(), expected.len(), "every bundled scenario is listed here");
    for (name, moved, inter, robots, plane) in expected {
        let s = Scenario::load(&repo().join("scenarios").join(format!("{name}.toml"))).unwrap();
        let c = s.region_counts();
        assert_eq!(s.name, name);
        assert_eq!((c.assembly, c.disassembly, c.intersection), (moved, moved, inter), "{name}");
        assert_eq!(s.robots.len(), robots, "{name}");
        assert_eq!(s.plane.is_some(), plane, "{name}");
    }
}

#[test]
fn malformed_scenarios_are_refused_with_file_and_field() {
    // (file, fragment of the field, fragment of the message)
    let cases = [
        ("unknown-field", "colour", "unknown field `colour`"),
        ("wrong-type", "line 4", "invalid type"),
        ("unknown-shape", "pyramid", "unknown variant `pyramid`"),
        ("syntax-error", "line 1", "invalid basic string"),
        ("bad-direction", "normal", "unknown direction `+w`"),
        ("disconnected-target", "target", "not connected"),
        ("no-intersection", "target", "do not intersect"),
        ("not-conserved", "target", "not conserved"),
        ("carried-unbalanced", "target", "1 carried"),
        ("empty-shape", "initial", "shape is empty"),
        ("shape-outside-bounds", "target", "outside the bounds"),
        ("robot-covered-face", "robots[0].normal", "covered by a voxel"),
        ("robot-no-foot", "robots[0].foot", "no voxel at"),
        ("robots-share-body", "robots[1].foot", "shares body cell"),
        ("duplicate-id", "robots[1].id", "already used"),
        ("robot-outside-plane", "robots[0].normal", "outside plane xy"),
        ("robot-outside-bounds", "robots[0].foot", "outside the bounds"),
        ("too-many-robots", "robots.count", "free faces for 100 robots"),
        ("robot-count-past-memory", "robots.count", "free faces for 9223372036854775807 robots"),
        ("bounds-whole-i32-range", "bounds", "farther than"),
        ("cell-past-max-coord", "initial", "farther than"),
        ("no-robots", "robots", "no robots"),
        ("robots-inside-target", "target.robots", "`robots` is inside [target]"),
        ("bounds-inside-layers", "initial.*.bounds", "`bounds` is inside [initial.…]"),
        ("control-bytes", "line 2", "invalid key"),
    ];
    let dir = repo().join("core/tests/data/bad");
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), cases.len(), "every bad file is listed here");
    for (file, field, message) in cases {
        let path = dir.join(format!("{file}.toml"));
        let e = Scenario::load(&path).expect_err(file);
        assert!(e.source_name.ends_with(&format!("{file}.toml")), "{file}: {e}");
        assert!(e.field.contains(field), "{file}: field `{}` lacks `{field}`", e.field);
        assert!(e.message.contains(message), "{file}: message `{}` lacks `{message}`", e.message);
        assert!(!e.to_string().contains('\n'), "{file}: one line: {e}");
    }
}

#[test]
fn random_placement_is_seeded_and_valid() {
    let s = Scenario::load(&repo().join("scenarios/d-cube-translation.toml")).unwrap();
    let a = s.with_random_robots(7, 42).unwrap();
    let b = s.with_random_robots(7, 42).unwrap();
    let c = s.with_random_robots(7, 43).unwrap();
    assert_eq!(a.robots, b.robots);
    assert_ne!(a.robots, c.robots);
    assert_eq!(a.robots.len(), 7);
    let mut bodies: Vec<_> = a.robots.iter().map(|r| r.body()).collect();
    bodies.sort();
    bodies.dedup();
    assert_eq!(bodies.len(), 7);
    assert!(a.robots.iter().all(|r| r.pose.is_valid_in(&a.initial)));
}

#[test]
fn resolved_form_round_trips_through_json() {
    for f in ["c-sand-timer", "test1-rotation-1robot-2dof"] {
        let s = Scenario::load(&repo().join(format!("scenarios/{f}.toml"))).unwrap();
        let json = serde_json::to_string(&s.to_file()).unwrap();
        let back = Scenario::resolve(&serde_json::from_str(&json).unwrap()).unwrap();
        assert_eq!(back, s);
    }
}
