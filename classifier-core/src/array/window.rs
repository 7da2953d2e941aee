//! The array's sample window: C channels *decimated on ingest*, so that a microcontroller
//! never holds full-rate channels (ten full-rate windows of f32 are 160 KiB; this is 20 KiB).
//!
//! Every [`ARRAY_DECIMATION`] samples of a channel become one block average. The wake band
//! ends at `F_MAX` = 5, below the block rate's Nyquist frequency of 6.25, and everything the
//! array features read (the lead channel's 512-point spectrum, whose bins have the full
//! window's spacing `1 / 40.96`, the fundamentals and second harmonics, the envelopes) lies
//! in that band. The block average's response (`sinc(f D dt) / sinc(f dt)`: 0.4% down at
//! f = 1, 24% at f = 5) is the same for the library's entries and for every query.
//!
//! What the health checks ([`super::health`]) need is gathered on ingest, per block, as two
//! bits: *stuck* (a non-finite sample; it is not stored, the block reads 0) and *flat* (all
//! its samples bitwise equal: a dead or clipped sensor). Once full, the window slides: each
//! complete block pushes the oldest out, so after any hop that is a multiple of
//! [`ARRAY_DECIMATION`] frames the window holds exactly the blocks of the last
//! [`WINDOW_LEN`] frames; samples of a block not yet complete wait in a per-channel
//! accumulator.

use crate::config::{ARRAY_BLOCKS, ARRAY_DECIMATION, ARRAY_MAX_CHANNELS, WINDOW_LEN};

/// Words of one channel's per-block bit set.
pub(super) const FLAG_WORDS: usize = ARRAY_BLOCKS.div_ceil(32);

/// One bit per block, in ring order or (as handed out) in time order.
pub type BlockBits = [u32; FLAG_WORDS];

/// Why frames were not taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArrayWindowError {
    /// [`ArrayWindow::reset`] with no channels or more than
    /// [`ARRAY_MAX_CHANNELS`](crate::config::ARRAY_MAX_CHANNELS).
    ChannelCount {
        /// The count asked for.
        got: usize,
    },
    /// Frames before [`ArrayWindow::reset`] chose the channel count.
    NotReset,
    /// A slice of interleaved frames whose length is not a multiple of the channel count.
    PartialFrame {
        /// Samples given.
        len: usize,
        /// Channels of a frame.
        channels: usize,
    },
}

impl core::fmt::Display for ArrayWindowError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ArrayWindowError::ChannelCount { got } => write!(
                f,
                "{got} channels: an array window holds 1 to {ARRAY_MAX_CHANNELS}"
            ),
            ArrayWindowError::NotReset => f.write_str("array window has no channel count yet"),
            ArrayWindowError::PartialFrame { len, channels } => write!(
                f,
                "{len} samples are not whole frames of {channels} channels"
            ),
        }
    }
}

impl core::error::Error for ArrayWindowError {}

/// A block being summed. All zero is the empty block (so an [`ArrayWindow::new`] is all zero
/// bytes and a firmware's static of it lies in `.bss`, not in flash's `.data` image).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Partial {
    sum: f32,
    first: f32,
    /// A sample differed (bitwise) from the block's first: the block is not flat.
    varied: bool,
    stuck: bool,
}

impl Partial {
    const EMPTY: Partial = Partial {
        sum: 0.0,
        first: 0.0,
        varied: false,
        stuck: false,
    };

    #[inline(always)]
    fn add(&mut self, x: f32) {
        if x.is_finite() {
            self.sum += x;
            // Bitwise equal: NaN never is, and -0 differs from +0 for a clipped rail only in
            // a way no sensor produces.
            self.varied |= x.to_bits() != self.first.to_bits();
        } else {
            self.stuck = true;
            self.varied = true;
        }
    }

    /// The block of `x`, with the same operations in the same order as `add` on each (so
    /// the same bits), sample by sample only when the block may be flat or stuck: a finite
    /// sum means every sample is finite (a non-finite one, or a sum that overflows, takes the
    /// sample-by-sample path), and a block whose last sample differs from its first varied.
    #[inline(always)]
    fn of_block(x: &[f32; ARRAY_DECIMATION]) -> Partial {
        let mut sum = 0.0f32;
        for &v in x {
            sum += v;
        }
        if sum.is_finite() && x[ARRAY_DECIMATION - 1] != x[0] {
            return Partial {
                sum,
                first: x[0],
                varied: true,
                stuck: false,
            };
        }
        let mut p = Partial::EMPTY;
        p.first = x[0];
        for &v in x {
            p.add(v);
        }
        p
    }
}

