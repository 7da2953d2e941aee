//! `inspector latency [--windows N] [--hop H] [--wait S | --compare] [--json]`: end-to-end
//! latency on two cores, broken down per window, with the CPU price of the wait strategy.
//!
//! Placement: CPU affinity is inherited across `fork`/`exec`, so the inspector pins its own
//! thread to a core just before spawning each child, then pins itself ([`Placement`], `--cores`).
//! One core or no affinity support: runs unpinned, says so.
//!
//! Measured per window: the stages of [`stages`] (publisher send, classifier wake-up, window
//! complete, classification done, result published, inspector wake-up, result taken), which add
//! up to the end-to-end latency. Baseline in the same run: the classifier reports the one-way hop
//! of batches that closed no window (publisher to classifier: the same cores and wait strategy
//! as the window's first hop). CPU time per wall second of each process ([`cpu`]) over the
//! measured windows. The classification stage's peer ([`warm`]): after the stop, the classifier
//! times the same call back to back on its latest window.
//!
//! A poller that shares its core with another pipeline process yields after every poll
//! (`--yield-polls`), so a sender there is not kept waiting for the poller's timeslice.

mod cpu;
mod placement;
mod report;
mod stages;
mod warm;

use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::Context;
use classifier_core::config::WINDOW_LEN;
use pipeline::{ClassificationResult, ServiceNames, WaitArgs, WaitKind};

use crate::monitor::{Event, Flow, Monitor, Receipt};
use crate::procs::{Binaries, Domain, Supervised, ensure_binaries, start_classifier};
use crate::stats::Stats;
use cpu::CpuSnapshot;
use pipeline::Percentiles;
use pipeline::cli::limits;
pub use placement::Placement;
use report::RunReport;
use stages::Breakdown;
use warm::WarmPeer;

#[derive(clap::Args, Clone)]
pub struct Args {
    /// Measure a lateral line (`lateral-line` or a list of u:X:SIDE / p:X1:X2:SIDE channels)
    /// streamed with the array envelope, then the single sensor with the same settings, and
    /// report both and the array's classification stage against the single sensor's.
    #[arg(long)]
    channels: Option<String>,
    /// Windows (results) to measure, 1..=10^6 (with --warmup and --hop: at most 10^5 wakes of
    /// stream, which are simulated before sending).
    #[arg(long, default_value_t = 1000, value_parser = pipeline::cli::range::int_in(1u64, 1_000_000))]
    windows: u64,
    /// Classify a sliding window every H samples (more windows per second of stream),
    /// 1..=65536.
    #[arg(long, default_value_t = 256, value_parser = pipeline::cli::range::int_in(1, limits::MAX_HOP))]
    hop: u64,
    /// Stream speed in multiples of real time, [10^-6, 10^4].
    #[arg(long, default_value_t = 100.0, value_parser = pipeline::cli::range::f64_in(limits::MIN_RATE, limits::MAX_RATE))]
    rate: f64,
    /// Results to discard before measuring (start-up), 0..=10^5.
    #[arg(long, default_value_t = 20, value_parser = pipeline::cli::range::int_in(0u64, 100_000))]
    warmup: u64,
    #[command(flatten)]
    wait: WaitArgs,
    /// Run every wait strategy (event, hybrid, spin) back to back and compare them.
    #[arg(long, conflicts_with = "kind")]
    compare: bool,
    /// Cores of sim-publisher, classifier and inspector, e.g. `0,1,0` (default: per strategy,
    /// see docs/pipeline.md).
    #[arg(long, value_parser = Placement::parse)]
    cores: Option<Placement>,
    /// Nice value of the three processes (negative: they win the CPU against other load on a
    /// shared machine; needs privileges; inherited by the children).
    #[arg(long, allow_hyphen_values = true, value_parser = clap::value_parser!(i32).range(-20..=19))]
    nice: Option<i32>,
    /// Run the three processes SCHED_FIFO at this priority (the publisher one higher, so it
    /// preempts a polling inspector on its core at once). Shields the measurement from other
    /// load on a shared machine, which then gets only the kernel's RT throttling share of a core
    /// that a process polls on (so spin's tail is that throttling). Needs privileges and `chrt`.
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=98))]
    fifo: Option<u8>,
}

