//! `sim-publisher replay FILE [--rate R | --max-rate] [--channels LIST] [--resample]`
//!
//! Publishes a recorded signal as one wake without truth, exactly as `stream` sends a simulated
//! one, so `classifier run` classifies it as `classifier file` would: one channel on
//! `NS/samples`, several (`--channels LIST|lateral-line`) on `NS/array` with their names
//! announced on `NS/layout`, as `stream --channels` sends a lateral line. The file is read and
//! checked whole first (docs/scenarios.md, "Recordings"): a bad one costs one line and exit 2
//! and publishes nothing.

pub mod read;

use std::path::PathBuf;

use classifier_core::config::DT;
use pipeline::cli::{BadArgument, limits};
use pipeline::{DEFAULT_NAMESPACE, ServiceNames};

use crate::publish::{Pacing, PublishStats, SamplePublisher, WakeOutcome};
use crate::publish_array::{ArrayPublisher, ArrayTruth};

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
    /// The channels to publish, by name (CSV header) or index (NPY, WAV columns from 0), or
    /// lateral-line; needed when the file has more than one. One goes on NS/samples, several
    /// on NS/array as a lateral line. For NPY and WAV, as many names as the file has columns
    /// name them in order.
    #[arg(long)]
    channels: Option<String>,
    /// Sample interval of a 1-D NPY file, time units (CSV and WAV carry their own).
    #[arg(long, value_parser = pipeline::cli::range::f64_above(0.0, 1.0))]
    dt: Option<f64>,
    /// Resample linearly to the classifier's interval when the file's differs (else refused).
    #[arg(long)]
    resample: bool,
    /// Service namespace (`NS/samples`, `NS/array`), at most 247 bytes.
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

/// What `--channels` took from the recording: the columns to send, in `--channels` order, with
/// the names they go by.
#[derive(Debug, Clone, PartialEq)]
struct Picked {
    columns: Vec<usize>,
    names: Vec<String>,
}

/// Whether the recording's columns have no names of their own (NPY, WAV: `0`, `1`, ...).
fn unnamed(recording: &read::Recording) -> bool {
    recording
        .names
        .iter()
        .enumerate()
        .all(|(i, n)| *n == i.to_string())
}

/// The columns `--channels` names (docs/scenarios.md, "Recordings"): header names or column
/// indices, or, for a file without names, as many channel names as it has columns, naming them
/// in order; `lateral-line` stands for the default lateral line's names.
fn pick(recording: &read::Recording, list: Option<&str>) -> Result<Picked, BadArgument> {
    let have = &recording.names;
    let Some(list) = list else {
        return if have.len() == 1 {
            Ok(Picked {
                columns: vec![0],
                names: have.clone(),
            })
        } else {
            Err(BadArgument(format!(
                "{} channels ({}): pick one with --channels NAME, or several (or lateral-line) \
                 for an array stream",
                have.len(),
                have.join(",")
            )))
        };
    };
    let wanted: Vec<String> = if list.trim() == sim_physics::array::channel::LATERAL_LINE_NAME {
        sim_physics::array::channel::ChannelList::lateral_line().names
    } else {
        list.split(',').map(|s| s.trim().to_string()).collect()
    };
    if let Some(twice) = wanted
        .iter()
        .enumerate()
        .find_map(|(i, w)| wanted[..i].contains(w).then_some(w))
    {
        return Err(BadArgument(format!("--channels {list}: {twice} twice")));
    }
    let found: Option<Vec<usize>> = wanted
        .iter()
        .map(|w| have.iter().position(|h| h == w))
        .collect();
    let columns = match found {
        Some(columns) => columns,
        None if unnamed(recording) && wanted.len() == have.len() => (0..have.len()).collect(),
        None => {
            let missing = wanted.iter().find(|w| !have.contains(w)).map_or("", |w| w);
            return Err(BadArgument(format!(
                "--channels {list}: no channel {missing} in the file, which has {}",
                have.join(",")
            )));
        }
    };
    if wanted.len() > 1 {
        pipeline::ArrayLayout::new(0, &wanted)
            .map_err(|e| BadArgument(format!("--channels {list}: {e}")))?;
    }
    Ok(Picked {
        columns,
        names: wanted,
    })
}

/// The recording's sample interval, from the file or `--dt`.
fn interval_of(args: &Args, recording: &read::Recording) -> Result<f64, BadArgument> {
    let shown = args.file.display();
    match (recording.dt, args.dt) {
        (Some(_), Some(_)) => Err(BadArgument(format!(
            "--dt: {shown} carries its own sample interval"
        ))),
        (Some(dt), None) | (None, Some(dt)) => Ok(dt),
        (None, None) => Err(BadArgument(format!(
            "{shown}: no sample interval in the file: give --dt"
        ))),
    }
}

/// One column at the classifier's interval.
fn at_classifier_interval(args: &Args, column: &[f64], dt: f64) -> Result<Vec<f32>, BadArgument> {
    let samples = if same_interval(dt) {
        column.to_vec()
    } else if args.resample {
        read::resample(column, dt, f64::from(DT))?
    } else {
        Err(BadArgument(format!(
            "sample interval {dt} is not the classifier's {DT} (--resample to resample)"
        )))?
    };
    Ok(samples.iter().map(|&u| u as f32).collect())
}

