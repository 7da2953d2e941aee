//! The node's window assembly for a lateral line: [`ArrayBatch`]es in, the windows that are due
//! out, with the single-sensor [`crate::assembler`]'s rules (aligned or `--hop` windows, gaps,
//! restarts, mixed wakes). Pure bookkeeping, no iceoryx2.
//!
//! Non-finite samples are not a window flag here: the array classifier names the channel that
//! holds them (`stuck`) and leaves it out, which is what a lateral line is for.
//!
//! The frames go, in the library's channel order, into classifier-core's [`ArrayWindow`] (what
//! the firmware holds: the channels decimated on ingest, no full-rate frame kept), restarted
//! after every gap and at a stream's first frame. Its blocks start on sequence numbers that
//! are multiples of `ARRAY_DECIMATION` and windows end every hop, a multiple of it too
//! ([`array_hop`]), so every whole due window is exactly the window's newest blocks.

use std::collections::VecDeque;

use classifier_core::array::ArrayWindow;
use classifier_core::config::{ARRAY_DECIMATION, ARRAY_MAX_CHANNELS, WINDOW_LEN};
use pipeline::{ArrayBatch, status};

use crate::assembler::keep_one_window;

/// The hop of array windows for `--hop H`: H rounded up to a multiple of `ARRAY_DECIMATION`
/// (a window then starts on a block boundary), the whole window without `--hop`.
pub(crate) fn array_hop(hop: Option<u64>) -> u64 {
    let block = ARRAY_DECIMATION as u64;
    hop.map_or(WINDOW_LEN as u64, |h| h.max(1).div_ceil(block) * block)
}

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
    /// The decimated window, when whole (it then holds exactly this window's blocks).
    pub(crate) decimated: Option<&'a ArrayWindow>,
    pub(crate) last: ArrayMeta,
    /// Frames lost so far (all streams).
    pub(crate) lost_samples: u64,
}

/// Turns the array batch stream into due windows.
pub(crate) struct ArrayAssembler {
    hop: u64,
    stream_id: Option<u64>,
    channels: usize,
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
    /// First frame fed to `window` since its last reset (a multiple of `ARRAY_DECIMATION`).
    window_origin: u64,
}

impl ArrayAssembler {
    pub(crate) fn new(hop: Option<u64>) -> Self {
        Self {
            hop: array_hop(hop),
            stream_id: None,
            channels: 0,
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

    /// Frames between two due windows.
    pub(crate) fn hop(&self) -> u64 {
        self.hop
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
            if seq >= self.window_origin {
                for (dst, &from) in in_order.iter_mut().zip(order) {
                    *dst = frame[from];
                }
                // Whole frames of the window's channel count: cannot fail.
                let _ = self.window.extend(&in_order[..order.len()]);
            }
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
        // Always true of a whole window (block-aligned origin and hop); checked, not assumed.
        let exact = self.window.is_full()
            && first_seq >= self.window_origin
            && (first_seq - self.window_origin).is_multiple_of(ARRAY_DECIMATION as u64);
        let decimated = (whole && exact).then_some(&*self.window);
        Some(ArrayDue {
            first_seq,
            last_seq: seq,
            index: end / self.hop - 1,
            status: flags,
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
        self.next_seq = None;
        self.joined_at = first_seq;
        self.last_gap_at = None;
        self.restarted = restarted;
        self.metas.clear();
        self.restart_window(self.window.channels().max(1), first_seq);
    }

    /// Empties the decimated window; its blocks start again at the first block boundary at or
    /// after frame `first_seq`.
    fn restart_window(&mut self, channels: usize, first_seq: u64) {
        let _ = self.window.reset(channels);
        let block = ARRAY_DECIMATION as u64;
        self.window_origin = first_seq.div_ceil(block).saturating_mul(block);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use classifier_core::config::ARRAY_BLOCKS;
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
                    out.push((w.first_seq, w.last_seq, w.status, w.decimated.is_some()))
                });
            }
            seq += ARRAY_BATCH_FRAMES as u64;
        }
        out
    }

    #[test]
    fn aligned_windows_come_whole_with_every_channel_in_the_asked_order() {
        let mut a = ArrayAssembler::new(None);
        let mut blocks = [[0.0f32; ARRAY_BLOCKS]; 2];
        let mut seq = 0;
        let mut due = Vec::new();
        while seq < 2 * N {
            a.push(&batch(1, seq), 0, &[2, 0], |w| {
                due.push((w.first_seq, w.status));
                if w.first_seq == N {
                    let window = w.decimated.unwrap();
                    for (c, out) in blocks.iter_mut().enumerate() {
                        window.channel(c, out);
                    }
                }
            });
            seq += ARRAY_BATCH_FRAMES as u64;
        }
        assert_eq!(due, [(0, 0), (N, 0)]);
        // Block k of frames N..2N is the mean of frames N + 8k .. N + 8k + 7: (N + 8k + 3.5) *
        // 10 + the stream channel, 2 then 0.
        let mean = |k: u64, c: u64| ((N + 8 * k) as f32 + 3.5) * 10.0 + c as f32;
        assert_eq!(blocks[0][0], mean(0, 2));
        assert_eq!(
            blocks[0][ARRAY_BLOCKS - 1],
            mean(ARRAY_BLOCKS as u64 - 1, 2)
        );
        assert_eq!(blocks[1][5], mean(5, 0));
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
    fn a_hop_off_the_blocks_is_rounded_up_to_them() {
        assert_eq!(array_hop(None), N);
        for (asked, used) in [(1, 8), (8, 8), (64, 64), (100, 104), (4100, 4104)] {
            assert_eq!(array_hop(Some(asked)), used);
            assert_eq!(ArrayAssembler::new(Some(asked)).hop(), used);
        }
    }

    #[test]
    fn every_whole_window_is_its_blocks_after_an_odd_join_and_a_gap() {
        for hop in [64, 100, 4100] {
            let mut a = ArrayAssembler::new(Some(hop));
            // Joins at frame 3 (off the blocks); loses the batch at 2 N + 67 (off them too).
            let lost = 2 * N + 3 + 64;
            let due = feed(&mut a, 1, 3, 5 * N, |s| s == lost);
            let step = array_hop(Some(hop));
            // Every window that began at or after frame 3 and whose last frame arrived.
            let fed_to = 3 + (5 * N - 3).div_ceil(64) * 64;
            let ends: Vec<u64> = (1..=fed_to / step)
                .map(|k| k * step)
                .filter(|&e| e >= N + 3 && !(lost..lost + 64).contains(&(e - 1)))
                .collect();
            let got: Vec<u64> = due.iter().map(|d| d.1 + 1).collect();
            assert_eq!(got, ends, "{hop}");
            for &(first, last, flags, whole) in &due {
                assert_eq!((last + 1) % step, 0, "{hop}");
                assert_eq!(whole, flags & status::GAP == 0, "{hop}: {first}");
                assert_eq!(flags & status::GAP != 0, first < lost + 64 && lost <= last);
            }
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
        let mut full_rate = vec![[0.0f32; WINDOW_LEN]; lib];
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
                // The oracle: the window's frames at full rate, in the library's order.
                for (window, &from) in full_rate.iter_mut().zip(&order) {
                    for (i, x) in window.iter_mut().enumerate() {
                        *x = frame_of(w.first_seq + i as u64, from);
                    }
                }
                let host = classify_array(&table, &full_rate, &mut s2);
                assert_eq!(decimated, host, "window {}", w.first_seq);
                compared += 1;
            });
            seq += ARRAY_BATCH_FRAMES as u64;
        }
        assert_eq!(compared, 5);
    }
}