/// Pins the calling thread to core `index` if there is one; returns whether it worked.
fn pin(cores: &[core_affinity::CoreId], index: usize) -> bool {
    cores
        .get(index)
        .is_some_and(|&core| core_affinity::set_for_current(core))
}

pub fn run(args: Args, names: &ServiceNames, as_json: bool) -> anyhow::Result<()> {
    let wakes = stream_wakes(&args);
    pipeline::cli::require(wakes <= limits::MAX_PRECOMPUTED_WAKES, || {
        format!(
            "--windows {} --warmup {} --hop {} need {wakes} wakes of stream; at most {} are \
             simulated before sending (fewer windows or a shorter hop)",
            args.windows,
            args.warmup,
            args.hop,
            limits::MAX_PRECOMPUTED_WAKES
        )
    })?;
    let strategies = strategies(&args);
    let binaries = ensure_binaries()?;
    // Read once: the ids are those of this thread's affinity mask, which each run narrows.
    let cores = core_affinity::get_core_ids().unwrap_or_default();
    if let Some(nice) = args.nice {
        rustix::process::setpriority_process(None, nice)
            .with_context(|| format!("setting nice {nice} (needs privileges when negative)"))?;
    }
    let mut reports = Vec::new();
    for wait in strategies {
        let placement = args
            .cores
            .unwrap_or_else(|| Placement::default_for(wait.kind));
        // With --channels: the array run, then its single-sensor peer under the same load.
        let mut runs = vec![args.clone()];
        if args.channels.is_some() {
            runs.push(Args {
                channels: None,
                ..args.clone()
            });
        }
        for run in runs {
            if !as_json {
                eprintln!(
                    "inspector: measuring {} windows, wait {} (hop {}, rate {} x real time, {})",
                    run.windows,
                    wait.describe(),
                    run.hop,
                    run.rate,
                    run.channels
                        .as_deref()
                        .map_or("one sensor".to_string(), |c| format!("channels {c}"))
                );
            }
            reports.push(measure(&run, wait, placement, &cores, &binaries, names)?);
        }
    }
    report::print(&reports, as_json)
}

/// The strategies to run: the one asked for, or every one with `--compare`.
fn strategies(args: &Args) -> Vec<WaitArgs> {
    if args.compare {
        WaitKind::ALL
            .iter()
            .map(|&kind| WaitArgs { kind, ..args.wait })
            .collect()
    } else {
        vec![args.wait]
    }
}

/// What the measurement callback collects.
#[derive(Default)]
struct Collected {
    breakdown: Breakdown,
    batch_hops: Vec<u64>,
    compute: Vec<u64>,
    cpu_start: Option<CpuSnapshot>,
    cpu_end: Option<CpuSnapshot>,
}

/// The measurement in progress: what was collected, when the last result came, why it failed.
struct Measurement<'a> {
    warmup: u64,
    target: u64,
    pids: &'a [u32],
    got: Collected,
    last_result: Instant,
    failure: Option<String>,
}

impl<'a> Measurement<'a> {
    fn new(args: &Args, pids: &'a [u32]) -> Self {
        Self {
            warmup: args.warmup,
            target: args.warmup + args.windows,
            pids,
            got: Collected::default(),
            last_result: Instant::now(),
            failure: None,
        }
    }

    /// Result number `results`: the CPU reading at the end of the warm-up, the windows after it.
    fn on_result(
        &mut self,
        results: u64,
        result: &ClassificationResult,
        receipt: &Receipt,
    ) -> Flow {
        self.last_result = Instant::now();
        let got = &mut self.got;
        if results == self.warmup {
            got.cpu_start = Some(CpuSnapshot::take(self.pids));
        } else if results > self.warmup {
            got.breakdown.push(result, receipt);
            got.compute
                .push(result.result_sent_ns.saturating_sub(result.received_ns));
            if result.batch_hop_ns > 0 {
                got.batch_hops.push(result.batch_hop_ns);
            }
        }
        if results >= self.target {
            got.cpu_end = Some(CpuSnapshot::take(self.pids));
            Flow::Stop
        } else {
            Flow::Continue
        }
    }

    /// Stops when a pipeline process died or results stopped coming.
    fn on_tick(&mut self, classifier: &mut Supervised, stream: &mut Supervised) -> Flow {
        let stream_failed = stream.exited().filter(|s| !s.success());
        if let Some(status) = classifier.exited().or(stream_failed) {
            self.failure = Some(format!("a pipeline process exited early ({status})"));
            Flow::Stop
        } else if self.last_result.elapsed() > Duration::from_secs(120) {
            self.failure = Some("no result for 120 s".to_string());
            Flow::Stop
        } else {
            Flow::Continue
        }
    }

