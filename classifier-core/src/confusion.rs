//! The 5x5 confusion matrix over [`WakeLabel::ALL`]: rows are the true label, columns the
//! predicted one. One type for the accuracy study and the live inspector (no allocation).

use crate::label::WakeLabel;

/// Confusion counts: `counts[true][predicted]`, both in [`WakeLabel::ALL`] (byte) order.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ConfusionMatrix {
    /// Row = true label, column = predicted label.
    pub counts: [[u64; 5]; 5],
}

fn index(label: WakeLabel) -> usize {
    label.to_u8() as usize
}

fn ratio(num: u64, den: u64) -> f64 {
    if den == 0 {
        0.0
    } else {
        num as f64 / den as f64
    }
}

impl ConfusionMatrix {
    /// An empty matrix.
    pub fn new() -> Self {
        Self::default()
    }

    /// Counts one labelled window.
    pub fn record(&mut self, truth: WakeLabel, predicted: WakeLabel) {
        let c = &mut self.counts[index(truth)][index(predicted)];
        *c = c.saturating_add(1);
    }

    /// How many windows of `truth` were labelled `predicted`.
    pub fn get(&self, truth: WakeLabel, predicted: WakeLabel) -> u64 {
        self.counts[index(truth)][index(predicted)]
    }

    /// All recorded windows.
    pub fn total(&self) -> u64 {
        self.counts.iter().flatten().sum()
    }

    /// Windows on the diagonal.
    pub fn correct(&self) -> u64 {
        (0..5).map(|i| self.counts[i][i]).sum()
    }

    /// Windows whose true label is `truth`.
    pub fn row_total(&self, truth: WakeLabel) -> u64 {
        self.counts[index(truth)].iter().sum()
    }

    /// Overall accuracy, 0 when empty.
    pub fn accuracy(&self) -> f64 {
        ratio(self.correct(), self.total())
    }

    /// Fraction of windows of `truth` labelled correctly (recall), 0 when none.
    pub fn recall(&self, truth: WakeLabel) -> f64 {
        ratio(self.get(truth, truth), self.row_total(truth))
    }

    /// Adds another matrix's counts.
    pub fn merge(&mut self, other: &ConfusionMatrix) {
        for (row, other_row) in self.counts.iter_mut().zip(&other.counts) {
            for (c, o) in row.iter_mut().zip(other_row) {
                *c = c.saturating_add(*o);
            }
        }
    }
}
