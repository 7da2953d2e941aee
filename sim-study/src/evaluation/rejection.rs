//! The rejection study: inputs that are no wake against test wakes, over the rejection
//! distance (the ROC).

use classifier_core::VoteClass;
use classifier_core::classify::{Classification, classify};
use classifier_core::library::Table;
use serde::Serialize;

use super::error::EvalError;
use crate::nonwake::{NonWake, NonWakeKind};
use crate::samples::sample::Sample;
use crate::statistics::{Interval, ratio, wilson_interval};

/// How many inputs of one kind were answered `unknown`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct KindRejection {
    /// The kind of input.
    pub kind: NonWakeKind,
    /// Answered `unknown` (rejected by distance, or no spectrum fit).
    pub rejected: usize,
    /// Inputs.
    pub total: usize,
    /// Wilson 95% interval of the rejection rate.
    pub ci95: Interval,
}

/// One operating point of the rejection rule.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RocPoint {
    /// Rejection distance (the envelope gate stays as the library sets it).
    pub threshold: f32,
    /// Fraction of test wakes rejected (false rejections).
    pub wakes_rejected: f64,
    /// Fraction of non-wake inputs rejected.
    pub non_wakes_rejected: f64,
}

/// The rejection study at the library's own rejection distance, and its ROC.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RejectionStudy {
    /// The library header's rejection distance.
    pub reject_distance: f32,
    /// The library header's smallest envelope variation per vote class (0: no gate).
    pub min_envelope_variation: [f32; VoteClass::COUNT],
    /// Test wakes answered `unknown`.
    pub wakes_rejected: usize,
    /// Test wakes.
    pub wakes: usize,
    /// Per kind of non-wake input (the 2P `other` regime among them).
    pub kinds: Vec<KindRejection>,
    /// Non-wake inputs rejected, all kinds except the 2P `other` regime (which is a wake).
    pub non_wakes_rejected: usize,
    /// Non-wake inputs, all kinds except the 2P `other` regime.
    pub non_wakes: usize,
    /// Operating points over the rejection distance.
    pub roc: Vec<RocPoint>,
}

/// An input's distance for the ROC over the rejection distance: its nearest-neighbour distance,
/// or infinity when it is unknown at any distance (no features, or rejected by a rule other
/// than the distance: an amplitude steadier than the envelope threshold of its class, or a
/// periodic input that is no street).
fn roc_distance(table: &Table<'_>, c: Option<&Classification>) -> f32 {
    let Some(c) = c else {
        return f32::INFINITY;
    };
    if c.rejected && c.nearest_distance <= table.header().reject_distance {
        f32::INFINITY
    } else {
        c.nearest_distance
    }
}

/// The rejection study of `table` on `tests` (at `k`) and `non_wakes`.
pub fn rejection_study(
    table: &Table<'_>,
    outcomes: &[(&Sample, Option<Classification>)],
    non_wakes: &[NonWake],
    k: usize,
) -> Result<RejectionStudy, EvalError> {
    let wake_d: Vec<f32> = outcomes
        .iter()
        .map(|(_, c)| roc_distance(table, c.as_ref()))
        .collect();
    let mut kind_d: Vec<(NonWakeKind, f32)> = Vec::with_capacity(non_wakes.len());
    for n in non_wakes {
        let c = match &n.extraction {
            Ok(ex) => Some(classify(table, ex, k).map_err(EvalError::Classify)?),
            Err(_) => None,
        };
        kind_d.push((n.kind, roc_distance(table, c.as_ref())));
    }
    // At the library's own distance an input is rejected exactly when the classifier says so.
    let limit = table.header().reject_distance;
    let kinds = NonWakeKind::ALL
        .into_iter()
        .map(|kind| {
            let of: Vec<f32> = kind_d.iter().filter(|x| x.0 == kind).map(|x| x.1).collect();
            let rejected = of.iter().filter(|&&d| d > limit).count();
            KindRejection {
                kind,
                rejected,
                total: of.len(),
                ci95: wilson_interval(rejected, of.len()),
            }
        })
        .filter(|k| k.total > 0)
        .collect::<Vec<_>>();
    let not_wakes: Vec<f32> = kind_d
        .iter()
        .filter(|x| x.0 != NonWakeKind::Other2P)
        .map(|x| x.1)
        .collect();
    Ok(RejectionStudy {
        reject_distance: limit,
        min_envelope_variation: table.header().min_envelope_variation,
        wakes_rejected: wake_d.iter().filter(|&&d| d > limit).count(),
        wakes: wake_d.len(),
        kinds,
        non_wakes_rejected: not_wakes.iter().filter(|&&d| d > limit).count(),
        non_wakes: not_wakes.len(),
        roc: roc(&wake_d, &not_wakes),
    })
}

/// Operating points at every distinct finite distance of either population (thinned to ~200).
fn roc(wakes: &[f32], non_wakes: &[f32]) -> Vec<RocPoint> {
    let mut t: Vec<f32> = wakes
        .iter()
        .chain(non_wakes)
        .copied()
        .filter(|d| d.is_finite())
        .collect();
    t.sort_by(f32::total_cmp);
    t.dedup();
    let step = (t.len() / 200).max(1);
    let frac = |v: &[f32], th: f32| ratio(v.iter().filter(|&&d| d > th).count(), v.len());
    t.iter()
        .step_by(step)
        .map(|&th| RocPoint {
            threshold: th,
            wakes_rejected: frac(wakes, th),
            non_wakes_rejected: frac(non_wakes, th),
        })
        .collect()
}
