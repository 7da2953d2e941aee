//! The classifier's warm peer: after its stop, `classifier run --warm-bench N` classifies its
//! latest window N times back to back (same process, core, library and scratch) and prints one
//! JSON line, `{"warm_classification": {"runs", "p50_ns", "p99_ns", "min_ns"}}` (or `null`
//! without a whole window). The live `classification` stage is judged against its median.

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

    /// The timing in `line`; `None` if it is not a warm-bench line or carries no timing.
    pub fn parse(line: &str) -> Option<Self> {
        let value: Value = serde_json::from_str(line).ok()?;
        let t = value.get("warm_classification")?;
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
        let line =
            r#"{"warm_classification":{"runs":500,"p50_ns":24100,"p99_ns":31000,"min_ns":23000}}"#;
        assert!(line.starts_with(WarmPeer::LINE_START));
        assert_eq!(
            WarmPeer::parse(line),
            Some(WarmPeer {
                runs: 500,
                p50_ns: 24_100,
                p99_ns: 31_000,
                min_ns: 23_000
            })
        );
        assert_eq!(WarmPeer::parse(r#"{"warm_classification":null}"#), None);
        assert_eq!(WarmPeer::parse("published 3 results"), None);
    }
}
