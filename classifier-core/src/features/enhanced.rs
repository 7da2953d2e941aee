//! The enhanced feature set (beyond paper mode; SPEC section 8 keeps paper mode unchanged).
//!
//! **Ownership**: CORE wrote this first version; the evaluation work (issue 4) owns and tunes this
//! file from now on. The contract it must keep: fixed size ([`ENHANCED_DIM`] <= `MAX_FEATURES`),
//! no allocation, no panics, finite outputs for every window that has a successful Gaussian fit,
//! libm for transcendental functions (so host and Cortex-M4F agree bit for bit).
//!
//! The features are raw descriptors; the library header's `Scaling` standardizes them (z-scores
//! from the library entries) before the Euclidean kNN distance, so their units do not matter.
//!
//! Tuned by the accuracy study (issue 4; `sim-publisher evaluate --mode enhanced`, method and
//! numbers in docs/results.md). Greedy forward selection over the first design showed that the
//! time-domain shape of U' separates the 2P regimes best, and that the harmonic ratios and the
//! peak count only added noise to the distance; they were replaced by more shape statistics.
//! Index: meaning
//! 0. `ln a` — log peak amplitude of the fit (the wake strength spans decades)
//! 1. `mu` — fitted centre frequency
//! 2. `ln sigma` — log fitted width
//! 3. spectral centroid of the power `A_k^2` over the fit band
//! 4. spectral bandwidth (power-weighted standard deviation around the centroid)
//! 5. normalised spectral entropy of the power in the band (0 = one line, 1 = white)
//! 6. `max(U' - mean) / std` — crest of the positive excursions
//! 7. `max(mean - U') / std` — crest of the negative excursions
//! 8. mean-crossings per unit time (a frequency that does not depend on the fit)
//! 9. `|skewness|` of U' — the sign is the vK/rvK rule's business; both 2S streets share a vote
//!    class, so a signed value would split that class in two
//! 10. kurtosis of U'
//! 11. `ln std(U')`
//! 12. fraction of the signal power inside the fit band

use crate::config::{F_MAX, WINDOW_LEN};
use crate::fit::GaussianFit;
use crate::spectrum::{Spectrum, Taper, band_end};

/// Number of enhanced features.
pub const ENHANCED_DIM: usize = 13;

/// Taper of the spectrum the enhanced set (and its Gaussian fit) is computed from.
pub const TAPER: Taper = Taper::Rectangular;

/// Keeps logarithms finite for a zero input.
const TINY: f32 = 1e-30;

/// The enhanced features of `window`, whose spectrum (with [`TAPER`]) and Gaussian fit are given.
pub fn enhanced_features(
    window: &[f32; WINDOW_LEN],
    spectrum: &Spectrum,
    fit: &GaussianFit,
) -> [f32; ENHANCED_DIM] {
    let amp = spectrum.amplitudes();
    let df = spectrum.df();
    let last = band_end(F_MAX).min(amp.len() - 1).max(1);
    let band = &amp[1..=last];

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

    let m = super::moments(window);
    // Crest factors and mean crossings: one pass, fixed order, no allocation.
    let (mut hi, mut lo, mut crossings) = (0.0f32, 0.0f32, 0u32);
    let mut above_prev = window[0] >= m.mean;
    for &x in window {
        let d = x - m.mean;
        hi = hi.max(d);
        lo = lo.min(d);
        let above = x >= m.mean;
        if above != above_prev {
            crossings += 1;
        }
        above_prev = above;
    }
    let std_safe = m.std.max(TINY);
    let duration = WINDOW_LEN as f32 * crate::config::DT;
    // Parseval: the single-sided amplitudes carry power A^2/2 per bin (DC and Nyquist: A^2).
    let total_power = (m.std * m.std).max(TINY);
    let band_fraction = (0.5 * power / total_power).min(1.0);

    [
        libm::logf(fit.a.max(TINY)),
        fit.mu,
        libm::logf(fit.sigma.max(TINY)),
        centroid,
        libm::sqrtf(second),
        entropy,
        hi / std_safe,
        -lo / std_safe,
        crossings as f32 / duration,
        libm::fabsf(m.skewness),
        m.kurtosis,
        libm::logf(m.std.max(TINY)),
        band_fraction,
    ]
}
