//! Accuracy study over `k` and library size (SPEC section 7, issue 4).
//!
//! # Protocol
//! One library of the largest requested size (equal count per regime, seed `library_seed`) and
//! `M` test wakes (equal split over the five regimes, seed `test_seed != library_seed`) are
//! simulated **once**; every cell of the `k x size` table then uses the first `size / 5` library
//! entries of each regime and the same test wakes. Reusing realizations keeps the whole table
//! at the cost of one simulation pass, and makes cells comparable: a larger library is a
//! superset of a smaller one, exactly as if the library had been grown.
//!
//! Features are extracted with classifier-core's own feature code and classified with its own
//! kNN and sign rule (see [`crate::library_build`]); nothing here re-implements them.
//!
//! # What this module holds
//! - [`wilson_interval`]: the 95% score interval of a binomial proportion.
//! - [`ConfusionMatrix`]: 5x5 counts, rows = true label, columns = predicted label.
//! - [`AccuracyTable`]: one [`Cell`] per `(k, size)`.
//! - [`Evaluation`]: everything `sim-publisher evaluate` prints, serialisable as one JSON
//!   document, and [`Evaluation::render_text`] for people.

use std::fmt::Write as _;

use classifier_core::WakeLabel;
use serde::Serialize;

/// Two-sided 95% normal quantile, `Phi^-1(0.975)`.
pub const Z_95: f64 = 1.959_963_984_540_054;

/// A closed interval `[lo, hi]` of a proportion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Interval {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

/// Wilson score interval for `successes` out of `trials` at normal quantile `z`.
///
/// Chosen over the Wald interval because it stays inside [0, 1] and keeps its coverage near 0%
/// and 100% accuracy, where most of our cells are. With no trials the interval is [0, 1]
/// (nothing is known).
pub fn wilson_interval_z(successes: usize, trials: usize, z: f64) -> Interval {
    if trials == 0 {
        return Interval { lo: 0.0, hi: 1.0 };
    }
    let n = trials as f64;
    let p = successes.min(trials) as f64 / n;
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denom;
    Interval {
        lo: (centre - half).max(0.0),
        hi: (centre + half).min(1.0),
    }
}

/// Wilson 95% interval (see [`wilson_interval_z`]).
pub fn wilson_interval(successes: usize, trials: usize) -> Interval {
    wilson_interval_z(successes, trials, Z_95)
}

/// Index of a label in [`WakeLabel::ALL`] (its discriminant).
fn index(label: WakeLabel) -> usize {
    label.to_u8() as usize
}

/// 5x5 confusion counts over [`WakeLabel::ALL`]: `counts[true][predicted]`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct ConfusionMatrix {
    /// Row = true label, column = predicted label, both in [`WakeLabel::ALL`] order.
    pub counts: [[usize; 5]; 5],
}

impl ConfusionMatrix {
    /// An empty matrix.
    pub fn new() -> Self {
        Self::default()
    }

    /// Counts one classified test wake.
    pub fn record(&mut self, truth: WakeLabel, predicted: WakeLabel) {
        self.counts[index(truth)][index(predicted)] += 1;
    }

    /// How many wakes of `truth` were labelled `predicted`.
    pub fn get(&self, truth: WakeLabel, predicted: WakeLabel) -> usize {
        self.counts[index(truth)][index(predicted)]
    }

    /// All recorded wakes.
    pub fn total(&self) -> usize {
        self.counts.iter().flatten().sum()
    }

    /// Wakes on the diagonal.
    pub fn correct(&self) -> usize {
        (0..5).map(|i| self.counts[i][i]).sum()
    }

    /// Wakes whose true label is `truth`.
    pub fn row_total(&self, truth: WakeLabel) -> usize {
        self.counts[index(truth)].iter().sum()
    }

    /// Overall accuracy, 0 when empty.
    pub fn accuracy(&self) -> f64 {
        ratio(self.correct(), self.total())
    }

    /// Fraction of wakes of `truth` labelled correctly (recall), 0 when none.
    pub fn recall(&self, truth: WakeLabel) -> f64 {
        ratio(self.get(truth, truth), self.row_total(truth))
    }

    /// Adds another matrix's counts.
    pub fn merge(&mut self, other: &ConfusionMatrix) {
        for (row, other_row) in self.counts.iter_mut().zip(&other.counts) {
            for (c, o) in row.iter_mut().zip(other_row) {
                *c += o;
            }
        }
    }

    /// The off-diagonal entries, largest first: `(truth, predicted, count)`.
    pub fn confusions(&self) -> Vec<(WakeLabel, WakeLabel, usize)> {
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

    /// Text table with row and column headers and per-row recall.
    pub fn render_text(&self) -> String {
        let mut s = String::new();
        let _ = write!(s, "{:>10}", "true\\pred");
        for p in WakeLabel::ALL {
            let _ = write!(s, "{:>7}", p.name());
        }
        let _ = writeln!(s, "{:>9}", "recall");
        for t in WakeLabel::ALL {
            let _ = write!(s, "{:>10}", t.name());
            for p in WakeLabel::ALL {
                let _ = write!(s, "{:>7}", self.get(t, p));
            }
            let _ = writeln!(s, "{:>8.1}%", 100.0 * self.recall(t));
        }
        s
    }
}

fn ratio(num: usize, den: usize) -> f64 {
    if den == 0 {
        0.0
    } else {
        num as f64 / den as f64
    }
}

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

    /// Text table: one row per `k`, one column per size, `acc% [lo, hi]`.
    pub fn render_text(&self) -> String {
        let mut s = String::new();
        let _ = write!(s, "{:>6}", "k\\size");
        for size in &self.sizes {
            let _ = write!(s, "{:>21}", size);
        }
        s.push('\n');
        for (i, k) in self.ks.iter().enumerate() {
            let _ = write!(s, "{:>6}", k);
            for j in 0..self.sizes.len() {
                let c = &self.cells[i * self.sizes.len() + j];
                let text = format!(
                    "{:5.1} [{:4.1},{:5.1}]",
                    100.0 * c.accuracy,
                    100.0 * c.ci95.lo,
                    100.0 * c.ci95.hi
                );
                let _ = write!(s, "{:>21}", text);
            }
            s.push('\n');
        }
        s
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

impl Default for Interval {
    fn default() -> Self {
        Interval { lo: 0.0, hi: 1.0 }
    }
}
