//! The command-line contract of the physics subcommands: exact output forms of `signal`, `regime`, `body` and
//! `dataset`, and bad arguments failing with a one-line message (never a panic).

mod common;
use common::{run, stdout};

#[test]
fn regime_prints_one_label() {
    // Points deep inside each class at P = -0.803, and the elliptic centre's basin.
    for (x0, y0, label) in [
        ("0.2", "0.3", "O2\n"),
        ("1.5707963267948966", "3.0", "O1\n"),
        ("0", "-4", "E1\n"),
        ("1.5707963267948966", "-1.5", "other\n"),
    ] {
        assert_eq!(
            stdout(&["regime", "--p", "-0.803", "--x0", x0, "--y0", y0]),
            label,
            "({x0}, {y0})"
        );
    }
    let json: serde_json::Value = serde_json::from_str(&stdout(&[
        "regime", "--p", "-0.803", "--x0", "0.2", "--y0", "0.3", "--json",
    ]))
    .unwrap();
    assert_eq!(json["regime"], "O2");
    assert!(json["h"].as_f64().unwrap() > 0.0 && json["period"].as_f64().unwrap() > 0.0);
}

#[test]
fn signal_prints_t_u_csv() {
    let text = stdout(&[
        "signal",
        "--wake",
        "vk",
        "--gamma",
        "0.4",
        "--phase",
        "0.25",
        "--samples",
        "50",
    ]);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "t,u");
    assert_eq!(lines.len(), 51);
    assert!(lines[1].starts_with("0,"));
    let t3: f64 = lines[4].split(',').next().unwrap().parse().unwrap();
    assert!((t3 - 0.03).abs() < 1e-12);
    let text = stdout(&[
        "signal",
        "--wake",
        "2p",
        "--p",
        "-0.803",
        "--x0",
        "0.2",
        "--y0",
        "0.3",
        "--s",
        "0.8",
        "--warmup",
        "2",
        "--samples",
        "20",
        "--sensor-x",
        "0.2",
        "--panels",
        "60",
    ]);
    assert_eq!(text.lines().count(), 21);
    for line in text.lines().skip(1) {
        let u: f64 = line.split(',').nth(1).unwrap().parse().unwrap();
        assert!(u.is_finite());
    }
}

#[test]
fn body_prints_every_collocation_point() {
    let text = stdout(&["body", "--panels", "40"]);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "x,y,side,u_surface");
    assert_eq!(lines.len(), 41);
    assert_eq!(lines.iter().filter(|l| l.contains(",lower,")).count(), 20);
    assert_eq!(
        stdout(&["body", "--panels", "8", "--alpha", "4"])
            .lines()
            .count(),
        9
    );
}

