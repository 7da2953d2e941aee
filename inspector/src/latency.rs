//! `inspector latency [--windows N] [--hop H] [--json]`: end-to-end latency on two cores.
//!
//! Placement: CPU affinity is inherited across `fork`/`exec`, so the inspector pins its own
//! thread to a core just before spawning each child. `sim-publisher` and the inspector share
//! core 0 (the publisher sleeps between batches, the inspector only wakes on messages), the
//! classifier has core 1 to itself. One core or no affinity support: runs unpinned, says so.
//!
//! Measured per window: publisher's `sent_ns` of the batch holding the window's last sample to
//! the inspector's receipt of the result (both `CLOCK_MONOTONIC`), i.e. two iceoryx2 hops plus
//! the classification. Baseline in the same run: the inspector also subscribes to the samples,
//! and every batch's one-way latency (publisher send to inspector receipt, one hop, same payload
//! and event wake-up path) is recorded. Lost samples: the classifier's sequence-gap count plus
//! the inspector's own on the sample stream; lost results: result sequence gaps.

use std::time::{Duration, Instant};

use anyhow::Context;
use classifier_core::config::WINDOW_LEN;
use pipeline::ServiceNames;
use serde_json::json;

use crate::monitor::{Event, Flow, Monitor, Percentiles};
use crate::procs::{Domain, Supervised, ensure_binaries};

#[derive(clap::Args)]
pub struct Args {
    /// Windows (results) to measure.
    #[arg(long, default_value_t = 1000)]
    windows: u64,
    /// Classify a sliding window every H samples (more windows per second of stream).
    #[arg(long, default_value_t = 256)]
    hop: u64,
    /// Stream speed in multiples of real time.
    #[arg(long, default_value_t = 100.0)]
    rate: f64,
    /// Core of the inspector (0: with the publisher, 1: with the classifier).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u8).range(0..=1))]
    inspector_core: u8,
    /// Results to discard before measuring (start-up).
    #[arg(long, default_value_t = 20)]
    warmup: u64,
}

/// Pins the calling thread to `core` if there is one; returns whether it worked.
fn pin(cores: &[core_affinity::CoreId], index: usize) -> bool {
    cores
        .get(index)
        .is_some_and(|&core| core_affinity::set_for_current(core))
}

fn us(ns: u64) -> f64 {
    ns as f64 / 1e3
}

