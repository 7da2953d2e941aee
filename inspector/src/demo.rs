//! `inspector demo [--plain] [--duration SECS] [--channels LIST|lateral-line]`: the whole
//! pipeline from one command. With `--channels` the stream is a lateral line (the array
//! envelope) and the classifier answers with the array library: the terminal UI then shows the
//! channels as a heat map and the body with the estimated wake next to the true one.
//!
//! Order matters for "nothing lost": the inspector subscribes to the results first, then starts
//! the classifier and waits for its ready line (its subscriber exists), then starts the stream.
//! On exit — duration over, the `--wakes` sent, a stop signal, `q` in the UI, or a child
//! dying — the stream is stopped
//! first, then the classifier, both with SIGTERM so they remove their iceoryx2 resources; the
//! inspector's own resources go when it returns.

use std::time::{Duration, Instant};

use pipeline::ServiceNames;
use pipeline::cli::{limits, range};

use crate::Mode;
use crate::monitor::Monitor;
use crate::procs::{Domain, Supervised, ensure_binaries};
use crate::watch::watch_with;

#[derive(clap::Args)]
pub struct Args {
    /// Stop after this many seconds, (0, 10^6] (default: until Ctrl-C / `q`).
    #[arg(long, value_parser = range::f64_above(0.0, limits::MAX_DURATION_S))]
    duration: Option<f64>,
    /// Stream speed in multiples of real time, [10^-6, 10^4] (default: the stream's demo rate).
    #[arg(long, value_parser = range::f64_in(limits::MIN_RATE, limits::MAX_RATE))]
    rate: Option<f64>,
    /// Seed of the wake sequence (default: random).
    #[arg(long)]
    seed: Option<u64>,
    /// Number of wakes to stream, 1..=10^9 (default: unlimited).
    #[arg(long, value_parser = range::int_in(1, limits::MAX_WAKES))]
    wakes: Option<u64>,
    /// Also classify sliding windows every H samples, 1..=65536.
    #[arg(long, value_parser = range::int_in(1, limits::MAX_HOP))]
    hop: Option<u64>,
    /// Library file for the classifier, at most 8 MiB (default: the embedded library of
    /// `--feature-set`).
    #[arg(long, value_parser = parse_library)]
    library: Option<std::path::PathBuf>,
    /// Embedded library when `--library` is not given. The demo shows the field set (wakes at
    /// any distance, strength and noise, with `unknown`); `paper` is the paper's (mu, a, sigma)
    /// method exactly.
    #[arg(long, default_value = "field", value_parser = ["paper", "enhanced", "field"])]
    feature_set: String,
    /// Stream a lateral line: `lateral-line` (the committed array library's channels) or a
    /// list of u:X:SIDE and p:X1:X2:SIDE channels (then give --array-library for them).
    #[arg(long)]
    channels: Option<String>,
    /// Array library for the classifier, for a --channels list other than the lateral line.
    #[arg(long, requires = "channels")]
    array_library: Option<std::path::PathBuf>,
}

/// `--library`: loaded here as the classifier will load it, so a file it would refuse is a
/// one-line argument error of the demo (exit 2) instead of a child that fails to start.
fn parse_library(text: &str) -> Result<std::path::PathBuf, String> {
    let path = std::path::PathBuf::from(text);
    match pipeline::input::load_library(&path) {
        Ok(_) => Ok(path),
        // clap names the path already: only the causes below the line that names it.
        Err(e) => Err(e
            .chain()
            .skip(1)
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join(": ")),
    }
}

pub fn run(args: Args, names: &ServiceNames, mode: Mode) -> anyhow::Result<()> {
    let binaries = ensure_binaries()?;
    // Declared first so it is dropped last, after every process using it has stopped.
    let domain = Domain::new();
    let say = |line: &str| {
        if mode != Mode::Tui {
            eprintln!("inspector: {line}");
        }
    };
    say(&domain.describe());
    let monitor = Monitor::new(names, mode == Mode::Tui, false)?;
    let started = Supervised::start(
        "classifier",
        &binaries.classifier,
        &classifier_args(&args, names),
        &domain,
        None,
    );
    let Some((mut classifier, ready)) = unless_stopped(started)? else {
        return Ok(());
    };
    say(&ready);
    let started = Supervised::start(
        "sim-publisher",
        &binaries.sim_publisher,
        &stream_args(&args, names),
        &domain,
        None,
    );
    let Some((mut stream, ready)) = unless_stopped(started)? else {
        return Ok(());
    };
    say(&ready);
    let mut watch = StopWatch::new(args.duration.map(Duration::from_secs_f64));
    let stats = watch_with(monitor, names, mode, None, &mut || {
        watch.stop_reason(&mut classifier, &mut stream)
    });
    let stream_end = stream.stop();
    let classifier_end = classifier.stop();
    say(&format!(
        "stopped sim-publisher ({stream_end}) and classifier ({classifier_end})"
    ));
    drop(stream);
    drop(classifier);
    drop(domain);
    stats?;
    match watch.died {
        Some(why) => anyhow::bail!("{why}"),
        None => Ok(()),
    }
}

