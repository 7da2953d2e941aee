//! The fundamental and second harmonic of every channel as complex amplitudes, on decimated
//! channels: the cross-channel part of the array features needs phases and amplitudes at two
//! known frequencies only, not whole spectra.
//!
//! Each channel's block averages of [`ARRAY_DECIMATION`] samples ([`super::window`]) are
//! correlated with Hann-weighted phasors of the block centres. The phasors are computed once
//! per window ([`Demodulator::tune`]) and shared by every channel, so a channel costs
//! `4 * ARRAY_BLOCKS` multiply-adds.
//!
//! The phasors turn by the same angle from block to block, so they are a rotation recurrence
//! (four multiplies and two adds a block), re-anchored at an exact `sincos` of the block's
//! angle every [`ANCHOR_BLOCKS`] blocks, which keeps the rounding a recurrence accumulates
//! within a few parts in a million. (On the Cortex-M4F, whose FPU has no double precision,
//! libm's `sincosf` and `cosf` cost about a thousand instructions each: a call per block made
//! `tune` 1.9M instructions.) The Hann weights do not depend on the frequency: a table
//! computed at compile time ([`HANN`]).

use crate::config::{ARRAY_BLOCKS, ARRAY_DECIMATION, DT};

/// A complex amplitude `(re, im)`, single-sided: a cosine of amplitude `a` at the tuned
/// frequency gives modulus `a` (up to the block average's small attenuation, the same for
/// every channel).
pub type Phasor = [f32; 2];

/// Blocks between two exact phasors of the recurrence.
pub const ANCHOR_BLOCKS: usize = 64;

const _: () = assert!(ARRAY_BLOCKS.is_multiple_of(ANCHOR_BLOCKS));

/// `cos(x)` for `0 <= x <= 2 pi`, in f64 at compile time: reduced to `|x| <= pi / 2` about the
/// nearest of 0, pi, 2 pi, then 14 terms of its Taylor series (error below 1e-16, so the f32
/// rounding of the result is libm's but for ties).
const fn cos_const(x: f64) -> f64 {
    let pi = core::f64::consts::PI;
    let (y, sign) = if x < 0.5 * pi {
        (x, 1.0)
    } else if x < 1.5 * pi {
        (x - pi, -1.0)
    } else {
        (x - 2.0 * pi, 1.0)
    };
    let (mut sum, mut term, mut n) = (1.0f64, 1.0f64, 1u32);
    while n <= 14 {
        term = -term * y * y / ((2 * n - 1) as f64 * (2 * n) as f64);
        sum += term;
        n += 1;
    }
    sign * sum
}

/// The Hann weight of every block centre, `0.5 - 0.5 cos(2 pi (b + 0.5) / ARRAY_BLOCKS)`.
pub const HANN: [f32; ARRAY_BLOCKS] = {
    let mut w = [0.0f32; ARRAY_BLOCKS];
    let mut b = 0;
    while b < ARRAY_BLOCKS {
        let x = 2.0 * core::f64::consts::PI * (b as f64 + 0.5) / ARRAY_BLOCKS as f64;
        w[b] = (0.5 - 0.5 * cos_const(x)) as f32;
        b += 1;
    }
    w
};

/// `2 / (sum of the Hann weights)`: the weights sum to `ARRAY_BLOCKS / 2` (the cosines cancel
/// over a period).
const HANN_NORM: f32 = 4.0 / ARRAY_BLOCKS as f32;

/// Phasors of the block centres at `f0` and `2 f0`, Hann-weighted.
#[derive(Clone, Debug)]
pub struct Demodulator {
    one: [Phasor; ARRAY_BLOCKS],
    two: [Phasor; ARRAY_BLOCKS],
}

impl Default for Demodulator {
    fn default() -> Self {
        Self::new()
    }
}

impl Demodulator {
    /// Untuned (all zero): [`Demodulator::tune`] before use.
    pub const fn new() -> Self {
        Demodulator {
            one: [[0.0; 2]; ARRAY_BLOCKS],
            two: [[0.0; 2]; ARRAY_BLOCKS],
        }
    }

    /// Prepares the phasors for fundamental `f0` (convective units).
    pub fn tune(&mut self, f0: f32) {
        let tau = 2.0 * core::f32::consts::PI;
        // The fraction of a cycle keeps each angle small, so f32 keeps its precision.
        let angle_at = |t: f32| {
            let cycles = f0 * t;
            -tau * (cycles - libm::floorf(cycles))
        };
        let (rs, rc) = libm::sincosf(angle_at(ARRAY_DECIMATION as f32 * DT));
        let (mut c, mut s) = (1.0f32, 0.0f32);
        let blocks = self.one.iter_mut().zip(&mut self.two).zip(&HANN);
        for (b, ((one, two), &w)) in blocks.enumerate() {
            if b % ANCHOR_BLOCKS == 0 {
                let t = ((b * ARRAY_DECIMATION) as f32 + 0.5 * (ARRAY_DECIMATION - 1) as f32) * DT;
                (s, c) = libm::sincosf(angle_at(t));
            } else {
                (c, s) = (c * rc - s * rs, s * rc + c * rs);
            }
            *one = [w * c, w * s];
            *two = [w * (c * c - s * s), w * 2.0 * s * c];
        }
    }

