//! Accuracy study over `k` and library size (conventions §7).
//!
//! # Protocol
//! One library of the largest requested size (equal count per regime, seed `library_seed`) and
//! `M` test wakes (equal split over the five regimes, seed `test_seed != library_seed`) are
//! simulated **once**; every cell of the `k x size` table then uses the first `size / 5` library
//! entries of each regime and the same test wakes. Reusing realizations keeps the whole table
//! at the cost of one simulation pass, and makes cells comparable: a larger library is a
//! superset of a smaller one, exactly as if the library had been grown.
//!
//! Features are extracted with classifier-core's own feature code and classified with its own
//! kNN and sign rule (see [`crate::library_build`]); nothing here re-implements them.
//!
//! # What this module holds
//! - [`wilson_interval`]: the 95% score interval of a binomial proportion.
//! - [`ConfusionMatrix`]: 5x5 counts, rows = true label, columns = predicted label.
//! - [`AccuracyTable`]: one [`Cell`] per `(k, size)`.
//! - [`Evaluation`]: everything `sim-publisher evaluate` prints, serialisable as one JSON
//!   document, and [`Evaluation::render_text`] for people.

use std::fmt::Write as _;
use std::time::Instant;

use classifier_core::WakeLabel;
use classifier_core::classify::{Classification, ClassifyError, street_label};
use classifier_core::features::FeatureSet;
use classifier_core::library::{Table, TableError};
use serde::Serialize;

use crate::envelope_study::{
    EnvelopeStudy, RejectionStudy, classify_all, envelope_bins, is_correct, rejection_study,
    snr_sweep,
};
use crate::library_build::{
    BuildError, Entries, Sample, assemble, extract_counts, regime_counts, simulate_and_extract,
    take_counts,
};
use crate::nonwake::{self, NonWake};
use crate::prototypes::{self, TrainingExtras};
use sim_physics::dataset::{Envelope, envelope_draws};
use sim_physics::signal::SensorModel;
use sim_physics::wake::WakeSpec;
use sim_physics::wake::regime::{CriticalKind, RegimeClassifier, reduced_hamiltonian};

/// Two-sided 95% normal quantile, `Phi^-1(0.975)`.
pub const Z_95: f64 = 1.959_963_984_540_054;

/// A closed interval `[lo, hi]` of a proportion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Interval {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

/// Wilson score interval for `successes` out of `trials` at normal quantile `z`.
///
/// Chosen over the Wald interval because it stays inside [0, 1] and keeps its coverage near 0%
/// and 100% accuracy, where most of our cells are. With no trials the interval is [0, 1]
/// (nothing is known).
pub fn wilson_interval_z(successes: usize, trials: usize, z: f64) -> Interval {
    if trials == 0 {
        return Interval { lo: 0.0, hi: 1.0 };
    }
    let n = trials as f64;
    let p = successes.min(trials) as f64 / n;
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denom;
    // At 0 or all successes the bound is exactly 0 or 1; rounding must not move it inside.
    let lo = if successes == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if successes >= trials {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    Interval { lo, hi }
}

/// Wilson 95% interval (see [`wilson_interval_z`]).
pub fn wilson_interval(successes: usize, trials: usize) -> Interval {
    wilson_interval_z(successes, trials, Z_95)
}

/// Index of a label in [`WakeLabel::ALL`] (its discriminant).
fn index(label: WakeLabel) -> usize {
    label.to_u8() as usize
}

pub use classifier_core::confusion::ConfusionMatrix;

/// What the study prints about a [`ConfusionMatrix`] (host-only: it allocates).
pub trait ConfusionReport {
    /// The off-diagonal entries, largest first: `(truth, predicted, count)`.
    fn confusions(&self) -> Vec<(WakeLabel, WakeLabel, u64)>;
    /// Text table with row and column headers and per-row recall.
    fn render_text(&self) -> String;
}

impl ConfusionReport for ConfusionMatrix {
    fn confusions(&self) -> Vec<(WakeLabel, WakeLabel, u64)> {
        let mut out: Vec<_> = WakeLabel::ALL
            .into_iter()
            .flat_map(|t| WakeLabel::ALL.into_iter().map(move |p| (t, p)))
            .filter(|(t, p)| t != p)
            .map(|(t, p)| (t, p, self.get(t, p)))
            .filter(|&(_, _, n)| n > 0)
            .collect();
        out.sort_by(|a, b| b.2.cmp(&a.2).then(index(a.0).cmp(&index(b.0))));
        out
    }

    fn render_text(&self) -> String {
        let mut s = String::new();
        let _ = write!(s, "{:>10}", "true\\pred");
        for p in WakeLabel::ALL {
            let _ = write!(s, "{:>7}", p.name());
        }
        let _ = writeln!(s, "{:>9}", "recall");
        for t in WakeLabel::ALL {
            let _ = write!(s, "{:>10}", t.name());
            for p in WakeLabel::ALL {
                let _ = write!(s, "{:>7}", self.get(t, p));
            }
            let _ = writeln!(s, "{:>8.1}%", 100.0 * self.recall(t));
        }
        s
    }
}

fn ratio(num: usize, den: usize) -> f64 {
    if den == 0 {
        0.0
    } else {
        num as f64 / den as f64
    }
}

/// One cell of the accuracy table.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Cell {
    /// Neighbours in the vote.
    pub k: usize,
    /// Library entries (all regimes together).
    pub size: usize,
    /// Correctly labelled test wakes.
    pub correct: usize,
    /// Test wakes.
    pub total: usize,
    /// `correct / total`.
    pub accuracy: f64,
    /// Wilson 95% interval of the accuracy.
    pub ci95: Interval,
}

