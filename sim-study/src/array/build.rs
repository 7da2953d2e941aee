//! The array library: entries are the array envelope's draws as drawn (their features and
//! truth), standardized per feature with a weight per feature kind; then k, the `unknown`
//! rule (fewest votes, largest nearest distance) and the interval widths are calibrated on
//! validation wakes, so the test wakes of [`super::evaluate`] judge choices made elsewhere.

use classifier_core::WakeLabel;
use classifier_core::array::classify::LABEL_MODEL_WEIGHT;
use classifier_core::array::header::{
    label_model_len, label_model_value, linear_model_value, squared_features,
};
use classifier_core::array::{
    ArrayChannel, ArrayClassification, ArrayFeatures, ArrayHeader, ArrayTable, ArrayTarget,
    WakeSide, decide, encode_array_full, mirror_map,
};
use classifier_core::config::{ARRAY_MAX_CHANNELS, ARRAY_MODEL_LEN, K_MAX};
use classifier_core::features::field::FIELD_DIM;
use classifier_core::library::LibraryError;
use sim_physics::array::ChannelList;
use sim_physics::signal::SensorConfig;

use super::model::{ModelConfig, TrainConfig, calibrate_threshold, train, training_set};
use super::wakes::{
    ArrayStudyError, ArrayWake, features, library_channels, simulate, simulate_features,
};
use crate::progress::Progress;

/// The distance weights chosen on validation wakes by coordinate descent from 3 : 0.5 : 0.25
/// (field features : levels : lags), `studies/array_select.rs`: the kNN's right rate before
/// `unknown` on 1000 validation wakes is 80.3% with these, 77.9% with the former groups.
pub const SELECTED_WEIGHTS: FeatureWeights = {
    let mut w = FeatureWeights::groups(3.0, 0.5, 0.25);
    w.field[9] = 0.25;
    w.level[0][1] = 0.25;
    w.lag[2] = 0.1;
    w
};

/// What to build.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArrayLibraryConfig {
    /// Library draws per label.
    pub per_regime: usize,
    /// Validation draws per label.
    pub validation_per_regime: usize,
    /// Seed of the library draws.
    pub seed: u64,
    /// Seed of the validation draws.
    pub validation_seed: u64,
    /// Neighbours (of a library with no `unknown` rule: the sensor study's).
    pub k: u8,
    /// The k the builder tries: it keeps the one whose calibrated `unknown` rule answers the
    /// most validation wakes.
    pub k_candidates: &'static [u8],
    /// Distance weights per feature kind.
    pub weights: FeatureWeights,
    /// Accuracy of answered validation wakes the `unknown` rule must reach.
    pub answered_accuracy: f64,
    /// Coverage the intervals are widened to on validation wakes.
    pub coverage: f64,
    /// The trained regime model (its label and confidence replace the vote's), or none.
    pub model: Option<ModelConfig>,
}

/// The regime model the builder trains by default: a 48-unit tanh layer on 4000 draws per
/// label (`studies/array_model.rs`: on validation the answers at 98% right grow with the
/// draws, 50% of the wakes with 2000 per label, 58% with 4000; 32 and 64 units answer alike).
pub const DEFAULT_MODEL: ModelConfig = ModelConfig {
    per_regime: 4_000,
    seed: super::seeds::MODEL_TRAINING,
    train: TrainConfig {
        hidden: 48,
        epochs: 60,
        batch: 256,
        learning_rate: 3e-3,
        weight_decay: 1e-4,
        seed: super::seeds::MODEL_TRAINING,
    },
};

impl Default for ArrayLibraryConfig {
    fn default() -> Self {
        ArrayLibraryConfig {
            per_regime: 600,
            validation_per_regime: 150,
            seed: super::seeds::LIBRARY,
            validation_seed: super::seeds::VALIDATION,
            k: 11,
            k_candidates: &[11, 13, 15],
            weights: SELECTED_WEIGHTS,
            answered_accuracy: 0.98,
            coverage: 0.90,
            model: Some(DEFAULT_MODEL),
        }
    }
}

