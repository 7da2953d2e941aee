//! Accuracy floors of the libraries the binaries actually embed (`classifier_core::default_library`),
//! on test wakes of seeds used nowhere else (`sim_study::seeds::GATES`: not the libraries' seed,
//! not the study's test seed, not a validation seed the features and thresholds were chosen on,
//! not the study gate's seed). A shipped library that is rebuilt worse, or a classifier change
//! that hurts the embedded tables, fails here even if a freshly built study library still passes.
//!
//! Floors sit about three binomial standard deviations below the accuracy measured on 1000 test
//! wakes (docs/results.md), so a correct build does not fail by chance at 200 test wakes.

use classifier_core::classify::classify;
use classifier_core::default_library;
use classifier_core::features::FeatureSet;
use classifier_core::library::Table;
use std::sync::{Arc, Mutex};

use sim_physics::dataset::{Draw, Envelope, envelope_draws, protocol_draws};
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::nonwake::{NonWakeKind, non_wakes};
use sim_study::progress::Progress;
use sim_study::samples::simulate::{SimulatedWindow, extract_windows, simulate_windows};
use sim_study::seeds::GATES;

const FLOOR_SEED: u64 = GATES.protocol;
const TESTS_PER_REGIME: usize = 40;

/// Field-envelope gate seed.
const FIELD_FLOOR_SEED: u64 = GATES.field;
/// Non-wake inputs of the rejection gate.
const NON_WAKE_FLOOR_SEED: u64 = GATES.non_wakes;

/// The draws and windows of the test wakes of `envelope` and `seed`, simulated once per test
/// binary: the paper, enhanced and field gates read the same protocol wakes, each with its own
/// features.
fn test_windows(envelope: Envelope, seed: u64) -> Arc<(Vec<Draw>, Vec<SimulatedWindow>)> {
    type Cache = Vec<((&'static str, u64), Arc<(Vec<Draw>, Vec<SimulatedWindow>)>)>;
    static CACHE: Mutex<Cache> = Mutex::new(Vec::new());
    let key = (envelope.name(), seed);
    let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, w)) = cache.iter().find(|(k, _)| *k == key) {
        return Arc::clone(w);
    }
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    let draws = match envelope {
        Envelope::Paper => protocol_draws(TESTS_PER_REGIME, seed),
        Envelope::Field => envelope_draws(envelope, TESTS_PER_REGIME, seed),
    };
    let windows = simulate_windows(&model, &draws, &Progress::HIDDEN).expect("simulate");
    let entry = Arc::new((draws, windows));
    cache.push((key, Arc::clone(&entry)));
    entry
}

fn accuracy(table: &Table<'_>, set: FeatureSet) -> (usize, usize) {
    accuracy_in(table, set, Envelope::Paper, FLOOR_SEED).0
}

/// `(correct, total)` answers and the number answered `unknown`, on `envelope` wakes of `seed`.
fn accuracy_in(
    table: &Table<'_>,
    set: FeatureSet,
    envelope: Envelope,
    seed: u64,
) -> ((usize, usize), usize) {
    let (draws, windows) = &*test_windows(envelope, seed);
    let samples = extract_windows(draws, windows, 0, set);
    let answers: Vec<_> = samples
        .iter()
        .map(|s| {
            s.extraction
                .as_ref()
                .ok()
                .and_then(|e| classify(table, e, 0).ok())
        })
        .collect();
    let correct = samples
        .iter()
        .zip(&answers)
        .filter(|(s, c)| c.and_then(|c| c.answer()) == Some(s.label))
        .count();
    let rejected = answers
        .iter()
        .filter(|c| c.is_some_and(|c| c.rejected))
        .count();
    ((correct, samples.len()), rejected)
}

#[test]
fn shipped_field_library_keeps_its_accuracy_in_the_field_and_the_protocol() {
    let table = default_library::field().expect("embedded field library");
    let ((correct, total), rejected) =
        accuracy_in(&table, FeatureSet::Field, Envelope::Field, FIELD_FLOOR_SEED);
    eprintln!("field envelope: {correct}/{total} correct, {rejected} unknown");
    assert_eq!(total, 5 * TESTS_PER_REGIME);
    // Measured 96.6% on 1000 field test wakes (unknown answers counted wrong), 187/200 here.
    assert!(
        correct * 100 >= 92 * total,
        "field: {correct}/{total} correct"
    );
    // Measured 0.5% of 1000 field test wakes answered unknown, 3/200 here.
    assert!(
        rejected * 100 <= 3 * total,
        "field: {rejected}/{total} unknown"
    );
    let ((correct, total), _) = accuracy_in(&table, FeatureSet::Field, Envelope::Paper, FLOOR_SEED);
    eprintln!("protocol: {correct}/{total} correct");
    // Measured 97.6% on 1000 protocol test wakes (`evaluate --envelope field --test-envelope
    // paper`), 198/200 here.
    assert!(
        correct * 100 >= 94 * total,
        "protocol: {correct}/{total} correct"
    );
}

#[test]
fn shipped_field_library_answers_unknown_for_what_is_no_wake() {
    let table = default_library::field().expect("embedded field library");
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    let inputs = non_wakes(&model, 10, NON_WAKE_FLOOR_SEED, FeatureSet::Field);
    let not_wakes: Vec<_> = inputs
        .iter()
        .filter(|n| n.kind != NonWakeKind::Other2P)
        .collect();
    let rejected = not_wakes
        .iter()
        .filter(|n| match &n.extraction {
            Err(_) => true,
            Ok(e) => classify(&table, e, 0).is_ok_and(|c| c.rejected),
        })
        .count();
    eprintln!("non-wakes: {rejected}/{} unknown", not_wakes.len());
    // Measured 96.0% on 400 non-wake inputs (test seed) and 77/80 here; the floor leaves about
    // two binomial standard deviations of 80 inputs (2.4 points each) below 95%. Every
    // noise-only, drift and random-walk window and every x1000 wake must be among them.
    assert!(
        rejected * 100 >= 90 * not_wakes.len(),
        "{rejected}/{} unknown",
        not_wakes.len()
    );
    for kind in [
        NonWakeKind::Drift,
        NonWakeKind::RandomWalk,
        NonWakeKind::Scaled,
    ] {
        let of: Vec<_> = not_wakes.iter().filter(|n| n.kind == kind).collect();
        let answered = of
            .iter()
            .filter(|n| {
                n.extraction
                    .as_ref()
                    .is_ok_and(|e| classify(&table, e, 0).is_ok_and(|c| !c.rejected))
            })
            .count();
        assert!(
            answered <= 1,
            "{}: {answered}/{} got a wake label",
            kind.name(),
            of.len()
        );
    }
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