#[test]
fn dataset_writes_a_readable_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.bin");
    let p = path.to_str().unwrap();
    let out = run(&[
        "dataset",
        "--per-regime",
        "1",
        "--seed",
        "4",
        "--out",
        p,
        "--samples",
        "64",
        "--quiet",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let set = sim_physics::dataset::Dataset::read(&path).unwrap();
    assert_eq!(set.realizations.len(), 5);
    assert_eq!(set.realizations[0].samples.len(), 64);
}

#[test]
fn bad_arguments_fail_with_one_line() {
    for args in [
        &["signal", "--wake", "3s", "--gamma", "0.4"][..],
        &["signal", "--wake", "vk", "--gamma", "NaN"],
        &["signal", "--wake", "vk", "--gamma", "0.4", "--samples", "0"],
        &[
            "signal", "--wake", "2p", "--p", "inf", "--x0", "0", "--y0", "1", "--s", "0.8",
        ],
        &[
            "signal", "--wake", "2p", "--p", "-0.5", "--x0", "0", "--y0", "1", "--s", "NaN",
        ],
        &[
            "signal", "--wake", "2p", "--p", "-0.5", "--x0", "0", "--y0", "1", "--s", "0.8",
            "--gamma", "0.7",
        ],
        &[
            "signal", "--wake", "2p", "--p", "-0.5", "--x0", "0", "--y0", "1",
        ],
        &[
            "regime", "--p", "-0.5", "--x0", "0", "--y0", "1", "--gamma", "0",
        ],
        &["regime", "--p", "NaN", "--x0", "0", "--y0", "1"],
        &["body", "--panels", "7"],
        &["dataset", "--per-regime", "0", "--out", "/nonexistent/x"],
        // Inputs that used to run forever, abort, grow without bound or print NaN rows.
        &[
            "signal", "--wake", "2p", "--p", "-0.803", "--x0", "1e300", "--y0", "1", "--s", "0.8",
        ],
        &[
            "signal", "--wake", "2p", "--p", "-0.803", "--x0", "0.2", "--y0", "1", "--s", "1e300",
        ],
        &[
            "signal", "--wake", "vk", "--gamma", "0.4", "--panels", "100000",
        ],
        &[
            "signal",
            "--wake",
            "vk",
            "--gamma",
            "0.4",
            "--samples",
            "10000000000",
        ],
        &["body", "--panels", "20000"],
        &[
            "signal", "--wake", "2p", "--p", "-0.803", "--x0", "0.2", "--y0", "1e10", "--s", "0.8",
        ],
        &[
            "signal", "--wake", "2p", "--p", "1e300", "--x0", "0.2", "--y0", "1", "--s", "0.8",
        ],
        &[
            "signal", "--wake", "2p", "--p", "5", "--x0", "0.2", "--y0", "1", "--s", "0.8",
        ],
        &[
            "signal", "--wake", "2p", "--p", "-0.5", "--x0", "0.2", "--y0", "1", "--s", "0.8",
        ],
        &[
            "dataset",
            "--per-regime",
            "10000",
            "--samples",
            "1000000",
            "--out",
            "/tmp/x",
        ],
        &["evaluate", "--tests", "7"],
        &["evaluate", "--k", "0"],
        &["stream", "--rate", "0"],
        &["stream", "--rate", "inf"],
        &["stream", "--wakes", "0"],
        // A distance that underflowed to a non-finite U' (exit 1), one inside the body, noise
        // that printed 1e24 samples, and counts that aborted on allocation or would have run
        // for days.
        &["signal", "--wake", "vk", "--gamma", "0.4", "--h", "1e6"],
        &["signal", "--wake", "vk", "--gamma", "0.4", "--h", "0.05"],
        &[
            "signal",
            "--wake",
            "vk",
            "--gamma",
            "0.4",
            "--noise-snr",
            "-500",
        ],
        &["evaluate", "--non-wakes", "99999999999"],
        &["evaluate", "--snr-sweep", "30,-500"],
        &["stream", "--wakes", "1000000000", "--precompute"],
        // Output paths that failed only after the simulation (exit 1, the work lost).
        &[
            "build-library",
            "--per-regime",
            "2",
            "--out",
            "/nonexistent/dir/x.lib",
        ],
        &["build-library", "--per-regime", "2", "--out", "/tmp"],
        &[
            "dataset",
            "--per-regime",
            "2",
            "--out",
            "/tmp/lateral-line-test.ds",
            "--csv",
            "/nonexistent/x.csv",
        ],
    ] {
        let out = run(args);
        assert_eq!(out.status.code(), Some(2), "{args:?} is a bad argument");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn signals_at_the_corners_of_the_argument_ranges_are_finite_or_refused() {
    // Every 2P corner of the documented ranges (and the 2S extremes): either all rows are finite
    // or the command fails with one line and prints no row. Never a NaN row.
    let mut cases: Vec<Vec<String>> = Vec::new();
    for p in ["0", "-0.95"] {
        for x0 in ["-3.141592653589793", "3.141592653589793"] {
            for y0 in ["-10", "10"] {
                for s in ["10", "0.001"] {
                    cases.push(
                        [
                            "signal",
                            "--wake",
                            "2p",
                            "--p",
                            p,
                            "--x0",
                            x0,
                            "--y0",
                            y0,
                            "--s",
                            s,
                            "--warmup",
                            "5",
                            "--samples",
                            "64",
                        ]
                        .map(String::from)
                        .to_vec(),
                    );
                }
            }
        }
    }
    for (h, snr) in [("0.1", "-40"), ("5", "120"), ("5", "-40"), ("0.1", "120")] {
        cases.push(
            [
                "signal",
                "--wake",
                "vk",
                "--gamma",
                "0.9",
                "--h",
                h,
                "--noise-snr",
                snr,
                "--samples",
                "64",
            ]
            .map(String::from)
            .to_vec(),
        );
    }
    for (wake, gamma, phase) in [("vk", "100", "-1000"), ("rvk", "1e-9", "1000")] {
        cases.push(
            [
                "signal",
                "--wake",
                wake,
                "--gamma",
                gamma,
                "--phase",
                phase,
                "--samples",
                "64",
            ]
            .map(String::from)
            .to_vec(),
        );
    }
    for case in cases {
        let args: Vec<&str> = case.iter().map(String::as_str).collect();
        let out = run(&args);
        let text = String::from_utf8_lossy(&out.stdout);
        if out.status.success() {
            for line in text.lines().skip(1) {
                let (t, u) = line.split_once(',').expect("two columns");
                let (t, u): (f64, f64) = (t.parse().unwrap(), u.parse().unwrap());
                assert!(t.is_finite() && u.is_finite(), "{args:?}: {line}");
            }
        } else {
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
            assert!(text.is_empty(), "{args:?} printed rows before failing");
        }
    }
}

#[test]
fn a_report_that_cannot_be_written_says_why_once() {
    let out = run(&[
        "report",
        "--out",
        "/proc/lateral-line-report",
        "--tests",
        "5",
        "--quiet",
    ]);
    // Refused before the computation, as a bad argument.
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert_eq!(
        err.matches("os error").count(),
        1,
        "the cause is printed once: {err}"
    );
}

/// The help of `evaluate --default-k` names the field libraries' k as `library_build` sets it
/// (a doc comment cannot interpolate the constant, so this ties the two).
#[test]
fn evaluate_help_names_the_field_library_k() {
    let help = stdout(&["evaluate", "--help"]);
    use sim_study::library::entries::Entries;
    let expected = format!(
        "({} for field mode, {} for field mode with --envelope paper",
        Entries::Learned.k(),
        Entries::Drawn.k()
    );
    let help = help.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(help.contains(&expected), "{expected:?} not in:\n{help}");
}
