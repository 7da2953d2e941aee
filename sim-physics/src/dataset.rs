//! The benchmark protocol of conventions §7: seeded, labelled wake draws and their signals.
//!
//! Draws are reproducible bit for bit: each label has its own ChaCha8 stream (seed `seed`,
//! stream = the label's byte), consumed in a fixed order, so the first `n` draws of a label are
//! the same for every `per_regime >= n`, and simulation (parallel over realizations with rayon)
//! does not depend on thread scheduling.
//!
//! - 2S (vK, rvK): `|Gamma| ~ U[0.3, 0.5]`, phase `~ U[0, 1)`, warm-up 0 (a rigid street's
//!   warm-up is only a phase shift).
//! - 2P (E1, O1, O2): per attempt `P` uniform over [`IMPULSE_SET`], `X0 ~ U(-pi/2, pi/2]`,
//!   `Y0 ~ U[-6, 6)`, kept when the regime is the wanted one (rejection sampling); then
//!   `S ~ U[0.7, 0.9)` and warm-up `~ U[0, 20)`; `gamma = 3/7`.
//!
//! The field envelope ([`Envelope::Field`], the wakes a real sensor meets) draws the same way
//! with wider ranges, per draw and in this order: the wake as above but `|Gamma| ~ U[0.15, 0.9]`
//! (2S) and `S ~ U[0.5, 1.1)` (2P), then the closest-vortex distance `h ~ U[0.1, 0.5)` L, the
//! sensor SNR `~ U[15, 30)` dB and the seed of the window's white noise.
//!
//! File format: the 8 magic bytes `LLDSET02` followed by the postcard encoding of [`Dataset`].

use crate::signal::{SensorConfig, SensorModel, SignalError};
use crate::wake::pair::{GAMMA_RATIO, IMPULSE_SET};
use crate::wake::{StreetKind, WakeSpec, cached_classifier};
use classifier_core::WakeLabel;
use indicatif::{ProgressBar, ProgressStyle};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};
use std::path::Path;

/// Which population wakes are drawn from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Envelope {
    /// The benchmark protocol: h = 0.2 L, `|Gamma| ~ U[0.3, 0.5]`, `S ~ U[0.7, 0.9]`, no noise.
    #[default]
    Paper,
    /// The field envelope: `h ~ U[0.1, 0.5]` L, `|Gamma| ~ U[0.15, 0.9]`, `S ~ U[0.5, 1.1]`,
    /// white sensor noise at `U[15, 30]` dB.
    Field,
}

impl Envelope {
    /// `paper` or `field`.
    pub const fn name(self) -> &'static str {
        match self {
            Envelope::Paper => "paper",
            Envelope::Field => "field",
        }
    }

    /// Range of the 2S strength `|Gamma|`.
    pub const fn gamma_range(self) -> (f64, f64) {
        match self {
            Envelope::Paper => (0.3, 0.5),
            Envelope::Field => (0.15, 0.9),
        }
    }

    /// Range of the 2P total strength `S`.
    pub const fn strength_range(self) -> (f64, f64) {
        match self {
            Envelope::Paper => (0.7, 0.9),
            Envelope::Field => (0.5, 1.1),
        }
    }
}

/// Range of the closest-vortex distance h / L in the field envelope.
pub const FIELD_H_RANGE: (f64, f64) = (0.1, 0.5);
/// Range of the sensor SNR (dB) in the field envelope.
pub const FIELD_SNR_RANGE: (f64, f64) = (15.0, 30.0);

/// White sensor noise of one window.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Noise {
    /// Signal-to-noise ratio against the window's U' standard deviation, dB.
    pub snr_db: f64,
    /// Seed of the noise samples.
    pub seed: u64,
}

/// One labelled wake of the protocol (parameters only).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Draw {
    /// Position in the draw list.
    pub id: u32,
    /// Truth label.
    pub label: WakeLabel,
    /// Wake parameters.
    pub spec: WakeSpec,
    /// Warm-up before the window (time units).
    pub warmup: f64,
    /// Closest-vortex distance h / L; `None`: the sensor configuration's (0.2 L, the protocol).
    pub h_over_l: Option<f64>,
    /// Sensor noise; `None`: a clean window.
    pub noise: Option<Noise>,
}

impl Draw {
    /// U' of this draw's window: placed at its distance, with its noise.
    pub fn simulate(&self, model: &SensorModel) -> Result<crate::signal::Signal, SignalError> {
        let h = self.h_over_l.unwrap_or(model.config().h_over_l);
        let mut signal = model.simulate_placed(&self.spec, self.warmup, Some(self.label), h)?;
        if let Some(noise) = self.noise {
            crate::signal::add_sensor_noise(&mut signal.samples, noise.snr_db, noise.seed);
        }
        Ok(signal)
    }

