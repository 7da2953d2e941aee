//! Evaluation logic: Wilson interval against published values, confusion-matrix bookkeeping,
//! table indexing, determinism of a seeded study, and a reduced enhanced-mode study that fails if
//! accuracy drops below 95% (the CI accuracy gate).

use classifier_core::WakeLabel;
use classifier_core::features::FeatureSet;
use sim_physics::dataset::Envelope;
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::evaluation::config::EvaluationConfig;
use sim_study::evaluation::confusion::{ConfusionMatrix, ConfusionReport};
use sim_study::evaluation::render::ConfusionText;
use sim_study::evaluation::run::{evaluate_simulated, run};
use sim_study::evaluation::separatrix::separatrix_distance;
use sim_study::evaluation::simulate::simulate;
use sim_study::evaluation::table::{AccuracyTable, Cell};
use sim_study::library::assembly::assemble;
use sim_study::library::build::{BuildSpec, build};
use sim_study::library::entries::Entries;
use sim_study::progress::Progress;
use sim_study::samples::counts::take_per_regime;
use sim_study::samples::sample::Sample;
use sim_study::seeds;
use sim_study::statistics::{wilson_interval, wilson_interval_z};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// Values from the closed form checked against an independent implementation and the textbook
/// example (Wilson interval of 81/263: 0.2553 to 0.3662).
#[test]
fn wilson_interval_matches_known_values() {
    let cases = [
        (81, 263, 0.255_288_5, 0.366_209_6),
        (0, 10, 0.0, 0.277_532_8),
        (5, 10, 0.236_593_1, 0.763_406_9),
        (10, 10, 0.722_467_2, 1.0),
        (49, 50, 0.895_045_6, 0.996_460_7),
        (34, 50, 0.541_897_0, 0.792_417_8),
        (970, 1000, 0.957_496_6, 0.978_906_3),
    ];
    for (x, n, lo, hi) in cases {
        let ci = wilson_interval(x, n);
        assert!(
            close(ci.lo, lo, 1e-6) && close(ci.hi, hi, 1e-6),
            "{x}/{n}: got {ci:?}, want [{lo}, {hi}]"
        );
        assert!(ci.lo <= x as f64 / n as f64 && x as f64 / n as f64 <= ci.hi);
    }
    // z = 0 collapses to the point estimate; no trials: nothing is known.
    let point = wilson_interval_z(3, 4, 0.0);
    assert!(close(point.lo, 0.75, 1e-12) && close(point.hi, 0.75, 1e-12));
    let none = wilson_interval(0, 0);
    assert_eq!((none.lo, none.hi), (0.0, 1.0));
    // Symmetry: x of n and n - x of n mirror each other.
    let a = wilson_interval(7, 30);
    let b = wilson_interval(23, 30);
    assert!(close(a.lo, 1.0 - b.hi, 1e-12) && close(a.hi, 1.0 - b.lo, 1e-12));
}

#[test]
fn confusion_matrix_counts_rows_as_truth() {
    let mut m = ConfusionMatrix::new();
    let records = [
        (WakeLabel::Vk, WakeLabel::Vk),
        (WakeLabel::Vk, WakeLabel::Rvk),
        (WakeLabel::E1, WakeLabel::O1),
        (WakeLabel::E1, WakeLabel::O1),
        (WakeLabel::E1, WakeLabel::E1),
        (WakeLabel::O2, WakeLabel::O2),
    ];
    for (t, p) in records {
        m.record(t, p);
    }
    assert_eq!(m.total(), 6);
    assert_eq!(m.correct(), 3);
    assert_eq!(m.get(WakeLabel::E1, WakeLabel::O1), 2);
    assert_eq!(
        m.get(WakeLabel::O1, WakeLabel::E1),
        0,
        "rows are the truth, not the prediction"
    );
    assert_eq!(m.row_total(WakeLabel::E1), 3);
    assert!(close(m.recall(WakeLabel::E1), 1.0 / 3.0, 1e-12));
    assert!(
        close(m.recall(WakeLabel::Rvk), 0.0, 0.0),
        "no rvK tests: recall 0, not NaN"
    );
    assert!(close(m.accuracy(), 0.5, 1e-12));
    assert_eq!(m.confusions()[0], (WakeLabel::E1, WakeLabel::O1, 2));
    assert_eq!(m.confusions().len(), 2);
    let mut doubled = m.clone();
    doubled.merge(&m);
    assert_eq!(doubled.total(), 12);
    assert_eq!(doubled.get(WakeLabel::E1, WakeLabel::O1), 4);
    let text = ConfusionText(&m).to_string();
    assert!(text.lines().count() == 6 && text.contains("recall"));
}

