//! Single-sided amplitude spectrum of one window (conventions §9).
//!
//! Mean removal, an optional taper, an in-place real FFT, then `A_k = 2|X_k|/N`. The FFT is
//! microfft's `rfft_4096` on the host and [`crate::fft`] (the same operations, scheduled for the
//! Cortex-M4F: the same bits, its tests compare them) on the microcontroller. The
//! FFT packs the real Nyquist coefficient into the imaginary part of bin 0; it is unpacked here so
//! that `amplitudes()[N/2]` is the Nyquist amplitude. DC and Nyquist have no negative-frequency
//! twin, so they are scaled by `1/N`, not `2/N`: a cosine of amplitude 1 reads 1 in every bin.
//!
//! The amplitudes are written over the FFT output in the same buffer (bin `k` only reads
//! coefficients at index `2k`, `2k + 1`), so a spectrum costs one window of RAM, not two.

use crate::config::{DT, SPECTRUM_LEN, WINDOW_LEN};
#[cfg(target_arch = "arm")]
use crate::fft;

/// Weighting applied to the mean-removed window before the FFT.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[repr(u8)]
pub enum Taper {
    /// No taper: the paper's plain FFT.
    Rectangular = 0,
    /// Hann taper (less leakage; options beyond paper mode). Amplitudes are divided by the
    /// taper's mean (1/2) so a bin-centred cosine keeps amplitude 1.
    Hann = 1,
}

/// The spectrum could not be computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpectrumError {
    /// Sample `index` of the window is NaN or infinite.
    NonFinite {
        /// Position in the window.
        index: usize,
    },
}

impl core::fmt::Display for SpectrumError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SpectrumError::NonFinite { index } => write!(f, "window sample {index} is not finite"),
        }
    }
}

impl core::error::Error for SpectrumError {}

/// Amplitude spectrum of a `WINDOW_LEN` window.
#[derive(Clone, Debug)]
pub struct Spectrum {
    /// `buf[..SPECTRUM_LEN]` holds the amplitudes; the rest is FFT scratch.
    buf: [f32; WINDOW_LEN],
    mean: f32,
}

impl Default for Spectrum {
    fn default() -> Self {
        Self::new()
    }
}

impl Spectrum {
    /// An all-zero spectrum, to be filled by [`Spectrum::recompute`] (e.g. in a firmware
    /// `static`).
    pub const fn new() -> Self {
        Spectrum {
            buf: [0.0; WINDOW_LEN],
            mean: 0.0,
        }
    }

    /// Computes the spectrum of `window` (which it does not modify) in a new heap buffer: a host
    /// convenience over [`Spectrum::recompute`] that costs one 16 KiB allocation (returning the
    /// spectrum by value would put 16 KiB on the stack and copy it).
    #[cfg(any(test, feature = "std"))]
    pub fn compute(window: &[f32; WINDOW_LEN], taper: Taper) -> Result<Box<Self>, SpectrumError> {
        let mut s = Box::new(Spectrum::new());
        s.recompute(window, taper)?;
        Ok(s)
    }

