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
//! [`candidates`] computes every descriptor that was tried; [`STORED`] names the ones the
//! library stores (chosen by greedy forward selection, see docs/results.md), two of which, `ln`
//! of the coarse and the fine [`envelope`] variation, read the window in time instead.

use super::Moments;
use crate::config::{F_MAX, WINDOW_LEN};
use crate::fit::GaussianFit;
use crate::math::{non_negative, sqrtf};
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

/// Where a stored feature comes from: an index into [`CANDIDATE_NAMES`], or [`ENVELOPE`] /
/// [`FINE_ENVELOPE`] for the two envelope variations.
pub const STORED: [usize; FIELD_DIM] = [
    FINE_ENVELOPE,
    0,  // mu
    4,  // abs_skewness
    5,  // kurtosis
    2,  // ln_a
    11, // rel_bandwidth
    8,  // ln_h2_h1
    13, // concentration
    ENVELOPE,
    15, // fundamental_fraction
];

/// [`STORED`] marker of `ln` [`Envelope::variation`].
pub const ENVELOPE: usize = CANDIDATES;

/// [`STORED`] marker of `ln` [`Envelope::fine`].
pub const FINE_ENVELOPE: usize = CANDIDATES + 1;

/// Weight of each stored feature in the kNN distance, on top of the library's standardization
/// (tuned with the selection; the fine envelope, `mu` and the shape moments count most, the
/// fundamental's share of the variance least; the envelopes' weights were chosen on the
/// validation seeds). The features are stored by falling weight: a distance term's expected
/// size is about its weight squared, so the kNN scan's exact early exit (partial sums in
/// feature order) leaves most entries after the first terms.
pub const WEIGHTS: [f32; FIELD_DIM] = [3.0, 2.8, 2.8, 2.8, 2.0, 1.4, 1.0, 1.0, 0.75, 0.35];

/// Position of `ln` [`Envelope::variation`] among the stored features.
pub const ENVELOPE_INDEX: usize = position(ENVELOPE);

/// Position of `ln` [`Envelope::fine`] among the stored features.
pub const FINE_ENVELOPE_INDEX: usize = position(FINE_ENVELOPE);

const fn position(source: usize) -> usize {
    let mut i = 0;
    while i < FIELD_DIM {
        if STORED[i] == source {
            return i;
        }
        i += 1;
    }
    panic!("not stored")
}

/// Number of field features.
pub const FIELD_DIM: usize = 10;

/// Name of the stored feature `ln` of [`envelope_variation`]. It tells the 2P
/// regimes apart by how their pairs move (E1 pairs escape: the amplitude changes by 10% or more
/// over a window; O1 pairs orbit: 2% or more; tight O2 pairs and 2S streets: steady), which the
/// spectrum of one window blurs.
pub const ENVELOPE_NAME: &str = "ln_envelope_variation";

/// Name of the stored feature `ln` of [`Envelope::fine`], the same statistic over
/// [`FINE_SEGMENTS`] segments of 0.64 time units: about one period of the passing frequency, so
/// it also sees how the amplitude changes from one vortex passage to the next (a rigid street
/// repeats itself; a pair that orbits or separates does not).
pub const FINE_ENVELOPE_NAME: &str = "ln_fine_envelope_variation";

/// Smallest envelope variation the feature's logarithm sees (keeps it finite for a steady or
/// empty window).
const ENVELOPE_FLOOR: f32 = 1e-6;