impl Cell {
    /// A cell from its counts.
    pub fn new(k: usize, size: usize, correct: usize, total: usize) -> Self {
        Cell {
            k,
            size,
            correct,
            total,
            accuracy: ratio(correct, total),
            ci95: wilson_interval(correct, total),
        }
    }
}

/// Accuracy over `k x size`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AccuracyTable {
    /// Row keys.
    pub ks: Vec<usize>,
    /// Column keys.
    pub sizes: Vec<usize>,
    /// Row-major: `cells[i * sizes.len() + j]` is `(ks[i], sizes[j])`.
    pub cells: Vec<Cell>,
}

impl AccuracyTable {
    /// The cell for `(k, size)`, if both are in the table.
    pub fn cell(&self, k: usize, size: usize) -> Option<&Cell> {
        let i = self.ks.iter().position(|&x| x == k)?;
        let j = self.sizes.iter().position(|&x| x == size)?;
        self.cells.get(i * self.sizes.len() + j)
    }

    /// Smallest and largest accuracy over all cells.
    pub fn range(&self) -> (f64, f64) {
        self.cells
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| {
                (lo.min(c.accuracy), hi.max(c.accuracy))
            })
    }

    /// Text table: one row per `k`, one column per size, `acc% [lo, hi]`.
    pub fn render_text(&self) -> String {
        let mut s = String::new();
        let _ = write!(s, "{:>6}", "k\\size");
        for size in &self.sizes {
            let _ = write!(s, "{:>21}", size);
        }
        s.push('\n');
        for (i, k) in self.ks.iter().enumerate() {
            let _ = write!(s, "{:>6}", k);
            for j in 0..self.sizes.len() {
                let c = &self.cells[i * self.sizes.len() + j];
                let text = format!(
                    "{:5.1} [{:4.1},{:5.1}]",
                    100.0 * c.accuracy,
                    100.0 * c.ci95.lo,
                    100.0 * c.ci95.hi
                );
                let _ = write!(s, "{:>21}", text);
            }
            s.push('\n');
        }
        s
    }
}

/// How often the vK/rvK sign rule named the right street, over the 2S test wakes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct SignRuleStats {
    /// 2S test wakes whose sign-rule label matched the truth.
    pub correct: usize,
    /// 2S test wakes.
    pub total: usize,
    /// `correct / total`.
    pub accuracy: f64,
    /// Wilson 95% interval.
    pub ci95: Interval,
}

impl SignRuleStats {
    /// From counts.
    pub fn new(correct: usize, total: usize) -> Self {
        SignRuleStats {
            correct,
            total,
            accuracy: ratio(correct, total),
            ci95: wilson_interval(correct, total),
        }
    }
}

impl Default for Interval {
    fn default() -> Self {
        Interval { lo: 0.0, hi: 1.0 }
    }
}

// ---------------------------------------------------------------------------------------------
// The study itself.

/// Why an evaluation could not run.
#[derive(Debug)]
pub enum EvalError {
    /// The requested table is malformed (sizes not multiples of 5, k out of range, ...).
    Config(String),
    /// Simulating or extracting features failed.
    Build(BuildError),
    /// classifier-core refused a library subset.
    Table(TableError),
    /// classifier-core failed to classify a test wake for a reason other than its features.
    Classify(ClassifyError),
}

