//! A map of another version is refused by name, before the rest of it is
//! decoded (a run of another protocol: `compiler_process.rs`).

use trellis_compiler::{compile, GradientMap, Ordering, MAP_VERSION};
use trellis_core::Scenario;

fn map() -> GradientMap {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/test3-translation-2robots-2dof.toml");
    compile(&Scenario::load(std::path::Path::new(path)).unwrap(), Ordering::Auto)
}

#[test]
fn a_map_round_trips() {
    let m = map();
    assert_eq!(GradientMap::from_bytes(&m.to_bytes()).as_ref(), Ok(&m));
}

#[test]
fn another_map_version_is_refused_whatever_follows() {
    let cfg = bincode::config::standard();
    let mut b = bincode::serde::encode_to_vec(MAP_VERSION + 1, cfg).unwrap();
    b.extend([0xff; 16]);
    let e = GradientMap::from_bytes(&b).unwrap_err();
    assert!(e.contains(&format!("map version {} is not supported", MAP_VERSION + 1)), "{e}");
}
