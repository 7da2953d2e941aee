//! What the array studies (`studies/array_probe.rs`, `studies/array_yaw_probe.rs`) start
//! from: the default lateral line's library draws and validation wakes (never the test seed),
//! and libraries of those draws standardized as the builder does, for a k and group weights.

use classifier_core::array::{ArrayChannel, ArrayHeader, ArrayTarget, encode_array};
use classifier_core::config::ARRAY_MAX_CHANNELS;
use classifier_core::library::LibraryError;
use sim_physics::array::{ArrayError, ChannelList};
use sim_physics::signal::SensorConfig;

use super::build::{FeatureWeights, entries, standardize};
use super::seeds;
use super::wakes::{ArrayStudyError, ArrayWake, library_channels, simulate};
use crate::progress::Progress;

/// `PER_REGIME VALIDATION_PER_REGIME` from the command line, each `defaults`' when absent.
pub fn sizes_from_args(defaults: (usize, usize)) -> (usize, usize) {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    (
        args.first().copied().unwrap_or(defaults.0),
        args.get(1).copied().unwrap_or(defaults.1),
    )
}

/// `per_regime` validation wakes of every label on the default lateral line (quietly).
pub fn validation_wakes(per_regime: usize) -> Result<Vec<ArrayWake>, ArrayError> {
    simulate(
        &SensorConfig::default(),
        &ChannelList::lateral_line(),
        per_regime,
        seeds::VALIDATION,
        &Progress::shown(false),
    )
}

/// The library draws' entries and the validation wakes of the default lateral line.
pub struct ProbeWakes {
    /// The channels, as a library header names them.
    pub channels: heapless::Vec<ArrayChannel, ARRAY_MAX_CHANNELS>,
    /// Library draws simulated.
    pub drawn: usize,
    /// Entry-major features of the library draws with every feature.
    pub feats: Vec<f32>,
    /// Their truths.
    pub targets: Vec<ArrayTarget>,
    /// The validation wakes.
    pub validation: Vec<ArrayWake>,
}

impl ProbeWakes {
    /// `per_regime` library draws and `validation_per_regime` validation wakes of every label.
    pub fn simulate(
        per_regime: usize,
        validation_per_regime: usize,
    ) -> Result<Self, ArrayStudyError> {
        let config = SensorConfig::default();
        let list = ChannelList::lateral_line();
        let channels = library_channels(&config, &list)?;
        let progress = Progress::shown(false);
        let library = simulate(&config, &list, per_regime, seeds::LIBRARY, &progress)?;
        let validation = validation_wakes(validation_per_regime)?;
        let (feats, targets) = entries(&channels, &library);
        Ok(Self {
            channels,
            drawn: library.len(),
            feats,
            targets,
            validation,
        })
    }

    /// Feature-vector length.
    pub fn dim(&self) -> usize {
        classifier_core::array::array_dim(self.channels.len())
    }

    /// A library of the entries with `k` neighbours and no `unknown` rule, standardized with
    /// `weights` as the builder does.
    pub fn library(&self, k: u8, weights: &FeatureWeights) -> Result<Vec<u8>, LibraryError> {
        let mut header = ArrayHeader::new(self.channels.clone(), k);
        standardize(&mut header, &self.feats, weights);
        encode_array(&header, &self.feats, &self.targets)
    }
}
