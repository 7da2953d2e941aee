//! k-nearest-neighbour search over a [`Table`] and the majority vote (conventions §9).
//!
//! The search keeps the k best in a sorted `heapless::Vec` (insertion: k is at most `K_MAX` =
//! 15, so a heap buys nothing). Order is by (squared distance, index): equal distances keep
//! library order, exactly like a stable sort of all entries by distance, whatever order the
//! entries are visited in. Distances use the library's scaling:
//! `d^2 = sum_j (scale_j (q_j - x_j))^2`.
//!
//! Entries are visited by one linear scan, except for i8 rows stored in ascending order of
//! feature 0 ([`Table::first_ascending`], the field library): those are visited outward from the
//! query's place in that order, up and then down, each walk stopping once the feature-0 term
//! alone exceeds the k-th distance (every entry further out has a larger one).

use crate::config::K_MAX;
use crate::config::MAX_FEATURES;
use crate::config::PAPER_DIM;
use crate::features::enhanced::ENHANCED_DIM;
use crate::features::field::FIELD_DIM;
use crate::label::{VoteClass, WakeLabel};
use crate::library::{Rows, Table};

/// One neighbour of a query.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Neighbour {
    /// Entry index in the table.
    pub index: u32,
    /// Scaled Euclidean distance to the query.
    pub distance: f32,
    /// The entry's label.
    pub label: WakeLabel,
}

/// The k nearest, nearest first.
pub type Neighbours = heapless::Vec<Neighbour, K_MAX>;

/// Outcome of the majority vote.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Vote {
    /// The winning class.
    pub class: VoteClass,
    /// Neighbours in the winning class.
    pub count: u8,
    /// Neighbours per class, indexed by `VoteClass as usize`.
    pub counts: [u8; VoteClass::COUNT],
}

/// A kNN query is not possible.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KnnError {
    /// `k` is 0 or above `K_MAX`.
    InvalidK {
        /// The k asked for.
        k: usize,
        /// `K_MAX`.
        max: usize,
    },
    /// The table has no entries.
    EmptyTable,
    /// The query's length is not the table's dimension.
    DimensionMismatch {
        /// Table dimension.
        table: usize,
        /// Query length.
        query: usize,
    },
    /// A query feature is NaN or infinite: every distance would be NaN and the "nearest"
    /// entries would be whichever come first, a label without meaning.
    NonFiniteQuery {
        /// Index of the first non-finite feature.
        feature: usize,
    },
}

impl core::fmt::Display for KnnError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            KnnError::InvalidK { k, max } => write!(f, "k = {k} is outside 1..={max}"),
            KnnError::EmptyTable => f.write_str("the library table is empty"),
            KnnError::DimensionMismatch { table, query } => {
                write!(f, "query has {query} features, the library {table}")
            }
            KnnError::NonFiniteQuery { feature } => {
                write!(f, "query feature {feature} is not finite")
            }
        }
    }
}

impl core::error::Error for KnnError {}

