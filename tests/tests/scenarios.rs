//! Scenarios and recordings with the real binaries.
//!
//! - `bad_scenario_files_are_refused_in_one_line_and_publish_nothing`: malformed, incomplete,
//!   out-of-range, endless and missing scenario files exit 2 with one stderr line, and the refused
//!   publisher never created a service (no iceoryx2 file of its namespace exists).
//! - `a_replayed_signal_classifies_as_classifier_file`: `sim-publisher signal` output replayed
//!   through `classifier run` gives the label and the bit-identical features of `classifier
//!   file` on the same CSV.
//! - `a_replayed_lateral_line_classifies_as_classifier_file_array`: `sim-publisher signal
//!   --channels lateral-line` output replayed with `--channels lateral-line` (an array stream)
//!   through `classifier run` gives the label, votes, estimates and intervals of `classifier file
//!   --array` on the same CSV.
//! - `bad_recordings_are_refused_in_one_line_and_publish_nothing`: malformed CSV, a foreign
//!   sample interval (without `--resample`), an unknown channel (alone or in a list, or a
//!   lateral line the file does not hold), an unknown format, `/dev/zero`.
//! - `a_scenario_s_changes_are_tracked_and_printed_once_each`: `scenarios/gait-change.toml`
//!   (vK, O1, no wake) through `classifier run --hop 64`: the node's and `inspector --plain`'s
//!   change lines agree, the true changes are detected within the measured delays
//!   (docs/results.md, "Tracking": the change to O1 within 0.75 window, by the newest halves),
//!   the wake's end as unknown within one window.
//! - `a_wake_that_turns_away_is_unknown_from_the_newest_samples`: `scenarios/turn-away.toml`
//!   (O2, no wake, vK): unknown within a quarter window of the wake's end (the quiet test of the
//!   newest 512 samples, not the windows), held through the quiet whatever the windows answer.
//! - `a_lateral_line_that_turns_away_is_unknown_from_its_newest_blocks`: a `signal --channels
//!   lateral-line` street then noise alone, replayed at `--hop 64`: rvK, then unknown within a
//!   quarter window of the street's end (the quiet test of the lead channel's block averages),
//!   held through the noise (without the quiet test windows of noise alone were voted E1).
//! - `the_track_benchmark_prints_one_json_object`: `inspector track` on the same scenario.

use lateral_line_tests::{
    Namespace, Proc, assert_clean, bin, json, json_results, start_classifier, start_inspector,
};

fn write(dir: &std::path::Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write scenario");
    path.display().to_string()
}

/// What `BINARY COMMAND ARGS` prints, as text; it must succeed.
fn stdout_of(binary: &str, command: &str, args: &[&str]) -> String {
    let out = std::process::Command::new(bin(binary))
        .arg(command)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("{binary} {command}: {e}"));
    assert!(out.status.success(), "{binary} {command} {args:?}");
    String::from_utf8(out.stdout).expect("utf-8")
}

/// What `sim-publisher signal ARGS` prints, as text.
fn signal(args: &[&str]) -> String {
    stdout_of("sim-publisher", "signal", args)
}

/// `csv` replayed at `--max-rate` (with `replay_args`) through `classifier run` into an
/// inspector of namespace `name`: its one result. The namespace is left clean.
fn replay_one(name: &str, csv: &str, replay_args: &[&str]) -> serde_json::Value {
    let ns = Namespace::new(name);
    let mut classifier = start_classifier(&ns, &["--quiet"]);
    let mut inspector = start_inspector(&ns, &["--json", "--results", "1"]);
    let mut args = vec!["replay", csv, "--max-rate"];
    args.extend_from_slice(replay_args);
    Proc::spawn("sim-publisher", ns.command("sim-publisher", &args)).wait_ok();
    inspector.wait_ok();
    classifier.terminate_ok();
    let mut live = json_results(&inspector);
    assert_eq!(live.len(), 1, "{live:?}");
    assert_clean(&ns);
    live.remove(0)
}

