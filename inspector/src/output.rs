//! `--plain` and `--json` output: one line per result, a summary at the end (on stderr for
//! `--json`, so stdout stays one JSON object per line).

use std::io::Write;

use classifier_core::VoteClass;
use pipeline::{ClassificationResult, status};
use serde_json::json;

use crate::Mode;
use crate::array_stats::ArrayStats;
use crate::stats::{Stats, label_name};
use classifier_core::array::WakeSide;
use pipeline::ArrayEstimate;
use pipeline::Percentiles;
use pipeline::array::side_name;

/// The JSON object of one result.
pub fn result_json(
    result: &ClassificationResult,
    latency_ns: u64,
    lost_windows: u64,
) -> serde_json::Value {
    let features = &result.features[..(result.feature_count as usize).min(result.features.len())];
    json!({
        "result_seq": result.result_seq,
        "window_first_seq": result.window_first_seq,
        "window_last_seq": result.window_last_seq,
        "seq": result.window_last_seq,
        "wake_id": result.wake_id,
        "window_index": result.window_index,
        "lost_windows": lost_windows,
        "truth": result.truth().map(|l| l.name()),
        "label": answer_name(result),
        "votes": {
            "2S": result.votes[VoteClass::TwoS as usize],
            "E1": result.votes[VoteClass::E1 as usize],
            "O1": result.votes[VoteClass::O1 as usize],
            "O2": result.votes[VoteClass::O2 as usize],
        },
        "nearest_distance": result.nearest_distance.is_finite().then_some(result.nearest_distance),
        "features": features,
        "status": status::names(result.status).collect::<Vec<_>>(),
        "latency_us": latency_ns as f64 / 1e3,
        "classify_us": result.result_sent_ns.saturating_sub(result.received_ns) as f64 / 1e3,
        "lost_samples": result.lost_samples,
        "node_id": format!("{:016x}", result.node_id),
        "stream_id": format!("{:016x}", result.stream_id),
    })
}

/// The `array` object of an array window's result: the vote, where the wake is (each estimate
/// with its interval), the channel faults, and the truth the stream carried (null when none).
pub fn array_json(e: &ArrayEstimate, array: &ArrayStats) -> serde_json::Value {
    let finite = |x: f32| x.is_finite().then_some(x);
    let interval = |i: pipeline::Interval| json!([finite(i.lo), finite(i.hi)]);
    json!({
        "voted": classifier_core::WakeLabel::from_u8(e.voted).map(|l| l.name()),
        "votes": e.votes,
        "k": e.k,
        "confidence": finite(e.confidence),
        "dist": finite(e.distance),
        "side": WakeSide::from_u8(e.side).map(WakeSide::name),
        "h": finite(e.h.value),
        "h_interval": interval(e.h),
        "yaw": finite(e.yaw.value),
        "yaw_interval": interval(e.yaw),
        "strength": finite(e.strength.value),
        "strength_interval": interval(e.strength),
        "channels": e.channels,
        "lead": array.lead_name(e),
        "faults": array.fault_names(e),
        "truth": {
            "side": WakeSide::from_u8(e.truth_side).map(WakeSide::name),
            "h": finite(e.truth_h),
            "yaw": finite(e.truth_yaw),
            "strength": finite(e.truth_strength),
        },
    })
}

/// The `--plain` words of an array window: ` side=S h=H [LO,HI] yaw=Y [LO,HI] strength=G
/// [LO,HI] voted=L` (the label the vote chose, answered or not), then ` true: side=S h=H yaw=Y strength=G` and ` faults=...` when
/// known.
pub fn array_words(e: &ArrayEstimate, array: &ArrayStats) -> String {
    let num = |x: f32, digits: usize| {
        if x.is_finite() {
            format!("{x:.digits$}")
        } else {
            "-".to_string()
        }
    };
    let est = |i: pipeline::Interval, d: usize| {
        format!("{} [{},{}]", num(i.value, d), num(i.lo, d), num(i.hi, d))
    };
    let mut words = format!(
        " side={} h={} yaw={} strength={} voted={}",
        side_name(e.side),
        est(e.h, 3),
        est(e.yaw, 1),
        est(e.strength, 3),
        label_name(e.voted),
    );
    if e.truth_side != pipeline::NO_SIDE || e.truth_h.is_finite() {
        words.push_str(&format!(
            " true: side={} h={} yaw={} strength={}",
            side_name(e.truth_side),
            num(e.truth_h, 3),
            num(e.truth_yaw, 1),
            num(e.truth_strength, 3)
        ));
    }
    let faults = array.fault_names(e);
    if !faults.is_empty() {
        words.push_str(&format!(" faults={}", faults.join(",")));
    }
    words
}

