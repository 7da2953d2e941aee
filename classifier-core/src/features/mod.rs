//! Feature vectors: the paper's `V = (mu, a, sigma)` and the enhanced set, behind one type.
//!
//! [`extract`] is *the* feature extraction: the library builder, the evaluation and the live
//! classifier all call it, so a library and the windows classified against it can never disagree
//! about what a feature means. It also returns the Gaussian fit (for plots) and the statistic of
//! the vK/rvK sign rule ([`sign_statistic`], see [`crate::classify::sign_rule`]).

pub mod enhanced;
pub mod field;
mod moments;
pub mod periodicity;

pub(crate) use moments::moments_about;
pub use moments::{Moments, moments, sign_statistic};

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
    /// [`field`]: shape descriptors that hold across distance, strength and sensor noise.
    Field = 2,
}

impl FeatureSet {
    /// Every set.
    pub const ALL: [FeatureSet; 3] = [FeatureSet::Paper, FeatureSet::Enhanced, FeatureSet::Field];

    /// Feature-vector length.
    pub const fn dim(self) -> usize {
        match self {
            FeatureSet::Paper => PAPER_DIM,
            FeatureSet::Enhanced => enhanced::ENHANCED_DIM,
            FeatureSet::Field => field::FIELD_DIM,
        }
    }

    /// Taper of the spectrum the set is computed from.
    pub const fn taper(self) -> Taper {
        match self {
            FeatureSet::Paper => Taper::Rectangular,
            FeatureSet::Enhanced => enhanced::TAPER,
            FeatureSet::Field => field::TAPER,
        }
    }

