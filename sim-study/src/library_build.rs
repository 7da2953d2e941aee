//! Library construction from simulated wakes (conventions §7).
//!
//! A library is `per_regime` protocol realizations of each of the five regimes, turned into
//! feature vectors by classifier-core's own [`classifier_core::features::extract`] (the exact code
//! the classifier runs on a window: there is no second feature implementation), and written in
//! classifier-core's library format.
//!
//! # Reproducibility and subsets
//! The simulator's protocol draws are a per-label prefix family: the first `n` draws of a label
//! for any larger count are the same wakes, bit for bit. [`extract_protocol`] keeps that
//! property even when a feature extraction fails (a wake whose spectrum cannot be fitted is
//! skipped and the next draw of that label takes its place), so a library of `n` per regime is
//! always the first `n` usable wakes of each label. The accuracy study relies on this to cut
//! every library size out of one simulation, and the committed default libraries are the same
//! bytes as the study's largest cell for the same seed.
//!
//! Entries are ordered by label ([`WakeLabel::ALL`]) and by draw within a label.

use std::io::Write as _;
use std::path::Path;

use classifier_core::config::WINDOW_LEN;
use classifier_core::features::field;
use classifier_core::features::{Extraction, FeatureError, FeatureSet, extract};
use classifier_core::knn;
use classifier_core::library::{
    EncodeError, LibraryHeader, Scaling, Storage, StreetRule, Table, TableError, encode, i8_steps,
    quantize,
};
use classifier_core::{VoteClass, WakeLabel};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::prototypes;
use sim_physics::dataset::{Draw, Envelope, Noise, envelope_draws};
use sim_physics::signal::{SensorModel, SignalError};
use sim_physics::wake::WakeSpec;

/// Protocol seed of the committed default libraries and of `evaluate` unless `--seed` is given.
/// Using the same seed means the study's largest library cell *is* the committed library.
pub const DEFAULT_SEED: u64 = 2017;

/// The committed default libraries: (file in `classifier-core/data/`, feature set, entries per
/// regime), all with [`DEFAULT_SEED`]. Each is made by one command,
/// `sim-publisher build-library --per-regime N --seed 2017 --mode MODE --envelope ENV --out classifier-core/data/FILE`,
/// and `tests/evaluation_default_library.rs` regenerates them and checks the bytes.
pub const DEFAULT_LIBRARIES: [(&str, FeatureSet, Envelope, usize); 3] = [
    ("paper.lib", FeatureSet::Paper, Envelope::Paper, 26),
    ("enhanced.lib", FeatureSet::Enhanced, Envelope::Paper, 200),
    (
        "field.lib",
        FeatureSet::Field,
        Envelope::Field,
        FIELD_PER_REGIME,
    ),
];

/// What a library's entries are: the wakes as drawn, or entries learned on a larger pool
/// ([`crate::prototypes`]). A field library's answer rules follow from it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Entries {
    /// The drawn wakes' features.
    Drawn,
    /// Features learned on the training wakes ([`crate::prototypes::learned_entries`]).
    Learned,
}

impl Entries {
    /// The entries of a library of `set` drawn from `envelope`: learned for a field library of
    /// the field envelope. A field library of the protocol is the method's reference in the
    /// protocol alone and keeps its drawn entries.
    pub fn of(set: FeatureSet, envelope: Envelope) -> Self {
        if set == FeatureSet::Field && envelope == Envelope::Field {
            Entries::Learned
        } else {
            Entries::Drawn
        }
    }

    /// k of a field library. Learned entries are each a class's representative of a region,
    /// so the nearest one answers (validation seeds, shipped pipeline: field wakes 96.3% at
    /// k = 1 against 95.3% at k = 3); of drawn entries k = 3 beat k = 5 (92.6% against 91.8% on
    /// field wakes, equal on the protocol's). docs/results.md.
    pub const fn k(self) -> usize {
        match self {
            Entries::Drawn => 3,
            Entries::Learned => 1,
        }
    }

