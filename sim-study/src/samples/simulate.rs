//! Labelled wakes simulated and turned into feature vectors by classifier-core's own
//! [`classifier_core::features::extract`] (the exact code the classifier runs on a window:
//! there is no second feature implementation).
//!
//! # Reproducibility and subsets
//! The simulator's protocol draws are a per-label prefix family: the first `n` draws of a label
//! for any larger count are the same wakes, bit for bit. [`extract_counts`] keeps that property
//! even when a feature extraction fails (a wake whose spectrum cannot be fitted is skipped and
//! the next draw of that label takes its place), so `n` samples of a label are always the first
//! `n` usable wakes of that label. The accuracy study relies on this to cut every library size
//! out of one simulation, and the committed default libraries are the same bytes as the study's
//! largest cell for the same seed.
//!
//! Samples are ordered by label ([`WakeLabel::ALL`]) and by draw within a label.

use classifier_core::WakeLabel;
use classifier_core::config::WINDOW_LEN;
use classifier_core::features::{FeatureSet, extract};
use rayon::prelude::*;
use sim_physics::dataset::{Draw, Envelope, envelope_draws};
use sim_physics::signal::SensorModel;

use super::counts::take_counts;
use super::error::BuildError;
use super::sample::{Failure, Sample, to_window};
use crate::progress::Progress;

/// A simulated window, or why the simulator gave none.
pub type SimulatedWindow = Result<Box<[f32; WINDOW_LEN]>, Failure>;

/// Simulates `draws` and extracts `set` features from each, in parallel, order preserved.
/// `first_rank` is the rank (position among its label's draws) of each label's first draw here.
pub fn simulate_and_extract(
    model: &SensorModel,
    draws: &[Draw],
    first_rank: usize,
    set: FeatureSet,
    progress: &Progress,
) -> Result<Vec<Sample>, BuildError> {
    // One wake at a time (not `dataset::generate`, which stops at the first failure): a draw
    // the simulator cannot integrate is kept as a failed sample, skipped by libraries and
    // counted wrong in tests, instead of aborting a whole study. Each window is dropped once
    // its features are out (a library's pool holds thousands).
    let pb = progress.bar(draws.len(), "wakes");
    let samples = draws
        .par_iter()
        .zip(ranks(draws, first_rank).par_iter())
        .map(|(d, &rank)| {
            let window = simulate_window(model, d)?;
            pb.inc(1);
            Ok(sample(d, rank, &window, set))
        })
        .collect::<Result<Vec<_>, BuildError>>();
    pb.finish_and_clear();
    samples
}

/// The windows of `draws`, simulated in parallel, order preserved: for extracting several
/// feature sets from the same wakes without simulating them again.
pub fn simulate_windows(
    model: &SensorModel,
    draws: &[Draw],
    progress: &Progress,
) -> Result<Vec<SimulatedWindow>, BuildError> {
    let pb = progress.bar(draws.len(), "wakes");
    let windows = draws
        .par_iter()
        .map(|d| {
            let window = simulate_window(model, d);
            pb.inc(1);
            window
        })
        .collect();
    pb.finish_and_clear();
    windows
}

/// The samples of `draws` from their [`simulate_windows`], `set` features extracted: the
/// samples [`simulate_and_extract`] gives.
pub fn extract_windows(
    draws: &[Draw],
    windows: &[SimulatedWindow],
    first_rank: usize,
    set: FeatureSet,
) -> Vec<Sample> {
    draws
        .par_iter()
        .zip(windows)
        .zip(ranks(draws, first_rank))
        .map(|((d, window), rank)| sample(d, rank, window, set))
        .collect()
}

/// The window of draw `d`; a simulation failure is the window's, a window of the wrong length
/// (a misconfigured sensor model) everyone's.
fn simulate_window(model: &SensorModel, d: &Draw) -> Result<SimulatedWindow, BuildError> {
    match d.simulate(model) {
        Ok(signal) => Ok(Ok(to_window(&signal.samples)?)),
        Err(e) => Ok(Err(Failure::Simulation(e.to_string()))),
    }
}

