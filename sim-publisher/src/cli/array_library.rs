//! `build-library --envelope array --channels u:X:SIDE`: a single-sensor library drawn from the
//! array envelope (conventions §10), the baseline an array classifier is measured against.
//!
//! Each array draw (side, yaw, h up to 1 L, the noise floor) is simulated for the one velocity
//! channel, features are extracted as the classifier does, and the entries are assembled as
//! drawn (k = 3, never learned). Lists of several channels are refused: array libraries, whose
//! entries carry features of many channels, are not built yet.

use pipeline::cli::BadArgument;
use sim_physics::array::envelope::{ArrayDraw, array_draws};
use sim_physics::array::noise::{add_floor_noise, floor_sigma};
use sim_physics::array::{ArrayModel, Channel, ChannelList, Geometry};
use sim_physics::signal::SensorConfig;
use sim_study::library::assembly::assemble;
use sim_study::library::build::BuiltLibrary;
use sim_study::library::entries::Entries;
use sim_study::samples::sample::{Failure, Sample, to_window};

use classifier_core::features::{FeatureSet, extract};
use rayon::prelude::*;

/// Parses `--channels` for a library: exactly one velocity channel.
pub fn single_channel(text: Option<&str>) -> anyhow::Result<ChannelList> {
    let text = text.ok_or_else(|| {
        BadArgument("--envelope array needs --channels u:X:SIDE (one velocity channel)".into())
    })?;
    let list = ChannelList::parse(text).map_err(|e| BadArgument(format!("--channels: {e}")))?;
    match list.channels.as_slice() {
        [Channel::Velocity { .. }] => Ok(list),
        _ => Err(BadArgument(format!(
            "--channels {text}: array libraries: not yet (one velocity channel u:X:SIDE only)"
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
