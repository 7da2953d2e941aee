//! `inspector throughput [--wakes N] [--wait S] [--json]`: the pipeline at full speed.
//!
//! Starts `classifier run` (aligned windows, i.e. hop 4096) and `sim-publisher stream --max-rate
//! --precompute` (every wake simulated before the first sample, so the simulation is not the
//! limit), pinned like `inspector latency`, and measures at the consumer's end: windows per
//! second between the first and the last result, and so frames (one sample of every channel)
//! and samples per second end to end. The publisher's own send rate comes from its summary
//! line. Nothing may be lost (checked).
//!
//! `--channels LIST|lateral-line`: a lateral line (array envelope, array classifier) first,
//! then the single sensor with as many wakes, and the array's rate against the single sensor's.
//! A lateral line's samples are its frames times its channels (as many as its windows'
//! estimates name): the 5 M samples/s goal counts every channel's samples, as a single
//! sensor's counts its one.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::Context;
use classifier_core::config::WINDOW_LEN;
use pipeline::{ServiceNames, WaitArgs};
use serde_json::json;

use crate::monitor::{Event, Flow, Monitor};
use crate::procs::{Binaries, Domain, Supervised, ensure_binaries, start_classifier};

#[derive(clap::Args)]
pub struct Args {
    /// Wakes (= windows) to stream, 2..=10^5 (all simulated before the first sample; default
    /// 2000, with --channels 200).
    #[arg(long, value_parser = clap::value_parser!(u64).range(2..=pipeline::cli::limits::MAX_PRECOMPUTED_WAKES))]
    wakes: Option<u64>,
    /// Stream a lateral line (`lateral-line` or a channel list), then the single sensor.
    #[arg(long)]
    channels: Option<String>,
    #[command(flatten)]
    wait: WaitArgs,
}

/// One measured pass: the channels streamed (`None`: one sensor) and what came out.
struct Pass {
    channels: Option<String>,
    windows: u64,
    windows_per_s: f64,
    /// Samples per frame: 1 for one sensor, the lateral line's channel count.
    channels_per_frame: u64,
    lost_samples: u64,
    lost_results: u64,
    publisher: String,
}

pub fn run(args: Args, names: &ServiceNames, as_json: bool) -> anyhow::Result<()> {
    let binaries = ensure_binaries()?;
    let wakes = args
        .wakes
        .unwrap_or(if args.channels.is_some() { 200 } else { 2000 });
    let mut passes = Vec::new();
    for channels in [args.channels.clone(), None]
        .into_iter()
        .take(1 + usize::from(args.channels.is_some()))
    {
        passes.push(measure(&args, wakes, channels, &binaries, names)?);
    }
    print_report(&args, &passes, as_json)
}

impl Pass {
    fn frames_per_s(&self) -> f64 {
        self.windows_per_s * WINDOW_LEN as f64
    }

    /// Every channel's samples: frames times channels.
    fn samples_per_s(&self) -> f64 {
        self.frames_per_s() * self.channels_per_frame as f64
    }

    /// The goal: at least 5 M samples/s end to end, nothing lost.
    fn goal_met(&self) -> bool {
        self.samples_per_s() >= 5e6 && self.lost_samples + self.lost_results == 0
    }
}

fn measure(
    args: &Args,
    wakes: u64,
    channels: Option<String>,
    binaries: &Binaries,
    names: &ServiceNames,
) -> anyhow::Result<Pass> {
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
    let mut classifier = start_classifier(binaries, &domain, names, &args.wait.to_args(), None)?;
    pin(0);
    let summary = Arc::new(Mutex::new(String::new()));
    let mut stream = start_stream(
        wakes,
        channels.as_deref(),
        names,
        binaries,
        &domain,
        Arc::clone(&summary),
    )?;
    let mut timing = Timing::new();
    monitor.run(Duration::from_millis(200), |stats, event| match event {
        Event::Result(..) => {
            timing.on_estimate(stats.array.last.as_ref());
            timing.on_result(stats.results, wakes)
        }
        Event::Tick => timing.on_tick(stats.results, &mut classifier),
    })?;
    wait_for_exit(&mut stream, Duration::from_secs(10));
    stream.stop();
    classifier.stop();
    if let Some(why) = timing.failure {
        anyhow::bail!("{why}{}{}", classifier.tail_text(), stream.tail_text());
    }
    let publisher = summary.lock().map(|s| s.clone()).unwrap_or_default();
    let stats = &monitor.stats;
    let channels_per_frame = match channels {
        None => 1,
        Some(_) if timing.channels > 0 => timing.channels,
        Some(_) => anyhow::bail!(
            "no array estimate came with the {} results, so the samples per frame are unknown",
            stats.results
        ),
    };
    Ok(Pass {
        channels,
        channels_per_frame,
        windows: stats.results,
        windows_per_s: (stats.results.saturating_sub(1)) as f64 / timing.seconds().max(1e-9),
        lost_samples: stats.classifier_lost,
        lost_results: stats.result_gaps.lost,
        publisher,
    })
}

