//! Learned library entries: a table of fixed size that carries what a larger pool of simulated
//! wakes knows. Generalized learning vector quantization (Sato and Yamada 1996) moves each
//! entry's features, in the distance's own coordinates (the field library's weighted z-scores),
//! so that every pool wake's nearest entry of its vote class comes closer than its nearest entry
//! of another class; entries whose class is not in question are left where they are.
//!
//! Deterministic: the pool is visited in a seeded order, one wake at a time, and the only
//! transcendental function is `libm`'s, so a regenerated library equals the committed bytes.

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use classifier_core::features::{FeatureSet, FeatureVector};
use sim_physics::dataset::{Draw, Envelope, envelope_draws};
use sim_physics::signal::SensorModel;

use indicatif::ProgressBar;

use super::entries::Entries;
use super::storage::field_scaling;
use crate::progress::Progress;
use crate::samples::counts::{regime_counts, take_counts, take_per_regime};
use crate::samples::error::BuildError;
use crate::samples::sample::Sample;
use crate::samples::simulate::{extract_counts, simulate_and_extract};

/// How the entries are learned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Learning {
    /// Passes over the pool.
    pub epochs: usize,
    /// Step size of the first pass; it falls linearly to 1/epochs of that in the last.
    pub rate: f64,
    /// Steepness of the sigmoid on the relative distance difference: larger concentrates the
    /// moves on pool wakes near a class border.
    pub steepness: f64,
    /// Seed of the visiting order.
    pub seed: u64,
}

/// Rows in the distance's coordinates: usable samples' features times `scale` (the centre does
/// not matter for differences). Samples without features are left out.
fn scaled_rows(samples: &[Sample], scale: &[f64]) -> Vec<(u8, Vec<f64>)> {
    samples
        .iter()
        .filter_map(|s| {
            let e = s.extraction.as_ref().ok()?;
            let row = e
                .features
                .as_slice()
                .iter()
                .zip(scale)
                .map(|(&x, &w)| f64::from(x) * w)
                .collect();
            Some((s.label.vote_class() as u8, row))
        })
        .collect()
}

#[cfg(test)]
fn distance2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Index and squared distance of the nearest row of `class` and of the nearest of any other.
fn nearest_same_and_other(rows: &[(u8, Vec<f64>)], x: &[f64], class: u8) -> [(usize, f64); 2] {
    let mut best = [(usize::MAX, f64::INFINITY); 2];
    for (i, (c, row)) in rows.iter().enumerate() {
        let slot = &mut best[usize::from(*c != class)];
        if let Some(d) = distance2_below(x, row, slot.1) {
            *slot = (i, d);
        }
    }
    best
}

/// [`distance2`] if it is below `bound`, else `None`. A sum of squares only grows, so the sum
/// stops as soon as it reaches `bound`; when it does not, it is the same sum in the same order,
/// bit for bit (the learned library does not depend on this shortcut).
fn distance2_below(a: &[f64], b: &[f64], bound: f64) -> Option<f64> {
    let mut sum = 0.0;
    for (x, y) in a.iter().zip(b) {
        sum += (x - y) * (x - y);
        if sum >= bound {
            return None;
        }
    }
    (sum < bound).then_some(sum)
}

/// One GLVQ step on pool wake `x` of `class`: the nearest entry of its class moves towards it,
/// the nearest of another class away, both by the cost's gradient.
fn step(entries: &mut [(u8, Vec<f64>)], x: &[f64], class: u8, rate: f64, steepness: f64) {
    let [(same, d_same), (other, d_other)] = nearest_same_and_other(entries, x, class);
    let sum = d_same + d_other;
    if same == usize::MAX || other == usize::MAX || !(sum > 0.0 && sum.is_finite()) {
        return;
    }
    let mu = (d_same - d_other) / sum;
    let f = 1.0 / (1.0 + libm::exp(-steepness * mu));
    let slope = steepness * f * (1.0 - f);
    let pull = 2.0 * rate * slope * d_other / (sum * sum);
    let push = 2.0 * rate * slope * d_same / (sum * sum);
    for (w, &xj) in entries[same].1.iter_mut().zip(x) {
        *w += pull * (xj - *w);
    }
    for (w, &xj) in entries[other].1.iter_mut().zip(x) {
        *w -= push * (xj - *w);
    }
}

