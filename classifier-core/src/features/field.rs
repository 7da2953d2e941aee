//! The field feature set: descriptors that hold across the wake distances, strengths and sensor
//! noise a real sensor meets (beyond paper mode; paper and enhanced features are unchanged).
//!
//! Physics behind the design: the n-th harmonic of a wake passing at distance h decays like
//! `exp(-2 pi n h / L)`, so the amplitude `a` mostly measures the distance, not the regime.
//! What travels across distances is shape: ratios of harmonics (their logarithm is about linear
//! in h, so the *difference* of two successive log ratios is nearly independent of h),
//! the spectral concentration, and the standardized moments of U'. White sensor noise spreads
//! its power evenly up to the Nyquist frequency while a wake has none above ~`F_NOISE` (its
//! 25th harmonic at the closest h of 0.1 L is `exp(-5 pi)` ~ 1.5e-7 of the fundamental), so the
//! spectrum above `F_NOISE` measures the noise variance and the moments are corrected for it
//! (Gaussian noise adds `sigma_n^2` to the variance, nothing to the third moment and
//! `6 s^2 sigma_n^2 + 3 sigma_n^4` to the fourth).
//!
//! The contract is the one of the other sets: fixed size, no allocation, no panics, finite
//! outputs for every window with a successful Gaussian fit, libm for transcendental functions.
//!
//! [`candidates`] computes every descriptor that was tried; [`SELECTED`] names the ones the
//! library stores (chosen by greedy forward selection, see docs/results.md).

use super::Moments;
use crate::config::{F_MAX, WINDOW_LEN};
use crate::fit::GaussianFit;
use crate::spectrum::{Spectrum, Taper, band_end};

/// Number of candidate descriptors.
pub const CANDIDATES: usize = 16;

/// Names of the candidates, in order.
pub const CANDIDATE_NAMES: [&str; CANDIDATES] = [
    "mu",
    "rel_sigma",
    "ln_a",
    "ln_std",
    "abs_skewness",
    "kurtosis",
    "crest_neg",
    "crest_pos",
    "ln_h2_h1",
    "ln_h3_h2",
    "entropy",
    "rel_bandwidth",
    "harmonic_curvature",
    "concentration",
    "sub_fraction",
    "fundamental_fraction",
];

/// Indices into [`CANDIDATE_NAMES`] of the features a field library stores, in order.
pub const SELECTED: [usize; FIELD_DIM] = [0, 2, 8, 11, 13, 15, 4, 5, 6];

/// Weight of each stored feature in the kNN distance, on top of the library's standardization
/// (tuned with the selection; `mu` and the shape moments count most, the fundamental's share of
/// the variance least).
pub const WEIGHTS: [f32; FIELD_DIM] = [2.8, 2.0, 1.0, 1.4, 1.0, 0.35, 2.8, 2.8, 1.0];

/// Number of field features.
pub const FIELD_DIM: usize = 9;

/// Names of the stored features, in order.
pub const NAMES: [&str; FIELD_DIM] = {
    let mut n = [""; FIELD_DIM];
    let mut i = 0;
    while i < FIELD_DIM {
        n[i] = CANDIDATE_NAMES[SELECTED[i]];
        i += 1;
    }
    n
};

/// Taper of the spectrum the field set is computed from.
pub const TAPER: Taper = Taper::Rectangular;

/// Lower edge of the band that measures the sensor noise floor, U/c.
pub const F_NOISE: f32 = 25.0;

/// Half width, in bins, of the window a harmonic's peak is searched in.
const PEAK_HALF_WIDTH: usize = 3;

/// Keeps logarithms and ratios finite for a zero input.
const TINY: f32 = 1e-30;

/// The stored field features of a window.
pub fn field_features(m: &Moments, spectrum: &Spectrum, fit: &GaussianFit) -> [f32; FIELD_DIM] {
    let c = candidates(m, spectrum, fit);
    let mut out = [0.0f32; FIELD_DIM];
    for (o, &i) in out.iter_mut().zip(SELECTED.iter()) {
        *o = c.get(i).copied().unwrap_or(0.0);
    }
    out
}

