//! The `robot-agent` binary refuses bad options before touching the network.

use std::process::Command;

#[test]
fn a_bad_run_name_is_refused_clearly() {
    let out = Command::new(env!("CARGO_BIN_EXE_robot-agent")).args(["--run", "a/b", "--robot", "0"]).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("run name `a/b`"), "{err}");
}

#[test]
fn a_robot_id_is_required() {
    let out = Command::new(env!("CARGO_BIN_EXE_robot-agent")).args(["--run", "x"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--robot"));
}
