//! The array envelope (conventions §10): wakes met anywhere around the body, and their dataset
//! file.
//!
//! Per draw, in this order from the label's stream (as the field envelope): the wake with the
//! field envelope's strengths (2S `|Gamma| ~ U[0.15, 0.9]`, 2P `S ~ U[0.5, 1.1)`, protocol
//! `gamma`, impulses, `(X0, Y0)` and warm-up); then `h ~ U[0.1, 1.0)` L, yaw `~ U[-20, 20)`
//! degrees and the side (below or above with equal odds), redrawn together while
//! `h < 0.1 + 0.5 |sin yaw|`; then the SNR `~ U[10, 40)` dB of the noise floor and the seed of
//! the window's noise.
//!
//! File format: the 8 magic bytes `LLDSET03` followed by the postcard encoding of
//! [`ArrayDataset`]. [`ArrayDataset::read`] also reads the single-sensor files (`LLDSET02`) as a
//! one-channel set at the paper geometry.

use super::channel::{Channel, ChannelList};
use super::geometry::{Geometry, REACH_MARGIN, WakeSide};
use super::model::{ArrayError, ArrayModel};
use super::noise::{add_floor_noise, floor_sigma};
use crate::dataset::{
    DATASET_MAGIC, Dataset, DatasetError, Draw, Envelope, Noise, decode_file, draw_wake_in,
    encode_file, label_rng, uniform,
};
use crate::signal::SensorConfig;
use crate::wake::WakeSpec;
use classifier_core::WakeLabel;
use indicatif::{ProgressBar, ProgressStyle};
use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Range of the closest-vortex distance h / L.
pub const ARRAY_H_RANGE: (f64, f64) = (0.1, 1.0);
/// Range of the yaw, degrees.
pub const ARRAY_YAW_RANGE: (f64, f64) = (-20.0, 20.0);
/// Range of the noise floor's SNR, dB.
pub const ARRAY_SNR_RANGE: (f64, f64) = (10.0, 40.0);

/// One wake of the array envelope: the draw (its distance and noise set) and its geometry.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArrayDraw {
    /// Label, wake, warm-up, `h_over_l` (always set) and the noise floor's SNR and seed.
    pub draw: Draw,
    /// Side and yaw.
    pub geometry: Geometry,
}

impl ArrayDraw {
    /// The closest-vortex distance h / L.
    pub fn h_over_l(&self) -> f64 {
        self.draw.h_over_l.unwrap_or(0.2)
    }
}

/// `per_regime` draws of each label, labels in [`WakeLabel::ALL`] order (the prefix property of
/// the other envelopes holds per label).
pub fn array_draws(per_regime: usize, seed: u64, strip_period: f64) -> Vec<ArrayDraw> {
    let mut out = Vec::with_capacity(per_regime * WakeLabel::ALL.len());
    for label in WakeLabel::ALL {
        let mut rng = label_rng(seed, label);
        for _ in 0..per_regime {
            let (spec, warmup) = draw_wake_in(Envelope::Field, label, &mut rng);
            let (h, geometry) = loop {
                let h = uniform(&mut rng, ARRAY_H_RANGE);
                let yaw_deg = uniform(&mut rng, ARRAY_YAW_RANGE);
                let side = if rng.random::<bool>() {
                    WakeSide::Above
                } else {
                    WakeSide::Below
                };
                if h * strip_period >= REACH_MARGIN + 0.5 * yaw_deg.to_radians().sin().abs() {
                    break (h, Geometry { side, yaw_deg });
                }
            };
            let snr_db = uniform(&mut rng, ARRAY_SNR_RANGE);
            let noise_seed = rng.random::<u64>();
            out.push(ArrayDraw {
                draw: Draw {
                    id: out.len() as u32,
                    label,
                    spec,
                    warmup,
                    h_over_l: Some(h),
                    noise: Some(Noise {
                        snr_db,
                        seed: noise_seed,
                    }),
                },
                geometry,
            });
        }
    }
    out
}

/// One wake's channels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArrayRealization {
    /// Draw id.
    pub id: u32,
    /// Truth label.
    pub label: WakeLabel,
    /// Wake parameters.
    pub spec: WakeSpec,
    /// Warm-up (time units).
    pub warmup: f64,
    /// Closest-vortex distance h / L.
    pub h_over_l: f64,
    /// Side and yaw.
    pub geometry: Geometry,
    /// Noise floor (SNR against the reference wake) and its seed; `None`: clean.
    pub noise: Option<Noise>,
    /// `channels[c][i]`: channel c of the set's list at `t = i dt`.
    pub channels: Vec<Vec<f64>>,
}