impl std::fmt::Display for EvalError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EvalError::Config(m) => write!(f, "{m}"),
            EvalError::Build(_) => f.write_str("building the study's wakes failed"),
            EvalError::Table(_) => f.write_str("classifier-core rejected a library subset"),
            EvalError::Classify(_) => f.write_str("classification failed"),
        }
    }
}

impl std::error::Error for EvalError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            EvalError::Build(e) => Some(e),
            EvalError::Table(e) => Some(e),
            EvalError::Classify(e) => Some(e),
            EvalError::Config(_) => None,
        }
    }
}

impl From<BuildError> for EvalError {
    fn from(e: BuildError) -> Self {
        EvalError::Build(e)
    }
}

/// The test-wake seed used when none is given: a fixed, documented offset from the library
/// seed, so tests never coincide with library wakes.
pub fn default_test_seed(library_seed: u64) -> u64 {
    library_seed.wrapping_add(1_000_000)
}

/// What to evaluate.
#[derive(Clone, Debug, Serialize)]
pub struct EvaluationConfig {
    /// Feature set (paper or enhanced).
    pub set: FeatureSet,
    /// Population of the library wakes.
    pub envelope: Envelope,
    /// Population of the test wakes (usually `envelope`; another one measures a library outside
    /// the population it was built from, e.g. the field library on protocol wakes).
    pub test_envelope: Envelope,
    /// Sensor position x/c of library and tests.
    pub sensor_x: f64,
    /// Fixed SNRs (dB) at which the test wakes are re-noised and classified again (default
    /// setting only); empty for none.
    pub snr_sweep: Vec<f64>,
    /// Non-wake inputs per kind for the rejection study (default setting); 0 for none.
    pub non_wakes_per_kind: usize,
    /// Test wakes (a multiple of 5: equal split over the regimes).
    pub tests: usize,
    /// Values of k (rows).
    pub ks: Vec<usize>,
    /// Library sizes, all regimes together (multiples of 5; columns).
    pub sizes: Vec<usize>,
    /// Library seed.
    pub seed: u64,
    /// Test seed (must differ from `seed`).
    pub test_seed: u64,
    /// The default setting: confusion matrix, sign rule and separatrix study are reported here.
    pub default_k: usize,
    /// Library size of the default setting.
    pub default_size: usize,
}

impl EvaluationConfig {
    /// Checks the table shape; errors say what to change.
    pub fn validate(&self) -> Result<(), EvalError> {
        let bad = |m: String| Err(EvalError::Config(m));
        if self.tests == 0 || !self.tests.is_multiple_of(5) {
            return bad(format!(
                "--tests {} must be a positive multiple of 5 (equal split over five regimes)",
                self.tests
            ));
        }
        if self.ks.is_empty() || self.sizes.is_empty() {
            return bad("--k and --sizes need at least one value each".into());
        }
        if let Some(&k) = self
            .ks
            .iter()
            .find(|&&k| k == 0 || k > classifier_core::config::K_MAX)
        {
            return bad(format!(
                "k = {k} is outside 1..={}",
                classifier_core::config::K_MAX
            ));
        }
        if let Some(&s) = self.sizes.iter().find(|&&s| s == 0 || !s.is_multiple_of(5)) {
            return bad(format!(
                "library size {s} must be a positive multiple of 5 (equal split over five regimes)"
            ));
        }
        if self.seed == self.test_seed {
            return bad("the test seed must differ from the library seed".into());
        }
        if !self.ks.contains(&self.default_k) || !self.sizes.contains(&self.default_size) {
            return bad(format!(
                "the default setting k = {}, size = {} must be one of the table's cells",
                self.default_k, self.default_size
            ));
        }
        Ok(())
    }

    /// Largest library size.
    pub fn max_size(&self) -> usize {
        self.sizes.iter().copied().max().unwrap_or(0)
    }
}

