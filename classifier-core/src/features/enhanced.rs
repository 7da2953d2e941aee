//! The enhanced feature set (beyond paper mode; conventions §9 keeps paper mode unchanged).
//!
//! The contract this file keeps: fixed size ([`ENHANCED_DIM`] <= `MAX_FEATURES`),
//! no allocation, no panics, finite outputs for every window that has a successful Gaussian fit (the
//! moments are computed overflow-safe; should a feature still be non-finite the kNN rejects it),
//! libm for transcendental functions (so host and Cortex-M4F agree bit for bit).
//!
//! Inputs are the spectrum (with [`TAPER`]), its Gaussian fit and the window's [`Moments`]: on the
//! microcontroller the only buffers are the sample ring and the spectrum, so there is no
//! time-ordered window here; time-domain shape comes through `Moments` (min, max, moments).
//!
//! The features are raw descriptors; the library header's `Scaling` standardizes them (z-scores
//! from the library entries) before the Euclidean kNN distance, so their units do not matter.
//!
//! Tuned by the accuracy study (`sim-publisher evaluate --mode enhanced`; method and
//! numbers in docs/results.md). Greedy forward selection (kNN, k = 5, 1000-entry library, a
//! validation seed distinct from both the library and the reported test seed) over the first
//! design plus crest factors and a fit-free frequency showed that the time-domain shape of U'
//! separates the 2P regimes best, and that harmonic ratios, peak count, `ln sigma`, centroid,
//! band power fraction and the positive crest only added noise to the distance. Kept, index:
//! meaning
//! 0. `ln a` — log peak amplitude of the fit (the wake strength spans decades)
//! 1. `mu` — fitted centre frequency
//! 2. spectral bandwidth: power-weighted standard deviation of f over the fit band
//! 3. normalised spectral entropy of the power in the band (0 = one line, 1 = white)
//! 4. `(mean - min) / std` — crest of the negative excursions of U'
//! 5. `|skewness|` of U' — the sign is the vK/rvK rule's business; both 2S streets share a vote
//!    class, so a signed value would split that class in two
//! 6. kurtosis of U'
//! 7. `ln std(U')`

use super::Moments;
use crate::config::F_MAX;
use crate::fit::GaussianFit;
use crate::spectrum::{Spectrum, Taper, band_end};

/// Number of enhanced features.
pub const ENHANCED_DIM: usize = 8;

/// Short names of the features, in order (CSV headers, plots).
pub const NAMES: [&str; ENHANCED_DIM] = [
    "ln_a",
    "mu",
    "bandwidth",
    "entropy",
    "crest_neg",
    "abs_skewness",
    "kurtosis",
    "ln_std",
];

/// Taper of the spectrum the enhanced set (and its Gaussian fit) is computed from.
pub const TAPER: Taper = Taper::Rectangular;

/// Keeps logarithms finite for a zero input.
const TINY: f32 = 1e-30;

/// The enhanced features of a window with statistics `m`, spectrum (with [`TAPER`]) and fit.
pub fn enhanced_features(
    m: &Moments,
    spectrum: &Spectrum,
    fit: &GaussianFit,
) -> [f32; ENHANCED_DIM] {
    let amp = spectrum.amplitudes();
    let df = spectrum.df();
    // The spectrum always has SPECTRUM_LEN bins; `get` keeps this free of a panic path anyway.
    let last = band_end(F_MAX).min(amp.len().saturating_sub(1)).max(1);
    let band = amp.get(1..=last).unwrap_or(&[]);

    let (mut power, mut first) = (0.0f32, 0.0f32);
    for (i, &a) in band.iter().enumerate() {
        let p = a * a;
        power += p;
        first += p * (i + 1) as f32 * df;
    }
    let power_safe = power.max(TINY);
    let centroid = first / power_safe;
    let (mut second, mut entropy) = (0.0f32, 0.0f32);
    for (i, &a) in band.iter().enumerate() {
        let p = a * a / power_safe;
        let d = (i + 1) as f32 * df - centroid;
        second += p * d * d;
        if p > 0.0 {
            entropy -= p * libm::logf(p);
        }
    }
    let entropy = entropy / libm::logf(band.len().max(2) as f32);

    // Crest of the negative excursions (rvK-like troughs, O1's close passes).
    let crest_lo = if m.min.is_finite() {
        (m.mean - m.min) / m.std.max(TINY)
    } else {
        0.0
    };

    [
        libm::logf(fit.a.max(TINY)),
        fit.mu,
        crate::math::sqrtf(second),
        entropy,
        crest_lo,
        libm::fabsf(m.skewness),
        m.kurtosis,
        libm::logf(m.std.max(TINY)),
    ]
}

#[cfg(test)]
mod tests {
    use crate::config::{DT, WINDOW_LEN};
    use crate::features::{FeatureSet, extract};

    /// A wave packet (a Gaussian spectral bell at 1.3 U/c) scaled by `scale`.
    fn packet(scale: f32) -> [f32; WINDOW_LEN] {
        core::array::from_fn(|n| {
            let t = n as f32 * DT - 20.48;
            let env = libm::expf(-0.5 * (t / 4.0) * (t / 4.0));
            scale * env * libm::cosf(2.0 * core::f32::consts::PI * 1.3 * t)
        })
    }

    /// Fuzzing found NaN kurtosis for signals at 1e-12 and 1e12: the features must stay finite.
    #[test]
    fn features_are_finite_far_outside_the_wake_scale() {
        for scale in [1e-12f32, 1e-6, 1.0, 1e6, 1e12] {
            let ex =
                extract(&packet(scale), FeatureSet::Enhanced).expect("a bell-shaped spectrum fits");
            assert!(
                ex.features.as_slice().iter().all(|v| v.is_finite()),
                "scale {scale}: {:?}",
                ex.features.as_slice()
            );
        }
    }
}
