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

/// [`partial_distance_kept`] writes out a full row's six checks.
const _: () = assert!(ARRAY_MAX_FEATURES == 6 * CHECK_EVERY);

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
    let row_len = header.dim();
    let dim = row_len.min(query.dim).min(ARRAY_MAX_FEATURES);
    // The usable features' indices and the query's fine codes, packed.
    let fine = (1u32 << QUERY_FINE_BITS) as f32 / header.code_step;
    let mut which = [0u8; ARRAY_MAX_FEATURES];
    let mut q = [0i32; ARRAY_MAX_FEATURES];
    // The same codes in the features' own places, and `keep[j]` all ones where feature j is
    // used, zero where not.
    let mut q_at = [0i32; ARRAY_MAX_FEATURES];
    let mut keep = [0i32; ARRAY_MAX_FEATURES];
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
            if let (Some(at), Some(m)) = (q_at.get_mut(j), keep.get_mut(j)) {
                (*at, *m) = (*c, -1);
            }
        }
    }
    let mut nearest = Nearest::new(k);
    let rows = table.codes().chunks_exact(row_len.max(1));
    let full = table.codes().as_chunks::<ARRAY_MAX_FEATURES>().0;
    if used == ARRAY_MAX_FEATURES && row_len == ARRAY_MAX_FEATURES {
        // The full array with every feature: rows of a size known here, so the scan has no
        // per-row bounds or chunk arithmetic left (the firmware's budget is spent here).
        nearest.scan(full.iter(), |row, limit| {
            partial_distance_all(row, &q, limit)
        });
    } else if row_len == ARRAY_MAX_FEATURES {
        // The full array with features missing (a faulty channel's): the same unrolled rows,
        // the missing features' differences masked to zero rather than the rest gathered.
        // The first check's features are the lead's own (never a faulty channel's): when all
        // of them are used, most rows are abandoned before any difference is masked.
        if keep.iter().take(CHECK_EVERY).all(|&m| m == -1) {
            nearest.scan(full.iter(), |row, limit| {
                partial_distance_kept::<true>(row, &q_at, &keep, limit)
            });
        } else {
            nearest.scan(full.iter(), |row, limit| {
                partial_distance_kept::<false>(row, &q_at, &keep, limit)
            });
        }
    } else if used == dim {
        // A query of fewer features than the rows compares their first `used` only.
        let q = q.get(..used).unwrap_or(&[]);
        nearest.scan(rows, |row, limit| {
            partial_distance_all(row.get(..used).unwrap_or(row), q, limit)
        });
    } else {
        let which = which.get(..used).unwrap_or(&[]);
        let q = q.get(..used).unwrap_or(&[]);
        nearest.scan(rows, |row, limit| partial_distance(row, which, q, limit));
    }
    // Distances in standardized units, rescaled from the used features to the full dimension.
    let stretch = if used > 0 {
        row_len as f32 / used as f32
    } else {
        1.0
    };
    let unit = header.code_step / (1u32 << QUERY_FINE_BITS) as f32;
    for (n, &(d2, index)) in out.iter_mut().zip(&nearest.best).take(nearest.found) {
        *n = ArrayNeighbour {
            index,
            distance: unit * crate::math::sqrtf(d2 as f32 * stretch),
        };
    }
    nearest.found
}

/// The nearest entries so far: (squared fine distance, entry), nearest first.
struct Nearest {
    best: [(i64, usize); K_MAX],
    k: usize,
    found: usize,
}

impl Nearest {
    fn new(k: usize) -> Self {
        Nearest {
            best: [(0, 0); K_MAX],
            k: k.clamp(1, K_MAX),
            found: 0,
        }
    }

    /// Offers every row in index order. `distance(row, limit)` is the row's squared
    /// distance, or any partial sum above `limit` (the k-th nearest's, kept in a local
    /// so the loop does not reload it).
    #[inline(always)]
    fn scan<'r, R: ?Sized + 'r>(
        &mut self,
        rows: impl Iterator<Item = &'r R>,
        distance: impl Fn(&R, i64) -> i64,
    ) {
        let mut limit = i64::MAX;
        for (i, row) in rows.enumerate() {
            let d2 = distance(row, limit);
            // Until k are found nothing is at `i64::MAX`; after, an equal distance loses to
            // the earlier entry.
            if d2 < limit {
                limit = self.insert(d2, i);
            }
        }
    }

    /// Inserts entry `i` at `d2` after every entry not farther (they have lower indices),
    /// through `get` so that no index can panic; returns the new limit: the k-th nearest's
    /// distance once k are found, `i64::MAX` before.
    #[inline(never)]
    fn insert(&mut self, d2: i64, i: usize) -> i64 {
        let k = self.k;
        let mut pos = self.found.min(k - 1);
        while let Some(prev) = pos.checked_sub(1).and_then(|p| self.best.get(p).copied()) {
            if prev.0 <= d2 {
                break;
            }
            if let Some(slot) = self.best.get_mut(pos) {
                *slot = prev;
            }
            pos -= 1;
        }
        if let Some(slot) = self.best.get_mut(pos) {
            *slot = (d2, i);
        }
        if self.found < k {
            self.found += 1;
        }
        match self.best.get(k - 1) {
            Some(&(d, _)) if self.found == k => d,
            _ => i64::MAX,
        }
    }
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
        d2 += i64::from(chunk_distance(r, q));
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

/// The squared fine distance of one check's features: the query's codes against a row's.
#[inline(always)]
fn chunk_distance(row: &[u8; CHECK_EVERY], q: &[i32; CHECK_EVERY]) -> i32 {
    let mut sum = 0i32;
    for (&b, &qj) in row.iter().zip(q) {
        let d = qj - (i32::from(b as i8) << QUERY_FINE_BITS);
        sum += d * d;
    }
    sum
}

/// [`partial_distance_all`] over a full row with each difference ANDed with `keep` (all ones
/// or zero): the features with `keep` zero add nothing. The six checks are written out: as a
/// loop the compiler keeps it rolled, with the k-th distance spilled, about half again as
/// many instructions a row on the Cortex-M4. `FIRST_KEPT`: the first check's `keep` is all
/// ones, so its differences need no mask (the same sum, fewer instructions a row).
#[inline(always)]
fn partial_distance_kept<const FIRST_KEPT: bool>(
    row: &[u8; ARRAY_MAX_FEATURES],
    q: &[i32; ARRAY_MAX_FEATURES],
    keep: &[i32; ARRAY_MAX_FEATURES],
    limit: i64,
) -> i64 {
    let rows = row.as_chunks::<CHECK_EVERY>().0;
    let qs = q.as_chunks::<CHECK_EVERY>().0;
    let keeps = keep.as_chunks::<CHECK_EVERY>().0;
    let chunk = |c: usize| -> i64 {
        let (Some(r), Some(q), Some(m)) = (rows.get(c), qs.get(c), keeps.get(c)) else {
            return 0;
        };
        let mut sum = 0i32;
        for ((&b, &qj), &mj) in r.iter().zip(q).zip(m) {
            let d = (qj - (i32::from(b as i8) << QUERY_FINE_BITS)) & mj;
            sum += d * d;
        }
        i64::from(sum)
    };
    let mut d2 = match (FIRST_KEPT, rows.first(), qs.first()) {
        (true, Some(r), Some(q)) => i64::from(chunk_distance(r, q)),
        _ => chunk(0),
    };
    macro_rules! then_chunk {
        ($($c:literal)*) => {$(
            if d2 > limit {
                return d2;
            }
            d2 += chunk($c);
        )*};
    }
    then_chunk!(1 2 3 4 5);
    d2
}