    /// The run's report from what was collected and the monitor's counters.
    fn report(
        &self,
        args: &Args,
        wait: WaitArgs,
        placement: Option<Placement>,
        stats: &Stats,
        warm: Option<WarmPeer>,
    ) -> RunReport {
        let got = &self.got;
        let cpu = match (&got.cpu_start, &got.cpu_end) {
            (Some(start), Some(end)) => end.per_wall_second(start),
            _ => vec![None; 3],
        };
        RunReport {
            channels: args.channels.clone(),
            wait,
            placement,
            hop: args.hop,
            rate: args.rate,
            window: Percentiles::of(&got.breakdown.end_to_end),
            stages: got
                .breakdown
                .per_stage
                .iter()
                .map(|v| (Percentiles::of(v), stages::mean(v)))
                .collect(),
            stage_sum_mismatches: got.breakdown.mismatched,
            incomplete: got.breakdown.incomplete,
            window_mean_ns: stages::mean(&got.breakdown.end_to_end),
            one_way: Percentiles::of(&got.batch_hops),
            compute: Percentiles::of(&got.compute),
            cpu,
            lost_samples: stats.classifier_lost + stats.sample_gaps.lost,
            lost_results: stats.result_gaps.lost,
            warm,
            yield_polls: [false; 2],
        }
    }
}

/// One run: starts the classifier and the stream placed and waiting as asked, measures, stops.
fn measure(
    args: &Args,
    wait: WaitArgs,
    placement: Placement,
    cores: &[core_affinity::CoreId],
    binaries: &Binaries,
    names: &ServiceNames,
) -> anyhow::Result<RunReport> {
    let pinned = cores.len() >= 2;
    if !pinned {
        refuse_unpinned_fifo(args, wait)?;
        eprintln!("inspector: fewer than two cores visible: running unpinned");
    }
    // Declared first so it is dropped last, after every process using it has stopped.
    let domain = Domain::new();
    // No sample subscription here: a second receiver of every batch would be woken with the
    // classifier and delay it (the one-way baseline is the classifier's own).
    let inspector_wait = placement.wait_on(placement.inspector, pinned, wait);
    let classifier_wait = placement.wait_on(placement.classifier, pinned, wait);
    let mut monitor = Monitor::new(names, false, true)?.with_wait(inspector_wait.strategy());
    let (warm_tx, warm_rx) = mpsc::channel();
    let (mut classifier, mut stream) = start_pipeline(
        args,
        classifier_wait,
        placement,
        pinned,
        cores,
        binaries,
        &domain,
        names,
        warm_tx,
    )?;
    if pinned {
        pin(cores, placement.inspector);
    }
    let pids = pids_of(&classifier, &stream);
    if let Some(prio) = args.fifo {
        make_fifo(&pids, prio)?;
    }
    let mut run = Measurement::new(args, &pids);
    let exit = monitor.run(Duration::from_millis(200), |stats, event| match event {
        Event::Result(result, receipt) => run.on_result(stats.results, result, &receipt),
        Event::Tick => run.on_tick(&mut classifier, &mut stream),
    })?;
    stream.stop();
    classifier.stop();
    // The classifier printed it after its stop; its stdout reader hands it over at EOF.
    let warm = warm_rx
        .recv_timeout(Duration::from_secs(2))
        .ok()
        .and_then(|line| WarmPeer::parse(&line, args.channels.is_some()));
    if let Some(why) = &run.failure {
        anyhow::bail!("{why}{}{}", classifier.tail_text(), stream.tail_text());
    }
    anyhow::ensure!(
        exit == crate::monitor::Exit::Stopped,
        "interrupted after {} of {} results",
        monitor.stats.results,
        run.target
    );
    let mut report = run.report(
        args,
        wait,
        pinned.then_some(placement),
        &monitor.stats,
        warm,
    );
    report.yield_polls = [classifier_wait.yield_polls, inspector_wait.yield_polls];
    Ok(report)
}