/// Variance of white noise from the spectrum above [`F_NOISE`]: with single-sided amplitudes
/// `A_k = 2 |X_k| / N`, white noise of variance `v` has `E[A_k^2] = 4 v / N`.
pub fn noise_variance(spectrum: &Spectrum) -> f32 {
    let amp = spectrum.amplitudes();
    let first = band_end(F_NOISE).saturating_add(1);
    let last = WINDOW_LEN / 2 - 1; // the Nyquist bin has half the weight: left out
    let band = amp.get(first..=last).unwrap_or(&[]);
    if band.is_empty() {
        return 0.0;
    }
    let mut sum = 0.0f32;
    for &a in band {
        sum += a * a;
    }
    sum / band.len() as f32 * (WINDOW_LEN as f32 / 4.0)
}

/// Largest amplitude within [`PEAK_HALF_WIDTH`] bins of frequency `f`; 0 outside the spectrum.
fn peak_near(amp: &[f32], f: f32, df: f32) -> f32 {
    let centre = f / df;
    if !(centre.is_finite() && centre >= 1.0) {
        return 0.0;
    }
    let k = libm::roundf(centre) as usize;
    let lo = k.saturating_sub(PEAK_HALF_WIDTH).max(1);
    let hi = k.saturating_add(PEAK_HALF_WIDTH);
    amp.get(lo..=hi.min(amp.len().saturating_sub(1)))
        .unwrap_or(&[])
        .iter()
        .fold(0.0f32, |m, &a| if a > m { a } else { m })
}

/// Every candidate descriptor (see [`CANDIDATE_NAMES`]).
pub fn candidates(m: &Moments, spectrum: &Spectrum, fit: &GaussianFit) -> [f32; CANDIDATES] {
    let amp = spectrum.amplitudes();
    let df = spectrum.df();
    let last = band_end(F_MAX).min(amp.len().saturating_sub(1)).max(1);
    let band = amp.get(1..=last).unwrap_or(&[]);

    // Noise-corrected moments; the correction never removes more than 90% of the variance
    // (a window that is mostly noise keeps finite, if meaningless, shape statistics).
    let var = m.std * m.std;
    let noise = noise_variance(spectrum).min(0.9 * var);
    let s2 = (var - noise).max(TINY);
    let s = libm::sqrtf(s2);
    let m3 = m.skewness * var * m.std;
    let m4 = m.kurtosis * var * var;
    let skew = m3 / (s2 * s);
    let kurt = (m4 - 6.0 * s2 * noise - 3.0 * noise * noise) / (s2 * s2);

    let f1 = fit.mu.clamp(df, F_MAX);
    let a1 = peak_near(amp, f1, df).max(TINY);
    let a2 = peak_near(amp, 2.0 * f1, df).max(TINY);
    let a3 = peak_near(amp, 3.0 * f1, df).max(TINY);

    // Band powers above the noise floor, so the spectral shape does not flatten with noise.
    let floor = 4.0 * noise / WINDOW_LEN as f32;
    let (mut power, mut first, mut near, mut below) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
    for (i, &a) in band.iter().enumerate() {
        let p = (a * a - floor).max(0.0);
        let f = (i + 1) as f32 * df;
        power += p;
        first += p * f;
        if libm::fabsf(f - f1) <= PEAK_HALF_WIDTH as f32 * df {
            near += p;
        }
        if f < 0.75 * f1 {
            below += p;
        }
    }
    let power_safe = power.max(TINY);
    let centroid = first / power_safe;
    let (mut second, mut entropy) = (0.0f32, 0.0f32);
    for (i, &a) in band.iter().enumerate() {
        let p = (a * a - floor).max(0.0) / power_safe;
        let d = (i + 1) as f32 * df - centroid;
        second += p * d * d;
        if p > 0.0 {
            entropy -= p * libm::logf(p);
        }
    }
    let entropy = entropy / libm::logf(band.len().max(2) as f32);
    let crest = |x: f32| if x.is_finite() { x / s } else { 0.0 };

    let out = [
        fit.mu,
        fit.sigma / f1,
        libm::logf(fit.a.max(TINY)),
        libm::logf(s),
        libm::fabsf(skew),
        kurt,
        crest(m.mean - m.min),
        crest(m.max - m.mean),
        libm::logf(a2 / a1),
        libm::logf(a3 / a2),
        entropy,
        libm::sqrtf(second) / f1,
        libm::logf(a3 / a2) - libm::logf(a2 / a1),
        near / power_safe,
        below / power_safe,
        0.5 * a1 * a1 / s2,
    ];
    out.map(|x| if x.is_finite() { x } else { 0.0 })
}