/// Names of the stored features, in order.
pub const NAMES: [&str; FIELD_DIM] = {
    let mut n = [ENVELOPE_NAME; FIELD_DIM];
    let mut i = 0;
    while i < FIELD_DIM {
        n[i] = match STORED[i] {
            ENVELOPE => ENVELOPE_NAME,
            FINE_ENVELOPE => FINE_ENVELOPE_NAME,
            c => CANDIDATE_NAMES[c],
        };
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

/// The stored field features of a window whose [`envelope`] is `envelope`.
pub fn field_features(
    m: &Moments,
    spectrum: &Spectrum,
    fit: &GaussianFit,
    noise: f32,
    envelope: Envelope,
) -> [f32; FIELD_DIM] {
    stored(candidates(m, spectrum, fit, noise), envelope)
}

/// The stored features from the candidates and the envelope of a window of any length.
pub fn stored(c: [f32; CANDIDATES], envelope: Envelope) -> [f32; FIELD_DIM] {
    let ln = |v: f32| {
        let l = libm::logf(v.max(ENVELOPE_FLOOR));
        if l.is_finite() { l } else { 0.0 }
    };
    STORED.map(|source| match source {
        ENVELOPE => ln(envelope.variation),
        FINE_ENVELOPE => ln(envelope.fine),
        c_index => c.get(c_index).copied().unwrap_or(0.0),
    })
}

/// The white-noise variance the field features correct for: [`noise_variance`], never more than
/// 90% of the window's variance (a window that is mostly noise keeps finite, if meaningless,
/// shape statistics). Computed once per window, shared by the moments and the envelope.
pub fn noise_estimate(m: &Moments, spectrum: &Spectrum) -> f32 {
    noise_variance(spectrum).min(0.9 * (m.std * m.std))
}

/// Variance of white noise from the spectrum above [`F_NOISE`]: with single-sided amplitudes
/// `A_k = 2 |X_k| / N`, white noise of variance `v` has `E[A_k^2] = 4 v / N`.
pub fn noise_variance(spectrum: &Spectrum) -> f32 {
    noise_variance_in(
        spectrum.amplitudes(),
        WINDOW_LEN,
        band_end(F_NOISE).saturating_add(1),
    )
}

/// [`noise_variance`] of a window of `n` samples whose amplitude spectrum is `amp`, from bins
/// `first..n / 2` (the Nyquist bin has half the weight: left out).
pub fn noise_variance_in(amp: &[f32], n: usize, first: usize) -> f32 {
    let last = (n / 2).saturating_sub(1);
    let band = amp.get(first..=last).unwrap_or(&[]);
    if band.is_empty() {
        return 0.0;
    }
    let mut sum = 0.0f32;
    for &a in band {
        sum += a * a;
    }
    sum / band.len() as f32 * (n as f32 / 4.0)
}

/// Equal segments of the window whose amplitudes [`envelope_variation`] compares (256 samples,
/// 2.56 time units: a few periods of the passing frequency).
pub const ENVELOPE_SEGMENTS: usize = 16;

/// Samples per envelope segment.
const SEGMENT_LEN: usize = WINDOW_LEN / ENVELOPE_SEGMENTS;

/// Equal segments of [`Envelope::fine`] (64 samples, 0.64 time units); each
/// [`ENVELOPE_SEGMENTS`] segment is [`FINE_PER_SEGMENT`] of them.
pub const FINE_SEGMENTS: usize = 64;

/// Fine segments per envelope segment.
const FINE_PER_SEGMENT: usize = FINE_SEGMENTS / ENVELOPE_SEGMENTS;

/// Samples per fine segment.
const FINE_LEN: usize = WINDOW_LEN / FINE_SEGMENTS;

const _: () = assert!(SEGMENT_LEN * ENVELOPE_SEGMENTS == WINDOW_LEN && SEGMENT_LEN > 1);
const _: () = assert!(FINE_LEN * FINE_SEGMENTS == WINDOW_LEN && FINE_LEN > 1);
const _: () = assert!(FINE_PER_SEGMENT * ENVELOPE_SEGMENTS == FINE_SEGMENTS);

/// How much a window's amplitude changes, at two time scales (see [`envelope`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Envelope {
    /// Over [`ENVELOPE_SEGMENTS`] segments: [`envelope_variation`].
    pub variation: f32,
    /// The same statistic over [`FINE_SEGMENTS`] segments.
    pub fine: f32,
}

/// Both envelope variations of `window` in one pass: the coefficient of variation of the
/// noise-corrected segment standard deviations over [`ENVELOPE_SEGMENTS`] and over
/// [`FINE_SEGMENTS`] segments (each coarse segment's sum of squares is the sum of its fine
/// segments', so the pass is shared).
pub fn envelope(window: &[f32; WINDOW_LEN], mean: f32, noise: f32) -> Envelope {
    envelope_of(window, mean, noise)
}

/// [`envelope`] of a window of any length that is a multiple of [`FINE_SEGMENTS`] (others:
/// no variation), e.g. a decimated one: the segments are the same fractions of the window.
pub fn envelope_of(window: &[f32], mean: f32, noise: f32) -> Envelope {
    let fine_len = window.len() / FINE_SEGMENTS;
    if fine_len < 2 || fine_len * FINE_SEGMENTS != window.len() {
        return Envelope::default();
    }
    let segment_len = fine_len * FINE_PER_SEGMENT;
    let mut fine = [0.0f32; FINE_SEGMENTS];
    for (s, segment) in fine.iter_mut().zip(window.chunks_exact(fine_len)) {
        *s = squared_deviations(segment, mean);
    }
    let mut coarse = [0.0f32; ENVELOPE_SEGMENTS];
    for (c, group) in coarse.iter_mut().zip(fine.chunks_exact(FINE_PER_SEGMENT)) {
        let sum: f32 = group.iter().sum();
        *c = sqrtf(non_negative(sum / segment_len as f32 - noise));
    }
    for s in fine.iter_mut() {
        *s = sqrtf(non_negative(*s / fine_len as f32 - noise));
    }
    Envelope {
        variation: coefficient_of_variation(&coarse),
        fine: coefficient_of_variation(&fine),
    }
}

/// `sum (x - mean)^2` over `segment`, added in sample order. Eight samples a step: on the
/// Cortex-M4F the loop's own instructions (pointer, counter, branch) then cost 3/8 of an
/// instruction a sample instead of 3, a third of the envelope's cost; the additions are the
/// same, in the same order, so are the bits.
fn squared_deviations(segment: &[f32], mean: f32) -> f32 {
    let (steps, tail) = segment.as_chunks::<8>();
    let mut sum = 0.0f32;
    for step in steps {
        for &x in step {
            let d = x - mean;
            sum += d * d;
        }
    }
    for &x in tail {
        let d = x - mean;
        sum += d * d;
    }
    sum
}

/// Standard deviation over mean of `sd`; 0 when not finite (no power above the noise).
fn coefficient_of_variation(sd: &[f32]) -> f32 {
    let n = sd.len().max(1) as f32;
    let avg = sd.iter().sum::<f32>() / n;
    let var = sd.iter().map(|&s| (s - avg) * (s - avg)).sum::<f32>() / n;
    let cv = sqrtf(var) / avg;
    if cv.is_finite() { cv } else { 0.0 }
}

/// How much the signal's amplitude changes over the window: the coefficient of variation (std
/// over mean) of the standard deviations of [`ENVELOPE_SEGMENTS`] equal segments about `mean`,
/// each with the white-noise variance `noise` removed.
///
/// Why: the vortex pairs of a 2P wake keep moving against each other while they pass (E1 pairs
/// escape, O1 pairs orbit), so the strength of what the sensor sees changes within 41 time
/// units even where the passing frequency drifts like a chirp's. A chirp, a tone or a square
/// wave has one amplitude throughout: near 0 here, up to the estimation noise of a segment's
/// variance. Finite for every input: 0 when no segment has power above the noise.
pub fn envelope_variation(window: &[f32; WINDOW_LEN], mean: f32, noise: f32) -> f32 {
    envelope(window, mean, noise).variation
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

/// Every candidate descriptor (see [`CANDIDATE_NAMES`]), corrected for white noise of variance
/// `noise` ([`noise_estimate`]).
pub fn candidates(
    m: &Moments,
    spectrum: &Spectrum,
    fit: &GaussianFit,
    noise: f32,
) -> [f32; CANDIDATES] {
    let amp = spectrum.amplitudes();
    let last = band_end(F_MAX).min(amp.len().saturating_sub(1)).max(1);
    candidates_in(m, amp, spectrum.df(), last, WINDOW_LEN, fit, noise)
}

/// [`candidates`] of a window of `n` samples whose amplitude spectrum is `amp` (bin spacing
/// `df`), over the fit band `1..=last`.
pub fn candidates_in(
    m: &Moments,
    amp: &[f32],
    df: f32,
    last: usize,
    n: usize,
    fit: &GaussianFit,
    noise: f32,
) -> [f32; CANDIDATES] {
    let band = amp.get(1..=last).unwrap_or(&[]);

    // Noise-corrected moments.
    let var = m.std * m.std;
    let s2 = (var - noise).max(TINY);
    let s = sqrtf(s2);
    let m3 = m.skewness * var * m.std;
    let m4 = m.kurtosis * var * var;
    let skew = m3 / (s2 * s);
    let kurt = (m4 - 6.0 * s2 * noise - 3.0 * noise * noise) / (s2 * s2);

    let f1 = fit.mu.clamp(df, F_MAX);
    let a1 = peak_near(amp, f1, df).max(TINY);
    let a2 = peak_near(amp, 2.0 * f1, df).max(TINY);
    let a3 = peak_near(amp, 3.0 * f1, df).max(TINY);

    // Band powers above the noise floor, so the spectral shape does not flatten with noise.
    let floor = 4.0 * noise / n as f32;
    let (mut power, mut first, mut near, mut below) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
    for (i, &a) in band.iter().enumerate() {
        let p = non_negative(a * a - floor);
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
        let p = non_negative(a * a - floor) / power_safe;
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
        sqrtf(second) / f1,
        libm::logf(a3 / a2) - libm::logf(a2 / a1),
        near / power_safe,
        below / power_safe,
        0.5 * a1 * a1 / s2,
    ];
    out.map(|x| if x.is_finite() { x } else { 0.0 })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::DT;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A sine of a frequency with a whole number of periods in every segment (10 per 2.56 time
    /// units), so each segment's variance is exactly half its amplitude squared.
    fn sine(amplitude: impl Fn(usize) -> f32) -> [f32; WINDOW_LEN] {
        let f = 10.0 / (SEGMENT_LEN as f32 * DT);
        core::array::from_fn(|n| {
            amplitude(n) * libm::sinf(2.0 * core::f32::consts::PI * f * n as f32 * DT)
        })
    }

    fn gaussian(rng: &mut ChaCha8Rng) -> f32 {
        // Box-Muller: seeded, no distribution crate needed.
        let (u, v): (f32, f32) = (rng.random_range(1e-7..1.0), rng.random());
        libm::sqrtf(-2.0 * libm::logf(u)) * libm::cosf(2.0 * core::f32::consts::PI * v)
    }

    #[test]
    fn a_steady_sine_has_no_envelope_variation() {
        let w = sine(|_| 0.7);
        assert!(envelope_variation(&w, 0.0, 0.0) < 1e-4);
    }

    #[test]
    fn a_stepped_envelope_gives_its_analytic_variation() {
        // Segments alternate between amplitudes 1 and 2: segment stds 1/sqrt2 and 2/sqrt2, mean
        // 1.5/sqrt2, spread 0.5/sqrt2: a coefficient of variation of exactly 1/3.
        let w = sine(|n| {
            if (n / SEGMENT_LEN).is_multiple_of(2) {
                1.0
            } else {
                2.0
            }
        });
        let cv = envelope_variation(&w, 0.0, 0.0);
        assert!((cv - 1.0 / 3.0).abs() < 1e-3, "{cv}");
    }

    #[test]
    fn the_noise_variance_is_removed_from_every_segment() {
        // The stepped envelope with white noise of variance 0.25: told the noise, the variation
        // is the clean 1/3 up to the sampling error of 256 noise samples; not told, the noise
        // inflates every segment alike and the variation shrinks towards
        // (sqrt(2.25) - sqrt(0.75)) / (sqrt(2.25) + sqrt(0.75)) = 0.268.
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let clean = sine(|n| {
            if (n / SEGMENT_LEN).is_multiple_of(2) {
                1.0
            } else {
                2.0
            }
        });
        let w: [f32; WINDOW_LEN] = core::array::from_fn(|n| clean[n] + 0.5 * gaussian(&mut rng));
        let told = envelope_variation(&w, 0.0, 0.25);
        let untold = envelope_variation(&w, 0.0, 0.0);
        assert!((told - 1.0 / 3.0).abs() < 0.02, "{told}");
        assert!((untold - 0.268).abs() < 0.02, "{untold}");
    }

    #[test]
    fn the_fine_envelope_sees_what_the_coarse_segments_average_out() {
        // Amplitude 1 and 2 in alternate fine segments, two whole periods in each: every coarse
        // segment holds two of each, so the coarse variation is 0 and the fine one the analytic
        // 1/3 of the stepped envelope.
        let f = 2.0 / (FINE_LEN as f32 * DT);
        let w: [f32; WINDOW_LEN] = core::array::from_fn(|n| {
            let a = if (n / FINE_LEN).is_multiple_of(2) {
                1.0
            } else {
                2.0
            };
            a * libm::sinf(2.0 * core::f32::consts::PI * f * n as f32 * DT)
        });
        let e = envelope(&w, 0.0, 0.0);
        assert!(e.variation < 1e-3, "{e:?}");
        assert!((e.fine - 1.0 / 3.0).abs() < 1e-3, "{e:?}");
        // A steady sine is steady at both scales.
        let steady = envelope(&sine(|_| 0.7), 0.0, 0.0);
        assert!(steady.variation < 1e-4 && steady.fine < 1e-3, "{steady:?}");
    }

    #[test]
    fn a_wide_band_chirp_of_one_amplitude_is_steady() {
        // A linear chirp from 0.5 to 3 U/c spreads over 100 bins of the spectrum, yet its
        // amplitude never changes: the segments differ only by their partial periods.
        let span = WINDOW_LEN as f32 * DT;
        let w: [f32; WINDOW_LEN] = core::array::from_fn(|n| {
            let t = n as f32 * DT;
            libm::sinf(2.0 * core::f32::consts::PI * (0.5 * t + 0.5 * 2.5 / span * t * t))
        });
        let cv = envelope_variation(&w, 0.0, 0.0);
        assert!(cv < 0.02, "{cv}");
    }

    #[test]
    fn the_stored_envelope_features_are_the_logs_of_the_extracted_variations() {
        // A stepped envelope through the whole extraction, at 1.03 U/c (off the bin grid, so the
        // Gaussian fit has a line to fit; the partial periods move the variation a little off
        // the analytic 1/3).
        let w: [f32; WINDOW_LEN] = core::array::from_fn(|n| {
            let a = if (n / SEGMENT_LEN).is_multiple_of(2) {
                1.0
            } else {
                2.0
            };
            a * libm::sinf(2.0 * core::f32::consts::PI * 1.03 * n as f32 * DT)
        });
        let e = crate::features::extract(&w, crate::features::FeatureSet::Field).unwrap();
        assert!((e.envelope_variation - 1.0 / 3.0).abs() < 0.03, "{e:?}");
        let stored = e.features.as_slice();
        assert_eq!(stored[ENVELOPE_INDEX], libm::logf(e.envelope_variation));
        assert_eq!(NAMES[ENVELOPE_INDEX], ENVELOPE_NAME);
        assert_eq!(NAMES[FINE_ENVELOPE_INDEX], FINE_ENVELOPE_NAME);
        // A steady window: the floor, not minus infinity.
        let fit = e.fit;
        let m = crate::features::moments(&w[..]);
        let sp = Spectrum::compute(&w, TAPER).unwrap();
        let f = field_features(&m, &sp, &fit, noise_estimate(&m, &sp), Envelope::default());
        assert_eq!(f[ENVELOPE_INDEX], libm::logf(ENVELOPE_FLOOR));
        assert_eq!(f[FINE_ENVELOPE_INDEX], libm::logf(ENVELOPE_FLOOR));
    }

    #[test]
    fn degenerate_windows_give_finite_values() {
        let zero = [0.0f32; WINDOW_LEN];
        assert_eq!(envelope_variation(&zero, 0.0, 0.0), 0.0);
        // All power below the noise the caller names: no segment left, 0 rather than NaN.
        assert_eq!(envelope_variation(&sine(|_| 1.0), 0.0, 10.0), 0.0);
        let huge = sine(|_| 1e18);
        assert!(envelope_variation(&huge, 0.0, 0.0).is_finite());
    }
}
