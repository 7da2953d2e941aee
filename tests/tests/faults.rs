//! Fault injection with the real binaries: whatever happens to one process, the others keep
//! running, a producer waits for a stalled consumer at most once per stall (a bounded time, not
//! per message), every window is a result or counted as lost, and a clean stop leaves nothing
//! in shared memory.
//!
//! - `a_stopped_classifier_costs_one_bounded_wait_and_every_window_is_accounted_for`: SIGSTOP
//!   the classifier long enough for its sample buffer to fill, then SIGCONT. The publisher keeps
//!   its pace (it gives the stalled subscriber up once), the classifier carries on, and the
//!   inspector's results plus its `lost_windows` equal the windows the publisher sent.
//! - `a_killed_classifier_is_swept_and_replaced`: kill -9 of the classifier mid-stream; its dead
//!   node is swept before its buffer fills (the publisher never stalls), a new classifier takes
//!   over, and results plus lost windows again equal the windows sent.
//! - `a_killed_inspector_under_a_fast_result_rate_stalls_nobody`: kill -9 of the inspector
//!   while results come every 256 samples at full speed; publisher and classifier finish, and a
//!   new inspector gets results.
//! - `a_second_publisher_is_refused_and_the_first_carries_on`: exit 2 with one line; the first
//!   stream is classified without a restart.
//! - `sighup_is_a_clean_stop_for_every_binary`: nothing left in shared memory.
//! - `a_demo_whose_classifier_dies_fails_and_says_how`.
//! - `a_namespace_iceoryx2_cannot_name_is_a_bad_argument_for_every_binary`: empty or longer
//!   than a service name holds, exit 2 with one line that says why (it was exit 1 with
//!   iceoryx2's `ExceedsMaximumLength`, or an empty namespace was taken).
//! - `absurd_benchmark_arguments_are_refused_before_anything_starts`: `inspector latency` and
//!   `throughput` exit 2 with one line from the argument check (they used to start the
//!   pipeline and fail in a child, or overflow).
//!
//! Timing bounds are generous (a loaded 2-core machine); they only catch the old behaviour,
//! where each message waited 10 s for a stalled subscriber.

use std::time::{Duration, Instant};

use lateral_line_tests::checks::{
    assert_refused_as_second, hang_up_cleanly, inspector_accounting, stalled_once, wait_for_window,
};
use lateral_line_tests::{
    Namespace, Proc, assert_clean, bin, field, start_classifier, start_inspector, summary_line,
};
use rustix::process::Signal;

/// Windows (= wakes) of the paced streams: about 12 s at rate 100.
const WAKES: u64 = 30;
const WINDOW: f64 = 4096.0;
/// Samples per second at rate 100.
const RATE_100: f64 = 10_000.0;

fn paced_stream(ns: &Namespace, seed: &str) -> Proc {
    let wakes = WAKES.to_string();
    let args = [
        "stream", "--rate", "100", "--wakes", &wakes, "--seed", seed, "--quiet",
    ];
    Proc::spawn("sim-publisher", ns.command("sim-publisher", &args))
}

#[test]
fn a_stopped_classifier_costs_one_bounded_wait_and_every_window_is_accounted_for() {
    let ns = Namespace::new("sigstop");
    let mut inspector = start_inspector(&ns, &["--json"]);
    let mut classifier = start_classifier(&ns, &["--quiet"]);
    let started = Instant::now();
    let mut publisher = paced_stream(&ns, "11");
    wait_for_window(&mut inspector, 0);
    classifier.signal(Signal::STOP);
    // Its buffer (1024 batches = 6.6 s at rate 100) fills, and then some.
    std::thread::sleep(Duration::from_secs(9));
    classifier.signal(Signal::CONT);
    publisher.wait_ok();
    let elapsed = started.elapsed().as_secs_f64();
    let nominal = WAKES as f64 * WINDOW / RATE_100;
    // Generous: the old policy (10 s per message) would have needed minutes.
    assert!(
        elapsed < nominal + 15.0,
        "the publisher took {elapsed:.1} s for a {nominal:.1} s stream"
    );
    let (sent, stalled) = stalled_once(&publisher);
    assert_eq!(field(&sent, "sent "), WAKES, "{sent}");

    wait_for_window(&mut inspector, WAKES - 1);
    let (results, lost_windows) = inspector_accounting(&mut inspector);
    assert!(lost_windows > 0, "the stop lost windows");
    assert_eq!(results + lost_windows, WAKES);
    classifier.terminate_ok();
    let summary = summary_line(&classifier, "published");
    assert_eq!(field(&summary, "published "), results, "{summary}");
    // What the publisher could not deliver is what the classifier lost.
    assert_eq!(field(&summary, "lost "), stalled, "{summary}");
    assert_clean(&ns);
}

