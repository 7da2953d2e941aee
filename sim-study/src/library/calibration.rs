//! A field library's answer `unknown`: the rejection distance and the per-class envelope
//! thresholds, calibrated on the library's own entries.

use classifier_core::knn;
use classifier_core::library::{LibraryHeader, Table};
use classifier_core::{VoteClass, WakeLabel};
use rayon::prelude::*;

use crate::samples::sample::Sample;

/// Quantile of the library's leave-one-out nearest-neighbour distances that, times
/// [`REJECT_MARGIN`], sets the field library's rejection distance: a rule from the library's own
/// entries, so it follows the library's density. Chosen with `studies/reject_calibrate.rs` on
/// the validation seeds as the rule that rejects most non-wake inputs while rejecting at most
/// 1% of field wakes (docs/results.md, Answering `unknown`).
pub const REJECT_QUANTILE: f64 = 0.98;

/// Factor on the [`REJECT_QUANTILE`] distance.
pub const REJECT_MARGIN: f32 = 1.6;

/// Quantile of the envelope variation of a class's library entries that, times
/// [`Entries::envelope_margin`](super::entries::Entries::envelope_margin), is that class's
/// `min_envelope_variation` in a field library header. Chosen with
/// `studies/reject_calibrate.rs` on the validation seeds (docs/results.md, Answering
/// `unknown`).
pub const ENVELOPE_QUANTILE: f64 = 0.02;

/// The vote classes whose envelope threshold a field library sets (the others get 0: never
/// rejected for a steady amplitude). A 2S street is rigid, so its amplitude is steady by nature
/// and a steady input voted 2S says nothing; on the validation seeds the 2S and E1 thresholds
/// rejected wakes only (E1: O2 wakes voted E1), while O1 and O2 caught the chirps, tones and
/// square waves the distance lets through.
pub const ENVELOPE_CLASSES: [VoteClass; 2] = [VoteClass::O1, VoteClass::O2];

/// Per vote class, `margin` times the `quantile` of the envelope variation of the usable
/// `samples` labelled that class (0 for a class without samples).
pub fn envelope_thresholds(
    samples: &[Sample],
    quantile: f64,
    margin: f32,
) -> [f32; VoteClass::COUNT] {
    let mut out = [0.0f32; VoteClass::COUNT];
    for (c, o) in out.iter_mut().enumerate() {
        let mut v: Vec<f32> = samples
            .iter()
            .filter(|s| s.label.vote_class() as usize == c)
            .filter_map(|s| s.extraction.as_ref().ok())
            .map(|e| e.envelope_variation)
            .collect();
        if v.is_empty() {
            continue;
        }
        v.sort_by(f32::total_cmp);
        let i = ((v.len() - 1) as f64 * quantile).round() as usize;
        let t = v[i.min(v.len() - 1)] * margin;
        *o = if t.is_finite() && t > 0.0 { t } else { 0.0 };
    }
    out
}

/// [`envelope_thresholds`] for the [`ENVELOPE_CLASSES`] only, 0 (never rejected) for the other
/// classes: a field library header's `min_envelope_variation`.
pub fn gated_envelope_thresholds(
    samples: &[Sample],
    quantile: f64,
    margin: f32,
) -> [f32; VoteClass::COUNT] {
    let all = envelope_thresholds(samples, quantile, margin);
    let mut out = [0.0f32; VoteClass::COUNT];
    for c in ENVELOPE_CLASSES {
        out[c as usize] = all[c as usize];
    }
    out
}

/// Leave-one-out nearest-neighbour distances of a library's entries.
pub fn leave_one_out_distances(
    header: &LibraryHeader,
    features: &[f32],
    labels: &[WakeLabel],
) -> Vec<f32> {
    let dim = header.feature_set.dim();
    let Ok(table) = Table::from_slices(header, features, labels) else {
        return Vec::new();
    };
    features
        .par_chunks_exact(dim)
        .enumerate()
        .filter_map(|(i, row)| {
            let n = knn::nearest(&table, row, 2).ok()?;
            n.iter().find(|n| n.index as usize != i).map(|n| n.distance)
        })
        .collect()
}

/// [`REJECT_MARGIN`] times the [`REJECT_QUANTILE`] of the leave-one-out distances.
pub(crate) fn calibrate_rejection(
    header: &LibraryHeader,
    features: &[f32],
    labels: &[WakeLabel],
) -> f32 {
    let mut d = leave_one_out_distances(header, features, labels);
    if d.is_empty() {
        return f32::INFINITY;
    }
    d.sort_by(f32::total_cmp);
    let i = ((d.len() - 1) as f64 * REJECT_QUANTILE).round() as usize;
    let r = d[i.min(d.len() - 1)] * REJECT_MARGIN;
    if r.is_finite() && r > 0.0 {
        r
    } else {
        f32::INFINITY
    }
}
