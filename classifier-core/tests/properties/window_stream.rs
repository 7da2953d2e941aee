//! `Window` driven by an arbitrary stream of pushes, extends, resets and reads, checked against a
//! simple reference model after every operation.
//!
//! Two windows run side by side: `Window<16>` (fills in a few operations, so the ready state and
//! the ring wrap-around are reached constantly) and the default `Window<4096>` (reached through
//! `extend` runs of up to 1024 samples). Both must agree with the model on `valid_len`,
//! `is_ready`, `last_seq`, `stats` and the returned events, and whenever the model holds N good
//! consecutive samples, `copy_latest`, `iter_latest` and `make_contiguous` must return exactly
//! those samples (all finite) in time order.
//!
//! Input format: a sequence of operations, each starting with an opcode byte (see `Op::read`);
//! a truncated operation ends the stream. Sequence numbers are relative to the model's expected
//! next one (delta 0 = no gap) or absolute (8 bytes), so gaps, restarts and `u64` wrap-around
//! all occur.
//!
//! Shared by the cargo-fuzz target `fuzz/fuzz_targets/window_stream.rs` and the stable proptests in
//! `classifier-core/tests/fuzz_properties.rs`.

use classifier_core::config::WINDOW_LEN;
use classifier_core::window::{Window, WindowError, WindowStats};
use std::collections::VecDeque;

/// Reads bytes off the front of the input.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn take<const K: usize>(&mut self) -> Option<[u8; K]> {
        let (head, rest) = self.0.split_first_chunk::<K>()?;
        self.0 = rest;
        Some(*head)
    }
    fn u8(&mut self) -> Option<u8> {
        self.take::<1>().map(|[b]| b)
    }
}

/// A sample: a raw `f32` bit pattern (NaN, Inf, denormals, huge values all possible), or for
/// one-byte encodings a small integer value.
fn sample(b: &mut Bytes<'_>, wide: bool) -> Option<f32> {
    if wide {
        b.take::<4>().map(f32::from_le_bytes)
    } else {
        b.u8().map(|v| match v {
            0xFF => f32::NAN,
            0xFE => f32::INFINITY,
            0xFD => f32::NEG_INFINITY,
            v => v as f32 - 128.0,
        })
    }
}

/// The sequence number for the next operation: `expected + delta` (wrapping) or absolute.
fn seq(b: &mut Bytes<'_>, mode: u8, expected: u64) -> Option<u64> {
    match mode & 3 {
        0 => Some(expected),
        1 => b.u8().map(|d| expected.wrapping_add(d as i8 as i64 as u64)),
        2 => b
            .take::<2>()
            .map(|d| expected.wrapping_add(i16::from_le_bytes(d) as i64 as u64)),
        _ => b.take::<8>().map(u64::from_le_bytes),
    }
}

/// What `Window<N>` should do, written the obvious way.
struct Model<const N: usize> {
    next_seq: Option<u64>,
    good: VecDeque<f32>,
    stats: WindowStats,
}

impl<const N: usize> Model<N> {
    fn new() -> Self {
        Model {
            next_seq: None,
            good: VecDeque::new(),
            stats: WindowStats::default(),
        }
    }

    fn push(&mut self, seq: u64, x: f32) -> Result<(), WindowError> {
        let mut event = None;
        if let Some(expected) = self.next_seq
            && seq != expected
        {
            self.stats.gaps = self.stats.gaps.saturating_add(1);
            if seq > expected {
                self.stats.lost = self.stats.lost.saturating_add(seq - expected);
            }
            // Counters saturate (hostile sequence numbers: artifacts-found/README.md, finding 2).
            self.good.clear();
            event = Some(WindowError::Gap { expected, got: seq });
        }
        self.next_seq = Some(seq.wrapping_add(1));
        if !x.is_finite() {
            self.stats.non_finite += 1;
            self.good.clear();
            return Err(event.unwrap_or(WindowError::NonFinite { seq }));
        }
        self.good.push_back(x);
        if self.good.len() > N {
            self.good.pop_front();
        }
        self.stats.accepted += 1;
        event.map_or(Ok(()), Err)
    }

    fn expected(&self) -> u64 {
        self.next_seq.unwrap_or(0)
    }
}

struct Pair<const N: usize> {
    w: Box<Window<N>>,
    m: Model<N>,
    out: Box<[f32; N]>,
    pushes: u64,
}

impl<const N: usize> Pair<N> {
    fn new() -> Self {
        Pair {
            w: Box::new(Window::new()),
            m: Model::new(),
            out: Box::new([0.0; N]),
            pushes: 0,
        }
    }

