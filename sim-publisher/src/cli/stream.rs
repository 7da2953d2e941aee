//! `sim-publisher stream [--rate R | --max-rate] [--wakes N | --scenario FILE] [--seed S] [--noise-free]`
//! `sim-publisher stream --channels LIST|lateral-line --envelope array [...]`
//!
//! With `--envelope array` (and `--channels`, default the lateral line) the stream is a lateral
//! line on `NS/array` instead: wakes of the array envelope, every channel of each frame in one
//! batch, the channel list announced once on `NS/layout` ([`super::stream_array`]);
//! `--nan-every` then hits the first channel, `--dump-dir` writes `t,<channels>` CSV for
//! `classifier file --array`.
//!
//! With `--scenario` the stream plays a timeline instead (docs/scenarios.md): each segment is
//! one wake id of the stream, as long as the file says (whole batches), so windows may span two
//! segments; the segment's label is the truth of its samples.
//!
//! Streams random benchmark-protocol wakes (conventions §7) over iceoryx2, one window
//! (`WINDOW_LEN` samples) per wake, so windows aligned to sequence numbers hold exactly one wake.
//! A background thread simulates the next wakes while the main thread paces the current one, so
//! simulation time does not disturb the send rate. The wake sequence depends only on `--seed`:
//! `--dump-dir` writes every wake as `sim-publisher signal`-style CSV (`t,u`, the exact f32
//! values sent) for offline checks with `classifier file`.

use std::io::Write;
use std::path::PathBuf;
use std::sync::mpsc;

use super::evaluate::EnvelopeArg;
use super::stream_array::{ArrayWakeSource, channel_list, write_array_csv};
use crate::publish::{Pacing, SamplePublisher, WakeOutcome};
use crate::publish_array::{ArrayPublisher, ArrayTruth};
use anyhow::Context;
use classifier_core::WakeLabel;
use classifier_core::config::{DT, WINDOW_LEN};
use pipeline::cli::BadArgument;
use pipeline::cli::limits;
use pipeline::{DEFAULT_NAMESPACE, ServiceNames};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use sim_physics::dataset::draw_random_wake;
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_physics::wake::WakeSpec;

/// Default rate: 20 x real time = 2000 samples/s, one window every ~2 s (watchable).
const DEFAULT_RATE: f64 = 20.0;

/// Sensor noise of the default stream: Gaussian, this fraction of the wake's U' rms.
const NOISE_FRACTION: f64 = 0.02;

#[derive(clap::Args)]
pub struct Args {
    /// Speed in multiples of real time (1 = 100 samples per second), [10^-6, 10^4].
    #[arg(long, default_value_t = DEFAULT_RATE, conflicts_with = "max_rate", value_parser = pipeline::cli::range::f64_in(limits::MIN_RATE, limits::MAX_RATE))]
    rate: f64,
    /// Send as fast as the subscribers accept (backpressure-limited).
    #[arg(long)]
    max_rate: bool,
    /// Number of wakes to send, then exit, 1..=10^9 (default: until SIGINT/SIGTERM/SIGHUP).
    #[arg(long, conflicts_with = "scenario", value_parser = pipeline::cli::range::int_in(1, limits::MAX_WAKES))]
    wakes: Option<u64>,
    /// Play this scenario file (TOML, docs/scenarios.md) once, then exit.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Seed of the wake sequence (default: from the clock; with --scenario, the file's seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Send the simulated U' without sensor noise.
    #[arg(long)]
    noise_free: bool,
    /// Service namespace (`NS/samples`), at most 247 bytes.
    #[arg(long, default_value = DEFAULT_NAMESPACE, value_parser = pipeline::cli::namespace)]
    services: String,
    /// Also write each wake's samples as CSV `t,u` to DIR/wake-NNNNNN.csv.
    #[arg(long)]
    dump_dir: Option<PathBuf>,
    /// Replace the sample at every sequence number s with (s + 1) % N == 0 by NaN (fault
    /// injection: the classifier must flag those windows and carry on).
    #[arg(long, value_parser = pipeline::cli::range::int_in(1, u64::MAX))]
    nan_every: Option<u64>,
    /// Simulate all `--wakes` (at most 10^5) before sending the first sample (steady sending for
    /// benchmarks).
    #[arg(long, requires = "wakes")]
    precompute: bool,
    /// Print only the final summary.
    #[arg(long)]
    quiet: bool,
    /// Wake population: paper (the benchmark protocol, one sensor) or array (a lateral line of
    /// --channels on NS/array; the array envelope).
    #[arg(long, value_enum, default_value = "paper")]
    envelope: EnvelopeArg,
    /// With --envelope array: lateral-line (default) or a comma-separated list of u:X:SIDE and
    /// p:X1:X2:SIDE channels, at most 10.
    #[arg(long, conflicts_with = "scenario")]
    channels: Option<String>,
}

