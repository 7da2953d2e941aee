//! Array-envelope wakes, simulated for a channel list: the noisy channels a classifier sees,
//! the matched-filter SNR of the clean ones against the noise floor (conventions §10), the
//! truth, and the array features.

use classifier_core::WakeLabel;
use classifier_core::array::{
    ArrayChannel, ArrayFeatureError, ArrayFeatures, ArrayTarget, HostArrayScratch, WakeSide,
    array_features,
};
use classifier_core::config::{ARRAY_CHANNEL_NAME_LEN, ARRAY_MAX_CHANNELS, WINDOW_LEN};
use rayon::prelude::*;
use sim_physics::array::envelope::{ArrayDraw, array_draws, clean_channels};
use sim_physics::array::noise::{add_floor_noise, floor_sigma, matched_filter_snr_db};
use sim_physics::array::{ArrayError, ArrayModel, Channel, ChannelList, Geometry};
use sim_physics::signal::SensorConfig;
use sim_physics::wake::WakeSpec;

use crate::progress::Progress;

/// Why array wakes or a library's channels cannot be made.
#[derive(Debug)]
pub enum ArrayStudyError {
    /// The simulator refused a draw or the channel list.
    Simulation(ArrayError),
    /// The list does not fit an array library (too many channels, a name too long).
    Channels(String),
}

impl std::fmt::Display for ArrayStudyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ArrayStudyError::Simulation(_) => f.write_str("array simulation failed"),
            ArrayStudyError::Channels(why) => f.write_str(why),
        }
    }
}

impl std::error::Error for ArrayStudyError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ArrayStudyError::Simulation(e) => Some(e),
            ArrayStudyError::Channels(_) => None,
        }
    }
}

impl From<ArrayError> for ArrayStudyError {
    fn from(e: ArrayError) -> Self {
        ArrayStudyError::Simulation(e)
    }
}

/// One simulated wake of the array envelope.
#[derive(Clone, Debug)]
pub struct ArrayWake {
    /// The draw.
    pub draw: ArrayDraw,
    /// Its truth, as an array library entry stores it.
    pub target: ArrayTarget,
    /// Matched-filter SNR of the window, dB.
    pub snr_db: f64,
    /// The noisy channels, in the list's order.
    pub windows: Vec<[f32; WINDOW_LEN]>,
}

/// The channels of `list` as an array library header names them, with their reference
/// scales.
pub fn library_channels(
    config: &SensorConfig,
    list: &ChannelList,
) -> Result<heapless::Vec<ArrayChannel, ARRAY_MAX_CHANNELS>, ArrayStudyError> {
    if list.len() > ARRAY_MAX_CHANNELS {
        return Err(ArrayStudyError::Channels(format!(
            "{} channels: an array library holds at most {ARRAY_MAX_CHANNELS}",
            list.len()
        )));
    }
    let reference = ArrayModel::new(config, Geometry::paper(), list)?.reference_std()?;
    let mut out = heapless::Vec::new();
    for ((name, channel), scale) in list.names.iter().zip(&list.channels).zip(reference) {
        let name = heapless::String::<ARRAY_CHANNEL_NAME_LEN>::try_from(name.as_str())
            .map_err(|_| ArrayStudyError::Channels(format!("channel name {name} is too long")))?;
        let _ = out.push(ArrayChannel {
            name,
            velocity: matches!(channel, Channel::Velocity { .. }),
            scale: scale as f32,
        });
    }
    Ok(out)
}

/// The truth of a draw.
pub fn target(d: &ArrayDraw) -> ArrayTarget {
    let strength = match d.draw.spec {
        WakeSpec::TwoS { gamma_abs, .. } => gamma_abs,
        WakeSpec::TwoP { strength_s, .. } => strength_s,
    };
    ArrayTarget {
        label: d.draw.label,
        side: match d.geometry.side {
            sim_physics::array::WakeSide::Below => WakeSide::Below,
            sim_physics::array::WakeSide::Above => WakeSide::Above,
        },
        h: d.h_over_l() as f32,
        yaw_deg: d.geometry.yaw_deg as f32,
        strength: strength as f32,
    }
}

/// `per_regime` draws of every label from `seed`, simulated for `list` in parallel.
pub fn simulate(
    config: &SensorConfig,
    list: &ChannelList,
    per_regime: usize,
    seed: u64,
    progress: &Progress,
) -> Result<Vec<ArrayWake>, ArrayError> {
    let reference = ArrayModel::new(config, Geometry::paper(), list)?.reference_std()?;
    let draws = array_draws(per_regime, seed, config.strip_period);
    let bar = progress.bar(draws.len(), "simulating array wakes");
    let out = draws
        .par_iter()
        .map(|d| {
            let w = one(config, list, d, &reference);
            bar.inc(1);
            w
        })
        .collect::<Result<Vec<_>, ArrayError>>();
    bar.finish_and_clear();
    out
}