/// A child that could not start because a stop signal (sent to the whole process group, e.g.
/// Ctrl-C) stopped it first is the demo's clean stop: `None`.
fn unless_stopped<T>(started: anyhow::Result<T>) -> anyhow::Result<Option<T>> {
    match started {
        Ok(child) => Ok(Some(child)),
        Err(_) if pipeline::stop::requested() => Ok(None),
        Err(e) => Err(e),
    }
}

/// `classifier run` with the demo's hop and library.
fn classifier_args(args: &Args, names: &ServiceNames) -> Vec<String> {
    let mut classifier_args = vec!["run".to_string(), "--quiet".into()];
    classifier_args.extend(["--services".to_string(), names.namespace.clone()]);
    if let Some(hop) = args.hop {
        classifier_args.extend(["--hop".to_string(), hop.to_string()]);
    }
    match &args.library {
        Some(library) => {
            classifier_args.extend(["--library".to_string(), library.display().to_string()])
        }
        None => classifier_args.extend(["--feature-set".to_string(), args.feature_set.clone()]),
    }
    if let Some(library) = &args.array_library {
        classifier_args.extend(["--array-library".to_string(), library.display().to_string()]);
    }
    classifier_args
}

/// `sim-publisher stream` with the demo's rate, seed and wakes.
fn stream_args(args: &Args, names: &ServiceNames) -> Vec<String> {
    let mut stream_args = vec!["stream".to_string(), "--quiet".into()];
    stream_args.extend(["--services".to_string(), names.namespace.clone()]);
    if let Some(rate) = args.rate {
        stream_args.extend(["--rate".to_string(), rate.to_string()]);
    }
    if let Some(seed) = args.seed {
        stream_args.extend(["--seed".to_string(), seed.to_string()]);
    }
    if let Some(wakes) = args.wakes {
        stream_args.extend(["--wakes".to_string(), wakes.to_string()]);
    }
    if let Some(channels) = &args.channels {
        stream_args.extend(["--envelope", "array", "--channels", channels].map(String::from));
    }
    stream_args
}

/// How long the demo waits for the last results once a finite stream (`--wakes`) ended: the
/// classifier publishes a window's result as soon as its last samples arrive.
const RESULTS_DRAIN: Duration = Duration::from_secs(1);

/// Decides when the demo ends: duration over, a finite stream ended, or a child exited.
struct StopWatch {
    started: Instant,
    duration: Option<Duration>,
    /// When the stream ended by itself (its `--wakes` were sent).
    stream_done: Option<Instant>,
    /// Set when a child died: the demo then fails with that reason.
    died: Option<String>,
}

impl StopWatch {
    fn new(duration: Option<Duration>) -> Self {
        Self {
            started: Instant::now(),
            duration,
            stream_done: None,
            died: None,
        }
    }

    fn stop_reason(
        &mut self,
        classifier: &mut Supervised,
        stream: &mut Supervised,
    ) -> Option<String> {
        if self.duration.is_some_and(|d| self.started.elapsed() >= d) {
            return Some("duration reached".to_string());
        }
        if let Some(status) = classifier.exited() {
            let why = format!("classifier exited ({status}){}", classifier.tail_text());
            // Exit 0 is a clean stop (a signal to the whole process group, e.g. Ctrl-C).
            if !status.success() {
                self.died = Some(why.clone());
            }
            return Some(why);
        }
        if let Some(done) = self.stream_done {
            return (done.elapsed() >= RESULTS_DRAIN)
                .then(|| "the stream's wakes were sent".into());
        }
        if let Some(status) = stream.exited() {
            if !status.success() {
                let why = format!("sim-publisher exited ({status}){}", stream.tail_text());
                self.died = Some(why.clone());
                return Some(why);
            }
            // A finite stream (--wakes) ended: let the last results arrive, then stop.
            self.stream_done = Some(Instant::now());
        }
        None
    }
}