/// A ring of the last [`ARRAY_BLOCKS`] block averages of up to
/// [`ARRAY_MAX_CHANNELS`](crate::config::ARRAY_MAX_CHANNELS) channels, with their stuck and
/// flat bits. About 21 KiB; a firmware keeps it in a static.
#[derive(Clone, Debug)]
pub struct ArrayWindow {
    blocks: [[f32; ARRAY_BLOCKS]; ARRAY_MAX_CHANNELS],
    flat: [BlockBits; ARRAY_MAX_CHANNELS],
    stuck: [BlockBits; ARRAY_MAX_CHANNELS],
    partial: [Partial; ARRAY_MAX_CHANNELS],
    channels: usize,
    /// Ring slot of the next block (when full: of the oldest).
    head: usize,
    /// Complete blocks held, at most [`ARRAY_BLOCKS`].
    filled: usize,
    /// Samples of the current block each channel has summed.
    phase: usize,
}

impl Default for ArrayWindow {
    fn default() -> Self {
        Self::new()
    }
}

impl ArrayWindow {
    /// An empty window without channels: [`ArrayWindow::reset`] before use.
    pub const fn new() -> Self {
        ArrayWindow {
            blocks: [[0.0; ARRAY_BLOCKS]; ARRAY_MAX_CHANNELS],
            flat: [[0; FLAG_WORDS]; ARRAY_MAX_CHANNELS],
            stuck: [[0; FLAG_WORDS]; ARRAY_MAX_CHANNELS],
            partial: [Partial::EMPTY; ARRAY_MAX_CHANNELS],
            channels: 0,
            head: 0,
            filled: 0,
            phase: 0,
        }
    }

    /// Empties the window for frames of `channels` channels.
    pub fn reset(&mut self, channels: usize) -> Result<(), ArrayWindowError> {
        if channels == 0 || channels > ARRAY_MAX_CHANNELS {
            return Err(ArrayWindowError::ChannelCount { got: channels });
        }
        self.channels = channels;
        self.head = 0;
        self.filled = 0;
        self.phase = 0;
        self.partial = [Partial::EMPTY; ARRAY_MAX_CHANNELS];
        self.flat = [[0; FLAG_WORDS]; ARRAY_MAX_CHANNELS];
        self.stuck = [[0; FLAG_WORDS]; ARRAY_MAX_CHANNELS];
        Ok(())
    }

    /// Takes interleaved frames (frame 0's channels `0..C`, then frame 1's, ...). Nothing is
    /// taken from a slice that is not whole frames.
    pub fn extend(&mut self, frames: &[f32]) -> Result<(), ArrayWindowError> {
        let c = self.channels;
        if c == 0 {
            return Err(ArrayWindowError::NotReset);
        }
        if !frames.len().is_multiple_of(c) {
            return Err(ArrayWindowError::PartialFrame {
                len: frames.len(),
                channels: c,
            });
        }
        let mut frames = frames;
        // Whole blocks on a block boundary: each channel's block at once (its samples are
        // every c-th value), its flat and stuck bits once a block.
        let block_len = ARRAY_DECIMATION * c;
        while self.phase == 0 && frames.len() >= block_len {
            let (block, rest) = frames.split_at(block_len);
            if c == ARRAY_MAX_CHANNELS {
                self.push_block_of::<ARRAY_MAX_CHANNELS>(block);
            } else {
                self.push_block(block, c);
            }
            frames = rest;
        }
        for frame in frames.chunks_exact(c) {
            self.push_frame(|i| frame.get(i).copied().unwrap_or(0.0));
        }
        Ok(())
    }

