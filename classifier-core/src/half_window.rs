//! The newest half of a window, seen through the whole window's feature code.
//!
//! A window that straddles a change from one wake to another is a mix of two wakes, which no
//! library entry is; its newest half holds only the new wake a half window sooner. Rather than a
//! second FFT size, a second fit band and second envelope segments, the newest `WINDOW_LEN / 2`
//! samples are extended to a whole window by their mirror image: `reverse(half) ++ half`. Every
//! feature then reads the half alone:
//! - the moments (skewness, kurtosis, standard deviation) are those of the half, since the
//!   extension holds each of its samples twice;
//! - the envelope segments of the extension are the half's segments twice (its length is a
//!   multiple of the segment lengths), so their coefficients of variation are the half's;
//! - the extension has no jump: it is continuous at the join and, read periodically, at its ends
//!   (its first and last samples are both the newest one), so its spectrum has no leakage from a
//!   step; a sinusoid's peak keeps its frequency and amplitude and is about twice as wide, as a
//!   half window's resolution is.
//!
//! A library of such windows answers which wake the newest half window holds.

use crate::config::WINDOW_LEN;

/// Samples of the newest half.
pub const HALF_LEN: usize = WINDOW_LEN / 2;

/// Writes `reverse(newest half of window) ++ newest half of window` into `out`.
pub fn mirror_newest_half(window: &[f32; WINDOW_LEN], out: &mut [f32; WINDOW_LEN]) {
    let (older, newer) = out.split_at_mut(HALF_LEN);
    let half = &window[HALF_LEN..];
    newer.copy_from_slice(half);
    for (o, x) in older.iter_mut().zip(half.iter().rev()) {
        *o = *x;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::DT;
    use crate::features::{FeatureSet, extract, moments};

    /// Cosines of every bin `k` with amplitudes `exp(-(f_k - mu)^2 / (2 sigma^2))`, each
    /// `cos(2 pi k (n - c) / N)` with `c` halfway between the two halves' joining samples: the
    /// window is symmetric about the join, so its mirrored newest half is the window itself.
    fn symmetric_gaussian_spectrum(mu: f64, sigma: f64) -> [f32; WINDOW_LEN] {
        let centre = HALF_LEN as f64 - 0.5;
        let n_len = WINDOW_LEN as f64;
        core::array::from_fn(|n| {
            (1..200)
                .map(|k| {
                    let f = k as f64 / (n_len * f64::from(DT));
                    let a = (-(f - mu).powi(2) / (2.0 * sigma * sigma)).exp();
                    a * (2.0 * core::f64::consts::PI * k as f64 * (n as f64 - centre) / n_len).cos()
                })
                .sum::<f64>() as f32
        })
    }

    #[test]
    fn the_extension_is_the_reversed_half_then_the_half() {
        let window: [f32; WINDOW_LEN] = core::array::from_fn(|n| n as f32);
        let mut out = [0.0; WINDOW_LEN];
        mirror_newest_half(&window, &mut out);
        assert_eq!(out[0], (WINDOW_LEN - 1) as f32);
        assert_eq!(out[HALF_LEN - 1], HALF_LEN as f32);
        assert_eq!(out[HALF_LEN], HALF_LEN as f32);
        assert_eq!(out[WINDOW_LEN - 1], (WINDOW_LEN - 1) as f32);
        assert!(
            out.windows(2)
                .take(HALF_LEN - 1)
                .all(|w| w[0] - w[1] == 1.0)
        );
    }

    #[test]
    fn a_window_symmetric_about_the_join_is_its_own_extension_and_keeps_its_fit() {
        let (mu, sigma) = (1.0, 0.12);
        let window = symmetric_gaussian_spectrum(mu, sigma);
        let mut out = [0.0; WINDOW_LEN];
        mirror_newest_half(&window, &mut out);
        for (a, b) in out.iter().zip(&window) {
            assert!((a - b).abs() < 1e-4, "{a} {b}");
        }
        let e = extract(&out, FeatureSet::Field).unwrap();
        assert!(
            (f64::from(e.fit.mu) - mu).abs() < 0.01 * mu,
            "mu {}",
            e.fit.mu
        );
        let s = f64::from(e.fit.sigma);
        assert!((s - sigma).abs() < 0.05 * sigma, "sigma {s}");
    }

    #[test]
    fn the_extensions_moments_are_the_newest_halfs() {
        // A skewed, non-periodic signal: a sharp positive pulse train with a drift.
        let window: [f32; WINDOW_LEN] = core::array::from_fn(|n| {
            let t = n as f32 * DT;
            libm::expf(4.0 * libm::cosf(2.0 * core::f32::consts::PI * 0.7 * t)) + 0.01 * t
        });
        let mut out = [0.0; WINDOW_LEN];
        mirror_newest_half(&window, &mut out);
        // Brute force over the half in f64.
        let half: Vec<f64> = window[HALF_LEN..].iter().map(|&x| f64::from(x)).collect();
        let n = half.len() as f64;
        let mean = half.iter().sum::<f64>() / n;
        let m2 = half.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        let m3 = half.iter().map(|x| (x - mean).powi(3)).sum::<f64>() / n;
        let m4 = half.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n;
        let m = moments(&out);
        assert!((f64::from(m.mean) - mean).abs() < 1e-4 * mean.abs());
        assert!((f64::from(m.std) - m2.sqrt()).abs() < 1e-3 * m2.sqrt());
        let skewness = m3 / m2.powf(1.5);
        let kurtosis = m4 / (m2 * m2);
        assert!((f64::from(m.skewness) - skewness).abs() < 1e-3 * skewness.abs());
        assert!((f64::from(m.kurtosis) - kurtosis).abs() < 1e-3 * kurtosis);
    }
}