/// `entries` with their features learned on `pool` (both as [`Sample`]s; `scale` per feature
/// maps features to the distance's coordinates, none may be 0). Each returned sample is its
/// initial entry with new features, so its wake parameters still say where it started; entries
/// without features are returned unchanged.
/// With `progress`, a bar on stderr counts the passes.
pub fn learn(
    entries: &[Sample],
    pool: &[Sample],
    scale: &[f64],
    learning: Learning,
    progress: &Progress,
) -> Vec<Sample> {
    let mut rows = scaled_rows(entries, scale);
    let pb = progress.bar(learning.epochs, "learning passes");
    learn_rows(&mut rows, &scaled_rows(pool, scale), learning, &pb);
    pb.finish_and_clear();
    write_back(entries, rows, scale)
}

/// [`learn`] on rows of (vote class, coordinates): `learning.epochs` passes over `pool` in the
/// seeded order, the step size falling linearly.
fn learn_rows(
    rows: &mut [(u8, Vec<f64>)],
    pool: &[(u8, Vec<f64>)],
    learning: Learning,
    pb: &ProgressBar,
) {
    let mut rng = ChaCha8Rng::seed_from_u64(learning.seed);
    let mut order: Vec<usize> = (0..pool.len()).collect();
    let epochs = learning.epochs.max(1);
    for e in 0..learning.epochs {
        let rate = learning.rate * (epochs - e) as f64 / epochs as f64;
        order.shuffle(&mut rng);
        for &i in &order {
            step(rows, &pool[i].1, pool[i].0, rate, learning.steepness);
        }
        pb.inc(1);
    }
}

/// The learned rows back in feature units, in place of the usable entries' features.
fn write_back(entries: &[Sample], rows: Vec<(u8, Vec<f64>)>, scale: &[f64]) -> Vec<Sample> {
    let mut learned = rows.into_iter();
    entries
        .iter()
        .map(|s| {
            let mut s = s.clone();
            if let Ok(e) = s.extraction.as_mut()
                && let Some((_, row)) = learned.next()
            {
                let values: Vec<f32> = row.iter().zip(scale).map(|(r, w)| (r / w) as f32).collect();
                if let Some(v) = FeatureVector::from_slice(e.features.set, &values) {
                    e.features = v;
                }
            }
            s
        })
        .collect()
}

/// A field library's learning, as shipped: chosen with `studies/library_select.rs learn` on the
/// validation seeds (docs/results.md, Field mode, "Learned entries"). The visiting order's seed
/// is the library's.
pub const FIELD_EPOCHS: usize = 20;
/// First step size of a field library's learning.
pub const FIELD_RATE: f64 = 0.2;
/// Sigmoid steepness of a field library's learning.
pub const FIELD_STEEPNESS: f64 = 4.0;

/// Protocol wakes of each 2P regime, per 5 entries (800 for 2000 entries): the protocol is a
/// corner of the field envelope (`h = 0.2 L`, clean windows) that the test of the protocol
/// reads, and field draws land in it rarely.
pub const PROTOCOL_PER_2P_PER_5_ENTRIES: usize = 2;
/// Low-SNR field wakes, one per entry, equally over the regimes, at SNRs spread over this
/// range by the golden-ratio sequence: what the entries learn about noise beyond the envelope's
/// 15 dB, which keeps a window at 5 dB answered right.
pub const NOISY_SNR_DB: (f64, f64) = (0.0, 12.0);
/// Seed offsets of the protocol and the low-SNR training wakes from the library's seed (no draw
/// of the library, the study's test seeds or the gates repeats).
pub const PROTOCOL_SEED_OFFSET: u64 = 500_000;
/// See [`PROTOCOL_SEED_OFFSET`].
pub const NOISY_SEED_OFFSET: u64 = 600_000;