/// The `k` nearest entries to `query` (all entries if the table has fewer than `k`).
pub fn nearest(table: &Table<'_>, query: &[f32], k: usize) -> Result<Neighbours, KnnError> {
    if k == 0 || k > K_MAX {
        return Err(KnnError::InvalidK { k, max: K_MAX });
    }
    if table.is_empty() {
        return Err(KnnError::EmptyTable);
    }
    let dim = table.dim();
    if query.len() != dim {
        return Err(KnnError::DimensionMismatch {
            table: dim,
            query: query.len(),
        });
    }
    if let Some(feature) = query.iter().position(|q| !q.is_finite()) {
        return Err(KnnError::NonFiniteQuery { feature });
    }
    let scale = table.header().scaling.scale.as_slice();
    let mut best = Best::new(k);
    match table.rows() {
        Rows::F32(f) => {
            for (i, row) in f.chunks_exact(dim).enumerate() {
                // Zipped, not indexed: the lengths were validated, this keeps bounds checks
                // (and their panic paths) out of the hot loop.
                let terms = row.iter().zip(scale).zip(query).map(|((&x, &s), &q)| {
                    let d = s * (q - x);
                    d * d
                });
                best.consider::<false>(terms, i);
            }
        }
        Rows::Le(b) => match dim {
            // The enhanced and paper sets' dimensions: scale and query stay in registers.
            ENHANCED_DIM => scan_le::<ENHANCED_DIM>(b, scale, query, &mut best),
            PAPER_DIM => scan_le::<PAPER_DIM>(b, scale, query, &mut best),
            _ => {
                for (i, row) in b.chunks_exact(4 * dim).enumerate() {
                    best.consider::<false>(le_terms(row.as_chunks::<4>().0, scale, query), i);
                }
            }
        },
        Rows::I8 { codes: b, step } => {
            // d_j = scale_j (q_j - center_j - e step_j) = z_j - w_j e: the query is
            // standardized once, each entry costs one multiply-add per feature.
            let header = table.header();
            let mut z = [0.0f32; MAX_FEATURES];
            let mut w = [0.0f32; MAX_FEATURES];
            let params = header
                .scaling
                .center
                .iter()
                .zip(&step)
                .zip(scale)
                .zip(query);
            for ((zj, wj), (((&c, &st), &sc), &q)) in z.iter_mut().zip(w.iter_mut()).zip(params) {
                *zj = sc * (q - c);
                *wj = sc * st;
            }
            // The field set's dimension: a fixed-length row keeps z and w in registers and
            // unrolls the terms; rows in the field library's order are searched outward.
            let searched = dim == FIELD_DIM
                && scan_i8_outward::<FIELD_DIM>(
                    b,
                    &z,
                    &w,
                    table.gate_feature(),
                    table.first_ascending(),
                    &mut best,
                );
            if !searched {
                for (i, row) in b.chunks_exact(dim).enumerate() {
                    best.consider::<false>(i8_terms(row, &z, &w), i);
                }
            }
        }
    }
    let mut out = Neighbours::new();
    for (d2, index) in best.list {
        // Labels were validated with the table; Vk is unreachable.
        let label = table.label(index as usize).unwrap_or(WakeLabel::Vk);
        let _ = out.push(Neighbour {
            index,
            distance: crate::math::sqrtf(d2),
            label,
        });
    }
    Ok(out)
}

/// The squared terms `(z_j - w_j e_j)^2` of one i8 row, in feature order.
#[inline(always)]
fn i8_terms<'r>(row: &'r [u8], z: &'r [f32], w: &'r [f32]) -> impl Iterator<Item = f32> + 'r {
    row.iter().zip(z).zip(w).map(|((&e, &zj), &wj)| {
        let d = zj - wj * f32::from(e as i8);
        d * d
    })
}

/// The squared terms `(s_j (q_j - x_j))^2` of one little-endian f32 row, in feature order.
#[inline(always)]
fn le_terms<'r>(
    row: &'r [[u8; 4]],
    scale: &'r [f32],
    query: &'r [f32],
) -> impl Iterator<Item = f32> + 'r {
    row.iter().zip(scale).zip(query).map(|((c, &s), &q)| {
        let d = s * (q - f32::from_le_bytes(*c));
        d * d
    })
}

/// The little-endian scan for rows of exactly `D` features (same terms, same order).
fn scan_le<const D: usize>(b: &[u8], scale: &[f32], query: &[f32], best: &mut Best) {
    let (Some(scale), Some(query)) = (scale.first_chunk::<D>(), query.first_chunk::<D>()) else {
        return;
    };
    let (scale, query) = (*scale, *query);
    let (words, _) = b.as_chunks::<4>();
    for (i, row) in words.as_chunks::<D>().0.iter().enumerate() {
        best.consider::<true>(le_terms(row, &scale, &query), i);
    }
}

