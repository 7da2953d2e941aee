//! What the field envelope adds to an evaluation: accuracy against the wake's distance, strength
//! and SNR (bins with Wilson intervals), and a sweep at fixed SNR.

use classifier_core::WakeLabel;
use classifier_core::classify::Classification;
use classifier_core::library::Table;
use serde::Serialize;

use super::error::EvalError;
use super::outcomes::{classify_all, is_correct};
use crate::samples::sample::Sample;
use crate::statistics::{Interval, ratio, wilson_interval};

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