    /// `paper`, `enhanced` or `field`.
    pub const fn name(self) -> &'static str {
        match self {
            FeatureSet::Paper => "paper",
            FeatureSet::Enhanced => "enhanced",
            FeatureSet::Field => "field",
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
            2 => Some(FeatureSet::Field),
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
const _: () = assert!(field::FIELD_DIM <= MAX_FEATURES && field::FIELD_DIM > 0);
const _: () = assert!(field::CANDIDATES <= MAX_FEATURES);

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

    /// The paper set's `(mu, a, sigma)`. One constructor per set, each taking an array of that
    /// set's dimension: the length is right by type, there is no mismatch to report.
    pub fn paper(values: [f32; PAPER_DIM]) -> Self {
        Self::of_array(FeatureSet::Paper, values)
    }

    /// The enhanced set's features ([`enhanced::enhanced_features`]).
    pub fn enhanced(values: [f32; enhanced::ENHANCED_DIM]) -> Self {
        Self::of_array(FeatureSet::Enhanced, values)
    }

    /// The field set's features ([`field::field_features`]).
    pub fn field(values: [f32; field::FIELD_DIM]) -> Self {
        Self::of_array(FeatureSet::Field, values)
    }

    /// `values` as a vector of `set`, for the callers above whose `D` is `set.dim()` (the const
    /// assertions beside [`FeatureSet`] keep every `D` within `MAX_FEATURES`).
    fn of_array<const D: usize>(set: FeatureSet, values: [f32; D]) -> Self {
        let mut v = [0.0; MAX_FEATURES];
        for (dst, src) in v.iter_mut().zip(values) {
            *dst = src;
        }
        FeatureVector {
            set,
            len: D as u8,
            values: v,
        }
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
    /// The street's passing frequency: the lowest spectral peak of at least half the largest
    /// amplitude in the fit band (see [`fundamental`]); the frequency 2S rule reads it.
    pub fundamental: f32,
    /// How much the amplitude changes over the window ([`field::envelope_variation`]; field set
    /// only, 0 for the others): the field library's rejection rule reads it.
    pub envelope_variation: f32,
    /// The fundamental's 2nd and 3rd harmonics ([`periodicity::harmonics`]; field set only,
    /// zeros for the others): the field library's periodic-input rule reads them.
    pub harmonics: periodicity::Harmonics,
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

/// Features of `window` in `set`, with the fit and the sign statistic. A convenience over
/// [`extract_with`] that costs a 16 KiB [`Spectrum`] on the stack (about 17 KiB in all): fine on a
/// host, too much for a microcontroller, which keeps the scratch in a static.
pub fn extract(window: &[f32; WINDOW_LEN], set: FeatureSet) -> Result<Extraction, FeatureError> {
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
    from_parts(window, scratch, &stats, set)
}

/// Like [`extract`], for a caller that already holds the spectrum of `window` (computed with
/// `set.taper()`; it is not recomputed or checked).
pub fn extract_from_spectrum(
    window: &[f32; WINDOW_LEN],
    spectrum: &Spectrum,
    set: FeatureSet,
) -> Result<Extraction, FeatureError> {
    from_parts(window, spectrum, &moments(window), set)
}

fn from_parts(
    window: &[f32; WINDOW_LEN],
    spectrum: &Spectrum,
    stats: &Moments,
    set: FeatureSet,
) -> Result<Extraction, FeatureError> {
    let fit = fit_gaussian(spectrum.amplitudes(), spectrum.df(), F_MAX)?;
    let noise = match set {
        FeatureSet::Field => field::noise_estimate(stats, spectrum),
        FeatureSet::Paper | FeatureSet::Enhanced => 0.0,
    };
    let envelope = match set {
        FeatureSet::Field => field::envelope(window, stats.mean, noise),
        FeatureSet::Paper | FeatureSet::Enhanced => field::Envelope::default(),
    };
    let features = match set {
        FeatureSet::Paper => FeatureVector::paper([fit.mu, fit.a, fit.sigma]),
        FeatureSet::Enhanced => {
            FeatureVector::enhanced(enhanced::enhanced_features(stats, spectrum, &fit))
        }
        FeatureSet::Field => FeatureVector::field(field::field_features(
            stats, spectrum, &fit, noise, envelope,
        )),
    };
    let fundamental = fundamental(spectrum);
    let harmonics = match set {
        FeatureSet::Field => {
            periodicity::harmonics(window, spectrum, fundamental, noise, stats.std * stats.std)
        }
        FeatureSet::Paper | FeatureSet::Enhanced => periodicity::Harmonics::default(),
    };
    Ok(Extraction {
        features,
        fit,
        sign_statistic: stats.skewness,
        fundamental,
        envelope_variation: envelope.variation,
        harmonics,
    })
}

/// The lowest local maximum of the fit band whose amplitude is at least half the band's
/// largest. Close to the body a street's harmonics can outgrow its fundamental (U' at x/c = 0.2
/// with h = 0.1 L peaks at the third harmonic) and the Gaussian fit locks onto the tallest line;
/// the passing frequency is still the lowest strong line. 0 for an empty band.
pub fn fundamental(spectrum: &Spectrum) -> f32 {
    fundamental_in(spectrum.band(F_MAX), spectrum.df())
}

/// [`fundamental`] of the fit band `band` (bins `1..`, spacing `df`) of any spectrum.
pub fn fundamental_in(band: &[f32], df: f32) -> f32 {
    let top = band.iter().fold(0.0f32, |m, &a| if a > m { a } else { m });
    let mut prev = 0.0f32;
    for (i, w) in band.windows(2).enumerate() {
        let &[a, next] = w else { break };
        if a >= 0.5 * top && a >= prev && a >= next && a > 0.0 {
            return (i + 1) as f32 * df;
        }
        prev = a;
    }
    // The largest line is the last bin of the band (or the band has one bin).
    band.iter()
        .rposition(|&a| a == top && a > 0.0)
        .map_or(0.0, |i| (i + 1) as f32 * df)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The per-set constructors keep every value, in order, under their set, and agree with
    /// the checked `from_slice` (which still refuses a wrong length).
    #[test]
    fn per_set_constructors_match_from_slice() {
        let values: [f32; MAX_FEATURES] = core::array::from_fn(|i| 0.5 + i as f32);
        let paper = FeatureVector::paper([0.5, 1.5, 2.5]);
        let enhanced = FeatureVector::enhanced(core::array::from_fn(|i| values[i]));
        let field = FeatureVector::field(core::array::from_fn(|i| values[i]));
        for v in [paper, enhanced, field] {
            assert_eq!(v.as_slice(), &values[..v.set.dim()]);
            assert_eq!(FeatureVector::from_slice(v.set, v.as_slice()), Some(v));
            assert_eq!(
                FeatureVector::from_slice(v.set, &values[..v.set.dim() - 1]),
                None
            );
        }
        assert_eq!(
            [paper.set, enhanced.set, field.set],
            [FeatureSet::Paper, FeatureSet::Enhanced, FeatureSet::Field]
        );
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
    fn fundamental_is_the_lowest_strong_line_not_the_tallest() {
        // A street close to the body: the third harmonic taller than the fundamental. Off the
        // bin grid, so the lines leak into their neighbours and the fit has a width.
        let df = crate::spectrum::bin_width();
        let f0 = 30.37 * df;
        let w: [f32; WINDOW_LEN] = core::array::from_fn(|n| {
            let ph = 2.0 * core::f32::consts::PI * f0 * n as f32 * crate::config::DT;
            0.8 * libm::cosf(ph) + 0.3 * libm::cosf(2.0 * ph) + 1.0 * libm::cosf(3.0 * ph)
        });
        let e = extract(&w, FeatureSet::Field).unwrap();
        assert!(
            (e.fit.mu - 3.0 * f0).abs() < df,
            "the fit takes the tallest line"
        );
        assert!(
            (e.fundamental - 30.0 * df).abs() < 1e-6,
            "{} vs {f0}",
            e.fundamental
        );
        // With the fundamental below half the tallest line it is no longer "strong".
        let w: [f32; WINDOW_LEN] = core::array::from_fn(|n| {
            let ph = 2.0 * core::f32::consts::PI * f0 * n as f32 * crate::config::DT;
            0.4 * libm::cosf(ph) + 1.0 * libm::cosf(3.0 * ph)
        });
        let e = extract(&w, FeatureSet::Field).unwrap();
        assert!(
            (e.fundamental - 91.0 * df).abs() < 1e-6,
            "{}",
            e.fundamental / df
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
