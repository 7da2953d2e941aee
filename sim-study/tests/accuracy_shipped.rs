//! Accuracy floors of the libraries the binaries actually embed (`classifier_core::default_library`),
//! on test wakes of seeds used nowhere else (`sim_study::seeds::GATES`: not the libraries' seed,
//! not the study's test seed, not a validation seed the features and thresholds were chosen on,
//! not the study gate's seed). A shipped library that is rebuilt worse, or a classifier change
//! that hurts the embedded tables, fails here even if a freshly built study library still passes.
//!
//! # The floors
//! The test wakes are a fixed sample, so a gate fails "by chance" when a change that keeps a
//! library as accurate as recorded happens to move answers on this sample. Each floor is set
//! against the Wilson 95% interval of the accuracy recorded on the study's 1000 test wakes
//! (docs/results.md, Field mode "Accuracy", "Answering `unknown`", Enhanced mode, Paper
//! mode): a library at the *lower* end of that interval passes with probability 95% or more
//! on these 200 wakes (80 non-wake inputs), so the floors tolerate the uncertainty of the
//! recorded figure itself, not only of this sample. What they catch: a library five points
//! worse than recorded fails the field, protocol and enhanced floors with probability between
//! one half and three quarters, every larger drop more often; the paper floor only guards
//! against a broken paper mode. The protocol wakes are simulated once for all three libraries.

use classifier_core::classify::classify;
use classifier_core::default_library;
use classifier_core::features::periodicity::is_periodic_non_street;
use classifier_core::features::{FeatureSet, extract};
use classifier_core::library::Table;
use std::sync::{Arc, Mutex};

use sim_physics::dataset::{Draw, Envelope, envelope_draws, protocol_draws};
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::nonwake::{NonWakeKind, non_wakes, samples_of};
use sim_study::progress::Progress;
use sim_study::samples::sample::to_window;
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
    // Lower Wilson bound of the recorded accuracy 95.3%: fails 184/200 with probability 1.4%.
    assert!(
        correct * 100 >= 92 * total,
        "field: {correct}/{total} correct"
    );
    // Upper Wilson bound of the recorded unknown rate 1.2%: more than 6 of 200 with
    // probability 1%.
    assert!(
        rejected * 100 <= 3 * total,
        "field: {rejected}/{total} unknown"
    );
    let ((correct, total), _) = accuracy_in(&table, FeatureSet::Field, Envelope::Paper, FLOOR_SEED);
    eprintln!("protocol: {correct}/{total} correct");
    // `evaluate --envelope field --test-envelope paper`; lower Wilson bound 96.5%: fails
    // 188/200 with probability 2.7%.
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
    // Recorded on 400 non-wake inputs of the study's test seed; lower Wilson bound 93.6%: fails
    // 72/80 with probability 7% (80 inputs are a small sample; the kinds below are certain).
    // Every drift and random-walk window and every x1000 wake must be among them.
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

/// Tones and harmonic series of the gate: the periodic inputs a swimming body's own motion or a
/// pump produce, which no library distance can tell from a far street.
const PERIODIC_PER_KIND: usize = 150;

#[test]
fn shipped_field_library_answers_unknown_for_tones_and_harmonic_series() {
    let table = default_library::field().expect("embedded field library");
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    for kind in [NonWakeKind::Tone, NonWakeKind::Harmonics] {
        let rejected = (0..PERIODIC_PER_KIND)
            .filter(|&i| {
                let x = samples_of(&model, kind, i, NON_WAKE_FLOOR_SEED).expect("samples");
                let w = to_window(&x).expect("window");
                extract(&w, FeatureSet::Field)
                    .map_or(true, |e| classify(&table, &e, 0).is_ok_and(|c| c.rejected))
            })
            .count();
        eprintln!("{}: {rejected}/{PERIODIC_PER_KIND} unknown", kind.name());
        // Goal 95%. Validation (seed 556, 200 of each): tones 100%, harmonic series 99.0%; at a
        // true rate of 98%, 143 or more of 150 are rejected with probability 97%.
        assert!(
            rejected * 100 >= 95 * PERIODIC_PER_KIND,
            "{}: {rejected}/{PERIODIC_PER_KIND} unknown",
            kind.name()
        );
    }
    // The price: field wakes the periodic rule answers `unknown`, goal at most 1% (the field
    // gate above bounds the unknown answers of all rules together; the whole rate is measured
    // on 1000 test wakes by `evaluate`, docs/results.md).
    let (draws, windows) = &*test_windows(Envelope::Field, FIELD_FLOOR_SEED);
    let samples = extract_windows(draws, windows, 0, FeatureSet::Field);
    let periodic = samples
        .iter()
        .filter(|s| {
            s.extraction
                .as_ref()
                .is_ok_and(|e| is_periodic_non_street(&e.harmonics, true))
        })
        .count();
    eprintln!(
        "field envelope: {periodic}/{} periodic non-streets",
        samples.len()
    );
    assert!(
        periodic * 100 <= samples.len(),
        "field: {periodic}/{} periodic non-streets",
        samples.len()
    );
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
    // Lower Wilson bound of the recorded 98.0%: 96.9%, fails 188/200 with probability 0.9%.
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
    // k = 5, 130 entries; lower Wilson bound of the recorded accuracy 83.3%: fails 156/200
    // with probability 2.1%.
    assert!(
        correct * 100 >= 78 * total,
        "paper: {correct}/{total} correct"
    );
}