    /// [`ArrayWindow::push_block`] for a channel count known at compile time (the full
    /// array's): every sample's place in the block is a constant offset, as the eight frames of
    /// a DMA buffer are. The same operations, so the same bits.
    fn push_block_of<const C: usize>(&mut self, block: &[f32]) {
        let (frames, _) = block.as_chunks::<C>();
        let Some(frames) = frames.first_chunk::<ARRAY_DECIMATION>() else {
            return;
        };
        let slot = self.head % ARRAY_BLOCKS;
        // An index loop: the compiler unrolls it into loads at constant offsets (an iterator
        // over the channels, or `for_each`, costs 17 instructions a frame more on the M4).
        #[allow(clippy::needless_range_loop)]
        for i in 0..C.min(ARRAY_MAX_CHANNELS) {
            let x: [f32; ARRAY_DECIMATION] = core::array::from_fn(|k| frames[k][i]);
            self.store(i, slot, Partial::of_block(&x));
        }
        self.head = (slot + 1) % ARRAY_BLOCKS;
        self.filled = (self.filled + 1).min(ARRAY_BLOCKS);
    }

    /// Takes one block of [`ARRAY_DECIMATION`] interleaved frames of `c` channels, on a block
    /// boundary: the eight frames side by side, so every channel's samples are read in step
    /// without an index to check.
    fn push_block(&mut self, block: &[f32], c: usize) {
        const _: () = assert!(ARRAY_DECIMATION == 8, "push_block reads eight frames");
        let slot = self.head % ARRAY_BLOCKS;
        let (f0, rest) = block.split_at(c.min(block.len()));
        let (f1, rest) = rest.split_at(c.min(rest.len()));
        let (f2, rest) = rest.split_at(c.min(rest.len()));
        let (f3, rest) = rest.split_at(c.min(rest.len()));
        let (f4, rest) = rest.split_at(c.min(rest.len()));
        let (f5, rest) = rest.split_at(c.min(rest.len()));
        let (f6, f7) = rest.split_at(c.min(rest.len()));
        let frames = f0
            .iter()
            .zip(f1)
            .zip(f2)
            .zip(f3)
            .zip(f4)
            .zip(f5)
            .zip(f6)
            .zip(f7);
        for (i, (((((((&a, &b), &c2), &d), &e), &f), &g), &h)) in
            frames.enumerate().take(ARRAY_MAX_CHANNELS)
        {
            self.store(i, slot, Partial::of_block(&[a, b, c2, d, e, f, g, h]));
        }
        self.head = (slot + 1) % ARRAY_BLOCKS;
        self.filled = (self.filled + 1).min(ARRAY_BLOCKS);
    }

    /// Takes [`WINDOW_LEN`] frames given channel by channel (`windows[c]`: channel c), the
    /// same way [`ArrayWindow::extend`] takes them interleaved: the host's form.
    pub fn extend_channels(
        &mut self,
        windows: &[[f32; WINDOW_LEN]],
    ) -> Result<(), ArrayWindowError> {
        let c = self.channels;
        if c == 0 {
            return Err(ArrayWindowError::NotReset);
        }
        if windows.len() != c {
            return Err(ArrayWindowError::PartialFrame {
                len: windows.len() * WINDOW_LEN,
                channels: c,
            });
        }
        if self.phase != 0 {
            for n in 0..WINDOW_LEN {
                self.push_frame(|i| windows.get(i).map_or(0.0, |w| w[n]));
            }
            return Ok(());
        }
        // On a block boundary every channel's blocks are whole runs of its own samples: summed
        // channel by channel (the same operations in the same order as frame by frame, so the
        // same bits; a tight loop instead of a stride over the channels).
        for (i, w) in windows.iter().enumerate().take(ARRAY_MAX_CHANNELS) {
            for (b, block) in w.as_chunks::<ARRAY_DECIMATION>().0.iter().enumerate() {
                self.store(i, (self.head + b) % ARRAY_BLOCKS, Partial::of_block(block));
            }
        }
        self.head = (self.head + ARRAY_BLOCKS) % ARRAY_BLOCKS;
        self.filled = ARRAY_BLOCKS;
        Ok(())
    }

    /// Whether the window holds [`ARRAY_BLOCKS`] blocks (a full window of frames).
    pub fn is_full(&self) -> bool {
        self.filled == ARRAY_BLOCKS
    }

    /// Channels of a frame (0 before [`ArrayWindow::reset`]).
    pub fn channels(&self) -> usize {
        self.channels
    }

    fn push_frame(&mut self, sample: impl Fn(usize) -> f32) {
        let c = self.channels.min(ARRAY_MAX_CHANNELS);
        let first = self.phase == 0;
        for (i, p) in self.partial.iter_mut().enumerate().take(c) {
            let x = sample(i);
            if first {
                *p = Partial::EMPTY;
                p.first = x;
            }
            p.add(x);
        }
        self.phase += 1;
        if self.phase == ARRAY_DECIMATION {
            self.phase = 0;
            self.commit();
        }
    }