#[test]
fn accuracy_table_indexes_row_major() {
    let ks = vec![1, 3];
    let sizes = vec![25, 50, 75];
    let cells = (0..6)
        .map(|i| Cell::new(ks[i / 3], sizes[i % 3], 10 + i, 20))
        .collect();
    let t = AccuracyTable { ks, sizes, cells };
    assert_eq!(t.cell(3, 50).map(|c| c.correct), Some(14));
    assert_eq!(t.cell(1, 75).map(|c| c.correct), Some(12));
    assert!(t.cell(5, 25).is_none());
    let (lo, hi) = t.range();
    assert!(close(lo, 0.5, 1e-12) && close(hi, 0.75, 1e-12));
    assert!(t.to_string().lines().count() == 3);
}

#[test]
fn config_rejects_unequal_splits_and_shared_seeds() {
    let good = EvaluationConfig {
        set: FeatureSet::Paper,
        envelope: Envelope::Paper,
        test_envelope: Envelope::Paper,
        sensor_x: 0.5,
        snr_sweep: Vec::new(),
        non_wakes_per_kind: 0,
        tests: 50,
        ks: vec![1, 3],
        sizes: vec![25, 50],
        seed: 1,
        test_seed: 2,
        default_k: 3,
        default_size: 50,
    };
    assert!(good.validate().is_ok());
    for bad in [
        EvaluationConfig {
            tests: 51,
            ..good.clone()
        },
        EvaluationConfig {
            sizes: vec![24, 50],
            ..good.clone()
        },
        EvaluationConfig {
            test_seed: 1,
            ..good.clone()
        },
        EvaluationConfig {
            ks: vec![0, 3],
            ..good.clone()
        },
        EvaluationConfig {
            default_size: 75,
            ..good.clone()
        },
    ] {
        assert!(bad.validate().is_err(), "{bad:?} must be rejected");
    }
    assert_ne!(seeds::test_seed(7), 7);
}

fn small(set: FeatureSet, tests: usize, sizes: Vec<usize>, seed: u64) -> EvaluationConfig {
    let default_size = *sizes.iter().max().unwrap_or(&0);
    EvaluationConfig {
        set,
        envelope: Envelope::Paper,
        test_envelope: Envelope::Paper,
        sensor_x: 0.5,
        snr_sweep: Vec::new(),
        non_wakes_per_kind: 0,
        tests,
        ks: vec![1, 5],
        sizes,
        seed,
        test_seed: seeds::test_seed(seed),
        default_k: 5,
        default_size,
    }
}

/// Same seeds, same numbers: twice the identical study, and the library built by
/// `build-library` equals the study's largest cell (one simulation serves both).
#[test]
fn study_is_deterministic_and_reuses_the_library() {
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    let config = small(FeatureSet::Paper, 25, vec![10, 25], 99);
    let a = run(&model, &config, &Progress::HIDDEN).expect("study");
    let b = run(&model, &config, &Progress::HIDDEN).expect("study");
    assert_eq!(a.table, b.table);
    assert_eq!(a.confusion, b.confusion);
    assert_eq!(a.confusion.total(), 25);
    // The default cell's count equals the confusion matrix's diagonal.
    let cell = a.default_cell().expect("default cell");
    assert_eq!(cell.correct as u64, a.confusion.correct());

    let spec = BuildSpec::new(Envelope::Paper, 5, 99, FeatureSet::Paper);
    let built = build(&model, &spec, &Progress::HIDDEN).expect("library");
    let sim = simulate(&model, &config, &Progress::HIDDEN).expect("simulate");
    let cut = assemble(
        &take_per_regime(&sim.library, 5),
        FeatureSet::Paper,
        0.5,
        Entries::Drawn,
    );
    assert_eq!(
        built.library.encode().expect("encode"),
        cut.encode().expect("encode")
    );
    // That test wakes never coincide with library wakes follows from their distinct seeds, which
    // `validate()` enforces (config_rejects_unequal_splits_and_shared_seeds).
}

/// The CI accuracy gate: a reduced enhanced-mode study (200 test wakes, 1000-entry library
/// freshly built from a seed of its own). The floor 95% against the recorded 98.0% (k = 5,
/// 1000 entries; docs/results.md, Enhanced mode): a library at the lower end of its Wilson 95%
/// interval (96.9%) fails 190/200 with probability 4.6%, one at the recorded figure with 0.3%.
#[test]
fn enhanced_accuracy_stays_above_95_percent() {
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    let config = small(
        FeatureSet::Enhanced,
        200,
        vec![1000],
        seeds::GATES.study_library,
    );
    let e = run(&model, &config, &Progress::HIDDEN).expect("study");
    let cell = e.default_cell().expect("default cell");
    eprintln!("{e}");
    assert!(
        cell.accuracy >= 0.95,
        "enhanced accuracy {:.1}% < 95%\n{}",
        100.0 * cell.accuracy,
        e
    );
}