pub fn run(args: Args, names: &ServiceNames, as_json: bool) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.windows > 0 && args.hop > 0,
        "--windows and --hop must be positive"
    );
    let binaries = ensure_binaries()?;
    let cores = core_affinity::get_core_ids().unwrap_or_default();
    let pinned = cores.len() >= 2;
    if !pinned {
        eprintln!("inspector: fewer than two cores visible: running unpinned");
    }

    let domain = Domain::new();
    let mut monitor = Monitor::new(names, true, true)?;
    if pinned {
        pin(&cores, 1);
    }
    let classifier_args = vec![
        "run".to_string(),
        "--quiet".into(),
        "--services".into(),
        names.namespace.clone(),
        "--hop".into(),
        args.hop.to_string(),
    ];
    let (mut classifier, _) = Supervised::start(
        "classifier",
        &binaries.classifier,
        &classifier_args,
        &domain,
        None,
    )?;
    if pinned {
        pin(&cores, 0);
    }
    let stream_args = vec![
        "stream".to_string(),
        "--quiet".into(),
        "--services".into(),
        names.namespace.clone(),
        "--rate".into(),
        args.rate.to_string(),
        "--seed".into(),
        "1".into(),
        // Enough wakes for every window (plus slack), simulated before sending starts so the
        // publisher's core sees no simulation bursts during the measurement.
        "--wakes".into(),
        ((args.warmup + args.windows) * args.hop / WINDOW_LEN as u64 + 3).to_string(),
        "--precompute".into(),
    ];
    let (mut stream, _) = Supervised::start(
        "sim-publisher",
        &binaries.sim_publisher,
        &stream_args,
        &domain,
        None,
    )?;
    if pinned {
        pin(&cores, usize::from(args.inspector_core));
    }
    if !as_json {
        eprintln!(
            "inspector: measuring {} windows (hop {}, rate {} x real time){}",
            args.windows,
            args.hop,
            args.rate,
            if pinned {
                ", stream+inspector on core 0, classifier on core 1"
            } else {
                ""
            }
        );
    }

    let target = args.warmup + args.windows;
    let mut measured: Vec<u64> = Vec::with_capacity(args.windows as usize);
    let mut baseline_from = None;
    let mut last_result = Instant::now();
    let mut failure = None;
    let exit = monitor.run(Duration::from_millis(200), |stats, event| match event {
        Event::Result(_, latency) => {
            last_result = Instant::now();
            if stats.results > args.warmup {
                measured.push(latency);
            } else if stats.results == args.warmup {
                baseline_from = Some(stats.baseline_ns.len());
            }
            if stats.results >= target {
                Flow::Stop
            } else {
                Flow::Continue
            }
        }
        Event::Tick => {
            let stream_failed = stream.exited().filter(|s| !s.success());
            if let Some(status) = classifier.exited().or(stream_failed) {
                failure = Some(format!("a pipeline process exited early ({status})"));
                Flow::Stop
            } else if last_result.elapsed() > Duration::from_secs(120) {
                failure = Some("no result for 120 s".to_string());
                Flow::Stop
            } else {
                Flow::Continue
            }
        }
    })?;
    stream.stop();
    classifier.stop();
    if let Some(why) = failure {
        anyhow::bail!("{why}{}{}", classifier.tail_text(), stream.tail_text());
    }
    anyhow::ensure!(
        exit == crate::monitor::Exit::Stopped,
        "interrupted after {} of {target} results",
        monitor.stats.results
    );
    let stats = &monitor.stats;
    let baseline = &stats.baseline_ns[baseline_from.unwrap_or(0).min(stats.baseline_ns.len())..];
    let window = Percentiles::of(&measured);
    let compute_from = stats.compute_ns.len().saturating_sub(measured.len());
    let compute = Percentiles::of(&stats.compute_ns[compute_from..]);
    let raw = Percentiles::of(baseline);
    let lost_samples = stats.classifier_lost + stats.sample_gaps.lost;
    let lost_results = stats.result_gaps.lost;

    if as_json {
        let p = |p: &Percentiles| {
            json!({"count": p.count, "p50_us": us(p.p50), "p99_us": us(p.p99),
                   "p99_9_us": us(p.p999), "max_us": us(p.max)})
        };
        let report = json!({
            "windows": window.count,
            "hop": args.hop,
            "rate": args.rate,
            "pinned": pinned,
            "window_latency": p(&window),
            "iceoryx2_one_way": p(&raw),
            "classifier_compute": p(&compute),
            "lost_samples": lost_samples,
            "lost_results": lost_results,
            "goal_p99_us": 100.0,
            "goal_met": us(window.p99) <= 100.0,
        });
        println!("{}", serde_json::to_string_pretty(&report).context("json")?);
    } else {
        println!(
            "{:<28} {:>8} {:>10} {:>10} {:>10} {:>10}",
            "", "count", "p50 us", "p99 us", "p99.9 us", "max us"
        );
        for (name, p) in [
            ("window (send -> result)", &window),
            ("iceoryx2 one-way (batch)", &raw),
            ("classifier compute", &compute),
        ] {
            println!(
                "{name:<28} {:>8} {:>10.1} {:>10.1} {:>10.1} {:>10.1}",
                p.count,
                us(p.p50),
                us(p.p99),
                us(p.p999),
                us(p.max)
            );
        }
        println!("lost samples: {lost_samples}, lost results: {lost_results}");
        println!(
            "goal p99 <= 100 us: {}",
            if us(window.p99) <= 100.0 {
                "met"
            } else {
                "NOT met"
            }
        );
    }
    Ok(())
}