    fn push(&mut self, seq: u64, x: f32) {
        self.pushes += 1;
        let got = self.w.push(seq, x);
        let want = self.m.push(seq, x);
        assert_eq!(got, want, "push({seq}, {x:?})");
    }

    fn extend(&mut self, first: u64, xs: &[f32]) {
        self.pushes += xs.len() as u64;
        let got = self.w.extend(first, xs);
        let mut want = Ok(());
        for (i, &x) in xs.iter().enumerate() {
            if let Err(e) = self.m.push(first.wrapping_add(i as u64), x) {
                want = want.and(Err(e));
            }
        }
        assert_eq!(got, want, "extend({first}, {} samples)", xs.len());
    }

    fn reset(&mut self) {
        self.w.reset();
        self.m = Model::new();
        self.pushes = 0;
    }

    fn check(&mut self, contiguous: bool) {
        let w = &mut self.w;
        let m = &self.m;
        assert!(w.valid_len() <= N);
        assert_eq!(w.valid_len(), m.good.len());
        assert_eq!(w.is_ready(), m.good.len() == N);
        assert_eq!(w.last_seq(), m.next_seq.map(|s| s.wrapping_sub(1)));
        let st = w.stats();
        assert_eq!(st, m.stats);
        // Every push is either accepted or rejected as non-finite.
        assert_eq!(st.accepted + st.non_finite, self.pushes);
        assert!(st.gaps <= self.pushes);
        match w.copy_latest(&mut self.out) {
            Ok(newest) => {
                assert!(w.is_ready());
                assert_eq!(Some(newest), w.last_seq());
                assert!(self.out.iter().all(|x| x.is_finite()));
                assert!(
                    self.out.iter().eq(m.good.iter()),
                    "copy_latest differs from the model"
                );
                let it = w.iter_latest().expect("iter_latest when ready");
                assert!(it.eq(m.good.iter().copied()));
            }
            Err(nr) => {
                assert!(!w.is_ready());
                assert_eq!((nr.valid, nr.needed), (w.valid_len(), N));
                assert!(w.iter_latest().is_none());
            }
        }
        if contiguous {
            match w.make_contiguous() {
                Ok(s) => assert!(s.iter().eq(m.good.iter()), "make_contiguous differs"),
                Err(nr) => assert_eq!((nr.valid, nr.needed), (m.good.len(), N)),
            }
        }
    }
}

fn run<const N: usize>(data: &[u8], max_run: usize) {
    let mut p = Pair::<N>::new();
    let mut b = Bytes(data);
    let mut buf = Vec::new();
    while let Some(op) = b.u8() {
        let mode = op >> 4;
        let ok = match op & 0x0F {
            // push with a one-byte or four-byte sample
            0..=7 => (|| {
                let s = seq(&mut b, mode, p.m.expected())?;
                let x = sample(&mut b, op & 1 == 1)?;
                p.push(s, x);
                Some(())
            })(),
            // extend with explicit samples
            8 | 9 => (|| {
                let s = seq(&mut b, mode, p.m.expected())?;
                let n = b.u8()? as usize % 32;
                buf.clear();
                for _ in 0..n {
                    buf.push(sample(&mut b, op & 1 == 1)?);
                }
                p.extend(s, &buf);
                Some(())
            })(),
            // extend with a run (fills big windows cheaply): ramp from a start value
            10 | 11 => (|| {
                let s = seq(&mut b, mode, p.m.expected())?;
                let [lo, hi] = b.take::<2>()?;
                let n = (u16::from_le_bytes([lo, hi]) as usize) % (max_run + 1);
                let start = sample(&mut b, op & 1 == 1)?;
                buf.clear();
                buf.extend((0..n).map(|i| start + i as f32 * 0.25));
                p.extend(s, &buf);
                Some(())
            })(),
            12 => {
                p.reset();
                Some(())
            }
            13 => {
                p.check(true);
                Some(())
            }
            // single push of the next expected sequence number with a special value
            _ => (|| {
                let v = b.u8()?;
                let x = [
                    0.0,
                    -0.0,
                    f32::MIN_POSITIVE / 2.0,
                    f32::MAX,
                    f32::MIN,
                    f32::NAN,
                    f32::INFINITY,
                    1.0,
                ][v as usize % 8];
                let s = p.m.expected();
                p.push(s, x);
                Some(())
            })(),
        };
        if ok.is_none() {
            break;
        }
        p.check(false);
    }
    p.check(true);
}

/// The property: see the module documentation.
pub fn check(data: &[u8]) {
    run::<16>(data, 64);
    run::<WINDOW_LEN>(data, 1024);
}
