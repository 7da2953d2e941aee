//! The statistics every view shows (counts, accuracy, confusion, gaps, latencies, the live
//! trace), kept apart from the receiving ([`crate::monitor`]) and from the front ends that draw
//! them ([`crate::tui`], [`crate::output`]).

use std::collections::VecDeque;

use classifier_core::WakeLabel;
use classifier_core::confusion::ConfusionMatrix;
use pipeline::{ClassificationResult, GapCounter, SampleBatch, WindowCounter, status};

/// Samples of U' kept for the live trace (about two windows).
pub const TRACE_LEN: usize = 8192;
/// Latencies kept for the running percentiles of the live views.
const RECENT_LATENCIES: usize = 2000;

/// Everything the views show.
#[derive(Debug)]
pub struct Stats {
    /// Results received.
    pub results: u64,
    /// Results without a label (NaN, gap, classifier failure).
    pub invalid: u64,
    /// Labelled results with a known truth from a single wake: the ones accuracy counts.
    pub scored: u64,
    /// Of `scored`, how many were right.
    pub correct: u64,
    /// Truth against label over the scored results.
    pub confusion: ConfusionMatrix,
    /// Lost results (result sequence gaps) and classifier restarts.
    pub result_gaps: GapCounter,
    /// Windows that never produced a result (window index jumps within one stream).
    pub window_gaps: WindowCounter,
    /// Samples the classifier reported lost (latest value from the current classifier).
    pub classifier_lost: u64,
    /// Gaps in the samples this process receives for display.
    pub sample_gaps: GapCounter,
    /// Publisher's send of a window's last sample to this process's receipt of its result, ns.
    pub latencies_ns: Vec<u64>,
    /// Classifier's time from receiving a window's last batch to publishing its result, ns
    /// (benchmark only).
    pub compute_ns: Vec<u64>,
    /// Raw one-way latency of sample batches (publisher send to receipt here), ns.
    pub baseline_ns: Vec<u64>,
    /// Keep every latency (benchmark) instead of only the recent ones.
    pub keep_all_latencies: bool,
    /// The latest result.
    pub last: Option<ClassificationResult>,
    /// Latest U' samples (display).
    pub trace: VecDeque<f32>,
    /// Sample batches received (display/baseline subscriber).
    pub batches: u64,
    /// Layouts, estimates and frames of a lateral line.
    pub array: crate::array_stats::ArrayStats,
}

impl Stats {
    pub(crate) fn new(keep_all_latencies: bool) -> Self {
        Self {
            results: 0,
            invalid: 0,
            scored: 0,
            correct: 0,
            confusion: ConfusionMatrix::new(),
            result_gaps: GapCounter::default(),
            window_gaps: WindowCounter::default(),
            classifier_lost: 0,
            sample_gaps: GapCounter::default(),
            latencies_ns: Vec::new(),
            baseline_ns: Vec::new(),
            compute_ns: Vec::new(),
            keep_all_latencies,
            last: None,
            trace: VecDeque::with_capacity(TRACE_LEN),
            batches: 0,
            array: Default::default(),
        }
    }

    /// Accounts one result received at `now_ns`; returns its latency in ns.
    pub fn record_result(&mut self, result: &ClassificationResult, now_ns: u64) -> u64 {
        self.results += 1;
        self.result_gaps
            .observe(result.node_id, result.result_seq, 1);
        self.window_gaps
            .observe(result.stream_id, result.window_index);
        self.classifier_lost = result.lost_samples;
        self.array.match_result(result);
        let latency = now_ns.saturating_sub(result.last_sample_sent_ns);
        if !self.keep_all_latencies && self.latencies_ns.len() >= RECENT_LATENCIES {
            self.latencies_ns.remove(0);
        }
        self.latencies_ns.push(latency);
        if self.keep_all_latencies {
            self.compute_ns
                .push(result.result_sent_ns.saturating_sub(result.received_ns));
        }
        if result.status & status::NO_LABEL_MASK != 0 {
            self.invalid += 1;
        } else if let (Some(label), Some(truth)) = (result.label(), result.truth())
            && result.status & status::MIXED_WAKES == 0
        {
            self.scored += 1;
            self.correct += u64::from(label == truth);
            self.confusion.record(truth, label);
        }
        self.last = Some(*result);
        latency
    }

    pub(crate) fn record_batch(&mut self, batch: &SampleBatch, now_ns: u64) {
        self.batches += 1;
        self.sample_gaps
            .observe(batch.stream_id, batch.first_seq, u64::from(batch.count));
        if self.keep_all_latencies {
            self.baseline_ns.push(now_ns.saturating_sub(batch.sent_ns));
        }
        for &u in batch.valid() {
            if self.trace.len() == TRACE_LEN {
                self.trace.pop_front();
            }
            self.trace.push_back(u);
        }
    }

    /// Accounts one array batch (display, baseline, gaps seen here).
    pub(crate) fn record_array_batch(&mut self, batch: &pipeline::ArrayBatch, now_ns: u64) {
        self.batches += 1;
        self.sample_gaps
            .observe(batch.stream_id, batch.first_seq, batch.frame_count() as u64);
        if self.keep_all_latencies {
            self.baseline_ns.push(now_ns.saturating_sub(batch.sent_ns));
        }
        self.array.record_batch(batch);
    }

    /// Accuracy over the scored results, if any.
    pub fn accuracy(&self) -> Option<f64> {
        (self.scored > 0).then(|| self.correct as f64 / self.scored as f64)
    }
}

/// The label name or `-`.
pub fn label_name(byte: u8) -> &'static str {
    WakeLabel::from_u8(byte).map_or("-", WakeLabel::name)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn stats_for_tests() -> Stats {
        Stats::new(false)
    }

    #[test]
    fn accuracy_skips_invalid_and_mixed_windows() {
        let mut stats = Stats::new(false);
        let mut r = ClassificationResult::empty();
        r.truth = WakeLabel::E1.to_u8();
        r.label = WakeLabel::E1.to_u8();
        stats.record_result(&r, 0);
        r.result_seq = 1;
        r.label = WakeLabel::O1.to_u8();
        stats.record_result(&r, 0);
        r.result_seq = 2;
        r.status = status::MIXED_WAKES;
        stats.record_result(&r, 0);
        r.result_seq = 4;
        r.status = status::NON_FINITE;
        stats.record_result(&r, 0);
        assert_eq!(
            (stats.results, stats.scored, stats.correct, stats.invalid),
            (4, 2, 1, 1)
        );
        assert_eq!(stats.confusion.get(WakeLabel::E1, WakeLabel::O1), 1);
        assert_eq!(stats.result_gaps.lost, 1);
        // All four results claim window 0 of stream 0: no window is missing.
        assert_eq!(stats.window_gaps.lost, 0);
        assert_eq!(stats.accuracy(), Some(0.5));
    }
}