    /// Factor on the [`ENVELOPE_QUANTILE`] envelope variation of a field library. With learned
    /// entries 0.6 (`examples/library_select.rs learn --rejection`, validation seeds: field
    /// wakes answered `unknown` 8 -> 6 of 1000 on seed 555 and 11 -> 7 on 557, non-wakes
    /// rejected 97.0 -> 96.8%); with drawn entries 0.8 (`examples/reject_calibrate.rs`).
    pub const fn envelope_margin(self) -> f32 {
        match self {
            Entries::Drawn => 0.8,
            Entries::Learned => 0.6,
        }
    }

    /// Wakes of the library's own draw that a library of `size` such entries is made from:
    /// learned entries learn on [`prototypes::FIELD_POOL_FACTOR`] times as many.
    pub const fn pool_size(self, size: usize) -> usize {
        match self {
            Entries::Drawn => size,
            Entries::Learned => prototypes::FIELD_POOL_FACTOR * size,
        }
    }
}

/// Entries per regime of the committed field library.
pub const FIELD_PER_REGIME: usize = 400;

/// Why a library could not be built.
#[derive(Debug)]
pub enum BuildError {
    /// The simulator rejected a wake or its configuration.
    Signal(SignalError),
    /// A realization does not have `WINDOW_LEN` samples (the sensor model is misconfigured).
    WindowLength {
        /// Samples expected.
        expected: usize,
        /// Samples found.
        found: usize,
    },
    /// Too many draws of one label failed simulation or feature extraction to fill the library.
    TooManyFailures {
        /// The label.
        label: WakeLabel,
        /// Usable wakes found.
        usable: usize,
        /// Draws tried.
        tried: usize,
    },
    /// classifier-core refused the assembled table.
    Table(TableError),
    /// classifier-core could not encode the table.
    Encode(EncodeError),
    /// Writing a file failed.
    Io(std::io::Error),
}

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BuildError::Signal(_) => f.write_str("simulating a wake failed"),
            BuildError::WindowLength { expected, found } => {
                write!(
                    f,
                    "a realization has {found} samples, the classifier needs {expected}"
                )
            }
            BuildError::TooManyFailures {
                label,
                usable,
                tried,
            } => write!(
                f,
                "only {usable} of {tried} {label} wakes gave a usable spectrum fit; cannot fill the library"
            ),
            BuildError::Table(_) => f.write_str("classifier-core rejected the library table"),
            BuildError::Encode(_) => f.write_str("encoding the library failed"),
            BuildError::Io(_) => f.write_str("writing failed"),
        }
    }
}

impl std::error::Error for BuildError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            BuildError::Signal(e) => Some(e),
            BuildError::Table(e) => Some(e),
            BuildError::Encode(e) => Some(e),
            BuildError::Io(e) => Some(e),
            _ => None,
        }
    }
}

impl From<SignalError> for BuildError {
    fn from(e: SignalError) -> Self {
        BuildError::Signal(e)
    }
}

impl From<std::io::Error> for BuildError {
    fn from(e: std::io::Error) -> Self {
        BuildError::Io(e)
    }
}

/// Why one wake has no feature vector.
#[derive(Clone, Debug)]
pub enum Failure {
    /// The simulator could not produce the window (for example its step budget ran out on a
    /// near-collision); the message is the simulator's.
    Simulation(String),
    /// classifier-core could not extract features (for example no Gaussian fit).
    Features(FeatureError),
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Simulation(m) => write!(f, "simulation failed: {m}"),
            Failure::Features(_) => f.write_str("feature extraction failed"),
        }
    }
}

impl std::error::Error for Failure {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Failure::Simulation(_) => None,
            Failure::Features(e) => Some(e),
        }
    }
}

/// One simulated, feature-extracted wake.
#[derive(Clone, Debug)]
pub struct Sample {
    /// Draw id within its protocol set.
    pub id: u32,
    /// Position among the draws of its label (0 = first draw of that label for the seed).
    pub rank: usize,
    /// True label.
    pub label: WakeLabel,
    /// Wake parameters.
    pub spec: WakeSpec,
    /// Warm-up before the window, time units.
    pub warmup: f64,
    /// Closest-vortex distance h / L (`None`: the protocol's 0.2).
    pub h_over_l: Option<f64>,
    /// Sensor noise of the window (`None`: clean).
    pub noise: Option<Noise>,
    /// Features, spectrum fit and sign statistic, exactly as the classifier computes them; or
    /// why this wake has none.
    pub extraction: Result<Extraction, Failure>,
}

