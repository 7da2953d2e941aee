//! Stop signals and crashes with the real binaries: a stop signal is never lost, whatever other
//! signals come around it and whenever it lands, and no crash at any moment blocks a later run.
//!
//! - `stop_signal_storms_at_start_up_are_clean_stops_for_every_binary`: TERM, INT, HUP or QUIT
//!   with USR1, CONT or a second stop signal around it, in both orders, from the moment the
//!   process catches signals, many times per binary: always exit 0, nothing left in shared
//!   memory. (iceoryx2's one "last signal" slot lost the TERM of "TERM, USR1" every time.)
//! - `stop_signal_storms_mid_run_are_clean_stops`: the same against a publisher at rate 1000
//!   with a classifier and an inspector attached.
//! - `demo_with_wakes_ends_when_the_wakes_do`.
//! - `a_second_classifier_is_refused_and_the_first_carries_on`.
//!
//! Each storm thread has its own namespace and runs in parallel with the others; timeouts are
//! generous and only turn a hang into a failure.

use std::process::{Child, Stdio};
use std::time::Duration;

use lateral_line_tests::checks::assert_refused_as_second;
use lateral_line_tests::{
    Namespace, Proc, assert_clean, exit_within_patience, field, start_classifier, start_inspector,
    summary_line, wait_until_catching_stops,
};
use rustix::process::Signal;

/// Signal sequences of a storm: a stop signal with others around it, in both orders.
const STORMS: [&[Signal]; 8] = [
    &[Signal::TERM, Signal::USR1],
    &[Signal::USR1, Signal::TERM],
    &[Signal::TERM, Signal::CONT],
    &[Signal::CONT, Signal::TERM],
    &[Signal::QUIT, Signal::USR1],
    &[Signal::USR1, Signal::HUP, Signal::CONT],
    &[Signal::INT, Signal::QUIT, Signal::TERM],
    &[Signal::CONT, Signal::USR1, Signal::INT],
];

/// Delays after the process catches signals, microseconds: inside its start-up (library load,
/// node and service creation) up to a running loop.
const DELAYS_US: [u64; 5] = [0, 500, 2_000, 8_000, 30_000];

/// Rounds over every storm and delay per binary.
const ROUNDS: usize = 2;

fn send(pid: u32, signals: &[Signal]) {
    let pid = rustix::process::Pid::from_raw(pid as i32).expect("pid");
    for &signal in signals {
        let _ = rustix::process::kill_process(pid, signal);
    }
}

fn spawn_quiet(ns: &Namespace, binary: &str, args: &[&str]) -> Child {
    ns.command(binary, args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("starting {binary}: {e}"))
}

/// Every storm at every delay against `binary args`; returns the failures.
fn storm_one_binary(binary: &'static str, args: &'static [&'static str]) -> Vec<String> {
    let ns = Namespace::new(&format!("storm-{binary}"));
    let mut failures = Vec::new();
    for round in 0..ROUNDS {
        for delay in DELAYS_US {
            for storm in STORMS {
                let mut child = spawn_quiet(&ns, binary, args);
                if !wait_until_catching_stops(&mut child) {
                    failures.push(format!("{binary} exited before catching signals"));
                    continue;
                }
                std::thread::sleep(Duration::from_micros(delay));
                send(child.id(), storm);
                // Shutting down: one more stop signal and a foreign one.
                send(child.id(), &[Signal::TERM, Signal::USR1]);
                let status = exit_within_patience(&mut child, binary);
                if !status.success() {
                    let mut err = String::new();
                    if let Some(mut stderr) = child.stderr.take() {
                        let _ = std::io::Read::read_to_string(&mut stderr, &mut err);
                    }
                    failures.push(format!(
                        "{binary} round {round}, {delay} us, {storm:?}: {status}: {err}"
                    ));
                }
            }
        }
    }
    let left = ns.leftover_files();
    ns.remove_domain_counter();
    if !left.is_empty() {
        failures.push(format!("{binary}: iceoryx2 files left behind: {left:?}"));
    }
    failures
}

#[test]
fn stop_signal_storms_at_start_up_are_clean_stops_for_every_binary() {
    let runs: [(&'static str, &'static [&'static str]); 3] = [
        ("classifier", &["run", "--quiet"]),
        ("sim-publisher", &["stream", "--quiet", "--rate", "0.001"]),
        ("inspector", &["--plain"]),
    ];
    let threads: Vec<_> = runs
        .into_iter()
        .map(|(binary, args)| std::thread::spawn(move || storm_one_binary(binary, args)))
        .collect();
    let failures: Vec<String> = threads
        .into_iter()
        .flat_map(|t| t.join().expect("storm thread"))
        .collect();
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn stop_signal_storms_mid_run_are_clean_stops() {
    for (i, storm) in STORMS.iter().enumerate() {
        let ns = Namespace::new(&format!("midrun{i}"));
        let mut inspector = start_inspector(&ns, &["--plain"]);
        let mut classifier = start_classifier(&ns, &["--quiet"]);
        let args = ["stream", "--rate", "1000", "--seed", "21", "--quiet"];
        let mut publisher = Proc::spawn("sim-publisher", ns.command("sim-publisher", &args));
        inspector.wait_line(|l| l.starts_with("seq="));
        for proc in [&mut publisher, &mut classifier, &mut inspector] {
            send(proc.pid().expect("running"), storm);
            let status = proc.wait();
            assert!(
                status.success(),
                "{storm:?}: {status}: {}",
                proc.stderr_text()
            );
        }
        assert!(summary_line(&publisher, "sent").ends_with("stopped by signal"));
        assert_clean(&ns);
    }
}

#[test]
fn demo_with_wakes_ends_when_the_wakes_do() {
    let ns = Namespace::new("demo-wakes");
    let args = ["demo", "--plain", "--wakes", "3", "--rate", "500"];
    let mut demo = Proc::spawn("inspector", ns.command("inspector", &args));
    demo.wait_ok();
    let summary = summary_line(&demo, "summary ");
    assert_eq!(field(&summary, "results="), 3, "{summary}");
    assert_eq!(field(&summary, "lost_windows="), 0, "{summary}");
    assert_clean(&ns);
}

#[test]
fn a_second_classifier_is_refused_and_the_first_carries_on() {
    let ns = Namespace::new("second-classifier");
    let mut first = start_classifier(&ns, &[]);
    let mut second = Proc::spawn("classifier", ns.command("classifier", &["run"]));
    let err = assert_refused_as_second(&mut second);
    assert!(
        err.starts_with("classifier: another publisher is already streaming on ")
            && err.ends_with("/results"),
        "{err}"
    );
    let args = ["stream", "--rate", "1000", "--wakes", "2", "--seed", "23"];
    Proc::spawn("sim-publisher", ns.command("sim-publisher", &args)).wait_ok();
    first.wait_line(|l| l.starts_with("window seq=4096..=8191"));
    first.terminate_ok();
    let summary = summary_line(&first, "published");
    assert!(summary.starts_with("published 2 results"), "{summary}");
    assert_clean(&ns);
}
