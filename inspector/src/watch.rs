//! `inspector [--plain|--json]` and the TUI: a [`Monitor`]'s results shown by the front end
//! the mode asks for.

use std::time::Duration;

use pipeline::{ServiceNames, WaitStrategy};

use crate::Mode;
use crate::monitor::{Event, Flow, Monitor};
use crate::stats::Stats;

/// `inspector [--plain|--json]`: watch a running pipeline.
pub fn watch(
    names: &ServiceNames,
    mode: Mode,
    max_results: Option<u64>,
    wait: WaitStrategy,
) -> anyhow::Result<Stats> {
    let monitor = Monitor::new(names, mode == Mode::Tui, false)?.with_wait(wait);
    watch_with(monitor, names, mode, max_results, &mut || None)
}

/// Shows results from `monitor` in `mode`. Stops after `max_results` results, on a signal (or
/// `q` in the UI), or when `stop_reason` returns a reason (checked every tick; printed).
pub fn watch_with(
    mut monitor: Monitor,
    names: &ServiceNames,
    mode: Mode,
    max_results: Option<u64>,
    stop_reason: &mut dyn FnMut() -> Option<String>,
) -> anyhow::Result<Stats> {
    if mode == Mode::Tui {
        crate::tui::run(&mut monitor, names, max_results, stop_reason)?;
        crate::output::print_summary(mode, &monitor.stats);
        return Ok(monitor.stats);
    }
    // Ready line (stderr, so stdout stays one line per result): the subscriber exists now.
    // `--plain` also prints one line per change event of the node's tracker.
    let track = match mode {
        Mode::Plain => Some(crate::track::TrackWatch::open(names)?),
        _ => None,
    };
    let print_changes = || match &track {
        Some(t) => t.print_changes(),
        None => Ok(()),
    };
    eprintln!("inspector: watching {}", names.results());
    let mut reason = None;
    let mut failure = None;
    monitor.run(Duration::from_millis(100), |stats, event| match event {
        Event::Result(result, receipt) => {
            if let Err(e) = print_changes() {
                failure.get_or_insert(e);
            }
            crate::output::print_result(mode, result, receipt.latency_ns, stats);
            if max_results.is_some_and(|n| stats.results >= n) {
                Flow::Stop
            } else {
                Flow::Continue
            }
        }
        Event::Tick => match stop_reason() {
            _ if failure.is_some() => Flow::Stop,
            Some(why) => {
                reason = Some(why);
                Flow::Stop
            }
            None => Flow::Continue,
        },
    })?;
    // The state of the last window follows its result.
    if track.is_some() {
        std::thread::sleep(Duration::from_millis(50));
        print_changes()?;
    }
    if let Some(e) = failure {
        return Err(e);
    }
    if let Some(why) = reason {
        eprintln!("inspector: {why}");
    }
    crate::output::print_summary(mode, &monitor.stats);
    Ok(monitor.stats)
}