/// Converts a simulated window to the classifier's input type.
pub fn to_window(samples: &[f64]) -> Result<Box<[f32; WINDOW_LEN]>, BuildError> {
    if samples.len() != WINDOW_LEN {
        return Err(BuildError::WindowLength {
            expected: WINDOW_LEN,
            found: samples.len(),
        });
    }
    let mut window = Box::new([0f32; WINDOW_LEN]);
    for (w, s) in window.iter_mut().zip(samples) {
        *w = *s as f32;
    }
    Ok(window)
}

/// A progress bar on stderr of `len` steps, hidden unless `show`.
pub(crate) fn bar(len: usize, message: &str, show: bool) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(len as u64);
    pb.set_style(
        ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} ({elapsed}, eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    pb.set_message(message.to_string());
    pb
}

/// Simulates `draws` and extracts `set` features from each, in parallel, order preserved.
/// `first_rank` is the rank (position among its label's draws) of each label's first draw here.
pub fn simulate_and_extract(
    model: &SensorModel,
    draws: &[Draw],
    first_rank: usize,
    set: FeatureSet,
    progress: bool,
) -> Result<Vec<Sample>, BuildError> {
    let mut seen = [0usize; 5];
    let ranks: Vec<usize> = draws
        .iter()
        .map(|d| {
            let slot = &mut seen[d.label.to_u8() as usize];
            *slot += 1;
            first_rank + *slot - 1
        })
        .collect();
    // One wake at a time (not `dataset::generate`, which stops at the first failure): a draw
    // the simulator cannot integrate is kept as a failed sample, skipped by libraries and
    // counted wrong in tests, instead of aborting a whole study.
    let pb = bar(draws.len(), "wakes", progress);
    let samples = draws
        .par_iter()
        .zip(ranks.par_iter())
        .map(|(d, &rank)| {
            let extraction = match d.simulate(model) {
                Ok(signal) => {
                    let window = to_window(&signal.samples)?;
                    extract(&window, set).map_err(Failure::Features)
                }
                Err(e) => Err(Failure::Simulation(e.to_string())),
            };
            pb.inc(1);
            Ok(Sample {
                id: d.id,
                rank,
                label: d.label,
                spec: d.spec,
                warmup: d.warmup,
                h_over_l: d.h_over_l,
                noise: d.noise,
                extraction,
            })
        })
        .collect::<Result<Vec<_>, BuildError>>();
    pb.finish_and_clear();
    samples
}

/// The first `per_regime` usable wakes of each label for `seed`, ordered by label then draw
/// ([`extract_counts`] with `per_regime` of each).
pub fn extract_protocol(
    model: &SensorModel,
    envelope: Envelope,
    per_regime: usize,
    seed: u64,
    set: FeatureSet,
    progress: bool,
) -> Result<Vec<Sample>, BuildError> {
    extract_counts(model, envelope, [per_regime; 5], seed, set, progress)
}

/// The first `counts[i]` usable wakes of label `WakeLabel::ALL[i]` for `seed`, ordered by label
/// then draw; only those draws are simulated.
///
/// Draws that cannot be simulated or whose features cannot be extracted are skipped; the next
/// draws of the same label are simulated in place of them (up to twice `counts[i] + 8` draws of
/// the label before giving up).
pub fn extract_counts(
    model: &SensorModel,
    envelope: Envelope,
    counts: [usize; 5],
    seed: u64,
    set: FeatureSet,
    progress: bool,
) -> Result<Vec<Sample>, BuildError> {
    let most = counts.into_iter().max().unwrap_or(0);
    let first = label_draws(envelope, most, seed, |label, rank| rank < counts[label]);
    let mut samples = simulate_and_extract(model, &first, 0, set, progress)?;
    let mut drawn = counts;
    for (i, label) in WakeLabel::ALL.into_iter().enumerate() {
        let usable = |samples: &[Sample]| {
            samples
                .iter()
                .filter(|s| s.label == label && s.extraction.is_ok())
                .count()
        };
        while usable(&samples) < counts[i] {
            if drawn[i] >= 2 * (counts[i] + 8) {
                return Err(BuildError::TooManyFailures {
                    label,
                    usable: usable(&samples),
                    tried: drawn[i],
                });
            }
            // Prefix property: per label, the larger draw set starts with the draws already
            // simulated. Only this label's new tail (ranks drawn..) is simulated.
            let more = (drawn[i] / 4).max(4);
            let tail = label_draws(envelope, drawn[i] + more, seed, |l, rank| {
                l == i && rank >= drawn[i]
            });
            samples.extend(simulate_and_extract(model, &tail, drawn[i], set, progress)?);
            drawn[i] += more;
        }
    }
    Ok(take_counts(&samples, counts))
}

