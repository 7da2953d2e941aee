//! The one message type of each channel: [`SampleBatch`] on the sample stream,
//! [`ClassificationResult`] on the results, [`TrackState`] on the track.
//!
//! Sequence numbers count samples, not batches, from 0 at each publisher start; `stream_id`
//! changes when a publisher restarts, which lets a receiver tell "publisher came back" from
//! "samples were lost".
//!
//! Window alignment: the random stream sends every wake for a whole number of windows
//! ([`WINDOW_LEN`] samples each, a multiple of [`BATCH_CAPACITY`]), so a window
//! `[j N, (j + 1) N)` aligned to sequence numbers contains exactly one wake and batches never
//! straddle a wake change. A scenario's segments (docs/scenarios.md) are whole batches but any
//! number of them, so its aligned windows may span two segments too (flagged
//! [`status::MIXED_WAKES`]). With `--hop H` the node also classifies the sliding windows ending at
//! every sequence number `s` with `(s + 1) % H == 0`; those may straddle two wakes and are flagged
//! [`status::MIXED_WAKES`].

use classifier_core::WakeLabel;
use classifier_core::config::{FIT_BINS, MAX_FEATURES, WINDOW_LEN};
use iceoryx2::prelude::*;

/// Samples in one [`SampleBatch`].
pub const BATCH_CAPACITY: usize = 64;
const _: () = assert!(
    WINDOW_LEN.is_multiple_of(BATCH_CAPACITY),
    "a batch must never straddle windows"
);

/// Single-sided spectrum bins carried in a result: the fit band `k = 1..=FIT_BINS`.
pub const SPECTRUM_BINS: usize = FIT_BINS;

/// `truth` / `label` byte meaning "no label" (unknown wake, invalid window).
pub const NO_LABEL: u8 = u8::MAX;

/// One batch of consecutive sensor samples `U'`.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("lateral_line::SampleBatch")]
pub struct SampleBatch {
    /// Sequence number of `samples[0]` (samples since the publisher started).
    pub first_seq: u64,
    /// Random per publisher run; changes when a publisher restarts.
    pub stream_id: u64,
    /// Monotonic ns when the batch was handed to iceoryx2.
    pub sent_ns: u64,
    /// Index of the wake these samples belong to (0, 1, 2, ... per publisher run).
    pub wake_id: u64,
    /// Simulation time of `samples[0]`, convective units.
    pub t0: f64,
    /// Sampling interval, convective units.
    pub dt: f32,
    /// Valid samples in `samples` (1..=`BATCH_CAPACITY`).
    pub count: u32,
    /// True regime of the wake ([`WakeLabel`] byte, or [`NO_LABEL`]), for evaluation.
    pub truth: u8,
    /// Reserved, zero.
    pub reserved: [u8; 7],
    /// `U'` samples; only the first `count` are meaningful.
    pub samples: [f32; BATCH_CAPACITY],
}

impl SampleBatch {
    /// An empty batch (count 0).
    pub const fn empty() -> Self {
        Self {
            first_seq: 0,
            stream_id: 0,
            sent_ns: 0,
            wake_id: 0,
            t0: 0.0,
            dt: 0.0,
            count: 0,
            truth: NO_LABEL,
            reserved: [0; 7],
            samples: [0.0; BATCH_CAPACITY],
        }
    }

    /// The valid samples.
    pub fn valid(&self) -> &[f32] {
        &self.samples[..(self.count as usize).min(BATCH_CAPACITY)]
    }
}

/// Bits of [`ClassificationResult::status`]. Zero means a clean, labelled window.
pub mod status {
    /// The window held NaN or infinite samples: not classified.
    pub const NON_FINITE: u32 = 1 << 0;
    /// Samples inside the window were lost (sequence gap): not classified.
    pub const GAP: u32 = 1 << 1;
    /// The window spans two wakes (only sliding `--hop` windows can).
    pub const MIXED_WAKES: u32 = 1 << 2;
    /// The classifier rejected the window (fit or feature failure): no label.
    pub const CLASSIFY_FAILED: u32 = 1 << 3;
    /// The window starts right after a publisher restart.
    pub const STREAM_RESTARTED: u32 = 1 << 4;
    /// The window is no wake the library knows (nearest entry beyond its rejection distance):
    /// answered `unknown`, no label.
    pub const UNKNOWN: u32 = 1 << 5;

