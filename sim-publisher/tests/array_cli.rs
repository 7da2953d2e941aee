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
fn array_libraries_take_one_velocity_channel_and_evaluate_refuses_array() {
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
    let out = run(&["evaluate", "--envelope", "array"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not yet"));
}
