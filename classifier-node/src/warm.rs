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
//! The result is one JSON line on stdout, `{"warm_classification": {...}}` (times in ns), for
//! `inspector latency` to read.

use classifier_core::config::WINDOW_LEN;
use classifier_core::spectrum::Spectrum;
use serde_json::json;

use crate::engine::Engine;

/// Calls before timing starts: caches, branch predictors and the CPU's clock settle.
const WARM_UP_RUNS: usize = 20;

/// Timing of `runs` back-to-back classifications of one window, ns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WarmTiming {
    pub runs: usize,
    pub p50_ns: u64,
    pub p99_ns: u64,
    pub min_ns: u64,
}

impl WarmTiming {
    /// Nearest-rank percentiles of `times`; `None` when empty.
    fn of(mut times: Vec<u64>) -> Option<Self> {
        times.sort_unstable();
        let rank = |q: f64| {
            let index = ((q * times.len() as f64).ceil() as usize).clamp(1, times.len()) - 1;
            times[index]
        };
        Some(Self {
            runs: times.len(),
            min_ns: *times.first()?,
            p50_ns: rank(0.50),
            p99_ns: rank(0.99),
        })
    }

    /// The line `inspector latency` reads.
    pub fn json_line(timing: Option<Self>) -> String {
        let value = timing.map(
            |t| json!({"runs": t.runs, "p50_ns": t.p50_ns, "p99_ns": t.p99_ns, "min_ns": t.min_ns}),
        );
        json!({ "warm_classification": value }).to_string()
    }
}

/// Classifies `window` `runs` times back to back (after [`WARM_UP_RUNS`] untimed calls), as the
/// node does for a live window; `None` when `runs` is 0.
pub fn measure(
    engine: &Engine,
    window: &[f32; WINDOW_LEN],
    scratch: &mut Spectrum,
    k: usize,
    runs: usize,
) -> Option<WarmTiming> {
    for _ in 0..WARM_UP_RUNS.min(runs) {
        let _ = std::hint::black_box(engine.classify(window, scratch, k));
    }
    let times = (0..runs)
        .map(|_| {
            let start = pipeline::monotonic_ns();
            let _ = std::hint::black_box(engine.classify(window, scratch, k));
            pipeline::monotonic_ns().saturating_sub(start)
        })
        .collect();
    WarmTiming::of(times)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_nearest_rank() {
        let t = WarmTiming::of((1..=200).rev().collect()).unwrap();
        assert_eq!((t.runs, t.min_ns, t.p50_ns, t.p99_ns), (200, 1, 100, 198));
        assert_eq!(WarmTiming::of(Vec::new()), None);
    }

    #[test]
    fn the_line_is_json_with_the_timing_or_null() {
        let t = WarmTiming {
            runs: 3,
            p50_ns: 20,
            p99_ns: 30,
            min_ns: 10,
        };
        let v: serde_json::Value = serde_json::from_str(&WarmTiming::json_line(Some(t))).unwrap();
        assert_eq!(v["warm_classification"]["p50_ns"], 20);
        let v: serde_json::Value = serde_json::from_str(&WarmTiming::json_line(None)).unwrap();
        assert!(v["warm_classification"].is_null());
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
        assert_eq!(t.runs, 30);
        assert!(t.min_ns > 0 && t.min_ns <= t.p50_ns && t.p50_ns <= t.p99_ns);
    }
}
