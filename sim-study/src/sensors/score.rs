//! One configuration (a subset of the candidates at a sensor floor): its array library built
//! from the library split as `build-library --mode array` builds one (entries as drawn,
//! standardized per feature with the feature groups' weights of
//! [`ArrayLibraryConfig::default`]), then scored on another split by classifier-core's own
//! kNN decision ([`decide`]).
//!
//! The score is the vote's: the label right (no `unknown` rule, whose calibration is a choice
//! of the shipped library, not a property of the sensors), and for the wakes whose label is
//! right, the side, h, yaw and strength errors: what the sensors tell, not how cautious a rule
//! is about it.

use classifier_core::array::{
    ArrayChannel, ArrayFeatures, ArrayHeader, ArrayTable, ArrayTarget, HostArrayScratch,
    array_features, decide, encode_array,
};
use classifier_core::config::{ARRAY_MAX_CHANNELS, K_MAX};
use rayon::prelude::*;

use super::pool::{Floor, Pool, PoolWake, noisy_windows};
use crate::array::build::{ArrayLibraryConfig, standardize};
use crate::array::wakes::ArrayStudyError;
use crate::statistics::{Interval, ratio, wilson_interval};

/// How a configuration did on one split.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Score {
    /// Wakes scored.
    pub wakes: usize,
    /// Of them, the vote's label right (a wake without features counts wrong).
    pub right: usize,
    /// Of the right, the side right.
    pub side_right: usize,
    /// Median and 90th percentile of |h error| / L over the right.
    pub h_error: (f64, f64),
    /// Median |yaw error|, degrees, over the right.
    pub yaw_error: f64,
    /// Median relative strength error over the right.
    pub strength_error: f64,
    /// Library entries.
    pub entries: usize,
}

impl Score {
    /// Right of all.
    pub fn accuracy(&self) -> f64 {
        ratio(self.right, self.wakes)
    }

    /// Wilson 95% interval of [`Score::accuracy`].
    pub fn accuracy_interval(&self) -> Interval {
        wilson_interval(self.right, self.wakes)
    }

    /// Side right of the right (NaN when none is right: nothing to tell; the table prints
    /// `-` and the figures leave it out).
    pub fn side_accuracy(&self) -> f64 {
        if self.right == 0 {
            return f64::NAN;
        }
        ratio(self.side_right, self.right)
    }
}

/// The features of every wake of `split` on `subset` at `floor`, with its truth.
pub fn split_features(
    pool: &Pool,
    split: &[PoolWake],
    subset: &[usize],
    floor: Floor,
) -> Vec<(Option<ArrayFeatures>, ArrayTarget)> {
    let channels = subset_channels(pool, subset);
    split
        .par_iter()
        .map_init(HostArrayScratch::new, |scratch, w| {
            let windows = noisy_windows(pool, w, subset, floor);
            let f = array_features(&channels, &windows, scratch).ok();
            (f, w.target)
        })
        .collect()
}

/// The library header's channels of `subset`.
pub fn subset_channels(pool: &Pool, subset: &[usize]) -> Vec<ArrayChannel> {
    subset
        .iter()
        .filter_map(|&c| pool.channels.get(c).cloned())
        .collect()
}

/// The array library of `subset` from library features (wakes with every feature are
/// entries, as in the shipped library).
pub fn library(
    pool: &Pool,
    subset: &[usize],
    feats: &[(Option<ArrayFeatures>, ArrayTarget)],
) -> Result<Vec<u8>, ArrayStudyError> {
    let cfg = ArrayLibraryConfig::default();
    let mut channels = heapless::Vec::<ArrayChannel, ARRAY_MAX_CHANNELS>::new();
    for ch in subset_channels(pool, subset) {
        channels.push(ch).map_err(|_| {
            ArrayStudyError::Channels(format!(
                "{} channels: an array library holds at most {ARRAY_MAX_CHANNELS}",
                subset.len()
            ))
        })?;
    }
    let mut rows = Vec::new();
    let mut targets = Vec::new();
    for (f, t) in feats {
        if let Some(f) = f.filter(|f| f.valid[..f.dim].iter().all(|v| *v)) {
            rows.extend_from_slice(f.as_slice());
            targets.push(*t);
        }
    }
    let mut header = ArrayHeader::new(channels, cfg.k.clamp(1, K_MAX as u8));
    standardize(&mut header, &rows, &cfg.weights);
    encode_array(&header, &rows, &targets)
        .map_err(|e| ArrayStudyError::Channels(format!("array library not encodable: {e}")))
}

/// How `table` does on `feats`.
pub fn score(table: &ArrayTable<'_>, feats: &[(Option<ArrayFeatures>, ArrayTarget)]) -> Score {
    let decided: Vec<_> = feats
        .par_iter()
        .map(|(f, t)| (f.map(|f| decide(table, f)), *t))
        .collect();
    let mut s = Score {
        wakes: feats.len(),
        entries: table.len(),
        ..Score::default()
    };
    let (mut h, mut yaw, mut strength) = (Vec::new(), Vec::new(), Vec::new());
    for (r, t) in &decided {
        let Some(r) = r.filter(|r| r.voted == t.label) else {
            continue;
        };
        s.right += 1;
        s.side_right += usize::from(r.side == t.side);
        h.push((r.h.value - t.h).abs() as f64);
        yaw.push((r.yaw.value - t.yaw_deg).abs() as f64);
        strength.push(((r.strength.value - t.strength) / t.strength).abs() as f64);
    }
    s.h_error = (quantile(&mut h, 0.5), quantile(&mut h, 0.9));
    s.yaw_error = quantile(&mut yaw, 0.5);
    s.strength_error = quantile(&mut strength, 0.5);
    s
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Builds the library of `subset` at `floor` from the library split and scores it on
/// `split`.
pub fn evaluate_subset(
    pool: &Pool,
    subset: &[usize],
    floor: Floor,
    split: &[PoolWake],
) -> Result<Score, ArrayStudyError> {
    let lib_feats = split_features(pool, &pool.library, subset, floor);
    let bytes = library(pool, subset, &lib_feats)?;
    let table = ArrayTable::decode(&bytes)
        .map_err(|e| ArrayStudyError::Channels(format!("array library not decodable: {e}")))?;
    Ok(score(&table, &split_features(pool, split, subset, floor)))
}