/// The library file and what its calibration saw on the validation wakes.
#[derive(Clone, Debug)]
pub struct BuiltArray {
    /// The encoded library.
    pub bytes: Vec<u8>,
    /// Entries.
    pub entries: usize,
    /// Validation wakes with features.
    pub validation: usize,
    /// Of them answered, and right among the answered.
    pub answered: usize,
    /// Right among the answered.
    pub right: usize,
}

/// Builds and calibrates the array library of `list`.
pub fn build_array_library(
    config: &SensorConfig,
    list: &ChannelList,
    cfg: &ArrayLibraryConfig,
    progress: &Progress,
) -> Result<BuiltArray, ArrayStudyError> {
    let channels = library_channels(config, list)?;
    let wakes = simulate(config, list, cfg.per_regime, cfg.seed, progress)?;
    let (feats, targets) = entries(&channels, &wakes);
    let mut header = ArrayHeader::new(channels.clone(), cfg.k.clamp(1, K_MAX as u8));
    standardize(&mut header, &feats, &cfg.weights);
    let models = fit_models(&header, &feats, &targets);
    let mut regime: Vec<f32> = Vec::new();
    let library = |h: &ArrayHeader, lin: &[Model; 3], m: &[LabelModels; 2], r: &[f32]| {
        let lin = [&lin[0][..], &lin[1][..], &lin[2][..]];
        encode_array_full(h, &feats, &targets, lin, [&m[0], &m[1]], r)
            .map_err(|e| ArrayStudyError::Channels(library_error(e)))
    };
    let validation = simulate(
        config,
        list,
        cfg.validation_per_regime,
        cfg.validation_seed,
        progress,
    )?;
    let vfeats: Vec<(ArrayFeatures, ArrayTarget)> = features(&channels, &validation)
        .into_iter()
        .zip(&validation)
        .filter_map(|(f, w)| f.ok().map(|f| (f, w.target)))
        .collect();
    let mut best: Option<(usize, ArrayHeader)> = None;
    for &k in cfg.k_candidates.iter().chain([cfg.k].iter()) {
        let mut trial = header.clone();
        trial.k = k.clamp(1, K_MAX as u8);
        trial.min_votes = trial.min_votes.min(trial.k);
        let draft = library(&trial, &Default::default(), &Default::default(), &[])?;
        let table =
            ArrayTable::decode(&draft).map_err(|e| ArrayStudyError::Channels(library_error(e)))?;
        calibrate(&mut trial, &table, &vfeats, cfg);
        let (answered, right) = score_rule(&trial, &table, &vfeats);
        let ok = crate::statistics::ratio(right, answered) >= cfg.answered_accuracy;
        let score = if ok { answered } else { 0 };
        if best.as_ref().is_none_or(|(b, _)| score > *b) {
            best = Some((score, trial));
        }
    }
    if let Some((_, chosen)) = best {
        header = chosen;
    }
    if let Some(m) = &cfg.model {
        regime = train_model(config, list, &channels, m, progress)?;
        header.model_hidden = m.train.hidden as u8;
        // The widening is recalibrated on the ranges as the neighbours give them.
        header.widen = [1.0; 3];
        let draft = library(&header, &Default::default(), &Default::default(), &regime)?;
        let table =
            ArrayTable::decode(&draft).map_err(|e| ArrayStudyError::Channels(library_error(e)))?;
        calibrate_model(&mut header, &table, &vfeats, cfg);
    }
    let draft = library(&header, &Default::default(), &Default::default(), &regime)?;
    let table =
        ArrayTable::decode(&draft).map_err(|e| ArrayStudyError::Channels(library_error(e)))?;
    let linear = choose_models(&mut header, &table, &vfeats, models, cfg.coverage);
    let label_models = fit_label_models(&header, &feats, &targets);
    let label_models = choose_label_models(
        &mut header,
        &table,
        &vfeats,
        &linear,
        label_models,
        cfg.coverage,
    );
    let table =
        ArrayTable::decode(&draft).map_err(|e| ArrayStudyError::Channels(library_error(e)))?;
    let (answered, right) = score_rule(&header, &table, &vfeats);
    Ok(BuiltArray {
        bytes: library(&header, &linear, &label_models, &regime)?,
        entries: targets.len(),
        validation: vfeats.len(),
        answered,
        right,
    })
}