/// Each draw's rank among the draws of its label, the first of each label at `first_rank`.
fn ranks(draws: &[Draw], first_rank: usize) -> Vec<usize> {
    let mut seen = [0usize; 5];
    draws
        .iter()
        .map(|d| {
            let slot = &mut seen[d.label.to_u8() as usize];
            *slot += 1;
            first_rank + *slot - 1
        })
        .collect()
}

/// The sample of draw `d` of `rank`, `set` features extracted from its window.
fn sample(d: &Draw, rank: usize, window: &SimulatedWindow, set: FeatureSet) -> Sample {
    let extraction = window
        .as_ref()
        .map_err(Clone::clone)
        .and_then(|w| extract(w, set).map_err(Failure::Features));
    Sample {
        id: d.id,
        rank,
        label: d.label,
        spec: d.spec,
        warmup: d.warmup,
        h_over_l: d.h_over_l,
        noise: d.noise,
        extraction,
    }
}

/// The first `per_regime` usable wakes of each label for `seed`, ordered by label then draw
/// ([`extract_counts`] with `per_regime` of each).
pub fn extract_protocol(
    model: &SensorModel,
    envelope: Envelope,
    per_regime: usize,
    seed: u64,
    set: FeatureSet,
    progress: &Progress,
) -> Result<Vec<Sample>, BuildError> {
    extract_counts(model, envelope, [per_regime; 5], seed, set, progress)
}

/// The first `counts[i]` usable wakes of label `WakeLabel::ALL[i]` for `seed`, ordered by label
/// then draw; only those draws are simulated.
///
/// Draws that cannot be simulated or whose features cannot be extracted are skipped; the next
/// draws of the same label are simulated in place of them (up to twice `counts[i] + 8` draws of
/// the label before giving up).
pub fn extract_counts(
    model: &SensorModel,
    envelope: Envelope,
    counts: [usize; 5],
    seed: u64,
    set: FeatureSet,
    progress: &Progress,
) -> Result<Vec<Sample>, BuildError> {
    let most = counts.into_iter().max().unwrap_or(0);
    let first = label_draws(envelope, most, seed, |label, rank| rank < counts[label]);
    let mut samples = simulate_and_extract(model, &first, 0, set, progress)?;
    let mut drawn = counts;
    for (i, label) in WakeLabel::ALL.into_iter().enumerate() {
        let usable = |samples: &[Sample]| {
            samples
                .iter()
                .filter(|s| s.label == label && s.extraction.is_ok())
                .count()
        };
        while usable(&samples) < counts[i] {
            if drawn[i] >= 2 * (counts[i] + 8) {
                return Err(BuildError::TooManyFailures {
                    label,
                    usable: usable(&samples),
                    tried: drawn[i],
                });
            }
            // Prefix property: per label, the larger draw set starts with the draws already
            // simulated. Only this label's new tail (ranks drawn..) is simulated.
            let more = (drawn[i] / 4).max(4);
            let tail = label_draws(envelope, drawn[i] + more, seed, |l, rank| {
                l == i && rank >= drawn[i]
            });
            samples.extend(simulate_and_extract(model, &tail, drawn[i], set, progress)?);
            drawn[i] += more;
        }
    }
    Ok(take_counts(&samples, counts))
}

/// The draws of `envelope_draws(envelope, per_regime, seed)` for which `keep(label index, rank
/// among the label's draws)` holds, in draw order.
fn label_draws(
    envelope: Envelope,
    per_regime: usize,
    seed: u64,
    keep: impl Fn(usize, usize) -> bool,
) -> Vec<Draw> {
    let mut seen = [0usize; 5];
    envelope_draws(envelope, per_regime, seed)
        .into_iter()
        .filter(|d| {
            let label = d.label.to_u8() as usize;
            seen[label] += 1;
            keep(label, seen[label] - 1)
        })
        .collect()
}
