//! The regime features of the lead channel: the field feature set ([`crate::features::field`])
//! computed from its decimated series instead of its full-rate window. The same descriptors
//! of the same band (`0 < f <= 5`, same bins); what differs is the white noise the moments
//! are corrected for, measured in the band the decimated spectrum has above the fit band
//! (`5 < f < 6.25`; block averages of white noise are white, with an eighth of its variance).

use super::spectrum::{BlockSpectrum, block_bin_width, fit_band_end};
use crate::config::{ARRAY_BLOCKS, F_MAX};
use crate::features::field::{self, FIELD_DIM};
use crate::features::{fundamental_in, moments_about};
use crate::fit::fit_gaussian;

/// The lead channel's regime features and passing frequency.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lead {
    /// The field features; `None` when the Gaussian fit failed (a far wake under the noise).
    pub features: Option<[f32; FIELD_DIM]>,
    /// The passing frequency (the lowest strong line of the fit band; 0 for an empty one).
    pub fundamental: f32,
}

/// The lead features of `blocks`, computing their spectrum in `spectrum`.
pub fn lead_features(blocks: &[f32; ARRAY_BLOCKS], spectrum: &mut BlockSpectrum) -> Lead {
    spectrum.recompute(blocks);
    let amp = spectrum.amplitudes();
    let df = block_bin_width();
    let last = fit_band_end().min(amp.len().saturating_sub(1)).max(1);
    let fundamental = fundamental_in(amp.get(1..=last).unwrap_or(&[]), df);
    let Ok(fit) = fit_gaussian(amp, df, F_MAX) else {
        return Lead {
            features: None,
            fundamental,
        };
    };
    let m = moments_about(blocks, spectrum.mean());
    let noise = field::noise_variance_in(amp, ARRAY_BLOCKS, last + 1).min(0.9 * (m.std * m.std));
    let envelope = field::envelope_of(blocks, m.mean, noise);
    let c = field::candidates_in(&m, amp, df, last, ARRAY_BLOCKS, &fit, noise);
    Lead {
        features: Some(field::stored(c, envelope)),
        fundamental,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{ARRAY_DECIMATION, DT, WINDOW_LEN};
    use crate::features::{FeatureSet, extract};

    /// A wake-like signal (a street's fundamental and harmonics with a slow envelope) has
    /// nearly the same field features decimated as at full rate: the same bins, the same
    /// fit, the same shape statistics (the block average leaves the band nearly untouched).
    #[test]
    fn decimated_features_follow_the_full_rate_ones() {
        let tau = 2.0 * core::f32::consts::PI;
        let f0 = 1.07f32;
        let w: [f32; WINDOW_LEN] = core::array::from_fn(|n| {
            let t = n as f32 * DT;
            let env = 1.0 + 0.2 * libm::sinf(0.3 * t);
            let ph = tau * f0 * t;
            env * (libm::cosf(ph) + 0.3 * libm::cosf(2.0 * ph + 0.5))
        });
        let blocks: [f32; ARRAY_BLOCKS] = core::array::from_fn(|b| {
            w[b * ARRAY_DECIMATION..(b + 1) * ARRAY_DECIMATION]
                .iter()
                .sum::<f32>()
                / ARRAY_DECIMATION as f32
        });
        let lead = lead_features(&blocks, &mut BlockSpectrum::new());
        let full = extract(&w, FeatureSet::Field).unwrap();
        let got = lead.features.unwrap();
        assert!((lead.fundamental - full.fundamental).abs() < 1e-6);
        // The block average's response at f: sinc(f D dt) / sinc(f dt).
        let response = |f: f32| {
            let s = |y: f32| libm::sinf(core::f32::consts::PI * y) / (core::f32::consts::PI * y);
            s(f * ARRAY_DECIMATION as f32 * DT) / s(f * DT)
        };
        for (j, (a, b)) in got.iter().zip(full.features.as_slice()).enumerate() {
            let name = field::NAMES[j];
            // The harmonic ratio sees the response (-1.2% at f0, -4.8% at 2 f0); the envelope
            // statistics, being small, wobble.
            let expected = if name == "ln_h2_h1" {
                libm::logf(response(2.0 * f0) / response(f0))
            } else {
                0.0
            };
            let tol = if name.contains("envelope") { 0.3 } else { 0.02 };
            assert!((a - b - expected).abs() < tol, "{name}: {a} vs {b}");
        }
    }
}
