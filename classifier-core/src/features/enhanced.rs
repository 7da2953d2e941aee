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
//! First design, index: meaning
//! 0. `ln a` — log peak amplitude (the wake strength spans decades, its log is ~ uniform)
//! 1. `mu` — fitted centre frequency
//! 2. `ln sigma` — log fitted width
//! 3. spectral centroid of the power `A_k^2` over the fit band
//! 4. spectral bandwidth (power-weighted standard deviation around the centroid)
//! 5. normalised spectral entropy of the power in the band (0 = one line, 1 = white)
//! 6. `A(2 f_p) / A(f_p)` — second-harmonic ratio (max over +-1 bin), `f_p` the peak bin
//! 7. `A(3 f_p) / A(f_p)` — third-harmonic ratio
//! 8. number of local maxima in the band above 10 % of the peak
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

    let (mut power, mut first, mut peak, mut peak_amp) = (0.0f32, 0.0f32, 0usize, 0.0f32);
    for (i, &a) in band.iter().enumerate() {
        let p = a * a;
        power += p;
        first += p * (i + 1) as f32 * df;
        if a > peak_amp {
            peak_amp = a;
            peak = i + 1;
        }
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

    let harmonic = |h: usize| -> f32 {
        let k = peak * h;
        if peak == 0 || k + 1 >= amp.len() {
            return 0.0;
        }
        amp[k - 1].max(amp[k]).max(amp[k + 1]) / peak_amp.max(TINY)
    };

    let mut peaks = 0u32;
    for i in 1..band.len().saturating_sub(1) {
        if band[i] > band[i - 1] && band[i] >= band[i + 1] && band[i] >= 0.1 * peak_amp {
            peaks += 1;
        }
    }

    let m = super::moments(window);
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
        harmonic(2),
        harmonic(3),
        peaks as f32,
        libm::fabsf(m.skewness),
        m.kurtosis,
        libm::logf(m.std.max(TINY)),
        band_fraction,
    ]
}
