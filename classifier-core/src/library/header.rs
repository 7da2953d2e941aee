//! The library header: what a library was built from (feature set, scaling, row storage) and
//! for (window length, sample interval, fit band, sensor position), and the rules it answers
//! with (k, rejection distance, the 2S rule, the envelope thresholds).

use serde::{Deserialize, Serialize};

use super::error::LibraryError;
use crate::config::{DT, DT_TOLERANCE, F_MAX, MAX_FEATURES, WINDOW_LEN};
use crate::features::FeatureSet;
use crate::label::VoteClass;

/// Per-feature standardization: the kNN distance is `sqrt(sum_j (scale_j (q_j - x_j))^2)`.
/// `center` (the library mean) cancels in distances; it is kept so a standardized vector
/// `(x - center) * scale` can be shown or used for rejection of unknown wakes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scaling {
    /// Per-feature centre (mean over the library for `standardize`, 0 for `identity`).
    pub center: heapless::Vec<f32, MAX_FEATURES>,
    /// Per-feature factor (1/std for `standardize`, 1 for `identity`).
    pub scale: heapless::Vec<f32, MAX_FEATURES>,
}

impl Scaling {
    /// No scaling: raw features (paper mode, conventions §9). `dim` is capped at `MAX_FEATURES`.
    pub fn identity(dim: usize) -> Self {
        let dim = dim.min(MAX_FEATURES);
        let mut center = heapless::Vec::new();
        let mut scale = heapless::Vec::new();
        for _ in 0..dim {
            let _ = center.push(0.0);
            let _ = scale.push(1.0);
        }
        Scaling { center, scale }
    }

    /// Z-score standardization from the entries of a flat, entry-major feature array: centre =
    /// mean, scale = 1/std (population). A feature with zero or non-finite spread gets scale 1.
    /// Returns identity when `dim` is 0, above `MAX_FEATURES`, or `features` is empty.
    pub fn standardize(dim: usize, features: &[f32]) -> Self {
        if dim == 0 || dim > MAX_FEATURES || features.len() < dim {
            return Self::identity(dim);
        }
        let n = features.len() / dim;
        let mut out = Scaling {
            center: heapless::Vec::new(),
            scale: heapless::Vec::new(),
        };
        for j in 0..dim {
            let col = features.chunks_exact(dim).map(|row| row[j] as f64);
            let mean = col.clone().sum::<f64>() / n as f64;
            let var = col.map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
            let std = libm::sqrt(var) as f32;
            let scale = if std.is_finite() && std > 0.0 {
                1.0 / std
            } else {
                1.0
            };
            let center = if mean.is_finite() { mean as f32 } else { 0.0 };
            let _ = out.center.push(center);
            let _ = out.scale.push(if scale.is_finite() { scale } else { 1.0 });
        }
        out
    }

    /// Number of features this scaling covers.
    pub fn dim(&self) -> usize {
        self.scale.len()
    }

    pub(super) fn is_valid_for(&self, dim: usize) -> bool {
        self.center.len() == dim
            && self.scale.len() == dim
            && self.center.iter().all(|c| c.is_finite())
            && self.scale.iter().all(|s| s.is_finite() && *s > 0.0)
    }
}

/// How a 2S vote is split into vK and rvK.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum StreetRule {
    /// The sign of the skewness of U' (paper mode; see [`crate::classify::sign_rule`]): positive
    /// is vK for a sensor on the wake side away from the nose, negative at the nose
    /// (`positive_is_vk` false), where the tangential direction of the sheet turns round.
    Skewness {
        /// Whether positive skewness means vK at this library's sensor position.
        positive_is_vk: bool,
    },
    /// The passing frequency: a vK street drifts upstream and passes slower than the fluid,
    /// an rvK street faster, so the fitted `mu` below `street_frequency` (`U_inf / L`) is vK
    /// at any distance and sensor position.
    Frequency {
        /// `U_inf / L` of the library's wakes.
        street_frequency: f32,
    },
}

/// How entry rows are stored in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Storage {
    /// Four little-endian bytes per feature.
    F32,
    /// One signed byte `e` per feature: `x = center_j + e * step_j` (the scaling's centre).
    /// A quarter of the flash for a bounded rounding error (at most `step_j / 2`).
    I8 {
        /// Per-feature step, raw feature units.
        step: heapless::Vec<f32, MAX_FEATURES>,
    },
}

