//! The default setting's confusion matrix, and the answers that are not in it.

use classifier_core::WakeLabel;
use classifier_core::classify::{Classification, street_label};
use classifier_core::library::Table;

use super::table::SignRuleStats;
use crate::samples::sample::Sample;

pub use classifier_core::confusion::ConfusionMatrix;

/// Index of a label in [`WakeLabel::ALL`] (its discriminant).
fn index(label: WakeLabel) -> usize {
    label.to_u8() as usize
}

/// What the study reads off a [`ConfusionMatrix`] (host-only: it allocates).
pub trait ConfusionReport {
    /// The off-diagonal entries, largest first: `(truth, predicted, count)`.
    fn confusions(&self) -> Vec<(WakeLabel, WakeLabel, u64)>;
}

impl ConfusionReport for ConfusionMatrix {
    fn confusions(&self) -> Vec<(WakeLabel, WakeLabel, u64)> {
        let mut out: Vec<_> = WakeLabel::ALL
            .into_iter()
            .flat_map(|t| WakeLabel::ALL.into_iter().map(move |p| (t, p)))
            .filter(|(t, p)| t != p)
            .map(|(t, p)| (t, p, self.get(t, p)))
            .filter(|&(_, _, n)| n > 0)
            .collect();
        out.sort_by(|a, b| b.2.cmp(&a.2).then(index(a.0).cmp(&index(b.0))));
        out
    }
}

/// Confusion of the answered wakes, and the unfitted and rejected ones per true label.
pub(crate) fn default_confusion(
    outcomes: &[(&Sample, Option<Classification>)],
) -> (ConfusionMatrix, [usize; 5], [usize; 5], usize) {
    let mut confusion = ConfusionMatrix::new();
    let (mut unclassified, mut rejected, mut vote_correct) = ([0usize; 5], [0usize; 5], 0);
    for (test, c) in outcomes {
        let row = test.label.to_u8() as usize;
        match c {
            None => unclassified[row] += 1,
            Some(c) if c.rejected => rejected[row] += 1,
            Some(c) => {
                confusion.record(test.label, c.label);
                if c.class == test.label.vote_class() {
                    vote_correct += 1;
                }
            }
        }
    }
    (confusion, unclassified, rejected, vote_correct)
}

/// The 2S rule of the default library on every 2S test wake, independent of the vote.
pub(crate) fn street_rule_stats(table: &Table<'_>, tests: &[Sample]) -> SignRuleStats {
    let two_s: Vec<&Sample> = tests
        .iter()
        .filter(|t| matches!(t.label, WakeLabel::Vk | WakeLabel::Rvk))
        .collect();
    let rule = table.header().street_rule;
    let correct = two_s
        .iter()
        .filter(|t| {
            t.extraction
                .as_ref()
                .is_ok_and(|ex| street_label(rule, ex) == Some(t.label))
        })
        .count();
    SignRuleStats::new(correct, two_s.len())
}