/// The draws of `envelope_draws(envelope, per_regime, seed)` for which `keep(label index, rank
/// among the label's draws)` holds, in draw order.
fn label_draws(
    envelope: Envelope,
    per_regime: usize,
    seed: u64,
    keep: impl Fn(usize, usize) -> bool,
) -> Vec<Draw> {
    let mut seen = [0usize; 5];
    envelope_draws(envelope, per_regime, seed)
        .into_iter()
        .filter(|d| {
            let label = d.label.to_u8() as usize;
            seen[label] += 1;
            keep(label, seen[label] - 1)
        })
        .collect()
}

/// The first `per_regime` usable samples of each label (in the order given), ordered by label.
pub fn take_per_regime(samples: &[Sample], per_regime: usize) -> Vec<Sample> {
    take_counts(samples, [per_regime; 5])
}

/// The first `counts[i]` usable samples of label `WakeLabel::ALL[i]` (in the order given),
/// ordered by label.
pub fn take_counts(samples: &[Sample], counts: [usize; 5]) -> Vec<Sample> {
    let mut out = Vec::with_capacity(counts.iter().sum());
    for (label, n) in WakeLabel::ALL.into_iter().zip(counts) {
        let mut of_label: Vec<&Sample> = samples
            .iter()
            .filter(|s| s.label == label && s.extraction.is_ok())
            .collect();
        of_label.sort_by_key(|s| s.rank);
        out.extend(of_label.into_iter().take(n).cloned());
    }
    out
}

/// Shares of the regimes (`WakeLabel::ALL` order: vK, rvK, E1, O1, O2) in a field library, in
/// [`FIELD_SHARE_UNITS`]ths: 2000 entries are 350 vK, 350 rvK, 400 E1, 400 O1 and 500 O2. A
/// 2S street is rigid and was labelled right with far fewer entries, while tight O2 pairs are
/// the errors; chosen with `examples/library_select.rs` on the validation seeds (field 555:
/// 93.9% with equal shares, 94.3-94.6% for every split that moved 2S entries to the 2P regimes,
/// this one best on field and protocol wakes).
pub const FIELD_SHARES: [usize; 5] = [7, 7, 8, 8, 10];

/// Denominator of [`FIELD_SHARES`].
pub const FIELD_SHARE_UNITS: usize = 40;

/// Entries of each label (`WakeLabel::ALL` order) in a library of `size` entries of `set`: an
/// equal split for paper and enhanced libraries, [`FIELD_SHARES`] for field libraries (what
/// the shares leave of `size` goes to O2).
pub fn regime_counts(set: FeatureSet, size: usize) -> [usize; 5] {
    match set {
        FeatureSet::Paper | FeatureSet::Enhanced => [size / 5; 5],
        FeatureSet::Field => {
            let mut counts = FIELD_SHARES.map(|s| size * s / FIELD_SHARE_UNITS);
            let rest = size - counts.iter().sum::<usize>();
            counts[4] += rest;
            counts
        }
    }
}

/// The most entries of one label in a library of `size` entries of `set`.
pub fn max_count(set: FeatureSet, size: usize) -> usize {
    regime_counts(set, size).into_iter().max().unwrap_or(0)
}