/// What a library was built from and for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LibraryHeader {
    /// Feature set of every entry.
    pub feature_set: FeatureSet,
    /// Window length `N` the features were computed with.
    pub window_len: u32,
    /// Sample interval the features were computed with.
    pub dt: f32,
    /// Upper end of the fit band.
    pub f_max: f32,
    /// Recommended k (0: use [`DEFAULT_K`](crate::config::DEFAULT_K)).
    pub default_k: u8,
    /// Distance scaling.
    pub scaling: Scaling,
    /// Sensor position x/c the entries were simulated at; a window from a sensor elsewhere
    /// sees a different signal (amplitude, and the skewness sign at the nose).
    pub sensor_x: f32,
    /// Nearest-neighbour distance above which a window is answered `unknown` (no wake of this
    /// library); infinity never rejects.
    pub reject_distance: f32,
    /// How a 2S vote becomes vK or rvK.
    pub street_rule: StreetRule,
    /// Row storage in the file.
    pub storage: Storage,
    /// Per vote class (indexed by `VoteClass as usize`): a window voted that class whose
    /// [`crate::features::Extraction::envelope_variation`] is below this is answered `unknown`
    /// (an amplitude steadier than any wake of the class the library holds); 0 never rejects.
    pub min_envelope_variation: [f32; VoteClass::COUNT],
}

impl LibraryHeader {
    /// A header for this crate's `WINDOW_LEN`, `DT`, `F_MAX`, with `default_k = 0`.
    pub fn new(feature_set: FeatureSet, scaling: Scaling) -> Self {
        LibraryHeader {
            feature_set,
            window_len: WINDOW_LEN as u32,
            dt: DT,
            f_max: F_MAX,
            default_k: 0,
            scaling,
            sensor_x: DEFAULT_SENSOR_X,
            reject_distance: f32::INFINITY,
            street_rule: StreetRule::Skewness {
                positive_is_vk: true,
            },
            storage: Storage::F32,
            min_envelope_variation: [0.0; VoteClass::COUNT],
        }
    }

    /// Bytes per stored feature value.
    pub fn value_bytes(&self) -> usize {
        match self.storage {
            Storage::F32 => 4,
            Storage::I8 { .. } => 1,
        }
    }

    pub(super) fn is_valid(&self) -> bool {
        let dim = self.feature_set.dim();
        let storage_ok = match &self.storage {
            Storage::F32 => true,
            Storage::I8 { step } => {
                step.len() == dim && step.iter().all(|s| s.is_finite() && *s > 0.0)
            }
        };
        let rule_ok = match self.street_rule {
            StreetRule::Skewness { .. } => true,
            StreetRule::Frequency { street_frequency } => {
                street_frequency.is_finite() && street_frequency > 0.0
            }
        };
        self.scaling.is_valid_for(dim)
            && storage_ok
            && rule_ok
            && (0.0..=1.0).contains(&self.sensor_x)
            && self.reject_distance > 0.0
            && self
                .min_envelope_variation
                .iter()
                .all(|m| m.is_finite() && *m >= 0.0)
    }
}

/// The sensor position x/c of the paper's default (mid-chord).
pub const DEFAULT_SENSOR_X: f32 = 0.5;

/// Largest difference between a library's sensor position and the caller's that still counts
/// as the same position (the panel collocation points are further apart than this).
pub const SENSOR_X_TOLERANCE: f32 = 1e-3;

fn check_window(header: &LibraryHeader) -> Result<(), LibraryError> {
    if header.window_len != WINDOW_LEN as u32 {
        return Err(LibraryError::WindowLenMismatch {
            expected: WINDOW_LEN as u32,
            found: header.window_len,
        });
    }
    if header.dt.is_nan() || (header.dt - DT).abs() > DT_TOLERANCE * DT {
        return Err(LibraryError::DtMismatch {
            expected: DT,
            found: header.dt,
        });
    }
    if header.f_max.is_nan() || (header.f_max - F_MAX).abs() > 1e-6 * F_MAX {
        return Err(LibraryError::FMaxMismatch {
            expected: F_MAX,
            found: header.f_max,
        });
    }
    Ok(())
}

/// The header fits this build's window and its own feature set, and its rules are in range.
pub(super) fn check_header(header: &LibraryHeader) -> Result<(), LibraryError> {
    check_window(header)?;
    if !header.scaling.is_valid_for(header.feature_set.dim()) {
        return Err(LibraryError::Inconsistent(
            "scaling does not match the feature set",
        ));
    }
    if !header.is_valid() {
        return Err(LibraryError::Inconsistent(
            "sensor position, rejection rule, 2S rule or storage out of range",
        ));
    }
    Ok(())
}
