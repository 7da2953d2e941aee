//! Gate of the committed lateral-line array library (classifier-core/data/array/lateral_line.lib: a folder of its own, so the firmware tests, which run every single-sensor library of data/, do not take it)
//! on the array study's TEST seed (never the library's or the validation seed it was
//! calibrated on): 40 wakes per label (200), simulated once and reused for every check.
//!
//! The thresholds guard what the library measured on 1000 test wakes (docs/results.md,
//! "Array classifier"), with room for 200 wakes' sampling error; they are below the issue's
//! goals, which this library does not reach. In particular: a wrong answer is rarer than an
//! unknown, the baseline is the field library on u:0.5:lower of the same wakes, and one dead
//! channel never makes a window fail.

use classifier_core::array::default::lateral_line;
use sim_study::array::evaluate::{on_test_wakes, summarize};
use sim_study::array::seeds;
use sim_study::progress::Progress;
use sim_study::statistics::wilson_interval;

#[test]
fn committed_array_library_on_test_wakes() {
    let table = lateral_line().unwrap();
    assert_eq!(table.header().channels.len(), 10);
    let outcomes = on_test_wakes(&table, 40, seeds::TEST, &Progress::shown(false)).unwrap();
    let s = summarize(&outcomes);
    eprintln!("{s:?}");
    assert_eq!(s.wakes, 200);
    // Answered (the regime model's confidence rule): measured 55.0% of 1000 (about 110 of 200
    // expected; the kNN's vote answered 33.2%). Of the answered, right: measured 98.4% of 550.
    // A Wilson upper bound below 90% here would mean the rule answers wrongly far more often
    // than it did.
    assert!(s.answered >= 80, "{s:?}");
    assert!(wilson_interval(s.right, s.answered).hi >= 0.9, "{s:?}");
    // Side right on the answered: measured 100% (the lead channel's flank).
    assert!(s.side_right as f64 >= 0.97 * s.right as f64, "{s:?}");
    // h and strength (per-label models blended with the neighbours' median): measured median
    // 0.018 L and 10.0% on 1000; the neighbours' median alone was 0.040 L and 15%.
    assert!(s.h_error.0 <= 0.03, "{s:?}");
    assert!(s.strength_error <= 0.12, "{s:?}");
    // Nominal 90% intervals: measured 88.5% (h) and 87.4% (strength) of 1000.
    assert!(s.coverage[0] >= 0.8 && s.coverage[2] >= 0.8, "{s:?}");
    // Yaw (the library's linear estimate): measured median 0.93 degrees.
    assert!(s.yaw_error <= 2.5, "{s:?}");
    // One channel dead (channel id mod 10 zeroed): every window still classified, answered
    // and right about as often as intact (measured 52.6% vs 54.1% right of all: the model
    // was trained with dead channels).
    assert_eq!(s.dead.0, 200);
    assert!(s.dead.1 + 10 >= 3 * s.right / 4, "{s:?}");
    // The baseline runs on the same wakes (measured 28.7% right of all).
    assert!(s.baseline_right >= 40, "{s:?}");
    // The no-wake rule makes few wakes the library answers `unknown` (measured 1.0% of 1000).
    assert!(s.newly_unknown <= 6, "{s:?}");
}

/// The no-wake rule on array non-wake inputs of the study's test seed (never the validation
/// seed its thresholds were chosen on), 60 of each kind: the goal is `unknown` for
/// >= 97% of them. Measured on validation: 1488 of 1500 by the rule alone, on each of two sets.
#[test]
fn array_no_wake_inputs_are_unknown() {
    let table = lateral_line().unwrap();
    let r = sim_study::array::nonwake::rejection(&table, 60, seeds::NON_WAKE_TEST);
    eprint!("{}", sim_study::array::nonwake::render_rejection(&r));
    let (n, unknown, by_rule) = r.iter().fold((0, 0, 0), |(n, u, b), k| {
        (n + k.inputs, u + k.unknown, b + k.by_rule)
    });
    assert_eq!(n, 300);
    // The rule alone, every kind: a Wilson upper bound below 97% would mean it rejects
    // clearly less than it did on validation.
    assert!(wilson_interval(by_rule, n).hi >= 0.97, "{r:?}");
    assert!(unknown >= by_rule);
    for k in &r {
        assert!(k.by_rule as f64 >= 0.9 * k.inputs as f64, "{k:?}");
    }
}