/// One simulated wake, ready to send.
struct Wake {
    truth: Option<WakeLabel>,
    /// U', or for an array wake its interleaved frames.
    samples: Vec<f32>,
    description: String,
    /// An array wake's truth (side, h, yaw, strength).
    array: Option<ArrayTruth>,
}

/// Where the wakes come from: random protocol wakes, or a scenario's segments.
enum Source {
    Random(Box<WakeSource>, Option<u64>),
    Scenario(Box<crate::scenario::Player>),
    Array(Box<ArrayWakeSource>, Option<u64>),
}

impl Source {
    /// The next wake; `None` when there are no more.
    fn next(&mut self, made: u64) -> Option<anyhow::Result<Wake>> {
        match self {
            Source::Random(source, wakes) => {
                wakes.is_none_or(|n| made < n).then(|| source.next_wake())
            }
            Source::Scenario(player) => player.next_segment().map(|played| {
                played.map(|p| Wake {
                    truth: p.truth,
                    samples: p.samples,
                    description: p.description,
                    array: None,
                })
            }),
            Source::Array(source, wakes) => wakes.is_none_or(|n| made < n).then(|| {
                source.next_wake().map(|w| Wake {
                    truth: WakeLabel::from_u8(w.truth.label),
                    samples: w.frames,
                    description: w.description,
                    array: Some(w.truth),
                })
            }),
        }
    }
}

/// Draws and simulates wakes in a fixed order for one seed.
struct WakeSource {
    model: SensorModel,
    rng: ChaCha8Rng,
    noise_free: bool,
}

impl WakeSource {
    fn new(seed: u64, noise_free: bool) -> anyhow::Result<Self> {
        let model =
            SensorModel::new(&SensorConfig::default()).context("building the sensor model")?;
        Ok(Self {
            model,
            rng: ChaCha8Rng::seed_from_u64(seed),
            noise_free,
        })
    }

    fn next_wake(&mut self) -> anyhow::Result<Wake> {
        let (truth, mut samples, description) = simulate_next(&self.model, &mut self.rng)?;
        if !self.noise_free {
            let rms = (samples.iter().map(|&u| f64::from(u).powi(2)).sum::<f64>()
                / samples.len().max(1) as f64)
                .sqrt();
            if rms > 0.0 {
                let noise = Normal::new(0.0, NOISE_FRACTION * rms).context("noise level")?;
                for u in &mut samples {
                    *u = (f64::from(*u) + noise.sample(&mut self.rng)) as f32;
                }
            }
        }
        Ok(Wake {
            truth,
            samples,
            description,
            array: None,
        })
    }
}

