//! Feature vectors: the paper's `V = (mu, a, sigma)` and the enhanced set, behind one type.
//!
//! [`extract`] is *the* feature extraction: the library builder, the evaluation and the live
//! classifier all call it, so a library and the windows classified against it can never disagree
//! about what a feature means. It also returns the Gaussian fit (for plots) and the statistic of
//! the vK/rvK sign rule ([`sign_statistic`], see [`crate::classify::sign_rule`]).

pub mod enhanced;

use crate::config::{F_MAX, MAX_FEATURES, PAPER_DIM, WINDOW_LEN};
use crate::fit::{FitError, GaussianFit, fit_gaussian};
use crate::spectrum::{Spectrum, SpectrumError, Taper};

/// Which features a library and a query use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[repr(u8)]
pub enum FeatureSet {
    /// The paper's `V = (mu, a, sigma)`, raw (conventions §9).
    Paper = 0,
    /// [`enhanced`]: more spectral and signal descriptors, standardized by the library.
    Enhanced = 1,
}

impl FeatureSet {
    /// Both sets.
    pub const ALL: [FeatureSet; 2] = [FeatureSet::Paper, FeatureSet::Enhanced];

    /// Feature-vector length.
    pub const fn dim(self) -> usize {
        match self {
            FeatureSet::Paper => PAPER_DIM,
            FeatureSet::Enhanced => enhanced::ENHANCED_DIM,
        }
    }

    /// Taper of the spectrum the set is computed from.
    pub const fn taper(self) -> Taper {
        match self {
            FeatureSet::Paper => Taper::Rectangular,
            FeatureSet::Enhanced => enhanced::TAPER,
        }
    }

    /// `paper` or `enhanced`.
    pub const fn name(self) -> &'static str {
        match self {
            FeatureSet::Paper => "paper",
            FeatureSet::Enhanced => "enhanced",
        }
    }

    /// Inverse of [`FeatureSet::name`], case-insensitive.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|s| s.name().eq_ignore_ascii_case(name))
    }

    /// Inverse of `self as u8`.
    pub const fn from_u8(byte: u8) -> Option<Self> {
        match byte {
            0 => Some(FeatureSet::Paper),
            1 => Some(FeatureSet::Enhanced),
            _ => None,
        }
    }
}

impl core::fmt::Display for FeatureSet {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

const _: () = assert!(enhanced::ENHANCED_DIM <= MAX_FEATURES && enhanced::ENHANCED_DIM > 0);

/// A feature vector of one set; `values[..len]` are meaningful, the rest are zero.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FeatureVector {
    /// The set these features belong to.
    pub set: FeatureSet,
    len: u8,
    values: [f32; MAX_FEATURES],
}

impl FeatureVector {
    /// Copies `values`; `None` unless `values.len() == set.dim()`.
    pub fn from_slice(set: FeatureSet, values: &[f32]) -> Option<Self> {
        if values.len() != set.dim() {
            return None;
        }
        let mut v = [0.0; MAX_FEATURES];
        v[..values.len()].copy_from_slice(values);
        Some(FeatureVector {
            set,
            len: values.len() as u8,
            values: v,
        })
    }

    /// The features, `set.dim()` of them.
    pub fn as_slice(&self) -> &[f32] {
        &self.values[..(self.len as usize).min(MAX_FEATURES)]
    }
}

/// Everything the classifier learns from one window.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Extraction {
    /// Features of the requested set.
    pub features: FeatureVector,
    /// The Gaussian fit of the (set's) spectrum.
    pub fit: GaussianFit,
    /// Skewness of U' (see [`sign_statistic`]).
    pub sign_statistic: f32,
}

/// Why a window yields no features.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FeatureError {
    /// The spectrum failed (non-finite samples).
    Spectrum(SpectrumError),
    /// The Gaussian fit failed.
    Fit(FitError),
}

impl core::fmt::Display for FeatureError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            FeatureError::Spectrum(_) => f.write_str("no spectrum"),
            FeatureError::Fit(_) => f.write_str("no Gaussian fit"),
        }
    }
}

impl core::error::Error for FeatureError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            FeatureError::Spectrum(e) => Some(e),
            FeatureError::Fit(e) => Some(e),
        }
    }
}