/// Library and test wakes, simulated and feature-extracted once for a whole table.
#[derive(Clone, Debug)]
pub struct Simulated {
    /// The first usable wakes of each label for the largest library ([`regime_counts`] of
    /// [`Entries::pool_size`]: for learned entries their training pool), ordered by label then
    /// rank; every column takes its [`regime_counts`] from the front of each label.
    pub library: Vec<Sample>,
    /// The other training wakes of learned libraries (`None` for drawn ones).
    pub extras: Option<TrainingExtras>,
    /// The test wakes in draw order; a failed extraction stays in (it counts as wrong).
    pub tests: Vec<Sample>,
    /// The test wakes again at each fixed SNR of the configuration.
    pub snr_sweep: Vec<(f64, Vec<Sample>)>,
    /// Inputs that are no wake, for the rejection study.
    pub non_wakes: Vec<NonWake>,
    /// Wall time of simulation and feature extraction, seconds.
    pub seconds: f64,
}

/// The seed of the non-wake inputs: derived from the test seed, so they change with it.
pub fn non_wake_seed(test_seed: u64) -> u64 {
    test_seed.wrapping_add(7_000_000)
}

/// Simulates what `config` needs.
pub fn simulate(
    model: &SensorModel,
    config: &EvaluationConfig,
    progress: bool,
) -> Result<Simulated, EvalError> {
    config.validate()?;
    let start = Instant::now();
    let entries = Entries::of(config.set, config.envelope);
    let library = extract_counts(
        model,
        config.envelope,
        regime_counts(config.set, entries.pool_size(config.max_size())),
        config.seed,
        config.set,
        progress,
    )?;
    let extras = if entries == Entries::Learned {
        Some(prototypes::simulate_extras(
            model,
            config.max_size(),
            config.seed,
            progress,
        )?)
    } else {
        None
    };
    let test_draws = envelope_draws(config.test_envelope, config.tests / 5, config.test_seed);
    let tests = simulate_and_extract(model, &test_draws, 0, config.set, progress)?;
    let mut snr_sweep = Vec::with_capacity(config.snr_sweep.len());
    for &snr in &config.snr_sweep {
        let draws: Vec<_> = test_draws.iter().map(|d| d.with_snr(snr)).collect();
        snr_sweep.push((
            snr,
            simulate_and_extract(model, &draws, 0, config.set, progress)?,
        ));
    }
    let non_wakes = if config.non_wakes_per_kind > 0 {
        nonwake::non_wakes(
            model,
            config.non_wakes_per_kind,
            non_wake_seed(config.test_seed),
            config.set,
        )
    } else {
        Vec::new()
    };
    Ok(Simulated {
        library,
        extras,
        tests,
        snr_sweep,
        non_wakes,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// One test wake at the default setting.
#[derive(Clone, Debug, Serialize)]
pub struct TestOutcome {
    /// Draw id in the test set.
    pub id: u32,
    /// True label.
    pub truth: WakeLabel,
    /// Predicted label; `None` when the features could not be extracted.
    pub predicted: Option<WakeLabel>,
    /// Wake parameters.
    pub spec: WakeSpec,
    /// 2P: reduced Hamiltonian H(X0, Y0) (S = L = 1).
    pub h: Option<f64>,
    /// 2P: distance |H - H_saddle| to the nearest separatrix level.
    pub separatrix_distance: Option<f64>,
    /// Closest-vortex distance h / L (`None`: the protocol's).
    pub h_over_l: Option<f64>,
    /// SNR of the window, dB (`None`: clean).
    pub snr_db: Option<f64>,
}

/// Accuracy of 2P test wakes grouped by distance of H from the nearest separatrix level.
#[derive(Clone, Debug, Serialize)]
pub struct SeparatrixBin {
    /// Lower edge of |H - H_sep| (inclusive).
    pub from: f64,
    /// Upper edge (exclusive); infinity for the last bin.
    pub to: f64,
    /// Correct test wakes in the bin.
    pub correct: usize,
    /// Test wakes in the bin.
    pub total: usize,
    /// Wilson 95% interval.
    pub ci95: Interval,
}

/// Wall times, seconds.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Timings {
    /// Simulation and feature extraction of library and tests.
    pub simulate: f64,
    /// Classification of all cells.
    pub classify: f64,
}

/// Everything `sim-publisher evaluate` reports.
#[derive(Clone, Debug, Serialize)]
pub struct Evaluation {
    /// What was evaluated.
    pub config: EvaluationConfig,
    /// Accuracy over k x size.
    pub table: AccuracyTable,
    /// Confusion matrix at the default setting.
    pub confusion: ConfusionMatrix,
    /// Test wakes whose features could not be extracted, per true label (counted as wrong).
    pub unclassified: [usize; 5],
    /// Test wakes answered `unknown` (nearest entry beyond the rejection distance), per true
    /// label (counted as wrong; not in the confusion matrix).
    pub rejected: [usize; 5],
    /// Accuracy of the four-class vote alone (vK and rvK pooled as 2S) at the default setting.
    pub vote_accuracy: SignRuleStats,
    /// The vK/rvK sign rule on all 2S test wakes, independent of the vote.
    pub sign_rule: SignRuleStats,
    /// 2P accuracy by distance from the separatrix level, at the default setting.
    pub separatrix: Vec<SeparatrixBin>,
    /// The misclassified test wakes at the default setting.
    pub misclassified: Vec<TestOutcome>,
    /// Field envelope: accuracy against distance, strength and SNR, and the SNR sweep.
    pub envelope: Option<EnvelopeStudy>,
    /// Rejection of non-wake inputs and of test wakes, with the ROC (when non-wakes were drawn).
    pub rejection: Option<RejectionStudy>,
    /// Wall times.
    pub timings: Timings,
}

/// Distance of a 2P wake's H from the nearest saddle level of its phase portrait.
pub fn separatrix_distance(spec: &WakeSpec) -> Option<(f64, f64)> {
    let WakeSpec::TwoP {
        gamma,
        impulse_p,
        x0,
        y0,
        ..
    } = *spec
    else {
        return None;
    };
    let h = reduced_hamiltonian(x0, y0, gamma, impulse_p);
    let classifier = RegimeClassifier::new(gamma, impulse_p).ok()?;
    let d = classifier
        .critical_points()
        .iter()
        .filter(|c| matches!(c.kind, CriticalKind::Saddle))
        .map(|c| (h - c.h).abs())
        .fold(f64::INFINITY, f64::min);
    Some((h, d))
}

/// Bin edges of [`Evaluation::separatrix`].
pub const SEPARATRIX_EDGES: [f64; 6] = [0.0, 1e-3, 3e-3, 1e-2, 3e-2, 1e-1];

/// The library of every table column, encoded and decoded as the file a user gets (so a
/// quantized library is evaluated with its stored rows).
fn column_libraries(sim: &Simulated, config: &EvaluationConfig) -> Result<Vec<Vec<u8>>, EvalError> {
    config
        .sizes
        .iter()
        .map(|&size| {
            let subset = take_counts(&sim.library, regime_counts(config.set, size));
            if subset.len() != size {
                return Err(EvalError::Config(format!(
                    "only {} library wakes available for size {size}",
                    subset.len()
                )));
            }
            let (entries, kind) = match &sim.extras {
                Some(extras) => {
                    let training = extras.for_size(&sim.library, size);
                    let learning = prototypes::field_learning(config.seed);
                    let learned = prototypes::learned_entries(&subset, &training, learning, false);
                    (learned, Entries::Learned)
                }
                None => (subset, Entries::Drawn),
            };
            Ok(assemble(&entries, config.set, config.sensor_x, kind).encode()?)
        })
        .collect()
}

fn decode(bytes: &[u8]) -> Result<Table<'_>, EvalError> {
    Table::decode(bytes).map_err(|e| EvalError::Config(format!("library does not decode: {e}")))
}

/// Correct answers per cell (row-major `k x size`) and the default setting's outcomes.
struct Grid<'s> {
    correct: Vec<usize>,
    outcomes: Vec<(&'s Sample, Option<Classification>)>,
}

fn classify_grid<'s>(
    libraries: &[Vec<u8>],
    sim: &'s Simulated,
    config: &EvaluationConfig,
) -> Result<Grid<'s>, EvalError> {
    let ns = config.sizes.len();
    let mut grid = Grid {
        correct: vec![0usize; config.ks.len() * ns],
        outcomes: Vec::new(),
    };
    for (j, (bytes, &size)) in libraries.iter().zip(&config.sizes).enumerate() {
        let table = decode(bytes)?;
        for (i, &k) in config.ks.iter().enumerate() {
            let out = classify_all(&table, &sim.tests, k)?;
            grid.correct[i * ns + j] = out
                .iter()
                .filter(|(t, c)| is_correct(t, c.as_ref()))
                .count();
            if size == config.default_size && k == config.default_k {
                grid.outcomes = out;
            }
        }
    }
    Ok(grid)
}

