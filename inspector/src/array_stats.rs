//! What the views know about a lateral line: the channel lists announced (`NS/layout`), the
//! estimate of each array window (`NS/wake`, matched to its result by node and result
//! sequence) and, for the terminal UI, the latest frames of every channel (`NS/array`).

use std::collections::{HashMap, VecDeque};

use classifier_core::config::{ARRAY_MAX_CHANNELS, WINDOW_LEN};
use pipeline::{ArrayBatch, ArrayEstimate, ArrayLayout, ClassificationResult};

/// Estimates kept until their result arrives (they are published just before it).
const PENDING_ESTIMATES: usize = 64;
/// Layouts kept (one per stream seen).
const LAYOUTS: usize = 64;

/// The array side of [`crate::stats::Stats`].
#[derive(Debug, Default)]
pub struct ArrayStats {
    /// Channel names by stream id.
    layouts: HashMap<u64, Vec<String>>,
    pending: VecDeque<ArrayEstimate>,
    /// The estimate of the latest result, if it was an array window.
    pub last: Option<ArrayEstimate>,
    /// Array windows with an estimate.
    pub windows: u64,
    /// Latest frames (oldest first) of the stream `frames_stream`, for display.
    pub frames: VecDeque<[f32; ARRAY_MAX_CHANNELS]>,
    /// Stream of `frames` and its channel count.
    pub frames_stream: Option<(u64, usize)>,
}

impl ArrayStats {
    /// Remembers an announced layout.
    pub fn record_layout(&mut self, layout: &ArrayLayout) {
        if !layout.is_consistent() {
            return;
        }
        if self.layouts.len() >= LAYOUTS {
            self.layouts.clear();
        }
        self.layouts.insert(layout.stream_id, layout.names());
    }

    /// Keeps an estimate until its result comes.
    pub fn record_estimate(&mut self, estimate: &ArrayEstimate) {
        if self.pending.len() >= PENDING_ESTIMATES {
            self.pending.pop_front();
        }
        self.pending.push_back(*estimate);
    }

    /// Finds the estimate of `result` (dropping older ones); sets [`Self::last`].
    pub fn match_result(&mut self, result: &ClassificationResult) {
        self.last = None;
        while let Some(e) = self.pending.front() {
            let same_node = e.node_id == result.node_id;
            if same_node && e.result_seq == result.result_seq {
                self.last = self.pending.pop_front();
                self.windows += 1;
                return;
            }
            if same_node && e.result_seq > result.result_seq {
                return;
            }
            self.pending.pop_front();
        }
    }

    /// The channel names of `stream_id`, if announced.
    pub fn names(&self, stream_id: u64) -> Option<&[String]> {
        self.layouts.get(&stream_id).map(Vec::as_slice)
    }

    /// Keeps the latest window of frames for display.
    pub fn record_batch(&mut self, batch: &ArrayBatch) {
        let c = batch.channel_count();
        if self.frames_stream != Some((batch.stream_id, c)) {
            self.frames.clear();
            self.frames_stream = Some((batch.stream_id, c));
        }
        for frame in batch.frames().chunks_exact(c.max(1)) {
            if self.frames.len() == WINDOW_LEN {
                self.frames.pop_front();
            }
            let mut f = [0.0; ARRAY_MAX_CHANNELS];
            f[..c].copy_from_slice(frame);
            self.frames.push_back(f);
        }
    }

    /// `name:fault` of every faulty channel of `estimate` (index when the layout is unknown).
    pub fn fault_names(&self, estimate: &ArrayEstimate) -> Vec<String> {
        let names = self.names(estimate.stream_id);
        estimate
            .faults
            .iter()
            .take(estimate.channels as usize)
            .enumerate()
            .filter_map(|(c, &f)| {
                let fault = pipeline::array::fault_name(f)?;
                let name = names
                    .and_then(|n| n.get(c).cloned())
                    .unwrap_or_else(|| c.to_string());
                Some(format!("{name}:{fault}"))
            })
            .collect()
    }

    /// The lead channel's name (index when the layout is unknown).
    pub fn lead_name(&self, estimate: &ArrayEstimate) -> Option<String> {
        let lead = usize::from(estimate.lead);
        (lead < usize::from(estimate.channels)).then(|| {
            self.names(estimate.stream_id)
                .and_then(|n| n.get(lead).cloned())
                .unwrap_or_else(|| lead.to_string())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn estimate(node: u64, seq: u64) -> ArrayEstimate {
        let mut e = ArrayEstimate::empty();
        e.node_id = node;
        e.result_seq = seq;
        e
    }

    #[test]
    fn a_result_gets_its_own_estimate_or_none() {
        let mut a = ArrayStats::default();
        for seq in [3, 4, 6] {
            a.record_estimate(&estimate(1, seq));
        }
        let mut r = ClassificationResult::empty();
        r.node_id = 1;
        r.result_seq = 4;
        a.match_result(&r);
        assert_eq!(a.last.map(|e| e.result_seq), Some(4));
        // A single-sensor result in between has none, and keeps the later estimate.
        r.result_seq = 5;
        a.match_result(&r);
        assert!(a.last.is_none());
        r.result_seq = 6;
        a.match_result(&r);
        assert_eq!(a.last.map(|e| e.result_seq), Some(6));
        // Another classifier's result never takes this one's estimate.
        a.record_estimate(&estimate(1, 7));
        r.node_id = 2;
        r.result_seq = 7;
        a.match_result(&r);
        assert!(a.last.is_none());
        assert_eq!(a.windows, 2);
    }
}