/// What `classifier file --json ARGS` prints for one file.
fn classify_file(args: &[&str]) -> serde_json::Value {
    json(stdout_of("classifier", "file", args).trim())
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

#[test]
fn a_replayed_signal_classifies_as_classifier_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let text = signal(&[
        "--wake",
        "2p",
        "--p",
        "-0.803",
        "--x0",
        "0.3",
        "--y0",
        "0.3",
        "--s",
        "0.8",
        "--noise-snr",
        "20",
        "--noise-seed",
        "5",
    ]);
    let csv = write(dir.path(), "2p.csv", &text);
    let live = replay_one("replay", &csv, &[]);
    let offline = classify_file(&["--json", &csv]);
    assert!(live["label"].is_string(), "{live}");
    assert_eq!(live["label"], offline["label"], "{live} vs {offline}");
    assert_eq!(live["features"], offline["features"], "{live} vs {offline}");
}

#[test]
fn a_replayed_lateral_line_classifies_as_classifier_file_array() {
    let dir = tempfile::tempdir().expect("tempdir");
    let text = signal(&[
        "--wake",
        "rvk",
        "--gamma",
        "0.6",
        "--h",
        "0.3",
        "--yaw",
        "5",
        "--channels",
        "lateral-line",
        "--noise-snr",
        "20",
        "--noise-seed",
        "5",
    ]);
    let csv = write(dir.path(), "lateral.csv", &text);
    let r = replay_one("replay-array", &csv, &["--channels", "lateral-line"]);
    let offline = classify_file(&["--array", "--json", &csv]);
    let a = &r["array"];
    // A label, not `unknown`: the answer carries the wake.
    assert_eq!(r["label"], "rvK", "{r}");
    assert_eq!(r["label"], offline["label"], "{r} vs {offline}");
    for key in ["votes", "k", "side", "h", "yaw", "strength", "faults"] {
        assert_eq!(a[key], offline[key], "{key}: {r} vs {offline}");
    }
    for key in ["h_interval", "yaw_interval", "strength_interval"] {
        assert_eq!(a[key], offline[key], "{key}: {r} vs {offline}");
    }
    assert_eq!(r["lost_samples"], 0, "{r}");
}

#[test]
fn bad_recordings_are_refused_in_one_line_and_publish_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cases = [
        (write(dir.path(), "text.csv", "t,u\n0,1\n0.01,x\n"), vec![]),
        (write(dir.path(), "slow.csv", "t,u\n0,1\n0.02,2\n"), vec![]),
        (
            write(dir.path(), "two.csv", "t,a,b\n0,1,2\n0.01,2,3\n"),
            vec!["--channels", "c"],
        ),
        (
            write(dir.path(), "two2.csv", "t,a,b\n0,1,2\n0.01,2,3\n"),
            vec!["--channels", "a,c"],
        ),
        (
            write(dir.path(), "two3.csv", "t,a,b\n0,1,2\n0.01,2,3\n"),
            vec!["--channels", "lateral-line"],
        ),
        (write(dir.path(), "x.mp3", "ID3"), vec![]),
        (write(dir.path(), "bad.npy", "NUMPY"), vec![]),
        (write(dir.path(), "bad.wav", "RIFF"), vec![]),
    ];
    let zero = std::path::Path::new("/dev/zero");
    for (file, extra) in cases.iter().map(|(f, e)| (f.as_str(), e.clone())) {
        let ns = Namespace::new("bad-recording");
        let mut args = vec!["replay", file, "--max-rate"];
        args.extend(extra);
        let out = ns.command("sim-publisher", &args).output().expect("replay");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{file}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{file}: {stderr}");
        assert!(out.stdout.is_empty(), "{file}: published something");
        assert_clean(&ns);
    }
    // /dev/zero has no extension: refused before a byte is read.
    let ns = Namespace::new("bad-recording");
    let out = ns
        .command("sim-publisher", &["replay", &zero.display().to_string()])
        .output()
        .expect("replay");
    assert_eq!(out.status.code(), Some(2));
    assert_clean(&ns);
}

const WINDOW: u64 = 4096;

fn scenario(name: &str) -> String {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    root.join("scenarios").join(name).display().to_string()
}

/// `(window_last_seq, to)` of a `change seq=S to X ...` line.
fn change(line: &str) -> (u64, String) {
    let mut words = line.split_whitespace();
    let seq = words
        .nth(1)
        .and_then(|w| w.strip_prefix("seq="))
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("bad change line {line}"));
    (seq, words.nth(1).unwrap_or_default().to_string())
}

