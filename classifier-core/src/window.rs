//! A fixed-capacity sliding window of sensor samples with sequence numbers.
//!
//! The window keeps the last `N` samples in a ring (like `heapless::HistoryBuf`) and only hands
//! them out when they are `N` *consecutive, finite* samples. A sequence gap (lost samples, a
//! publisher restart) or a NaN/Inf sample discards the history: a window that straddles a gap
//! would mix two unrelated signals, and one NaN would poison the whole spectrum. The event is
//! returned to the caller and counted in [`WindowStats`]; nothing is silently used.

use crate::config::WINDOW_LEN;

/// Why a sample was not simply appended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WindowError {
    /// `got` was not the expected next sequence number (forward gap or restart). The history was
    /// discarded; the sample at `got` was accepted as the first of a new run.
    Gap {
        /// The sequence number that would have continued the run.
        expected: u64,
        /// The sequence number that arrived.
        got: u64,
    },
    /// The sample at `seq` was NaN or infinite: it was rejected and the history discarded.
    NonFinite {
        /// Sequence number of the bad sample.
        seq: u64,
    },
}

impl core::fmt::Display for WindowError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            WindowError::Gap { expected, got } => {
                write!(
                    f,
                    "sequence gap: expected sample {expected}, got {got}; window restarted"
                )
            }
            WindowError::NonFinite { seq } => {
                write!(f, "sample {seq} is not finite; window restarted")
            }
        }
    }
}

impl core::error::Error for WindowError {}

/// The window does not yet hold `needed` consecutive good samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NotReady {
    /// Consecutive good samples held now.
    pub valid: usize,
    /// Samples a full window needs.
    pub needed: usize,
}

impl core::fmt::Display for NotReady {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "window not ready: {} of {} consecutive good samples",
            self.valid, self.needed
        )
    }
}

impl core::error::Error for NotReady {}

/// Counters over the window's lifetime (not cleared by gaps; cleared by [`Window::reset`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WindowStats {
    /// Samples appended.
    pub accepted: u64,
    /// Gap events (forward gaps and restarts).
    pub gaps: u64,
    /// Sequence numbers skipped by forward gaps.
    pub lost: u64,
    /// Non-finite samples rejected.
    pub non_finite: u64,
}

/// The last `N` samples, with gap and NaN detection. `N` must be a power of two (checked at
/// compile time), matching the FFT sizes.
#[derive(Clone, Debug)]
pub struct Window<const N: usize = WINDOW_LEN> {
    ring: [f32; N],
    /// Index where the next sample goes.
    head: usize,
    /// Consecutive good samples held, capped at `N`.
    valid: usize,
    next_seq: Option<u64>,
    stats: WindowStats,
}

impl<const N: usize> Default for Window<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Window<N> {
    const CHECK: () = assert!(N.is_power_of_two(), "Window length must be a power of two");

