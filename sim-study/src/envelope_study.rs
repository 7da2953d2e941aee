//! What the field envelope adds to an evaluation: accuracy against the wake's distance, strength
//! and SNR (bins with Wilson intervals), a sweep at fixed SNR, and the rejection study (inputs
//! that are no wake against field test wakes, over the rejection distance: the ROC).

use classifier_core::classify::{Classification, classify};
use classifier_core::library::Table;
use classifier_core::{VoteClass, WakeLabel};
use serde::Serialize;

use crate::evaluation::{EvalError, Interval, wilson_interval};
use crate::library_build::Sample;
use crate::nonwake::{NonWake, NonWakeKind};

/// Accuracy of the test wakes whose parameter lies in `[from, to)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ParamBin {
    /// Lower edge (inclusive).
    pub from: f64,
    /// Upper edge (exclusive).
    pub to: f64,
    /// Correct answers.
    pub correct: usize,
    /// Test wakes.
    pub total: usize,
    /// `correct / total`.
    pub accuracy: f64,
    /// Wilson 95% interval.
    pub ci95: Interval,
}

/// Accuracy at one fixed SNR (every test wake re-noised at this SNR).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SnrPoint {
    /// SNR, dB.
    pub snr_db: f64,
    /// Correct answers.
    pub correct: usize,
    /// Test wakes.
    pub total: usize,
    /// `correct / total`.
    pub accuracy: f64,
    /// Wilson 95% interval.
    pub ci95: Interval,
    /// Test wakes answered `unknown`.
    pub rejected: usize,
}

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

/// Everything the field envelope adds to an evaluation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EnvelopeStudy {
    /// Accuracy against the closest-vortex distance h / L.
    pub by_h: Vec<ParamBin>,
    /// 2S accuracy against `|Gamma|`.
    pub by_gamma: Vec<ParamBin>,
    /// 2P accuracy against `S`.
    pub by_strength: Vec<ParamBin>,
    /// Accuracy against the window's SNR (dB).
    pub by_snr: Vec<ParamBin>,
    /// Accuracy at fixed SNRs.
    pub snr_sweep: Vec<SnrPoint>,
}

/// Whether a test wake's answer is its label (a rejected or unfitted wake is wrong).
pub fn is_correct(test: &Sample, c: Option<&Classification>) -> bool {
    c.and_then(Classification::answer) == Some(test.label)
}

/// Bins over `[lo, hi)` in `n` equal steps of `value(test)`; tests without a value are skipped.
pub fn bins(
    outcomes: &[(&Sample, Option<Classification>)],
    (lo, hi): (f64, f64),
    n: usize,
    value: impl Fn(&Sample) -> Option<f64>,
) -> Vec<ParamBin> {
    let width = (hi - lo) / n as f64;
    let mut counts = vec![(0usize, 0usize); n];
    for (test, c) in outcomes {
        let Some(v) = value(test) else { continue };
        let b = (((v - lo) / width).floor().max(0.0) as usize).min(n - 1);
        counts[b].1 += 1;
        if is_correct(test, c.as_ref()) {
            counts[b].0 += 1;
        }
    }
    counts
        .iter()
        .enumerate()
        .map(|(b, &(correct, total))| ParamBin {
            from: lo + b as f64 * width,
            to: lo + (b + 1) as f64 * width,
            correct,
            total,
            accuracy: ratio(correct, total),
            ci95: wilson_interval(correct, total),
        })
        .collect()
}

fn ratio(a: usize, b: usize) -> f64 {
    if b == 0 { 0.0 } else { a as f64 / b as f64 }
}

/// Classifies `tests` against `table` at `k`; a failed extraction is `None`.
pub fn classify_all<'s>(
    table: &Table<'_>,
    tests: &'s [Sample],
    k: usize,
) -> Result<Vec<(&'s Sample, Option<Classification>)>, EvalError> {
    tests
        .iter()
        .map(|t| match &t.extraction {
            Ok(ex) => classify(table, ex, k)
                .map(|c| (t, Some(c)))
                .map_err(EvalError::Classify),
            Err(_) => Ok((t, None)),
        })
        .collect()
}

/// Accuracy at each fixed SNR of `sweep` (tests re-simulated at that SNR).
pub fn snr_sweep(
    table: &Table<'_>,
    sweep: &[(f64, Vec<Sample>)],
    k: usize,
) -> Result<Vec<SnrPoint>, EvalError> {
    sweep
        .iter()
        .map(|(snr_db, tests)| {
            let out = classify_all(table, tests, k)?;
            let correct = out
                .iter()
                .filter(|(t, c)| is_correct(t, c.as_ref()))
                .count();
            let rejected = out
                .iter()
                .filter(|(_, c)| c.as_ref().is_some_and(|c| c.rejected))
                .count();
            Ok(SnrPoint {
                snr_db: *snr_db,
                correct,
                total: out.len(),
                accuracy: ratio(correct, out.len()),
                ci95: wilson_interval(correct, out.len()),
                rejected,
            })
        })
        .collect()
}

/// An input's distance for the ROC over the rejection distance: its nearest-neighbour distance,
/// or infinity when it is unknown at any distance (no features, or an amplitude steadier than
/// the envelope threshold of its class).
fn roc_distance(table: &Table<'_>, c: Option<&Classification>) -> f32 {
    let Some(c) = c else {
        return f32::INFINITY;
    };
    let steadiest = table.header().min_envelope_variation[c.class as usize];
    if c.extraction.envelope_variation < steadiest {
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

/// The bins of the field envelope over the default setting's outcomes.
pub fn envelope_bins(
    outcomes: &[(&Sample, Option<Classification>)],
    snr_sweep: Vec<SnrPoint>,
) -> EnvelopeStudy {
    let is_2s = |t: &Sample| matches!(t.label, WakeLabel::Vk | WakeLabel::Rvk);
    let strength = |t: &Sample| match t.spec {
        sim_physics::wake::WakeSpec::TwoS { gamma_abs, .. } => gamma_abs,
        sim_physics::wake::WakeSpec::TwoP { strength_s, .. } => strength_s,
    };
    EnvelopeStudy {
        by_h: bins(outcomes, (0.1, 0.5), 8, |t| t.h_over_l),
        by_gamma: bins(outcomes, (0.15, 0.9), 5, |t| is_2s(t).then(|| strength(t))),
        by_strength: bins(outcomes, (0.5, 1.1), 6, |t| {
            (!is_2s(t)).then(|| strength(t))
        }),
        by_snr: bins(outcomes, (15.0, 30.0), 5, |t| t.noise.map(|n| n.snr_db)),
        snr_sweep,
    }
}