    /// Computes the spectrum of `window` into this buffer (firmware keeps one spectrum in a
    /// static; no allocation, no stack buffer). On error the previous contents are lost.
    pub fn recompute(
        &mut self,
        window: &[f32; WINDOW_LEN],
        taper: Taper,
    ) -> Result<(), SpectrumError> {
        // NaN and Inf propagate into the sum, so one pass both averages and screens; only a bad
        // window pays for the search. (A finite window whose sum overflows is reported at 0.)
        let mean = mean(&window[..]);
        self.mean = mean;
        if !mean.is_finite() {
            let index = window.iter().position(|x| !x.is_finite()).unwrap_or(0);
            return Err(SpectrumError::NonFinite { index });
        }
        let buf = &mut self.buf;
        let step = core::f32::consts::PI / WINDOW_LEN as f32;
        // Periodic Hann: w_n = sin^2(pi n / N), mean exactly 1/2.
        let hann = |n: usize, x: f32| {
            let s = libm::sinf(step * n as f32);
            (x - mean) * 2.0 * s * s
        };
        // The same operations, so the same bits, on both paths (`fft`'s tests compare them).
        #[cfg(target_arch = "arm")]
        {
            match taper {
                Taper::Rectangular => fft::rfft(buf, window, |_, x| x - mean),
                Taper::Hann => fft::rfft(buf, window, hann),
            }
        }
        #[cfg(not(target_arch = "arm"))]
        {
            buf.copy_from_slice(window);
            match taper {
                Taper::Rectangular => buf.iter_mut().for_each(|b| *b -= mean),
                Taper::Hann => buf
                    .iter_mut()
                    .enumerate()
                    .for_each(|(n, b)| *b = hann(n, *b)),
            }
            let _ = microfft::real::rfft_4096(buf);
        }
        // In place: buf = [Re X_0, Re X_{N/2}, Re X_1, Im X_1, Re X_2, ...].
        let nyquist = buf[1];
        buf[0] = libm::fabsf(buf[0]) / WINDOW_LEN as f32;
        #[cfg(target_arch = "arm")]
        magnitudes_grouped(buf);
        #[cfg(not(target_arch = "arm"))]
        magnitudes(buf);
        buf[WINDOW_LEN / 2] = libm::fabsf(nyquist) / WINDOW_LEN as f32;
        // buf[SPECTRUM_LEN..] keeps FFT scratch: nothing reads it (not cleared, 2047 stores saved).
        Ok(())
    }

    /// Amplitude of bin `k` at index `k`, `k = 0..=N/2`.
    pub fn amplitudes(&self) -> &[f32] {
        &self.buf[..SPECTRUM_LEN]
    }

    /// Bin spacing `1 / (N dt)`.
    pub fn df(&self) -> f32 {
        bin_width()
    }

    /// Frequency of bin `k`.
    pub fn frequency(&self, k: usize) -> f32 {
        k as f32 * bin_width()
    }

    /// The mean that was removed before the FFT.
    pub fn mean(&self) -> f32 {
        self.mean
    }

    /// Bins `1..=floor(f_max / df)` (clamped to Nyquist): the fit band without DC.
    pub fn band(&self, f_max: f32) -> &[f32] {
        let last = band_end(f_max);
        &self.buf[1.min(last + 1)..=last]
    }
}

/// `buf[k] = 2 |X_k| / N` for `k = 1..N/2` from the FFT's `buf[2k], buf[2k + 1]`, in place
/// (bin `k` reads `2k, 2k + 1`, which no earlier bin writes).
///
/// `sqrt(re^2 + im^2)`, not hypot: `|X_k| <= N max|x|` cannot overflow f32 for any physical
/// signal, and hypot's rescaling costs a third of the spectrum's time.
#[cfg(any(test, not(target_arch = "arm")))]
#[inline(always)]
fn magnitudes(buf: &mut [f32; WINDOW_LEN]) {
    for k in 1..WINDOW_LEN / 2 {
        buf[k] = AMPLITUDE_SCALE * crate::math::sqrtf(power(buf, k));
    }
}

/// [`magnitudes`] four bins at a time: on the MCU one call takes four square roots (a call and
/// return cost as much as a `vsqrt.f32`); the host keeps the loop it vectorizes. The same
/// operations, so the same bits (the tests compare them). Bins `k..k+4` read `2k..2k+8` before
/// writing `k..k+4`, which no later group reads.
#[cfg(any(test, target_arch = "arm"))]
fn magnitudes_grouped(buf: &mut [f32; WINDOW_LEN]) {
    const GROUPS: usize = (WINDOW_LEN / 2 - 1) / 4;
    for g in 0..GROUPS {
        let k = 1 + 4 * g;
        let a = crate::math::sqrtf4([0, 1, 2, 3].map(|i| power(buf, k + i)));
        for (i, a) in a.into_iter().enumerate() {
            // A no-op mask (k + i < N/2) that drops the bounds check.
            buf[(k + i) & (WINDOW_LEN - 1)] = AMPLITUDE_SCALE * a;
        }
    }
    for k in 1 + 4 * GROUPS..WINDOW_LEN / 2 {
        buf[k] = AMPLITUDE_SCALE * crate::math::sqrtf(power(buf, k));
    }
}

