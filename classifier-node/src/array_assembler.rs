//! The node's window assembly for a lateral line: [`ArrayBatch`]es in, the windows that are due
//! out, with the single-sensor [`crate::assembler`]'s rules (aligned or `--hop` windows, gaps,
//! restarts, mixed wakes). Pure bookkeeping, no iceoryx2.
//!
//! Non-finite samples are not a window flag here: the array classifier names the channel that
//! holds them (`stuck`) and leaves it out, which is what a lateral line is for.
//!
//! The frames go, in the library's channel order, into classifier-core's [`ArrayWindow`] (what
//! the firmware holds: the channels decimated on ingest), restarted at a stream's first frame
//! and after every gap. A due window whose frames are exactly that window's blocks (always for
//! aligned windows and hops that are multiples of `ARRAY_DECIMATION`) is classified from it; any
//! other (an odd `--hop`) from the full-rate frames kept beside it, through the host form
//! `classify_array`, which feeds the same frames through an `ArrayWindow` of its own.

use std::collections::VecDeque;

use classifier_core::array::ArrayWindow;
use classifier_core::config::{ARRAY_DECIMATION, ARRAY_MAX_CHANNELS, WINDOW_LEN};
use pipeline::{ArrayBatch, status};

use crate::assembler::keep_one_window;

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
    /// The decimated window, when whole and holding exactly this window's blocks.
    pub(crate) decimated: Option<&'a ArrayWindow>,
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
    /// The decimated window, in the library's channel order.
    window: Box<ArrayWindow>,
    /// First frame fed to `window` since its last reset.
    window_origin: u64,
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
            window: Box::new(ArrayWindow::new()),
            window_origin: 0,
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
    /// `order[c]` is the stream channel of the library's channel `c` (every index below the
    /// batch's channel count: the caller matched the layout).
    pub(crate) fn push(
        &mut self,
        batch: &ArrayBatch,
        received_ns: u64,
        order: &[usize],
        mut on_window: impl FnMut(ArrayDue),
    ) {
        let c = batch.channel_count();
        let frames = batch.frames();
        if c == 0 || frames.is_empty() || order.iter().any(|&o| o >= c) {
            return;
        }
        let goes_back = self.next_seq.is_some_and(|next| batch.first_seq < next);
        if self.stream_id != Some(batch.stream_id) || c != self.channels || goes_back {
            self.start_stream(batch.stream_id, batch.first_seq, c);
        }
        if self.window.channels() != order.len() {
            self.restart_window(order.len(), batch.first_seq);
        }
        if let Some(next) = self.next_seq
            && batch.first_seq > next
        {
            self.lost = self.lost.saturating_add(batch.first_seq - next);
            self.last_gap_at = Some(batch.first_seq);
            self.restart_window(order.len(), batch.first_seq);
        }
        let meta = self.remember(batch, received_ns);
        let mut in_order = [0.0f32; ARRAY_MAX_CHANNELS];
        for (i, frame) in frames.chunks_exact(c).enumerate() {
            let Some(seq) = batch.first_seq.checked_add(i as u64) else {
                break;
            };
            let slot = (seq % WINDOW_LEN as u64) as usize;
            self.ring[slot * c..(slot + 1) * c].copy_from_slice(frame);
            for (dst, &from) in in_order.iter_mut().zip(order) {
                *dst = frame[from];
            }
            // Whole frames of the window's channel count: cannot fail.
            let _ = self.window.extend(&in_order[..order.len()]);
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
        keep_one_window(&mut self.metas, meta, |m| m.end_seq);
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
        let whole = flags & status::NO_LABEL_MASK == 0;
        let frames = whole.then_some(Frames {
            ring: &self.ring,
            channels: self.channels,
            first_seq,
        });
        let exact = self.window.is_full()
            && first_seq >= self.window_origin
            && (first_seq - self.window_origin).is_multiple_of(ARRAY_DECIMATION as u64);
        let decimated = (whole && exact).then_some(&*self.window);
        Some(ArrayDue {
            first_seq,
            last_seq: seq,
            index: end / self.hop - 1,
            status: flags,
            frames,
            decimated,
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
        self.window_origin = first_seq;
        let _ = self.window.reset(self.window.channels().max(1));
    }

    /// Empties the decimated window; its blocks start again at frame `first_seq`.
    fn restart_window(&mut self, channels: usize, first_seq: u64) {
        let _ = self.window.reset(channels);
        self.window_origin = first_seq;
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
                a.push(&batch(stream, seq), 0, &[0, 1, 2], |w| {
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
            a.push(&batch(1, seq), 0, &[0, 1, 2], |w| {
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

    #[test]
    fn the_decimated_window_is_used_only_when_it_holds_exactly_the_due_window() {
        for hop in [1024, 4100] {
            let mut a = ArrayAssembler::new(Some(hop));
            let mut seen = Vec::new();
            let mut seq = 0;
            while seq < 3 * N {
                a.push(&batch(1, seq), 0, &[2, 0, 1], |w| {
                    seen.push((w.first_seq, w.frames.is_some(), w.decimated.is_some()))
                });
                seq += ARRAY_BATCH_FRAMES as u64;
            }
            // Exact when the window starts on a block boundary of the frames fed since frame 0.
            assert!(
                seen.iter()
                    .all(|&(first, f, d)| f && d == first.is_multiple_of(8)),
                "{hop}: {seen:?}"
            );
            assert_eq!(seen.iter().any(|s| !s.2), hop == 4100, "{seen:?}");
        }
    }

    #[test]
    fn the_decimated_window_classifies_as_the_full_rate_frames_in_library_order() {
        use classifier_core::array::{
            ArrayScratch, HostArrayScratch, classify_array, classify_array_window,
        };
        let table = classifier_core::array::default::lateral_line().unwrap();
        let lib = table.header().channels.len();
        // The stream sends the library's channels in reverse order.
        let order: Vec<usize> = (0..lib).rev().collect();
        let frame_of = |s: u64, stream_c: usize| {
            let t = s as f32 * 0.01;
            let c = stream_c as f32;
            0.05 * (2.0 * std::f32::consts::PI * 0.9 * t + 0.3 * c).sin()
                + 0.01 * (2.0 * std::f32::consts::PI * 1.8 * t).cos() * (1.0 + c)
        };
        let mut a = ArrayAssembler::new(Some(2048));
        let (mut s1, mut s2) = (Box::new(ArrayScratch::new()), HostArrayScratch::new());
        let mut copied = vec![[0.0f32; WINDOW_LEN]; lib];
        let mut compared = 0;
        let mut seq = 0;
        while seq < 3 * N {
            let mut b = ArrayBatch::empty();
            b.stream_id = 1;
            b.first_seq = seq;
            b.channels = lib as u32;
            b.count = ARRAY_BATCH_FRAMES as u32;
            for i in 0..ARRAY_BATCH_FRAMES {
                for c in 0..lib {
                    b.samples[i * lib + c] = frame_of(seq + i as u64, c);
                }
            }
            a.push(&b, 0, &order, |w| {
                let decimated = classify_array_window(&table, w.decimated.unwrap(), &mut s1);
                w.frames.unwrap().copy_into(&order, &mut copied);
                let full_rate = classify_array(&table, &copied, &mut s2);
                assert_eq!(decimated, full_rate, "window {}", w.first_seq);
                compared += 1;
            });
            seq += ARRAY_BATCH_FRAMES as u64;
        }
        assert_eq!(compared, 5);
    }
}
