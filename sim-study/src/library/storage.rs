//! How a field library stores its rows: weighted z-scores as i8 codes, in ascending order of
//! feature 0's code (the order the kNN's ordered search reads).

use classifier_core::WakeLabel;
use classifier_core::features::{FeatureSet, field};
use classifier_core::library::{LibraryHeader, Scaling, Storage, i8_steps, quantize};

/// A field library's scaling of entry-major `features`: z-scores over them, times the
/// features' distance weights ([`field::WEIGHTS`]).
pub(crate) fn field_scaling(features: &[f32]) -> Scaling {
    let mut s = Scaling::standardize(FeatureSet::Field.dim(), features);
    s.scale
        .iter_mut()
        .zip(field::WEIGHTS)
        .for_each(|(x, w)| *x *= w);
    s
}

/// The entries in ascending order of feature 0's stored i8 code (a stable sort: equal codes keep
/// their order), the order in which the kNN search reads only the entries near the query
/// ([`Table::first_ascending`]).
pub(crate) fn ascending_first_code(
    header: &LibraryHeader,
    features: Vec<f32>,
    labels: Vec<WakeLabel>,
    sources: Vec<usize>,
) -> (Vec<f32>, Vec<WakeLabel>, Vec<usize>) {
    let dim = header.feature_set.dim();
    let (Storage::I8 { step }, Some(&center)) = (&header.storage, header.scaling.center.first())
    else {
        return (features, labels, sources);
    };
    let step = step.first().copied().unwrap_or(1.0);
    let mut order: Vec<usize> = (0..labels.len()).collect();
    order.sort_by_key(|&i| quantize(features[i * dim], center, step));
    (
        order
            .iter()
            .flat_map(|&i| features[i * dim..(i + 1) * dim].iter().copied())
            .collect(),
        order.iter().map(|&i| labels[i]).collect(),
        order.iter().map(|&i| sources[i]).collect(),
    )
}

/// Quantile of each feature's absolute deviation from the library centre that the i8 range
/// spans in a field library (the few entries beyond it are stored saturated).
pub const FIELD_STEP_QUANTILE: f64 = 1.0;

/// i8 storage whose per-feature steps are the `quantile` of the absolute deviations from
/// `center`, over 127 ([`i8_steps`] for a quantile of 1).
pub(crate) fn quantile_storage(features: &[f32], center: &[f32], quantile: f64) -> Storage {
    let mut step = i8_steps(features, center);
    if quantile >= 1.0 {
        return Storage::I8 { step };
    }
    let dim = center.len().max(1);
    for (j, s) in step.iter_mut().enumerate() {
        let mut dev: Vec<f32> = features
            .chunks_exact(dim)
            .map(|row| (row[j] - center[j]).abs())
            .collect();
        if dev.is_empty() {
            continue;
        }
        dev.sort_by(f32::total_cmp);
        let i = ((dev.len() - 1) as f64 * quantile).round() as usize;
        let q = dev[i.min(dev.len() - 1)] / 127.0;
        if q.is_finite() && q > 0.0 {
            *s = q;
        }
    }
    Storage::I8 { step }
}

/// `features` after the i8 round trip of `header`'s storage.
pub(crate) fn dequantized(header: &LibraryHeader, features: &[f32]) -> Vec<f32> {
    let Storage::I8 { step } = &header.storage else {
        return features.to_vec();
    };
    let center = &header.scaling.center;
    let dim = center.len().max(1);
    features
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            let j = i % dim;
            center[j] + f32::from(quantize(x, center[j], step[j])) * step[j]
        })
        .collect()
}
