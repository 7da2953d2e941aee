//! The fundamental and second harmonic of every channel as complex amplitudes, on decimated
//! channels: the cross-channel part of the array features needs phases and amplitudes at two
//! known frequencies only, not whole spectra.
//!
//! Each channel's block averages of [`ARRAY_DECIMATION`] samples ([`super::window`]) are
//! correlated with Hann-weighted phasors of the block centres. The phasors are computed once
//! per window ([`Demodulator::tune`]) and shared by every channel, so a channel costs
//! `4 * ARRAY_BLOCKS` multiply-adds.

use crate::config::{ARRAY_BLOCKS, ARRAY_DECIMATION, DT};

/// A complex amplitude `(re, im)`, single-sided: a cosine of amplitude `a` at the tuned
/// frequency gives modulus `a` (up to the block average's small attenuation, the same for
/// every channel).
pub type Phasor = [f32; 2];

/// Phasors of the block centres at `f0` and `2 f0`, Hann-weighted.
#[derive(Clone, Debug)]
pub struct Demodulator {
    one: [Phasor; ARRAY_BLOCKS],
    two: [Phasor; ARRAY_BLOCKS],
    /// `2 / (sum of the Hann weights)`.
    norm: f32,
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
            norm: 0.0,
        }
    }

    /// Prepares the phasors for fundamental `f0` (convective units).
    pub fn tune(&mut self, f0: f32) {
        let mut weight_sum = 0.0f32;
        let tau = 2.0 * core::f32::consts::PI;
        for b in 0..ARRAY_BLOCKS {
            let w = 0.5 - 0.5 * libm::cosf(tau * (b as f32 + 0.5) / ARRAY_BLOCKS as f32);
            weight_sum += w;
            let t = ((b * ARRAY_DECIMATION) as f32 + 0.5 * (ARRAY_DECIMATION - 1) as f32) * DT;
            // The fraction of a cycle keeps the angle small, so f32 keeps its precision.
            let cycles = f0 * t;
            let angle = -tau * (cycles - libm::floorf(cycles));
            let (s, c) = libm::sincosf(angle);
            self.one[b] = [w * c, w * s];
            self.two[b] = [w * (c * c - s * s), w * 2.0 * s * c];
        }
        self.norm = if weight_sum > 0.0 {
            2.0 / weight_sum
        } else {
            0.0
        };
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
        let n = self.norm;
        ([a[0] * n, a[1] * n], [b[0] * n, b[1] * n])
    }
}

/// `|z|`.
pub fn modulus(z: Phasor) -> f32 {
    crate::math::sqrtf(z[0] * z[0] + z[1] * z[1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::WINDOW_LEN;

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