/// Whether `header`'s rule answers `r`, the no-wake rule aside: with a regime model in
/// `table`, confident enough; without, voted by enough neighbours; and near enough an entry.
pub fn sure(header: &ArrayHeader, table: &ArrayTable<'_>, r: &ArrayClassification) -> bool {
    let confident = if table.regime_model().is_some() {
        r.confidence >= header.model_confidence
    } else {
        r.votes >= header.min_votes
    };
    confident && r.distance <= header.reject_distance
}

/// Simulates the model's training draws and trains it; returns its library section.
fn train_model(
    config: &SensorConfig,
    list: &ChannelList,
    channels: &[ArrayChannel],
    m: &ModelConfig,
    progress: &Progress,
) -> Result<Vec<f32>, ArrayStudyError> {
    let drawn = simulate_features(config, list, channels, m.per_regime, m.seed, progress)?;
    let dim = classifier_core::array::array_dim(channels.len());
    let (standardizer, z, y) = training_set(&drawn, dim);
    let bar = progress.bar(m.train.epochs, "training the regime model");
    let net = train(&z, &y, dim, &m.train, |_, _| bar.inc(1));
    bar.finish_and_clear();
    Ok(net.section(&standardizer))
}

/// How much more right than `cfg.answered_accuracy` the regime model's answers must be on the
/// validation wakes: the threshold that answers the most at exactly the goal is chosen for
/// its luck on those wakes, so on new wakes it falls short about half the time (a model and
/// no-wake rule chosen at 0.98 answered test wakes 97.5% right).
const MODEL_SELECTION_MARGIN: f64 = 0.005;

/// The regime model's `unknown` rule: for each nearest-distance radius (quantiles of the
/// validation wakes' distances, or none), the lowest confidence whose answers are at least
/// `cfg.answered_accuracy` + [`MODEL_SELECTION_MARGIN`] right on the validation wakes the
/// no-wake rule lets through;
/// keeps the pair that answers the most (ties: the larger radius). The widening of the
/// intervals is recalibrated for the answers of that rule.
fn calibrate_model(
    header: &mut ArrayHeader,
    table: &ArrayTable<'_>,
    wakes: &[(ArrayFeatures, ArrayTarget)],
    cfg: &ArrayLibraryConfig,
) {
    let decided: Vec<_> = wakes.iter().map(|(f, t)| (decide(table, *f), *t)).collect();
    let mut distances: Vec<f32> = decided.iter().map(|(r, _)| r.distance).collect();
    distances.sort_by(f32::total_cmp);
    let quantile = |q: f64| {
        let i = ((distances.len() as f64 - 1.0) * q).round() as usize;
        distances.get(i).copied().unwrap_or(f32::INFINITY)
    };
    let radii = [0.95, 0.98, 0.99, 0.995, 1.0].map(quantile);
    let mut best: Option<(usize, f32, f32)> = None;
    for &radius in [f32::INFINITY].iter().chain(radii.iter().rev()) {
        let scored: Vec<(f64, bool)> = decided
            .iter()
            .filter(|(r, _)| !r.no_wake && r.distance <= radius)
            .map(|(r, t)| (f64::from(r.confidence), r.voted == t.label))
            .collect();
        let target = (cfg.answered_accuracy + MODEL_SELECTION_MARGIN).min(1.0);
        let Some((threshold, answered)) = calibrate_threshold(&scored, target) else {
            continue;
        };
        if best.is_none_or(|(b, _, _)| answered > b) {
            best = Some((answered, threshold as f32, radius));
        }
    }
    let (_, threshold, radius) = best.unwrap_or((0, 1.0, f32::INFINITY));
    header.model_confidence = threshold.clamp(0.0, 1.0);
    header.reject_distance = radius;
    widen(header, table, &decided, cfg.coverage);
}