    /// The same wake at a fixed SNR (same noise seed; a fresh seed from the id if clean).
    pub fn with_snr(&self, snr_db: f64) -> Draw {
        let seed = self
            .noise
            .map_or(0x5eed_0000_0000 + u64::from(self.id), |n| n.seed);
        Draw {
            noise: Some(Noise { snr_db, seed }),
            ..*self
        }
    }

    /// The wake's strength: `|Gamma|` for 2S, `S` for 2P.
    pub fn strength(&self) -> f64 {
        match self.spec {
            WakeSpec::TwoS { gamma_abs, .. } => gamma_abs,
            WakeSpec::TwoP { strength_s, .. } => strength_s,
        }
    }
}

/// Most rejection-sampling attempts for one 2P draw before giving up on a label.
const MAX_ATTEMPTS: usize = 100_000;

/// Draws one protocol wake of `label` from `rng`: `(spec, warm-up)`.
///
/// # Panics
/// Only if 100 000 rejection-sampling attempts in a row miss the label, which cannot happen
/// for the protocol's parameters (measured: E1, O1 and O2 each cover at least 10% of the
/// sampling box at every P of the set).
pub fn draw_wake<R: Rng + ?Sized>(label: WakeLabel, rng: &mut R) -> (WakeSpec, f64) {
    draw_wake_in(Envelope::Paper, label, rng)
}

pub(crate) fn uniform<R: Rng + ?Sized>(rng: &mut R, (lo, hi): (f64, f64)) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// [`draw_wake`] with the strength ranges of `envelope`.
pub fn draw_wake_in<R: Rng + ?Sized>(
    envelope: Envelope,
    label: WakeLabel,
    rng: &mut R,
) -> (WakeSpec, f64) {
    match label {
        WakeLabel::Vk | WakeLabel::Rvk => {
            let kind = if label == WakeLabel::Vk {
                StreetKind::Vk
            } else {
                StreetKind::Rvk
            };
            let gamma_abs = uniform(rng, envelope.gamma_range());
            let phase = rng.random::<f64>();
            (WakeSpec::two_s(kind, gamma_abs, phase), 0.0)
        }
        WakeLabel::E1 | WakeLabel::O1 | WakeLabel::O2 => {
            for _ in 0..MAX_ATTEMPTS {
                let impulse_p = IMPULSE_SET[rng.random_range(0..IMPULSE_SET.len())];
                let x0 = FRAC_PI_2 - PI * rng.random::<f64>();
                let y0 = -6.0 + 12.0 * rng.random::<f64>();
                let regime = cached_classifier(GAMMA_RATIO, impulse_p)
                    .map(|c| c.classify(x0, y0).regime)
                    .ok();
                if regime.and_then(|r| r.to_label()) == Some(label) {
                    let s = uniform(rng, envelope.strength_range());
                    let warmup = 20.0 * rng.random::<f64>();
                    return (WakeSpec::two_p(impulse_p, x0, y0, s), warmup);
                }
            }
            // Unreachable for the protocol's parameters (every label has positive area).
            unreachable!("no {label} wake found in {MAX_ATTEMPTS} attempts")
        }
    }
}

/// Draws one protocol wake with a uniformly random label: `(label, spec, warm-up)`.
pub fn draw_random_wake<R: Rng + ?Sized>(rng: &mut R) -> (WakeLabel, WakeSpec, f64) {
    let label = WakeLabel::ALL[rng.random_range(0..WakeLabel::ALL.len())];
    let (spec, warmup) = draw_wake(label, rng);
    (label, spec, warmup)
}

/// The RNG of one label's draws.
pub fn label_rng(seed: u64, label: WakeLabel) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(u64::from(label.to_u8()));
    rng
}

/// `per_regime` draws of each label, labels in [`WakeLabel::ALL`] order, ids `0..5 per_regime`.
pub fn protocol_draws(per_regime: usize, seed: u64) -> Vec<Draw> {
    envelope_draws(Envelope::Paper, per_regime, seed)
}

/// [`protocol_draws`] from `envelope` (the same prefix property per label).
pub fn envelope_draws(envelope: Envelope, per_regime: usize, seed: u64) -> Vec<Draw> {
    let mut out = Vec::with_capacity(per_regime * WakeLabel::ALL.len());
    for label in WakeLabel::ALL {
        let mut rng = label_rng(seed, label);
        for _ in 0..per_regime {
            let (spec, warmup) = draw_wake_in(envelope, label, &mut rng);
            let (h_over_l, noise) = match envelope {
                Envelope::Paper => (None, None),
                Envelope::Field => {
                    let h = uniform(&mut rng, FIELD_H_RANGE);
                    let snr_db = uniform(&mut rng, FIELD_SNR_RANGE);
                    let seed = rng.random::<u64>();
                    (Some(h), Some(Noise { snr_db, seed }))
                }
            };
            out.push(Draw {
                id: out.len() as u32,
                label,
                spec,
                warmup,
                h_over_l,
                noise,
            });
        }
    }
    out
}