/// Unpinned SCHED_FIFO pollers could share a core and starve each other and the machine.
fn refuse_unpinned_fifo(args: &Args, wait: WaitArgs) -> anyhow::Result<()> {
    Ok(pipeline::cli::require(
        args.fifo.is_none() || wait.kind == WaitKind::Event,
        || {
            format!(
                "--fifo with --wait {} needs two cores to pin the pollers to",
                wait.kind.name()
            )
        },
    )?)
}

/// Process ids of the classifier, the publisher and the inspector (0 where unknown), the
/// order of the CPU readings and of [`make_fifo`].
fn pids_of(classifier: &Supervised, stream: &Supervised) -> Vec<u32> {
    [classifier.pid(), stream.pid(), Some(std::process::id())]
        .into_iter()
        .map(|p| p.unwrap_or(0))
        .collect()
}

/// SCHED_FIFO for the classifier, the publisher (one higher, so it preempts a polling
/// inspector on its core) and the inspector, in the order of `pids`.
fn make_fifo(pids: &[u32], prio: u8) -> anyhow::Result<()> {
    let prio = u32::from(prio);
    for (pid, prio) in pids.iter().zip([prio, prio + 1, prio]) {
        set_fifo(*pid, prio)?;
    }
    Ok(())
}

/// Makes every thread of `pid` SCHED_FIFO at `priority` (through `chrt`, which util-linux has
/// everywhere; the standard library has no scheduler call), with reset-on-fork: what it starts
/// later (the next strategy's children, its pipe-reader threads) starts as a normal process.
/// Inherited SCHED_FIFO made the next run's classifier a FIFO spinner from its first
/// instruction, on the core where the inspector's thread reading its ready line waited at the
/// same priority: a FIFO task runs until it blocks, so that thread never ran and the run hung.
fn set_fifo(pid: u32, priority: u32) -> anyhow::Result<()> {
    let status = std::process::Command::new("chrt")
        .args([
            "-f",
            "-R",
            "-a",
            "-p",
            &priority.to_string(),
            &pid.to_string(),
        ])
        .stdout(std::process::Stdio::null())
        .status()
        .context("running chrt (util-linux) for --fifo")?;
    anyhow::ensure!(
        status.success(),
        "chrt -f -R -a -p {priority} {pid} failed ({status}): --fifo needs CAP_SYS_NICE"
    );
    Ok(())
}

/// Back-to-back classifications the classifier times after its stop (the warm peer).
const WARM_BENCH_RUNS: usize = 500;

/// Starts the classifier (waits for its ready line) and then the stream, each on its core.
/// The classifier's warm-bench line (printed after its stop) is sent to `warm_line`.
#[allow(clippy::too_many_arguments)]
fn start_pipeline(
    args: &Args,
    wait: WaitArgs,
    placement: Placement,
    pinned: bool,
    cores: &[core_affinity::CoreId],
    binaries: &Binaries,
    domain: &Domain,
    names: &ServiceNames,
    warm_line: mpsc::Sender<String>,
) -> anyhow::Result<(Supervised, Supervised)> {
    if pinned {
        pin(cores, placement.classifier);
    }
    let mut classifier_args = vec!["--hop".to_string(), args.hop.to_string()];
    classifier_args.extend(wait.to_args());
    classifier_args.extend(["--warm-bench".into(), WARM_BENCH_RUNS.to_string()]);
    let on_line = Box::new(move |line: String| {
        if line.starts_with(WarmPeer::LINE_START) {
            let _ = warm_line.send(line);
        }
    });
    let classifier = start_classifier(binaries, domain, names, &classifier_args, Some(on_line))?;
    if pinned {
        pin(cores, placement.publisher);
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
        stream_wakes(args).to_string(),
        "--precompute".into(),
    ];
    let mut stream_args = stream_args;
    if let Some(channels) = &args.channels {
        stream_args.extend(["--envelope".into(), "array".into()]);
        stream_args.extend(["--channels".into(), channels.clone()]);
    }
    let (stream, _) = Supervised::start(
        "sim-publisher",
        &binaries.sim_publisher,
        &stream_args,
        domain,
        None,
    )?;
    Ok((classifier, stream))
}

/// Wakes the publisher streams for `args`: every window (warm-up included) plus slack. The
/// argument ranges keep the product far inside u64.
fn stream_wakes(args: &Args) -> u64 {
    (args.warmup + args.windows) * args.hop / WINDOW_LEN as u64 + 3
}
