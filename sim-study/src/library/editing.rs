//! Wilson editing of a pool of samples (a selection study's alternative to learned entries).

use classifier_core::features::FeatureSet;
use classifier_core::knn;
use classifier_core::library::Table;
use rayon::prelude::*;

use super::assembly::assemble;
use super::entries::Entries;
use crate::samples::sample::Sample;

/// Wilson editing of a pool of usable `samples`: the pool is assembled as a library of `set`
/// (its own scaling and stored rows), every entry is classified by its `k` nearest other
/// entries, and the entries whose vote is not their own class are left out. Order is kept.
///
/// Why: where two regimes overlap (near-separatrix 2P wakes, tight O2 pairs that look like a
/// street) an entry surrounded by another class only votes for the wrong class there; leaving
/// it out makes the k nearest of a query in that region agree with the majority of the pool.
pub fn edit_pool(samples: &[Sample], set: FeatureSet, sensor_x: f64, k: usize) -> Vec<Sample> {
    let usable: Vec<&Sample> = samples.iter().filter(|s| s.extraction.is_ok()).collect();
    let owned: Vec<Sample> = usable.iter().map(|s| (*s).clone()).collect();
    let pool = assemble(&owned, set, sensor_x, Entries::Drawn);
    let dim = set.dim();
    let Ok(table) = Table::from_slices(&pool.header, &pool.features, &pool.labels) else {
        return owned;
    };
    let keep: Vec<bool> = pool
        .features
        .par_chunks_exact(dim)
        .enumerate()
        .map(|(i, row)| {
            let Ok(n) = knn::nearest(&table, row, k + 1) else {
                return true;
            };
            let others: Vec<knn::Neighbour> = n
                .iter()
                .filter(|n| n.index as usize != i)
                .take(k)
                .copied()
                .collect();
            knn::vote(&others).is_none_or(|v| v.class == pool.labels[i].vote_class())
        })
        .collect();
    owned
        .into_iter()
        .zip(keep)
        .filter_map(|(s, k)| k.then_some(s))
        .collect()
}