#[test]
fn a_killed_classifier_is_swept_and_replaced() {
    let ns = Namespace::new("kill-classifier");
    let mut inspector = start_inspector(&ns, &["--json"]);
    let killed = start_classifier(&ns, &["--quiet"]);
    let mut publisher = paced_stream(&ns, "12");
    wait_for_window(&mut inspector, 1);
    drop(killed); // SIGKILL
    std::thread::sleep(Duration::from_secs(2));
    let mut classifier = start_classifier(&ns, &["--quiet"]);
    publisher.wait_ok();
    let sent = summary_line(&publisher, "sent");
    assert!(
        sent.contains("(0 stalls)"),
        "the dead node was swept: {sent}"
    );

    wait_for_window(&mut inspector, WAKES - 1);
    let (results, lost_windows) = inspector_accounting(&mut inspector);
    assert!(
        lost_windows > 0,
        "windows of the dead classifier are counted"
    );
    assert_eq!(results + lost_windows, WAKES);
    classifier.terminate_ok();
    assert_clean(&ns);
}

#[test]
fn a_killed_inspector_under_a_fast_result_rate_stalls_nobody() {
    let ns = Namespace::new("kill-inspector");
    let mut classifier = start_classifier(&ns, &["--hop", "256", "--quiet"]);
    let mut killed = start_inspector(&ns, &["--plain"]);
    // 80 windows x 16 results: more than a subscriber buffer (1024) of results.
    let args = [
        "stream",
        "--max-rate",
        "--wakes",
        "80",
        "--seed",
        "13",
        "--quiet",
    ];
    let mut publisher = Proc::spawn("sim-publisher", ns.command("sim-publisher", &args));
    killed.wait_line(|l| l.starts_with("seq="));
    drop(killed); // SIGKILL
    publisher.wait_ok();
    // A new inspector still gets results from the same classifier.
    let mut inspector = start_inspector(&ns, &["--plain", "--results", "3"]);
    let args = [
        "stream",
        "--max-rate",
        "--wakes",
        "2",
        "--seed",
        "14",
        "--quiet",
    ];
    Proc::spawn("sim-publisher", ns.command("sim-publisher", &args)).wait_ok();
    inspector.wait_ok();
    classifier.terminate_ok();
    let summary = summary_line(&classifier, "published");
    // Windows end every 256 samples from sample 4096 on: 80 x 16 - 15, then 2 x 16 - 15.
    assert_eq!(
        field(&summary, "published "),
        80 * 16 - 15 + 2 * 16 - 15,
        "{summary}"
    );
    assert_clean(&ns);
}

#[test]
fn a_second_publisher_is_refused_and_the_first_carries_on() {
    let ns = Namespace::new("second-publisher");
    let mut classifier = start_classifier(&ns, &[]);
    let args = [
        "stream", "--rate", "100", "--wakes", "3", "--seed", "15", "--quiet",
    ];
    let mut first = Proc::spawn("sim-publisher", ns.command("sim-publisher", &args));
    classifier.wait_line(|l| l.starts_with("window"));
    let mut second = Proc::spawn("sim-publisher", ns.command("sim-publisher", &args));
    assert_refused_as_second(&mut second);
    first.wait_ok();
    classifier.wait_line(|l| l.starts_with("window seq=8192..=12287"));
    classifier.terminate_ok();
    let summary = summary_line(&classifier, "published");
    assert!(
        summary.starts_with(
            "published 3 results (0 without label); lost 0 samples, 0 stream restarts"
        ),
        "{summary}"
    );
    assert_clean(&ns);
}

#[test]
fn sighup_is_a_clean_stop_for_every_binary() {
    let ns = Namespace::new("sighup");
    let mut inspector = start_inspector(&ns, &["--plain"]);
    let mut classifier = start_classifier(&ns, &[]);
    let args = ["stream", "--rate", "100", "--seed", "16", "--quiet"];
    let mut publisher = Proc::spawn("sim-publisher", ns.command("sim-publisher", &args));
    inspector.wait_line(|l| l.starts_with("seq="));
    hang_up_cleanly(&mut [&mut publisher, &mut classifier, &mut inspector]);
    assert!(summary_line(&publisher, "sent").ends_with("stopped by signal"));
    assert_clean(&ns);
}

/// Pids of the running children of `parent` named `name`.
fn children_named(parent: u32, name: &str) -> Vec<u32> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        // `pid (comm) state ppid ...`; comm may hold spaces, so split after the last ')'.
        let (Some(open), Some(close)) = (stat.find('('), stat.rfind(')')) else {
            continue;
        };
        let comm = &stat[open + 1..close];
        let ppid = stat[close + 1..].split_whitespace().nth(1);
        if comm == name && ppid == Some(&parent.to_string()) {
            found.push(pid);
        }
    }
    found
}