fn library_error(e: LibraryError) -> String {
    format!("array library not encodable: {e}")
}

/// Entry-major features and truths of the wakes with every feature.
pub fn entries(
    channels: &heapless::Vec<ArrayChannel, ARRAY_MAX_CHANNELS>,
    wakes: &[ArrayWake],
) -> (Vec<f32>, Vec<ArrayTarget>) {
    let mut feats = Vec::new();
    let mut targets = Vec::new();
    for (f, w) in features(channels, wakes).into_iter().zip(wakes) {
        // Entries carry every feature (a wake whose lead fit failed is a query, not an entry).
        if let Ok(f) = f.as_ref().map_err(|_| ()).and_then(|f| {
            if f.valid[..f.dim].iter().all(|v| *v) {
                Ok(f)
            } else {
                Err(())
            }
        }) {
            feats.extend_from_slice(f.as_slice());
            targets.push(w.target);
        }
    }
    (feats, targets)
}

/// What kind of feature an array feature is: the distance weights are one per kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FeatureKind {
    /// The lead's field feature of this index.
    Field(usize),
    /// `ln` of a harmonic's level (0 the fundamental, 1 the second) on a slot of the lower
    /// flank (`near`: in the mirror frame, the wake's own flank) or not.
    Level { harmonic: usize, near: bool },
    /// The phase lag of a consecutive slot pair: both on the lower flank (0), across the
    /// flanks (1), both on the upper flank (2).
    Lag(usize),
}

/// The distance weight of each [`FeatureKind`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeatureWeights {
    /// Per field feature.
    pub field: [f32; FIELD_DIM],
    /// `[harmonic][near as usize]`: far, then near.
    pub level: [[f32; 2]; 2],
    /// Lower-flank, across-flank and upper-flank lags.
    pub lag: [f32; 3],
}

impl FeatureWeights {
    /// One weight for every field feature, level and lag.
    pub const fn groups(field: f32, level: f32, lag: f32) -> Self {
        FeatureWeights {
            field: [field; FIELD_DIM],
            level: [[level; 2]; 2],
            lag: [lag; 3],
        }
    }

    /// The weight of `kind`.
    pub fn of(&self, kind: FeatureKind) -> f32 {
        let w = match kind {
            FeatureKind::Field(j) => self.field.get(j),
            FeatureKind::Level { harmonic, near } => self
                .level
                .get(harmonic)
                .and_then(|l| l.get(usize::from(near))),
            FeatureKind::Lag(k) => self.lag.get(k),
        };
        w.copied().unwrap_or(1.0)
    }

    /// The weight of `kind`, mutable (for a search over weights).
    pub fn get_mut(&mut self, kind: FeatureKind) -> Option<&mut f32> {
        match kind {
            FeatureKind::Field(j) => self.field.get_mut(j),
            FeatureKind::Level { harmonic, near } => self
                .level
                .get_mut(harmonic)
                .and_then(|l| l.get_mut(usize::from(near))),
            FeatureKind::Lag(k) => self.lag.get_mut(k),
        }
    }
}

/// The kind of feature `j` for `channels` (layout of conventions §11: field features, the
/// fundamental's levels, the second harmonic's, the lags).
pub fn feature_kind(j: usize, channels: &[ArrayChannel]) -> FeatureKind {
    let c = channels.len();
    let lower = |slot: usize| {
        channels
            .get(slot)
            .and_then(ArrayChannel::flank)
            .is_none_or(|(side, _)| side == WakeSide::Below)
    };
    if j < FIELD_DIM {
        FeatureKind::Field(j)
    } else if j < FIELD_DIM + 2 * c {
        let j = j - FIELD_DIM;
        FeatureKind::Level {
            harmonic: j / c.max(1),
            near: lower(j % c.max(1)),
        }
    } else {
        let pair = (j - FIELD_DIM - 2 * c) / 2;
        FeatureKind::Lag(match (lower(pair), lower(pair + 1)) {
            (true, true) => 0,
            (false, false) => 2,
            _ => 1,
        })
    }
}

