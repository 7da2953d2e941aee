//! Everything `sim-publisher evaluate` reports, serialisable as one JSON document.

use serde::Serialize;

use super::config::EvaluationConfig;
use super::confusion::ConfusionMatrix;
use super::envelope::EnvelopeStudy;
use super::rejection::RejectionStudy;
use super::separatrix::{SeparatrixBin, TestOutcome};
use super::table::{AccuracyTable, Cell, SignRuleStats};

/// Wall times, seconds.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Timings {
    /// Simulation and feature extraction of library and tests.
    pub simulate: f64,
    /// Classification of all cells.
    pub classify: f64,
}

/// Everything `sim-publisher evaluate` reports.
#[derive(Clone, Debug, Serialize)]
pub struct Evaluation {
    /// What was evaluated.
    pub config: EvaluationConfig,
    /// Accuracy over k x size.
    pub table: AccuracyTable,
    /// Confusion matrix at the default setting.
    pub confusion: ConfusionMatrix,
    /// Test wakes whose features could not be extracted, per true label (counted as wrong).
    pub unclassified: [usize; 5],
    /// Test wakes answered `unknown` (nearest entry beyond the rejection distance), per true
    /// label (counted as wrong; not in the confusion matrix).
    pub rejected: [usize; 5],
    /// Accuracy of the four-class vote alone (vK and rvK pooled as 2S) at the default setting.
    pub vote_accuracy: SignRuleStats,
    /// The vK/rvK sign rule on all 2S test wakes, independent of the vote.
    pub sign_rule: SignRuleStats,
    /// 2P accuracy by distance from the separatrix level, at the default setting.
    pub separatrix: Vec<SeparatrixBin>,
    /// The misclassified test wakes at the default setting.
    pub misclassified: Vec<TestOutcome>,
    /// Field envelope: accuracy against distance, strength and SNR, and the SNR sweep.
    pub envelope: Option<EnvelopeStudy>,
    /// Rejection of non-wake inputs and of test wakes, with the ROC (when non-wakes were drawn).
    pub rejection: Option<RejectionStudy>,
    /// Wall times.
    pub timings: Timings,
}

/// The paper's reported range (figure 12): 68% to 98% over 50 test signals.
pub const PAPER_RANGE: (f64, f64) = (0.68, 0.98);

impl Evaluation {
    /// The default cell.
    pub fn default_cell(&self) -> Option<&Cell> {
        self.table
            .cell(self.config.default_k, self.config.default_size)
    }
}