/// A draw with its U' samples.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Realization {
    /// Draw id.
    pub id: u32,
    /// Truth label.
    pub label: WakeLabel,
    /// Wake parameters.
    pub spec: WakeSpec,
    /// Warm-up (time units).
    pub warmup: f64,
    /// Closest-vortex distance h / L used (`None`: the configuration's).
    pub h_over_l: Option<f64>,
    /// Sensor noise added (`None`: clean).
    pub noise: Option<Noise>,
    /// U' at `t = i dt`.
    pub samples: Vec<f64>,
}

/// Simulates every draw in parallel (rayon), in draw order, with an optional progress bar.
pub fn generate(
    model: &SensorModel,
    draws: &[Draw],
    progress: bool,
) -> Result<Vec<Realization>, SignalError> {
    let bar = if progress {
        ProgressBar::new(draws.len() as u64)
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})") {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message("simulating wakes");
    let out = draws
        .par_iter()
        .map(|d| {
            let signal = d.simulate(model)?;
            bar.inc(1);
            Ok(Realization {
                id: d.id,
                label: d.label,
                spec: d.spec,
                warmup: d.warmup,
                h_over_l: d.h_over_l,
                noise: d.noise,
                samples: signal.samples,
            })
        })
        .collect::<Result<Vec<_>, SignalError>>();
    bar.finish_and_clear();
    out
}

/// A labelled set of realizations with everything needed to reproduce it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Dataset {
    /// Body, sensor and window.
    pub config: SensorConfig,
    /// Population of the draws.
    pub envelope: Envelope,
    /// Seed of [`envelope_draws`].
    pub seed: u64,
    /// Draws per label.
    pub per_regime: u32,
    /// The realizations, in draw order.
    pub realizations: Vec<Realization>,
}

/// Magic bytes of a dataset file (format version 2: realizations carry distance and noise).
pub const DATASET_MAGIC: [u8; 8] = *b"LLDSET02";

/// Why a dataset cannot be written or read.
#[derive(Debug)]
pub enum DatasetError {
    /// File system error.
    Io(std::io::Error),
    /// The file does not start with [`DATASET_MAGIC`].
    Magic,
    /// The payload is not a valid postcard-encoded [`Dataset`] (truncated or corrupt).
    Decode(postcard::Error),
}

impl std::fmt::Display for DatasetError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DatasetError::Io(e) => write!(f, "dataset file: {e}"),
            DatasetError::Magic => write!(f, "not a dataset file (bad magic bytes)"),
            DatasetError::Decode(e) => write!(f, "corrupt or truncated dataset: {e}"),
        }
    }
}

impl std::error::Error for DatasetError {}

impl Dataset {
    /// Draws and simulates `per_regime` wakes of each label.
    pub fn build(
        config: &SensorConfig,
        envelope: Envelope,
        per_regime: usize,
        seed: u64,
        progress: bool,
    ) -> Result<Self, SignalError> {
        let model = SensorModel::new(config)?;
        let draws = envelope_draws(envelope, per_regime, seed);
        let realizations = generate(&model, &draws, progress)?;
        Ok(Self {
            config: *config,
            envelope,
            seed,
            per_regime: per_regime as u32,
            realizations,
        })
    }

    /// Encodes as magic + postcard.
    pub fn to_bytes(&self) -> Result<Vec<u8>, DatasetError> {
        encode_file(&DATASET_MAGIC, self)
    }

    /// Decodes [`Self::to_bytes`] output.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, DatasetError> {
        decode_file(&DATASET_MAGIC, bytes)
    }

    /// Writes the file.
    pub fn write(&self, path: &Path) -> Result<(), DatasetError> {
        std::fs::write(path, self.to_bytes()?).map_err(DatasetError::Io)
    }

    /// Reads a file written by [`Self::write`].
    pub fn read(path: &Path) -> Result<Self, DatasetError> {
        Self::from_bytes(&std::fs::read(path).map_err(DatasetError::Io)?)
    }
}

/// `magic` followed by the postcard encoding of `value` (the dataset file formats).
pub(crate) fn encode_file<T: Serialize>(
    magic: &[u8; 8],
    value: &T,
) -> Result<Vec<u8>, DatasetError> {
    let mut out = magic.to_vec();
    out.extend(postcard::to_stdvec(value).map_err(DatasetError::Decode)?);
    Ok(out)
}

/// Decodes [`encode_file`] output: the magic, one value, nothing after it.
pub(crate) fn decode_file<T: serde::de::DeserializeOwned>(
    magic: &[u8; 8],
    bytes: &[u8],
) -> Result<T, DatasetError> {
    let body = bytes.strip_prefix(&magic[..]).ok_or(DatasetError::Magic)?;
    let (value, rest) = postcard::take_from_bytes::<T>(body).map_err(DatasetError::Decode)?;
    if !rest.is_empty() {
        return Err(DatasetError::Decode(
            postcard::Error::DeserializeBadEncoding,
        ));
    }
    Ok(value)
}