/// The separatrix distance is zero on a saddle's level and grows away from it.
#[test]
fn separatrix_distance_vanishes_on_the_saddle_level() {
    use sim_physics::wake::WakeSpec;
    use sim_physics::wake::regime::{CriticalKind, RegimeClassifier};
    let p = -0.55;
    let classifier =
        RegimeClassifier::new(sim_physics::wake::pair::GAMMA_RATIO, p).expect("critical points");
    let saddle = classifier
        .critical_points()
        .iter()
        .find(|c| matches!(c.kind, CriticalKind::Saddle))
        .copied()
        .expect("a saddle at P = -0.55");
    let on = WakeSpec::two_p(p, saddle.x, saddle.y, 0.8);
    let (h, d) = separatrix_distance(&on).expect("2P wake");
    assert!(
        (h - saddle.h).abs() < 1e-9 && d < 1e-9,
        "on the saddle: h {h}, d {d}"
    );
    let off = WakeSpec::two_p(p, saddle.x, saddle.y + 0.5, 0.8);
    let (_, d_off) = separatrix_distance(&off).expect("2P wake");
    assert!(d_off > 1e-3, "half a unit away from the saddle: d {d_off}");
    let street = WakeSpec::two_s(sim_physics::wake::StreetKind::Vk, 0.4, 0.0);
    assert!(separatrix_distance(&street).is_none());
}

/// A field library is stored in ascending order of feature 0's code (the kNN's ordered search),
/// and `build` returns its samples in that same order: entry i is sample i (label and stored
/// codes), so the CSV written next to the library describes its rows.
#[test]
fn field_library_is_ascending_and_its_samples_follow_the_stored_order() {
    use classifier_core::library::{Storage, Table, quantize};
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    let spec = BuildSpec::new(Envelope::Field, 8, 77, FeatureSet::Field);
    let built = build(&model, &spec, &Progress::HIDDEN).expect("library");
    let bytes = built.library.encode().expect("encode");
    let table = Table::decode(&bytes).expect("decode");
    assert!(table.first_ascending());
    assert_eq!(table.len(), built.samples.len());
    let header = table.header();
    let Storage::I8 { step } = &header.storage else {
        panic!("the field library is i8");
    };
    let center = &header.scaling.center;
    let mut sorted_by_source = true;
    for (i, s) in built.samples.iter().enumerate() {
        assert_eq!(table.label(i), Some(s.label), "entry {i}");
        let x = s.extraction.as_ref().expect("usable sample").features;
        for (j, &v) in x.as_slice().iter().enumerate() {
            let stored = table.feature(i, j).expect("feature");
            let code = quantize(v, center[j], step[j]);
            assert_eq!(
                quantize(stored, center[j], step[j]),
                code,
                "entry {i} feature {j}"
            );
        }
        sorted_by_source &= i == 0 || built.library.sources[i - 1] < built.library.sources[i];
    }
    // Sorting really moved entries (else this test would not see the mapping).
    assert!(!sorted_by_source);
}

/// `test_envelope` draws the test wakes and `envelope` the library: a protocol library with
/// field test wakes has every test wake at a drawn distance and every entry at the protocol's
/// (`h_over_l` is `None` only for the protocol), and the accuracy-by-parameter study follows
/// the test wakes.
#[test]
fn library_and_test_wakes_come_from_their_own_envelopes() {
    let model = SensorModel::new(&SensorConfig::default()).expect("sensor model");
    for (envelope, test_envelope) in [
        (Envelope::Paper, Envelope::Field),
        (Envelope::Field, Envelope::Paper),
    ] {
        let config = EvaluationConfig {
            envelope,
            test_envelope,
            ..small(FeatureSet::Field, 10, vec![10], 31)
        };
        let sim = simulate(&model, &config, &Progress::HIDDEN).expect("simulate");
        let drawn = |s: &Sample| s.h_over_l.is_some_and(|h| (0.1..=0.5).contains(&h));
        let field = |e: Envelope| e == Envelope::Field;
        assert!(!sim.tests.is_empty() && !sim.library.is_empty());
        assert!(sim.tests.iter().all(|s| drawn(s) == field(test_envelope)));
        assert!(sim.library.iter().all(|s| drawn(s) == field(envelope)));
        let result = evaluate_simulated(&sim, &config, &Progress::HIDDEN).expect("evaluate");
        assert_eq!(result.envelope.is_some(), field(test_envelope));
    }
}