    /// Stores every channel's completed block at the head and moves it on.
    fn commit(&mut self) {
        let slot = self.head % ARRAY_BLOCKS;
        let c = self.channels.min(ARRAY_MAX_CHANNELS);
        for i in 0..c {
            self.store(i, slot, self.partial[i]);
        }
        self.head = (slot + 1) % ARRAY_BLOCKS;
        self.filled = (self.filled + 1).min(ARRAY_BLOCKS);
    }

    /// Stores channel `i`'s completed block `p` in ring slot `slot`.
    fn store(&mut self, i: usize, slot: usize, p: Partial) {
        let (word, bit) = (slot / 32 % FLAG_WORDS, 1u32 << (slot % 32));
        let (Some(blocks), Some(flat), Some(stuck)) = (
            self.blocks.get_mut(i),
            self.flat.get_mut(i),
            self.stuck.get_mut(i),
        ) else {
            return;
        };
        blocks[slot % ARRAY_BLOCKS] = if p.stuck {
            0.0
        } else {
            p.sum * (1.0 / ARRAY_DECIMATION as f32)
        };
        set_bit(&mut flat[word], bit, !p.varied);
        set_bit(&mut stuck[word], bit, p.stuck);
    }

    /// Channel `c`'s blocks in time order (oldest first) into `out`, with its flat and stuck
    /// bits in the same order. Blocks not yet filled read 0 with no bits.
    pub fn channel(&self, c: usize, out: &mut [f32; ARRAY_BLOCKS]) -> (BlockBits, BlockBits) {
        let mut flat = [0u32; FLAG_WORDS];
        let mut stuck = [0u32; FLAG_WORDS];
        let (Some(ring), Some(ring_flat), Some(ring_stuck)) =
            (self.blocks.get(c), self.flat.get(c), self.stuck.get(c))
        else {
            *out = [0.0; ARRAY_BLOCKS];
            return (flat, stuck);
        };
        if self.is_full() {
            // The ring from the head on, then up to it; the bits turned the same way.
            let head = self.head % ARRAY_BLOCKS;
            let (older, newer) = ring.split_at(head);
            let (out_old, out_new) = out.split_at_mut(ARRAY_BLOCKS - head);
            out_old.copy_from_slice(newer);
            out_new.copy_from_slice(older);
            return (rotated(ring_flat, head), rotated(ring_stuck, head));
        }
        // Oldest block: slot 0 before the window is full.
        let missing = ARRAY_BLOCKS - self.filled;
        for (t, o) in out.iter_mut().enumerate() {
            if t < missing {
                *o = 0.0;
                continue;
            }
            let slot = (t - missing) % ARRAY_BLOCKS;
            *o = ring[slot];
            let (w, b) = (slot / 32, 1u32 << (slot % 32));
            let (tw, tb) = (t / 32, 1u32 << (t % 32));
            if ring_flat[w] & b != 0 {
                flat[tw] |= tb;
            }
            if ring_stuck[w] & b != 0 {
                stuck[tw] |= tb;
            }
        }
        (flat, stuck)
    }
}

/// `bits` in time order when ring slot `start` holds the oldest block: bit `t` of the result
/// is bit `(start + t) % ARRAY_BLOCKS` of `bits`.
fn rotated(bits: &BlockBits, start: usize) -> BlockBits {
    const _: () = assert!(ARRAY_BLOCKS.is_multiple_of(32));
    let (word, shift) = (start / 32, (start % 32) as u32);
    core::array::from_fn(|w| {
        let lo = bits.get((word + w) % FLAG_WORDS).copied().unwrap_or(0);
        let hi = bits.get((word + w + 1) % FLAG_WORDS).copied().unwrap_or(0);
        if shift == 0 {
            lo
        } else {
            (lo >> shift) | (hi << (32 - shift))
        }
    })
}

fn set_bit(word: &mut u32, bit: u32, on: bool) {
    if on {
        *word |= bit;
    } else {
        *word &= !bit;
    }
}

/// Whether block `t` is set in `bits`.
pub fn bit(bits: &BlockBits, t: usize) -> bool {
    bits.get(t / 32)
        .is_some_and(|w| w & (1u32 << (t % 32)) != 0)
}
