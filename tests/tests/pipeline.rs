//! End-to-end tests of the three-process pipeline with the real binaries.
//!
//! - `stream_results_match_offline_classification`: a fixed seed of wakes goes through
//!   `sim-publisher stream -> classifier run -> inspector --json`; every window's result
//!   arrives, without gaps, and equals `classifier file` on the same samples (the stream dumps
//!   them as `t,u` CSV); all processes exit cleanly and leave no iceoryx2 files.
//! - `publisher_restart_starts_a_fresh_alignment`: a publisher that exits and a new one that
//!   starts (new stream id, sequence numbers from 0) are followed without loss; the first window
//!   of the new stream is flagged `stream-restarted`.
//! - `late_and_restarted_inspector_loses_nothing_on_classifier_side`: an inspector that joins
//!   a running stream gets results; stopping it and starting another one does not disturb the
//!   classifier, which classifies every window without losing a sample.
//! - `a_killed_publisher_is_replaced_without_disturbing_the_classifier`: SIGKILL the stream,
//!   start another; the classifier realigns, loses nothing, and the dead process's iceoryx2
//!   files are cleaned up.
//! - `nan_samples_invalidate_their_window_only`: a NaN sample marks its window `non-finite`
//!   (no label); the windows around it are classified normally.
//! - `the_warm_bench_times_the_last_window_after_the_stop_and_only_with_a_window`:
//!   `classifier run --warm-bench N` prints its JSON line (N timed runs) after a stop, before the
//!   summary, and `null` when it never had a whole window.
//!
//! Every test has its own service namespace and iceoryx2 file prefix (see the crate docs), so
//! they run in parallel. Waits have generous timeouts; nothing asserts on durations.

use lateral_line_tests::{
    Namespace, Proc, assert_clean, bin, json, json_results, run_stream, start_classifier,
    start_inspector, summary_line,
};

const WINDOW: u64 = 4096;

#[test]
fn stream_results_match_offline_classification() {
    const WAKES: u64 = 6;
    let ns = Namespace::new("offline");
    let dump = tempfile::tempdir().expect("tempdir");
    let mut classifier = start_classifier(&ns, &["--quiet"]);
    let mut inspector = start_inspector(&ns, &["--json", "--results", &WAKES.to_string()]);

    let dump_dir = dump.path().to_str().expect("utf-8 temp path");
    let wakes = WAKES.to_string();
    let stream_args = [
        "stream",
        "--max-rate",
        "--wakes",
        &wakes,
        "--seed",
        "11",
        "--dump-dir",
        dump_dir,
    ];
    run_stream(&ns, &stream_args);
    inspector.wait_ok();
    classifier.terminate_ok();

    let results = json_results(&inspector);
    assert_eq!(results.len() as u64, WAKES, "one result per wake");
    assert!(
        summary_line(&classifier, "published").contains("lost 0 samples"),
        "{:?}",
        classifier.out_lines
    );

    let files: Vec<String> = (0..WAKES)
        .map(|i| {
            dump.path()
                .join(format!("wake-{i:06}.csv"))
                .display()
                .to_string()
        })
        .collect();
    let offline = std::process::Command::new(bin("classifier"))
        .arg("file")
        .arg("--json")
        .args(&files)
        .output()
        .expect("classifier file");
    assert!(
        offline.status.success(),
        "{}",
        String::from_utf8_lossy(&offline.stderr)
    );
    let offline: Vec<_> = String::from_utf8_lossy(&offline.stdout)
        .lines()
        .map(json)
        .collect();
    assert_eq!(offline.len() as u64, WAKES);

    for (i, (live, file)) in results.iter().zip(&offline).enumerate() {
        let i = i as u64;
        assert_eq!(live["window_first_seq"], i * WINDOW, "{live}");
        assert_eq!(live["window_last_seq"], (i + 1) * WINDOW - 1, "{live}");
        assert_eq!(live["wake_id"], i, "{live}");
        assert_eq!(
            live["status"],
            serde_json::json!([]),
            "clean window expected: {live}"
        );
        assert_eq!(live["lost_samples"], 0, "{live}");
        assert!(live["label"].is_string(), "{live}");
        assert_eq!(live["label"], file["label"], "live {live}\noffline {file}");
        // Same f32 samples, same code: the features must agree to the bit.
        assert_eq!(
            live["features"], file["features"],
            "live {live}\noffline {file}"
        );
    }
    assert_clean(&ns);
}

