//! The 4096-point real FFT of the spectrum on the Cortex-M4F, computing exactly what microfft
//! 0.6's `rfft_4096` computes (which the host runs: its loops vectorize there), structured for
//! the microcontroller.
//!
//! microfft packs the 4096 samples into 2048 complex values, bit-reverses them, runs a recursive
//! radix-2 decimation-in-time FFT and splits the result into the real spectrum. Every output is
//! a fixed graph of f32 additions and multiplications, so any schedule of the same operations
//! on the same operands gives the same bits. This one:
//!
//! - writes the packed samples to their bit-reversed places while loading them (`RBIT`, no
//!   table, no swap pass);
//! - runs two radix-2 stages per pass over memory (radix 2^2: four values in registers, two
//!   butterfly stages), iterating over twiddle factors outside and blocks inside, so a twiddle
//!   is read from the table once per pass, not once per butterfly (the other order, for hosts,
//!   is tested too; the pass whose twiddles are constants runs blocks outside); where a block's
//!   quarters lie beyond a load's reach of one pointer, the blocks are walked from the column
//!   (`FromColumn`); columns `j` and `Q - j`, whose twiddles are the same table entries, are
//!   visited together (except in the Q = 256 pass, where two columns' addresses do not fit the
//!   registers);
//! - takes the twiddles from microfft's own sine table ([`table::SIN`]) and multiplies with
//!   microfft's formula `(w.re x.re - w.im x.im, w.re x.im + w.im x.re)`, rewritten only by
//!   exact identities: `a - (-b) = a + b` for table entries that are negated sines, and
//!   `W^(j + m/2) = -i W^j` (whose table entries are the same numbers, swapped and negated),
//!   which turns the second multiply of a radix-4 column into a swap of the first's parts;
//! - keeps microfft's `-i` twiddle as the multiply by `(0, -1)` it is there
//!   (`0 x.re + x.im`, not `x.im`): for finite values the two differ only in the sign of a zero,
//!   but `0 * inf` is NaN, and keeping it makes even a window that overflows give the same
//!   NaN/infinity pattern.
//!
//! The results equal microfft's bit for bit up to the signs of zeros (a rewritten `-(a + b)` is
//! `+0` where `(-a) + (-b)` is `-0`) and NaN payloads; neither reaches an amplitude, which is a
//! square root of a sum of squares (or an absolute value). The tests compare the bits with
//! microfft on random, structured and extreme windows.

mod table;

use table::SIN;

use crate::config::WINDOW_LEN;

/// Complex values, `[re, im]`, as microfft packs them (sample `2n` real, `2n + 1` imaginary).
type C = [f32; 2];

/// Complex points of the half-length FFT.
const HALF: usize = WINDOW_LEN / 2;
/// A quarter period of the sine table.
const QUARTER: usize = WINDOW_LEN / 4;
/// Twiddle index mask: every index used is below `QUARTER` (a no-op for the compiler to see).
const MASK: usize = QUARTER - 1;

const _: () = assert!(
    WINDOW_LEN == 4096,
    "the sine table is microfft's 4096-point table"
);
const _: () = assert!(SIN.len() == QUARTER);

/// Stores `f(n, samples[n])` for every sample, packed as complex values in bit-reversed order:
/// the input of [`rfft_bit_reversed`]. `f` sees samples in time order.
#[inline(always)]
pub fn load_bit_reversed(
    buf: &mut [f32; WINDOW_LEN],
    samples: &[f32; WINDOW_LEN],
    mut f: impl FnMut(usize, f32) -> f32,
) {
    let (z, _) = buf.as_chunks_mut::<2>();
    let (halves, _) = z.as_chunks_mut::<{ HALF / 2 }>();
    let [lo, hi] = halves else { return };
    // Two complex values per step: for an even n, bit-reversing n + 1 sets the top bit of the
    // reversal of n, so the pair lands at the same place in the two halves.
    let (quads, _) = samples.as_chunks::<4>();
    const SHIFT: u32 = usize::BITS - HALF.trailing_zeros();
    for (m, &[a, b, c, d]) in quads.iter().enumerate() {
        let n = 2 * m;
        // `reverse_bits` is one `RBIT`; the index is below HALF / 2 by construction.
        let r = (n.reverse_bits() >> SHIFT) & (HALF / 2 - 1);
        lo[r] = [f(2 * n, a), f(2 * n + 1, b)];
        hi[r] = [f(2 * n + 2, c), f(2 * n + 3, d)];
    }
}

