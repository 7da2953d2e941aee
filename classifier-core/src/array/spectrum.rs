//! The amplitude spectrum of one decimated channel: [`ARRAY_BLOCKS`] block averages, so
//! 512 points with the full window's bin spacing `1 / (WINDOW_LEN DT)` up to the block
//! rate's Nyquist frequency 6.25, which covers the fit band `0 < f <= 5`.
//!
//! The same conventions as [`crate::spectrum`] (mean removed, rectangular taper, single-sided
//! `2|X_k|/N`, DC and Nyquist `|X_k|/N`), through microfft's `rfft_512` on every target, so
//! the host and the microcontroller get the same bits. The amplitudes overwrite the FFT
//! output in place (bin `k` reads only `2k` and `2k + 1`): 2 KiB in all.

use crate::config::{ARRAY_BLOCKS, ARRAY_DECIMATION, DT, F_MAX};

/// Amplitude bins: `k = 0..=ARRAY_BLOCKS / 2`.
pub const BLOCK_SPECTRUM_LEN: usize = ARRAY_BLOCKS / 2 + 1;

const _: () = assert!(ARRAY_BLOCKS == 512, "the FFT is microfft's rfft_512");

/// Bin spacing: the same as the full window's, since `ARRAY_BLOCKS * ARRAY_DECIMATION` is
/// the window length.
pub fn block_bin_width() -> f32 {
    1.0 / (ARRAY_BLOCKS as f32 * (ARRAY_DECIMATION as f32 * DT))
}

/// Last bin of the fit band `0 < f <= F_MAX`.
pub fn fit_band_end() -> usize {
    crate::spectrum::last_bin_at(F_MAX * ARRAY_BLOCKS as f32 * (ARRAY_DECIMATION as f32 * DT))
        .min(ARRAY_BLOCKS / 2)
}

/// Amplitude spectrum of one decimated channel.
#[derive(Clone, Debug)]
pub struct BlockSpectrum {
    buf: [f32; ARRAY_BLOCKS],
    mean: f32,
}

impl Default for BlockSpectrum {
    fn default() -> Self {
        Self::new()
    }
}

impl BlockSpectrum {
    /// All zero, to be filled by [`BlockSpectrum::recompute`].
    pub const fn new() -> Self {
        BlockSpectrum {
            buf: [0.0; ARRAY_BLOCKS],
            mean: 0.0,
        }
    }

    /// Computes the spectrum of `blocks` (finite, as an array window stores them; a
    /// non-finite value gives non-finite amplitudes, which the fit refuses).
    pub fn recompute(&mut self, blocks: &[f32; ARRAY_BLOCKS]) {
        let mean = crate::spectrum::mean(blocks);
        self.mean = mean;
        for (b, &x) in self.buf.iter_mut().zip(blocks) {
            *b = x - mean;
        }
        let _ = microfft::real::rfft_512(&mut self.buf);
        let n = ARRAY_BLOCKS as f32;
        let nyquist = self.buf[1];
        self.buf[0] = libm::fabsf(self.buf[0]) / n;
        for k in 1..ARRAY_BLOCKS / 2 {
            let (re, im) = (self.buf[2 * k], self.buf[2 * k + 1]);
            self.buf[k] = (2.0 / n) * crate::math::sqrtf(re * re + im * im);
        }
        self.buf[ARRAY_BLOCKS / 2] = libm::fabsf(nyquist) / n;
    }

    /// Amplitude of bin `k` at index `k`.
    pub fn amplitudes(&self) -> &[f32] {
        &self.buf[..BLOCK_SPECTRUM_LEN]
    }

    /// The mean removed before the FFT.
    pub fn mean(&self) -> f32 {
        self.mean
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use realfft::RealFftPlanner;

    /// Oracle: realfft's f64 spectrum of the same blocks, scaled the same way.
    #[test]
    fn matches_realfft_and_keeps_the_full_windows_bins() {
        assert_eq!(block_bin_width(), crate::spectrum::bin_width());
        assert_eq!(fit_band_end(), 204);
        let blocks: [f32; ARRAY_BLOCKS] = core::array::from_fn(|b| {
            let t = b as f32 * 0.08;
            0.4 + libm::cosf(2.0 * core::f32::consts::PI * 1.3 * t)
                + 0.3 * libm::sinf(2.0 * core::f32::consts::PI * 4.1 * t + 0.2)
        });
        let mut s = BlockSpectrum::new();
        s.recompute(&blocks);
        let mean = blocks.iter().map(|&x| x as f64).sum::<f64>() / ARRAY_BLOCKS as f64;
        let mut input: Vec<f64> = blocks.iter().map(|&x| x as f64 - mean).collect();
        let mut out = vec![realfft::num_complex::Complex::new(0.0, 0.0); ARRAY_BLOCKS / 2 + 1];
        RealFftPlanner::<f64>::new()
            .plan_fft_forward(ARRAY_BLOCKS)
            .process(&mut input, &mut out)
            .unwrap();
        for (k, (a, z)) in s.amplitudes().iter().zip(&out).enumerate() {
            let scale = if k == 0 || k == ARRAY_BLOCKS / 2 {
                1.0
            } else {
                2.0
            };
            let want = scale * z.norm() / ARRAY_BLOCKS as f64;
            assert!((*a as f64 - want).abs() < 2e-5, "bin {k}: {a} vs {want}");
        }
        // 1.3 is bin 53.2: the tallest bin near it carries most of the unit amplitude.
        let k = libm::roundf(1.3 / block_bin_width()) as usize;
        assert!(s.amplitudes()[k] > 0.6, "{}", s.amplitudes()[k]);
    }
}
