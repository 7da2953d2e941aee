//! `classify_window` on an arbitrary 4096-sample window, against every embedded library.
//!
//! The input bytes are read as little-endian `f32`s (4 bytes per sample, zero-padded to
//! `WINDOW_LEN` samples), so NaN, infinities, huge values, denormals and exact zeros all occur
//! naturally. Contract: never a panic; non-finite samples give an error; an `Ok` has a finite
//! nearest distance, a valid entry index and a label consistent with the vote.
//!
//! Besides the raw reading, a second window is derived from the same bytes by mapping each
//! sample to a finite value of moderate size (NaN/Inf replaced, magnitudes folded into
//! `[-1e3, 1e3]`) so the spectrum, the Gaussian fit and the kNN are reached on most inputs
//! instead of stopping at the NaN screen.
//!
//! Shared by the cargo-fuzz target `fuzz/fuzz_targets/classify_window.rs` and the stable proptests in
//! `classifier-core/tests/fuzz_properties.rs`.

use classifier_core::config::{K_MAX, WINDOW_LEN};
use classifier_core::default_library;
use classifier_core::features::{FeatureError, extract};
use classifier_core::spectrum::{Spectrum, SpectrumError, Taper};
use classifier_core::{ClassifyError, Table, classify, classify_window};
use std::sync::OnceLock;

fn libraries() -> &'static [Table<'static>; 3] {
    static LIBS: OnceLock<[Table<'static>; 3]> = OnceLock::new();
    LIBS.get_or_init(|| {
        [
            default_library::paper().expect("embedded paper library decodes"),
            default_library::enhanced().expect("embedded enhanced library decodes"),
            default_library::field().expect("embedded field library decodes"),
        ]
    })
}

/// The property: see the module documentation.
pub fn check(data: &[u8]) {
    let mut raw = Box::new([0.0f32; WINDOW_LEN]);
    for (x, c) in raw.iter_mut().zip(data.chunks(4)) {
        let mut b = [0u8; 4];
        b[..c.len()].copy_from_slice(c);
        *x = f32::from_le_bytes(b);
    }
    let mut tame = Box::new([0.0f32; WINDOW_LEN]);
    for (t, &x) in tame.iter_mut().zip(raw.iter()) {
        *t = if x.is_finite() { x % 1.0e3 } else { 0.0 };
    }
    // An odd first byte also tries the tamed window with a repeating period, which gives
    // the fit a clean spectral line now and then.
    if data.first().is_some_and(|b| b & 1 == 1) && data.len() > 8 {
        let period = (data.len() / 4).clamp(2, WINDOW_LEN);
        for i in period..WINDOW_LEN {
            tame[i] = tame[i % period];
        }
    }
    for (tamed, window) in [(false, &*raw), (true, &*tame)] {
        let finite = window.iter().all(|x| x.is_finite());
        for table in libraries() {
            // The extraction does not depend on k: extract once (k = 0, the library's default),
            // then classify the same extraction with the other k. Same results as calling
            // classify_window per k, at a third of the cost.
            let first = classify_window(table, window, 0);
            let mut results = vec![(0, first)];
            if let Ok(c) = &first {
                // Compared as Debug text, so a NaN field (finding 1) fails the clearer checks below.
                let again = classify(table, &c.extraction, 0);
                assert_eq!(format!("{again:?}"), format!("{first:?}"));
                for k in [1, K_MAX] {
                    results.push((k, classify(table, &c.extraction, k)));
                }
            }
            for (k, result) in results {
                match result {
                    Ok(c) => {
                        assert!(finite, "a window with non-finite samples classified");
                        let f = c.extraction.features.as_slice();
                        assert!(
                            c.nearest_distance.is_finite() && c.nearest_distance >= 0.0,
                            "nearest distance {} ({c:?})",
                            c.nearest_distance
                        );
                        assert!((c.nearest_index as usize) < table.len());
                        assert_eq!(c.label.vote_class(), c.class);
                        assert_eq!(c.votes, c.counts[c.class as usize]);
                        let k_used = if k == 0 { table.default_k() } else { k };
                        assert_eq!(c.k as usize, k_used.min(table.len()));
                        assert_eq!(f.len(), table.dim());
                        assert!(f.iter().all(|x| x.is_finite()), "features {f:?}");
                        assert_eq!(c.extraction.features.set, table.feature_set());
                    }
                    Err(ClassifyError::Features(FeatureError::Spectrum(
                        SpectrumError::NonFinite { index },
                    ))) => {
                        // Finite but huge samples may overflow the mean or the FFT: an error,
                        // which is fine. Samples below 1e3 in magnitude never may.
                        assert!(index < WINDOW_LEN);
                        assert!(!tamed, "NonFinite at {index} for a tamed window");
                    }
                    Err(ClassifyError::Features(FeatureError::Fit(_))) => {}
                    Err(e) => panic!("unexpected error for a valid table and k: {e:?}"),
                }
            }
        }
        // The spectrum on its own (both tapers): non-finite input is an error, and moderate
        // input gives finite, non-negative amplitudes.
        let mut s = Box::new(Spectrum::new());
        for taper in [Taper::Rectangular, Taper::Hann] {
            match s.recompute(window, taper) {
                Ok(()) => {
                    assert!(finite);
                    if tamed {
                        assert!(s.amplitudes().iter().all(|a| a.is_finite() && *a >= 0.0));
                    }
                }
                Err(SpectrumError::NonFinite { index }) => {
                    assert!(index < WINDOW_LEN && !tamed);
                }
            }
        }
        let _ = extract(window, classifier_core::FeatureSet::Paper);
    }
}
