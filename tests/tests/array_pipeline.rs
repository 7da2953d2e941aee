//! A lateral line through the live pipeline, with the real binaries: `sim-publisher stream
//! --envelope array` on `NS/array`, `classifier run` with the committed array library, the
//! inspector's `--json`/`--plain` carrying the estimates.
//!
//! - `an_array_stream_is_classified_live_as_classifier_file_does`: every window's answer and
//!   estimates (with their intervals) equal `classifier file --array --json` on the very frames
//!   the stream sent (`--dump-dir`), the truth travels with them, nothing is lost; `--warm-bench`
//!   times the array path's latest window (and no single-sensor one).
//! - `a_stream_of_other_channels_is_refused_in_one_line_and_the_node_carries_on`.
//! - `a_killed_array_publisher_is_replaced_and_every_window_is_accounted_for`: kill -9 of the
//!   stream mid-stream; a new one is not refused, the node restarts its alignment (the first
//!   window flagged `stream-restarted`) and loses nothing.
//! - `a_second_array_publisher_is_refused_and_sighup_stops_everything_cleanly`.
//! - `an_array_library_that_cannot_be_used_is_a_bad_argument`: exit 2, one line.
//! - `a_stopped_classifier_stalls_an_array_stream_once_and_every_window_is_accounted_for`:
//!   SIGSTOP of the classifier until its array buffer is full, then SIGCONT; the publisher gives
//!   it up once (not per batch), and results plus lost windows are the windows sent.

use std::path::Path;

use lateral_line_tests::checks::{
    assert_refused_as_second, hang_up_cleanly, inspector_accounting, stalled_once, wait_for_window,
};
use lateral_line_tests::{
    Namespace, Proc, assert_clean, json, json_results, start_classifier, start_inspector,
    summary_line,
};
use rustix::process::Signal;

fn array_stream(ns: &Namespace, extra: &[&str]) -> Proc {
    let mut args = vec!["stream", "--envelope", "array", "--quiet"];
    args.extend_from_slice(extra);
    Proc::spawn("sim-publisher", ns.command("sim-publisher", &args))
}

/// `classifier file --array --json` of every CSV in `dir`, in file order.
fn file_answers(dir: &Path) -> Vec<serde_json::Value> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    let out = std::process::Command::new(lateral_line_tests::bin("classifier"))
        .args(["file", "--array", "--json"])
        .args(&files)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(json)
        .collect()
}

#[test]
fn an_array_stream_is_classified_live_as_classifier_file_does() {
    const WAKES: usize = 4;
    let ns = Namespace::new("array-live");
    let dump = tempfile::tempdir().unwrap();
    let mut inspector = start_inspector(&ns, &["--json", "--results", "4"]);
    let mut classifier = start_classifier(&ns, &["--quiet", "--warm-bench", "20"]);
    let dir = dump.path().to_str().unwrap();
    array_stream(
        &ns,
        &[
            "--max-rate",
            "--wakes",
            "4",
            "--seed",
            "21",
            "--dump-dir",
            dir,
        ],
    )
    .wait_ok();
    inspector.wait_ok();
    classifier.terminate_ok();
    let live = json_results(&inspector);
    let offline = file_answers(dump.path());
    assert_eq!((live.len(), offline.len()), (WAKES, WAKES));
    for (i, (r, f)) in live.iter().zip(&offline).enumerate() {
        let a = &r["array"];
        assert_eq!(r["window_index"], i as u64, "{r}");
        assert_eq!(r["lost_windows"], 0, "{r}");
        assert_eq!(r["lost_samples"], 0, "{r}");
        // `classifier file` says `unknown` where the live result does too.
        assert_eq!(r["label"], f["label"], "{r}\n{f}");
        for key in [
            "votes",
            "k",
            "confidence",
            "side",
            "h",
            "yaw",
            "strength",
            "faults",
        ] {
            assert_eq!(a[key], f[key], "{key}: {r}\n{f}");
        }
        for key in ["h_interval", "yaw_interval", "strength_interval"] {
            assert_eq!(a[key], f[key], "{key}: {r}\n{f}");
        }
        let dist = (a["dist"].as_f64().unwrap() - f["dist"].as_f64().unwrap()).abs();
        assert!(dist < 1e-6, "{r}\n{f}");
        // The truth travels with the frames: a side, h in the envelope's range.
        let h = a["truth"]["h"].as_f64().unwrap();
        assert!((0.1..1.0).contains(&h), "{r}");
        assert!(a["truth"]["side"].is_string(), "{r}");
        assert!(r["truth"].is_string(), "{r}");
    }
    let summary = summary_line(&classifier, "published");
    assert!(
        summary.contains("array: 4 windows, lost 0 frames, 0 restarts"),
        "{summary}"
    );
    // The warm peer times the array path's latest window; the single sensor saw none.
    let warm = json(&summary_line(&classifier, "{\"warm_classification\""));
    assert!(warm["warm_classification"].is_null(), "{warm}");
    let array = &warm["warm_classification_array"];
    assert_eq!(array["runs"], 20, "{warm}");
    let ns_of = |k: &str| array[k].as_u64().unwrap_or_else(|| panic!("{k} in {warm}"));
    assert!(
        0 < ns_of("min_ns") && ns_of("min_ns") <= ns_of("p50_ns"),
        "{warm}"
    );
    assert_clean(&ns);
}

