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
use crate::procs::{Domain, Supervised, ensure_binaries};

#[derive(clap::Args)]
pub struct Args {
    /// Wakes (= windows) to stream.
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u64).range(2..=1_000_000))]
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
    let mut monitor = Monitor::new(names, false, false)?.with_wait(args.wait.strategy());
    pin(1);
    let mut classifier_args = vec!["run".to_string(), "--quiet".into()];
    classifier_args.extend(["--services".into(), names.namespace.clone()]);
    classifier_args.extend(args.wait.to_args());
    let (mut classifier, _) = Supervised::start(
        "classifier",
        &binaries.classifier,
        &classifier_args,
        &domain,
        None,
    )?;
    pin(0);
    let summary = Arc::new(Mutex::new(String::new()));
    let sink = Arc::clone(&summary);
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
    let (mut stream, _) = Supervised::start(
        "sim-publisher",
        &binaries.sim_publisher,
        &stream_args,
        &domain,
        Some(Box::new(move |line| {
            if let Ok(mut s) = sink.lock() {
                *s = line;
            }
        })),
    )?;
    let mut first: Option<Instant> = None;
    let mut last = Instant::now();
    let mut last_progress = Instant::now();
    let mut failure = None;
    monitor.run(Duration::from_millis(200), |stats, event| match event {
        Event::Result(..) => {
            last = Instant::now();
            last_progress = last;
            first.get_or_insert(last);
            if stats.results >= args.wakes {
                Flow::Stop
            } else {
                Flow::Continue
            }
        }
        Event::Tick => {
            if let Some(status) = classifier.exited() {
                failure = Some(format!("the classifier exited early ({status})"));
                Flow::Stop
            } else if last_progress.elapsed() > Duration::from_secs(60) {
                failure = Some(format!("stalled after {} results", stats.results));
                Flow::Stop
            } else {
                Flow::Continue
            }
        }
    })?;
    // The stream exits by itself after its wakes; its summary line is its last.
    let deadline = Instant::now() + Duration::from_secs(10);
    while stream.exited().is_none() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    stream.stop();
    classifier.stop();
    if let Some(why) = failure {
        anyhow::bail!("{why}{}{}", classifier.tail_text(), stream.tail_text());
    }
    let stats = &monitor.stats;
    let seconds = first.map_or(0.0, |f| last.duration_since(f).as_secs_f64());
    let windows_per_s = (stats.results.saturating_sub(1)) as f64 / seconds.max(1e-9);
    let samples_per_s = windows_per_s * WINDOW_LEN as f64;
    let publisher_line = summary.lock().map(|s| s.clone()).unwrap_or_default();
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