impl From<SpectrumError> for FeatureError {
    fn from(e: SpectrumError) -> Self {
        FeatureError::Spectrum(e)
    }
}

impl From<FitError> for FeatureError {
    fn from(e: FitError) -> Self {
        FeatureError::Fit(e)
    }
}

/// Features of `window` in `set`, with the fit and the sign statistic.
pub fn extract(window: &[f32; WINDOW_LEN], set: FeatureSet) -> Result<Extraction, FeatureError> {
    // In place, not `Spectrum::compute`: returning 16 KiB by value costs more copying than the
    // whole fit.
    let mut spectrum = Spectrum::new();
    extract_with(window, &mut spectrum, set)
}

/// Like [`extract`], computing the spectrum in `scratch` instead of on the stack: the firmware
/// path, where the only large buffers are the sample window and one spectrum (see
/// [`crate::window::Window::make_contiguous`]). Same bits as [`extract`].
pub fn extract_with(
    window: &[f32; WINDOW_LEN],
    scratch: &mut Spectrum,
    set: FeatureSet,
) -> Result<Extraction, FeatureError> {
    scratch.recompute(window, set.taper())?;
    let stats = moments_about(window, scratch.mean());
    from_parts(scratch, &stats, set)
}

/// Like [`extract`], for a caller that already holds the spectrum of `window` (computed with
/// `set.taper()`; it is not recomputed or checked).
pub fn extract_from_spectrum(
    window: &[f32; WINDOW_LEN],
    spectrum: &Spectrum,
    set: FeatureSet,
) -> Result<Extraction, FeatureError> {
    from_parts(spectrum, &moments(window), set)
}

fn from_parts(
    spectrum: &Spectrum,
    stats: &Moments,
    set: FeatureSet,
) -> Result<Extraction, FeatureError> {
    let fit = fit_gaussian(spectrum.amplitudes(), spectrum.df(), F_MAX)?;
    let features = match set {
        FeatureSet::Paper => FeatureVector::from_slice(set, &[fit.mu, fit.a, fit.sigma]),
        FeatureSet::Enhanced => {
            FeatureVector::from_slice(set, &enhanced::enhanced_features(stats, spectrum, &fit))
        }
    };
    // from_slice only fails on a length mismatch, which the const dims rule out.
    let features = features.ok_or(FeatureError::Fit(FitError::Degenerate {
        reason: "feature length mismatch",
    }))?;
    Ok(Extraction {
        features,
        fit,
        sign_statistic: stats.skewness,
    })
}

/// Order-independent statistics of a window's samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Moments {
    /// Mean.
    pub mean: f32,
    /// Standard deviation (population, 1/N).
    pub std: f32,
    /// Third standardized moment; 0 for a constant window.
    pub skewness: f32,
    /// Fourth standardized moment (3 for a Gaussian signal); 0 for a constant window.
    pub kurtosis: f32,
    /// Smallest sample.
    pub min: f32,
    /// Largest sample.
    pub max: f32,
}

/// Mean, standard deviation, skewness, kurtosis, min and max of `window`. Sample `i` always goes
/// to partial sum `i % LANES` (a fixed order, so every target gets the same bits; independent
/// partial sums also vectorize on the host and cut rounding error).
pub fn moments(window: &[f32]) -> Moments {
    moments_about(window, crate::spectrum::mean(window))
}