/// microfft's `rfft_4096` of the samples [`load_bit_reversed`] stored: `buf` becomes
/// `[Re X_0, Re X_{N/2}, Re X_1, Im X_1, ..., Re X_{N/2-1}, Im X_{N/2-1}]`.
pub fn rfft_bit_reversed(buf: &mut [f32; WINDOW_LEN]) {
    let (z, _) = buf.as_chunks_mut::<2>();
    let Ok(z) = <&mut [C; HALF]>::try_from(z) else {
        return;
    };
    transform::<{ cfg!(target_arch = "arm") }>(z);
}

/// microfft's `rfft_4096` of `f(n, samples[n])`: [`load_bit_reversed`] and
/// [`rfft_bit_reversed`] with the load and the first pass (stages 2 and 4) fused, so the first
/// pass costs no loads and stores of its own. The four values of a first-pass block at
/// `4i + r` come from samples pairs `rbit(4i) + rbit(r)` (`rbit(r)` = 0, 1024, 512, 1536 for
/// `r` = 0..4), so they are loaded from four quarters of the window at one offset.
pub fn rfft(
    buf: &mut [f32; WINDOW_LEN],
    samples: &[f32; WINDOW_LEN],
    mut f: impl FnMut(usize, f32) -> f32,
) {
    const Q: usize = HALF / 4;
    const SHIFT: u32 = usize::BITS - HALF.trailing_zeros();
    let (z, _) = buf.as_chunks_mut::<2>();
    let (blocks, _) = z.as_chunks_mut::<4>();
    // Each quarter of the window as pairs of complex values (sample pairs m, m + 1, m even).
    let (quads, _) = samples.as_chunks::<4>();
    let (quarters, _) = quads.as_chunks::<{ Q / 2 }>();
    let [q0, q1, q2, q3] = quarters else { return };
    // Blocks i and i + HALF/8 together: the top bit of i reverses to the lowest bit of m, so
    // the second block reads the sample pairs next to the first's (offsets from the same four
    // addresses).
    let (lower, upper) = blocks.split_at_mut(blocks.len() / 2);
    for (i, (lo, hi)) in lower.iter_mut().zip(upper.iter_mut()).enumerate() {
        // m / 2 for the even m of block i, below Q / 2 by construction (the mask says so).
        let h = ((4 * i).reverse_bits() >> (SHIFT + 1)) & (Q / 2 - 1);
        let (a, b, c, d) = (q0[h], q2[h], q1[h], q3[h]);
        for (half, block) in [(0, lo), (1, hi)] {
            let m = 2 * h + half;
            let (n0, n1, n2, n3) = (m, m + 2 * Q, m + Q, m + 3 * Q);
            let k = 2 * half;
            let a = [f(2 * n0, a[k]), f(2 * n0 + 1, a[k + 1])];
            let b = [f(2 * n1, b[k]), f(2 * n1 + 1, b[k + 1])];
            let c = [f(2 * n2, c[k]), f(2 * n2 + 1, c[k + 1])];
            let d = [f(2 * n3, d[k]), f(2 * n3 + 1, d[k + 1])];
            // radix4_pass::<1>: column 0 with twiddles (One, One, MinusI).
            let (a1, b1) = (add(a, b), sub(a, b));
            let (c1, d1) = (add(c, d), sub(c, d));
            let y = MinusI.mul(d1);
            *block = [add(a1, c1), add(b1, y), sub(a1, c1), sub(b1, y)];
        }
    }
    let Ok(z) = <&mut [C; HALF]>::try_from(z) else {
        return;
    };
    after_first_pass::<{ cfg!(target_arch = "arm") }>(z);
}