fn one(
    config: &SensorConfig,
    list: &ChannelList,
    d: &ArrayDraw,
    reference: &[f64],
) -> Result<ArrayWake, ArrayError> {
    simulate_one(config, list, d, reference).map(|(w, _)| w)
}

/// One wake of draw `d` for `list`, with its noise-free channels (full rate, f64) beside it:
/// a study that asks how far a harmonic stands above the floor needs both. `reference` is
/// the list's [`ArrayModel::reference_std`].
pub fn simulate_one(
    config: &SensorConfig,
    list: &ChannelList,
    d: &ArrayDraw,
    reference: &[f64],
) -> Result<(ArrayWake, Vec<Vec<f64>>), ArrayError> {
    // The clean channels first: the matched-filter SNR is measured on them.
    let clean = clean_channels(config, list, d)?;
    let mut channels = clean.clone();
    let (snr_db, seed) = d
        .draw
        .noise
        .map_or((f64::INFINITY, 0), |n| (n.snr_db, n.seed));
    let sigma = floor_sigma(reference, snr_db);
    let mf = matched_filter_snr_db(&clean, &sigma);
    add_floor_noise(&mut channels, &sigma, seed);
    let windows = channels
        .iter()
        .map(|c| {
            let mut w = [0.0f32; WINDOW_LEN];
            for (dst, src) in w.iter_mut().zip(c) {
                *dst = *src as f32;
            }
            w
        })
        .collect();
    let wake = ArrayWake {
        draw: *d,
        target: target(d),
        snr_db: mf,
        windows,
    };
    Ok((wake, clean))
}

/// The array features of every wake, in parallel (one scratch per thread).
pub fn features(
    channels: &[ArrayChannel],
    wakes: &[ArrayWake],
) -> Vec<Result<ArrayFeatures, ArrayFeatureError>> {
    wakes
        .par_iter()
        .map_init(HostArrayScratch::new, |scratch, w| {
            array_features(channels, &w.windows, scratch)
        })
        .collect()
}

/// Whether a label is a 2S street (its strength is `|Gamma|`) rather than a 2P wake (`S`).
pub fn is_street(label: WakeLabel) -> bool {
    matches!(label, WakeLabel::Vk | WakeLabel::Rvk)
}

/// The features of one draw, as read and with one channel dead, and its truth: what a
/// trained model learns from, without keeping the windows.
#[derive(Clone, Debug)]
pub struct DrawFeatures {
    /// The truth.
    pub target: ArrayTarget,
    /// Matched-filter SNR of the window, dB.
    pub snr_db: f64,
    /// The features of the window as drawn.
    pub features: Result<ArrayFeatures, ArrayFeatureError>,
    /// The features with channel `id mod C` of a scrambled id set to zero (a dead channel).
    pub dead: Result<ArrayFeatures, ArrayFeatureError>,
}

/// `per_regime` draws of every label from `seed`, simulated for `list` and reduced to their
/// features in parallel: memory for the features only, however many draws.
pub fn simulate_features(
    config: &SensorConfig,
    list: &ChannelList,
    channels: &[ArrayChannel],
    per_regime: usize,
    seed: u64,
    progress: &Progress,
) -> Result<Vec<DrawFeatures>, ArrayError> {
    let reference = ArrayModel::new(config, Geometry::paper(), list)?.reference_std()?;
    let draws = array_draws(per_regime, seed, config.strip_period);
    let bar = progress.bar(draws.len(), "simulating array wakes");
    let out = draws
        .par_iter()
        .map_init(HostArrayScratch::new, |scratch, d| {
            let mut w = one(config, list, d, &reference)?;
            let features = array_features(channels, &w.windows, scratch);
            // A multiplicative hash of the id: the dead channel does not follow the label order.
            let c = (d.draw.id.wrapping_mul(2_654_435_761) >> 7) as usize % w.windows.len().max(1);
            if let Some(dead) = w.windows.get_mut(c) {
                *dead = [0.0; WINDOW_LEN];
            }
            let dead = array_features(channels, &w.windows, scratch);
            bar.inc(1);
            Ok(DrawFeatures {
                target: w.target,
                snr_db: w.snr_db,
                features,
                dead,
            })
        })
        .collect::<Result<Vec<_>, ArrayError>>();
    bar.finish_and_clear();
    out
}
