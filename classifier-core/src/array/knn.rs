//! The k nearest entries of an array table to a window's features, over the features the
//! window has (a faulty channel's are left out, and the distance is rescaled to the full
//! dimension so one rejection threshold serves every fault pattern).

use super::features::ArrayFeatures;
use super::table::ArrayTable;
use crate::config::{ARRAY_MAX_FEATURES, K_MAX};

/// One neighbour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArrayNeighbour {
    /// Entry index.
    pub index: usize,
    /// Scaled Euclidean distance.
    pub distance: f32,
}

/// The `k` nearest (`k` at most [`K_MAX`]), nearest first, ties to the lower index; returns
/// how many were found (fewer only for a table smaller than `k`).
pub fn nearest_masked(
    table: &ArrayTable<'_>,
    query: &ArrayFeatures,
    k: usize,
    out: &mut [ArrayNeighbour; K_MAX],
) -> usize {
    let header = table.header();
    let dim = header.dim().min(query.dim).min(ARRAY_MAX_FEATURES);
    let k = k.clamp(1, K_MAX);
    // The query, centred and scaled once; invalid features get weight 0.
    let mut q = [0.0f32; ARRAY_MAX_FEATURES];
    let mut s = [0.0f32; ARRAY_MAX_FEATURES];
    let mut used = 0usize;
    let wanted = q
        .iter_mut()
        .zip(&mut s)
        .zip(&query.values)
        .zip(&query.valid);
    for (j, (((q, s), &value), &valid)) in wanted.enumerate().take(dim) {
        if valid {
            let scale = header.scale.get(j).copied().unwrap_or(1.0);
            *s = scale;
            *q = value * scale;
            used += 1;
        }
    }
    let stretch = if used > 0 {
        header.dim() as f32 / used as f32
    } else {
        1.0
    };
    let mut found = 0usize;
    for i in 0..table.len() {
        let worst = match out.get(k - 1) {
            Some(n) if found == k => n.distance,
            _ => f32::INFINITY,
        };
        // Squared distances, compared before the rescaling and square root.
        let limit = worst * worst / stretch;
        let row = table.row_bytes(i);
        let mut d2 = 0.0f32;
        for ((b, q), s) in row.chunks_exact(4).take(dim).zip(&q).zip(&s) {
            let x = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
            let d = q - s * x;
            d2 += d * d;
            if d2 > limit {
                break;
            }
        }
        if d2 > limit {
            continue;
        }
        let distance = crate::math::sqrtf(d2 * stretch);
        if found == k && distance >= worst {
            continue;
        }
        // Insertion into the sorted list, through `get` so that no index can panic.
        let mut pos = if found < k { found } else { k - 1 };
        while let Some(prev) = pos.checked_sub(1).and_then(|p| out.get(p).copied()) {
            if prev.distance <= distance {
                break;
            }
            if let Some(slot) = out.get_mut(pos) {
                *slot = prev;
            }
            pos -= 1;
        }
        if let Some(slot) = out.get_mut(pos) {
            *slot = ArrayNeighbour { index: i, distance };
        }
        if found < k {
            found += 1;
        }
    }
    found
}
