//! Accuracy floors of the libraries the binaries actually embed (`classifier_core::default_library`),
//! on protocol test wakes of a seed used nowhere else: not the libraries' seed (2017), not the
//! study's test seed (2017 + 1 000 000), not the feature-selection validation seed (555), not the
//! study gate's seed (4242). A shipped library that is rebuilt worse, or a classifier change that
//! hurts the embedded tables, fails here even if a freshly built study library still passes.
//!
//! Floors sit about three binomial standard deviations below the accuracy measured on 1000 test
//! wakes (docs/results.md), so a correct build does not fail by chance at 200 test wakes.

use classifier_core::classify::classify;
use classifier_core::default_library;
use classifier_core::features::FeatureSet;
use classifier_core::library::Table;
use sim_physics::dataset::protocol_draws;
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::library_build::simulate_and_extract;

const FLOOR_SEED: u64 = 9_001;
const TESTS_PER_REGIME: usize = 40;

fn accuracy(table: &Table<'_>, set: FeatureSet) -> (usize, usize) {
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    let draws = protocol_draws(TESTS_PER_REGIME, FLOOR_SEED);
    let samples = simulate_and_extract(&model, &draws, 0, set, false).expect("simulate");
    let correct = samples
        .iter()
        .filter(|s| {
            s.extraction
                .as_ref()
                .ok()
                .and_then(|e| classify(table, e, 0).ok())
                .is_some_and(|c| c.label == s.label)
        })
        .count();
    (correct, samples.len())
}

#[test]
fn shipped_enhanced_library_keeps_its_accuracy() {
    let table = default_library::enhanced().expect("embedded enhanced library");
    let (correct, total) = accuracy(&table, FeatureSet::Enhanced);
    eprintln!(
        "{set}: {correct}/{total} correct",
        set = table.feature_set()
    );
    assert_eq!(total, 5 * TESTS_PER_REGIME);
    // Measured 98.0% on 1000 test wakes.
    assert!(
        correct * 100 >= 94 * total,
        "enhanced: {correct}/{total} correct"
    );
}

#[test]
fn shipped_paper_library_keeps_the_paper_mode_floor() {
    let table = default_library::paper().expect("embedded paper library");
    let (correct, total) = accuracy(&table, FeatureSet::Paper);
    eprintln!(
        "{set}: {correct}/{total} correct",
        set = table.feature_set()
    );
    assert_eq!(total, 5 * TESTS_PER_REGIME);
    // Measured 85.6% on 1000 test wakes (k = 5, 130 entries).
    assert!(
        correct * 100 >= 78 * total,
        "paper: {correct}/{total} correct"
    );
}
