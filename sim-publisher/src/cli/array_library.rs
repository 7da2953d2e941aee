//! `build-library --envelope array --channels u:X:SIDE`: a single-sensor library drawn from the
//! array envelope (conventions §10), the baseline an array classifier is measured against;
//! `build-library --mode array` and `evaluate --envelope array`: the array classifier's.
//!
//! Each array draw (side, yaw, h up to 1 L, the noise floor) is simulated for the one velocity
//! channel, features are extracted as the classifier does, and the entries are assembled as
//! drawn (k = 3, never learned). Lists of several channels are refused there: they are
//! `--mode array`'s.

use pipeline::cli::BadArgument;
use sim_physics::array::envelope::{ArrayDraw, array_draws};
use sim_physics::array::noise::{add_floor_noise, floor_sigma};
use sim_physics::array::{ArrayModel, Channel, ChannelList, Geometry};
use sim_physics::signal::SensorConfig;
use sim_study::library::assembly::assemble;
use sim_study::library::build::BuiltLibrary;
use sim_study::library::entries::Entries;
use sim_study::samples::sample::{Failure, Sample, to_window};

use classifier_core::array::ArrayTable;
use classifier_core::features::{FeatureSet, extract};
use rayon::prelude::*;
use sim_study::array::build::{ArrayLibraryConfig, DEFAULT_MODEL, build_array_library};
use sim_study::array::evaluate::{render, summarize};
use sim_study::array::model::ModelConfig;
use sim_study::array::wakes::simulate;
use sim_study::progress::Progress;

/// Parses `--channels` for a library: exactly one velocity channel.
pub fn single_channel(text: Option<&str>) -> anyhow::Result<ChannelList> {
    let text = text.ok_or_else(|| {
        BadArgument("--envelope array needs --channels u:X:SIDE (one velocity channel)".into())
    })?;
    let list = ChannelList::parse(text).map_err(|e| BadArgument(format!("--channels: {e}")))?;
    match list.channels.as_slice() {
        [Channel::Velocity { .. }] => Ok(list),
        _ => Err(BadArgument(format!(
            "--channels {text}: one velocity channel u:X:SIDE (several: build-library --mode array)"
        )))?,
    }
}

/// The library of `5 per_regime` array-envelope wakes seen by the one channel of `list`.
pub fn build(
    list: &ChannelList,
    per_regime: usize,
    seed: u64,
    set: FeatureSet,
) -> anyhow::Result<BuiltLibrary> {
    let config = SensorConfig::default();
    let reference = ArrayModel::new(&config, Geometry::paper(), list)?.reference_std()?;
    let draws = array_draws(per_regime, seed, config.strip_period);
    let samples: Vec<Sample> = draws
        .par_iter()
        .enumerate()
        .map(|(i, d)| sample(&config, list, d, &reference, i % per_regime.max(1), set))
        .collect();
    let sensor_x = match list.channels[0] {
        Channel::Velocity { x, .. } => x,
        Channel::Pressure { x1, .. } => x1,
    };
    let library = assemble(&samples, set, sensor_x, Entries::Drawn);
    let samples = library
        .sources
        .iter()
        .map(|&i| samples[i].clone())
        .collect();
    Ok(BuiltLibrary { library, samples })
}

fn sample(
    config: &SensorConfig,
    list: &ChannelList,
    d: &ArrayDraw,
    reference: &[f64],
    rank: usize,
    set: FeatureSet,
) -> Sample {
    let extraction = ArrayModel::new(config, d.geometry, list)
        .and_then(|m| {
            m.simulate(
                &d.draw.spec,
                d.draw.warmup,
                Some(d.draw.label),
                d.h_over_l(),
            )
        })
        .map_err(|e| Failure::Simulation(e.to_string()))
        .and_then(|mut s| {
            if let Some(noise) = d.draw.noise {
                add_floor_noise(
                    &mut s.channels,
                    &floor_sigma(reference, noise.snr_db),
                    noise.seed,
                );
            }
            let window =
                to_window(&s.channels[0]).map_err(|e| Failure::Simulation(e.to_string()))?;
            extract(&window, set).map_err(Failure::Features)
        });
    Sample {
        id: d.draw.id,
        rank,
        label: d.draw.label,
        spec: d.draw.spec,
        warmup: d.draw.warmup,
        h_over_l: d.draw.h_over_l,
        noise: d.draw.noise,
        extraction,
    }
}

/// `build-library --mode array`: the array library of `channels` (default lateral-line),
/// calibrated on the array study's validation wakes.
pub fn build_array(
    channels: Option<&str>,
    per_regime: usize,
    seed: u64,
    out_file: pipeline::output::AtomicFile,
    out: &std::path::Path,
    quiet: bool,
) -> anyhow::Result<()> {
    use anyhow::Context as _;
    let list = array_channels(channels)?;
    let cfg = ArrayLibraryConfig {
        per_regime,
        // 300 per label for the committed 400: the regime model's 98% threshold is a tail
        // quantile, which 100 per label would leave noisy.
        validation_per_regime: (3 * per_regime / 4).max(20),
        seed,
        // The regime model learns from 10 draws per library draw (4000 per label for the
        // committed library's 400: on validation 4000 answered 58% at 98% right, 2000 50%).
        model: Some(ModelConfig {
            per_regime: 10 * per_regime,
            ..DEFAULT_MODEL
        }),
        ..ArrayLibraryConfig::default()
    };
    let built = build_array_library(
        &SensorConfig::default(),
        &list,
        &cfg,
        &Progress::shown(!quiet),
    )?;
    let writing = || format!("writing {}", out.display());
    std::fs::write(out_file.staging_path(), &built.bytes).with_context(writing)?;
    out_file.commit().with_context(writing)?;
    eprintln!(
        "wrote {} ({} entries, {} channels, {} bytes); validation: {} of {} answered, {} right",
        out.display(),
        built.entries,
        list.len(),
        built.bytes.len(),
        built.answered,
        built.validation,
        built.right
    );
    Ok(())
}

