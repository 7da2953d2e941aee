//! `sim-publisher replay FILE [--rate R | --max-rate] [--channels LIST] [--resample]`
//!
//! Publishes a recorded signal on `NS/samples` as one wake without truth, exactly as `stream`
//! sends a simulated one, so `classifier run` classifies it as `classifier file` would. The
//! file is read and checked whole first (docs/scenarios.md, "Recordings"): a bad one costs one
//! line and exit 2 and publishes nothing.

pub mod read;

use std::path::PathBuf;

use classifier_core::config::DT;
use pipeline::cli::{BadArgument, limits};
use pipeline::{DEFAULT_NAMESPACE, ServiceNames};

use crate::publish::{Pacing, SamplePublisher, WakeOutcome};

/// Default rate: real time (a recording is played as it was taken).
const DEFAULT_RATE: f64 = 1.0;

#[derive(clap::Args)]
pub struct Args {
    /// Recording: CSV `t,<channel>...` (as `signal` writes), NPY or WAV, at most 8 MiB and 2^21
    /// values.
    file: PathBuf,
    /// Speed in multiples of real time (1 = 100 samples per second), [10^-6, 10^4].
    #[arg(long, default_value_t = DEFAULT_RATE, conflicts_with = "max_rate", value_parser = pipeline::cli::range::f64_in(limits::MIN_RATE, limits::MAX_RATE))]
    rate: f64,
    /// Send as fast as the subscribers accept (backpressure-limited).
    #[arg(long)]
    max_rate: bool,
    /// The channel to publish, by name (CSV header) or index (NPY, WAV columns from 0); needed
    /// when the file has more than one. The sample stream carries one channel.
    #[arg(long)]
    channels: Option<String>,
    /// Sample interval of a 1-D NPY file, time units (CSV and WAV carry their own).
    #[arg(long, value_parser = pipeline::cli::range::f64_above(0.0, 1.0))]
    dt: Option<f64>,
    /// Resample linearly to the classifier's interval when the file's differs (else refused).
    #[arg(long)]
    resample: bool,
    /// Service namespace (`NS/samples`), at most 247 bytes.
    #[arg(long, default_value = DEFAULT_NAMESPACE, value_parser = pipeline::cli::namespace)]
    services: String,
    /// Print only the final line.
    #[arg(long)]
    quiet: bool,
}

/// The classifier's interval, within the rounding of a printed `t`.
fn same_interval(dt: f64) -> bool {
    (dt - f64::from(DT)).abs() <= 1e-6 * f64::from(DT)
}

/// The one channel to send, at the classifier's interval.
fn samples_of(args: &Args) -> anyhow::Result<Vec<f32>> {
    let shown = args.file.display();
    let wrap = |e: BadArgument| BadArgument(format!("{shown}: {}", e.0));
    let recording = read::read(&args.file).map_err(wrap)?;
    let index = match &args.channels {
        None if recording.channels.len() == 1 => 0,
        None => Err(wrap(BadArgument(format!(
            "{} channels ({}): pick one with --channels",
            recording.names.len(),
            recording.names.join(",")
        ))))?,
        Some(list) => {
            let picked: Vec<&str> = list.split(',').map(str::trim).collect();
            pipeline::cli::require(picked.len() == 1, || {
                format!("--channels {list}: the sample stream carries one channel, give one")
            })?;
            recording
                .names
                .iter()
                .position(|n| n == picked[0])
                .ok_or_else(|| {
                    BadArgument(format!(
                        "--channels {list}: {shown} has {}",
                        recording.names.join(",")
                    ))
                })?
        }
    };
    let dt = match (recording.dt, args.dt) {
        (Some(_), Some(_)) => Err(BadArgument(format!(
            "--dt: {shown} carries its own sample interval"
        )))?,
        (Some(dt), None) | (None, Some(dt)) => dt,
        (None, None) => Err(wrap(BadArgument(
            "no sample interval in the file: give --dt".into(),
        )))?,
    };
    let channel = &recording.channels[index];
    let samples = if same_interval(dt) {
        channel.clone()
    } else if args.resample {
        read::resample(channel, dt, f64::from(DT)).map_err(wrap)?
    } else {
        Err(wrap(BadArgument(format!(
            "sample interval {dt} is not the classifier's {DT} (--resample to resample)"
        ))))?
    };
    Ok(samples.iter().map(|&u| u as f32).collect())
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let samples = samples_of(&args)?;
    let names = ServiceNames::new(&args.services);
    let pacing = if args.max_rate {
        Pacing::Max
    } else {
        Pacing::real_time(args.rate)
    };
    let mut publisher = SamplePublisher::new(&names, pacing)?;
    if !args.quiet {
        println!(
            "replaying {} on {} (stream {:016x}, {} samples)",
            args.file.display(),
            names.samples(),
            publisher.stream_id(),
            samples.len()
        );
    }
    let (_, outcome) = publisher.publish_wake(&samples, f64::from(DT), None)?;
    let stats = publisher.stats();
    println!(
        "sent {} samples in {} batches ({} with no subscriber){}",
        stats.samples,
        stats.batches,
        stats.unheard_batches,
        if outcome == WakeOutcome::Interrupted {
            "; stopped by signal"
        } else {
            ""
        }
    );
    Ok(())
}
