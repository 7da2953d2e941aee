//! What the fault tests of both stream kinds (one sensor in `faults.rs`, a lateral line in
//! `array_pipeline.rs`) check the same way: a stalled subscriber given up once, the windows
//! accounted for, a second process refused in one line, a clean stop on SIGHUP.

use rustix::process::Signal;

use crate::{Proc, field, summary_line};

/// Reads `--json` results until the one of window `index`.
pub fn wait_for_window(inspector: &mut Proc, index: u64) {
    inspector.wait_line(|l| l.contains(&format!("\"window_index\":{index},")));
}

/// Stops the inspector and returns its (results, lost_windows) from the summary line.
pub fn inspector_accounting(inspector: &mut Proc) -> (u64, u64) {
    inspector.terminate_ok();
    let text = inspector.stderr_text();
    let summary = text
        .lines()
        .find(|l| l.starts_with("summary "))
        .unwrap_or_else(|| panic!("no summary in {text}"))
        .to_string();
    (
        field(&summary, "results="),
        field(&summary, "lost_windows="),
    )
}

/// The publisher's `sent` line and the deliveries it discarded for a stalled subscriber,
/// asserting that one stop of a subscriber stalled the publisher once (a second time only if
/// the resumed subscriber stalled again under load), never per batch.
pub fn stalled_once(publisher: &Proc) -> (String, u64) {
    let sent = summary_line(publisher, "sent");
    let stalled = field(&sent, "stalled subscriber ");
    assert!(stalled > 0, "{sent}");
    let stalls = field(&sent[sent.find("stalled subscriber").unwrap_or(0)..], "(");
    assert!((1..=2).contains(&stalls), "{sent}");
    (sent, stalled)
}

/// Waits for `second` and asserts it was refused because another process publishes the
/// same channel: exit 2, one line. Returns that line.
pub fn assert_refused_as_second(second: &mut Proc) -> String {
    let status = second.wait();
    assert_eq!(status.code(), Some(2), "{}", second.stderr_text());
    let err = second.stderr_text();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("another publisher is already streaming"),
        "{err}"
    );
    err
}

/// Sends SIGHUP to each process in turn and asserts that each exits successfully.
pub fn hang_up_cleanly(procs: &mut [&mut Proc]) {
    for proc in procs.iter_mut() {
        proc.signal(Signal::HUP);
        let status = proc.wait();
        assert!(status.success(), "{status}: {}", proc.stderr_text());
    }
}
