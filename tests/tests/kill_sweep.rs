//! A `kill -9` at any moment of a binary's start-up never blocks a later run in the same
//! namespace (a kill during service creation used to make every later run fail with
//! "HangsInCreation", for good).
//!
//! Kills each binary at 0..100 ms after its start, in one namespace; then a normal pipeline in
//! that namespace classifies every window, says nothing from iceoryx2 on stderr, and leaves
//! nothing behind.
//!
//! Its own test binary, so it runs alone: beside the signal storms of `signals.rs` (hundreds
//! of start-ups in other namespaces at once, on 2 loaded cores) the inspector started after the
//! sweep once exited before its ready line, in about 20 runs; the failure message now carries
//! that inspector's stderr.

use std::process::Stdio;
use std::time::Duration;

use lateral_line_tests::{
    Namespace, Proc, assert_clean, json_results, start_classifier, start_inspector,
};

/// One binary's start-up, killed `ms` milliseconds after it was started.
fn kill_after(ns: &Namespace, binary: &str, args: &[&str], ms: u64) {
    let mut child = ns
        .command(binary, args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("starting {binary}: {e}"));
    std::thread::sleep(Duration::from_millis(ms));
    let _ = child.kill();
    let _ = child.wait();
}

#[test]
fn a_kill_at_any_moment_of_start_up_never_blocks_a_later_run() {
    let ns = Namespace::new("kill-sweep");
    for ms in (0..=100).step_by(2) {
        kill_after(&ns, "classifier", &["run", "--quiet"], ms);
        kill_after(&ns, "sim-publisher", &["stream", "--quiet"], ms);
        kill_after(&ns, "inspector", &["--plain"], ms);
    }
    // Files of a node killed while it was being created count as abandoned once a second old
    // (docs/pipeline.md, "Cleanup").
    std::thread::sleep(Duration::from_millis(1200));
    let mut inspector = start_inspector(&ns, &["--json", "--results", "3"]);
    let mut classifier = start_classifier(&ns, &["--quiet"]);
    let args = ["stream", "--rate", "1000", "--wakes", "3", "--seed", "22"];
    let mut publisher = Proc::spawn("sim-publisher", ns.command("sim-publisher", &args));
    publisher.wait_ok();
    inspector.wait_ok();
    classifier.terminate_ok();
    assert_eq!(json_results(&inspector).len(), 3);
    for proc in [&publisher, &classifier, &inspector] {
        let err = proc.stderr_text();
        assert!(!err.contains("[W]") && !err.contains("[E]"), "{err}");
    }
    assert_clean(&ns);
}
