//! The array library's trained regime model: a softmax regression (no hidden layer) or a
//! one-hidden-layer tanh network over the standardized array features, whose top
//! probability is the answer's confidence.
//!
//! Its section of the library is f32 little-endian, read in place:
//! `center (dim), inv_scale (dim), w1 (hidden x dim, row-major), b1 (hidden),
//! w2 (CLASSES x width, row-major), b2 (CLASSES)`, `width` = `hidden`, or `dim` without a
//! hidden layer. The inputs are `z_j = clamp((x_j - center_j) inv_scale_j, -Z_LIMIT,
//! Z_LIMIT)`, and 0 (the training mean) for a feature the window does not have: the model
//! was trained with dead channels, so a missing feature is a pattern it has seen.
//!
//! The sums run in a fixed order in f32, and `tanhf` / `expf` are libm's, so the host and
//! the Cortex-M4F compute the same bits.

use crate::config::{ARRAY_MAX_FEATURES, ARRAY_MODEL_MAX_HIDDEN};
use crate::label::WakeLabel;

/// Labels the model tells apart, in [`WakeLabel::ALL`]'s order.
pub const CLASSES: usize = WakeLabel::ALL.len();

/// A standardized input's magnitude is clamped to this many standard deviations: one wild
/// feature cannot saturate every hidden unit.
pub const Z_LIMIT: f32 = 8.0;

/// The hidden layer's buffer: the activations, or the inputs themselves without one.
const WIDTH_MAX: usize = if ARRAY_MAX_FEATURES > ARRAY_MODEL_MAX_HIDDEN {
    ARRAY_MAX_FEATURES
} else {
    ARRAY_MODEL_MAX_HIDDEN
};

/// The f32 count of a model of `dim` inputs and `hidden` units (0: softmax regression).
pub const fn model_len(dim: usize, hidden: usize) -> usize {
    let width = if hidden == 0 { dim } else { hidden };
    2 * dim + hidden * dim + hidden + CLASSES * width + CLASSES
}

/// A model section, checked for its length and finiteness, borrowed in place.
#[derive(Clone, Copy, Debug)]
pub struct RegimeModel<'a> {
    bytes: &'a [u8],
    dim: usize,
    hidden: usize,
}

/// What the model says of a window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RegimeBelief {
    /// The most probable label.
    pub label: WakeLabel,
    /// Its probability.
    pub confidence: f32,
}

fn f32s(bytes: &[u8]) -> impl Iterator<Item = f32> + '_ {
    bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

impl<'a> RegimeModel<'a> {
    /// The model of `bytes` for `dim` features and `hidden` units; `None` when the section is
    /// not exactly such a model of finite numbers (or the sizes exceed the capacities).
    pub fn new(bytes: &'a [u8], dim: usize, hidden: usize) -> Option<Self> {
        let ok = dim > 0
            && dim <= ARRAY_MAX_FEATURES
            && hidden <= ARRAY_MODEL_MAX_HIDDEN
            && bytes.len() == 4 * model_len(dim, hidden)
            && f32s(bytes).all(f32::is_finite)
            && {
                // Inverse scales are positive: a zero would silence a feature for good.
                let inv = bytes.get(4 * dim..8 * dim).unwrap_or(&[]);
                f32s(inv).all(|s| s > 0.0)
            };
        ok.then_some(RegimeModel { bytes, dim, hidden })
    }

    /// Hidden units (0: softmax regression).
    pub fn hidden(&self) -> usize {
        self.hidden
    }