fn accuracy_table(config: &EvaluationConfig, correct: &[usize], total: usize) -> AccuracyTable {
    let ns = config.sizes.len();
    let cells = correct
        .iter()
        .enumerate()
        .map(|(idx, &c)| Cell::new(config.ks[idx / ns], config.sizes[idx % ns], c, total))
        .collect();
    AccuracyTable {
        ks: config.ks.clone(),
        sizes: config.sizes.clone(),
        cells,
    }
}

/// Confusion of the answered wakes, and the unfitted and rejected ones per true label.
fn default_confusion(
    outcomes: &[(&Sample, Option<Classification>)],
) -> (ConfusionMatrix, [usize; 5], [usize; 5], usize) {
    let mut confusion = ConfusionMatrix::new();
    let (mut unclassified, mut rejected, mut vote_correct) = ([0usize; 5], [0usize; 5], 0);
    for (test, c) in outcomes {
        let row = test.label.to_u8() as usize;
        match c {
            None => unclassified[row] += 1,
            Some(c) if c.rejected => rejected[row] += 1,
            Some(c) => {
                confusion.record(test.label, c.label);
                if c.class == test.label.vote_class() {
                    vote_correct += 1;
                }
            }
        }
    }
    (confusion, unclassified, rejected, vote_correct)
}

