//! The inspector's command line as a user meets it: help names the subcommands, and a bad
//! argument is one line on stderr with exit status 2, before anything starts.
//!
//! Also why this file exists at all: an integration test makes `cargo test` build the
//! `inspector` binary (`target/<profile>/inspector`) in the test build, with its features, so
//! the end-to-end tests (`tests/`) start that binary instead of building it again.

use std::process::{Command, Output};

fn inspector(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_inspector"))
        .args(args)
        .output()
        .expect("inspector runs")
}

#[test]
fn help_names_the_subcommands() {
    let out = inspector(&["--help"]);
    assert!(out.status.success(), "{out:?}");
    let help = String::from_utf8_lossy(&out.stdout);
    for command in ["demo", "latency", "throughput"] {
        assert!(
            help.lines().any(|l| l.trim_start().starts_with(command)),
            "{command} missing from\n{help}"
        );
    }
}

#[test]
fn bad_arguments_are_one_line_and_exit_2() {
    for args in [
        &["--bogus"][..],
        &["latency", "--windows", "0"],
        &["--plain", "--json"],
    ] {
        let out = inspector(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.starts_with("inspector: "), "{args:?}: {stderr}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}