/// Draws the next protocol wake (conventions §7) and simulates one window of its U'.
fn simulate_next(
    model: &SensorModel,
    rng: &mut ChaCha8Rng,
) -> anyhow::Result<(Option<WakeLabel>, Vec<f32>, String)> {
    let (label, spec, warmup) = draw_random_wake(rng);
    let signal = model
        .simulate(&spec, warmup)
        .with_context(|| format!("simulating {spec:?}"))?;
    anyhow::ensure!(
        signal.samples.len() == WINDOW_LEN,
        "the simulator returned {} samples, a window is {WINDOW_LEN}",
        signal.samples.len()
    );
    let description = match spec {
        WakeSpec::TwoS { gamma_abs, .. } => format!("2S |Gamma|={gamma_abs:.3}"),
        WakeSpec::TwoP {
            impulse_p,
            x0,
            y0,
            strength_s,
            ..
        } => {
            format!("2P P={impulse_p} X0={x0:.3} Y0={y0:.3} S={strength_s:.3} warm-up={warmup:.2}")
        }
    };
    Ok((signal.label.or(Some(label)), signal.to_f32(), description))
}

fn write_csv(dir: &std::path::Path, wake_id: u64, samples: &[f32]) -> anyhow::Result<()> {
    let path = dir.join(format!("wake-{wake_id:06}.csv"));
    // Complete or absent: a full disk or a stop mid-write leaves no truncated window.
    let file = pipeline::output::AtomicFile::claim("--dump-dir", &path)?;
    let mut out = pipeline::output::buffered(&file)?;
    writeln!(out, "t,u")?;
    for (i, u) in samples.iter().enumerate() {
        // `{}` on f32 prints the shortest text that parses back to the same f32.
        writeln!(out, "{:.2},{}", i as f64 * f64::from(DT), u)?;
    }
    pipeline::output::finish(out)?;
    file.commit()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let precomputed = args.wakes.filter(|_| args.precompute).unwrap_or(0);
    pipeline::cli::require(precomputed <= limits::MAX_PRECOMPUTED_WAKES, || {
        format!(
            "--precompute --wakes {precomputed}: at most {} wakes are simulated before sending",
            limits::MAX_PRECOMPUTED_WAKES
        )
    })?;
    // Checked whole before anything is opened: a bad file publishes nothing.
    let scenario = args
        .scenario
        .as_deref()
        .map(crate::scenario::load)
        .transpose()?;
    let seed = args
        .seed
        .or(scenario.as_ref().map(|s| s.seed))
        .unwrap_or_else(pipeline::run_id);
    if let Some(dir) = &args.dump_dir {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        pipeline::output::sweep_stale(dir);
    }
    let list = array_channels(&args)?;
    let names = ServiceNames::new(&args.services);
    let mut publisher = match &list {
        Some(list) => Out::Array(
            Box::new(ArrayPublisher::new(&names, &list.names, pacing(&args))?),
            list.names.clone(),
        ),
        None => Out::Single(Box::new(SamplePublisher::new(&names, pacing(&args))?)),
    };
    print_start(&args, &names, &publisher, seed);
    let source = match (scenario, list) {
        (Some(scenario), _) => Ok(Source::Scenario(Box::new(crate::scenario::Player::new(
            scenario,
            seed,
            args.noise_free,
        )))),
        (None, Some(list)) => ArrayWakeSource::new(list, seed, args.noise_free)
            .map(|s| Source::Array(Box::new(s), args.wakes)),
        (None, None) => {
            WakeSource::new(seed, args.noise_free).map(|s| Source::Random(Box::new(s), args.wakes))
        }
    };
    let (rx, generator) = spawn_generator(source);
    let mut feed = WakeFeed {
        rx,
        ready: std::collections::VecDeque::new(),
        precompute: args.precompute,
        interrupted: false,
    };
    if args.precompute {
        feed.precompute(&publisher)?;
    }
    while let Some(mut wake) = feed.next(&publisher)? {
        if send_wake(&args, &mut publisher, &mut wake)? == WakeOutcome::Interrupted {
            feed.interrupted = true;
            break;
        }
    }
    let interrupted = feed.interrupted;
    // Dropping the receiver ends the generator's loop at its next send.
    drop(feed);
    let _ = generator.join();
    print_summary(publisher.stats(), interrupted);
    Ok(())
}