/// [`rfft_bit_reversed`] with the loop order of the radix-4 passes chosen (see
/// [`radix4_pass`]); the tests run both.
fn transform<const COLUMNS_OUTSIDE: bool>(z: &mut [C; HALF]) {
    radix4_pass::<1, COLUMNS_OUTSIDE>(z);
    after_first_pass::<COLUMNS_OUTSIDE>(z);
}

/// Everything after the first radix-4 pass.
fn after_first_pass<const COLUMNS_OUTSIDE: bool>(z: &mut [C; HALF]) {
    radix4_pass::<4, false>(z);
    radix4_pass::<16, COLUMNS_OUTSIDE>(z);
    if COLUMNS_OUTSIDE {
        columns::<64, _>(&mut FromColumn::<64, { 3 * 64 + 1 }>(z));
        columns_unpaired::<256, _>(&mut FromColumn::<256, { 3 * 256 + 1 }>(z));
    } else {
        radix4_pass::<64, false>(z);
        radix4_pass::<256, false>(z);
    }
    last_stage_and_split(z);
}

/// A twiddle factor as microfft applies it to `x`.
trait Twiddle: Copy {
    fn mul(self, x: C) -> C;
}

/// `k = 0`: microfft adds and subtracts without a multiply.
#[derive(Clone, Copy)]
struct One;

/// `k = m/2`: microfft's `x * (0, -1)`.
#[derive(Clone, Copy)]
struct MinusI;

/// `0 < k < m/2`: `w = (cos, -sin)` of angle `2 pi s / N`, given as `(cos, sin)` table entries.
#[derive(Clone, Copy)]
struct Low(f32, f32);

/// `m/2 < k < m`: `w = -i (cos, -sin)`, microfft's `(-sin, -cos)` from the same entries.
#[derive(Clone, Copy)]
struct High(f32, f32);

impl Twiddle for One {
    #[inline(always)]
    fn mul(self, x: C) -> C {
        x
    }
}

impl Twiddle for MinusI {
    #[inline(always)]
    fn mul(self, [re, im]: C) -> C {
        // (re 0 - im (-1), re (-1) + im 0)
        [0.0 * re + im, 0.0 * im - re]
    }
}

impl Twiddle for Low {
    #[inline(always)]
    fn mul(self, [re, im]: C) -> C {
        let Low(c, s) = self;
        // (c re - (-s) im, c im + (-s) re)
        [c * re + s * im, c * im - s * re]
    }
}

impl Twiddle for High {
    #[inline(always)]
    fn mul(self, [re, im]: C) -> C {
        let High(c, s) = self;
        // ((-s) re - (-c) im, (-s) im + (-c) re) = (c im - s re, -(s im + c re))
        [c * im - s * re, -(c * re + s * im)]
    }
}

/// `(cos, sin)` of angle `2 pi s / N` for `0 < s < N/4`.
#[inline(always)]
fn low(s: usize) -> Low {
    Low(SIN[(QUARTER - s) & MASK], SIN[s & MASK])
}

#[inline(always)]
fn add([a, b]: C, [c, d]: C) -> C {
    [a + c, b + d]
}

#[inline(always)]
fn sub([a, b]: C, [c, d]: C) -> C {
    [a - c, b - d]
}