#[test]
fn a_stream_of_other_channels_is_refused_in_one_line_and_the_node_carries_on() {
    let ns = Namespace::new("array-refused");
    let mut classifier = start_classifier(&ns, &[]);
    array_stream(
        &ns,
        &[
            "--channels",
            "u:0.2:lower,u:0.5:lower",
            "--max-rate",
            "--wakes",
            "2",
            "--seed",
            "22",
        ],
    )
    .wait_ok();
    // The node is still there for the lateral line.
    array_stream(&ns, &["--max-rate", "--wakes", "1", "--seed", "23"]).wait_ok();
    classifier.wait_line(|l| l.starts_with("window seq=0..=4095"));
    classifier.terminate_ok();
    let err = classifier.stderr_text();
    let refusals: Vec<&str> = err.lines().filter(|l| l.contains("refusing")).collect();
    assert_eq!(refusals.len(), 1, "{err}");
    assert!(
        refusals[0].contains("u:0.2:lower,u:0.5:lower") && refusals[0].contains("--array-library"),
        "{err}"
    );
    let summary = summary_line(&classifier, "published");
    assert!(summary.starts_with("published 1 results"), "{summary}");
    assert!(
        summary.contains("1 streams refused (8192 frames dropped)"),
        "{summary}"
    );
    assert_clean(&ns);
}

#[test]
fn a_killed_array_publisher_is_replaced_and_every_window_is_accounted_for() {
    let ns = Namespace::new("array-kill");
    let mut classifier = start_classifier(&ns, &[]);
    // 4096 frames per wake at rate 100 (10^4 frames/s): a window every 0.41 s.
    let killed = array_stream(&ns, &["--rate", "100", "--seed", "24"]);
    classifier.wait_line(|l| l.starts_with("window seq=4096..=8191"));
    drop(killed); // SIGKILL, mid-wake
    let mut second = array_stream(&ns, &["--max-rate", "--wakes", "2", "--seed", "25"]);
    second.wait_ok();
    // The replacement's windows: the first flagged stream-restarted (0x10), the next not.
    let status = |line: &str| {
        let hex = &line[line.find("status=0x").expect("status") + 9..];
        u32::from_str_radix(hex, 16).expect("hex status")
    };
    let restarted = classifier.wait_line(|l| l.starts_with("window seq=0..=4095"));
    assert_ne!(status(&restarted) & 0x10, 0, "{restarted}");
    let next = classifier.wait_line(|l| l.starts_with("window seq=4096..=8191"));
    assert_eq!(status(&next) & 0x10, 0, "{next}");
    classifier.terminate_ok();
    let summary = summary_line(&classifier, "published");
    let array = &summary[summary.find("array: ").expect("array counts")..];
    assert_eq!(count_before(array, " restarts"), 1, "{summary}");
    assert_eq!(count_before(array, " frames,"), 0, "{summary}");
    // The killed publisher's files went with the dead-node cleanup of the next nodes.
    assert_clean(&ns);
}

