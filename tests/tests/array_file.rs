//! `classifier file --array` on what `sim-publisher signal --channels lateral-line` writes,
//! with the real binaries: the one-line answer and its JSON twin, a dead or stuck channel
//! named and left out, and refusals in one line (other channels, a single-sensor library, a
//! short file).

use std::path::Path;
use std::process::Command;

use lateral_line_tests::bin;

fn signal(dir: &Path, name: &str, args: &[&str]) -> std::path::PathBuf {
    let out = Command::new(bin("sim-publisher"))
        .arg("signal")
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let path = dir.join(name);
    std::fs::write(&path, out.stdout).unwrap();
    path
}

fn classify(args: &[&str], files: &[&Path]) -> std::process::Output {
    Command::new(bin("classifier"))
        .args(["file", "--array"])
        .args(args)
        .args(files)
        .output()
        .unwrap()
}

/// The value after `key=` in a text line, and the interval after it when there is one.
fn value(line: &str, key: &str) -> (String, Option<(f64, f64)>) {
    let rest = &line[line.find(&format!(" {key}=")).unwrap() + key.len() + 2..];
    let v = rest.split(' ').next().unwrap().to_string();
    let after = &rest[v.len()..];
    let interval = after.strip_prefix(" [").map(|s| {
        let inner = &s[..s.find(']').unwrap()];
        let (lo, hi) = inner.split_once(',').unwrap();
        (lo.parse().unwrap(), hi.parse().unwrap())
    });
    (v, interval)
}

/// Rewrites one column of a CSV with `f`.
fn with_column(src: &Path, dst: &Path, column: usize, f: impl Fn(&str) -> String) {
    let text = std::fs::read_to_string(src).unwrap();
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        let mut cells: Vec<String> = line.split(',').map(str::to_string).collect();
        if i > 0 {
            cells[column] = f(&cells[column]);
        }
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    std::fs::write(dst, out).unwrap();
}

#[test]
fn lateral_line_csv_gets_one_line_with_estimates_and_faults() {
    let dir = tempfile::tempdir().unwrap();
    let wake = signal(
        dir.path(),
        "vk.csv",
        &[
            "--wake",
            "vk",
            "--gamma",
            "0.6",
            "--h",
            "0.2",
            "--yaw",
            "5",
            "--channels",
            "lateral-line",
            "--noise-snr",
            "40",
        ],
    );
    let out = classify(&[], &[&wake]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let line = text.trim_end();
    assert_eq!(text.lines().count(), 1);
    assert!(
        line.starts_with(&format!("{} label=", wake.display())),
        "{line}"
    );
    let (votes, _) = value(line, "votes");
    let (v, k) = votes.split_once('/').unwrap();
    assert!(
        v.parse::<u32>().unwrap() <= k.parse::<u32>().unwrap(),
        "{line}"
    );
    let (side, _) = value(line, "side");
    assert!(side == "below" || side == "above", "{line}");
    for key in ["h", "yaw", "strength"] {
        let (x, interval) = value(line, key);
        let x: f64 = x.parse().unwrap();
        let (lo, hi) = interval.unwrap_or_else(|| panic!("{key} has no interval: {line}"));
        assert!(lo <= x && x <= hi, "{key}: {line}");
    }
    assert!(!line.contains("faults="), "{line}");
    let json = classify(&["--json"], &[&wake]);
    let v: serde_json::Value =
        serde_json::from_str(String::from_utf8(json.stdout).unwrap().trim()).unwrap();
    assert_eq!(v["label"].as_str().unwrap(), value(line, "label").0);
    assert_eq!(v["side"].as_str().unwrap(), side);
    assert_eq!(
        v["votes"].as_u64().unwrap(),
        votes.split_once('/').unwrap().0.parse::<u64>().unwrap()
    );
    // How sure: a probability of the label chosen, answered or not.
    let confidence = v["confidence"].as_f64().unwrap();
    assert!(confidence > 0.0 && confidence <= 1.0, "{v}");

    // u:0.8:lower (column 3) dead, p:0.5:0.8:upper (column 10) stuck: both named.
    let dead = dir.path().join("dead.csv");
    with_column(&wake, &dead, 3, |_| "0.125".into());
    let stuck = dir.path().join("stuck.csv");
    with_column(&dead, &stuck, 10, |_| "NaN".into());
    let out = classify(&[], &[&stuck]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = String::from_utf8(out.stdout).unwrap();
    assert!(
        line.trim_end()
            .ends_with(" faults=u:0.8:lower:dead,p:0.5:0.8:upper:stuck"),
        "{line}"
    );
}

#[test]
fn other_channels_libraries_and_short_files_are_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let two = signal(
        dir.path(),
        "two.csv",
        &[
            "--wake",
            "vk",
            "--gamma",
            "0.4",
            "--channels",
            "u:0.5:lower,u:0.2:lower",
        ],
    );
    let out = classify(&[], &[&two]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("the library's channels are t,u:0.2:lower,"),
        "{err}"
    );
    assert_eq!(
        err.lines().count(),
        2,
        "one line for the file, one summary: {err}"
    );
    let field = Path::new(env!("CARGO_MANIFEST_DIR")).join("../classifier-core/data/field.lib");
    let out = classify(&["--library", field.to_str().unwrap()], &[&two]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("single-sensor library"), "{err}");
    let wake = signal(
        dir.path(),
        "ll.csv",
        &[
            "--wake",
            "rvk",
            "--gamma",
            "0.5",
            "--channels",
            "lateral-line",
            "--samples",
            "4000",
        ],
    );
    let out = classify(&[], &[&wake]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("4000 rows, a window has 4096"));
}