/// `2 / N`: a bin's two-sided amplitude.
const AMPLITUDE_SCALE: f32 = 2.0 / WINDOW_LEN as f32;

/// `|X_k|^2` from the FFT's packed output.
#[inline(always)]
fn power(buf: &[f32; WINDOW_LEN], k: usize) -> f32 {
    // The masks are no-ops (2k + 1 < N) that let the compiler drop the bounds checks.
    let (re, im) = (
        buf[(2 * k) & (WINDOW_LEN - 1)],
        buf[(2 * k + 1) & (WINDOW_LEN - 1)],
    );
    re * re + im * im
}

/// `1 / (N dt)` for the configured window.
pub fn bin_width() -> f32 {
    1.0 / (WINDOW_LEN as f32 * DT)
}

/// Index of the last bin with `f_k <= f_max`, clamped to `N/2` (0 when `f_max < df`).
pub fn band_end(f_max: f32) -> usize {
    last_bin_at(f_max * WINDOW_LEN as f32 * DT).min(WINDOW_LEN / 2)
}

/// `floor(ratio)` for `ratio = f_max / df`: the last bin inside the band, 0 when the band holds
/// no bin (NaN, negative or below 1); saturates for huge ratios, so callers clamp.
pub fn last_bin_at(ratio: f32) -> usize {
    if ratio.is_nan() || ratio < 1.0 {
        0
    } else {
        // The ratio is a product or quotient of exact-ish decimals; nudge up so 204.8 floors to
        // 204, and 205.0 (if f_max were 5.004...) is not lost to rounding.
        libm::floorf(ratio * (1.0 + f32::EPSILON)) as usize
    }
}

/// Independent partial sums in the reductions: breaks the add-latency chain (and vectorizes on
/// the host) while the summation order stays fixed by the code, so every target gets the same
/// bits. It also cuts the rounding error of a 4096-term sum by about `LANES`.
pub(crate) const LANES: usize = 8;