    /// Flags that mean the window carries no label.
    pub const NO_LABEL_MASK: u32 = NON_FINITE | GAP | CLASSIFY_FAILED;

    /// Human-readable names of the set bits.
    pub fn names(status: u32) -> impl Iterator<Item = &'static str> {
        [
            (NON_FINITE, "non-finite"),
            (GAP, "gap"),
            (MIXED_WAKES, "mixed-wakes"),
            (CLASSIFY_FAILED, "classify-failed"),
            (STREAM_RESTARTED, "stream-restarted"),
            (UNKNOWN, "unknown"),
        ]
        .into_iter()
        .filter(move |(bit, _)| status & bit != 0)
        .map(|(_, name)| name)
    }
}

/// The classification of one window.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("lateral_line::ClassificationResult")]
pub struct ClassificationResult {
    /// Results published by this classifier run so far, from 0 (gap detection downstream).
    pub result_seq: u64,
    /// Random per classifier run.
    pub node_id: u64,
    /// `stream_id` of the samples.
    pub stream_id: u64,
    /// Sequence number of the window's first sample.
    pub window_first_seq: u64,
    /// Sequence number of the window's last sample.
    pub window_last_seq: u64,
    /// Wake of the window's last sample.
    pub wake_id: u64,
    /// Publisher's `sent_ns` of the batch holding the window's last sample.
    pub last_sample_sent_ns: u64,
    /// Monotonic ns when the classifier took that batch from its subscriber.
    pub received_ns: u64,
    /// Monotonic ns just before the result was published.
    pub result_sent_ns: u64,
    /// Samples the classifier has lost since it started (all streams).
    pub lost_samples: u64,
    /// Distance to the nearest library entry (NaN without a label).
    pub nearest_distance: f32,
    /// Sample interval of the window.
    pub dt: f32,
    /// Feature vector; the first `feature_count` are meaningful. Paper mode: `(mu, a, sigma)`.
    pub features: [f32; MAX_FEATURES],
    /// The Gaussian fitted to the spectrum, `(mu, a, sigma)` (zero when invalid), whatever the
    /// feature set (for display).
    pub fit: [f32; 3],
    /// Single-sided amplitude spectrum, bins `k = 1..=SPECTRUM_BINS` (zero when invalid).
    pub spectrum: [f32; SPECTRUM_BINS],
    /// `status::*` bits.
    pub status: u32,
    /// kNN votes per [`classifier_core::VoteClass`] (2S, E1, O1, O2).
    pub votes: [u8; 4],
    /// Number of meaningful entries in `features`.
    pub feature_count: u8,
    /// Predicted [`WakeLabel`] byte, or [`NO_LABEL`].
    pub label: u8,
    /// True label of the window's last sample ([`NO_LABEL`] if unknown).
    pub truth: u8,
    /// Monotonic ns when the classifier's wait ended for the batch holding the window's last
    /// sample (event wake-up or poll hit): `received_ns - woken_ns` is the time spent draining.
    pub woken_ns: u64,
    /// Monotonic ns when the window was complete and contiguous, ready to classify.
    pub window_ready_ns: u64,
    /// Monotonic ns when the classification returned.
    pub classified_ns: u64,
    /// One-way hop (publisher send to classifier wake-up) of the latest batch before this
    /// result that closed no window: the baseline hop over the same cores and wait strategy as
    /// the window's first hop (0: none yet).
    pub batch_hop_ns: u64,
    /// Reserved, zero.
    pub reserved: [u8; 5],
    /// Index of the window in its stream, `(window_last_seq + 1) / hop - 1`: consecutive
    /// windows of one stream have consecutive indices, so a jump means windows without a result.
    pub window_index: u64,
}

