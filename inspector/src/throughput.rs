//! `inspector throughput [--wakes N] [--wait S] [--json]`: the pipeline at full speed.
//!
//! Starts `classifier run` (aligned windows, i.e. hop 4096) and `sim-publisher stream --max-rate
//! --precompute` (every wake simulated before the first sample, so the simulation is not the
//! limit), pinned like `inspector latency`, and measures at the consumer's end: windows per
//! second between the first and the last result, and so samples per second end to end. The
//! publisher's own send rate comes from its summary line. Nothing may be lost (checked).

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::Context;
use classifier_core::config::WINDOW_LEN;
use pipeline::{ServiceNames, WaitArgs};
use serde_json::json;

use crate::monitor::{Event, Flow, Monitor};
use crate::procs::{Binaries, Domain, Supervised, ensure_binaries, start_classifier};
use crate::stats::Stats;

#[derive(clap::Args)]
pub struct Args {
    /// Wakes (= windows) to stream, 2..=10^5 (all simulated before the first sample).
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u64).range(2..=pipeline::cli::limits::MAX_PRECOMPUTED_WAKES))]
    wakes: u64,
    #[command(flatten)]
    wait: WaitArgs,
}

pub fn run(args: Args, names: &ServiceNames, as_json: bool) -> anyhow::Result<()> {
    let binaries = ensure_binaries()?;
    let cores = core_affinity::get_core_ids().unwrap_or_default();
    let pin = |i: usize| {
        cores
            .get(i)
            .is_some_and(|&c| core_affinity::set_for_current(c))
    };
    let domain = Domain::new();
    // The inspector shares core 0 with the publisher: a poll there yields, so the publisher
    // is never kept waiting for the poller's timeslice.
    let inspector_wait = WaitArgs {
        yield_polls: true,
        ..args.wait
    };
    let mut monitor = Monitor::new(names, false, false)?.with_wait(inspector_wait.strategy());
    pin(1);
    // Aligned windows (hop 4096), waiting as asked.
    let mut classifier = start_classifier(&binaries, &domain, names, &args.wait.to_args(), None)?;
    pin(0);
    let summary = Arc::new(Mutex::new(String::new()));
    let mut stream = start_stream(&args, names, &binaries, &domain, Arc::clone(&summary))?;
    let mut timing = Timing::new();
    monitor.run(Duration::from_millis(200), |stats, event| match event {
        Event::Result(..) => timing.on_result(stats.results, args.wakes),
        Event::Tick => timing.on_tick(stats.results, &mut classifier),
    })?;
    wait_for_exit(&mut stream, Duration::from_secs(10));
    stream.stop();
    classifier.stop();
    if let Some(why) = timing.failure {
        anyhow::bail!("{why}{}{}", classifier.tail_text(), stream.tail_text());
    }
    let publisher_line = summary.lock().map(|s| s.clone()).unwrap_or_default();
    print_report(&args, &monitor.stats, &timing, &publisher_line, as_json)
}

/// The stream at full speed, precomputed; its last line (the summary) goes to `summary`.
fn start_stream(
    args: &Args,
    names: &ServiceNames,
    binaries: &Binaries,
    domain: &Domain,
    summary: Arc<Mutex<String>>,
) -> anyhow::Result<Supervised> {
    let stream_args: Vec<String> = [
        "stream",
        "--quiet",
        "--max-rate",
        "--precompute",
        "--seed",
        "1",
        "--services",
        &names.namespace,
        "--wakes",
        &args.wakes.to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let (stream, _) = Supervised::start(
        "sim-publisher",
        &binaries.sim_publisher,
        &stream_args,
        domain,
        Some(Box::new(move |line| {
            if let Ok(mut s) = summary.lock() {
                *s = line;
            }
        })),
    )?;
    Ok(stream)
}

/// The stream exits by itself after its wakes; its summary line is its last.
fn wait_for_exit(stream: &mut Supervised, at_most: Duration) {
    let deadline = Instant::now() + at_most;
    while stream.exited().is_none() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// When the first and the last result came, and why the run failed.
struct Timing {
    first: Option<Instant>,
    last: Instant,
    last_progress: Instant,
    failure: Option<String>,
}

impl Timing {
    fn new() -> Self {
        Self {
            first: None,
            last: Instant::now(),
            last_progress: Instant::now(),
            failure: None,
        }
    }

    fn on_result(&mut self, results: u64, wakes: u64) -> Flow {
        self.last = Instant::now();
        self.last_progress = self.last;
        self.first.get_or_insert(self.last);
        if results >= wakes {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }

    /// Stops when the classifier died or results stopped coming.
    fn on_tick(&mut self, results: u64, classifier: &mut Supervised) -> Flow {
        if let Some(status) = classifier.exited() {
            self.failure = Some(format!("the classifier exited early ({status})"));
            Flow::Stop
        } else if self.last_progress.elapsed() > Duration::from_secs(60) {
            self.failure = Some(format!("stalled after {results} results"));
            Flow::Stop
        } else {
            Flow::Continue
        }
    }

    /// Seconds between the first and the last result.
    fn seconds(&self) -> f64 {
        self.first
            .map_or(0.0, |f| self.last.duration_since(f).as_secs_f64())
    }
}

/// End-to-end rates and losses, as JSON or two lines.
fn print_report(
    args: &Args,
    stats: &Stats,
    timing: &Timing,
    publisher_line: &str,
    as_json: bool,
) -> anyhow::Result<()> {
    let seconds = timing.seconds();
    let windows_per_s = (stats.results.saturating_sub(1)) as f64 / seconds.max(1e-9);
    let samples_per_s = windows_per_s * WINDOW_LEN as f64;
    let lost = stats.classifier_lost + stats.result_gaps.lost;
    if as_json {
        let report = json!({
            "wait": args.wait.kind.name(),
            "windows": stats.results,
            "hop": WINDOW_LEN,
            "end_to_end_windows_per_s": windows_per_s,
            "end_to_end_samples_per_s": samples_per_s,
            "publisher": publisher_line,
            "lost_samples": stats.classifier_lost,
            "lost_results": stats.result_gaps.lost,
            "goal_5m_samples_per_s_met": samples_per_s >= 5e6 && lost == 0,
        });
        println!("{}", serde_json::to_string_pretty(&report).context("json")?);
    } else {
        println!(
            "{} windows end to end in {seconds:.3} s: {windows_per_s:.0} windows/s, \
             {samples_per_s:.0} samples/s; lost samples {}, lost results {}",
            stats.results, stats.classifier_lost, stats.result_gaps.lost
        );
        println!("sim-publisher: {publisher_line}");
    }
    Ok(())
}
