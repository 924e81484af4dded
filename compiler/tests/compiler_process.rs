//! The `compiler` binary refuses bad input before touching the network.

use std::process::Command;

#[test]
fn a_missing_scenario_is_named() {
    let out = Command::new(env!("CARGO_BIN_EXE_compiler")).args(["no/such/file.toml", "--run", "x"]).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no/such/file.toml"), "{err}");
}

#[test]
fn an_unknown_ordering_is_refused() {
    let out = Command::new(env!("CARGO_BIN_EXE_compiler")).args(["x.toml", "--ordering", "sideways"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("sideways"));
}

#[test]
fn a_map_served_for_another_protocol_is_refused_by_name() {
    use trellis_compiler::process::{map_reply, open_map_reply};
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/test3-translation-2robots-2dof.toml");
    let s = trellis_core::Scenario::load(std::path::Path::new(path)).unwrap();
    let m = trellis_compiler::compile(&s, trellis_compiler::Ordering::Auto);
    assert_eq!(open_map_reply(&map_reply(&m.to_bytes())).as_ref(), Ok(&m));
    let mut other = trellis_wire::encode(&(trellis_wire::PROTOCOL + 1));
    other.extend(m.to_bytes());
    let e = open_map_reply(&other).unwrap_err();
    assert!(
        e.contains(&format!("protocol {}, this build {}", trellis_wire::PROTOCOL + 1, trellis_wire::PROTOCOL)),
        "{e}"
    );
}
