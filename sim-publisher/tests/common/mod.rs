//! What the command-line tests of `sim-publisher` share: running the binary of this build.

use std::process::{Command, Output};

/// Runs `sim-publisher` with `args`, capturing both streams.
pub fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sim-publisher"))
        .args(args)
        .output()
        .expect("binary runs")
}

/// The standard output of a run that must succeed.
pub fn stdout(args: &[&str]) -> String {
    let out = run(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}