    /// The complex amplitudes of the block averages `blocks` (mean `mean` removed) at `f0`
    /// and `2 f0`.
    pub fn amplitudes(&self, blocks: &[f32; ARRAY_BLOCKS], mean: f32) -> (Phasor, Phasor) {
        let (mut a, mut b) = ([0.0f32; 2], [0.0f32; 2]);
        for ((&x, one), two) in blocks.iter().zip(&self.one).zip(&self.two) {
            let x = x - mean;
            a[0] += x * one[0];
            a[1] += x * one[1];
            b[0] += x * two[0];
            b[1] += x * two[1];
        }
        let n = HANN_NORM;
        ([a[0] * n, a[1] * n], [b[0] * n, b[1] * n])
    }
}

/// `|z|`.
pub fn modulus(z: Phasor) -> f32 {
    crate::math::sqrtf(z[0] * z[0] + z[1] * z[1])
}

/// `a conj(b) / |a conj(b)|` (the unit phase lag of `b` behind `a`), or 0 when either is 0.
pub fn unit_cross(a: Phasor, b: Phasor) -> Phasor {
    let z = [a[0] * b[0] + a[1] * b[1], a[1] * b[0] - a[0] * b[1]];
    let m = modulus(z);
    if m > 0.0 && m.is_finite() {
        [z[0] / m, z[1] / m]
    } else {
        [0.0, 0.0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::WINDOW_LEN;

    /// Oracle: the compile-time Hann table against f64 `cos` at run time, and its sum.
    #[test]
    fn hann_table_is_the_hann_window() {
        let mut sum = 0.0f64;
        for (b, &w) in HANN.iter().enumerate() {
            let x = 2.0 * core::f64::consts::PI * (b as f64 + 0.5) / ARRAY_BLOCKS as f64;
            let want = 0.5 - 0.5 * x.cos();
            assert!((w as f64 - want).abs() <= 6e-8, "block {b}: {w} vs {want}");
            sum += w as f64;
        }
        assert!((2.0 / sum - HANN_NORM as f64).abs() < 1e-9, "{sum}");
    }

    /// The recurrence stays on the exact phasors: within 3e-5 of f64 ones at every block (an
    /// f32 angle of ~20 cycles alone is good to ~1e-5 rad).
    #[test]
    fn recurrence_follows_the_exact_phasors() {
        let f0 = 1.2345f32;
        let mut d = Demodulator::new();
        d.tune(f0);
        for (b, &w) in HANN.iter().enumerate() {
            let t =
                ((b * ARRAY_DECIMATION) as f64 + 0.5 * (ARRAY_DECIMATION - 1) as f64) * DT as f64;
            let a = -2.0 * core::f64::consts::PI * f0 as f64 * t;
            let w = w as f64;
            assert!((d.one[b][0] as f64 - w * a.cos()).abs() < 3e-5, "block {b}");
            assert!((d.one[b][1] as f64 - w * a.sin()).abs() < 3e-5, "block {b}");
            assert!(
                (d.two[b][0] as f64 - w * (2.0 * a).cos()).abs() < 3e-5,
                "block {b}"
            );
            assert!(
                (d.two[b][1] as f64 - w * (2.0 * a).sin()).abs() < 3e-5,
                "block {b}"
            );
        }
    }

    /// Oracle: a sum of two cosines with known amplitudes and phases. The block average
    /// attenuates a line at f by sinc(f D dt) / sinc(f dt) (D = 8: 0.4% at f = 1).
    #[test]
    fn recovers_amplitude_and_phase_of_both_lines() {
        let f0 = 1.037f32;
        let (a1, p1, a2, p2) = (0.7f32, 0.4f32, 0.2f32, -1.1f32);
        let tau = 2.0 * core::f32::consts::PI;
        let x: [f32; WINDOW_LEN] = core::array::from_fn(|n| {
            let t = n as f32 * DT;
            0.3 + a1 * libm::cosf(tau * f0 * t + p1) + a2 * libm::cosf(2.0 * tau * f0 * t + p2)
        });
        let blocks: [f32; ARRAY_BLOCKS] = core::array::from_fn(|b| {
            x[b * ARRAY_DECIMATION..(b + 1) * ARRAY_DECIMATION]
                .iter()
                .sum::<f32>()
                / ARRAY_DECIMATION as f32
        });
        let mean = blocks.iter().sum::<f32>() / ARRAY_BLOCKS as f32;
        let mut d = Demodulator::new();
        d.tune(f0);
        let (one, two) = d.amplitudes(&blocks, mean);
        let attenuation = |f: f32| {
            let s = |y: f32| libm::sinf(core::f32::consts::PI * y) / (core::f32::consts::PI * y);
            s(f * ARRAY_DECIMATION as f32 * DT) / s(f * DT)
        };
        assert!(
            (modulus(one) - a1 * attenuation(f0)).abs() < 2e-3,
            "{one:?}"
        );
        assert!(
            (modulus(two) - a2 * attenuation(2.0 * f0)).abs() < 2e-3,
            "{two:?}"
        );
        // cos(wt + p) against e^{-iwt}: the phasor's angle is p.
        assert!((libm::atan2f(one[1], one[0]) - p1).abs() < 5e-3);
        assert!((libm::atan2f(two[1], two[0]) - p2).abs() < 5e-3);
    }
}