#[test]
fn a_demo_whose_classifier_dies_fails_and_says_how() {
    let ns = Namespace::new("demo-dies");
    let args = ["demo", "--plain", "--duration", "120", "--rate", "100"];
    let mut demo = Proc::spawn("inspector", ns.command("inspector", &args));
    demo.wait_line(|l| l.starts_with("seq="));
    let pid = demo.pid().expect("demo runs");
    let classifier = children_named(pid, "classifier");
    assert_eq!(classifier.len(), 1, "{classifier:?}");
    let target = rustix::process::Pid::from_raw(classifier[0] as i32).expect("pid");
    rustix::process::kill_process(target, Signal::KILL).expect("kill");
    let status = demo.wait();
    assert_eq!(status.code(), Some(1), "{}", demo.stderr_text());
    let err = demo.stderr_text();
    assert!(
        err.lines()
            .any(|l| l.starts_with("inspector: classifier exited") && l.contains("SIGKILL")),
        "{err}"
    );
    ns.remove_domain_counter();
}

#[test]
fn absurd_benchmark_arguments_are_refused_before_anything_starts() {
    for args in [
        &["--windows", "99999999999999"][..],
        &["--windows", "0"],
        &["--hop", "0"],
        &["--hop", "1000000"],
        &["--rate", "NaN"],
        &["--rate", "1e9"],
        &["--warmup", "99999999999"],
        // Each in range, together 10^5 x 16 wakes of stream to simulate up front.
        &["--windows", "100000", "--hop", "65536"],
    ]
    .map(|a| [&["latency"][..], a].concat())
    .into_iter()
    // More wakes than the stream it starts would simulate up front.
    .chain([vec!["throughput", "--wakes", "1000000"]])
    {
        let out = std::process::Command::new(bin("inspector"))
            .args(&args)
            .output()
            .expect("inspector runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        // Refused by the argument check, not by a child that was started for it.
        assert!(!err.contains("sim-publisher"), "{args:?}: {err}");
    }
}

#[test]
fn a_namespace_iceoryx2_cannot_name_is_a_bad_argument_for_every_binary() {
    let long = "x".repeat(5000);
    for namespace in ["", long.as_str()] {
        for (binary, args) in [
            ("sim-publisher", &["stream", "--wakes", "1"][..]),
            ("classifier", &["run"]),
            ("inspector", &["--plain"]),
        ] {
            let out = std::process::Command::new(bin(binary))
                .args(args)
                .args(["--services", namespace])
                .output()
                .expect("binary runs");
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{binary}: {err}");
            assert_eq!(err.trim_end().lines().count(), 1, "{binary}: {err}");
            assert!(err.contains("namespace"), "{binary}: {err}");
        }
    }
}

/// `10^k` for a power of ten, as the `--help` texts write their limits.
fn power_of_ten(n: u64) -> String {
    let k = n.ilog10();
    assert_eq!(
        10u64.pow(k),
        n,
        "{n} is not a power of ten: its help text needs another form"
    );
    format!("10^{k}")
}

/// The limits the `--help` texts state as literals (a doc comment cannot interpolate a
/// constant) are the ones the parsers enforce: a limit changed in `pipeline` fails here until
/// every help text says it.
#[test]
fn help_texts_state_the_limits_the_parsers_enforce() {
    let namespace = format!(
        "at most {} bytes",
        pipeline::service::ServiceNames::MAX_NAMESPACE_BYTES
    );
    let wakes = power_of_ten(pipeline::cli::limits::MAX_PRECOMPUTED_WAKES);
    for (binary, args, expected) in [
        (
            "sim-publisher",
            &["stream", "--help"][..],
            namespace.clone(),
        ),
        (
            "sim-publisher",
            &["stream", "--help"],
            format!("at most {wakes})"),
        ),
        ("classifier", &["run", "--help"], namespace.clone()),
        ("inspector", &["--help"], namespace.clone()),
        (
            "inspector",
            &["throughput", "--help"],
            format!("2..={wakes} "),
        ),
        (
            "inspector",
            &["latency", "--help"],
            format!("at most {wakes} wakes"),
        ),
    ] {
        let out = std::process::Command::new(bin(binary))
            .args(args)
            .output()
            .expect("binary runs");
        let help = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{binary} {args:?}");
        assert!(
            help.contains(&expected),
            "{binary} {args:?}: {expected:?} not in\n{help}"
        );
    }
}