/// The answer's name: the label, `unknown` for a rejected window, `None` for no answer.
fn answer_name(result: &ClassificationResult) -> Option<&'static str> {
    if result.status & status::UNKNOWN != 0 {
        Some(classifier_core::classify::UNKNOWN)
    } else {
        result.label().map(|l| l.name())
    }
}

/// The `--plain` line of one result.
/// An array window's votes are out of its estimate's `k` (its result holds only the winner's).
pub fn result_line(
    result: &ClassificationResult,
    latency_ns: u64,
    estimate: Option<&ArrayEstimate>,
) -> String {
    let flags: Vec<_> = status::names(result.status).collect();
    let (votes, k) = match estimate {
        Some(e) => (e.votes, u32::from(e.k)),
        None => (
            result.votes.iter().copied().max().unwrap_or(0),
            result.votes.iter().map(|&v| u32::from(v)).sum(),
        ),
    };
    let dist = if result.nearest_distance.is_finite() {
        format!("{:.3}", result.nearest_distance)
    } else {
        "-".to_string()
    };
    format!(
        "seq={} truth={} label={} votes={votes}/{k} dist={dist} latency_us={:.1} wake={} window={}..={} status={}",
        result.window_last_seq,
        label_name(result.truth),
        answer_name(result).unwrap_or("-"),
        latency_ns as f64 / 1e3,
        result.wake_id,
        result.window_first_seq,
        result.window_last_seq,
        if flags.is_empty() {
            "ok".to_string()
        } else {
            flags.join(",")
        }
    )
}

/// Prints one result in `mode` (nothing for the TUI).
pub fn print_result(mode: Mode, result: &ClassificationResult, latency_ns: u64, stats: &Stats) {
    let mut out = std::io::stdout().lock();
    let estimate = stats.array.last.as_ref();
    let _ = match mode {
        Mode::Plain => {
            let array = estimate.map_or(String::new(), |e| array_words(e, &stats.array));
            writeln!(out, "{}{array}", result_line(result, latency_ns, estimate))
        }
        Mode::Json => {
            let mut value = result_json(result, latency_ns, stats.window_gaps.lost);
            if let (Some(e), Some(object)) = (estimate, value.as_object_mut()) {
                object.insert("array".into(), array_json(e, &stats.array));
            }
            writeln!(out, "{value}")
        }
        Mode::Tui => Ok(()),
    };
    let _ = out.flush();
}

/// One-line summary of a run.
pub fn summary_line(stats: &Stats) -> String {
    let latency = Percentiles::of(&stats.latencies_ns);
    format!(
        "results={} scored={} accuracy={} invalid={} lost_results={} lost_windows={} \
         classifier_lost_samples={} \
         latency_us p50={:.1} p99={:.1} max={:.1}",
        stats.results,
        stats.scored,
        stats
            .accuracy()
            .map_or("-".to_string(), |a| format!("{:.3}", a)),
        stats.invalid,
        stats.result_gaps.lost,
        stats.window_gaps.lost,
        stats.classifier_lost,
        latency.p50 as f64 / 1e3,
        latency.p99 as f64 / 1e3,
        latency.max as f64 / 1e3,
    )
}

/// Prints the summary: stdout for `--plain`, stderr for `--json`.
pub fn print_summary(mode: Mode, stats: &Stats) {
    match mode {
        Mode::Plain => println!("summary {}", summary_line(stats)),
        Mode::Json | Mode::Tui => eprintln!("summary {}", summary_line(stats)),
    }
}