/// Stages of size `2Q` and `4Q`. In a block of `4Q` values the quarters `a, b, c, d` at column
/// `j` take part in the butterflies `(a, b)`, `(c, d)` (twiddle `W_2Q^j`), then `(a, c)`
/// (`W_4Q^j`) and `(b, d)` (`W_4Q^(j+Q) = -i W_4Q^j`). `COLUMNS_OUTSIDE`: columns in the outer
/// loop, so each twiddle is read once per pass (the M4F, where loads are instructions);
/// otherwise blocks outside and contiguous columns inside (the host, where that order is
/// faster). Same operations either way, so the same bits.
#[inline(always)]
fn radix4_pass<const Q: usize, const COLUMNS_OUTSIDE: bool>(z: &mut [C; HALF]) {
    let (quarters, _) = z.as_chunks_mut::<Q>();
    if COLUMNS_OUTSIDE {
        columns::<Q, _>(&mut AllBlocks(quarters));
    } else {
        for block in quarters.chunks_exact_mut(4) {
            columns::<Q, _>(&mut AllBlocks(block));
        }
    }
}

/// Visits the columns `j = 0..Q` of a radix-4 pass with their twiddles.
#[inline(always)]
fn columns<const Q: usize, V: Visit<Q>>(v: &mut V) {
    v.column(0, One, One, MinusI);
    if Q == 1 {
        return;
    }
    let (step1, step2) = (2 * QUARTER / Q, QUARTER / Q);
    for j in 1..Q / 2 {
        let Low(c1, s1) = low(j * step1);
        let Low(c2, s2) = low(j * step2);
        v.column(j, Low(c1, s1), Low(c2, s2), High(c2, s2));
        // Column Q - j: its angles are a quarter period minus those of column j, so its table
        // entries are the same four numbers, swapped (read once for both columns).
        v.column(Q - j, High(s1, c1), Low(s2, c2), High(s2, c2));
    }
    let w2 = low(Q / 2 * step2);
    v.column(Q / 2, MinusI, w2, High(w2.0, w2.1));
}

/// [`columns`] one column at a time (columns `j` and `Q - j` read their table entries each):
/// for the Q = 256 pass, whose two sets of eight far-apart addresses per column pair do not fit
/// the registers.
#[inline(always)]
fn columns_unpaired<const Q: usize, V: Visit<Q>>(v: &mut V) {
    v.column(0, One, One, MinusI);
    let (step1, step2) = (2 * QUARTER / Q, QUARTER / Q);
    for j in 1..Q / 2 {
        let w2 = low(j * step2);
        v.column(j, low(j * step1), w2, High(w2.0, w2.1));
    }
    let w2 = low(Q / 2 * step2);
    v.column(Q / 2, MinusI, w2, High(w2.0, w2.1));
    for j in Q / 2 + 1..Q {
        let Low(c1, s1) = low((Q - j) * step1);
        let Low(c2, s2) = low((Q - j) * step2);
        v.column(j, High(s1, c1), Low(s2, c2), High(s2, c2));
    }
}

trait Visit<const Q: usize> {
    fn column<T1: Twiddle, T2: Twiddle, T3: Twiddle>(&mut self, j: usize, w1: T1, w2: T2, w3: T3);
}

/// Blocks of four quarters (`[a, b, c, d]` each).
struct AllBlocks<'a, const Q: usize>(&'a mut [[C; Q]]);

impl<const Q: usize> Visit<Q> for AllBlocks<'_, Q> {
    /// Column `j` of every block.
    #[inline(always)]
    fn column<T1: Twiddle, T2: Twiddle, T3: Twiddle>(&mut self, j: usize, w1: T1, w2: T2, w3: T3) {
        let j = j & (Q - 1);
        for block in self.0.chunks_exact_mut(4) {
            let [a, b, c, d] = block else { continue };
            radix4(&mut a[j], &mut b[j], &mut c[j], &mut d[j], w1, w2, w3);
        }
    }
}

