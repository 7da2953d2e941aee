//! k-nearest-neighbour search over a [`Table`] and the majority vote (conventions §9).
//!
//! The search is one linear scan keeping the k best in a sorted `heapless::Vec` (insertion: k is
//! at most `K_MAX` = 15, the library a few hundred entries, so a heap buys nothing). Order is by
//! (squared distance, index): equal distances keep library order, exactly like a stable sort of
//! all entries by distance. Distances use the library's scaling:
//! `d^2 = sum_j (scale_j (q_j - x_j))^2`.

use crate::config::K_MAX;
use crate::config::MAX_FEATURES;
use crate::config::PAPER_DIM;
use crate::features::enhanced::ENHANCED_DIM;
use crate::features::field::FIELD_DIM;
use crate::label::{VoteClass, WakeLabel};
use crate::library::{Rows, Storage, Table};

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
                best.consider(terms, i);
            }
        }
        Rows::Le(b) => match dim {
            // The enhanced and paper sets' dimensions: scale and query stay in registers.
            ENHANCED_DIM => scan_le::<ENHANCED_DIM>(b, scale, query, &mut best),
            PAPER_DIM => scan_le::<PAPER_DIM>(b, scale, query, &mut best),
            _ => {
                for (i, row) in b.chunks_exact(4 * dim).enumerate() {
                    best.consider(le_terms(row.as_chunks::<4>().0, scale, query), i);
                }
            }
        },
        Rows::I8(b) => {
            // d_j = scale_j (q_j - center_j - e step_j) = z_j - w_j e: the query is
            // standardized once, each entry costs one multiply-add per feature.
            let header = table.header();
            let Storage::I8 { step } = &header.storage else {
                return Err(KnnError::EmptyTable);
            };
            let mut z = [0.0f32; MAX_FEATURES];
            let mut w = [0.0f32; MAX_FEATURES];
            let params = header.scaling.center.iter().zip(step).zip(scale).zip(query);
            for ((zj, wj), (((&c, &st), &sc), &q)) in z.iter_mut().zip(w.iter_mut()).zip(params) {
                *zj = sc * (q - c);
                *wj = sc * st;
            }
            match dim {
                // The field set's dimension: a fixed-length row keeps z and w in registers and
                // unrolls the terms (most entries are rejected after one or two).
                FIELD_DIM => scan_i8::<FIELD_DIM>(b, &z, &w, &mut best),
                _ => {
                    for (i, row) in b.chunks_exact(dim).enumerate() {
                        best.consider(i8_terms(row, &z, &w), i);
                    }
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
        best.consider(le_terms(row, &scale, &query), i);
    }
}

/// The i8 scan for rows of exactly `D` features (same terms, same order as the general loop).
fn scan_i8<const D: usize>(b: &[u8], z: &[f32], w: &[f32], best: &mut Best) {
    let (Some(z), Some(w)) = (z.first_chunk::<D>(), w.first_chunk::<D>()) else {
        return;
    };
    let (z, w) = (*z, *w);
    for (i, row) in b.as_chunks::<D>().0.iter().enumerate() {
        best.consider(i8_terms(row, &z, &w), i);
    }
}

/// The k best so far as (squared distance, index), sorted ascending.
struct Best {
    k: usize,
    list: heapless::Vec<(f32, u32), K_MAX>,
    /// The k-th best squared distance once k are held, NaN before (no partial sum compares
    /// `>=` to it): kept up to date by insertions, so the scan reads one register per entry.
    bound: f32,
}

impl Best {
    fn new(k: usize) -> Self {
        Best {
            k,
            list: heapless::Vec::new(),
            bound: f32::NAN,
        }
    }

    /// Offers entry `i` whose squared distance is the sum of `terms` (in order). Every term is
    /// `>= 0` and f32 addition is monotone, so a partial sum never exceeds the full one: once it
    /// reaches the k-th best distance the entry cannot enter (entering needs `d2 < worst`, the
    /// tie rule), and the remaining terms are skipped. The answer is the full scan's; most
    /// entries of a large library are rejected after two or three terms.
    #[inline(always)]
    fn consider(&mut self, terms: impl Iterator<Item = f32>, i: usize) {
        let bound = self.bound;
        let mut d2 = 0.0f32;
        for t in terms {
            d2 += t;
            if d2 >= bound {
                return;
            }
        }
        if self.list.len() == self.k {
            // The full sum decides as before: `!(d2 < worst)`, so a NaN sum never enters a
            // full list (the negated comparison is the point).
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            if !(d2 < bound) {
                return;
            }
            self.list.pop();
        }
        // Insert before the first entry whose distance exceeds d2 (equal distances stay in index
        // order): appended, then moved down. Pairs from `get_mut` instead of indexing or
        // `Vec::insert` keep bounds checks and their panic paths out of the firmware.
        if self.list.push((d2, i as u32)).is_err() {
            return;
        }
        let sorted = self.list.as_mut_slice();
        for j in (1..sorted.len()).rev() {
            match sorted.get_mut(j - 1..=j) {
                Some([a, b]) if a.0 > b.0 => core::mem::swap(a, b),
                _ => break,
            }
        }
        if let Some(&(worst, _)) = self.list.last()
            && self.list.len() == self.k
        {
            self.bound = worst;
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
        let distinct: Vec<f32> = (0..80 * dim)
            .map(|_| rng.random_range(-3..=3) as f32 * 0.5)
            .collect();
        let f: Vec<f32> = (0..n)
            .flat_map(|_| {
                let r = rng.random_range(0..80);
                distinct[r * dim..(r + 1) * dim].to_vec()
            })
            .collect();
        let l: Vec<WakeLabel> = (0..n)
            .map(|_| WakeLabel::ALL[rng.random_range(0..5)])
            .collect();
        let mut h = LibraryHeader::new(set, Scaling::standardize(dim, &f));
        h.storage = Storage::I8 {
            step: i8_steps(&f, &h.scaling.center),
        };
        let bytes = encode(&h, &f, &l).unwrap();
        let t = Table::decode(&bytes).unwrap();
        let Storage::I8 { step } = &t.header().storage else {
            panic!("not an i8 table");
        };
        let Rows::I8(codes) = t.rows() else {
            panic!("not i8 rows");
        };
        let sc = &t.header().scaling;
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
            for k in 1..=K_MAX {
                let got: Vec<(u32, f32)> = nearest(&t, &q, k)
                    .unwrap()
                    .iter()
                    .map(|nb| (nb.index, nb.distance))
                    .collect();
                let want: Vec<(u32, f32)> =
                    all[..k].iter().map(|&(d2, i)| (i, d2.sqrt())).collect();
                assert_eq!(got, want, "round {round} k {k}");
                ties += usize::from(all[k - 1].0 == all[k].0);
            }
        }
        assert!(
            ties > 50,
            "only {ties} ties at the k-th place: the test would not see tie order"
        );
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