/// `--envelope array` and its `--channels` (default the lateral line); `None`: one sensor.
fn array_channels(args: &Args) -> anyhow::Result<Option<sim_physics::array::ChannelList>> {
    match (args.envelope, &args.channels) {
        (EnvelopeArg::Array, channels) => channel_list(channels.as_deref()).map(Some),
        (_, Some(_)) => Err(BadArgument(
            "--channels needs --envelope array (a lateral line streams the array envelope)".into(),
        )
        .into()),
        (EnvelopeArg::Field, None) => Err(BadArgument(
            "--envelope field: the stream draws the paper protocol (one sensor) or the array \
             envelope (--envelope array)"
                .into(),
        )
        .into()),
        (EnvelopeArg::Paper, None) => Ok(None),
    }
}

/// The sending end: one sensor on `NS/samples`, or a lateral line on `NS/array`.
enum Out {
    Single(Box<SamplePublisher>),
    /// The publisher and its channel names.
    Array(Box<ArrayPublisher>, Vec<String>),
}

impl Out {
    fn stream_id(&self) -> u64 {
        match self {
            Out::Single(p) => p.stream_id(),
            Out::Array(p, _) => p.stream_id(),
        }
    }

    fn next_seq(&self) -> u64 {
        match self {
            Out::Single(p) => p.next_seq(),
            Out::Array(p, _) => p.next_seq(),
        }
    }

    fn stats(&self) -> crate::publish::PublishStats {
        match self {
            Out::Single(p) => p.stats(),
            Out::Array(p, _) => p.stats(),
        }
    }

    fn termination_requested(&self) -> bool {
        pipeline::termination_requested()
    }

    /// Sends one wake; returns its id and whether it went out whole.
    fn publish(&mut self, wake: &Wake) -> Result<(u64, WakeOutcome), pipeline::IpcError> {
        match self {
            Out::Single(p) => p.publish_wake(&wake.samples, f64::from(DT), wake.truth),
            Out::Array(p, _) => p.publish_wake(
                &wake.samples,
                f64::from(DT),
                wake.array.unwrap_or(ArrayTruth::NONE),
            ),
        }
    }
}

fn pacing(args: &Args) -> Pacing {
    if args.max_rate {
        Pacing::Max
    } else {
        Pacing::real_time(args.rate)
    }
}

fn print_start(args: &Args, names: &ServiceNames, publisher: &Out, seed: u64) {
    let rate_text = if args.max_rate {
        "max rate".to_string()
    } else {
        format!("{} x real time", args.rate)
    };
    let service = match publisher {
        Out::Single(_) => names.samples(),
        Out::Array(_, channels) => format!(
            "{} ({} channels {}, layout on {})",
            names.array(),
            channels.len(),
            channels.join(","),
            names.layout()
        ),
    };
    println!(
        "streaming on {service} (stream {:016x}, seed {seed}, {rate_text}, {})",
        publisher.stream_id(),
        if args.noise_free {
            "noise-free"
        } else {
            "with sensor noise"
        }
    );
}

/// Simulation runs ahead in its own thread; the channel bound keeps memory small and the order
/// (hence reproducibility) fixed.
fn spawn_generator(
    source: anyhow::Result<Source>,
) -> (
    mpsc::Receiver<anyhow::Result<Wake>>,
    std::thread::JoinHandle<()>,
) {
    let (tx, rx) = mpsc::sync_channel::<anyhow::Result<Wake>>(2);
    let generator = std::thread::spawn(move || {
        let mut source = match source {
            Ok(source) => source,
            Err(e) => {
                let _ = tx.send(Err(e));
                return;
            }
        };
        let mut made = 0u64;
        while let Some(wake) = source.next(made) {
            let failed = wake.is_err();
            if tx.send(wake).is_err() || failed {
                break;
            }
            made += 1;
        }
    });
    (rx, generator)
}