/// Centre = mean, scale = the kind's weight / std per feature ([`feature_kind`]); the sensor
/// study standardizes its subsets with it.
pub fn standardize(header: &mut ArrayHeader, feats: &[f32], weights: &FeatureWeights) {
    let dim = header.dim();
    let n = (feats.len() / dim.max(1)).max(1);
    for j in 0..dim {
        let col = feats.chunks_exact(dim).map(|r| r[j] as f64);
        let mean = col.clone().sum::<f64>() / n as f64;
        let var = col.map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
        let std = var.sqrt();
        let w = weights.of(feature_kind(j, &header.channels));
        header.center[j] = mean as f32;
        // A weight of 0 leaves a feature out of the distance (the header wants scales > 0).
        header.scale[j] = if std > 1e-12 && std.is_finite() {
            (f64::from(w).max(1e-9) / std) as f32
        } else {
            1.0
        };
    }
}

/// Answered and right among them, on `wakes`, with `header`'s rule.
fn score_rule(
    header: &ArrayHeader,
    table: &ArrayTable<'_>,
    wakes: &[(ArrayFeatures, ArrayTarget)],
) -> (usize, usize) {
    let mut answered = 0;
    let mut right = 0;
    for (f, t) in wakes {
        let r = decide(table, *f);
        if sure(header, table, &r) {
            answered += 1;
            right += usize::from(r.voted == t.label);
        }
    }
    (answered, right)
}

/// Chooses `min_votes` and `reject_distance` (the most answers whose accuracy reaches
/// `cfg.answered_accuracy`, else the most accurate rule) and the widening of each interval
/// (the `cfg.coverage` quantile of the factor each right answer needs to cover its truth).
fn calibrate(
    header: &mut ArrayHeader,
    table: &ArrayTable<'_>,
    wakes: &[(ArrayFeatures, ArrayTarget)],
    cfg: &ArrayLibraryConfig,
) {
    let decided: Vec<_> = wakes.iter().map(|(f, t)| (decide(table, *f), *t)).collect();
    let k = header.k;
    let mut distances: Vec<f32> = decided.iter().map(|(r, _)| r.distance).collect();
    distances.sort_by(f32::total_cmp);
    let quantile = |q: f64| {
        let i = ((distances.len() as f64 - 1.0) * q).round() as usize;
        distances.get(i).copied().unwrap_or(f32::INFINITY)
    };
    let radii = [0.8, 0.9, 0.95, 0.97, 0.98, 0.99, 0.995, 1.0].map(quantile);
    let mut best: Option<(bool, usize, f64, u8, f32)> = None;
    for votes in k.div_ceil(2)..=k {
        for &radius in radii.iter().chain([f32::INFINITY].iter()) {
            let (mut answered, mut right) = (0usize, 0usize);
            for (r, t) in &decided {
                if r.votes >= votes && r.distance <= radius {
                    answered += 1;
                    right += usize::from(r.voted == t.label);
                }
            }
            let accuracy = crate::statistics::ratio(right, answered);
            let ok = accuracy >= cfg.answered_accuracy;
            let key = (ok, if ok { answered } else { 0 }, accuracy, votes, radius);
            let better = match best {
                None => true,
                Some((bok, bans, bacc, _, _)) => {
                    (ok, key.1) > (bok, bans) || ((ok, key.1) == (bok, bans) && accuracy > bacc)
                }
            };
            if better {
                best = Some(key);
            }
        }
    }
    if let Some((_, _, _, votes, radius)) = best {
        header.min_votes = votes;
        header.reject_distance = radius;
    }
    widen(header, table, &decided, cfg.coverage);
}