/// Simulates every draw in parallel (one model per draw's geometry), in draw order, with the
/// floor noise of each draw.
pub fn generate_array(
    config: &SensorConfig,
    list: &ChannelList,
    draws: &[ArrayDraw],
    progress: bool,
) -> Result<Vec<ArrayRealization>, ArrayError> {
    let reference = ArrayModel::new(config, Geometry::paper(), list)?.reference_std()?;
    let bar = if progress {
        ProgressBar::new(draws.len() as u64)
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})") {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message("simulating wakes (array)");
    let out = draws
        .par_iter()
        .map(|d| {
            let r = simulate_draw(config, list, d, &reference)?;
            bar.inc(1);
            Ok(r)
        })
        .collect::<Result<Vec<_>, ArrayError>>();
    bar.finish_and_clear();
    out
}

/// One draw's channels before any noise (what a matched filter would see).
pub fn clean_channels(
    config: &SensorConfig,
    list: &ChannelList,
    d: &ArrayDraw,
) -> Result<Vec<Vec<f64>>, ArrayError> {
    let model = ArrayModel::new(config, d.geometry, list)?;
    let signal = model.simulate(
        &d.draw.spec,
        d.draw.warmup,
        Some(d.draw.label),
        d.h_over_l(),
    )?;
    Ok(signal.channels)
}

/// One draw's channels with its floor noise (`reference`: [`ArrayModel::reference_std`]).
pub fn simulate_draw(
    config: &SensorConfig,
    list: &ChannelList,
    d: &ArrayDraw,
    reference: &[f64],
) -> Result<ArrayRealization, ArrayError> {
    let mut channels = clean_channels(config, list, d)?;
    if let Some(noise) = d.draw.noise {
        add_floor_noise(
            &mut channels,
            &floor_sigma(reference, noise.snr_db),
            noise.seed,
        );
    }
    Ok(ArrayRealization {
        id: d.draw.id,
        label: d.draw.label,
        spec: d.draw.spec,
        warmup: d.draw.warmup,
        h_over_l: d.h_over_l(),
        geometry: d.geometry,
        noise: d.draw.noise,
        channels,
    })
}

/// A labelled set of array realizations with everything needed to reproduce it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArrayDataset {
    /// Body and window (`sensor_x`, `side` unused).
    pub config: SensorConfig,
    /// Envelope name: `array`, or the single-sensor set's (`paper`, `field`) when read from an
    /// older file.
    pub envelope: String,
    /// Seed of [`array_draws`].
    pub seed: u64,
    /// Draws per label.
    pub per_regime: u32,
    /// The channels, in column order.
    pub channels: ChannelList,
    /// The realizations, in draw order.
    pub realizations: Vec<ArrayRealization>,
}

/// Magic bytes of an array dataset file (format version 3: channel list and geometry).
pub const ARRAY_DATASET_MAGIC: [u8; 8] = *b"LLDSET03";

impl ArrayDataset {
    /// Draws and simulates `per_regime` wakes of each label in the array envelope.
    pub fn build(
        config: &SensorConfig,
        list: &ChannelList,
        per_regime: usize,
        seed: u64,
        progress: bool,
    ) -> Result<Self, ArrayError> {
        let draws = array_draws(per_regime, seed, config.strip_period);
        Ok(Self {
            config: *config,
            envelope: "array".into(),
            seed,
            per_regime: per_regime as u32,
            channels: list.clone(),
            realizations: generate_array(config, list, &draws, progress)?,
        })
    }

    /// A single-sensor set as a one-channel array set (the paper geometry, its sensor).
    pub fn from_single(set: Dataset) -> Self {
        let channel = Channel::Velocity {
            x: set.config.sensor_x,
            side: set.config.side,
        };
        let h = set.config.h_over_l;
        Self {
            config: set.config,
            envelope: set.envelope.name().into(),
            seed: set.seed,
            per_regime: set.per_regime,
            channels: ChannelList::of(&[channel]),
            realizations: set
                .realizations
                .into_iter()
                .map(|r| ArrayRealization {
                    id: r.id,
                    label: r.label,
                    spec: r.spec,
                    warmup: r.warmup,
                    h_over_l: r.h_over_l.unwrap_or(h),
                    geometry: Geometry::paper(),
                    noise: r.noise,
                    channels: vec![r.samples],
                })
                .collect(),
        }
    }

    /// Encodes as magic + postcard.
    pub fn to_bytes(&self) -> Result<Vec<u8>, DatasetError> {
        encode_file(&ARRAY_DATASET_MAGIC, self)
    }

    /// Decodes [`Self::to_bytes`] output, or a single-sensor file ([`DATASET_MAGIC`]).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, DatasetError> {
        if bytes.starts_with(&DATASET_MAGIC) {
            return Dataset::from_bytes(bytes).map(Self::from_single);
        }
        decode_file(&ARRAY_DATASET_MAGIC, bytes)
    }

    /// Writes the file.
    pub fn write(&self, path: &Path) -> Result<(), DatasetError> {
        std::fs::write(path, self.to_bytes()?).map_err(DatasetError::Io)
    }

    /// Reads a file written by [`Self::write`] or [`Dataset::write`].
    pub fn read(path: &Path) -> Result<Self, DatasetError> {
        Self::from_bytes(&std::fs::read(path).map_err(DatasetError::Io)?)
    }
}
