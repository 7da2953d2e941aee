//! The classifier's warm peer: after its stop, `classifier run --warm-bench N` classifies its
//! latest window N times back to back (same process, core, library and scratch) and prints one
//! JSON line, `{"warm_classification": {"runs", "p50_ns", "p99_ns", "min_ns"},
//! "warm_classification_array": {...}}` (the single-sensor path's and the array path's; `null`
//! for a path without a whole window). The live `classification` stage is judged against the
//! median of its own path's.

use serde_json::Value;

/// Timing of the back-to-back classifications, ns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WarmPeer {
    pub runs: u64,
    pub p50_ns: u64,
    pub p99_ns: u64,
    pub min_ns: u64,
}

impl WarmPeer {
    /// How the classifier's line starts (to pick it out of its stdout).
    pub const LINE_START: &'static str = "{\"warm_classification\"";

    /// The timing of the array path (`array`) or the single sensor's in `line`; `None` if it
    /// is not a warm-bench line or carries no timing for that path.
    pub fn parse(line: &str, array: bool) -> Option<Self> {
        let value: Value = serde_json::from_str(line).ok()?;
        let key = if array {
            "warm_classification_array"
        } else {
            "warm_classification"
        };
        let t = value.get(key)?;
        let field = |name: &str| t.get(name).and_then(Value::as_u64);
        Some(Self {
            runs: field("runs")?,
            p50_ns: field("p50_ns")?,
            p99_ns: field("p99_ns")?,
            min_ns: field("min_ns")?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_classifiers_line_is_read_and_anything_else_is_not() {
        let line = r#"{"warm_classification":{"runs":500,"p50_ns":24100,"p99_ns":31000,"min_ns":23000},"warm_classification_array":null}"#;
        assert!(line.starts_with(WarmPeer::LINE_START));
        assert_eq!(
            WarmPeer::parse(line, false),
            Some(WarmPeer {
                runs: 500,
                p50_ns: 24_100,
                p99_ns: 31_000,
                min_ns: 23_000
            })
        );
        assert_eq!(WarmPeer::parse(line, true), None);
        let line = r#"{"warm_classification":null,"warm_classification_array":{"runs":40,"p50_ns":90000,"p99_ns":99000,"min_ns":88000}}"#;
        assert!(line.starts_with(WarmPeer::LINE_START));
        assert_eq!(WarmPeer::parse(line, false), None);
        assert_eq!(WarmPeer::parse(line, true).map(|w| w.p50_ns), Some(90_000));
        assert_eq!(
            WarmPeer::parse(r#"{"warm_classification":null}"#, false),
            None
        );
        assert_eq!(WarmPeer::parse("published 3 results", true), None);
    }
}
