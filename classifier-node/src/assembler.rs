//! The node's window assembly: the sample batch stream in, the windows that are due out, with
//! what is known about each (gaps, non-finite samples, restarts, mixed wakes). Pure bookkeeping,
//! no iceoryx2 (which windows are due: see [`crate::run`]).

use std::collections::VecDeque;

use classifier_core::config::WINDOW_LEN;
use classifier_core::window::{Window, WindowError};
use pipeline::{SampleBatch, status};

/// Per-batch facts needed later for a window's wake, truth and timestamps.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BatchMeta {
    pub(crate) first_seq: u64,
    pub(crate) end_seq: u64,
    pub(crate) wake_id: u64,
    pub(crate) truth: u8,
    pub(crate) sent_ns: u64,
    pub(crate) received_ns: u64,
}

/// Turns the batch stream into due windows. Pure bookkeeping (no iceoryx2): unit-tested below.
///
/// Gaps and non-finite samples are what classifier-core's [`Window`] reports while it takes the
/// samples; the assembler only remembers where they were, to flag the windows they touch.
/// Sequence numbers come from another process's shared memory, so all arithmetic on them is
/// checked or saturating.
pub(crate) struct Assembler {
    window: Box<Window<WINDOW_LEN>>,
    hop: u64,
    stream_id: Option<u64>,
    /// First sequence number seen in the current stream: windows starting earlier are skipped.
    joined_at: u64,
    /// Sequence number of the latest sample that followed a gap: windows starting before it
    /// miss samples. `None`: none in this stream.
    last_gap_at: Option<u64>,
    /// Sequence number of the latest non-finite sample in this stream.
    last_non_finite_at: Option<u64>,
    restarted: bool,
    /// Samples lost in earlier streams (the window's own count starts again with each stream).
    lost_before: u64,
    restarts: u64,
    /// Windows of earlier streams that were in progress when the stream restarted.
    cut_by_restart: u64,
    metas: VecDeque<BatchMeta>,
}

/// A window that is due, with what is known about it.
pub(crate) struct DueWindow<'a> {
    pub(crate) first_seq: u64,
    pub(crate) last_seq: u64,
    /// Index of the window in its stream (see [`pipeline::ClassificationResult::window_index`]).
    pub(crate) index: u64,
    pub(crate) status: u32,
    pub(crate) samples: Option<&'a [f32; WINDOW_LEN]>,
    pub(crate) last: BatchMeta,
    /// Samples lost so far (all streams).
    pub(crate) lost_samples: u64,
}

impl Assembler {
    pub(crate) fn new(hop: Option<u64>) -> Self {
        Self {
            window: Box::new(Window::new()),
            hop: hop.unwrap_or(WINDOW_LEN as u64).max(1),
            stream_id: None,
            joined_at: 0,
            last_gap_at: None,
            last_non_finite_at: None,
            restarted: false,
            lost_before: 0,
            restarts: 0,
            cut_by_restart: 0,
            metas: VecDeque::new(),
        }
    }

    /// Samples known to be lost (all streams).
    pub(crate) fn lost(&self) -> u64 {
        self.lost_before.saturating_add(self.window.stats().lost)
    }

    /// Publisher restarts seen (new stream id, or sequence numbers going back).
    pub(crate) fn restarts(&self) -> u64 {
        self.restarts
    }

    /// Windows of earlier streams that were in progress when the stream restarted.
    pub(crate) fn cut_by_restart(&self) -> u64 {
        self.cut_by_restart
    }

    /// The latest `WINDOW_LEN` samples, oldest first, if the window holds that many
    /// consecutive good ones.
    pub(crate) fn latest_window(&mut self) -> Option<&[f32; WINDOW_LEN]> {
        self.window.make_contiguous().ok()
    }

    /// Feeds one batch; calls `on_window` for every window that became due inside it.
    pub(crate) fn push(
        &mut self,
        batch: &SampleBatch,
        received_ns: u64,
        mut on_window: impl FnMut(DueWindow),
    ) {
        let samples = batch.valid();
        if samples.is_empty() {
            return;
        }
        if self.stream_id != Some(batch.stream_id) {
            self.start_stream(batch.stream_id, batch.first_seq);
        }
        let meta = self.remember(batch, received_ns);
        for (i, &u) in samples.iter().enumerate() {
            // A batch that claims to run past u64::MAX is cut there.
            let Some(seq) = batch.first_seq.checked_add(i as u64) else {
                break;
            };
            self.accept(seq, u, batch.stream_id);
            if let Some(window) = self.due_window(seq, meta) {
                on_window(window);
            }
        }
    }

