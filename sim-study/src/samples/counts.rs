//! How many samples of each label a library takes, and taking them.

use classifier_core::WakeLabel;
use classifier_core::features::FeatureSet;

use super::sample::Sample;

/// The first `per_regime` usable samples of each label (in the order given), ordered by label.
pub fn take_per_regime(samples: &[Sample], per_regime: usize) -> Vec<Sample> {
    take_counts(samples, [per_regime; 5])
}

/// The first `counts[i]` usable samples of label `WakeLabel::ALL[i]` (in the order given),
/// ordered by label.
pub fn take_counts(samples: &[Sample], counts: [usize; 5]) -> Vec<Sample> {
    let mut out = Vec::with_capacity(counts.iter().sum());
    for (label, n) in WakeLabel::ALL.into_iter().zip(counts) {
        let mut of_label: Vec<&Sample> = samples
            .iter()
            .filter(|s| s.label == label && s.extraction.is_ok())
            .collect();
        of_label.sort_by_key(|s| s.rank);
        out.extend(of_label.into_iter().take(n).cloned());
    }
    out
}

/// Shares of the regimes (`WakeLabel::ALL` order: vK, rvK, E1, O1, O2) in a field library, in
/// [`FIELD_SHARE_UNITS`]ths: 2000 entries are 350 vK, 350 rvK, 400 E1, 400 O1 and 500 O2. A
/// 2S street is rigid and was labelled right with far fewer entries, while tight O2 pairs are
/// the errors. Chosen with `studies/library_select.rs` on the validation seeds as the split
/// best on field and protocol wakes (docs/results.md, Field mode, "Which entries").
pub const FIELD_SHARES: [usize; 5] = [7, 7, 8, 8, 10];

/// Denominator of [`FIELD_SHARES`].
pub const FIELD_SHARE_UNITS: usize = 40;

/// Entries of each label (`WakeLabel::ALL` order) in a library of `size` entries of `set`: an
/// equal split for paper and enhanced libraries, [`FIELD_SHARES`] for field libraries (what
/// the shares leave of `size` goes to O2).
pub fn regime_counts(set: FeatureSet, size: usize) -> [usize; 5] {
    match set {
        FeatureSet::Paper | FeatureSet::Enhanced => [size / 5; 5],
        FeatureSet::Field => {
            let mut counts = FIELD_SHARES.map(|s| size * s / FIELD_SHARE_UNITS);
            let rest = size - counts.iter().sum::<usize>();
            counts[4] += rest;
            counts
        }
    }
}

/// The most entries of one label in a library of `size` entries of `set`.
pub fn max_count(set: FeatureSet, size: usize) -> usize {
    regime_counts(set, size).into_iter().max().unwrap_or(0)
}