/// Arithmetic mean in a fixed summation order (sample `i` goes to partial sum `i % LANES`):
/// bit-identical on every target.
pub(crate) fn mean(samples: &[f32]) -> f32 {
    let mut acc = [0.0f32; LANES];
    let (chunks, tail) = samples.as_chunks::<LANES>();
    // Two chunks per step (half the loop's own instructions on the MCU); each lane still adds
    // its samples in order.
    let (pairs, rest) = chunks.as_chunks::<2>();
    for [c0, c1] in pairs {
        for l in 0..LANES {
            acc[l] += c0[l];
        }
        for l in 0..LANES {
            acc[l] += c1[l];
        }
    }
    for c in rest {
        for l in 0..LANES {
            acc[l] += c[l];
        }
    }
    for (l, &x) in tail.iter().enumerate() {
        // `% LANES` is a no-op (a remainder is shorter than a chunk) that drops the bounds check.
        acc[l % LANES] += x;
    }
    let sum = acc.iter().fold(0.0f32, |s, &a| s + a);
    if samples.is_empty() {
        0.0
    } else {
        sum / samples.len() as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use realfft::RealFftPlanner;

    fn oracle_amplitudes(window: &[f32; WINDOW_LEN]) -> [f64; SPECTRUM_LEN] {
        let n = WINDOW_LEN;
        let mean = window.iter().map(|&x| x as f64).sum::<f64>() / n as f64;
        let mut input: Vec<f64> = window.iter().map(|&x| x as f64 - mean).collect();
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
        let mut out = fft.make_output_vec();
        fft.process(&mut input, &mut out).unwrap();
        let mut amp = [0.0; SPECTRUM_LEN];
        for (k, c) in out.iter().enumerate() {
            let s = if k == 0 || k == n / 2 { 1.0 } else { 2.0 };
            amp[k] = s * c.norm() / n as f64;
        }
        amp
    }

    #[test]
    fn matches_realfft_on_seeded_random_signals() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..4 {
            let mut w = [0.0f32; WINDOW_LEN];
            let offset: f32 = rng.random_range(-2.0..2.0);
            for x in &mut w {
                *x = offset + rng.random_range(-1.0..1.0);
            }
            let s = Spectrum::compute(&w, Taper::Rectangular).unwrap();
            let want = oracle_amplitudes(&w);
            // Bins of a white signal have amplitudes ~ 2/sqrt(N); the error is relative to the
            // spectrum's scale (the rms amplitude), since a bin that happens to be ~0 has no
            // meaningful relative error of its own.
            let rms = (want[1..].iter().map(|a| a * a).sum::<f64>() / want.len() as f64).sqrt();
            for (k, &got) in s.amplitudes().iter().enumerate().skip(1) {
                let got = got as f64;
                let err = (got - want[k]).abs() / want[k].max(rms);
                assert!(err <= 1e-5, "bin {k}: {got} vs {} (rel {err:e})", want[k]);
            }
            assert!(s.amplitudes()[0] < 1e-6);
        }
    }

    #[test]
    fn cosine_of_k_cycles_lands_in_bin_k_with_amplitude_one() {
        for k in [1usize, 37, 204, 1000, 2047, 2048] {
            let mut w = [0.0f32; WINDOW_LEN];
            for (n, x) in w.iter_mut().enumerate() {
                let phase =
                    2.0 * core::f64::consts::PI * (k * n % WINDOW_LEN) as f64 / WINDOW_LEN as f64;
                *x = 0.5 + phase.cos() as f32;
            }
            for taper in [Taper::Rectangular, Taper::Hann] {
                let s = Spectrum::compute(&w, taper).unwrap();
                let a = s.amplitudes();
                assert!((a[k] - 1.0).abs() < 1e-4, "k={k} {taper:?}: {}", a[k]);
                let leak = a.iter().enumerate().filter(|&(j, _)| j.abs_diff(k) > 1);
                for (j, &v) in leak {
                    assert!(v < 1e-4, "k={k} {taper:?}: bin {j} has {v}");
                }
                assert!((s.mean() - 0.5).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn grouped_magnitudes_equal_the_plain_loop() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        for round in 0..50 {
            let scale = 10f32.powi(rng.random_range(-25..20));
            let buf: [f32; WINDOW_LEN] =
                core::array::from_fn(|_| scale * rng.random_range(-1.0..1.0f32));
            let (mut a, mut b) = (buf, buf);
            magnitudes(&mut a);
            magnitudes_grouped(&mut b);
            for k in 0..SPECTRUM_LEN {
                assert_eq!(a[k].to_bits(), b[k].to_bits(), "round {round}, bin {k}");
            }
        }
    }

    #[test]
    fn band_and_frequencies() {
        let s = Spectrum::compute(&[1.0; WINDOW_LEN], Taper::Rectangular).unwrap();
        assert_eq!(band_end(5.0), 204);
        assert_eq!(s.band(5.0).len(), 204);
        assert_eq!(s.band(0.0).len(), 0);
        assert_eq!(band_end(f32::NAN), 0);
        assert_eq!(band_end(1e9), WINDOW_LEN / 2);
        assert!((s.frequency(41) - 41.0 / 40.96).abs() < 1e-6);
        assert!(s.amplitudes().iter().all(|&a| a == 0.0));
    }

    #[test]
    fn non_finite_sample_is_an_error() {
        let mut w = [0.0f32; WINDOW_LEN];
        w[17] = f32::NAN;
        assert_eq!(
            Spectrum::compute(&w, Taper::Rectangular).unwrap_err(),
            SpectrumError::NonFinite { index: 17 }
        );
        w[17] = 0.0;
        w[3] = f32::NEG_INFINITY;
        assert_eq!(
            Spectrum::compute(&w, Taper::Hann).unwrap_err(),
            SpectrumError::NonFinite { index: 3 }
        );
    }
}