/// Protocol training wakes per regime of a library of `size` entries: E1, O1 and O2 only.
fn protocol_counts(size: usize) -> [usize; 5] {
    let per_2p = size * PROTOCOL_PER_2P_PER_5_ENTRIES / 5;
    [0, 0, per_2p, per_2p, per_2p]
}

/// The wakes beyond the field pool that a field library of up to `size` entries learns on.
#[derive(Clone, Debug)]
pub struct TrainingExtras {
    /// Protocol wakes, E1, O1 and O2 only.
    pub protocol: Vec<Sample>,
    /// Field wakes at low SNR, equally over the regimes.
    pub noisy: Vec<Sample>,
}

/// The low-SNR training draws: `per_regime` field draws of `seed`, the i-th at the i-th SNR of
/// the golden-ratio sequence over [`NOISY_SNR_DB`].
fn noisy_draws(per_regime: usize, seed: u64) -> Vec<Draw> {
    let (low, high) = NOISY_SNR_DB;
    envelope_draws(Envelope::Field, per_regime, seed)
        .iter()
        .enumerate()
        .map(|(i, d)| {
            let golden = (i as f64 * 0.618_033_988_749_895).fract();
            d.with_snr(low + (high - low) * golden)
        })
        .collect()
}

/// Simulates the [`TrainingExtras`] of a field library of up to `size` entries drawn with
/// `seed`; a smaller library learns on a prefix of them ([`TrainingExtras::for_size`]).
pub fn simulate_extras(
    model: &SensorModel,
    size: usize,
    seed: u64,
    progress: &Progress,
) -> Result<TrainingExtras, BuildError> {
    let noisy = noisy_draws(size / 5, seed.wrapping_add(NOISY_SEED_OFFSET));
    Ok(TrainingExtras {
        protocol: extract_counts(
            model,
            Envelope::Paper,
            protocol_counts(size),
            seed.wrapping_add(PROTOCOL_SEED_OFFSET),
            FeatureSet::Field,
            progress,
        )?,
        noisy: simulate_and_extract(model, &noisy, 0, FeatureSet::Field, progress)?,
    })
}

impl TrainingExtras {
    /// The training wakes of a library of `size` entries: the first
    /// [`Entries::pool_size`] field wakes of `field_pool` in the field shares, and prefixes of the extras.
    pub fn for_size(&self, field_pool: &[Sample], size: usize) -> Vec<Sample> {
        let pool_size = Entries::Learned.pool_size(size);
        let mut training = take_counts(field_pool, regime_counts(FeatureSet::Field, pool_size));
        training.extend(take_counts(&self.protocol, protocol_counts(size)));
        training.extend(take_per_regime(&self.noisy, size / 5));
        training
    }
}

/// The field distance's factor per feature, as [`assemble`](super::assembly::assemble)
/// scales a field library of `entries`.
fn field_scale(entries: &[Sample]) -> Vec<f64> {
    let features: Vec<f32> = entries
        .iter()
        .filter_map(|s| s.extraction.as_ref().ok())
        .flat_map(|e| e.features.as_slice().to_vec())
        .collect();
    field_scaling(&features)
        .scale
        .iter()
        .map(|&x| f64::from(x))
        .collect()
}

/// The shipped learning of a field library drawn with `seed` ([`FIELD_EPOCHS`], [`FIELD_RATE`],
/// [`FIELD_STEEPNESS`], the visiting order of `seed`).
pub fn field_learning(seed: u64) -> Learning {
    Learning {
        epochs: FIELD_EPOCHS,
        rate: FIELD_RATE,
        steepness: FIELD_STEEPNESS,
        seed,
    }
}

/// `entries` learned on `training` with the field distance ([`learn`] in the coordinates
/// [`assemble`](super::assembly::assemble) gives a field library of these entries): what a field library is assembled from.
pub fn learned_entries(
    entries: &[Sample],
    training: &[Sample],
    learning: Learning,
    progress: &Progress,
) -> Vec<Sample> {
    learn(entries, training, &field_scale(entries), learning, progress)
}

#[cfg(test)]
mod tests {
    use super::*;

    const LEARNING: Learning = Learning {
        epochs: 30,
        rate: 0.2,
        steepness: 4.0,
        seed: 7,
    };