#[test]
fn publisher_restart_starts_a_fresh_alignment() {
    let ns = Namespace::new("restart");
    let mut classifier = start_classifier(&ns, &["--quiet"]);
    let mut inspector = start_inspector(&ns, &["--json", "--results", "4"]);
    for seed in ["1", "2"] {
        let args = [
            "stream",
            "--max-rate",
            "--wakes",
            "2",
            "--seed",
            seed,
            "--quiet",
        ];
        run_stream(&ns, &args);
    }
    inspector.wait_ok();
    classifier.terminate_ok();

    let results = json_results(&inspector);
    assert_eq!(results.len(), 4);
    let first_seqs: Vec<_> = results
        .iter()
        .map(|r| r["window_first_seq"].clone())
        .collect();
    assert_eq!(
        first_seqs,
        [0, WINDOW, 0, WINDOW],
        "each stream aligns from its own sequence 0"
    );
    assert_eq!(
        results[2]["status"],
        serde_json::json!(["stream-restarted"])
    );
    for r in [&results[0], &results[1], &results[3]] {
        assert_eq!(r["status"], serde_json::json!([]), "{r}");
    }
    assert!(
        results
            .iter()
            .all(|r| r["label"].is_string() && r["lost_samples"] == 0)
    );
    let summary = summary_line(&classifier, "published");
    assert!(
        summary.contains("lost 0 samples, 1 stream restarts"),
        "{summary}"
    );
    assert_clean(&ns);
}

/// `seq=N` of a `--plain` line.
fn plain_seq(line: &str) -> u64 {
    line.split_whitespace()
        .find_map(|w| w.strip_prefix("seq="))
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no seq in {line:?}"))
}

#[test]
fn late_and_restarted_inspector_loses_nothing_on_classifier_side() {
    let ns = Namespace::new("late");
    let mut classifier = start_classifier(&ns, &[]);
    // 50 x real time: a window every ~0.8 s, so the stream is well under way when the
    // inspectors come and go; it runs until stopped.
    let args = ["stream", "--rate", "50", "--seed", "3", "--quiet"];
    let mut stream = Proc::spawn("sim-publisher", ns.command("sim-publisher", &args));
    // The stream began before any inspector existed: wait for a classified window.
    classifier.wait_line(|l| l.starts_with("window"));

    let mut sessions = Vec::new();
    for _ in 0..2 {
        let mut inspector = start_inspector(&ns, &["--plain", "--results", "2"]);
        inspector.wait_ok();
        let lines: Vec<String> = inspector
            .out_lines
            .iter()
            .filter(|l| l.starts_with("seq="))
            .cloned()
            .collect();
        assert_eq!(lines.len(), 2, "{:?}", inspector.out_lines);
        for line in &lines {
            assert!(line.contains(" status=ok"), "{line}");
            assert!(
                line.contains(" truth=")
                    && line.contains(" label=")
                    && line.contains(" latency_us=")
            );
        }
        sessions.push(lines);
    }
    let last_of_first = plain_seq(&sessions[0][1]);
    let first_of_second = plain_seq(&sessions[1][0]);
    assert!(
        first_of_second > last_of_first,
        "second inspector saw later windows"
    );

    stream.terminate_ok();
    classifier.terminate_ok();
    // The classifier's own log: every window from the first one on, consecutive and clean.
    let windows: Vec<&String> = classifier
        .out_lines
        .iter()
        .filter(|l| l.starts_with("window"))
        .collect();
    assert!(windows.len() >= 4, "{windows:?}");
    for (i, line) in windows.iter().enumerate() {
        let i = i as u64;
        let expected = format!(
            "window seq={}..={} status=0x0",
            i * WINDOW,
            (i + 1) * WINDOW - 1
        );
        assert_eq!(line.as_str(), expected);
    }
    let summary = summary_line(&classifier, "published");
    assert!(
        summary.contains("lost 0 samples, 0 stream restarts"),
        "{summary}"
    );
    assert!(summary.starts_with(&format!(
        "published {} results (0 without label)",
        windows.len()
    )));
    assert_clean(&ns);
}