    /// The section's `len` f32s from f32 index `start`, as bytes.
    fn section(&self, start: usize, len: usize) -> &'a [u8] {
        self.bytes.get(4 * start..4 * (start + len)).unwrap_or(&[])
    }

    /// The standardized inputs of `values` (0 where `valid` is false or the value is not
    /// finite) into `z`.
    fn inputs(&self, values: &[f32], valid: &[bool], z: &mut [f32; ARRAY_MAX_FEATURES]) {
        let center = f32s(self.section(0, self.dim));
        let inv = f32s(self.section(self.dim, self.dim));
        for ((((z, &x), &ok), c), s) in z.iter_mut().zip(values).zip(valid).zip(center).zip(inv) {
            *z = if ok && x.is_finite() {
                ((x - c) * s).clamp(-Z_LIMIT, Z_LIMIT)
            } else {
                0.0
            };
        }
    }

    /// The probability of each label ([`WakeLabel::ALL`]'s order) of a window's features
    /// (`values[j]` counts where `valid[j]`).
    pub fn probabilities(&self, values: &[f32], valid: &[bool]) -> [f32; CLASSES] {
        let (dim, hidden) = (self.dim, self.hidden);
        let mut z = [0.0f32; ARRAY_MAX_FEATURES];
        self.inputs(values, valid, &mut z);
        let z = z.get(..dim).unwrap_or(&[]);
        let mut a = [0.0f32; WIDTH_MAX];
        let width = if hidden == 0 { dim } else { hidden };
        if hidden == 0 {
            for (a, &x) in a.iter_mut().zip(z) {
                *a = x;
            }
        } else {
            let b1 = f32s(self.section(2 * dim + hidden * dim, hidden));
            for (i, (a, b)) in a.iter_mut().zip(b1).enumerate() {
                let row = self.section(2 * dim + i * dim, dim);
                let s = f32s(row).zip(z).fold(b, |s, (w, &x)| s + w * x);
                *a = libm::tanhf(s);
            }
        }
        let a = a.get(..width).unwrap_or(&[]);
        let out = 2 * dim + hidden * dim + hidden;
        let b2 = f32s(self.section(out + CLASSES * width, CLASSES));
        let mut logits = [0.0f32; CLASSES];
        for (k, (l, b)) in logits.iter_mut().zip(b2).enumerate() {
            let row = self.section(out + k * width, width);
            *l = f32s(row).zip(a).fold(b, |s, (w, &x)| s + w * x);
        }
        softmax(logits)
    }

    /// The most probable label and its probability (ties to the earlier label).
    pub fn belief(&self, values: &[f32], valid: &[bool]) -> RegimeBelief {
        let p = self.probabilities(values, valid);
        let mut best = RegimeBelief {
            label: WakeLabel::Vk,
            confidence: p.first().copied().unwrap_or(0.0),
        };
        for (&label, &q) in WakeLabel::ALL.iter().zip(&p) {
            if q > best.confidence {
                best = RegimeBelief {
                    label,
                    confidence: q,
                };
            }
        }
        best
    }
}