/// The widening of each interval: the factor that makes `[med - w (med - min), med + w (max -
/// med)]` reach the truth, per right answer of `header`'s rule, its `coverage` quantile
/// (`table`'s widening must be 1: the ranges as the neighbours give them).
fn widen(
    header: &mut ArrayHeader,
    table: &ArrayTable<'_>,
    decided: &[(ArrayClassification, ArrayTarget)],
    coverage: f64,
) {
    let mut needs: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for (r, t) in decided {
        if !sure(header, table, r) || r.voted != t.label {
            continue;
        }
        for (need, (e, truth)) in
            needs
                .iter_mut()
                .zip([(r.h, t.h), (r.yaw, t.yaw_deg), (r.strength, t.strength)])
        {
            let (med, lo, hi) = (e.value as f64, e.lo as f64, e.hi as f64);
            let truth = truth as f64;
            let w = if truth >= med {
                if truth == med {
                    0.0
                } else if hi > med {
                    (truth - med) / (hi - med)
                } else {
                    f64::INFINITY
                }
            } else if lo < med {
                (med - truth) / (med - lo)
            } else {
                f64::INFINITY
            };
            need.push(w);
        }
    }
    for (slot, mut need) in header.widen.iter_mut().zip(needs) {
        need.sort_by(f64::total_cmp);
        let i = ((need.len() as f64 - 1.0) * coverage).ceil() as usize;
        let w = need.get(i).copied().unwrap_or(1.0);
        *slot = if w.is_finite() {
            w.min(100.0) as f32
        } else {
            100.0
        };
    }
}

/// A linear model's coefficients.
type Model = heapless::Vec<f32, ARRAY_MODEL_LEN>;

/// What an entry's estimate `e` (0 h, 1 yaw, 2 strength) is in the features' frame: the yaw
/// of a wake above is its mirror's, `-yaw`, when the list is mirror-symmetric.
fn frame_truth(e: usize, t: &ArrayTarget, mirrored: bool) -> f64 {
    match e {
        0 => f64::from(t.h),
        1 if mirrored && t.side == WakeSide::Above => -f64::from(t.yaw_deg),
        1 => f64::from(t.yaw_deg),
        _ => f64::from(t.strength),
    }
}

/// Least squares (ridge 1e-2, in f64) of h, the yaw and the strength on every feature and an
/// intercept, over the library's entries.
fn fit_models(header: &ArrayHeader, feats: &[f32], targets: &[ArrayTarget]) -> [Model; 3] {
    let dim = header.dim();
    let mirrored = mirror_map(&header.channels).is_some();
    let p = dim + 1;
    let mut gram = vec![vec![0.0f64; p]; p];
    let mut rhs = [vec![0.0f64; p], vec![0.0f64; p], vec![0.0f64; p]];
    for (row, t) in feats.chunks_exact(dim.max(1)).zip(targets) {
        let x: Vec<f64> = row.iter().map(|&v| f64::from(v)).chain([1.0]).collect();
        for i in 0..p {
            for j in 0..p {
                gram[i][j] += x[i] * x[j];
            }
            for (e, r) in rhs.iter_mut().enumerate() {
                r[i] += x[i] * frame_truth(e, t, mirrored);
            }
        }
    }
    for (i, row) in gram.iter_mut().enumerate() {
        row[i] += 1e-2;
    }
    rhs.map(|r| {
        let c = solve(gram.clone(), r);
        if c.iter().all(|v| v.is_finite()) {
            c.iter().map(|&v| v as f32).collect()
        } else {
            Model::new()
        }
    })
}

/// `a x = b` by Gauss-Jordan elimination with partial pivoting (NaN when singular).
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let p = b.len();
    for c in 0..p {
        let piv = (c..p)
            .max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))
            .unwrap_or(c);
        a.swap(c, piv);
        b.swap(c, piv);
        let d = a[c][c];
        if d.abs() < 1e-300 {
            return vec![f64::NAN; p];
        }
        for v in &mut a[c][c..p] {
            *v /= d;
        }
        b[c] /= d;
        let pivot = a[c].clone();
        for r in 0..p {
            if r != c {
                let f = a[r][c];
                if f != 0.0 {
                    for (x, y) in a[r][c..p].iter_mut().zip(&pivot[c..p]) {
                        *x -= f * y;
                    }
                    b[r] -= f * b[c];
                }
            }
        }
    }
    b
}