    /// An empty window.
    pub const fn new() -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::CHECK;
        Self {
            ring: [0.0; N],
            head: 0,
            valid: 0,
            next_seq: None,
            stats: WindowStats {
                accepted: 0,
                gaps: 0,
                lost: 0,
                non_finite: 0,
            },
        }
    }

    /// Appends the sample with sequence number `seq`. See [`WindowError`] for what a gap or a
    /// non-finite sample does; the window stays usable either way.
    #[inline]
    pub fn push(&mut self, seq: u64, sample: f32) -> Result<(), WindowError> {
        // The common case in as few instructions as possible (it runs once per sample): the
        // expected sequence number and a finite sample.
        if self.next_seq == Some(seq) && sample.is_finite() {
            self.append(sample);
            self.next_seq = Some(seq.wrapping_add(1));
            return Ok(());
        }
        self.push_slow(seq, sample)
    }

    #[inline(always)]
    fn append(&mut self, sample: f32) {
        // `head < N` always; the mask says so to the compiler (no bounds check, no panic path).
        self.ring[self.head & (N - 1)] = sample;
        self.head = (self.head + 1) & (N - 1);
        if self.valid < N {
            self.valid += 1;
        }
        self.stats.accepted = self.stats.accepted.saturating_add(1);
    }

    /// Appends a block of finite samples (at most `N`): one or two copies into the ring.
    fn append_block(&mut self, samples: &[f32]) {
        let head = self.head & (N - 1);
        let (to_end, from_start) = samples.split_at(samples.len().min(N - head));
        copy(&mut self.ring[head..], to_end);
        copy(&mut self.ring, from_start);
        self.head = (head + samples.len()) & (N - 1);
        self.valid = (self.valid + samples.len()).min(N);
        self.stats.accepted = self.stats.accepted.saturating_add(samples.len() as u64);
    }

    /// The first sample, a gap or a non-finite sample.
    #[inline(never)]
    fn push_slow(&mut self, seq: u64, sample: f32) -> Result<(), WindowError> {
        let mut event = None;
        if let Some(expected) = self.next_seq
            && seq != expected
        {
            self.stats.gaps = self.stats.gaps.saturating_add(1);
            if seq > expected {
                self.stats.lost = self.stats.lost.saturating_add(seq - expected);
            }
            self.valid = 0;
            event = Some(WindowError::Gap { expected, got: seq });
        }
        self.next_seq = Some(seq.wrapping_add(1));
        if !sample.is_finite() {
            self.stats.non_finite = self.stats.non_finite.saturating_add(1);
            self.valid = 0;
            // A gap followed by a NaN reports the gap first; the NaN is still counted.
            return Err(event.unwrap_or(WindowError::NonFinite { seq }));
        }
        self.append(sample);
        match event {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Pushes `samples` with sequence numbers `first_seq, first_seq + 1, ...`; every sample is
    /// processed and the first event (if any) is returned.
    ///
    /// The block a DMA transfer delivers is the cheap way in: a block that continues the window
    /// with finite samples (at most `N`) is screened in one pass and copied into the ring in at
    /// most two pieces, with the same result as pushing it sample by sample; any other block
    /// goes through `push` sample by sample.
    pub fn extend(&mut self, first_seq: u64, samples: &[f32]) -> Result<(), WindowError> {
        if self.next_seq == Some(first_seq) && samples.len() <= N && all_finite(samples) {
            self.append_block(samples);
            self.next_seq = Some(first_seq.wrapping_add(samples.len() as u64));
            return Ok(());
        }
        self.extend_slow(first_seq, samples)
    }

    /// `extend` for a block with a gap or a non-finite sample in it (rare): sample by sample.
    /// Out of line, so the block path (once per DMA transfer) carries none of its code.
    #[inline(never)]
    fn extend_slow(&mut self, first_seq: u64, samples: &[f32]) -> Result<(), WindowError> {
        let mut first = None;
        for (i, &s) in samples.iter().enumerate() {
            if let Err(e) = self.push(first_seq.wrapping_add(i as u64), s) {
                first.get_or_insert(e);
            }
        }
        match first {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// True when the last `N` samples are consecutive and finite.
    pub fn is_ready(&self) -> bool {
        self.valid == N
    }

    /// Consecutive good samples held, at most `N`.
    pub fn valid_len(&self) -> usize {
        self.valid
    }

    /// Sequence number of the newest sample seen (accepted or not).
    pub fn last_seq(&self) -> Option<u64> {
        self.next_seq.map(|s| s.wrapping_sub(1))
    }

    /// Lifetime counters.
    pub fn stats(&self) -> WindowStats {
        self.stats
    }

    /// Forgets all samples, the expected sequence number and the counters. In place: `*self =
    /// Self::new()` would build a second `4 N`-byte window on the stack first. The old samples
    /// are not overwritten: nothing hands out samples before `N` new ones have replaced them.
    pub fn reset(&mut self) {
        self.head = 0;
        self.valid = 0;
        self.next_seq = None;
        self.stats = WindowStats::default();
    }

    /// The last `N` samples, oldest first, without copying; `None` unless [`Window::is_ready`].
    pub fn iter_latest(&self) -> Option<impl Iterator<Item = f32> + '_> {
        if self.valid != N {
            return None;
        }
        let (newer, older) = self.ring.split_at(self.head);
        Some(older.iter().chain(newer).copied())
    }

    /// Rotates the ring in place so the last `N` samples are stored oldest first, and returns
    /// them: a time-ordered window without a second 16 KiB buffer (the firmware path). O(N);
    /// the window keeps working as before. `NotReady` unless [`Window::is_ready`].
    pub fn make_contiguous(&mut self) -> Result<&[f32; N], NotReady> {
        if self.valid != N {
            return Err(NotReady {
                valid: self.valid,
                needed: N,
            });
        }
        // The mask (a no-op, `head < N`) drops `rotate_left`'s `mid <= len` assertion.
        self.ring.rotate_left(self.head & (N - 1));
        self.head = 0;
        Ok(&self.ring)
    }

    /// Copies the last `N` samples, oldest first, and returns the newest one's sequence number.
    pub fn copy_latest(&self, out: &mut [f32; N]) -> Result<u64, NotReady> {
        match self.next_seq {
            Some(next) if self.valid == N => {
                // The ring is full, so the oldest sample sits at `head`.
                let (newer, older) = self.ring.split_at(self.head);
                out[..older.len()].copy_from_slice(older);
                out[older.len()..].copy_from_slice(newer);
                Ok(next.wrapping_sub(1))
            }
            _ => Err(NotReady {
                valid: self.valid,
                needed: N,
            }),
        }
    }
}

/// True if no sample is NaN or infinite. `0 x` is `0` for a finite `x` and NaN otherwise, so
/// one multiply-add per sample and one test at the end screen the block without a branch per
/// sample (sixteen samples per step in two chains, so the loop's own instructions are few).
fn all_finite(samples: &[f32]) -> bool {
    let (chunks, tail) = samples.as_chunks::<16>();
    let (mut a, mut b) = (0.0f32, 0.0f32);
    for chunk in chunks {
        let (lo, hi) = chunk.split_at(8);
        a = lo.iter().fold(a, |acc, &x| acc + 0.0 * x);
        b = hi.iter().fold(b, |acc, &x| acc + 0.0 * x);
    }
    let c = tail.iter().fold(0.0f32, |acc, &x| acc + 0.0 * x);
    a + b + c == 0.0
}

/// Copies `src` to the start of `dst` (as much as fits), sixteen samples per step (three
/// multiple loads and stores on the Cortex-M4F; wider steps become a `memcpy` call). Zipped,
/// so there is no length assertion (and no panic path) where the compiler cannot see that the
/// lengths match.
fn copy(dst: &mut [f32], src: &[f32]) {
    let n = src.len().min(dst.len());
    let (dst, src) = (&mut dst[..n], &src[..n]);
    let (dst8, dst_tail) = dst.as_chunks_mut::<16>();
    let (src8, src_tail) = src.as_chunks::<16>();
    for (d, s) in dst8.iter_mut().zip(src8) {
        *d = *s;
    }
    for (d, &s) in dst_tail.iter_mut().zip(src_tail) {
        *d = s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fills_then_slides_in_time_order() {
        let mut w: Window<8> = Window::new();
        let mut out = [0.0; 8];
        for i in 0..7u64 {
            w.push(100 + i, i as f32).unwrap();
            assert_eq!(
                w.copy_latest(&mut out),
                Err(NotReady {
                    valid: i as usize + 1,
                    needed: 8
                })
            );
        }
        w.push(107, 7.0).unwrap();
        assert_eq!(w.copy_latest(&mut out), Ok(107));
        assert_eq!(out, [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        w.extend(108, &[8.0, 9.0, 10.0]).unwrap();
        assert_eq!(w.copy_latest(&mut out), Ok(110));
        assert_eq!(out, [3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0]);
        assert!(w.iter_latest().unwrap().eq(out.iter().copied()));
        let mut c = w.clone();
        assert_eq!(c.make_contiguous().unwrap(), &out);
        c.push(111, 11.0).unwrap();
        assert_eq!(c.copy_latest(&mut out), Ok(111));
        assert_eq!(out, [4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0]);
        w.push(200, 1.0).unwrap_err();
        assert!(w.iter_latest().is_none());
        assert_eq!(
            w.make_contiguous(),
            Err(NotReady {
                valid: 1,
                needed: 8
            })
        );
    }

    /// `extend`'s fast run must leave exactly the state that pushing sample by sample leaves,
    /// events included: seeded blocks with NaNs, gaps, restarts and a fresh window.
    #[test]
    fn extend_equals_pushing_one_by_one() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let (mut fast, mut slow) = (Window::<64>::new(), Window::<64>::new());
        let (mut seq, mut ready) = (0u64, 0usize);
        for _ in 0..2000 {
            let len = rng.random_range(0..40);
            let block: Vec<f32> = (0..len)
                .map(|_| match rng.random_range(0..50) {
                    0 => f32::NAN,
                    1 => f32::INFINITY,
                    _ => rng.random_range(-1.0f32..1.0),
                })
                .collect();
            seq = match rng.random_range(0..10) {
                0 => seq + rng.random_range(1..5),
                1 => seq.saturating_sub(rng.random_range(1..5)),
                _ => seq,
            };
            let got = fast.extend(seq, &block);
            let mut want = Ok(());
            for (i, &x) in block.iter().enumerate() {
                if let Err(e) = slow.push(seq + i as u64, x) {
                    want = want.and(Err(e));
                }
            }
            assert_eq!(got, want);
            assert_eq!(fast.stats(), slow.stats());
            assert_eq!(
                (fast.valid_len(), fast.last_seq(), fast.head),
                (slow.valid_len(), slow.last_seq(), slow.head)
            );
            assert_eq!(fast.ring, slow.ring);
            ready += fast.is_ready() as usize;
            seq += len as u64;
        }
        // The blocks exercised every branch: gaps, non-finite samples and full windows.
        assert!(fast.stats().gaps > 0 && fast.stats().non_finite > 0 && ready > 0);
    }

    /// The block screen against `is_finite` sample by sample: every length up to three steps
    /// of sixteen plus a tail, a bad sample at every position, and extreme finite values
    /// (`MAX`, `-MAX`, subnormals, `-0`) that a sum-based screen would get wrong.
    #[test]
    fn block_screen_agrees_with_is_finite() {
        let finite = [
            f32::MAX,
            -f32::MAX,
            f32::MIN_POSITIVE / 2.0,
            -0.0,
            1.5,
            -3.0e-20,
        ];
        for len in 0..=53usize {
            let good: Vec<f32> = (0..len).map(|i| finite[i % finite.len()]).collect();
            assert!(all_finite(&good), "len {len}");
            for at in 0..len {
                for bad in [f32::NAN, -f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
                    let mut block = good.clone();
                    block[at] = bad;
                    assert!(!all_finite(&block), "len {len}, {bad} at {at}");
                }
            }
        }
    }

    #[test]
    fn hostile_sequence_numbers_saturate_instead_of_overflowing() {
        // Found by fuzzing: a jump to near u64::MAX followed by another forward gap overflowed
        // `lost` (a panic with overflow checks, a wrong count without).
        let mut w = Window::<16>::new();
        assert!(w.push(0, 0.0).is_ok());
        assert!(w.push(u64::MAX, 0.0).is_err());
        assert!(w.push(2, 0.0).is_err());
        assert_eq!(w.stats().lost, u64::MAX);
        assert_eq!(w.stats().gaps, 2);
        assert_eq!(w.valid_len(), 1);
    }

    #[test]
    fn gap_discards_history_and_counts_lost_samples() {
        let mut w: Window<4> = Window::new();
        w.extend(0, &[1.0; 4]).unwrap();
        assert!(w.is_ready());
        assert_eq!(
            w.push(7, 2.0),
            Err(WindowError::Gap {
                expected: 4,
                got: 7
            })
        );
        assert_eq!(w.valid_len(), 1);
        assert!(!w.is_ready());
        // A restart (lower sequence number) is a gap too, with nothing counted as lost.
        assert_eq!(
            w.push(0, 2.0),
            Err(WindowError::Gap {
                expected: 8,
                got: 0
            })
        );
        w.extend(1, &[3.0, 4.0, 5.0]).unwrap();
        let mut out = [0.0; 4];
        assert_eq!(w.copy_latest(&mut out), Ok(3));
        assert_eq!(out, [2.0, 3.0, 4.0, 5.0]);
        assert_eq!(
            w.stats(),
            WindowStats {
                accepted: 9,
                gaps: 2,
                lost: 3,
                non_finite: 0
            }
        );
    }

    #[test]
    fn non_finite_samples_are_rejected_and_invalidate() {
        let mut w: Window<4> = Window::new();
        w.extend(0, &[1.0; 4]).unwrap();
        for (seq, bad) in [(4, f32::NAN), (5, f32::INFINITY), (6, f32::NEG_INFINITY)] {
            assert_eq!(w.push(seq, bad), Err(WindowError::NonFinite { seq }));
            assert!(!w.is_ready());
        }
        assert_eq!(
            w.extend(7, &[1.0, f32::NAN, 2.0]),
            Err(WindowError::NonFinite { seq: 8 })
        );
        assert_eq!(w.valid_len(), 1);
        assert_eq!(w.stats().non_finite, 4);
        assert_eq!(w.stats().gaps, 0);
        w.reset();
        assert_eq!(w.stats(), WindowStats::default());
        assert_eq!(w.last_seq(), None);
    }
}