#[test]
fn nan_samples_invalidate_their_window_only() {
    let ns = Namespace::new("nan");
    let mut classifier = start_classifier(&ns, &["--quiet"]);
    let mut inspector = start_inspector(&ns, &["--json", "--results", "4"]);
    // NaN at sequence 9999: inside the third window (8192..=12287) only.
    let args = [
        "stream",
        "--max-rate",
        "--wakes",
        "4",
        "--seed",
        "5",
        "--nan-every",
        "10000",
    ];
    run_stream(&ns, &args);
    inspector.wait_ok();
    classifier.terminate_ok();

    let results = json_results(&inspector);
    let statuses: Vec<_> = results.iter().map(|r| r["status"].clone()).collect();
    let clean = serde_json::json!([]);
    assert_eq!(
        statuses,
        [
            clean.clone(),
            clean.clone(),
            serde_json::json!(["non-finite"]),
            clean
        ]
    );
    assert!(results[2]["label"].is_null(), "{}", results[2]);
    assert!(
        results[3]["label"].is_string(),
        "the stream recovers: {}",
        results[3]
    );
    let summary = summary_line(&classifier, "published");
    assert!(
        summary.starts_with("published 4 results (1 without label); lost 0 samples"),
        "{summary}"
    );
    assert_clean(&ns);
}

#[test]
fn a_killed_publisher_is_replaced_without_disturbing_the_classifier() {
    let ns = Namespace::new("killed");
    let mut classifier = start_classifier(&ns, &[]);
    let args = ["stream", "--rate", "100", "--seed", "1", "--quiet"];
    let killed = Proc::spawn("sim-publisher", ns.command("sim-publisher", &args));
    classifier.wait_line(|l| l.starts_with("window"));
    drop(killed); // SIGKILL: no chance to clean up its iceoryx2 resources.

    let args = [
        "stream",
        "--max-rate",
        "--wakes",
        "2",
        "--seed",
        "2",
        "--quiet",
    ];
    run_stream(&ns, &args);
    // The replacement's two windows: the restarted one, then the one after it.
    classifier.wait_line(|l| l.starts_with("window") && l.ends_with("status=0x10"));
    classifier.wait_line(|l| l.starts_with("window"));
    classifier.terminate_ok();

    let windows: Vec<&String> = classifier
        .out_lines
        .iter()
        .filter(|l| l.starts_with("window"))
        .collect();
    let n = windows.len();
    assert!(n >= 3, "{windows:?}");
    assert_eq!(
        windows[n - 2].as_str(),
        format!("window seq=0..={} status=0x10", WINDOW - 1)
    );
    assert_eq!(
        windows[n - 1].as_str(),
        format!("window seq={WINDOW}..={} status=0x0", 2 * WINDOW - 1)
    );
    assert!(
        windows[..n - 2].iter().all(|l| l.ends_with("status=0x0")),
        "{windows:?}"
    );
    let summary = summary_line(&classifier, "published");
    assert!(
        summary.contains("lost 0 samples, 1 stream restarts"),
        "{summary}"
    );
    // The killed publisher's files were removed by the dead-node cleanup of the next nodes.
    assert_clean(&ns);
}

#[test]
fn the_warm_bench_times_the_last_window_after_the_stop_and_only_with_a_window() {
    let ns = Namespace::new("warm");
    let mut classifier = start_classifier(&ns, &["--warm-bench", "40"]);
    run_stream(
        &ns,
        &[
            "stream",
            "--max-rate",
            "--wakes",
            "2",
            "--seed",
            "4",
            "--quiet",
        ],
    );
    classifier.wait_line(|l| l.starts_with(&format!("window seq={WINDOW}..")));
    classifier.terminate_ok();
    let line = summary_line(&classifier, "{\"warm_classification\"");
    let t = &json(&line)["warm_classification"];
    assert_eq!(t["runs"], 40, "{line}");
    let ns_of = |k: &str| t[k].as_u64().unwrap_or_else(|| panic!("{k} in {line}"));
    assert!(ns_of("min_ns") > 0, "{line}");
    assert!(ns_of("min_ns") <= ns_of("p50_ns") && ns_of("p50_ns") <= ns_of("p99_ns"));
    // No lateral line was seen: its path has nothing to time.
    assert!(json(&line)["warm_classification_array"].is_null(), "{line}");
    // The summary still comes last, and the run lost nothing.
    assert!(
        classifier
            .out_lines
            .last()
            .is_some_and(|l| l.starts_with("published 2 results")),
        "{:?}",
        classifier.out_lines
    );

    // No whole window seen: nothing to time, said as null rather than a made-up figure.
    let mut idle = start_classifier(&ns, &["--warm-bench", "40"]);
    idle.terminate_ok();
    let line = summary_line(&idle, "{\"warm_classification\"");
    assert!(json(&line)["warm_classification"].is_null(), "{line}");
    assert_clean(&ns);
}
