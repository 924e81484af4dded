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
