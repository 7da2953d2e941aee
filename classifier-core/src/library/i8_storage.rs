//! The i8 row storage ([`Storage::I8`](super::Storage::I8)): one signed byte per feature value,
//! `x = center_j + e * step_j`.

use crate::config::MAX_FEATURES;

/// The stored byte of `x` for a feature with `center` and `step`: `round((x - center) / step)`
/// saturated to [-127, 127].
pub fn quantize(x: f32, center: f32, step: f32) -> i8 {
    let e = libm::roundf((x - center) / step);
    if e.is_nan() {
        0
    } else {
        e.clamp(-127.0, 127.0) as i8
    }
}

/// Steps of an [`Storage::I8`](super::Storage::I8) table over entry-major `features`: the largest deviation of each
/// feature from `center`, over 127, so no entry saturates.
pub fn i8_steps(features: &[f32], center: &[f32]) -> heapless::Vec<f32, MAX_FEATURES> {
    let dim = center.len();
    let mut step: heapless::Vec<f32, MAX_FEATURES> = heapless::Vec::new();
    for (j, &c) in center.iter().enumerate().take(MAX_FEATURES) {
        let spread = features
            .chunks_exact(dim.max(1))
            .map(|row| libm::fabsf(row.get(j).copied().unwrap_or(c) - c))
            .fold(0.0f32, f32::max);
        let s = spread / 127.0;
        let _ = step.push(if s.is_finite() && s > 0.0 { s } else { 1.0 });
    }
    step
}
