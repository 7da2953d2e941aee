//! The per-window latency breakdown: one `CLOCK_MONOTONIC` timestamp per step of a window's
//! path, taken in the process where the step happens, and the stages between them.
//!
//! ```text
//! publisher send ─hop_to_classifier─▶ classifier wake-up ─window_assembly─▶ window complete
//!   ─classification─▶ classification done ─result_publish─▶ result published
//!   ─hop_to_inspector─▶ inspector wake-up ─inspector_receive─▶ result taken
//! ```
//!
//! Consecutive stages share their end points, so for every window the stages add up exactly to
//! its end-to-end latency (publisher send to result taken).

use pipeline::ClassificationResult;

use crate::monitor::Receipt;

/// Stage names, in path order (documented in docs/pipeline.md).
pub const STAGES: [&str; 6] = [
    "hop_to_classifier",
    "window_assembly",
    "classification",
    "result_publish",
    "hop_to_inspector",
    "inspector_receive",
];

/// Index of the classification stage in [`STAGES`].
pub const CLASSIFICATION: usize = 2;

/// The stages of one window, ns, in [`STAGES`] order; `None` if a timestamp is missing or the
/// timestamps are out of order (which would mean clocks that do not compare).
pub fn breakdown(result: &ClassificationResult, receipt: &Receipt) -> Option<[u64; 6]> {
    let points = [
        result.last_sample_sent_ns,
        result.woken_ns,
        result.window_ready_ns,
        result.classified_ns,
        result.result_sent_ns,
        receipt.woken_ns,
        receipt.received_ns,
    ];
    if points.contains(&0) {
        return None;
    }
    let mut stages = [0u64; 6];
    for (stage, pair) in stages.iter_mut().zip(points.windows(2)) {
        *stage = pair[1].checked_sub(pair[0])?;
    }
    Some(stages)
}

/// Every window's stages, kept for percentiles.
#[derive(Debug, Default)]
pub struct Breakdown {
    /// `per_stage[i]` holds stage `STAGES[i]` of every window.
    pub per_stage: [Vec<u64>; 6],
    /// End-to-end latency of the same windows.
    pub end_to_end: Vec<u64>,
    /// Windows whose stages did not add up to their end-to-end latency (must stay 0).
    pub mismatched: u64,
    /// Windows without a complete set of timestamps (not classified, e.g. invalid samples).
    pub incomplete: u64,
}

impl Breakdown {
    /// Adds one window.
    pub fn push(&mut self, result: &ClassificationResult, receipt: &Receipt) {
        let Some(stages) = breakdown(result, receipt) else {
            self.incomplete += 1;
            return;
        };
        if stages.iter().sum::<u64>() != receipt.latency_ns {
            self.mismatched += 1;
        }
        for (all, stage) in self.per_stage.iter_mut().zip(stages) {
            all.push(stage);
        }
        self.end_to_end.push(receipt.latency_ns);
    }
}

/// Mean of `values` in ns (0 when empty).
pub fn mean(values: &[u64]) -> f64 {
    if values.is_empty() {
        0.0
    } else {
        values.iter().map(|&v| v as f64).sum::<f64>() / values.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stamped(points: [u64; 7]) -> (ClassificationResult, Receipt) {
        let mut r = ClassificationResult::empty();
        r.last_sample_sent_ns = points[0];
        r.woken_ns = points[1];
        r.window_ready_ns = points[2];
        r.classified_ns = points[3];
        r.result_sent_ns = points[4];
        let receipt = Receipt {
            woken_ns: points[5],
            received_ns: points[6],
            latency_ns: points[6] - points[0],
        };
        (r, receipt)
    }

    #[test]
    fn stages_are_the_gaps_between_the_timestamps_and_add_up() {
        let (r, receipt) = stamped([1_000, 1_050, 1_060, 1_090, 1_095, 1_150, 1_152]);
        assert_eq!(breakdown(&r, &receipt), Some([50, 10, 30, 5, 55, 2]));
        let mut b = Breakdown::default();
        b.push(&r, &receipt);
        assert_eq!((b.mismatched, b.incomplete, b.end_to_end[0]), (0, 0, 152));
    }

    #[test]
    fn missing_or_backwards_timestamps_are_not_a_breakdown() {
        let (r, receipt) = stamped([1_000, 0, 1_060, 1_090, 1_095, 1_150, 1_152]);
        assert_eq!(breakdown(&r, &receipt), None);
        let (r, receipt) = stamped([1_000, 1_070, 1_060, 1_090, 1_095, 1_150, 1_152]);
        assert_eq!(breakdown(&r, &receipt), None);
        let mut b = Breakdown::default();
        b.push(&r, &receipt);
        assert_eq!((b.incomplete, b.end_to_end.len()), (1, 0));
    }
}