/// `--channels` of an array library: any list of at most 10 (default lateral-line).
fn array_channels(text: Option<&str>) -> anyhow::Result<ChannelList> {
    let list = ChannelList::parse(text.unwrap_or(sim_physics::array::channel::LATERAL_LINE_NAME))
        .map_err(|e| BadArgument(format!("--channels: {e}")))?;
    pipeline::cli::require(
        list.len() <= classifier_core::config::ARRAY_MAX_CHANNELS,
        || {
            format!(
                "--channels: {} channels, an array library holds at most {}",
                list.len(),
                classifier_core::config::ARRAY_MAX_CHANNELS
            )
        },
    )?;
    Ok(list)
}

/// What `evaluate --envelope array` was asked.
pub struct EvaluateArgs<'a> {
    /// The library (default: the committed array library).
    pub library: Option<&'a std::path::Path>,
    /// A single-sensor library's channel.
    pub channels: Option<&'a str>,
    /// Test wakes (a multiple of 5).
    pub tests: usize,
    /// Test seed (default: the array study's).
    pub test_seed: Option<u64>,
    /// JSON summary instead of the table.
    pub json: bool,
    /// No progress bars.
    pub quiet: bool,
}

/// `evaluate --envelope array`: an array library on the array study's test wakes, with the
/// committed field library on `u:0.5:lower` of the same wakes as the baseline; or a
/// single-sensor library on its one channel.
pub fn evaluate(args: &EvaluateArgs<'_>) -> anyhow::Result<()> {
    use anyhow::Context as _;
    let bytes = match args.library {
        Some(path) => {
            std::fs::read(path).with_context(|| format!("reading --library {}", path.display()))?
        }
        None => classifier_core::array::default::LATERAL_LINE.to_vec(),
    };
    let progress = Progress::shown(!args.quiet);
    let per_regime = args.tests.div_ceil(5);
    let seed = args.test_seed.unwrap_or(sim_study::array::seeds::TEST);
    if bytes.get(4) == Some(&classifier_core::library::FORMAT_VERSION) {
        return evaluate_single(&bytes, args, per_regime, seed, &progress);
    }
    pipeline::cli::require(args.channels.is_none(), || {
        "--channels: an array library names its own channels".into()
    })?;
    let table = ArrayTable::decode(&bytes).map_err(|e| BadArgument(format!("--library: {e}")))?;
    let outcomes = sim_study::array::evaluate::on_test_wakes(&table, per_regime, seed, &progress)?;
    let rejection = sim_study::array::nonwake::rejection(
        &table,
        NON_WAKES_PER_KIND,
        sim_study::array::nonwake::non_wake_seed(args.test_seed),
    );
    if args.json {
        let mut json = summary_json(&summarize(&outcomes));
        json["no_wake"] = rejection_json(&rejection);
        println!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        print!("{}", render(&outcomes, "field u:0.5:lower %"));
        print!(
            "{}",
            sim_study::array::nonwake::render_rejection(&rejection)
        );
    }
    Ok(())
}

fn evaluate_single(
    bytes: &[u8],
    args: &EvaluateArgs<'_>,
    per_regime: usize,
    seed: u64,
    progress: &Progress,
) -> anyhow::Result<()> {
    let table = classifier_core::library::Table::decode(bytes)
        .map_err(|e| BadArgument(format!("--library: {e}")))?;
    let list = single_channel(args.channels)?;
    let wakes = simulate(&SensorConfig::default(), &list, per_regime, seed, progress)?;
    let outcomes: Vec<_> = wakes
        .par_iter()
        .map(|w| {
            let answer = classifier_core::classify::classify_window(&table, &w.windows[0], 0)
                .ok()
                .and_then(|c| c.answer());
            sim_study::array::evaluate::WakeOutcome {
                target: w.target,
                snr_db: w.snr_db,
                array: None,
                dead: None,
                baseline: answer,
                newly_unknown: false,
            }
        })
        .collect();
    let s = summarize(&outcomes);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary_json(&s))?);
    } else {
        print!("{}", render(&outcomes, &format!("{} %", list.names[0])));
    }
    Ok(())
}

/// Array non-wake inputs of each kind that `evaluate --envelope array` classifies.
const NON_WAKES_PER_KIND: usize = 200;

fn rejection_json(r: &[sim_study::array::nonwake::KindRejection]) -> serde_json::Value {
    r.iter()
        .map(|k| {
            serde_json::json!({
                "kind": k.kind.name(),
                "inputs": k.inputs,
                "unknown": k.unknown,
                "by_no_wake_rule": k.by_rule,
            })
        })
        .collect()
}

fn summary_json(s: &sim_study::array::evaluate::ArraySummary) -> serde_json::Value {
    serde_json::json!({
        "wakes": s.wakes,
        "answered": s.answered,
        "right": s.right,
        "far_wakes": s.far.0,
        "far_answered": s.far.1,
        "loud_wakes": s.loud.0,
        "loud_right": s.loud.1,
        "side_right": s.side_right,
        "h_error_median": s.h_error.0,
        "h_error_p90": s.h_error.1,
        "yaw_error_median_deg": s.yaw_error,
        "strength_rel_error_median": s.strength_error,
        "coverage_h": s.coverage[0],
        "coverage_yaw": s.coverage[1],
        "coverage_strength": s.coverage[2],
        "dead_wakes": s.dead.0,
        "dead_right": s.dead.1,
        "baseline_right": s.baseline_right,
        "newly_unknown": s.newly_unknown,
    })
}