/// Every block's column `j`, for quarters too far apart for one pointer and a load's offset
/// (up to 1020 bytes) to reach: the blocks are walked from a slice that starts at column `j`,
/// so one pointer steps from block to block and the quarters are constant offsets from it
/// (`R = 3Q + 1` values from the start of the last, shorter block; stable Rust cannot compute
/// it from `Q` in a const generic).
struct FromColumn<'a, const Q: usize, const R: usize>(&'a mut [C; HALF]);

impl<const Q: usize, const R: usize> Visit<Q> for FromColumn<'_, Q, R> {
    #[inline(always)]
    fn column<T1: Twiddle, T2: Twiddle, T3: Twiddle>(&mut self, j: usize, w1: T1, w2: T2, w3: T3) {
        const { assert!(R == 3 * Q + 1) };
        let at = |x: &mut [C]| {
            if let Some((x, _)) = x.split_first_chunk_mut::<R>() {
                let (mut a, mut b, mut c, mut d) = (x[0], x[Q], x[2 * Q], x[3 * Q]);
                radix4(&mut a, &mut b, &mut c, &mut d, w1, w2, w3);
                (x[0], x[Q], x[2 * Q], x[3 * Q]) = (a, b, c, d);
            }
        };
        // All blocks but the last are whole chunks of the slice; the last is shorter by j
        // values (it still holds the column). Both lengths are constants for the compiler.
        let (whole, last) = self.0[j & (Q - 1)..].split_at_mut(HALF - 4 * Q);
        for x in whole.chunks_exact_mut(4 * Q) {
            at(x);
        }
        at(last);
    }
}

/// One radix-4 butterfly of a pass: the quarters' values at one column, with its twiddles.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn radix4(
    a: &mut C,
    b: &mut C,
    c: &mut C,
    d: &mut C,
    w1: impl Twiddle,
    w2: impl Twiddle,
    w3: impl Twiddle,
) {
    let y = w1.mul(*b);
    let (a1, b1) = (add(*a, y), sub(*a, y));
    let y = w1.mul(*d);
    let (c1, d1) = (add(*c, y), sub(*c, y));
    let y = w2.mul(c1);
    (*a, *c) = (add(a1, y), sub(a1, y));
    let y = w3.mul(d1);
    (*b, *d) = (add(b1, y), sub(b1, y));
}

/// The last stage (size `HALF`: butterflies `(k, k + HALF/2)`, twiddle `W_HALF^k`) and
/// microfft's `recombine` (the half-length transform of the packed samples to the real
/// transform: pairs `(k, HALF - k)`, twiddle `(cos, -sin)` of angle `2 pi k / N`) in one pass:
/// the values `k, HALF/2 - k, HALF/2 + k, HALF - k` meet in both, so each group of four is
/// loaded and stored once, and its four twiddle parts are two pairs of table entries.
fn last_stage_and_split(z: &mut [C; HALF]) {
    const H: usize = HALF / 2;
    const U: usize = H / 2;
    let (halves, _) = z.as_chunks_mut::<H>();
    let [lo, hi] = halves else { return };
    // k = 0: butterfly (0, H), then the DC/Nyquist value and the conjugated middle bin.
    butterfly(&mut lo[0], &mut hi[0], One);
    let [re0, im0] = lo[0];
    lo[0] = [re0 + im0, re0 - im0];
    hi[0][1] = -hi[0][1];
    // k = U: butterfly (U, H + U) with twiddle -i, then recombine pair (U, HALF - U).
    butterfly(&mut lo[U], &mut hi[U], MinusI);
    split_pair(&mut lo[U], &mut hi[U], SIN[U], -SIN[U]);
    let (lo_a, lo_b) = lo.split_at_mut(U + 1);
    let (hi_a, hi_b) = hi.split_at_mut(U + 1);
    let lo_pairs = lo_a.iter_mut().skip(1).zip(lo_b.iter_mut().rev());
    let hi_pairs = hi_a.iter_mut().skip(1).zip(hi_b.iter_mut().rev());
    // For k = 1..U: (cos, sin) at table index k (sines up the table, cosines down) and at 2k
    // (the first entry of each pair of entries), walked by pointers rather than indexed.
    let w1 = SIN[QUARTER - U + 1..].iter().rev().zip(&SIN[1..U]);
    let (pairs, _) = SIN.as_chunks::<2>();
    let w2 = pairs[1..U].iter().rev().zip(&pairs[1..U]);
    let twiddles = w1.zip(w2);
    for (((ra, rb), (rc, rd)), ((&c1, &s1), ([c2, _], [s2, _]))) in
        lo_pairs.zip(hi_pairs).zip(twiddles)
    {
        // a = z[k], b = z[H - k], c = z[H + k], d = z[HALF - k]. Copied into locals: the
        // compiler cannot tell that the four references never alias, and would store and
        // reload every value between the butterflies and the split.
        let (mut a, mut b, mut c, mut d) = (*ra, *rb, *rc, *rd);
        butterfly(&mut a, &mut c, Low(*c2, *s2));
        // H - k is in the upper half of the stage: -i times the twiddle of angle 2(H - k) - H.
        butterfly(&mut b, &mut d, High(*s2, *c2));
        split_pair(&mut a, &mut d, c1, -s1);
        split_pair(&mut b, &mut c, s1, -c1);
        (*ra, *rb, *rc, *rd) = (a, b, c, d);
    }
}