/// Keeps each linear model whose median error on the answered, right validation wakes is below
/// the neighbours' median's, with the `coverage` quantile of its errors as the half width of
/// its interval. Returns the models kept (the others empty).
fn choose_models(
    header: &mut ArrayHeader,
    table: &ArrayTable<'_>,
    wakes: &[(ArrayFeatures, ArrayTarget)],
    models: [Model; 3],
    coverage: f64,
) -> [Model; 3] {
    let mirrored = mirror_map(&header.channels).is_some();
    let dim = header.dim();
    let mut kept: [Model; 3] = Default::default();
    for (e, model) in models.into_iter().enumerate() {
        let (mut with, mut without) = (Vec::new(), Vec::new());
        for (f, t) in wakes {
            let r = decide(table, *f);
            let answered = sure(header, table, &r);
            if !answered || r.voted != t.label {
                continue;
            }
            let coef = |i: usize| model.get(i).copied();
            let Some(v) = linear_model_value(coef, dim, f.as_slice(), &f.valid) else {
                continue;
            };
            let truth = frame_truth(e, t, mirrored);
            with.push((f64::from(v) - truth).abs());
            let knn = [r.h, r.yaw, r.strength][e].value;
            let knn_truth = [t.h, t.yaw_deg, t.strength][e];
            without.push((f64::from(knn) - f64::from(knn_truth)).abs());
        }
        let q = |v: &mut Vec<f64>, p: f64| {
            v.sort_by(f64::total_cmp);
            let i = ((v.len() as f64 - 1.0) * p).ceil() as usize;
            v.get(i).copied().unwrap_or(f64::INFINITY)
        };
        let (mw, mo) = (q(&mut with, 0.5), q(&mut without, 0.5));
        if !with.is_empty() && mw < mo {
            header.half_width[e] = q(&mut with, coverage).min(1e6) as f32;
            kept[e] = model;
        }
    }
    kept
}

/// Per-label models' coefficients (label-major).
type LabelModels = Vec<f32>;

/// Ridge of the per-label models, on features standardized over the label's entries: on
/// validation wakes (`studies/array_estimate_probe.rs`, answered and right, blended 0.8 with
/// the median) 0.1 / 0.3 / 1 / 3 gave h errors of 0.0189 / 0.0189 / 0.0183 / 0.0196 L and
/// strength errors of 9.3 / 9.3 / 10.2 / 11.6%.
const LABEL_RIDGE: f64 = 0.3;

/// Least squares of `ln h` and `ln strength` on every feature and the squares of the regime
/// and amplitude features, per label, over the library's entries of the label (ridge
/// [`LABEL_RIDGE`] on standardized terms, then turned back into coefficients of the raw
/// features). Empty when a label has too few entries.
fn fit_label_models(
    header: &ArrayHeader,
    feats: &[f32],
    targets: &[ArrayTarget],
) -> [LabelModels; 2] {
    let dim = header.dim();
    let squared = squared_features(header.channels.len());
    let terms = dim + squared;
    let p = terms + 1;
    let term = |r: &[f32], j: usize| {
        let x = f64::from(if j < dim { r[j] } else { r[j - dim] });
        if j < dim { x } else { x * x }
    };
    let mut out: [LabelModels; 2] = Default::default();
    for label in WakeLabel::ALL {
        let rows: Vec<(&[f32], &ArrayTarget)> = feats
            .chunks_exact(dim.max(1))
            .zip(targets)
            .filter(|(_, t)| t.label == label)
            .collect();
        if rows.len() < 2 * p {
            return Default::default();
        }
        let n = rows.len() as f64;
        let mean: Vec<f64> = (0..terms)
            .map(|j| rows.iter().map(|(r, _)| term(r, j)).sum::<f64>() / n)
            .collect();
        let sd: Vec<f64> = (0..terms)
            .map(|j| {
                let v = rows
                    .iter()
                    .map(|(r, _)| (term(r, j) - mean[j]).powi(2))
                    .sum::<f64>()
                    / n;
                if v.sqrt() > 1e-9 { v.sqrt() } else { 1.0 }
            })
            .collect();
        let mut gram = vec![vec![0.0f64; p]; p];
        let mut rhs = [vec![0.0f64; p], vec![0.0f64; p]];
        for (r, t) in &rows {
            let x: Vec<f64> = (0..terms)
                .map(|j| (term(r, j) - mean[j]) / sd[j])
                .chain([1.0])
                .collect();
            let y = [f64::from(t.h).ln(), f64::from(t.strength).ln()];
            for i in 0..p {
                for j in 0..p {
                    gram[i][j] += x[i] * x[j];
                }
                for (e, r) in rhs.iter_mut().enumerate() {
                    r[i] += x[i] * y[e];
                }
            }
        }
        for (i, row) in gram.iter_mut().enumerate().take(terms) {
            row[i] += LABEL_RIDGE;
        }
        for (e, r) in rhs.into_iter().enumerate() {
            let c = solve(gram.clone(), r);
            if !c.iter().all(|v| v.is_finite()) {
                return Default::default();
            }
            let mut intercept = c[terms];
            for j in 0..terms {
                out[e].push((c[j] / sd[j]) as f32);
                intercept -= c[j] * mean[j] / sd[j];
            }
            out[e].push(intercept as f32);
        }
    }
    out
}