/// The i8 search of rows of exactly `D` features that ascend in feature 0's code: the same
/// terms and sums as the general loop, visiting the entries outward from the query's place.
/// Rows in another order (`ascending` false, or a feature-0 step that is not positive, which the
/// order argument needs) are visited in index order, all of them, with the same two rejections
/// per entry. False (nothing visited) only if `z`, `w` are shorter than `D`.
///
/// With `w_0 > 0`, `d_0 = z_0 - w_0 e_0` never increases along ascending codes (rounding is
/// monotone), so the term `d_0^2` falls to the first row with `d_0 <= 0` and rises after it:
/// walking up from there, then down from just below it, each walk meets non-decreasing terms.
/// Once a walk's term is above the k-th best squared distance, so is every entry further out,
/// and an entry's full sum is at least each of its terms (a sum of non-negative f32 terms is at
/// least each of them): none can enter, that walk is done. The same argument lets the `gate`
/// feature's term reject an entry before its sum. Visiting out of index order is safe because
/// [`Best`] orders by (distance, index).
fn scan_i8_outward<const D: usize>(
    b: &[u8],
    z: &[f32],
    w: &[f32],
    gate: usize,
    ascending: bool,
    best: &mut Best,
) -> bool {
    let (Some(z), Some(w)) = (z.first_chunk::<D>(), w.first_chunk::<D>()) else {
        return false;
    };
    let (z, w) = (*z, *w);
    let (Some(&z0), Some(&w0)) = (z.first(), w.first()) else {
        return false;
    };
    let ordered = ascending && w0 > 0.0 && w0.is_finite();
    let rows = b.as_chunks::<D>().0;
    // A clamped gate: LLVM then knows `row[g]` is in bounds (no panic path in the loops).
    let g = gate.min(D - 1);
    let walk = Walk {
        z,
        w,
        z0,
        w0,
        g,
        zg: z[g],
        wg: w[g],
    };
    // rows[..up] have d_0 > 0, rows[up..] d_0 <= 0. One loop for both walks (one copy of the
    // unrolled terms in flash): up from `up`, then down from `up - 1`. Unordered: one walk up
    // from 0 that does not stop.
    let up = if ordered {
        rows.partition_point(|row| walk.d0(row) > 0.0)
    } else {
        0
    };
    let (mut i, mut upward) = (up, true);
    loop {
        let row = rows.get(i);
        if !row.is_some_and(|row| walk.visit(row, i, best) || !ordered) {
            if !upward {
                return true;
            }
            upward = false;
            i = up;
        }
        if upward {
            i += 1;
        } else if let Some(below) = i.checked_sub(1) {
            i = below;
        } else {
            return true;
        }
    }
}

/// The query's side of [`scan_i8_outward`].
struct Walk<const D: usize> {
    z: [f32; D],
    w: [f32; D],
    z0: f32,
    w0: f32,
    /// The gate feature (`< D`) and its `z`, `w`.
    g: usize,
    zg: f32,
    wg: f32,
}

impl<const D: usize> Walk<D> {
    #[inline(always)]
    fn d0(&self, row: &[u8; D]) -> f32 {
        self.z0 - self.w0 * f32::from(row[0] as i8)
    }

    /// Offers entry `i`; false if its feature-0 term is above the bound (in order: the walk is
    /// done).
    #[inline(always)]
    fn visit(&self, row: &[u8; D], i: usize, best: &mut Best) -> bool {
        let d = self.d0(row);
        let t0 = d * d;
        // Strictly above: an entry at exactly the bound may still win its tie by index.
        if t0 > best.bound {
            return false;
        }
        let dg = self.zg - self.wg * f32::from(row[self.g.min(D - 1)] as i8);
        if dg * dg > best.bound {
            return true;
        }
        // The first term is the one just computed (same expression, same bits).
        let terms =
            row.iter()
                .zip(&self.z)
                .zip(&self.w)
                .enumerate()
                .map(|(j, ((&e, &zj), &wj))| {
                    if j == 0 {
                        t0
                    } else {
                        let d = zj - wj * f32::from(e as i8);
                        d * d
                    }
                });
        best.consider::<false>(terms, i);
        true
    }
}