#[test]
fn a_scenario_s_changes_are_tracked_and_printed_once_each() {
    let ns = Namespace::new("track");
    let mut classifier = start_classifier(&ns, &["--hop", "64"]);
    // 32768 samples: windows end at 4095, 4159, ..., 32767.
    let windows = (32768 - WINDOW) / 64 + 1;
    let mut inspector = start_inspector(&ns, &["--plain", "--results", &windows.to_string()]);
    let file = scenario("gait-change.toml");
    Proc::spawn(
        "sim-publisher",
        ns.command(
            "sim-publisher",
            &["stream", "--max-rate", "--scenario", &file],
        ),
    )
    .wait_ok();
    inspector.wait_ok();
    classifier.terminate_ok();
    let changes = |p: &Proc| -> Vec<(u64, String)> {
        p.out_lines
            .iter()
            .filter(|l| l.starts_with("change "))
            .map(|l| change(l))
            .collect()
    };
    let node = changes(&classifier);
    assert_eq!(node, changes(&inspector), "{:#?}", inspector.out_lines);
    // True changes: vK from 0, O1 from 12288, no wake from 24576.
    let detected = |from: u64, to: &str| {
        node.iter()
            .find(|(seq, label)| *seq >= from && label == to)
            .map(|(seq, _)| (seq + 1 - from) as f64 / WINDOW as f64)
            .unwrap_or_else(|| panic!("no change to {to} after {from}: {node:?}"))
    };
    assert!(detected(0, "vK") <= 1.25, "{node:?}");
    // The newest halves name the O1 wake about half a window after the change (0.53 on this
    // scenario); whole windows alone took about 0.8.
    assert!(detected(12288, "O1") <= 0.75, "{node:?}");
    assert!(detected(24576, "unknown") <= 1.0, "{node:?}");
    assert_eq!(
        node.last().map(|c| c.1.as_str()),
        Some("unknown"),
        "{node:?}"
    );
    assert_clean(&ns);
}

#[test]
fn a_wake_that_turns_away_is_unknown_from_the_newest_samples() {
    let ns = Namespace::new("turn-away");
    let mut classifier = start_classifier(&ns, &["--hop", "64"]);
    let file = scenario("turn-away.toml");
    Proc::spawn(
        "sim-publisher",
        ns.command(
            "sim-publisher",
            &["stream", "--max-rate", "--scenario", &file],
        ),
    )
    .wait_ok();
    // 32768 samples: the last window ends at 32767.
    classifier.wait_line(|l| l.starts_with("window seq=28672..=32767 "));
    classifier.terminate_ok();
    let node: Vec<(u64, String)> = classifier
        .out_lines
        .iter()
        .filter(|l| l.starts_with("change "))
        .map(|l| change(l))
        .collect();
    // O2 from 0, no wake from 12288, vK from 20480.
    let (o2_end, vk_start) = (12288, 20480);
    let before: Vec<&str> = node
        .iter()
        .filter(|(seq, _)| *seq < o2_end)
        .map(|(_, to)| to.as_str())
        .collect();
    assert_eq!(before, ["O2"], "{node:?}");
    let (ended, to) = node
        .iter()
        .find(|(seq, _)| *seq >= o2_end)
        .unwrap_or_else(|| panic!("no change after the wake: {node:?}"));
    assert_eq!(to, "unknown", "{node:?}");
    // A window answers the end only once about half of it is quiet; the newest samples do
    // within their own 512 (1/8 window).
    assert!(
        (ended + 1 - o2_end) as f64 / WINDOW as f64 <= 0.25,
        "{node:?}"
    );
    assert!(
        node.iter()
            .all(|(seq, _)| *seq <= *ended || *seq >= vk_start),
        "{node:?}"
    );
    assert_eq!(node.last().map(|c| c.1.as_str()), Some("vK"), "{node:?}");
    assert_clean(&ns);
}

