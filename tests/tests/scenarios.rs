//! Scenarios and recordings with the real binaries.
//!
//! - `bad_scenario_files_are_refused_in_one_line_and_publish_nothing`: malformed, incomplete,
//!   out-of-range, endless and missing scenario files exit 2 with one stderr line, and the refused
//!   publisher never created a service (no iceoryx2 file of its namespace exists).

use lateral_line_tests::{Namespace, assert_clean};

fn write(dir: &std::path::Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write scenario");
    path.display().to_string()
}

#[test]
fn bad_scenario_files_are_refused_in_one_line_and_publish_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let files = [
        write(dir.path(), "toml.toml", "[[segment]\nwake = \"vk\""),
        write(dir.path(), "empty.toml", "seed = 1\n"),
        write(
            dir.path(),
            "missing.toml",
            "[[segment]]\nwake = \"vk\"\nduration = 10",
        ),
        write(
            dir.path(),
            "range.toml",
            "[[segment]]\nwake = \"2p\"\np = -0.803\nx0 = 9\ny0 = 0\ns = 1\nduration = 10",
        ),
        write(
            dir.path(),
            "kind.toml",
            "[[segment]]\nwake = \"shark\"\nduration = 10",
        ),
        "/dev/zero".to_string(),
        dir.path().join("absent.toml").display().to_string(),
    ];
    for file in &files {
        let ns = Namespace::new("bad-scenario");
        let out = ns
            .command(
                "sim-publisher",
                &["stream", "--max-rate", "--scenario", file],
            )
            .output()
            .expect("sim-publisher");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{file}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{file}: {stderr}");
        assert!(stderr.contains("--scenario"), "{file}: {stderr}");
        assert!(out.stdout.is_empty(), "{file}: published something");
        assert_clean(&ns);
    }
}