/// The k best so far as (squared distance, index), sorted ascending.
struct Best {
    k: usize,
    list: heapless::Vec<(f32, u32), K_MAX>,
    /// The k-th best squared distance once k are held, NaN before (no partial sum compares
    /// `>` to it): kept up to date by insertions, so the scan reads one register per entry.
    bound: f32,
    /// The k-th best's index (meaningful once `bound` is set).
    bound_index: u32,
}

impl Best {
    fn new(k: usize) -> Self {
        Best {
            k,
            list: heapless::Vec::new(),
            bound: f32::NAN,
            bound_index: u32::MAX,
        }
    }

    /// Offers entry `i` whose squared distance is the sum of `terms` (in order). Every term is
    /// `>= 0` and f32 addition is monotone, so a partial sum never exceeds the full one: once it
    /// is above the k-th best distance the entry cannot enter, and the remaining terms are
    /// skipped. Entering a full list needs `(d2, i)` below the k-th best's (distance, index), so
    /// ties go to the lower index in any visiting order. The answer is the full scan's; most
    /// entries of a large library are rejected after two or three terms.
    #[inline(always)]
    fn consider<const INLINE: bool>(&mut self, terms: impl Iterator<Item = f32>, i: usize) {
        let bound = self.bound;
        let mut d2 = 0.0f32;
        for t in terms {
            d2 += t;
            if d2 > bound {
                return;
            }
        }
        if INLINE {
            self.admit_inline(d2, i as u32);
        } else {
            self.admit(d2, i as u32);
        }
    }

    /// The rest of [`Best::consider`] for an entry whose full sum is `d2`: a few dozen calls
    /// per query, so one shared copy, not one per scan loop.
    #[inline(never)]
    fn admit(&mut self, d2: f32, i: u32) {
        self.admit_inline(d2, i);
    }

    /// [`Best::admit`] inlined: for the float scans of the paper and enhanced tables, whose
    /// loops keep the query in the registers a call would clobber.
    #[inline(always)]
    fn admit_inline(&mut self, d2: f32, i: u32) {
        let bound = self.bound;
        if self.list.len() == self.k {
            // A NaN sum compares false both ways and never enters a full list.
            if !(d2 < bound || (d2 == bound && i < self.bound_index)) {
                return;
            }
            self.list.pop();
        }
        // Insert before the first entry (distance, index) above (d2, i): appended, then moved
        // down. Pairs from `get_mut` instead of indexing or `Vec::insert` keep bounds checks and
        // their panic paths out of the firmware.
        if self.list.push((d2, i)).is_err() {
            return;
        }
        let sorted = self.list.as_mut_slice();
        for j in (1..sorted.len()).rev() {
            match sorted.get_mut(j - 1..=j) {
                Some([a, b]) if a.0 > b.0 || (a.0 == b.0 && a.1 > b.1) => core::mem::swap(a, b),
                _ => break,
            }
        }
        if let Some(&(worst, worst_index)) = self.list.last()
            && self.list.len() == self.k
        {
            self.bound = worst;
            self.bound_index = worst_index;
        }
    }
}