#[test]
fn the_track_benchmark_prints_one_json_object() {
    let ns = Namespace::new("track-bench");
    let file = scenario("gait-change.toml");
    let out = ns
        .command(
            "inspector",
            &["track", "--json", "--seeds", "1", "--scenarios", &file],
        )
        .output()
        .expect("inspector track");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let report = json(text.trim());
    // Two true changes after the first segment: to O1, to no wake.
    assert_eq!(report["changes"], 2, "{report}");
    assert_eq!(report["missed_changes"], 0, "{report}");
    assert_eq!(report["to_unknown_changes"], 1, "{report}");
    let unknown = report["to_unknown_delay_max_windows"]
        .as_f64()
        .expect("a delay");
    assert!(unknown <= 1.0, "{report}");
    for key in [
        "delay_median_windows",
        "delay_p95_windows",
        "steady_accuracy",
        "false_changes_per_1000_windows",
    ] {
        assert!(report[key].is_number(), "{key}: {report}");
    }
    assert_clean(&ns);
}

/// `rows` rows of `t,<channels>` after `from` (the CSV's rows so far): seeded noise on every
/// channel, at a tenth of each channel's deviation in `csv` (20 dB below the wake).
fn noise_rows(csv: &str, from: usize, rows: usize) -> String {
    let data: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').skip(1).map(|v| v.parse().unwrap()).collect())
        .collect();
    let channels = data[0].len();
    let std: Vec<f64> = (0..channels)
        .map(|c| {
            let mean = data.iter().map(|r| r[c]).sum::<f64>() / data.len() as f64;
            let var = data.iter().map(|r| (r[c] - mean).powi(2)).sum::<f64>() / data.len() as f64;
            var.sqrt()
        })
        .collect();
    let mut state = 0x5eed_u64;
    let mut uniform = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut out = String::new();
    for i in from..from + rows {
        out.push_str(&format!("{:.2}", i as f64 * 0.01));
        for s in &std {
            // Uniform of unit variance: independent samples are what the quiet test needs.
            out.push_str(&format!(",{}", 0.1 * s * 12f64.sqrt() * uniform()));
        }
        out.push('\n');
    }
    out
}

#[test]
fn a_lateral_line_that_turns_away_is_unknown_from_its_newest_blocks() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut csv = signal(&[
        "--wake",
        "rvk",
        "--gamma",
        "0.6",
        "--h",
        "0.3",
        "--samples",
        "8192",
        "--channels",
        "lateral-line",
        "--noise-snr",
        "20",
        "--noise-seed",
        "3",
    ]);
    // Two windows of the street, then one and a half of noise alone.
    let (wake_end, noise) = (8192, 6144);
    let tail = noise_rows(&csv, wake_end as usize, noise);
    csv.push_str(&tail);
    let file = dir.path().join("turn-away.csv");
    std::fs::write(&file, csv).expect("write csv");

    let ns = Namespace::new("array-quiet");
    let mut classifier = start_classifier(&ns, &["--hop", "64"]);
    Proc::spawn(
        "sim-publisher",
        ns.command(
            "sim-publisher",
            &[
                "replay",
                &file.display().to_string(),
                "--max-rate",
                "--quiet",
                "--channels",
                "lateral-line",
            ],
        ),
    )
    .wait_ok();
    let last = wake_end + noise as u64 - 1;
    classifier.wait_line(|l| l.starts_with(&format!("window seq={}..={last} ", last + 1 - WINDOW)));
    classifier.terminate_ok();
    let node: Vec<(u64, String)> = classifier
        .out_lines
        .iter()
        .filter(|l| l.starts_with("change "))
        .map(|l| change(l))
        .collect();
    let before: Vec<&str> = node
        .iter()
        .filter(|(seq, _)| *seq < wake_end)
        .map(|(_, to)| to.as_str())
        .collect();
    assert_eq!(before.last(), Some(&"rvK"), "{node:?}");
    let after: Vec<&(u64, String)> = node.iter().filter(|(seq, _)| *seq >= wake_end).collect();
    assert_eq!(after.len(), 1, "{node:?}");
    assert_eq!(after[0].1, "unknown", "{node:?}");
    // The windows answer the end only once about half of them is noise; the lead channel's
    // newest blocks do within their own span (1/8 window).
    assert!(
        (after[0].0 + 1 - wake_end) as f64 / WINDOW as f64 <= 0.25,
        "{node:?}"
    );
    assert_clean(&ns);
}