/// The wakes to send, from the generator thread (or all of them up front with `--precompute`).
struct WakeFeed {
    rx: mpsc::Receiver<anyhow::Result<Wake>>,
    ready: std::collections::VecDeque<Wake>,
    precompute: bool,
    /// A termination request arrived (no more wakes are taken).
    interrupted: bool,
}

impl WakeFeed {
    /// Simulates everything first, so sending is not interleaved with simulation bursts (the
    /// latency benchmark shares the publisher's core with another process).
    fn precompute(&mut self, publisher: &Out) -> anyhow::Result<()> {
        while let Some(wake) = self.receive(publisher)? {
            self.ready.push_back(wake);
        }
        Ok(())
    }

    /// The next wake to send; `None` when done or interrupted.
    fn next(&mut self, publisher: &Out) -> anyhow::Result<Option<Wake>> {
        if let Some(wake) = self.ready.pop_front() {
            return Ok(Some(wake));
        }
        if self.precompute || self.interrupted {
            return Ok(None);
        }
        self.receive(publisher)
    }

    /// Waits for the next simulated wake without missing a termination request.
    fn receive(&mut self, publisher: &Out) -> anyhow::Result<Option<Wake>> {
        loop {
            match self.rx.recv_timeout(std::time::Duration::from_millis(100)) {
                Ok(wake) => return wake.map(Some),
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if publisher.termination_requested() {
                        self.interrupted = true;
                        return Ok(None);
                    }
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => return Ok(None),
            }
        }
    }
}

/// Sends one wake (with `--nan-every` faults injected), dumps and reports it.
fn send_wake(args: &Args, publisher: &mut Out, wake: &mut Wake) -> anyhow::Result<WakeOutcome> {
    let first_seq = publisher.next_seq();
    let channels = match publisher {
        Out::Single(_) => 1,
        Out::Array(_, names) => names.len(),
    };
    if let Some(every) = args.nan_every {
        inject_nans(&mut wake.samples, channels, first_seq, every);
    }
    let (wake_id, outcome) = publisher.publish(wake)?;
    match (&args.dump_dir, &*publisher) {
        (Some(dir), Out::Single(_)) => write_csv(dir, wake_id, &wake.samples)?,
        (Some(dir), Out::Array(_, names)) => write_array_csv(dir, wake_id, names, &wake.samples)?,
        (None, _) => {}
    }
    if !args.quiet {
        println!(
            "wake {wake_id} truth={} seq={}..{} {}{}",
            wake.truth.map_or("none", WakeLabel::name),
            first_seq,
            publisher.next_seq(),
            wake.description,
            if outcome == WakeOutcome::Interrupted {
                " (cut short)"
            } else {
                ""
            }
        );
    }
    Ok(outcome)
}

/// NaN at every sequence number `s` with `(s + 1) % every == 0` (in the first of `channels`
/// interleaved channels).
fn inject_nans(samples: &mut [f32], channels: usize, first_seq: u64, every: u64) {
    for (i, frame) in samples.chunks_mut(channels.max(1)).enumerate() {
        if first_seq.saturating_add(i as u64 + 1).is_multiple_of(every) {
            frame[0] = f32::NAN;
        }
    }
}

fn print_summary(stats: crate::publish::PublishStats, interrupted: bool) {
    println!(
        "sent {} wakes, {} samples in {} batches ({} with no subscriber); undelivered samples: \
         no subscriber {}, stalled subscriber {} ({} stalls); {:.3} s sending ({:.0} samples/s){}",
        stats.wakes,
        stats.samples,
        stats.batches,
        stats.unheard_batches,
        stats.unheard_samples,
        stats.stalled_samples,
        stats.stalled_subscribers,
        stats.sending_seconds,
        stats.samples as f64 / stats.sending_seconds.max(1e-9),
        if interrupted {
            "; stopped by signal"
        } else {
            ""
        }
    );
}