/// A library in memory: what gets encoded, plus the header's scaling.
#[derive(Clone, Debug)]
pub struct AssembledLibrary {
    /// Header (feature set, scaling, window length, dt, f_max).
    pub header: LibraryHeader,
    /// Entry-major features, `dim` per entry.
    pub features: Vec<f32>,
    /// One label per entry.
    pub labels: Vec<WakeLabel>,
    /// Per entry, its index in the samples it was assembled from.
    pub sources: Vec<usize>,
}

impl AssembledLibrary {
    /// The encoded library file.
    pub fn encode(&self) -> Result<Vec<u8>, BuildError> {
        encode(&self.header, &self.features, &self.labels).map_err(BuildError::Encode)
    }

    /// Entries.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// No entries.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }
}

/// Quantile of the library's leave-one-out nearest-neighbour distances that, times
/// [`REJECT_MARGIN`], sets the field library's rejection distance. Chosen with
/// `examples/reject_calibrate.rs` on validation seeds (field wakes 555, non-wakes 556) as the
/// rule that rejects most non-wake inputs (91.7%) while rejecting at most 1% of field wakes.
pub const REJECT_QUANTILE: f64 = 0.98;
/// Factor on the [`REJECT_QUANTILE`] distance.
pub const REJECT_MARGIN: f32 = 1.6;

/// Quantile of the envelope variation of a class's library entries that, times
/// [`Entries::envelope_margin`], is that class's `min_envelope_variation` in a field library header.
/// Chosen with `examples/reject_calibrate.rs` on validation seeds (field wakes 555, non-wakes
/// 556, field wakes at 5 dB 557).
pub const ENVELOPE_QUANTILE: f64 = 0.02;
/// The vote classes whose envelope threshold a field library sets (the others get 0: never
/// rejected for a steady amplitude). A 2S street is rigid, so its amplitude is steady by nature
/// and a steady input voted 2S says nothing; on the validation seeds the 2S and E1 thresholds
/// rejected wakes only (E1: O2 wakes voted E1), while O1 and O2 caught the chirps, tones and
/// square waves the distance lets through.
pub const ENVELOPE_CLASSES: [VoteClass; 2] = [VoteClass::O1, VoteClass::O2];

/// Per vote class, `margin` times the `quantile` of the envelope variation of the usable
/// `samples` labelled that class (0 for a class without samples).
pub fn envelope_thresholds(
    samples: &[Sample],
    quantile: f64,
    margin: f32,
) -> [f32; VoteClass::COUNT] {
    let mut out = [0.0f32; VoteClass::COUNT];
    for (c, o) in out.iter_mut().enumerate() {
        let mut v: Vec<f32> = samples
            .iter()
            .filter(|s| s.label.vote_class() as usize == c)
            .filter_map(|s| s.extraction.as_ref().ok())
            .map(|e| e.envelope_variation)
            .collect();
        if v.is_empty() {
            continue;
        }
        v.sort_by(f32::total_cmp);
        let i = ((v.len() - 1) as f64 * quantile).round() as usize;
        let t = v[i.min(v.len() - 1)] * margin;
        *o = if t.is_finite() && t > 0.0 { t } else { 0.0 };
    }
    out
}

/// [`envelope_thresholds`] for the [`ENVELOPE_CLASSES`] only, 0 (never rejected) for the other
/// classes: a field library header's `min_envelope_variation`.
pub fn gated_envelope_thresholds(
    samples: &[Sample],
    quantile: f64,
    margin: f32,
) -> [f32; VoteClass::COUNT] {
    let all = envelope_thresholds(samples, quantile, margin);
    let mut out = [0.0f32; VoteClass::COUNT];
    for c in ENVELOPE_CLASSES {
        out[c as usize] = all[c as usize];
    }
    out
}

/// Assembles usable `samples` into a library of feature set `set` for a sensor at `sensor_x`:
/// raw features for paper mode (conventions §9: Euclidean distance on raw V), features
/// standardized over these entries for the enhanced set, and for the field set standardized,
/// weighted ([`field::WEIGHTS`]), stored as i8 in ascending order of feature 0's code (the
/// kNN's ordered search; [`AssembledLibrary::sources`] maps entries back), with the passing-frequency 2S rule, a
/// rejection distance and per-class envelope thresholds calibrated on the entries, and k and
/// the envelope margin of `entries`. Samples whose extraction failed are left out.
pub fn assemble(
    samples: &[Sample],
    set: FeatureSet,
    sensor_x: f64,
    entries: Entries,
) -> AssembledLibrary {
    assemble_with(samples, set, sensor_x, FIELD_STEP_QUANTILE, entries)
}