#[test]
fn a_second_array_publisher_is_refused_and_sighup_stops_everything_cleanly() {
    let ns = Namespace::new("array-second");
    let mut inspector = start_inspector(&ns, &["--plain"]);
    let mut classifier = start_classifier(&ns, &[]);
    let mut first = array_stream(&ns, &["--rate", "100", "--seed", "26"]);
    inspector.wait_line(|l| l.starts_with("seq=") && l.contains(" side="));
    let mut second = array_stream(&ns, &["--rate", "100", "--seed", "27"]);
    assert_refused_as_second(&mut second);
    hang_up_cleanly(&mut [&mut first, &mut classifier, &mut inspector]);
    assert!(summary_line(&first, "sent").ends_with("stopped by signal"));
    let summary = summary_line(&classifier, "published");
    assert!(summary.contains("0 restarts"), "{summary}");
    assert_clean(&ns);
}

#[test]
fn a_stopped_classifier_stalls_an_array_stream_once_and_every_window_is_accounted_for() {
    // 6.1 s of stream: the stop (3 s from the first window) ends well before it does, so the
    // last windows come after the resumption and the inspector can count the lost ones.
    const WAKES: u64 = 60;
    let ns = Namespace::new("array-sigstop");
    let mut inspector = start_inspector(&ns, &["--json"]);
    let mut classifier = start_classifier(&ns, &["--quiet"]);
    // Rate 400: 40 000 frames/s, the classifier's 1024-batch buffer full after 1.6 s.
    let mut publisher = array_stream(&ns, &["--rate", "400", "--wakes", "60", "--seed", "28"]);
    wait_for_window(&mut inspector, 0);
    classifier.signal(Signal::STOP);
    std::thread::sleep(std::time::Duration::from_secs(3));
    classifier.signal(Signal::CONT);
    publisher.wait_ok();
    let (sent, stalled) = stalled_once(&publisher);
    wait_for_window(&mut inspector, WAKES - 1);
    let (results, lost_windows) = inspector_accounting(&mut inspector);
    assert!(lost_windows > 0, "the stop lost windows");
    assert_eq!(results + lost_windows, WAKES);
    classifier.terminate_ok();
    let node = summary_line(&classifier, "published");
    let array = &node[node.find("array: ").expect("array counts")..];
    // What the publisher could not deliver is what the classifier lost.
    assert_eq!(count_before(array, " frames,"), stalled, "{node}\n{sent}");
    assert_clean(&ns);
}

#[test]
fn an_array_library_that_cannot_be_used_is_a_bad_argument() {
    let ns = Namespace::new("array-bad-library");
    let single = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../classifier-core/data/field.lib"
    );
    for (path, says) in [
        ("/nonexistent/array.lib", "cannot read"),
        (single, "library format version"),
    ] {
        let out = ns
            .command("classifier", &["run", "--array-library", path])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{path}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{path}: {err}");
        assert!(
            err.contains("--array-library") && err.contains(says),
            "{err}"
        );
    }
    assert_clean(&ns);
}

/// The number just before `word` in `text`.
fn count_before(text: &str, word: &str) -> u64 {
    let end = text
        .find(word)
        .unwrap_or_else(|| panic!("no {word:?} in {text}"));
    let start = text[..end].rfind(' ').map_or(0, |i| i + 1);
    text[start..end]
        .parse()
        .unwrap_or_else(|_| panic!("no count before {word:?} in {text}"))
}