/// [`moments`] with the mean already known (the spectrum computes it first; same bits).
pub(crate) fn moments_about(window: &[f32], mean: f32) -> Moments {
    const L: usize = crate::spectrum::LANES;
    let (mut a2, mut a3, mut a4) = ([0.0f32; L], [0.0f32; L], [0.0f32; L]);
    let (chunks, tail) = window.as_chunks::<L>();
    for c in chunks {
        for l in 0..L {
            let d = c[l] - mean;
            let d2 = d * d;
            a2[l] += d2;
            a3[l] += d2 * d;
            a4[l] += d2 * d2;
        }
    }
    for (l, &x) in tail.iter().enumerate() {
        let l = l % L; // a no-op (the remainder is shorter than a chunk) that drops bounds checks
        let d = x - mean;
        let d2 = d * d;
        a2[l] += d2;
        a3[l] += d2 * d;
        a4[l] += d2 * d2;
    }
    // A separate pass: folded into the loop above, the extra accumulators spill registers.
    let (mut lo, mut hi) = ([f32::INFINITY; L], [f32::NEG_INFINITY; L]);
    for c in chunks {
        for l in 0..L {
            lo[l] = lo[l].min(c[l]);
            hi[l] = hi[l].max(c[l]);
        }
    }
    for (l, &x) in tail.iter().enumerate() {
        let l = l % L;
        lo[l] = if x < lo[l] { x } else { lo[l] };
        hi[l] = if x > hi[l] { x } else { hi[l] };
    }
    let min = lo
        .iter()
        .fold(f32::INFINITY, |m, &x| if x < m { x } else { m });
    let max = hi
        .iter()
        .fold(f32::NEG_INFINITY, |m, &x| if x > m { x } else { m });
    if window.is_empty() {
        return Moments::default();
    }
    let sum = |a: [f32; L]| a.iter().fold(0.0f32, |s, &x| s + x);
    let n = window.len() as f32;
    let (m2, m3, m4) = (sum(a2) / n, sum(a3) / n, sum(a4) / n);
    let base = Moments {
        mean,
        min,
        max,
        ..Moments::default()
    };
    if m2.is_nan() || m2 <= 0.0 || m2.is_infinite() {
        return base;
    }
    let std = libm::sqrtf(m2);
    let (skewness, kurtosis) = (m3 / (m2 * std), m4 / (m2 * m2));
    if skewness.is_finite() && kurtosis.is_finite() {
        return Moments {
            std,
            skewness,
            kurtosis,
            ..base
        };
    }
    // The raw third and fourth moments under- or overflowed in f32 (|U'| below ~1e-10 or above
    // ~1e9): redo the shape statistics on deviations scaled by the largest one, which cannot.
    // Only this rare path pays the second pass, so ordinary windows keep their exact bits (the
    // committed libraries and golden files depend on them).
    let (skewness, kurtosis) = scaled_shape(window, mean, (max - mean).max(mean - min));
    Moments {
        std,
        skewness,
        kurtosis,
        ..base
    }
}

/// Skewness and kurtosis from deviations divided by `spread` (the largest |x - mean|), so the
/// moments lie in [0, 1] whatever the signal's magnitude. `(0, 0)` if `spread` is not usable.
fn scaled_shape(window: &[f32], mean: f32, spread: f32) -> (f32, f32) {
    if !(spread.is_finite() && spread > 0.0) {
        return (0.0, 0.0);
    }
    let inv = 1.0 / spread;
    let (mut s2, mut s3, mut s4) = (0.0f32, 0.0f32, 0.0f32);
    for &x in window {
        let e = (x - mean) * inv;
        let e2 = e * e;
        s2 += e2;
        s3 += e2 * e;
        s4 += e2 * e2;
    }
    let n = window.len() as f32;
    let (m2, m3, m4) = (s2 / n, s3 / n, s4 / n);
    if m2.is_nan() || m2 <= 0.0 {
        return (0.0, 0.0);
    }
    (m3 / (m2 * libm::sqrtf(m2)), m4 / (m2 * m2))
}

