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
    // Answered: measured 31.1% of 1000 (about 62 of 200 expected). Of the answered, right:
    // measured 98.4% of 311. A Wilson upper bound below 90% here would mean the rule answers
    // wrongly far more often than it did.
    assert!(s.answered >= 40, "{s:?}");
    assert!(wilson_interval(s.right, s.answered).hi >= 0.9, "{s:?}");
    // Side right on the answered: measured 100% (the lead channel's flank).
    assert!(s.side_right as f64 >= 0.97 * s.right as f64, "{s:?}");
    // h: measured median 0.028 L.
    assert!(s.h_error.0 <= 0.05, "{s:?}");
    // Yaw (the library's linear estimate): measured median 0.86 degrees.
    assert!(s.yaw_error <= 2.5, "{s:?}");
    // One channel dead (channel id mod 10 zeroed): every window still classified, answered
    // and right about as often as intact (measured 30.1% vs 30.6% right of all).
    assert_eq!(s.dead.0, 200);
    assert!(s.dead.1 + 10 >= s.right / 2, "{s:?}");
    // The baseline runs on the same wakes (measured 28.7% right of all).
    assert!(s.baseline_right >= 40, "{s:?}");
}