/// The 2S rule of the default library on every 2S test wake, independent of the vote.
fn street_rule_stats(table: &Table<'_>, tests: &[Sample]) -> SignRuleStats {
    let two_s: Vec<&Sample> = tests
        .iter()
        .filter(|t| matches!(t.label, WakeLabel::Vk | WakeLabel::Rvk))
        .collect();
    let rule = table.header().street_rule;
    let correct = two_s
        .iter()
        .filter(|t| {
            t.extraction
                .as_ref()
                .is_ok_and(|ex| street_label(rule, ex) == Some(t.label))
        })
        .count();
    SignRuleStats::new(correct, two_s.len())
}

/// 2P accuracy by separatrix distance, and the misclassified wakes.
fn separatrix_study(
    outcomes: &[(&Sample, Option<Classification>)],
) -> (Vec<SeparatrixBin>, Vec<TestOutcome>) {
    let mut bins: Vec<SeparatrixBin> = SEPARATRIX_EDGES
        .iter()
        .enumerate()
        .map(|(b, &from)| SeparatrixBin {
            from,
            to: SEPARATRIX_EDGES
                .get(b + 1)
                .copied()
                .unwrap_or(f64::INFINITY),
            correct: 0,
            total: 0,
            ci95: Interval::default(),
        })
        .collect();
    let mut misclassified = Vec::new();
    for (test, c) in outcomes {
        let right = is_correct(test, c.as_ref());
        let sep = separatrix_distance(&test.spec);
        if let Some((_, d)) = sep
            && let Some(bin) = bins.iter_mut().rev().find(|b| d >= b.from)
        {
            bin.total += 1;
            bin.correct += usize::from(right);
        }
        if !right {
            misclassified.push(TestOutcome {
                id: test.id,
                truth: test.label,
                predicted: c.as_ref().and_then(Classification::answer),
                spec: test.spec,
                h: sep.map(|s| s.0),
                separatrix_distance: sep.map(|s| s.1),
                h_over_l: test.h_over_l,
                snr_db: test.noise.map(|n| n.snr_db),
            });
        }
    }
    for b in &mut bins {
        b.ci95 = wilson_interval(b.correct, b.total);
    }
    (bins, misclassified)
}

/// Classifies every test wake in every cell, then the default setting's studies.
pub fn evaluate_simulated(
    sim: &Simulated,
    config: &EvaluationConfig,
) -> Result<Evaluation, EvalError> {
    config.validate()?;
    let start = Instant::now();
    let libraries = column_libraries(sim, config)?;
    let grid = classify_grid(&libraries, sim, config)?;
    let default_index = config
        .sizes
        .iter()
        .position(|&s| s == config.default_size)
        .unwrap_or(0);
    let default_table = decode(&libraries[default_index])?;
    let total = sim.tests.len();
    let (confusion, unclassified, rejected, vote_correct) = default_confusion(&grid.outcomes);
    let (separatrix, misclassified) = separatrix_study(&grid.outcomes);
    let envelope = match config.test_envelope {
        Envelope::Field => Some(envelope_bins(
            &grid.outcomes,
            snr_sweep(&default_table, &sim.snr_sweep, config.default_k)?,
        )),
        Envelope::Paper => None,
    };
    let rejection = if sim.non_wakes.is_empty() {
        None
    } else {
        Some(rejection_study(
            &default_table,
            &grid.outcomes,
            &sim.non_wakes,
            config.default_k,
        )?)
    };
    Ok(Evaluation {
        config: config.clone(),
        table: accuracy_table(config, &grid.correct, total),
        confusion,
        unclassified,
        rejected,
        vote_accuracy: SignRuleStats::new(vote_correct, total),
        sign_rule: street_rule_stats(&default_table, &sim.tests),
        separatrix,
        misclassified,
        envelope,
        rejection,
        timings: Timings {
            simulate: sim.seconds,
            classify: start.elapsed().as_secs_f64(),
        },
    })
}

