//! The benchmark protocol of SPEC section 7: seeded, labelled wake draws and their signals.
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
//! File format: the 8 magic bytes `LLDSET01` followed by the postcard encoding of [`Dataset`].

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
}

/// Most rejection-sampling attempts for one 2P draw before giving up on a label.
const MAX_ATTEMPTS: usize = 100_000;

/// Draws one protocol wake of `label` from `rng`: `(spec, warm-up)`.
pub fn draw_wake<R: Rng + ?Sized>(label: WakeLabel, rng: &mut R) -> (WakeSpec, f64) {
    match label {
        WakeLabel::Vk | WakeLabel::Rvk => {
            let kind = if label == WakeLabel::Vk {
                StreetKind::Vk
            } else {
                StreetKind::Rvk
            };
            let gamma_abs = 0.3 + 0.2 * rng.random::<f64>();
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
                    let s = 0.7 + 0.2 * rng.random::<f64>();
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
    let mut out = Vec::with_capacity(per_regime * WakeLabel::ALL.len());
    for label in WakeLabel::ALL {
        let mut rng = label_rng(seed, label);
        for _ in 0..per_regime {
            let (spec, warmup) = draw_wake(label, &mut rng);
            out.push(Draw {
                id: out.len() as u32,
                label,
                spec,
                warmup,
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
            let signal = model.simulate(&d.spec, d.warmup)?;
            bar.inc(1);
            Ok(Realization {
                id: d.id,
                label: d.label,
                spec: d.spec,
                warmup: d.warmup,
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
    /// Seed of [`protocol_draws`].
    pub seed: u64,
    /// Draws per label.
    pub per_regime: u32,
    /// The realizations, in draw order.
    pub realizations: Vec<Realization>,
}

/// Magic bytes of a dataset file (format version 1).
pub const DATASET_MAGIC: [u8; 8] = *b"LLDSET01";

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
        per_regime: usize,
        seed: u64,
        progress: bool,
    ) -> Result<Self, SignalError> {
        let model = SensorModel::new(config)?;
        let draws = protocol_draws(per_regime, seed);
        let realizations = generate(&model, &draws, progress)?;
        Ok(Self {
            config: *config,
            seed,
            per_regime: per_regime as u32,
            realizations,
        })
    }

    /// Encodes as magic + postcard.
    pub fn to_bytes(&self) -> Result<Vec<u8>, DatasetError> {
        let mut out = DATASET_MAGIC.to_vec();
        out.extend(postcard::to_stdvec(self).map_err(DatasetError::Decode)?);
        Ok(out)
    }

    /// Decodes [`Self::to_bytes`] output.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, DatasetError> {
        let body = bytes
            .strip_prefix(&DATASET_MAGIC[..])
            .ok_or(DatasetError::Magic)?;
        let (set, rest) =
            postcard::take_from_bytes::<Dataset>(body).map_err(DatasetError::Decode)?;
        if !rest.is_empty() {
            return Err(DatasetError::Decode(
                postcard::Error::DeserializeBadEncoding,
            ));
        }
        Ok(set)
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