/// The picked channels at the classifier's interval, each with its name: everything checked
/// before anything is opened.
fn channels_of(args: &Args) -> anyhow::Result<(Vec<String>, Vec<Vec<f32>>)> {
    let shown = args.file.display();
    let wrap = |e: BadArgument| BadArgument(format!("{shown}: {}", e.0));
    let recording = read::read(&args.file).map_err(wrap)?;
    let picked = pick(&recording, args.channels.as_deref()).map_err(|e| match args.channels {
        None => wrap(e),
        Some(_) => e,
    })?;
    let dt = interval_of(args, &recording)?;
    let channels = picked
        .columns
        .iter()
        .map(|&c| at_classifier_interval(args, &recording.channels[c], dt).map_err(wrap))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((picked.names, channels))
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let (names, channels) = channels_of(&args)?;
    let services = ServiceNames::new(&args.services);
    let pacing = if args.max_rate {
        Pacing::Max
    } else {
        Pacing::real_time(args.rate)
    };
    let (stats, outcome) = match channels.as_slice() {
        [samples] => replay_one(&args, &services, pacing, samples)?,
        _ => replay_array(&args, &services, pacing, &names, &channels)?,
    };
    println!(
        "sent {} {} in {} batches ({} with no subscriber){}",
        stats.samples,
        if channels.len() == 1 {
            "samples"
        } else {
            "frames"
        },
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

/// One channel on `NS/samples`.
fn replay_one(
    args: &Args,
    services: &ServiceNames,
    pacing: Pacing,
    samples: &[f32],
) -> anyhow::Result<(PublishStats, WakeOutcome)> {
    let mut publisher = SamplePublisher::new(services, pacing)?;
    if !args.quiet {
        println!(
            "replaying {} on {} (stream {:016x}, {} samples)",
            args.file.display(),
            services.samples(),
            publisher.stream_id(),
            samples.len()
        );
    }
    let (_, outcome) = publisher.publish_wake(samples, f64::from(DT), None)?;
    Ok((publisher.stats(), outcome))
}

/// Several channels on `NS/array`, announced on `NS/layout` under their names, as `stream
/// --channels` sends a simulated lateral line.
fn replay_array(
    args: &Args,
    services: &ServiceNames,
    pacing: Pacing,
    names: &[String],
    channels: &[Vec<f32>],
) -> anyhow::Result<(PublishStats, WakeOutcome)> {
    let len = channels.first().map_or(0, Vec::len);
    let mut frames = Vec::with_capacity(len * channels.len());
    for i in 0..len {
        frames.extend(channels.iter().map(|c| c[i]));
    }
    let mut publisher = ArrayPublisher::new(services, names, pacing)?;
    if !args.quiet {
        println!(
            "replaying {} on {} (stream {:016x}, {len} frames of {})",
            args.file.display(),
            services.array(),
            publisher.stream_id(),
            names.join(",")
        );
    }
    let (_, outcome) = publisher.publish_wake(&frames, f64::from(DT), ArrayTruth::NONE)?;
    Ok((publisher.stats(), outcome))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn recording(names: &[&str]) -> read::Recording {
        read::Recording {
            names: names.iter().map(|n| n.to_string()).collect(),
            channels: vec![vec![0.0; 4]; names.len()],
            dt: Some(0.01),
        }
    }

    #[test]
    fn channels_are_picked_by_name_in_the_order_asked() {
        let r = recording(&["u:0.1:lower", "u:0.5:lower", "u:0.9:lower"]);
        let p = pick(&r, Some("u:0.9:lower, u:0.1:lower")).unwrap();
        assert_eq!(p.columns, [2, 0]);
        assert_eq!(p.names, ["u:0.9:lower", "u:0.1:lower"]);
        assert_eq!(pick(&r, Some("u:0.5:lower")).unwrap().columns, [1]);
        let one = recording(&["u"]);
        assert_eq!(pick(&one, None).unwrap().columns, [0]);
    }

    #[test]
    fn lateral_line_stands_for_its_names_and_names_unnamed_columns_in_order() {
        let names = sim_physics::array::channel::ChannelList::lateral_line().names;
        let mut reversed: Vec<&str> = names.iter().map(String::as_str).collect();
        reversed.reverse();
        let p = pick(&recording(&reversed), Some("lateral-line")).unwrap();
        let n = names.len();
        assert_eq!(p.columns, (0..n).rev().collect::<Vec<_>>());
        assert_eq!(p.names, names);
        let indices: Vec<String> = (0..n).map(|i| i.to_string()).collect();
        let indices: Vec<&str> = indices.iter().map(String::as_str).collect();
        let p = pick(&recording(&indices), Some("lateral-line")).unwrap();
        assert_eq!(p.columns, (0..n).collect::<Vec<_>>());
        assert_eq!(p.names, names);
        // Indices still pick columns of an unnamed file.
        assert_eq!(pick(&recording(&indices), Some("3")).unwrap().columns, [3]);
    }

    #[test]
    fn a_bad_list_is_one_line_naming_the_file_s_channels() {
        let r = recording(&["a", "b"]);
        for (list, says) in [
            (None, "pick one"),
            (Some("a,c"), "no channel c in the file, which has a,b"),
            (Some("a,a"), "a twice"),
            (Some("lateral-line"), "no channel u:"),
        ] {
            let e = pick(&r, list).unwrap_err().0;
            assert!(e.contains(says) && !e.contains('\n'), "{list:?}: {e}");
        }
        let long = "x".repeat(30);
        let r = recording(&["a", &long]);
        let e = pick(&r, Some(&format!("a,{long}"))).unwrap_err().0;
        assert!(e.starts_with("--channels"), "{e}");
    }
}
