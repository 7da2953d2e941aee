//! The study itself: every test wake classified in every cell, then the default setting's
//! studies. Features are extracted with classifier-core's own feature code and classified with
//! its own kNN and sign rule; nothing here re-implements them.

use std::time::Instant;

use classifier_core::classify::Classification;
use classifier_core::library::Table;
use sim_physics::dataset::Envelope;
use sim_physics::signal::SensorModel;

use super::config::EvaluationConfig;
use super::confusion::{default_confusion, street_rule_stats};
use super::envelope::{envelope_bins, snr_sweep};
use super::error::EvalError;
use super::model::{Evaluation, Timings};
use super::outcomes::{classify_all, is_correct};
use super::rejection::rejection_study;
use super::separatrix::separatrix_study;
use super::simulate::{Simulated, simulate};
use super::table::{AccuracyTable, Cell, SignRuleStats};
use crate::library::assembly::assemble;
use crate::library::entries::Entries;
use crate::library::prototypes;
use crate::progress::Progress;
use crate::samples::counts::{regime_counts, take_counts};
use crate::samples::sample::Sample;

/// The library of every table column, encoded and decoded as the file a user gets (so a
/// quantized library is evaluated with its stored rows).
fn column_libraries(
    sim: &Simulated,
    config: &EvaluationConfig,
    progress: &Progress,
) -> Result<Vec<Vec<u8>>, EvalError> {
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
                    let learned =
                        prototypes::learned_entries(&subset, &training, learning, progress);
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
    progress: &Progress,
) -> Result<Grid<'s>, EvalError> {
    let ns = config.sizes.len();
    let pb = progress.bar(config.ks.len() * ns, "classifying cells");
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
            pb.inc(1);
        }
    }
    pb.finish_and_clear();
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

/// Classifies every test wake in every cell, then the default setting's studies.
/// With [`Progress::Bars`], the learning of learned columns and the classification show bars.
pub fn evaluate_simulated(
    sim: &Simulated,
    config: &EvaluationConfig,
    progress: &Progress,
) -> Result<Evaluation, EvalError> {
    config.validate()?;
    let start = Instant::now();
    let libraries = column_libraries(sim, config, progress)?;
    let grid = classify_grid(&libraries, sim, config, progress)?;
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
    progress: &Progress,
) -> Result<Evaluation, EvalError> {
    let sim = simulate(model, config, progress)?;
    evaluate_simulated(&sim, config, progress)
}
