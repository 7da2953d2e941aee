//! The k nearest entries of an array table to a window's features, over the features the
//! window has (a faulty channel's are left out, and the distance is rescaled to the full
//! dimension so one rejection threshold serves every fault pattern).
//!
//! The table stores i8 codes in units of one step of the standardized features
//! ([`super::table`]); the query is coded in sixteenths of that step ([`QUERY_FINE_BITS`]),
//! so the squared distance is an exact integer sum: the same on every target, ties decided
//! exactly (to the lower index), and a multiply-accumulate per feature on the Cortex-M4.

use super::features::ArrayFeatures;
use super::table::ArrayTable;
use crate::config::{ARRAY_MAX_FEATURES, K_MAX};

/// The query's codes are in `2^-QUERY_FINE_BITS` steps: its own rounding adds at most a
/// 32nd of a step per feature to a distance, against the stored codes' half step.
pub const QUERY_FINE_BITS: u32 = 4;

/// The query's codes are clamped to this magnitude in fine units (512 steps: hundreds of
/// standard deviations, so a query that far out is beyond any rejection distance whether
/// clamped or not), so that [`CHECK_EVERY`] squared differences fit an `i32` sum.
const QUERY_LIMIT: f32 = (1u32 << 13) as f32;

/// The largest fine difference, squared, [`CHECK_EVERY`] times, fits an `i32`.
const _: () = assert!(
    ((1i64 << 13) + (127 << QUERY_FINE_BITS)).pow(2) * (CHECK_EVERY as i64) < i32::MAX as i64
);

/// Features between two checks of the partial distance against the k-th nearest.
const CHECK_EVERY: usize = 8;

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
    // The usable features' indices and the query's fine codes, packed.
    let fine = (1u32 << QUERY_FINE_BITS) as f32 / header.code_step;
    let mut which = [0u8; ARRAY_MAX_FEATURES];
    let mut q = [0i32; ARRAY_MAX_FEATURES];
    let mut used = 0usize;
    for (j, (&value, &valid)) in query.values.iter().zip(&query.valid).enumerate().take(dim) {
        let (Some(&center), Some(&scale)) = (header.center.get(j), header.scale.get(j)) else {
            continue;
        };
        if let (true, Some(w), Some(c)) = (valid, which.get_mut(used), q.get_mut(used)) {
            let z = libm::roundf((value - center) * scale * fine);
            // `as` maps NaN to 0; the clamp keeps every square in range.
            *c = z.clamp(-QUERY_LIMIT, QUERY_LIMIT) as i32;
            *w = j as u8;
            used += 1;
        }
    }
    let which = which.get(..used).unwrap_or(&[]);
    let q = q.get(..used).unwrap_or(&[]);
    // (squared fine distance, entry), nearest first.
    let mut best = [(0i64, 0usize); K_MAX];
    let mut found = 0usize;
    for i in 0..table.len() {
        let limit = match best.get(k - 1) {
            Some(&(d, _)) if found == k => d,
            _ => i64::MAX,
        };
        let row = table.row_codes(i);
        let d2 = if used == dim {
            partial_distance_all(row, q, limit)
        } else {
            partial_distance(row, which, q, limit)
        };
        if found == k && d2 >= limit {
            continue;
        }
        // Insertion into the sorted list, through `get` so that no index can panic; an equal
        // distance stays after the earlier entry.
        let mut pos = if found < k { found } else { k - 1 };
        while let Some(prev) = pos.checked_sub(1).and_then(|p| best.get(p).copied()) {
            if prev.0 <= d2 {
                break;
            }
            if let Some(slot) = best.get_mut(pos) {
                *slot = prev;
            }
            pos -= 1;
        }
        if let Some(slot) = best.get_mut(pos) {
            *slot = (d2, i);
        }
        if found < k {
            found += 1;
        }
    }
    // Distances in standardized units, rescaled from the used features to the full dimension.
    let stretch = if used > 0 {
        header.dim() as f32 / used as f32
    } else {
        1.0
    };
    let unit = header.code_step / (1u32 << QUERY_FINE_BITS) as f32;
    for (n, &(d2, index)) in out.iter_mut().zip(&best).take(found) {
        *n = ArrayNeighbour {
            index,
            distance: unit * crate::math::sqrtf(d2 as f32 * stretch),
        };
    }
    found
}

/// `sum_j (q_j - 2^QUERY_FINE_BITS e_j)^2` over the used features `which` of a row of codes,
/// stopping early (with a partial sum above `limit`) once it exceeds `limit`.
#[inline(always)]
fn partial_distance(row: &[u8], which: &[u8], q: &[i32], limit: i64) -> i64 {
    let mut d2 = 0i64;
    let mut pairs = which.iter().zip(q);
    loop {
        let mut chunk = 0i32;
        let mut any = false;
        for (&j, &qj) in pairs.by_ref().take(CHECK_EVERY) {
            let e = row.get(usize::from(j)).map_or(0, |&b| i32::from(b as i8));
            let d = qj - (e << QUERY_FINE_BITS);
            chunk += d * d;
            any = true;
        }
        d2 += i64::from(chunk);
        if !any || d2 > limit {
            return d2;
        }
    }
}

/// [`partial_distance`] when every feature is used: the row and the query side by side.
#[inline(always)]
fn partial_distance_all(row: &[u8], q: &[i32], limit: i64) -> i64 {
    let mut d2 = 0i64;
    let (rows, row_tail) = row.as_chunks::<CHECK_EVERY>();
    let (qs, q_tail) = q.as_chunks::<CHECK_EVERY>();
    for (r, q) in rows.iter().zip(qs) {
        let mut chunk = 0i32;
        for (&b, &qj) in r.iter().zip(q) {
            let d = qj - (i32::from(b as i8) << QUERY_FINE_BITS);
            chunk += d * d;
        }
        d2 += i64::from(chunk);
        if d2 > limit {
            return d2;
        }
    }
    let mut chunk = 0i32;
    for (&b, &qj) in row_tail.iter().zip(q_tail) {
        let d = qj - (i32::from(b as i8) << QUERY_FINE_BITS);
        chunk += d * d;
    }
    d2 + i64::from(chunk)
}