/// Simulates and evaluates.
pub fn run(
    model: &SensorModel,
    config: &EvaluationConfig,
    progress: bool,
) -> Result<Evaluation, EvalError> {
    let sim = simulate(model, config, progress)?;
    evaluate_simulated(&sim, config)
}

/// The paper's reported range (figure 12): 68% to 98% over 50 test signals.
pub const PAPER_RANGE: (f64, f64) = (0.68, 0.98);

impl Evaluation {
    /// The default cell.
    pub fn default_cell(&self) -> Option<&Cell> {
        self.table
            .cell(self.config.default_k, self.config.default_size)
    }

    /// Human-readable report: table, confusion matrix, sign rule, separatrix study, timings.
    pub fn render_text(&self) -> String {
        let mut s = String::new();
        self.render_accuracy(&mut s);
        self.render_confusion(&mut s);
        self.render_rules(&mut s);
        self.render_separatrix(&mut s);
        let rejected: usize = self.rejected.iter().sum();
        if rejected > 0 {
            let _ = writeln!(s, "test wakes answered unknown (counted wrong): {rejected}");
        }
        if let Some(e) = &self.envelope {
            render_envelope(&mut s, e);
        }
        if let Some(r) = &self.rejection {
            render_rejection(&mut s, r);
        }
        let _ = writeln!(
            s,
            "time: simulate + features {:.1} s, classify {:.2} s",
            self.timings.simulate, self.timings.classify
        );
        s
    }

    /// Set-up line, the accuracy table, its range and the default cell.
    fn render_accuracy(&self, s: &mut String) {
        let c = &self.config;
        let split = match c.set {
            FeatureSet::Field => {
                let shares = crate::library_build::FIELD_SHARES.map(|n| n.to_string());
                format!("entries split {}", shares.join(":"))
            }
            FeatureSet::Paper | FeatureSet::Enhanced => "equal split".to_string(),
        };
        let _ = writeln!(
            s,
            "{} mode: {} {}-envelope test wakes (seed {}, equal split), libraries of {}-envelope \
             wakes from seed {}, {split} over vK rvK E1 O1 O2",
            c.set.name(),
            c.tests,
            c.test_envelope.name(),
            c.test_seed,
            c.envelope.name(),
            c.seed
        );
        let _ = writeln!(
            s,
            "\naccuracy % [Wilson 95% interval], rows k, columns library size:"
        );
        s.push_str(&self.table.render_text());
        let (lo, hi) = self.table.range();
        let _ = writeln!(
            s,
            "range {:.1}%..{:.1}% (paper, 50 tests: {:.0}%..{:.0}%)",
            100.0 * lo,
            100.0 * hi,
            100.0 * PAPER_RANGE.0,
            100.0 * PAPER_RANGE.1
        );
        if let Some(cell) = self.default_cell() {
            let _ = writeln!(
                s,
                "\ndefault setting k = {}, size = {}: {:.1}% [{:.1}, {:.1}]",
                cell.k,
                cell.size,
                100.0 * cell.accuracy,
                100.0 * cell.ci95.lo,
                100.0 * cell.ci95.hi
            );
        }
    }

    /// The confusion matrix, unclassified wakes and the largest confusions.
    fn render_confusion(&self, s: &mut String) {
        let _ = writeln!(s, "confusion matrix (rows true, columns predicted):");
        s.push_str(&self.confusion.render_text());
        let unclassified: usize = self.unclassified.iter().sum();
        if unclassified > 0 {
            let _ = writeln!(
                s,
                "unclassified (no simulation or spectrum fit; counted wrong): {unclassified}"
            );
        }
        let top: Vec<String> = self
            .confusion
            .confusions()
            .iter()
            .take(4)
            .map(|(t, p, n)| format!("{t}->{p} x{n}"))
            .collect();
        if !top.is_empty() {
            let _ = writeln!(s, "largest confusions: {}", top.join(", "));
        }
    }