impl ClassificationResult {
    /// A result with no label and everything zero.
    pub const fn empty() -> Self {
        Self {
            result_seq: 0,
            node_id: 0,
            stream_id: 0,
            window_first_seq: 0,
            window_last_seq: 0,
            wake_id: 0,
            last_sample_sent_ns: 0,
            received_ns: 0,
            result_sent_ns: 0,
            lost_samples: 0,
            nearest_distance: f32::NAN,
            dt: 0.0,
            features: [0.0; MAX_FEATURES],
            fit: [0.0; 3],
            spectrum: [0.0; SPECTRUM_BINS],
            status: 0,
            votes: [0; 4],
            feature_count: 0,
            label: NO_LABEL,
            truth: NO_LABEL,
            woken_ns: 0,
            window_ready_ns: 0,
            classified_ns: 0,
            batch_hop_ns: 0,
            reserved: [0; 5],
            window_index: 0,
        }
    }

    /// Predicted label, if any.
    pub fn label(&self) -> Option<WakeLabel> {
        WakeLabel::from_u8(self.label)
    }

    /// True label, if known.
    pub fn truth(&self) -> Option<WakeLabel> {
        WakeLabel::from_u8(self.truth)
    }
}

/// Regimes a [`TrackState`] weighs: the five labels ([`WakeLabel`] bytes 0..=4) and unknown.
pub const TRACK_STATES: usize = 6;

/// Index of "unknown" (no wake the library knows) in [`TrackState::posterior`].
pub const TRACK_UNKNOWN: usize = 5;

/// The tracker's view after one window (`NS/track`, one per classified window, beside its
/// [`ClassificationResult`]): evidence fused over consecutive windows into a current regime,
/// and the change events.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("lateral_line::TrackState")]
pub struct TrackState {
    /// States published by this classifier run so far, from 0.
    pub track_seq: u64,
    /// `node_id` of the classifier (as in its results).
    pub node_id: u64,
    /// `stream_id` of the samples.
    pub stream_id: u64,
    /// Last sample of the window this state follows.
    pub window_last_seq: u64,
    /// `window_index` of that window.
    pub window_index: u64,
    /// Estimated sequence number at which the current regime began (the change time).
    pub since_seq: u64,
    /// Change events so far in this stream.
    pub changes: u64,
    /// Sequence number where the truth's wake began: where the truth last changed, or a new
    /// wake of the same label began ([`u64::MAX`]: not since the stream began).
    pub truth_since_seq: u64,
    /// Posterior probability of each regime ([`WakeLabel`] byte order, then unknown).
    pub posterior: [f32; TRACK_STATES],
    /// Posterior of the current regime.
    pub confidence: f32,
    /// Current regime: [`WakeLabel`] byte, or [`NO_LABEL`] for unknown.
    pub regime: u8,
    /// Regime before the latest change ([`WakeLabel`] byte or [`NO_LABEL`]).
    pub previous: u8,
    /// 1 when this window declared a change (to `regime`, estimated at `since_seq`).
    pub changed: u8,
    /// True label of the window's last sample ([`NO_LABEL`] if none).
    pub truth: u8,
}

impl TrackState {
    /// A state with everything zero and no regime.
    pub const fn empty() -> Self {
        Self {
            track_seq: 0,
            node_id: 0,
            stream_id: 0,
            window_last_seq: 0,
            window_index: 0,
            since_seq: 0,
            changes: 0,
            truth_since_seq: u64::MAX,
            posterior: [0.0; TRACK_STATES],
            confidence: 0.0,
            regime: NO_LABEL,
            previous: NO_LABEL,
            changed: 0,
            truth: NO_LABEL,
        }
    }
}

impl Default for TrackState {
    fn default() -> Self {
        Self::empty()
    }
}

impl Default for SampleBatch {
    fn default() -> Self {
        Self::empty()
    }
}

impl Default for ClassificationResult {
    fn default() -> Self {
        Self::empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_names_list_set_bits() {
        let names: Vec<_> = status::names(status::GAP | status::MIXED_WAKES).collect();
        assert_eq!(names, ["gap", "mixed-wakes"]);
        assert_eq!(status::names(0).count(), 0);
    }
}