    /// Two classes on a line, class 0 on [-1, 0), class 1 on (0, 1], evenly spaced.
    fn line_pool() -> Vec<(u8, Vec<f64>)> {
        (1..=200)
            .flat_map(|i| {
                let x = i as f64 / 200.0;
                [(0u8, vec![-x]), (1u8, vec![x])]
            })
            .collect()
    }

    fn nearest_class(rows: &[(u8, Vec<f64>)], x: &[f64]) -> u8 {
        rows.iter()
            .min_by(|a, b| distance2(&a.1, x).total_cmp(&distance2(&b.1, x)))
            .map(|r| r.0)
            .unwrap()
    }

    fn errors(rows: &[(u8, Vec<f64>)], pool: &[(u8, Vec<f64>)]) -> usize {
        pool.iter()
            .filter(|(c, x)| nearest_class(rows, x) != *c)
            .count()
    }

    /// Entries at -0.6 (class 0) and -0.2 (class 1) put the 1-NN border at -0.4, so the 79
    /// class-0 pool points in (-0.4, 0) are answered wrong (-0.4 itself is a tie, which goes to
    /// the first entry); the classes' true border is 0. Learning must move the
    /// border (the entries' midpoint) to within 0.05 of it.
    #[test]
    fn learning_moves_a_misplaced_border_to_the_classes_border() {
        let pool = line_pool();
        let mut rows = vec![(0u8, vec![-0.6]), (1u8, vec![-0.2])];
        assert_eq!(errors(&rows, &pool), 79);
        learn_rows(&mut rows, &pool, LEARNING, &ProgressBar::hidden());
        let border = (rows[0].1[0] + rows[1].1[0]) / 2.0;
        assert!(border.abs() < 0.05, "border {border}, entries {rows:?}");
        assert!(
            errors(&rows, &pool) <= 10,
            "{} errors",
            errors(&rows, &pool)
        );
        assert!(rows[0].1[0] < 0.0 && rows[1].1[0] > 0.0, "{rows:?}");
    }

    /// Entries already on the right sides, far from the border, move little: a pool point far
    /// from every border has a relative distance difference near -1, where the sigmoid is flat.
    #[test]
    fn entries_that_answer_right_stay_near_where_they_were() {
        let pool: Vec<_> = line_pool()
            .into_iter()
            .filter(|(_, x)| x[0].abs() > 0.5)
            .collect();
        let mut rows = vec![(0u8, vec![-0.75]), (1u8, vec![0.75])];
        learn_rows(&mut rows, &pool, LEARNING, &ProgressBar::hidden());
        assert!((rows[0].1[0] + 0.75).abs() < 0.1, "{rows:?}");
        assert!((rows[1].1[0] - 0.75).abs() < 0.1, "{rows:?}");
        assert_eq!(errors(&rows, &pool), 0);
    }

    /// The same seed gives the same bits (the committed library regenerates); another seed
    /// visits the pool in another order.
    #[test]
    fn learning_is_deterministic_for_a_seed() {
        let pool = line_pool();
        let run = |seed| {
            let mut rows = vec![(0u8, vec![-0.6]), (1u8, vec![-0.2])];
            learn_rows(
                &mut rows,
                &pool,
                Learning { seed, ..LEARNING },
                &ProgressBar::hidden(),
            );
            rows.iter().map(|r| r.1[0].to_bits()).collect::<Vec<_>>()
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
    }

    /// A pool point on an entry (distances 0 and 0) or with no entry of the other class moves
    /// nothing and yields no NaN.
    #[test]
    fn degenerate_steps_move_nothing() {
        let mut rows = vec![(0u8, vec![0.5]), (1u8, vec![0.5])];
        step(&mut rows, &[0.5], 0, 0.2, 4.0);
        assert_eq!(rows, vec![(0u8, vec![0.5]), (1u8, vec![0.5])]);
        let mut alone = vec![(0u8, vec![0.1])];
        step(&mut alone, &[0.3], 0, 0.2, 4.0);
        assert_eq!(alone, vec![(0u8, vec![0.1])]);
    }
}