    /// Keeps the batch's facts, and just enough history to cover one window.
    fn remember(&mut self, batch: &SampleBatch, received_ns: u64) -> BatchMeta {
        let meta = BatchMeta {
            first_seq: batch.first_seq,
            end_seq: batch.first_seq.saturating_add(batch.valid().len() as u64),
            wake_id: batch.wake_id,
            truth: batch.truth,
            sent_ns: batch.sent_ns,
            received_ns,
        };
        keep_one_window(&mut self.metas, meta, |m| m.end_seq);
        meta
    }

    /// Pushes one sample into the window; a sequence number going back is a publisher restart
    /// under the same stream id, which starts a fresh stream at that sample.
    fn accept(&mut self, seq: u64, u: f32, stream_id: u64) {
        if let Err(WindowError::Gap { expected, got }) = self.record(seq, u)
            && got < expected
        {
            self.start_stream(stream_id, seq);
            let _ = self.record(seq, u);
        }
    }

    /// Pushes one sample and remembers where the window saw a gap or a non-finite sample.
    fn record(&mut self, seq: u64, u: f32) -> Result<(), WindowError> {
        let non_finite_before = self.window.stats().non_finite;
        let pushed = self.window.push(seq, u);
        if let Err(WindowError::Gap { got, .. }) = pushed {
            self.last_gap_at = Some(got);
        }
        // A sample that is both after a gap and non-finite is reported as the gap; the count
        // still tells.
        if self.window.stats().non_finite != non_finite_before {
            self.last_non_finite_at = Some(seq);
        }
        pushed
    }

    /// The window ending at `seq`, if one is due there.
    fn due_window(&mut self, seq: u64, meta: BatchMeta) -> Option<DueWindow<'_>> {
        let end = seq.checked_add(1)?;
        if !end.is_multiple_of(self.hop) {
            return None;
        }
        let first_seq = end.checked_sub(WINDOW_LEN as u64)?;
        if first_seq < self.joined_at {
            return None;
        }
        let mut flags = self.flags(first_seq, meta.wake_id);
        let lost_samples = self.lost();
        let whole = flags & status::NO_LABEL_MASK == 0 && self.window.last_seq() == Some(seq);
        // In place, oldest first: no 16 KiB copy per window (classifier-core's firmware path).
        let samples = if whole {
            self.window.make_contiguous().ok()
        } else {
            None
        };
        if samples.is_none() && flags & status::NO_LABEL_MASK == 0 {
            // Not whole for a reason the flags missed: treat as lost samples.
            flags |= status::GAP;
        }
        Some(DueWindow {
            first_seq,
            last_seq: seq,
            index: end / self.hop - 1,
            status: flags,
            samples,
            last: meta,
            lost_samples,
        })
    }

    /// Status bits of the window starting at `first_seq` whose last sample is of wake `wake_id`.
    fn flags(&mut self, first_seq: u64, wake_id: u64) -> u32 {
        let mut flags = 0;
        if self.last_gap_at.is_some_and(|g| g > first_seq) {
            flags |= status::GAP;
        }
        if self.last_non_finite_at.is_some_and(|n| n >= first_seq) {
            flags |= status::NON_FINITE;
        }
        if std::mem::take(&mut self.restarted) {
            flags |= status::STREAM_RESTARTED;
        }
        let first_wake = self
            .metas
            .iter()
            .find(|m| m.first_seq <= first_seq && first_seq < m.end_seq)
            .map_or(wake_id, |m| m.wake_id);
        if first_wake != wake_id {
            flags |= status::MIXED_WAKES;
        }
        flags
    }

    fn start_stream(&mut self, stream_id: u64, first_seq: u64) {
        let restarted = self.stream_id.is_some();
        if restarted {
            self.restarts = self.restarts.saturating_add(1);
            let cut = self.window.last_seq().map_or(0, |last| {
                windows_in_progress(last, self.joined_at, self.hop)
            });
            self.cut_by_restart = self.cut_by_restart.saturating_add(cut);
        }
        self.lost_before = self.lost();
        self.stream_id = Some(stream_id);
        self.joined_at = first_seq;
        self.last_gap_at = None;
        self.last_non_finite_at = None;
        self.restarted = restarted;
        self.metas.clear();
        self.window.reset();
    }
}

