//! The node's window assembly for a lateral line: [`ArrayBatch`]es in, the windows that are due
//! out, with the single-sensor [`crate::assembler`]'s rules (aligned or `--hop` windows, gaps,
//! restarts, mixed wakes). Pure bookkeeping, no iceoryx2.
//!
//! Non-finite samples are not a window flag here: the array classifier names the channel that
//! holds them (`stuck`) and leaves it out, which is what a lateral line is for.

use std::collections::VecDeque;

use classifier_core::config::{ARRAY_MAX_CHANNELS, WINDOW_LEN};
use pipeline::{ArrayBatch, status};

/// Per-batch facts needed later for a window's wake, truth and timestamps.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ArrayMeta {
    pub(crate) first_seq: u64,
    pub(crate) end_seq: u64,
    pub(crate) wake_id: u64,
    pub(crate) truth: u8,
    pub(crate) truth_side: u8,
    pub(crate) truth_h: f32,
    pub(crate) truth_yaw: f32,
    pub(crate) truth_strength: f32,
    pub(crate) sent_ns: u64,
    pub(crate) received_ns: u64,
}

/// A window that is due.
pub(crate) struct ArrayDue<'a> {
    pub(crate) first_seq: u64,
    pub(crate) last_seq: u64,
    /// Index of the window in its stream.
    pub(crate) index: u64,
    pub(crate) status: u32,
    /// The frames, when the window is whole.
    pub(crate) frames: Option<Frames<'a>>,
    pub(crate) last: ArrayMeta,
    /// Frames lost so far (all streams).
    pub(crate) lost_samples: u64,
}

/// The last `WINDOW_LEN` frames of the stream, in a ring.
pub(crate) struct Frames<'a> {
    ring: &'a [f32],
    channels: usize,
    first_seq: u64,
}

impl Frames<'_> {
    /// Copies stream channel `order[c]` into `windows[c]`, oldest frame first.
    pub(crate) fn copy_into(&self, order: &[usize], windows: &mut [[f32; WINDOW_LEN]]) {
        let n = WINDOW_LEN as u64;
        let start = (self.first_seq % n) as usize;
        for (window, &from) in windows.iter_mut().zip(order) {
            for (i, x) in window.iter_mut().enumerate() {
                let slot = (start + i) % WINDOW_LEN;
                *x = self.ring[slot * self.channels + from];
            }
        }
    }
}

/// Turns the array batch stream into due windows.
pub(crate) struct ArrayAssembler {
    hop: u64,
    stream_id: Option<u64>,
    channels: usize,
    /// Frame `s` of the stream at slot `s % WINDOW_LEN`.
    ring: Vec<f32>,
    /// Sequence number the next frame should have.
    next_seq: Option<u64>,
    joined_at: u64,
    /// Latest frame that followed a gap.
    last_gap_at: Option<u64>,
    restarted: bool,
    lost: u64,
    restarts: u64,
    cut_by_restart: u64,
    metas: VecDeque<ArrayMeta>,
}

impl ArrayAssembler {
    pub(crate) fn new(hop: Option<u64>) -> Self {
        Self {
            hop: hop.unwrap_or(WINDOW_LEN as u64).max(1),
            stream_id: None,
            channels: 0,
            ring: Vec::new(),
            next_seq: None,
            joined_at: 0,
            last_gap_at: None,
            restarted: false,
            lost: 0,
            restarts: 0,
            cut_by_restart: 0,
            metas: VecDeque::new(),
        }
    }

    /// Frames known to be lost (all streams).
    pub(crate) fn lost(&self) -> u64 {
        self.lost
    }

    /// Publisher restarts seen.
    pub(crate) fn restarts(&self) -> u64 {
        self.restarts
    }

    /// Windows in progress when the stream restarted.
    pub(crate) fn cut_by_restart(&self) -> u64 {
        self.cut_by_restart
    }