/// `exp(l - max) / sum`: finite for finite logits.
fn softmax(logits: [f32; CLASSES]) -> [f32; CLASSES] {
    let m = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let e = logits.map(|l| libm::expf(l - m));
    let s: f32 = e.iter().sum();
    e.map(|x| x / s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn section(values: &[f32]) -> Vec<u8> {
        values.iter().flat_map(|x| x.to_le_bytes()).collect()
    }

    /// The f64 reference: the same formulas, written out with indices.
    fn reference(p: &[f32], dim: usize, hidden: usize, x: &[f32], valid: &[bool]) -> [f64; 5] {
        let g = |i: usize| f64::from(p[i]);
        let z: Vec<f64> = (0..dim)
            .map(|j| {
                if valid[j] {
                    ((f64::from(x[j]) - g(j)) * g(dim + j)).clamp(-8.0, 8.0)
                } else {
                    0.0
                }
            })
            .collect();
        let (a, width) = if hidden == 0 {
            (z.clone(), dim)
        } else {
            let b1 = 2 * dim + hidden * dim;
            let a = (0..hidden)
                .map(|i| {
                    let s: f64 = (0..dim).map(|j| g(2 * dim + i * dim + j) * z[j]).sum();
                    (s + g(b1 + i)).tanh()
                })
                .collect();
            (a, hidden)
        };
        let out = 2 * dim + hidden * dim + hidden;
        let l: [f64; 5] = core::array::from_fn(|k| {
            g(out + 5 * width + k)
                + (0..width)
                    .map(|i| g(out + k * width + i) * a[i])
                    .sum::<f64>()
        });
        let m = l.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let e = l.map(|v| (v - m).exp());
        let s: f64 = e.iter().sum();
        e.map(|v| v / s)
    }

    /// Random weights and inputs, with and without a hidden layer and with missing
    /// features: the f32 inference agrees with the f64 reference.
    #[test]
    fn agrees_with_an_f64_reference() {
        let mut rng = ChaCha8Rng::seed_from_u64(22);
        for (dim, hidden) in [(48, 0), (48, 48), (7, 3), (48, ARRAY_MODEL_MAX_HIDDEN)] {
            let p: Vec<f32> = (0..model_len(dim, hidden))
                .map(|i| {
                    if (dim..2 * dim).contains(&i) {
                        rng.random_range(0.2..3.0)
                    } else {
                        rng.random_range(-1.0..1.0)
                    }
                })
                .collect();
            let bytes = section(&p);
            let model = RegimeModel::new(&bytes, dim, hidden).unwrap();
            for _ in 0..50 {
                let x: Vec<f32> = (0..dim).map(|_| rng.random_range(-6.0..6.0)).collect();
                let valid: Vec<bool> = (0..dim).map(|_| rng.random_bool(0.85)).collect();
                let got = model.probabilities(&x, &valid);
                let want = reference(&p, dim, hidden, &x, &valid);
                for (g, w) in got.iter().zip(want) {
                    assert!(
                        (f64::from(*g) - w).abs() < 2e-5,
                        "{dim}/{hidden}: {g} vs {w}"
                    );
                }
                let best = model.belief(&x, &valid);
                let top = (0..5).max_by(|&a, &b| want[a].total_cmp(&want[b])).unwrap();
                if want
                    .iter()
                    .filter(|&&w| (w - want[top]).abs() < 1e-4)
                    .count()
                    == 1
                {
                    assert_eq!(best.label as usize, top);
                }
            }
        }
    }

    #[test]
    fn refuses_sections_of_the_wrong_size_or_not_finite() {
        let (dim, hidden) = (6, 4);
        let p = vec![0.5f32; model_len(dim, hidden)];
        let bytes = section(&p);
        assert!(RegimeModel::new(&bytes, dim, hidden).is_some());
        assert!(RegimeModel::new(&bytes[..bytes.len() - 4], dim, hidden).is_none());
        assert!(RegimeModel::new(&bytes[..bytes.len() - 1], dim, hidden).is_none());
        assert!(RegimeModel::new(&bytes, dim, hidden + 1).is_none());
        assert!(RegimeModel::new(&bytes, dim, ARRAY_MODEL_MAX_HIDDEN + 1).is_none());
        assert!(RegimeModel::new(&[], dim, hidden).is_none());
        let mut nan = p.clone();
        nan[3] = f32::NAN;
        assert!(RegimeModel::new(&section(&nan), dim, hidden).is_none());
        let mut zero_scale = p;
        zero_scale[dim] = 0.0;
        assert!(RegimeModel::new(&section(&zero_scale), dim, hidden).is_none());
    }

    /// Extreme inputs (clamped) and every feature missing give probabilities that sum to 1.
    #[test]
    fn probabilities_stay_finite() {
        let (dim, hidden) = (5, 3);
        let p: Vec<f32> = (0..model_len(dim, hidden))
            .map(|i| if i < dim { 0.0 } else { 50.0 })
            .collect();
        let bytes = section(&p);
        let m = RegimeModel::new(&bytes, dim, hidden).unwrap();
        for (x, valid) in [
            ([f32::MAX; 5], [true; 5]),
            ([f32::NAN; 5], [true; 5]),
            ([1.0; 5], [false; 5]),
        ] {
            let q = m.probabilities(&x, &valid);
            assert!(q.iter().all(|v| v.is_finite()));
            assert!((q.iter().sum::<f32>() - 1.0).abs() < 1e-5, "{q:?}");
        }
    }
}
