//! The accuracy table over `k x size`, and the proportions it is made of.

use serde::Serialize;

use crate::statistics::{Interval, ratio, wilson_interval};

/// One cell of the accuracy table.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Cell {
    /// Neighbours in the vote.
    pub k: usize,
    /// Library entries (all regimes together).
    pub size: usize,
    /// Correctly labelled test wakes.
    pub correct: usize,
    /// Test wakes.
    pub total: usize,
    /// `correct / total`.
    pub accuracy: f64,
    /// Wilson 95% interval of the accuracy.
    pub ci95: Interval,
}

impl Cell {
    /// A cell from its counts.
    pub fn new(k: usize, size: usize, correct: usize, total: usize) -> Self {
        Cell {
            k,
            size,
            correct,
            total,
            accuracy: ratio(correct, total),
            ci95: wilson_interval(correct, total),
        }
    }
}

/// Accuracy over `k x size`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AccuracyTable {
    /// Row keys.
    pub ks: Vec<usize>,
    /// Column keys.
    pub sizes: Vec<usize>,
    /// Row-major: `cells[i * sizes.len() + j]` is `(ks[i], sizes[j])`.
    pub cells: Vec<Cell>,
}

impl AccuracyTable {
    /// The cell for `(k, size)`, if both are in the table.
    pub fn cell(&self, k: usize, size: usize) -> Option<&Cell> {
        let i = self.ks.iter().position(|&x| x == k)?;
        let j = self.sizes.iter().position(|&x| x == size)?;
        self.cells.get(i * self.sizes.len() + j)
    }

    /// Smallest and largest accuracy over all cells.
    pub fn range(&self) -> (f64, f64) {
        self.cells
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| {
                (lo.min(c.accuracy), hi.max(c.accuracy))
            })
    }
}

/// How often the vK/rvK sign rule named the right street, over the 2S test wakes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct SignRuleStats {
    /// 2S test wakes whose sign-rule label matched the truth.
    pub correct: usize,
    /// 2S test wakes.
    pub total: usize,
    /// `correct / total`.
    pub accuracy: f64,
    /// Wilson 95% interval.
    pub ci95: Interval,
}

impl SignRuleStats {
    /// From counts.
    pub fn new(correct: usize, total: usize) -> Self {
        SignRuleStats {
            correct,
            total,
            accuracy: ratio(correct, total),
            ci95: wilson_interval(correct, total),
        }
    }
}