/// Keeps each per-label model whose blend with the neighbours' median is closer than the
/// library's estimate so far (median |error| for h, median relative error for the strength)
/// on the answered, right validation wakes, with the `coverage` quantile of `|ln(v / truth)|`
/// as the interval's log half width. Returns the models kept (the others empty).
fn choose_label_models(
    header: &mut ArrayHeader,
    table: &ArrayTable<'_>,
    wakes: &[(ArrayFeatures, ArrayTarget)],
    linear: &[Model; 3],
    models: [LabelModels; 2],
    coverage: f64,
) -> [LabelModels; 2] {
    let c = header.channels.len();
    let dim = header.dim();
    let mut kept: [LabelModels; 2] = Default::default();
    for (e, model) in models.into_iter().enumerate() {
        let model_value = |label: classifier_core::WakeLabel, f: &ArrayFeatures| {
            let start = label as usize * label_model_len(c);
            label_model_value(|i| model.get(start + i).copied(), c, f.as_slice(), &f.valid)
        };
        let (mut with, mut without, mut logs) = (Vec::new(), Vec::new(), Vec::new());
        for (f, t) in wakes {
            let r = decide(table, *f);
            let answered = sure(header, table, &r);
            if !answered || r.voted != t.label {
                continue;
            }
            let Some(v) = model_value(r.voted, f) else {
                continue;
            };
            let (median, truth) = if e == 0 {
                (r.h, t.h)
            } else {
                (r.strength, t.strength)
            };
            let coef = |i: usize| linear.get(2 * e)?.get(i).copied();
            let before =
                linear_model_value(coef, dim, f.as_slice(), &f.valid).unwrap_or(median.value);
            let w = f64::from(LABEL_MODEL_WEIGHT);
            let v = w * f64::from(v) + (1.0 - w) * f64::from(median.value);
            let truth = f64::from(truth);
            let scale = if e == 0 { 1.0 } else { truth.abs().max(1e-9) };
            with.push((v - truth).abs() / scale);
            without.push((f64::from(before) - truth).abs() / scale);
            logs.push((v / truth).ln().abs());
        }
        let q = |v: &mut Vec<f64>, p: f64| {
            v.sort_by(f64::total_cmp);
            let i = ((v.len() as f64 - 1.0) * p).ceil() as usize;
            v.get(i).copied().unwrap_or(f64::INFINITY)
        };
        if !with.is_empty() && q(&mut with, 0.5) < q(&mut without, 0.5) {
            header.log_half_width[e] = q(&mut logs, coverage).min(20.0) as f32;
            kept[e] = model;
        }
    }
    kept
}