/// The stream at full speed, precomputed; its last line (the summary) goes to `summary`.
fn start_stream(
    wakes: u64,
    channels: Option<&str>,
    names: &ServiceNames,
    binaries: &Binaries,
    domain: &Domain,
    summary: Arc<Mutex<String>>,
) -> anyhow::Result<Supervised> {
    let mut stream_args: Vec<String> = [
        "stream",
        "--quiet",
        "--max-rate",
        "--precompute",
        "--seed",
        "1",
        "--services",
        &names.namespace,
        "--wakes",
        &wakes.to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if let Some(channels) = channels {
        stream_args.extend(["--envelope", "array", "--channels", channels].map(String::from));
    }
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
    /// The most channels an array window's estimate named (0: none seen).
    channels: u64,
}

impl Timing {
    fn new() -> Self {
        Self {
            first: None,
            last: Instant::now(),
            last_progress: Instant::now(),
            failure: None,
            channels: 0,
        }
    }

    /// Counts the channels of the estimate that came with a result.
    fn on_estimate(&mut self, estimate: Option<&pipeline::ArrayEstimate>) {
        if let Some(e) = estimate {
            self.channels = self.channels.max(u64::from(e.channels));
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

/// End-to-end rates and losses, as JSON or two lines per pass (and the array's rate against
/// the single sensor's).
fn print_report(args: &Args, passes: &[Pass], as_json: bool) -> anyhow::Result<()> {
    let json_of = |p: &Pass| {
        json!({
            "channels": p.channels,
            "channels_per_frame": p.channels_per_frame,
            "wait": args.wait.kind.name(),
            "windows": p.windows,
            "hop": WINDOW_LEN,
            "end_to_end_windows_per_s": p.windows_per_s,
            "end_to_end_frames_per_s": p.frames_per_s(),
            "end_to_end_samples_per_s": p.samples_per_s(),
            "publisher": p.publisher,
            "lost_samples": p.lost_samples,
            "lost_results": p.lost_results,
            "goal_5m_samples_per_s_met": p.goal_met(),
        })
    };
    let ratio = match passes {
        [array, single] => Some(array.windows_per_s / single.windows_per_s.max(1e-9)),
        _ => None,
    };
    if as_json {
        let report = match passes {
            [one] => json_of(one),
            many => json!({
                "runs": many.iter().map(json_of).collect::<Vec<_>>(),
                "array_over_single_windows_per_s": ratio,
            }),
        };
        println!("{}", serde_json::to_string_pretty(&report).context("json")?);
        return Ok(());
    }
    for p in passes {
        let what = p
            .channels
            .as_deref()
            .map_or("one sensor".to_string(), |c| format!("channels {c}"));
        println!(
            "{what}: {} windows end to end: {:.0} windows/s, {:.0} frames/s x {} channel(s) = \
             {:.0} samples/s (goal >= 5 M samples/s: {}); lost samples {}, lost results {}",
            p.windows,
            p.windows_per_s,
            p.frames_per_s(),
            p.channels_per_frame,
            p.samples_per_s(),
            if p.goal_met() { "met" } else { "not met" },
            p.lost_samples,
            p.lost_results
        );
        // The publisher counts a lateral line's frames as its samples.
        let frames = if p.channels_per_frame > 1 {
            format!(
                " (its samples: frames of {} channels)",
                p.channels_per_frame
            )
        } else {
            String::new()
        };
        println!("sim-publisher: {}{frames}", p.publisher);
    }
    if let Some(ratio) = ratio {
        println!("array windows/s over single-sensor windows/s: {ratio:.3}");
    }
    Ok(())
}