    /// Feeds one batch; calls `on_window` for every window that became due inside it.
    pub(crate) fn push(
        &mut self,
        batch: &ArrayBatch,
        received_ns: u64,
        mut on_window: impl FnMut(ArrayDue),
    ) {
        let c = batch.channel_count();
        let frames = batch.frames();
        if c == 0 || frames.is_empty() {
            return;
        }
        let goes_back = self.next_seq.is_some_and(|next| batch.first_seq < next);
        if self.stream_id != Some(batch.stream_id) || c != self.channels || goes_back {
            self.start_stream(batch.stream_id, batch.first_seq, c);
        }
        if let Some(next) = self.next_seq
            && batch.first_seq > next
        {
            self.lost = self.lost.saturating_add(batch.first_seq - next);
            self.last_gap_at = Some(batch.first_seq);
        }
        let meta = self.remember(batch, received_ns);
        for (i, frame) in frames.chunks_exact(c).enumerate() {
            let Some(seq) = batch.first_seq.checked_add(i as u64) else {
                break;
            };
            let slot = (seq % WINDOW_LEN as u64) as usize;
            self.ring[slot * c..(slot + 1) * c].copy_from_slice(frame);
            self.next_seq = seq.checked_add(1);
            if let Some(window) = self.due_window(seq, meta) {
                on_window(window);
            }
        }
    }

    fn remember(&mut self, batch: &ArrayBatch, received_ns: u64) -> ArrayMeta {
        let meta = ArrayMeta {
            first_seq: batch.first_seq,
            end_seq: batch.first_seq.saturating_add(batch.frame_count() as u64),
            wake_id: batch.wake_id,
            truth: batch.truth,
            truth_side: batch.truth_side,
            truth_h: batch.truth_h,
            truth_yaw: batch.truth_yaw,
            truth_strength: batch.truth_strength,
            sent_ns: batch.sent_ns,
            received_ns,
        };
        self.metas.push_back(meta);
        while self
            .metas
            .front()
            .is_some_and(|m| m.end_seq.saturating_add(WINDOW_LEN as u64) < meta.end_seq)
        {
            self.metas.pop_front();
        }
        meta
    }