/// One pair of microfft's `recombine`, its expressions verbatim (`tw = (tw_re, tw_im)`).
#[inline(always)]
fn split_pair(xk: &mut C, xnk: &mut C, tw_re: f32, tw_im: f32) {
    let (sum_re, sum_im) = ((xk[0] + xnk[0]) / 2.0, (xk[1] + xnk[1]) / 2.0);
    let (diff_re, diff_im) = ((xk[0] - xnk[0]) / 2.0, (xk[1] - xnk[1]) / 2.0);
    *xk = [
        sum_re + tw_re * sum_im + tw_im * diff_re,
        diff_im + tw_im * sum_im - tw_re * diff_re,
    ];
    *xnk = [
        sum_re - tw_re * sum_im - tw_im * diff_re,
        -diff_im + tw_im * sum_im - tw_re * diff_re,
    ];
}

#[inline(always)]
fn butterfly(x: &mut C, y: &mut C, w: impl Twiddle) {
    let t = w.mul(*y);
    (*x, *y) = (add(*x, t), sub(*x, t));
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Both loop orders (the M4F's and the host's); they must agree bit for bit.
    fn ours(samples: &[f32; WINDOW_LEN]) -> Box<[f32; WINDOW_LEN]> {
        let run = |columns_outside: bool| {
            let mut buf = Box::new([0.0f32; WINDOW_LEN]);
            load_bit_reversed(&mut buf, samples, |_, x| x);
            let (z, _) = buf.as_chunks_mut::<2>();
            let z = <&mut [C; HALF]>::try_from(z).unwrap();
            if columns_outside {
                transform::<true>(z);
            } else {
                transform::<false>(z);
            }
            buf
        };
        let (a, b) = (run(true), run(false));
        for (x, y) in a.iter().zip(b.iter()) {
            assert!(
                x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                "{x} vs {y}"
            );
        }
        let mut c = Box::new([0.0f32; WINDOW_LEN]);
        load_bit_reversed(&mut c, samples, |_, x| x);
        rfft_bit_reversed(&mut c);
        let mut fused = Box::new([0.0f32; WINDOW_LEN]);
        rfft(&mut fused, samples, |_, x| x);
        for other in [&c, &fused] {
            assert!(
                other
                    .iter()
                    .zip(a.iter())
                    .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
            );
        }
        a
    }

    fn microfft(samples: &[f32; WINDOW_LEN]) -> Box<[f32; WINDOW_LEN]> {
        let mut buf = Box::new(*samples);
        let _ = microfft::real::rfft_4096(&mut buf);
        buf
    }

    /// Same bits, except that a zero may differ in sign and a NaN in payload.
    fn assert_same(samples: &[f32; WINDOW_LEN], what: &str) {
        let (a, b) = (ours(samples), microfft(samples));
        for (i, (&x, &y)) in a.iter().zip(b.iter()).enumerate() {
            let same =
                x.to_bits() == y.to_bits() || (x == 0.0 && y == 0.0) || (x.is_nan() && y.is_nan());
            assert!(
                same,
                "{what}: output {i}: {x:e} ({:#x}) vs microfft {y:e} ({:#x})",
                x.to_bits(),
                y.to_bits()
            );
        }
    }

    #[test]
    fn equals_microfft_on_seeded_random_windows() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        for round in 0..200 {
            let scale = 10f32.powi(rng.random_range(-30..30));
            let mut w = [0.0f32; WINDOW_LEN];
            for x in &mut w {
                *x = scale * rng.random_range(-1.0..1.0);
            }
            assert_same(&w, &format!("round {round}"));
        }
    }

    #[test]
    fn equals_microfft_on_structured_and_extreme_windows() {
        let mut cases: Vec<(String, Box<[f32; WINDOW_LEN]>)> = Vec::new();
        let mut add = |name: &str, f: &dyn Fn(usize) -> f32| {
            let mut w = Box::new([0.0f32; WINDOW_LEN]);
            for (n, x) in w.iter_mut().enumerate() {
                *x = f(n);
            }
            cases.push((name.to_string(), w));
        };
        add("zeros", &|_| 0.0);
        add("negative zeros", &|_| -0.0);
        add("ones", &|_| 1.0);
        add("impulse", &|n| f32::from(n == 0));
        add("late impulse", &|n| f32::from(n == 4093));
        add("nyquist", &|n| if n % 2 == 0 { 1.0 } else { -1.0 });
        for k in [1usize, 2, 3, 512, 1024, 2047, 2048] {
            add(&format!("cosine {k}"), &move |n| {
                (2.0 * core::f64::consts::PI * (k * n % WINDOW_LEN) as f64 / WINDOW_LEN as f64)
                    .cos() as f32
            });
        }
        add("huge", &|n| if n % 3 == 0 { 3e38 } else { -1e38 });
        add("overflowing", &|n| {
            if n % 16 < 8 { f32::MAX } else { -f32::MAX }
        });
        add("tiny", &|n| (n % 7) as f32 * 1e-44);
        add("infinity", &|n| if n == 100 { f32::INFINITY } else { 1.0 });
        add("nan", &|n| if n == 7 { f32::NAN } else { 0.5 });
        for (name, w) in &cases {
            assert_same(w, name);
        }
    }

    #[test]
    fn equals_microfft_on_the_shipped_windows() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/firmware/windows");
        let mut seen = 0;
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            // The single-sensor windows only (`array/` holds the lateral line's).
            if path.extension().is_none_or(|e| e != "csv") {
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap();
            let mut w = [0.0f32; WINDOW_LEN];
            crate::csv::parse_window(&text, &mut w).unwrap();
            let mean = crate::spectrum::mean(&w);
            let mut centred = [0.0f32; WINDOW_LEN];
            for (c, &x) in centred.iter_mut().zip(w.iter()) {
                *c = x - mean;
            }
            assert_same(&centred, &path.display().to_string());
            seen += 1;
        }
        assert!(seen >= 5, "{seen} windows in {dir}");
    }

    #[test]
    fn table_is_the_sine() {
        for (s, &v) in SIN.iter().enumerate() {
            let want = (2.0 * core::f64::consts::PI * s as f64 / WINDOW_LEN as f64).sin();
            assert!((v as f64 - want).abs() <= 6e-8, "SIN[{s}] = {v} vs {want}");
        }
    }
}