/// [`assemble`] with the field library's i8 steps set by `step_quantile`
/// ([`FIELD_STEP_QUANTILE`]; 1 = the largest deviation, no entry saturates).
pub fn assemble_with(
    samples: &[Sample],
    set: FeatureSet,
    sensor_x: f64,
    step_quantile: f64,
    entries: Entries,
) -> AssembledLibrary {
    let dim = set.dim();
    let mut features = Vec::with_capacity(samples.len() * dim);
    let mut labels = Vec::with_capacity(samples.len());
    let mut sources = Vec::with_capacity(samples.len());
    let mut skew_of_vk = 0i64;
    for (i, s) in samples.iter().enumerate() {
        if let Ok(ex) = &s.extraction {
            features.extend_from_slice(ex.features.as_slice());
            labels.push(s.label);
            sources.push(i);
            if s.label == WakeLabel::Vk {
                skew_of_vk += if ex.sign_statistic > 0.0 { 1 } else { -1 };
            }
        }
    }
    let scaling = match set {
        FeatureSet::Paper => Scaling::identity(dim),
        FeatureSet::Enhanced => Scaling::standardize(dim, &features),
        FeatureSet::Field => field_scaling(&features),
    };
    let mut header = LibraryHeader::new(set, scaling);
    header.sensor_x = sensor_x as f32;
    // The skewness sign of vK at this sensor position, from the library's own vK entries.
    header.street_rule = StreetRule::Skewness {
        positive_is_vk: skew_of_vk >= 0,
    };
    if set == FeatureSet::Field {
        header.street_rule = StreetRule::Frequency {
            street_frequency: 1.0,
        };
        header.default_k = entries.k() as u8;
        header.storage = quantile_storage(&features, &header.scaling.center, step_quantile);
        // Rows as the file stores them, so calibration and evaluation see the shipped values.
        features = dequantized(&header, &features);
        (features, labels, sources) = ascending_first_code(&header, features, labels, sources);
        header.reject_distance = calibrate_rejection(&header, &features, &labels);
        header.min_envelope_variation =
            gated_envelope_thresholds(samples, ENVELOPE_QUANTILE, entries.envelope_margin());
    }
    AssembledLibrary {
        header,
        features,
        labels,
        sources,
    }
}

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
fn ascending_first_code(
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
fn quantile_storage(features: &[f32], center: &[f32], quantile: f64) -> Storage {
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
fn dequantized(header: &LibraryHeader, features: &[f32]) -> Vec<f32> {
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

/// Leave-one-out nearest-neighbour distances of a library's entries.
pub fn leave_one_out_distances(
    header: &LibraryHeader,
    features: &[f32],
    labels: &[WakeLabel],
) -> Vec<f32> {
    let dim = header.feature_set.dim();
    let Ok(table) = Table::from_slices(header, features, labels) else {
        return Vec::new();
    };
    features
        .par_chunks_exact(dim)
        .enumerate()
        .filter_map(|(i, row)| {
            let n = knn::nearest(&table, row, 2).ok()?;
            n.iter().find(|n| n.index as usize != i).map(|n| n.distance)
        })
        .collect()
}

/// [`REJECT_MARGIN`] times the [`REJECT_QUANTILE`] of the leave-one-out distances.
fn calibrate_rejection(header: &LibraryHeader, features: &[f32], labels: &[WakeLabel]) -> f32 {
    let mut d = leave_one_out_distances(header, features, labels);
    if d.is_empty() {
        return f32::INFINITY;
    }
    d.sort_by(f32::total_cmp);
    let i = ((d.len() - 1) as f64 * REJECT_QUANTILE).round() as usize;
    let r = d[i.min(d.len() - 1)] * REJECT_MARGIN;
    if r.is_finite() && r > 0.0 {
        r
    } else {
        f32::INFINITY
    }
}

/// Everything `build-library` produces.
#[derive(Clone, Debug)]
pub struct BuiltLibrary {
    /// The library.
    pub library: AssembledLibrary,
    /// The entries with their wake parameters, in library order.
    pub samples: Vec<Sample>,
}

/// Simulates and assembles a library of `5 per_regime` entries, split over the regimes by
/// [`regime_counts`] (equally, except for a field library), with the entries
/// [`Entries::of`] says: what `build-library` writes.
pub fn build(
    model: &SensorModel,
    envelope: Envelope,
    per_regime: usize,
    seed: u64,
    set: FeatureSet,
    progress: bool,
) -> Result<BuiltLibrary, BuildError> {
    let entries = Entries::of(set, envelope);
    build_entries(model, envelope, per_regime, seed, set, progress, entries)
}

/// [`build`] with the entries as drawn, never learned: the library the selection studies of
/// features, weights and rejection recorded their figures with, before the entries were learned.
pub fn build_drawn(
    model: &SensorModel,
    envelope: Envelope,
    per_regime: usize,
    seed: u64,
    set: FeatureSet,
    progress: bool,
) -> Result<BuiltLibrary, BuildError> {
    build_entries(
        model,
        envelope,
        per_regime,
        seed,
        set,
        progress,
        Entries::Drawn,
    )
}

fn build_entries(
    model: &SensorModel,
    envelope: Envelope,
    per_regime: usize,
    seed: u64,
    set: FeatureSet,
    progress: bool,
    entries: Entries,
) -> Result<BuiltLibrary, BuildError> {
    let size = 5 * per_regime;
    let pool_counts = regime_counts(set, entries.pool_size(size));
    let pool = extract_counts(model, envelope, pool_counts, seed, set, progress)?;
    let mut samples = take_counts(&pool, regime_counts(set, size));
    if entries == Entries::Learned {
        let extras = prototypes::simulate_extras(model, size, seed, progress)?;
        let training = extras.for_size(&pool, size);
        let learning = prototypes::field_learning(seed);
        samples = prototypes::learned_entries(&samples, &training, learning, progress);
    }
    let library = assemble(&samples, set, model.config().sensor_x, entries);
    let samples = library
        .sources
        .iter()
        .map(|&i| samples[i].clone())
        .collect();
    Ok(BuiltLibrary { library, samples })
}

/// Column names of the feature set, in feature order.
pub fn feature_names(set: FeatureSet) -> Vec<String> {
    match set {
        FeatureSet::Paper => vec!["mu".into(), "a".into(), "sigma".into()],
        FeatureSet::Enhanced => classifier_core::features::enhanced::NAMES
            .iter()
            .map(|n| n.to_string())
            .collect(),
        FeatureSet::Field => classifier_core::features::field::NAMES
            .iter()
            .map(|n| n.to_string())
            .collect(),
    }
}

/// Writes a CSV with one row per entry: parameters, Gaussian fit, sign statistic, features, label.
pub fn write_csv(path: &Path, samples: &[Sample], set: FeatureSet) -> Result<(), BuildError> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    write!(
        out,
        "id,label,wake,gamma_abs,phase,impulse_p,x0,y0,strength_s,warmup,fit_mu,fit_a,fit_sigma,sign_statistic"
    )?;
    for name in feature_names(set) {
        write!(out, ",{name}")?;
    }
    writeln!(out)?;
    for s in samples {
        let Ok(ex) = &s.extraction else { continue };
        let params = match s.spec {
            WakeSpec::TwoS {
                gamma_abs, phase, ..
            } => format!("2S,{gamma_abs},{phase},,,,"),
            WakeSpec::TwoP {
                impulse_p,
                x0,
                y0,
                strength_s,
                ..
            } => {
                format!("2P,,,{impulse_p},{x0},{y0},{strength_s}")
            }
        };
        write!(
            out,
            "{},{},{},{},{},{},{},{}",
            s.id, s.label, params, s.warmup, ex.fit.mu, ex.fit.a, ex.fit.sigma, ex.sign_statistic
        )?;
        for v in ex.features.as_slice() {
            write!(out, ",{v}")?;
        }
        writeln!(out)?;
    }
    out.flush()?;
    Ok(())
}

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
