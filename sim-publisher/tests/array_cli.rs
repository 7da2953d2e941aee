//! The command-line contract of the array options (issue 21): `signal --channels` prints
//! `t,<channel>,...` with the names as given, `--channels u:X:lower` at the paper geometry is
//! the single sensor's column, bad side/yaw/pores/closeness exit 2 with one line, and
//! `dataset --envelope array` writes a set the library reads back.

use sim_physics::array::envelope::ArrayDataset;
mod common;
use common::{run, stdout};

const VK: [&str; 7] = [
    "signal", "--wake", "vk", "--gamma", "0.4", "--phase", "0.25",
];

#[test]
fn channels_header_keeps_the_names_and_the_paper_column_is_the_single_sensor() {
    let mut args = VK.to_vec();
    args.extend([
        "--samples",
        "50",
        "--channels",
        "u:0.5:lower,p:0.1:0.3:lower",
    ]);
    let out = stdout(&args);
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some("t,u:0.5:lower,p:0.1:0.3:lower"));
    let mut single = VK.to_vec();
    single.extend(["--samples", "50"]);
    let single = stdout(&single);
    for (a, b) in out.lines().skip(1).zip(single.lines().skip(1)) {
        let (ta, rest) = a.split_once(',').unwrap();
        let (tb, u) = b.split_once(',').unwrap();
        assert_eq!(ta, tb);
        assert_eq!(
            rest.split(',').next().unwrap(),
            u,
            "u:0.5:lower is today's U'"
        );
    }
    assert_eq!(out.lines().count(), 51);
}

#[test]
fn lateral_line_above_and_yawed_prints_ten_finite_channels() {
    let mut args = VK.to_vec();
    args.extend([
        "--samples",
        "20",
        "--channels",
        "lateral-line",
        "--yaw",
        "-15",
        "--side",
        "above",
        "--h",
        "0.9",
        "--noise-snr",
        "20",
    ]);
    let out = stdout(&args);
    let header = out.lines().next().unwrap();
    assert_eq!(header.split(',').count(), 11, "{header}");
    for line in out.lines().skip(1) {
        assert!(
            line.split(',')
                .all(|v| v.parse::<f64>().unwrap().is_finite()),
            "{line}"
        );
    }
}

#[test]
fn bad_array_arguments_exit_2_with_one_line() {
    for extra in [
        &["--side", "left"][..],
        &["--yaw", "46"],
        &["--channels", "p:0.5:0.51:lower"],
        &["--channels", "u:0.5:middle"],
        &["--yaw", "40", "--h", "0.3"],
        &["--channels", "lateral-line", "--side", "lower"],
    ] {
        let mut args = VK.to_vec();
        args.extend(["--samples", "10"]);
        args.extend(extra);
        let out = run(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{extra:?}: {err}");
        assert!(out.stdout.is_empty(), "{extra:?}");
    }
}

#[test]
fn dataset_array_envelope_writes_channels_and_geometry() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.lldset");
    let p = path.to_str().unwrap();
    let args = [
        "dataset",
        "--envelope",
        "array",
        "--channels",
        "u:0.5:lower,p:0.2:0.8:upper",
        "--per-regime",
        "1",
        "--samples",
        "64",
        "--out",
        p,
        "--quiet",
    ];
    stdout(&args);
    let set = ArrayDataset::read(&path).unwrap();
    assert_eq!(set.channels.names, ["u:0.5:lower", "p:0.2:0.8:upper"]);
    assert_eq!(set.realizations.len(), 5);
    assert!(set.realizations.iter().all(|r| r.channels.len() == 2));
    let bad = run(&["dataset", "--channels", "lateral-line", "--out", p]);
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn array_libraries_take_one_velocity_channel_evaluated_on_that_channel() {
    let dir = tempfile::tempdir().unwrap();
    let lib = dir.path().join("a.lib");
    let l = lib.to_str().unwrap();
    let base = [
        "build-library",
        "--envelope",
        "array",
        "--per-regime",
        "4",
        "--out",
        l,
        "--quiet",
    ];
    let mut ok = base.to_vec();
    ok.extend(["--channels", "u:0.5:upper"]);
    stdout(&ok);
    assert!(std::fs::metadata(&lib).unwrap().len() > 100);
    for extra in [&["--channels", "lateral-line"][..], &[]] {
        let mut args = base.to_vec();
        args.extend(extra);
        let out = run(&args);
        assert_eq!(out.status.code(), Some(2), "{extra:?}");
        assert_eq!(
            String::from_utf8_lossy(&out.stderr)
                .trim_end()
                .lines()
                .count(),
            1
        );
    }
    // evaluate --envelope array with a single-sensor library evaluates it on its channel (the
    // baseline), which it must be told.
    let out = run(&[
        "evaluate",
        "--envelope",
        "array",
        "--library",
        l,
        "--tests",
        "10",
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr)
            .trim_end()
            .lines()
            .count(),
        1
    );
    let table = stdout(&[
        "evaluate",
        "--envelope",
        "array",
        "--library",
        l,
        "--channels",
        "u:0.5:upper",
        "--tests",
        "10",
        "--quiet",
    ]);
    assert!(
        table.starts_with("array envelope, 10 test wakes"),
        "{table}"
    );
}

/// `build-library --mode array` writes an array library (format version 10) that
/// `evaluate --envelope array --library` reads; a single-sensor reader refuses it.
#[test]
fn array_mode_libraries_build_and_evaluate() {
    let dir = tempfile::tempdir().unwrap();
    let lib = dir.path().join("ll.lib");
    let l = lib.to_str().unwrap();
    stdout(&[
        "build-library",
        "--mode",
        "array",
        "--per-regime",
        "8",
        "--out",
        l,
        "--quiet",
    ]);
    let bytes = std::fs::read(&lib).unwrap();
    assert_eq!(&bytes[..5], b"LLWK\x0a");
    let table = classifier_core::array::ArrayTable::decode(&bytes).unwrap();
    assert_eq!(table.header().channels.len(), 10);
    assert!(classifier_core::library::Table::decode(&bytes).is_err());
    let json = stdout(&[
        "evaluate",
        "--envelope",
        "array",
        "--library",
        l,
        "--tests",
        "10",
        "--json",
        "--quiet",
    ]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["wakes"], 10);
    assert!(v["answered"].as_u64().unwrap() <= 10);
    let out = run(&[
        "build-library",
        "--mode",
        "array",
        "--channels",
        "u:0.5:lower,u:0.1:lower,u:0.2:lower,u:0.3:lower,u:0.4:lower,u:0.6:lower,u:0.7:lower,u:0.8:lower,u:0.9:lower,u:0.5:upper,u:0.2:upper",
        "--per-regime",
        "8",
        "--out",
        l,
    ]);
    assert_eq!(out.status.code(), Some(2), "11 channels are refused");
}
