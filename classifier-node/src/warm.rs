//! `classifier run --warm-bench N`: the same-run peer of the node's own classification time.
//!
//! The `classification` stage of a live window (window complete to classification returned) is
//! `Engine::classify` on a window that arrived after the node slept or polled: cold caches,
//! possibly preempted. To say how much of that is the pipeline's doing, the node times the very
//! same call after it was stopped, back to back on the latest window, in the same process, on the
//! same core, with the same library, `k` and scratch: what criterion would measure, but for this
//! binary and its library under the load of this run (criterion's `classify_window` figure is of
//! a 130-entry paper library and another process, so it is no peer of the field library's node).
//!
//! A lateral line's windows get the same peer: the node times `classify_array_window` on the
//! latest array window it classified, with the array library and the node's scratch.
//!
//! The result is one JSON line on stdout, `{"warm_classification": {...},
//! "warm_classification_array": {...}}` (times in ns; null for a path that saw no whole
//! window), for `inspector latency` to read.

use classifier_core::config::WINDOW_LEN;
use classifier_core::spectrum::Spectrum;
use pipeline::Percentiles;
use serde_json::json;

use crate::engine::Engine;

/// Calls before timing starts: caches, branch predictors and the CPU's clock settle.
const WARM_UP_RUNS: usize = 20;

/// The line `inspector latency` reads: the timing of the back-to-back classifications (ns) of
/// the single-sensor and of the array path, each null when none ran.
pub fn json_line(single: Option<Percentiles>, array: Option<Percentiles>) -> String {
    let value = |timing: Option<Percentiles>| {
        timing.map(|t| json!({"runs": t.count, "p50_ns": t.p50, "p99_ns": t.p99, "min_ns": t.min}))
    };
    json!({
        "warm_classification": value(single),
        "warm_classification_array": value(array),
    })
    .to_string()
}

/// Classifies `window` `runs` times back to back, as the node does for a live window.
pub fn measure(
    engine: &Engine,
    window: &[f32; WINDOW_LEN],
    scratch: &mut Spectrum,
    k: usize,
    runs: usize,
) -> Option<Percentiles> {
    time_runs(runs, || engine.classify(window, scratch, k))
}

/// Times `runs` calls of `classify` back to back, after [`WARM_UP_RUNS`] untimed ones; `None`
/// when `runs` is 0.
pub fn time_runs<R>(runs: usize, mut classify: impl FnMut() -> R) -> Option<Percentiles> {
    for _ in 0..WARM_UP_RUNS.min(runs) {
        let _ = std::hint::black_box(classify());
    }
    let times: Vec<u64> = (0..runs)
        .map(|_| {
            let start = pipeline::monotonic_ns();
            let _ = std::hint::black_box(classify());
            pipeline::monotonic_ns().saturating_sub(start)
        })
        .collect();
    (!times.is_empty()).then(|| Percentiles::of(&times))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_is_json_with_the_timing_or_null() {
        let t = Percentiles::of(&[30, 10, 20]);
        let line = json_line(Some(t), None);
        // `inspector latency` picks the line out by its start.
        assert!(line.starts_with("{\"warm_classification\":{"), "{line}");
        let v: serde_json::Value = serde_json::from_str(&line).unwrap();
        let w = &v["warm_classification"];
        assert_eq!(
            (&w["runs"], &w["min_ns"], &w["p50_ns"], &w["p99_ns"]),
            (&3.into(), &10.into(), &20.into(), &30.into())
        );
        assert!(v["warm_classification_array"].is_null());
        let line = json_line(None, Some(t));
        assert!(line.starts_with("{\"warm_classification\":null"), "{line}");
        let v: serde_json::Value = serde_json::from_str(&line).unwrap();
        assert!(v["warm_classification"].is_null());
        assert_eq!(v["warm_classification_array"]["p50_ns"], 20);
    }

    #[test]
    fn a_real_window_is_classified_and_timed() {
        let engine = Engine::load(None, classifier_core::features::FeatureSet::Field).unwrap();
        let mut window = [0.0f32; WINDOW_LEN];
        for (i, u) in window.iter_mut().enumerate() {
            *u = (i as f32 * 0.3).sin() + 0.3 * (i as f32 * 0.6).sin();
        }
        let mut scratch = Box::new(Spectrum::new());
        let t = measure(&engine, &window, &mut scratch, 0, 30).unwrap();
        assert_eq!(t.count, 30);
        assert!(t.min > 0 && t.min <= t.p50 && t.p50 <= t.p99);
        assert_eq!(measure(&engine, &window, &mut scratch, 0, 0), None);
    }
}