/// Majority vote over {2S, E1, O1, O2} of `neighbours` (nearest first). A tie goes to the tied
/// class that owns the nearest neighbour. `None` for an empty slice.
pub fn vote(neighbours: &[Neighbour]) -> Option<Vote> {
    let mut counts = [0u8; VoteClass::COUNT];
    for n in neighbours {
        let c = &mut counts[n.label.vote_class() as usize];
        *c = c.saturating_add(1);
    }
    let max = *counts.iter().max()?;
    let class = neighbours
        .iter()
        .map(|n| n.label.vote_class())
        .find(|c| counts[*c as usize] == max)?;
    Some(Vote {
        class,
        count: max,
        counts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::FeatureSet;
    use crate::library::{LibraryHeader, Scaling, encode};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn brute(table: &Table<'_>, q: &[f32], k: usize) -> Vec<(u32, f32)> {
        let scale = &table.header().scaling.scale;
        let mut all: Vec<(f32, u32)> = (0..table.len())
            .map(|i| {
                let mut d2 = 0.0f32;
                for j in 0..table.dim() {
                    let d = scale[j] * (q[j] - table.feature(i, j).unwrap());
                    d2 += d * d;
                }
                (d2, i as u32)
            })
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0)); // stable: ties keep index order
        all.truncate(k);
        all.into_iter().map(|(d2, i)| (i, d2.sqrt())).collect()
    }

    #[test]
    fn quantized_rows_equal_brute_force_on_their_stored_values() {
        use crate::library::{Storage, i8_steps};
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let set = FeatureSet::Field;
        let dim = set.dim();
        let f: Vec<f32> = (0..300 * dim)
            .map(|_| rng.random_range(-2.0..2.0))
            .collect();
        let l: Vec<WakeLabel> = (0..300).map(|i| WakeLabel::ALL[i % 5]).collect();
        let mut h = LibraryHeader::new(set, Scaling::standardize(dim, &f));
        h.storage = Storage::I8 {
            step: i8_steps(&f, &h.scaling.center),
        };
        let bytes = encode(&h, &f, &l).unwrap();
        let t = Table::decode(&bytes).unwrap();
        for _ in 0..50 {
            let q: Vec<f32> = (0..dim).map(|_| rng.random_range(-2.0..2.0)).collect();
            let got = nearest(&t, &q, 7).unwrap();
            let want = brute(&t, &q, 7);
            for (g, (wi, wd)) in got.iter().zip(&want) {
                // Same entries; distances equal to rounding (z - w e against s (q - x)).
                assert!(
                    (g.distance - wd).abs() <= 1e-4 * wd.max(1.0),
                    "{g:?} vs {wd}"
                );
                if (g.distance - wd).abs() > 1e-6 {
                    continue;
                }
                assert_eq!(g.index, *wi);
            }
        }
    }

    /// `nearest`'s answer as (index, distance) pairs, the form the brute-force oracles give.
    fn found(t: &Table<'_>, q: &[f32], k: usize) -> Vec<(u32, f32)> {
        nearest(t, q, k)
            .unwrap()
            .iter()
            .map(|nb| (nb.index, nb.distance))
            .collect()
    }

    /// `n` rows drawn from `distinct` random rows (values in steps of 0.5, so many distances
    /// tie exactly), with random labels.
    fn tied_rows(
        rng: &mut ChaCha8Rng,
        distinct: usize,
        n: usize,
        dim: usize,
    ) -> (Vec<f32>, Vec<WakeLabel>) {
        let rows: Vec<f32> = (0..distinct * dim)
            .map(|_| rng.random_range(-3..=3) as f32 * 0.5)
            .collect();
        let f = (0..n)
            .flat_map(|_| {
                let r = rng.random_range(0..distinct);
                rows[r * dim..(r + 1) * dim].to_vec()
            })
            .collect();
        let l = (0..n)
            .map(|_| WakeLabel::ALL[rng.random_range(0..5)])
            .collect();
        (f, l)
    }

    /// Brute force on the i8 path's own formula (`z_j - w_j e`, terms summed in order, every
    /// entry summed in full, a stable sort): the early exit must give exactly its answer,
    /// distance ties included.
    #[test]
    fn quantized_rows_equal_brute_force_of_the_same_formula_with_ties() {
        use crate::library::{Storage, i8_steps};
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let set = FeatureSet::Field;
        let dim = set.dim();
        // 80 distinct rows, each stored 5 times at random places: every distance is tied.
        let n = 400;
        let (f, l) = tied_rows(&mut rng, 80, n, dim);
        let mut h = LibraryHeader::new(set, Scaling::standardize(dim, &f));
        h.storage = Storage::I8 {
            step: i8_steps(&f, &h.scaling.center),
        };
        let bytes = encode(&h, &f, &l).unwrap();
        let t = Table::decode(&bytes).unwrap();
        let mut ties = 0;
        for round in 0..60 {
            // Half the queries sit on an entry's own value (distance-0 ties with its twins).
            let q: Vec<f32> = if round % 2 == 0 {
                let i = rng.random_range(0..n);
                f[i * dim..(i + 1) * dim].to_vec()
            } else {
                (0..dim)
                    .map(|_| rng.random_range(-3..=3) as f32 * 0.5)
                    .collect()
            };
            let all = brute_i8(&t, &q, n);
            for k in 1..=K_MAX {
                let got = found(&t, &q, k);
                assert_eq!(got, all[..k], "round {round} k {k}");
                ties += usize::from(all[k - 1].1 == all[k].1);
            }
        }
        assert!(
            ties > 50,
            "only {ties} ties at the k-th place: the test would not see tie order"
        );
    }

    /// Brute force on the i8 formula over every entry of `t` (terms in order, full sums, a
    /// stable sort): the k nearest as (index, distance).
    fn brute_i8(t: &Table<'_>, q: &[f32], k: usize) -> Vec<(u32, f32)> {
        let Rows::I8 { codes, step } = t.rows() else {
            panic!("not an i8 table");
        };
        let sc = &t.header().scaling;
        let dim = t.dim();
        let mut all: Vec<(f32, u32)> = codes
            .chunks_exact(dim)
            .enumerate()
            .map(|(i, row)| {
                let mut d2 = 0.0f32;
                for j in 0..dim {
                    let z = sc.scale[j] * (q[j] - sc.center[j]);
                    let w = sc.scale[j] * step[j];
                    let d = z - w * f32::from(row[j] as i8);
                    d2 += d * d;
                }
                (d2, i as u32)
            })
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0));
        all.truncate(k);
        all.into_iter().map(|(d2, i)| (i, d2.sqrt())).collect()
    }

    /// Field-set rows (entry-major) and labels stored as i8 in ascending order of feature 0's
    /// code, as the library builder writes them, with the header computed before sorting.
    fn ascending_i8_table(f: &[f32], l: &[WakeLabel]) -> Vec<u8> {
        use crate::library::{Storage, i8_steps, quantize};
        let set = FeatureSet::Field;
        let dim = set.dim();
        let mut h = LibraryHeader::new(set, Scaling::standardize(dim, f));
        let step = i8_steps(f, &h.scaling.center);
        let mut order: Vec<usize> = (0..l.len()).collect();
        order.sort_by_key(|&i| quantize(f[i * dim], h.scaling.center[0], step[0]));
        h.storage = Storage::I8 { step };
        let fs: Vec<f32> = order
            .iter()
            .flat_map(|&i| f[i * dim..(i + 1) * dim].to_vec())
            .collect();
        let ls: Vec<WakeLabel> = order.iter().map(|&i| l[i]).collect();
        encode(&h, &fs, &ls).unwrap()
    }

    /// The outward search of ascending i8 rows against brute force over all entries, for every
    /// k, with many exact ties (rows repeated, also at equal feature-0 codes but different other
    /// features), queries on entries, between them and far outside the library at both ends.
    #[test]
    fn ascending_rows_equal_brute_force_with_ties() {
        let mut rng = ChaCha8Rng::seed_from_u64(23);
        let dim = FeatureSet::Field.dim();
        for round in 0..8 {
            let n = [1, 2, 7, 40, 300, 400, 401, 1000][round];
            let (f, l) = tied_rows(&mut rng, 60, n, dim);
            let bytes = ascending_i8_table(&f, &l);
            let t = Table::decode(&bytes).unwrap();
            assert!(
                t.first_ascending(),
                "n {n}: the sorted rows were not recognized"
            );
            let mut ties = 0;
            for case in 0..72 {
                let q: Vec<f32> = match case % 6 {
                    0 => {
                        let i = rng.random_range(0..n);
                        f[i * dim..(i + 1) * dim].to_vec()
                    }
                    // An entry's stored values with feature 0 moved: its copies tie with a
                    // distance equal to their feature-0 term alone, which the walk meets
                    // from above or below.
                    4 | 5 => {
                        let i = rng.random_range(0..n);
                        let shift =
                            rng.random_range(0.3..1.5) * if case % 12 < 6 { -1.0 } else { 1.0 };
                        // Case 5 moves the gate feature instead: the copies' distance is the
                        // gate's term alone.
                        let moved = if case % 6 == 4 { 0 } else { t.gate_feature() };
                        (0..dim)
                            .map(|j| {
                                t.feature(i, j).unwrap() + if j == moved { shift } else { 0.0 }
                            })
                            .collect()
                    }
                    1 => (0..dim)
                        .map(|_| rng.random_range(-3..=3) as f32 * 0.5)
                        .collect(),
                    2 => (0..dim).map(|_| rng.random_range(-2.0..2.0)).collect(),
                    // Feature 0 beyond every entry, below or above.
                    _ => (0..dim)
                        .map(|j| match j {
                            0 => 40.0 * if case % 8 == 3 { -1.0 } else { 1.0 },
                            _ => rng.random_range(-2.0..2.0),
                        })
                        .collect(),
                };
                let all = brute_i8(&t, &q, n);
                for k in 1..=K_MAX {
                    let got = found(&t, &q, k);
                    let want = &all[..k.min(n)];
                    assert_eq!(got, want, "n {n} case {case} k {k}");
                    ties += usize::from(k < n && all[k - 1].1 == all[k].1);
                }
            }
            if n >= 300 {
                assert!(ties > 20, "n {n}: only {ties} ties at the k-th place");
            }
        }
    }

    /// The shipped field library is stored in the order the outward search needs, and its
    /// answers equal brute force over all 2000 entries for queries near entries and between them.
    #[test]
    fn shipped_field_library_is_ascending_and_equals_brute_force() {
        let t = crate::default_library::field().unwrap();
        assert!(t.first_ascending());
        let mut rng = ChaCha8Rng::seed_from_u64(29);
        let dim = t.dim();
        for case in 0..60 {
            let i = rng.random_range(0..t.len());
            let j = rng.random_range(0..t.len());
            let q: Vec<f32> = (0..dim)
                .map(|c| {
                    let (a, b) = (t.feature(i, c).unwrap(), t.feature(j, c).unwrap());
                    match case % 3 {
                        0 => a,
                        1 => 0.5 * (a + b),
                        _ => a + (b - a) * rng.random_range(-0.2..0.2),
                    }
                })
                .collect();
            for k in [1, t.default_k(), K_MAX] {
                let got = found(&t, &q, k);
                assert_eq!(got, brute_i8(&t, &q, k), "case {case} k {k}");
            }
        }
    }

    #[test]
    fn equals_brute_force_for_every_k() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        // Paper and enhanced dimensions: each has its own fixed-length scan of the stored rows.
        for (round, (set, dim)) in [(FeatureSet::Paper, 3), (FeatureSet::Enhanced, 8)]
            .into_iter()
            .cycle()
            .take(20)
            .enumerate()
        {
            let n = rng.random_range(1..200);
            // Quantized features make exact distance ties common.
            let features: Vec<f32> = (0..n * dim)
                .map(|_| rng.random_range(0..6) as f32 * 0.5)
                .collect();
            let labels: Vec<WakeLabel> = (0..n)
                .map(|_| WakeLabel::ALL[rng.random_range(0..5)])
                .collect();
            let scaling = if round % 2 == 0 {
                Scaling::identity(dim)
            } else {
                Scaling::standardize(dim, &features)
            };
            let header = LibraryHeader::new(set, scaling);
            let mem = Table::from_slices(&header, &features, &labels).unwrap();
            let bytes = encode(&header, &features, &labels).unwrap();
            let file = Table::decode(&bytes).unwrap();
            for _ in 0..10 {
                let q: Vec<f32> = (0..dim)
                    .map(|_| rng.random_range(0..6) as f32 * 0.5)
                    .collect();
                for k in 1..=K_MAX {
                    let want = brute(&mem, &q, k);
                    for t in [&mem, &file] {
                        let got = nearest(t, &q, k).unwrap();
                        let got: Vec<(u32, f32)> =
                            got.iter().map(|n| (n.index, n.distance)).collect();
                        assert_eq!(got, want, "n {n} k {k}");
                    }
                }
            }
        }
    }

    fn nb(label: WakeLabel, distance: f32) -> Neighbour {
        Neighbour {
            index: 0,
            distance,
            label,
        }
    }

    #[test]
    fn vote_pools_2s_and_breaks_ties_toward_the_nearest() {
        use WakeLabel::*;
        // vK + rvK pool into 2S: 2S wins 2:1.
        let v = vote(&[nb(E1, 0.1), nb(Vk, 0.2), nb(Rvk, 0.3)]).unwrap();
        assert_eq!(
            (v.class, v.count, v.counts),
            (VoteClass::TwoS, 2, [2, 1, 0, 0])
        );
        // 1:1:1 tie: the nearest's class.
        assert_eq!(
            vote(&[nb(O2, 0.1), nb(E1, 0.2), nb(O1, 0.3)])
                .unwrap()
                .class,
            VoteClass::O2
        );
        // 2:2 tie between O1 and E1, nearest is an O2 (not tied): nearest among the tied wins.
        let v = vote(&[
            nb(O2, 0.1),
            nb(E1, 0.2),
            nb(O1, 0.3),
            nb(O1, 0.4),
            nb(E1, 0.5),
        ])
        .unwrap();
        assert_eq!(v.class, VoteClass::E1);
        assert!(vote(&[]).is_none());
    }

    #[test]
    fn query_errors() {
        let header = LibraryHeader::new(FeatureSet::Paper, Scaling::identity(3));
        let f = [0.0f32; 3];
        let t = Table::from_slices(&header, &f, &[WakeLabel::O1]).unwrap();
        assert_eq!(
            nearest(&t, &[0.0; 3], 0),
            Err(KnnError::InvalidK { k: 0, max: K_MAX })
        );
        assert_eq!(
            nearest(&t, &[0.0; 3], K_MAX + 1),
            Err(KnnError::InvalidK { k: 16, max: 15 })
        );
        assert_eq!(
            nearest(&t, &[0.0; 2], 1),
            Err(KnnError::DimensionMismatch { table: 3, query: 2 })
        );
        assert_eq!(
            nearest(&t.prefix(0), &[0.0; 3], 1),
            Err(KnnError::EmptyTable)
        );
        assert_eq!(nearest(&t, &[0.0; 3], 5).unwrap().len(), 1);
        // A NaN query would make every distance NaN and return entries 0..k as "nearest".
        assert_eq!(
            nearest(&t, &[0.0, f32::NAN, 0.0], 1),
            Err(KnnError::NonFiniteQuery { feature: 1 })
        );
        assert_eq!(
            nearest(&t, &[f32::INFINITY, 0.0, 0.0], 1),
            Err(KnnError::NonFiniteQuery { feature: 0 })
        );
    }
}