/// The statistic of the vK/rvK sign rule: the skewness of U' over the window.
pub fn sign_statistic(window: &[f32; WINDOW_LEN]) -> f32 {
    moments(window).skewness
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_of_known_signals() {
        // Two-level signal with P(high) = 1/4: skewness (1 - 2p)/sqrt(p(1-p)) = 2/sqrt(3).
        let mut w = [0.0f32; 4096];
        for (i, x) in w.iter_mut().enumerate() {
            *x = if i % 4 == 0 { 1.0 } else { 0.0 };
        }
        let m = moments(&w);
        assert!((m.mean - 0.25).abs() < 1e-6);
        assert!((m.std - (0.1875f32).sqrt()).abs() < 1e-6);
        assert!((m.skewness - 2.0 / 3f32.sqrt()).abs() < 1e-5);
        // kurtosis of a Bernoulli(p): (1 - 6p(1-p)) / (p(1-p)) + 3
        assert!((m.kurtosis - ((1.0 - 6.0 * 0.1875) / 0.1875 + 3.0)).abs() < 1e-4);
        let neg: [f32; 4096] = core::array::from_fn(|i| -w[i]);
        assert_eq!(moments(&neg).skewness, -m.skewness);
        assert_eq!(
            moments(&[2.0; 64]),
            Moments {
                mean: 2.0,
                min: 2.0,
                max: 2.0,
                ..Moments::default()
            }
        );
    }

    #[test]
    fn shape_statistics_do_not_depend_on_magnitude() {
        // Found by fuzzing: at 1e-12 the raw m2^2 and m4 underflow to 0 in f32, at 1e12 they
        // overflow; both gave NaN kurtosis, which the kNN then turned into a label.
        let mut w = [0.0f32; 4096];
        for (i, x) in w.iter_mut().enumerate() {
            *x = if i % 4 == 0 { 1.0 } else { 0.0 };
        }
        let unit = moments(&w);
        for scale in [1e-12f32, 1e-9, 1e9, 1e12] {
            let scaled: [f32; 4096] = core::array::from_fn(|i| w[i] * scale);
            let m = moments(&scaled);
            assert!(
                (m.skewness - unit.skewness).abs() < 1e-3,
                "skewness {} at scale {scale}",
                m.skewness
            );
            assert!(
                (m.kurtosis - unit.kurtosis).abs() < 1e-2,
                "kurtosis {} at scale {scale}",
                m.kurtosis
            );
        }
    }

    #[test]
    fn extract_paper_features_of_a_gaussian_packet() {
        // A tone at 1.2 with a Gaussian envelope has a Gaussian spectrum: mu = 1.2.
        let w: [f32; WINDOW_LEN] = core::array::from_fn(|n| {
            let t = n as f32 * crate::config::DT - 20.48;
            libm::expf(-0.5 * t * t / 4.0) * libm::cosf(2.0 * core::f32::consts::PI * 1.2 * t)
        });
        let e = extract(&w, FeatureSet::Paper).unwrap();
        let [mu, a, sigma] = [
            e.features.as_slice()[0],
            e.features.as_slice()[1],
            e.features.as_slice()[2],
        ];
        assert!((mu - 1.2).abs() < 1e-3, "{e:?}");
        // envelope sigma_t = 2 -> spectral sigma 1/(2 pi 2)
        assert!(
            (sigma - 1.0 / (4.0 * core::f32::consts::PI)).abs() < 1e-3,
            "{e:?}"
        );
        assert!(a > 0.0 && e.fit.a == a);
        // The firmware path gives the same bits, also from a ring that has wrapped.
        let mut ring: crate::window::Window = crate::window::Window::new();
        ring.extend(0, &w[..1000]).unwrap();
        ring.extend(1000, &w).unwrap();
        let mut scratch = Spectrum::compute(&[0.0; WINDOW_LEN], Taper::Rectangular).unwrap();
        for set in FeatureSet::ALL {
            let direct = extract(&w, set).unwrap();
            assert_eq!(extract_with(&w, &mut scratch, set).unwrap(), direct);
            let mut r = ring.clone();
            assert_eq!(
                extract_with(r.make_contiguous().unwrap(), &mut scratch, set).unwrap(),
                direct
            );
        }
        let en = extract(&w, FeatureSet::Enhanced).unwrap();
        assert_eq!(en.features.as_slice().len(), enhanced::ENHANCED_DIM);
        assert!(
            en.features.as_slice().iter().all(|x| x.is_finite()),
            "{en:?}"
        );
    }

    #[test]
    fn feature_set_names_and_vectors() {
        for s in FeatureSet::ALL {
            assert_eq!(FeatureSet::parse(s.name()), Some(s));
            assert_eq!(FeatureSet::from_u8(s as u8), Some(s));
        }
        assert!(FeatureVector::from_slice(FeatureSet::Paper, &[1.0, 2.0]).is_none());
        let v = FeatureVector::from_slice(FeatureSet::Paper, &[1.0, 2.0, 3.0]).unwrap();
        assert_eq!(v.as_slice(), &[1.0, 2.0, 3.0]);
    }
}