/// Windows (ending at multiples of `hop`, starting at or after `joined_at`) that hold the sample
/// `last` but end after it: begun, never finished.
pub(crate) fn windows_in_progress(last: u64, joined_at: u64, hop: u64) -> u64 {
    let n = WINDOW_LEN as u64;
    // Window ends `e` with `last + 1 < e <= last + N` and `e >= joined_at + N`.
    let low = last.saturating_add(1).max(joined_at.saturating_add(n - 1));
    let high = last.saturating_add(n);
    (high / hop).saturating_sub(low / hop)
}

/// Appends a batch's facts and drops those of batches that ended more than one window before
/// it: what covers one window is all a window's bookkeeping needs.
pub(crate) fn keep_one_window<M: Copy>(metas: &mut VecDeque<M>, meta: M, end_seq: fn(&M) -> u64) {
    let end = end_seq(&meta);
    metas.push_back(meta);
    while metas
        .front()
        .is_some_and(|m| end_seq(m).saturating_add(WINDOW_LEN as u64) < end)
    {
        metas.pop_front();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pipeline::BATCH_CAPACITY;

    const N: u64 = WINDOW_LEN as u64;

    /// A batch of a smooth signal (the assembler only cares about sequence numbers and NaNs).
    fn batch(stream_id: u64, first_seq: u64, wake_id: u64) -> SampleBatch {
        let mut b = SampleBatch::empty();
        b.stream_id = stream_id;
        b.first_seq = first_seq;
        b.wake_id = wake_id;
        b.truth = 2;
        b.count = BATCH_CAPACITY as u32;
        for (i, u) in b.samples.iter_mut().enumerate() {
            *u = ((first_seq + i as u64) as f32 * 0.01).sin();
        }
        b
    }

    /// Feeds batches covering `[from, to)` (wake = seq / N) and returns (first, last, status,
    /// whole) of every due window.
    fn feed(a: &mut Assembler, stream: u64, from: u64, to: u64) -> Vec<(u64, u64, u32, bool)> {
        feed_with(a, stream, from, to, |_| {})
    }

    fn feed_with(
        a: &mut Assembler,
        stream: u64,
        from: u64,
        to: u64,
        mut edit: impl FnMut(&mut SampleBatch),
    ) -> Vec<(u64, u64, u32, bool)> {
        let mut out = Vec::new();
        let mut seq = from;
        while seq < to {
            let mut b = batch(stream, seq, seq / N);
            edit(&mut b);
            a.push(&b, 0, |w| {
                out.push((w.first_seq, w.last_seq, w.status, w.samples.is_some()))
            });
            seq += BATCH_CAPACITY as u64;
        }
        out
    }

    #[test]
    fn aligned_windows_are_one_per_wake() {
        let mut a = Assembler::new(None);
        let due = feed(&mut a, 1, 0, 3 * N);
        assert_eq!(
            due,
            [
                (0, N - 1, 0, true),
                (N, 2 * N - 1, 0, true),
                (2 * N, 3 * N - 1, 0, true)
            ]
        );
    }

    #[test]
    fn hop_windows_slide_and_flag_mixed_wakes() {
        let mut a = Assembler::new(Some(1024));
        let due = feed(&mut a, 1, 0, 2 * N);
        let ends: Vec<u64> = due.iter().map(|d| d.1 + 1).collect();
        assert_eq!(ends, [4096, 5120, 6144, 7168, 8192]);
        assert_eq!(due[0].2, 0);
        assert!(due[1..4].iter().all(|d| d.2 == status::MIXED_WAKES && d.3));
        assert_eq!(due[4].2, 0, "window 4096..8192 is one wake again");
    }

    #[test]
    fn a_late_join_skips_the_partial_window() {
        let mut a = Assembler::new(None);
        let due = feed(&mut a, 1, N / 2, 3 * N);
        assert_eq!(due, [(N, 2 * N - 1, 0, true), (2 * N, 3 * N - 1, 0, true)]);
    }

    #[test]
    fn a_gap_invalidates_only_the_windows_it_touches() {
        let mut a = Assembler::new(None);
        let mut due = feed(&mut a, 1, 0, N + 640);
        // Lose 128 samples in the second window, then carry on.
        due.extend(feed(&mut a, 1, N + 768, 3 * N));
        assert_eq!(due.len(), 3);
        assert_eq!(due[0], (0, N - 1, 0, true));
        assert_eq!(due[1], (N, 2 * N - 1, status::GAP, false));
        assert_eq!(due[2], (2 * N, 3 * N - 1, 0, true));
        assert_eq!(a.lost(), 128);
    }

    #[test]
    fn a_nan_invalidates_its_window_and_the_stream_recovers() {
        let mut a = Assembler::new(None);
        let due = feed_with(&mut a, 1, 0, 3 * N, |b| {
            if b.first_seq == N + 64 {
                b.samples[5] = f32::NAN;
            }
        });
        assert_eq!(due[0].2, 0);
        assert_eq!(due[1], (N, 2 * N - 1, status::NON_FINITE, false));
        assert_eq!(due[2], (2 * N, 3 * N - 1, 0, true));
    }

    #[test]
    fn a_restarted_publisher_realigns_at_its_sequence_zero() {
        let mut a = Assembler::new(None);
        let mut due = feed(&mut a, 1, 0, N + 10 * 64);
        due.extend(feed(&mut a, 2, 0, 2 * N));
        let firsts: Vec<(u64, u32)> = due.iter().map(|d| (d.0, d.2)).collect();
        assert_eq!(firsts, [(0, 0), (0, status::STREAM_RESTARTED), (N, 0)]);
        assert_eq!((a.lost(), a.restarts()), (0, 1));
        // The second window of stream 1 was begun (640 samples) and never finished.
        assert_eq!(a.cut_by_restart, 1);
    }

    #[test]
    fn sequence_numbers_going_back_under_one_stream_id_are_a_restart() {
        let mut a = Assembler::new(None);
        let mut due = feed(&mut a, 1, 0, N + 640);
        due.extend(feed(&mut a, 1, 0, N));
        assert_eq!(
            due,
            [
                (0, N - 1, 0, true),
                (0, N - 1, status::STREAM_RESTARTED, true)
            ]
        );
        assert_eq!((a.lost(), a.restarts()), (0, 1));
    }

    #[test]
    fn hostile_sequence_numbers_neither_overflow_nor_poison_the_next_stream() {
        // Batches near u64::MAX (as a corrupt or hostile publisher could send) must not overflow
        // `first_seq + i`, the batch end or the window bounds.
        let mut a = Assembler::new(Some(1));
        let mut due = Vec::new();
        for first in [u64::MAX - 100, u64::MAX - 36, u64::MAX] {
            let b = batch(1, first, 0);
            a.push(&b, 0, |w| due.push((w.first_seq, w.last_seq, w.status)));
        }
        // No window of that stream could be whole (fewer than N samples below u64::MAX).
        assert_eq!(due, []);
        // The second batch is cut at u64::MAX; the third one repeats it, which the window sees
        // as a forward jump (its expectation wrapped): the count saturates instead of wrapping.
        assert_eq!(a.lost(), u64::MAX);
        let fresh = feed(&mut a, 2, 0, N);
        assert_eq!(fresh, [(0, N - 1, status::STREAM_RESTARTED, true)]);
        assert_eq!((a.lost(), a.restarts()), (u64::MAX, 1));
    }

    #[test]
    fn windows_cut_by_a_restart_are_the_begun_unfinished_ones() {
        // Sliding windows every 1024 that hold sample N + 99: those ending at 5120..=8192.
        assert_eq!(windows_in_progress(N + 99, 0, 1024), 4);
        // A window that just finished is not cut; one not begun since the join is not either.
        assert_eq!(windows_in_progress(N - 1, 0, N), 0);
        assert_eq!(windows_in_progress(N + 99, N + 50, N), 0);
        assert_eq!(windows_in_progress(u64::MAX, 0, 1), 0);
    }

    #[test]
    fn window_indices_count_the_windows_of_a_stream() {
        let mut a = Assembler::new(Some(1024));
        let mut indices = Vec::new();
        let mut seq = 0;
        while seq < 2 * N {
            a.push(&batch(1, seq, 0), 0, |w| indices.push(w.index));
            seq += 64;
        }
        assert_eq!(indices, [3, 4, 5, 6, 7]);
    }

    #[test]
    fn the_window_handed_out_is_the_last_n_samples() {
        let mut a = Assembler::new(None);
        let mut seen = None;
        let mut seq = 0;
        while seq < 2 * N {
            let b = batch(1, seq, 0);
            a.push(&b, 0, |w| {
                if w.first_seq == N {
                    seen = w.samples.map(|s| (s[0], s[WINDOW_LEN - 1]));
                }
            });
            seq += 64;
        }
        let expect = |s: u64| (s as f32 * 0.01).sin();
        assert_eq!(seen, Some((expect(N), expect(2 * N - 1))));
    }
}