    fn due_window(&mut self, seq: u64, meta: ArrayMeta) -> Option<ArrayDue<'_>> {
        let end = seq.checked_add(1)?;
        if !end.is_multiple_of(self.hop) {
            return None;
        }
        let first_seq = end.checked_sub(WINDOW_LEN as u64)?;
        if first_seq < self.joined_at {
            return None;
        }
        let mut flags = 0;
        if self.last_gap_at.is_some_and(|g| g > first_seq) {
            flags |= status::GAP;
        }
        if std::mem::take(&mut self.restarted) {
            flags |= status::STREAM_RESTARTED;
        }
        let first_wake = self
            .metas
            .iter()
            .find(|m| m.first_seq <= first_seq && first_seq < m.end_seq)
            .map_or(meta.wake_id, |m| m.wake_id);
        if first_wake != meta.wake_id {
            flags |= status::MIXED_WAKES;
        }
        let frames = (flags & status::NO_LABEL_MASK == 0).then_some(Frames {
            ring: &self.ring,
            channels: self.channels,
            first_seq,
        });
        Some(ArrayDue {
            first_seq,
            last_seq: seq,
            index: end / self.hop - 1,
            status: flags,
            frames,
            last: meta,
            lost_samples: self.lost,
        })
    }

    fn start_stream(&mut self, stream_id: u64, first_seq: u64, channels: usize) {
        let restarted = self.stream_id.is_some();
        if restarted {
            self.restarts = self.restarts.saturating_add(1);
            if let Some(next) = self.next_seq {
                let cut = crate::assembler::windows_in_progress(
                    next.saturating_sub(1),
                    self.joined_at,
                    self.hop,
                );
                self.cut_by_restart = self.cut_by_restart.saturating_add(cut);
            }
        }
        self.stream_id = Some(stream_id);
        self.channels = channels.min(ARRAY_MAX_CHANNELS);
        self.ring = vec![0.0; WINDOW_LEN * self.channels];
        self.next_seq = None;
        self.joined_at = first_seq;
        self.last_gap_at = None;
        self.restarted = restarted;
        self.metas.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pipeline::ARRAY_BATCH_FRAMES;

    const N: u64 = WINDOW_LEN as u64;
    const C: usize = 3;

    /// Frame `s` of channel `c` is `s * 10 + c`: every value says where it came from.
    fn batch(stream_id: u64, first_seq: u64) -> ArrayBatch {
        let mut b = ArrayBatch::empty();
        b.stream_id = stream_id;
        b.first_seq = first_seq;
        b.wake_id = first_seq / N;
        b.channels = C as u32;
        b.count = ARRAY_BATCH_FRAMES as u32;
        for i in 0..ARRAY_BATCH_FRAMES {
            for c in 0..C {
                b.samples[i * C + c] = ((first_seq + i as u64) * 10 + c as u64) as f32;
            }
        }
        b
    }

    /// (first, last, status, whole) of the windows due while feeding `[from, to)`, skipping
    /// the batches `skip` says.
    fn feed(
        a: &mut ArrayAssembler,
        stream: u64,
        from: u64,
        to: u64,
        skip: impl Fn(u64) -> bool,
    ) -> Vec<(u64, u64, u32, bool)> {
        let mut out = Vec::new();
        let mut seq = from;
        while seq < to {
            if !skip(seq) {
                a.push(&batch(stream, seq), 0, |w| {
                    out.push((w.first_seq, w.last_seq, w.status, w.frames.is_some()))
                });
            }
            seq += ARRAY_BATCH_FRAMES as u64;
        }
        out
    }

    #[test]
    fn aligned_windows_come_whole_with_every_channel_in_the_asked_order() {
        let mut a = ArrayAssembler::new(None);
        let mut copied = vec![[0.0f32; WINDOW_LEN]; 2];
        let mut seq = 0;
        let mut due = Vec::new();
        while seq < 2 * N {
            a.push(&batch(1, seq), 0, |w| {
                due.push((w.first_seq, w.status));
                if w.first_seq == N {
                    w.frames.unwrap().copy_into(&[2, 0], &mut copied);
                }
            });
            seq += ARRAY_BATCH_FRAMES as u64;
        }
        assert_eq!(due, [(0, 0), (N, 0)]);
        // Channel 2 then channel 0 of frames N..2N.
        assert_eq!(copied[0][0], (N * 10 + 2) as f32);
        assert_eq!(copied[0][WINDOW_LEN - 1], ((2 * N - 1) * 10 + 2) as f32);
        assert_eq!(copied[1][5], ((N + 5) * 10) as f32);
    }

    #[test]
    fn lost_frames_flag_the_windows_they_touch_and_are_counted() {
        let mut a = ArrayAssembler::new(None);
        let due = feed(&mut a, 1, 0, 3 * N, |s| s == N + 640);
        assert_eq!(
            due,
            [
                (0, N - 1, 0, true),
                (N, 2 * N - 1, status::GAP, false),
                (2 * N, 3 * N - 1, 0, true)
            ]
        );
        assert_eq!(a.lost(), ARRAY_BATCH_FRAMES as u64);
    }

    #[test]
    fn a_restart_starts_a_fresh_alignment_and_counts_the_cut_window() {
        let mut a = ArrayAssembler::new(None);
        feed(&mut a, 1, 0, N + 128, |_| false);
        let due = feed(&mut a, 2, 0, N, |_| false);
        assert_eq!(due, [(0, N - 1, status::STREAM_RESTARTED, true)]);
        assert_eq!((a.restarts(), a.cut_by_restart(), a.lost()), (1, 1, 0));
    }

    #[test]
    fn a_late_join_skips_the_window_it_did_not_see_begin() {
        let mut a = ArrayAssembler::new(Some(1024));
        let due = feed(&mut a, 1, 512, 2 * N, |_| false);
        // Sliding windows ending at 5120..=8192 that began at or after frame 512.
        let firsts: Vec<u64> = due.iter().map(|d| d.0).collect();
        assert_eq!(firsts, [1024, 2048, 3072, 4096]);
        // Those straddle wakes 0 and 1, except the aligned one.
        assert!(due[..3].iter().all(|d| d.2 == status::MIXED_WAKES));
        assert_eq!(due[3].2, 0);
    }
}
