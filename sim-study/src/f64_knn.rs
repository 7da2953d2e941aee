//! The selection studies' kNN: f64 feature rows, z-scored over the library and weighted, a
//! vote with ties to the nearest tied class. The examples that choose features, weights and
//! library splits on the validation seeds share it, so their figures are comparable; the
//! shipped pipeline (i8 rows, rejection) is `classifier_core::classify`.

use classifier_core::WakeLabel;
use rayon::prelude::*;

use classifier_core::features::FeatureSet;
use sim_physics::dataset::{Draw, Envelope, envelope_draws};
use sim_physics::signal::SensorModel;

use crate::progress::Progress;
use crate::samples::sample::Sample;
use crate::samples::simulate::simulate_and_extract;

/// One wake: its label and its feature vector.
pub type Row = (WakeLabel, Vec<f64>);

/// The feature rows of `samples` whose extraction succeeded.
pub fn rows(samples: &[Sample]) -> Vec<Row> {
    samples
        .iter()
        .filter_map(|x| {
            let e = x.extraction.as_ref().ok()?;
            let v: Vec<f64> = e.features.as_slice().iter().map(|&f| f as f64).collect();
            Some((x.label, v))
        })
        .collect()
}

/// The feature rows of `per_regime` wakes of each regime drawn from `envelope` with `seed`,
/// each re-noised at `snr` dB if given (a validation set of the selection studies).
pub fn simulated_rows(
    model: &SensorModel,
    envelope: Envelope,
    per_regime: usize,
    seed: u64,
    snr: Option<f64>,
) -> Vec<Row> {
    let draws: Vec<Draw> = envelope_draws(envelope, per_regime, seed)
        .iter()
        .map(|d| snr.map_or(*d, |s| d.with_snr(s)))
        .collect();
    rows(
        &simulate_and_extract(model, &draws, 0, FeatureSet::Field, &Progress::HIDDEN)
            .expect("wakes"),
    )
}

/// How each of the k nearest rows counts in the vote.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VoteWeight {
    /// One vote each (the shipped rule).
    Count,
    /// `(d_1 / d_i)^p`: the nearest row counts 1, farther rows less.
    InverseDistance(f64),
    /// `1 / i^p` for the `i`-th nearest (`i` from 1).
    Rank(f64),
}

impl VoteWeight {
    fn of(self, rank: usize, distance: f64, nearest: f64) -> f64 {
        match self {
            VoteWeight::Count => 1.0,
            // Two rows at distance 0 count fully; a 0 nearest with a farther row gives it 0.
            VoteWeight::InverseDistance(p) if distance > 0.0 => (nearest / distance).powf(p),
            VoteWeight::InverseDistance(_) => 1.0,
            VoteWeight::Rank(p) => 1.0 / (1.0 + rank as f64).powf(p),
        }
    }
}

/// Share of `total` validation wakes whose k-nearest vote over `lib` (features scaled by
/// `weights` over their library standard deviation) is their class; wakes without features
/// (`total` minus `val.len()`) count wrong. 0 when `lib` has no more than `k` rows.
pub fn vote_accuracy(lib: &[Row], val: &[Row], weights: &[f64], k: usize, total: usize) -> f64 {
    weighted_vote_accuracy(lib, val, weights, k, total, VoteWeight::Count)
}

/// [`vote_accuracy`] with each neighbour's vote weighted by `rule`.
pub fn weighted_vote_accuracy(
    lib: &[Row],
    val: &[Row],
    weights: &[f64],
    k: usize,
    total: usize,
    rule: VoteWeight,
) -> f64 {
    scaled_vote_accuracy(lib, val, &weighted_scale(lib, weights), k, total, rule)
}

/// [`weighted_vote_accuracy`] with the distance's per-feature factors given as they are (rows
/// already in the coordinates the distance is Euclidean in: `scale` all 1).
pub fn scaled_vote_accuracy(
    lib: &[Row],
    val: &[Row],
    scale: &[f64],
    k: usize,
    total: usize,
    rule: VoteWeight,
) -> f64 {
    if k == 0 || lib.len() <= k {
        return 0.0;
    }
    let correct: usize = val
        .par_iter()
        .map(|q| usize::from(vote(lib, q, scale, k, rule) == Some(q.0.vote_class())))
        .sum();
    correct as f64 / total.max(1) as f64
}

/// `weights[j]` over the standard deviation of feature `j` in `lib`.
fn weighted_scale(lib: &[Row], weights: &[f64]) -> Vec<f64> {
    let n = lib.len() as f64;
    (0..weights.len())
        .map(|j| {
            let m = lib.iter().map(|r| r.1[j]).sum::<f64>() / n;
            let v = lib.iter().map(|r| (r.1[j] - m).powi(2)).sum::<f64>() / n;
            weights[j] / v.sqrt().max(1e-12)
        })
        .collect()
}

/// The class with the largest summed vote of the `k` nearest rows, ties to the nearest tied
/// class.
fn vote(
    lib: &[Row],
    q: &Row,
    scale: &[f64],
    k: usize,
    rule: VoteWeight,
) -> Option<classifier_core::VoteClass> {
    let mut ds: Vec<(f64, usize)> = lib
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let d2 = (0..scale.len())
                .map(|j| ((q.1[j] - r.1[j]) * scale[j]).powi(2))
                .sum::<f64>();
            (d2, i)
        })
        .collect();
    ds.select_nth_unstable_by(k, |a, b| a.0.total_cmp(&b.0));
    let mut top: Vec<_> = ds[..k].to_vec();
    top.sort_by(|a, b| a.0.total_cmp(&b.0));
    let nearest = top.first()?.0.sqrt();
    let mut sums = [0.0f64; 4];
    for (rank, &(d2, i)) in top.iter().enumerate() {
        sums[lib[i].0.vote_class() as usize] += rule.of(rank, d2.sqrt(), nearest);
    }
    let max = sums.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    top.iter()
        .map(|&(_, i)| lib[i].0.vote_class())
        .find(|c| sums[*c as usize] == max)
}