    /// The four-class vote and the library's 2S rule.
    fn render_rules(&self, s: &mut String) {
        let v = &self.vote_accuracy;
        let _ = writeln!(
            s,
            "four-class vote (2S pooled): {:.1}% [{:.1}, {:.1}]",
            100.0 * v.accuracy,
            100.0 * v.ci95.lo,
            100.0 * v.ci95.hi
        );
        let r = &self.sign_rule;
        let _ = writeln!(
            s,
            "2S rule of the library (skewness sign, or passing frequency for field) on 2S tests: {}/{} = {:.1}% [{:.1}, {:.1}]",
            r.correct,
            r.total,
            100.0 * r.accuracy,
            100.0 * r.ci95.lo,
            100.0 * r.ci95.hi
        );
    }

    /// 2P accuracy by distance of H from the separatrix level.
    fn render_separatrix(&self, s: &mut String) {
        let _ = writeln!(s, "2P accuracy by |H - H_separatrix|:");
        for b in &self.separatrix {
            if b.total == 0 {
                continue;
            }
            let _ = writeln!(
                s,
                "  [{:7.0e}, {:7.0e}): {:4}/{:4} = {:5.1}% [{:.1}, {:.1}]",
                b.from,
                b.to,
                b.correct,
                b.total,
                100.0 * b.correct as f64 / b.total as f64,
                100.0 * b.ci95.lo,
                100.0 * b.ci95.hi
            );
        }
    }
}

fn pct(i: &Interval) -> String {
    format!("[{:.1}, {:.1}]", 100.0 * i.lo, 100.0 * i.hi)
}

fn render_bins(s: &mut String, title: &str, bins: &[crate::envelope_study::ParamBin]) {
    let _ = writeln!(s, "{title}:");
    for b in bins.iter().filter(|b| b.total > 0) {
        let _ = writeln!(
            s,
            "  [{:5.2}, {:5.2}): {:4}/{:4} = {:5.1}% {}",
            b.from,
            b.to,
            b.correct,
            b.total,
            100.0 * b.accuracy,
            pct(&b.ci95)
        );
    }
}

fn render_envelope(s: &mut String, e: &EnvelopeStudy) {
    render_bins(s, "accuracy by closest-vortex distance h / L", &e.by_h);
    render_bins(s, "2S accuracy by |Gamma|", &e.by_gamma);
    render_bins(s, "2P accuracy by S", &e.by_strength);
    render_bins(s, "accuracy by SNR (dB)", &e.by_snr);
    if !e.snr_sweep.is_empty() {
        let _ = writeln!(s, "accuracy at fixed SNR (every test wake re-noised):");
    }
    for p in &e.snr_sweep {
        let _ = writeln!(
            s,
            "  {:5.1} dB: {:4}/{:4} = {:5.1}% {} ({} unknown)",
            p.snr_db,
            p.correct,
            p.total,
            100.0 * p.accuracy,
            pct(&p.ci95),
            p.rejected
        );
    }
}

fn render_rejection(s: &mut String, r: &RejectionStudy) {
    // Indexed by `VoteClass as usize`.
    let gates: Vec<String> = ["2S", "E1", "O1", "O2"]
        .iter()
        .zip(r.min_envelope_variation)
        .filter(|(_, m)| *m > 0.0)
        .map(|(c, m)| format!("{c} {m:.4}"))
        .collect();
    let gate = if gates.is_empty() {
        String::new()
    } else {
        format!(
            ", or envelope variation below {} for the class voted",
            gates.join(", ")
        )
    };
    let _ = writeln!(
        s,
        "unknown (nearest distance > {:.3}{gate}): test wakes {}/{} = {:.1}%; non-wake inputs {}/{} = {:.1}%",
        r.reject_distance,
        r.wakes_rejected,
        r.wakes,
        100.0 * ratio(r.wakes_rejected, r.wakes),
        r.non_wakes_rejected,
        r.non_wakes,
        100.0 * ratio(r.non_wakes_rejected, r.non_wakes)
    );
    for k in &r.kinds {
        let _ = writeln!(
            s,
            "  {:<12} {:4}/{:4} = {:5.1}% {}",
            k.kind.name(),
            k.rejected,
            k.total,
            100.0 * ratio(k.rejected, k.total),
            pct(&k.ci95)
        );
    }
}
