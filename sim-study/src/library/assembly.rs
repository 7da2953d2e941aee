//! Samples to a library in memory, in classifier-core's format: scaling, storage, answer rules.

use classifier_core::WakeLabel;
use classifier_core::features::FeatureSet;
use classifier_core::library::{LibraryHeader, Scaling, StreetRule, encode};

use super::calibration::{ENVELOPE_QUANTILE, calibrate_rejection, gated_envelope_thresholds};
use super::entries::Entries;
use super::storage::{
    FIELD_STEP_QUANTILE, ascending_first_code, dequantized, field_scaling, quantile_storage,
};
use crate::samples::error::BuildError;
use crate::samples::sample::Sample;

/// A library in memory: what gets encoded, plus the header's scaling.
#[derive(Clone, Debug)]
pub struct AssembledLibrary {
    /// Header (feature set, scaling, window length, dt, f_max).
    pub header: LibraryHeader,
    /// Entry-major features, `dim` per entry.
    pub features: Vec<f32>,
    /// One label per entry.
    pub labels: Vec<WakeLabel>,
    /// Per entry, its index in the samples it was assembled from.
    pub sources: Vec<usize>,
}

impl AssembledLibrary {
    /// The encoded library file.
    pub fn encode(&self) -> Result<Vec<u8>, BuildError> {
        encode(&self.header, &self.features, &self.labels).map_err(BuildError::Encode)
    }

    /// Entries.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// No entries.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }
}

/// Assembles usable `samples` into a library of feature set `set` for a sensor at `sensor_x`:
/// raw features for paper mode (conventions §9: Euclidean distance on raw V), features
/// standardized over these entries for the enhanced set, and for the field set standardized,
/// weighted ([`field::WEIGHTS`]), stored as i8 in ascending order of feature 0's code (the
/// kNN's ordered search; [`AssembledLibrary::sources`] maps entries back), with the passing-frequency 2S rule, a
/// rejection distance and per-class envelope thresholds calibrated on the entries, and k and
/// the envelope margin of `entries`. Samples whose extraction failed are left out.
pub fn assemble(
    samples: &[Sample],
    set: FeatureSet,
    sensor_x: f64,
    entries: Entries,
) -> AssembledLibrary {
    assemble_with(samples, set, sensor_x, FIELD_STEP_QUANTILE, entries)
}

/// [`assemble`] with the field library's i8 steps set by `step_quantile`
/// ([`FIELD_STEP_QUANTILE`]; 1 = the largest deviation, no entry saturates).
pub fn assemble_with(
    samples: &[Sample],
    set: FeatureSet,
    sensor_x: f64,
    step_quantile: f64,
    entries: Entries,
) -> AssembledLibrary {
    let dim = set.dim();
    let mut features = Vec::with_capacity(samples.len() * dim);
    let mut labels = Vec::with_capacity(samples.len());
    let mut sources = Vec::with_capacity(samples.len());
    let mut skew_of_vk = 0i64;
    for (i, s) in samples.iter().enumerate() {
        if let Ok(ex) = &s.extraction {
            features.extend_from_slice(ex.features.as_slice());
            labels.push(s.label);
            sources.push(i);
            if s.label == WakeLabel::Vk {
                skew_of_vk += if ex.sign_statistic > 0.0 { 1 } else { -1 };
            }
        }
    }
    let scaling = match set {
        FeatureSet::Paper => Scaling::identity(dim),
        FeatureSet::Enhanced => Scaling::standardize(dim, &features),
        FeatureSet::Field => field_scaling(&features),
    };
    let mut header = LibraryHeader::new(set, scaling);
    header.sensor_x = sensor_x as f32;
    // The skewness sign of vK at this sensor position, from the library's own vK entries.
    header.street_rule = StreetRule::Skewness {
        positive_is_vk: skew_of_vk >= 0,
    };
    if set == FeatureSet::Field {
        header.street_rule = StreetRule::Frequency {
            street_frequency: 1.0,
        };
        header.default_k = entries.k() as u8;
        header.storage = quantile_storage(&features, &header.scaling.center, step_quantile);
        // Rows as the file stores them, so calibration and evaluation see the shipped values.
        features = dequantized(&header, &features);
        (features, labels, sources) = ascending_first_code(&header, features, labels, sources);
        header.reject_distance = calibrate_rejection(&header, &features, &labels);
        header.min_envelope_variation =
            gated_envelope_thresholds(samples, ENVELOPE_QUANTILE, entries.envelope_margin());
    }
    AssembledLibrary {
        header,
        features,
        labels,
        sources,
    }
}
