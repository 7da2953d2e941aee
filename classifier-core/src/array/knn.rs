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
    for j in 0..dim {
        if query.valid[j] {
            let scale = header.scale.get(j).copied().unwrap_or(1.0);
            s[j] = scale;
            q[j] = query.values[j] * scale;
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
        let worst = if found == k {
            out[k - 1].distance
        } else {
            f32::INFINITY
        };
        // Squared distances, compared before the rescaling and square root.
        let limit = worst * worst / stretch;
        let row = table.row_bytes(i);
        let mut d2 = 0.0f32;
        for (j, b) in row.chunks_exact(4).take(dim).enumerate() {
            let x = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
            let d = q[j] - s[j] * x;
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
        let mut pos = if found < k { found } else { k - 1 };
        while pos > 0 && out[pos - 1].distance > distance {
            out[pos] = out[pos - 1];
            pos -= 1;
        }
        out[pos] = ArrayNeighbour { index: i, distance };
        if found < k {
            found += 1;
        }
    }
    found
}
