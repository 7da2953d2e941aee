//! `inspector track [--scenarios FILE...] [--seeds N] [--seed-base S] [--hop H] [--json]`: how
//! well the classifier's tracker follows wakes that change (docs/results.md, "Tracking").
//!
//! Starts `classifier run --hop H` and plays every scenario with every seed through
//! `sim-publisher stream --scenario --max-rate`, the real pipeline, collecting the node's
//! [`TrackState`]s. Each stream is scored against the truth that travels with its samples:
//! - delay of a true change (a segment whose label differs from the one before): from its first
//!   sample to the end of the first window whose state changes to the new regime, in windows;
//!   a change never detected before the next one counts as missed (and as an infinite delay in
//!   the percentiles); a tracker that already shows the new regime when it begins (it never
//!   took up the one before) scores 0;
//! - steady accuracy: states of windows wholly inside one wake (a segment; two wakes of one
//!   label in a row are two segments, as the node's `truth_since_seq` marks) of at least two
//!   windows, from one window after its start on, whose regime is the truth (unknown for no
//!   wake);
//! - false changes: change events other than the first detection of a true change, per 1000
//!   windows of steady stretches;
//! - the delay to `unknown` when a wake ends;
//! - the event delay of a true change: to the end of the first window whose state changes at
//!   all (to any regime, right or not) or the detection, whichever is sooner: when the tracker
//!   first said that something changed;
//! - both delays again for the changes between two wakes alone (not from or to no wake).
//!
//! The default scenario is `scenarios/field-random.toml` (random field-envelope wakes of three
//! windows and no-wake gaps), seeds 9001 to 9010 (the tracker's numbers were chosen on seeds
//! 7001-7010, which no figure uses).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use classifier_core::config::WINDOW_LEN;
use pipeline::{NO_LABEL, Receiver, ServiceNames, TrackState};
use serde_json::json;

use crate::procs::{Domain, Supervised, ensure_binaries, start_classifier};

/// The default scenario, shipped with the project.
const FIELD_RANDOM: &str = include_str!("../../scenarios/field-random.toml");

/// Seeds of the reported figures (the tracker was tuned on 7001-7010).
const SEED_BASE: u64 = 9001;

#[derive(clap::Args)]
pub struct Args {
    /// Scenario files (default: the shipped field-random timeline).
    #[arg(long, num_args = 1..)]
    scenarios: Vec<PathBuf>,
    /// Seeds per scenario, 1..=1000.
    #[arg(long, default_value_t = 10, value_parser = pipeline::cli::range::int_in(1u64, 1000))]
    seeds: u64,
    /// First seed.
    #[arg(long, default_value_t = SEED_BASE)]
    seed_base: u64,
    /// Classify a window every H samples, 1..=4096.
    #[arg(long, default_value_t = 64, value_parser = pipeline::cli::range::int_in(1u64, 4096))]
    hop: u64,
    /// Passed to `classifier run --track-stay` (default: the node's).
    #[arg(long)]
    stay: Option<f64>,
    /// Passed to `classifier run --track-hit` (default: the node's).
    #[arg(long)]
    hit: Option<f64>,
}

const N: f64 = WINDOW_LEN as f64;

/// The figures of one or many streams.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Score {
    /// Delays of the true changes, windows (`f64::INFINITY`: missed).
    pub delays: Vec<f64>,
    /// Delays of the true changes to the first change event of any regime (or the detection,
    /// when sooner), windows: when the tracker first said that the wake changed.
    pub event_delays: Vec<f64>,
    /// The same two of the changes from one wake to another.
    pub wake_delays: Vec<f64>,
    pub wake_event_delays: Vec<f64>,
    /// Delays of the changes to no wake, windows.
    pub unknown_delays: Vec<f64>,
    /// Steady windows and those right.
    pub steady: u64,
    pub steady_right: u64,
    /// Change events that detected no true change, and those inside steady stretches.
    pub false_changes: u64,
    pub steady_false_changes: u64,
    /// States scored.
    pub windows: u64,
}

/// One segment of the truth: `[start, end)` in samples, its label byte.
#[derive(Debug, Clone, Copy)]
struct Truth {
    start: u64,
    end: u64,
    label: u8,
}

/// The wakes of the truth, in order: a segment begins wherever `truth_since_seq` moves.
fn segments(states: &[TrackState]) -> Vec<Truth> {
    let mut out: Vec<Truth> = Vec::new();
    for s in states {
        if s.truth_since_seq == u64::MAX {
            continue;
        }
        match out.last_mut() {
            Some(t) if t.start == s.truth_since_seq => t.end = s.window_last_seq + 1,
            _ => out.push(Truth {
                start: s.truth_since_seq,
                end: s.window_last_seq + 1,
                label: s.truth,
            }),
        }
    }
    // A segment ends where the next begins.
    for i in 1..out.len() {
        out[i - 1].end = out[i].start;
    }
    out
}

/// The runs of one label: consecutive wakes of the same label are one, with no change between.
fn label_runs(wakes: &[Truth]) -> Vec<Truth> {
    let mut out: Vec<Truth> = Vec::new();
    for w in wakes {
        match out.last_mut() {
            Some(r) if r.label == w.label => r.end = w.end,
            _ => out.push(*w),
        }
    }
    out
}

/// Scores one stream's states (in window order).
pub fn score(states: &[TrackState]) -> Score {
    let wakes = segments(states);
    let truth = label_runs(&wakes);
    let mut score = Score {
        windows: states.len() as u64,
        ..Score::default()
    };
    for (t, before) in truth.iter().skip(1).zip(&truth) {
        let inside = || {
            states
                .iter()
                .filter(|s| s.window_last_seq >= t.start && s.window_last_seq < t.end)
        };
        // A tracker already on the new regime when it begins (it never took up the one before)
        // has nothing to change: no delay.
        let already = inside()
            .next()
            .is_some_and(|s| s.changed == 0 && s.regime == t.label);
        let delay = inside()
            .find(|s| s.changed == 1 && s.regime == t.label)
            .map(|s| (s.window_last_seq + 1 - t.start) as f64 / N)
            .or(already.then_some(0.0));
        let delay = delay.unwrap_or(f64::INFINITY);
        score.delays.push(delay);
        let event = inside()
            .find(|s| s.changed == 1)
            .map_or(f64::INFINITY, |s| {
                (s.window_last_seq + 1 - t.start) as f64 / N
            });
        score.event_delays.push(event.min(delay));
        if t.label != NO_LABEL && before.label != NO_LABEL {
            score.wake_delays.push(delay);
            score.wake_event_delays.push(event.min(delay));
        }
        if t.label == NO_LABEL {
            score.unknown_delays.push(delay);
        }
    }
    for s in states {
        let first = (s.window_last_seq + 1).saturating_sub(WINDOW_LEN as u64);
        let inside = |t: &&Truth| t.start <= s.window_last_seq && s.window_last_seq < t.end;
        let (Some((i, w)), Some(t)) = (
            wakes.iter().enumerate().find(|(_, w)| inside(w)),
            truth.iter().find(inside),
        ) else {
            continue;
        };
        let steady = w.end - w.start >= 2 * WINDOW_LEN as u64
            && first >= w.start + if i == 0 { 0 } else { WINDOW_LEN as u64 };
        if steady {
            score.steady += 1;
            score.steady_right += u64::from(s.regime == t.label);
        }
        if s.changed == 1 {
            let detection = s.regime == t.label && {
                // The first change to the true regime in this run of its label.
                !states.iter().any(|o| {
                    o.window_last_seq >= t.start
                        && o.window_last_seq < s.window_last_seq
                        && o.changed == 1
                        && o.regime == t.label
                })
            };
            if !detection {
                score.false_changes += 1;
                score.steady_false_changes += u64::from(steady);
            }
        }
    }
    score
}

impl Score {
    fn add(&mut self, other: Score) {
        self.delays.extend(other.delays);
        self.event_delays.extend(other.event_delays);
        self.wake_delays.extend(other.wake_delays);
        self.wake_event_delays.extend(other.wake_event_delays);
        self.unknown_delays.extend(other.unknown_delays);
        self.steady += other.steady;
        self.steady_right += other.steady_right;
        self.false_changes += other.false_changes;
        self.steady_false_changes += other.steady_false_changes;
        self.windows += other.windows;
    }
}

/// The `q` quantile (nearest rank) of `values`; `None` when empty.
fn quantile(values: &[f64], q: f64) -> Option<f64> {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len().max(1));
    v.get(rank - 1).copied()
}

fn finite_or_null(v: Option<f64>) -> serde_json::Value {
    match v {
        Some(x) if x.is_finite() => json!(x),
        Some(_) => json!("missed"),
        None => serde_json::Value::Null,
    }
}

/// The one JSON object of the benchmark.
pub fn report(score: &Score, hop: u64, streams: u64) -> serde_json::Value {
    let missed = score.delays.iter().filter(|d| !d.is_finite()).count();
    let steady_accuracy = score.steady_right as f64 / score.steady.max(1) as f64;
    json!({
        "hop": hop,
        "streams": streams,
        "windows": score.windows,
        "changes": score.delays.len(),
        "missed_changes": missed,
        "delay_median_windows": finite_or_null(quantile(&score.delays, 0.5)),
        "delay_p95_windows": finite_or_null(quantile(&score.delays, 0.95)),
        "event_delay_median_windows": finite_or_null(quantile(&score.event_delays, 0.5)),
        "event_delay_p95_windows": finite_or_null(quantile(&score.event_delays, 0.95)),
        "between_wakes_changes": score.wake_delays.len(),
        "between_wakes_delay_median_windows": finite_or_null(quantile(&score.wake_delays, 0.5)),
        "between_wakes_delay_p95_windows": finite_or_null(quantile(&score.wake_delays, 0.95)),
        "between_wakes_event_delay_median_windows": finite_or_null(quantile(&score.wake_event_delays, 0.5)),
        "between_wakes_event_delay_p95_windows": finite_or_null(quantile(&score.wake_event_delays, 0.95)),
        "to_unknown_changes": score.unknown_delays.len(),
        "to_unknown_delay_median_windows": finite_or_null(quantile(&score.unknown_delays, 0.5)),
        "to_unknown_delay_max_windows": finite_or_null(quantile(&score.unknown_delays, 1.0)),
        "steady_windows": score.steady,
        "steady_accuracy": steady_accuracy,
        "false_changes": score.false_changes,
        "false_changes_per_1000_windows": 1000.0 * score.steady_false_changes as f64 / score.steady.max(1) as f64,
        // The same events per 1000 window lengths (4096 samples) of steady stretches: the rate
        // in time, whatever the hop.
        "false_changes_per_1000_window_lengths": 1000.0 * score.steady_false_changes as f64
            / (score.steady as f64 * hop as f64 / N).max(1e-9),
        "all_false_changes_per_1000_windows": 1000.0 * score.false_changes as f64 / score.windows.max(1) as f64,
    })
}

/// The `--plain` line of a change event.
pub fn change_line(s: &TrackState) -> String {
    let name = |b: u8| classifier_core::WakeLabel::from_u8(b).map_or("unknown", |l| l.name());
    format!(
        "change seq={} to {} from {} at seq={} confidence={:.3} truth={} truth_since={}",
        s.window_last_seq,
        name(s.regime),
        name(s.previous),
        s.since_seq,
        s.confidence,
        name(s.truth),
        if s.truth_since_seq == u64::MAX {
            "-".to_string()
        } else {
            s.truth_since_seq.to_string()
        }
    )
}

/// The track subscription of `inspector --plain`.
pub struct TrackWatch {
    _node: iceoryx2::prelude::Node<pipeline::IoxService>,
    receiver: Receiver<TrackState>,
}

impl TrackWatch {
    /// Subscribes to `NS/track`.
    pub fn open(names: &ServiceNames) -> anyhow::Result<Self> {
        let node = pipeline::create_node("ll-inspector-track")?;
        let receiver = Receiver::open(&node, names)?;
        Ok(Self {
            _node: node,
            receiver,
        })
    }

    /// Hands every state received so far to `on_state`.
    pub fn drain(&self, on_state: impl FnMut(&TrackState)) -> anyhow::Result<()> {
        self.receiver.drain(on_state)?;
        Ok(())
    }

    /// Prints a line for every change event received so far.
    pub fn print_changes(&self) -> anyhow::Result<()> {
        self.receiver.drain(|s| {
            if s.changed == 1 {
                println!("{}", change_line(s));
            }
        })?;
        Ok(())
    }
}

pub fn run(args: Args, names: &ServiceNames, as_json: bool) -> anyhow::Result<()> {
    let binaries = ensure_binaries()?;
    let domain = Domain::new();
    let scratch = tempfile_dir()?;
    let scenarios = if args.scenarios.is_empty() {
        let path = scratch.join("field-random.toml");
        std::fs::write(&path, FIELD_RANDOM).context("writing the default scenario")?;
        vec![path]
    } else {
        args.scenarios.clone()
    };
    let node = pipeline::create_node("ll-track")?;
    let track: Receiver<TrackState> = Receiver::open(&node, names)?;
    let mut extra = vec!["--hop".to_string(), args.hop.to_string()];
    for (flag, value) in [("--track-stay", args.stay), ("--track-hit", args.hit)] {
        if let Some(v) = value {
            extra.extend([flag.to_string(), v.to_string()]);
        }
    }
    let mut classifier = start_classifier(&binaries, &domain, names, &extra, None)?;
    let mut streams: BTreeMap<u64, Vec<TrackState>> = BTreeMap::new();
    let mut total = Score::default();
    for scenario in &scenarios {
        for seed in args.seed_base..args.seed_base + args.seeds {
            let stream_args: Vec<String> = [
                "stream",
                "--quiet",
                "--max-rate",
                "--services",
                &names.namespace,
                "--seed",
                &seed.to_string(),
                "--scenario",
                &scenario.display().to_string(),
            ]
            .iter()
            .map(|s| s.to_string())
            .collect();
            let (mut stream, _) = Supervised::start(
                "sim-publisher",
                &binaries.sim_publisher,
                &stream_args,
                &domain,
                None,
            )?;
            collect(&track, &mut stream, &mut streams)?;
            if let Some(status) = classifier.exited() {
                anyhow::bail!(
                    "the classifier exited early ({status}){}",
                    classifier.tail_text()
                );
            }
            if pipeline::termination_requested() {
                break;
            }
            for (_, states) in std::mem::take(&mut streams) {
                let s = score(&states);
                if !as_json {
                    eprintln!(
                        "{} seed {seed}: {} windows, {} changes",
                        scenario.display(),
                        states.len(),
                        s.delays.len()
                    );
                }
                total.add(s);
            }
        }
    }
    classifier.stop();
    let _ = std::fs::remove_dir_all(&scratch);
    let streams = scenarios.len() as u64 * args.seeds;
    let report = report(&total, args.hop, streams);
    if as_json {
        println!("{report}");
    } else {
        println!("{}", serde_json::to_string_pretty(&report).context("json")?);
    }
    Ok(())
}

/// Receives the states of one stream until it ended and the node went quiet.
fn collect(
    track: &Receiver<TrackState>,
    stream: &mut Supervised,
    into: &mut BTreeMap<u64, Vec<TrackState>>,
) -> anyhow::Result<()> {
    let mut quiet_since: Option<Instant> = None;
    loop {
        let got = track.drain(|s| into.entry(s.stream_id).or_default().push(*s))?;
        if got > 0 {
            quiet_since = None;
        }
        if stream.exited().is_some() {
            let since = *quiet_since.get_or_insert_with(Instant::now);
            if since.elapsed() > Duration::from_millis(500) {
                return Ok(());
            }
        }
        if pipeline::termination_requested() {
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn tempfile_dir() -> anyhow::Result<PathBuf> {
    let dir = std::env::temp_dir().join(format!("inspector-track-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    Ok(dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: u64 = WINDOW_LEN as u64;

    /// States every `hop` samples over a truth of `(start, label)` segments; the tracker's
    /// regime follows `regime(last_seq)` and a change is flagged where it differs.
    fn states(
        truth: &[(u64, u8)],
        end: u64,
        hop: u64,
        regime: impl Fn(u64) -> u8,
    ) -> Vec<TrackState> {
        let mut out = Vec::new();
        let mut current = NO_LABEL;
        let mut last = hop * (W / hop) - 1;
        while last < end {
            let (since, label) = *truth.iter().rev().find(|(s, _)| *s <= last).unwrap();
            let r = regime(last);
            let mut s = TrackState::empty();
            s.window_last_seq = last;
            s.truth_since_seq = since;
            s.truth = label;
            s.regime = r;
            s.changed = u8::from(r != current);
            current = r;
            out.push(s);
            last += hop;
        }
        out
    }

    #[test]
    fn a_tracker_that_follows_half_a_window_late_scores_half_a_window() {
        // vK for 4 windows, then O1 for 4 windows, then no wake for 2.
        let truth = [(0, 0u8), (4 * W, 3u8), (8 * W, NO_LABEL)];
        let follow = |last: u64| {
            let lagged = (last + 1).saturating_sub(W / 2);
            truth.iter().rev().find(|(s, _)| *s <= lagged).unwrap().1
        };
        let s = score(&states(&truth, 10 * W, 256, follow));
        assert_eq!(s.delays, [0.5, 0.5]);
        assert_eq!(s.unknown_delays, [0.5]);
        assert_eq!(s.steady_right, s.steady);
        // The first acquisition (vK at the stream start) is no false change; nothing is.
        assert_eq!(s.false_changes, 0);
        // Steady: windows wholly inside a segment, from one window after its start (the first
        // segment from its start), 16 states a window: vK last_seq W-1..=4W-1: 49 states; O1
        // 6W-1..=8W-1: 33; no wake 10W-1: 1.
        assert_eq!(s.steady, 49 + 33 + 1);
    }

    #[test]
    fn a_new_wake_of_the_same_label_is_no_change_and_ends_a_steady_stretch() {
        // Two vK wakes of four windows each (the second begins at 4W), then O1 for four; the
        // tracker follows the labels half a window late.
        let truth = [(0, 0u8), (4 * W, 0u8), (8 * W, 3u8)];
        let follow = |last: u64| {
            let lagged = (last + 1).saturating_sub(W / 2);
            truth.iter().rev().find(|(s, _)| *s <= lagged).unwrap().1
        };
        let s = score(&states(&truth, 12 * W, 256, follow));
        // One change (vK -> O1), none at the second vK wake.
        assert_eq!(s.delays, [0.5]);
        assert_eq!(s.false_changes, 0);
        // Steady, per wake: the first vK wake's last_seq W-1..=4W-1 (49 states), the second's
        // 6W-1..=8W-1 (33, none across the two streets), O1's 10W-1..=12W-1 (33).
        assert_eq!(s.steady, 49 + 33 + 33);
        assert_eq!(s.steady_right, s.steady);
    }

    #[test]
    fn a_change_first_to_a_wrong_regime_has_an_earlier_event_than_detection() {
        // vK, O1 from 4 windows, no wake from 8: the tracker says E1 a quarter window after the
        // change to O1 and O1 three quarters after; it follows the end half a window late.
        let truth = [(0, 0u8), (4 * W, 3u8), (8 * W, NO_LABEL)];
        let regime = |last: u64| match last + 1 {
            e if e < 4 * W + W / 4 => 0,
            e if e < 4 * W + 3 * W / 4 => 2,
            e if e < 8 * W + W / 2 => 3,
            _ => NO_LABEL,
        };
        let s = score(&states(&truth, 10 * W, 256, regime));
        assert_eq!(s.delays, [0.75, 0.5]);
        assert_eq!(s.event_delays, [0.25, 0.5]);
        assert_eq!(
            (s.wake_delays, s.wake_event_delays),
            (vec![0.75], vec![0.25])
        );
        // The E1 state is a false change, outside the steady stretch.
        assert_eq!((s.false_changes, s.steady_false_changes), (1, 0));
    }

    #[test]
    fn a_missed_change_and_a_flicker_are_counted() {
        let truth = [(0, 0u8), (4 * W, 3u8)];
        // Never sees O1; flickers to E1 for one state in the middle of the vK segment.
        let flicker = |last: u64| if last == 3 * W - 1 { 2 } else { 0 };
        let s = score(&states(&truth, 8 * W, 256, flicker));
        assert_eq!(s.delays, [f64::INFINITY]);
        // A tracker stuck on O1 from the start is "on time" for the change to O1.
        let stuck = score(&states(&truth, 8 * W, 256, |_| 3));
        assert_eq!(stuck.delays, [0.0]);
        // To E1 and back to vK (the acquisition at the start is the segment's detection).
        assert_eq!(s.false_changes, 2);
        assert_eq!(s.steady_false_changes, 2);
        assert!(s.steady_right < s.steady);
        let r = report(&s, 256, 1);
        assert_eq!(r["delay_median_windows"], "missed");
        assert_eq!(r["missed_changes"], 1);
    }

    #[test]
    fn quantiles_are_nearest_rank() {
        let v = [4.0, 1.0, 3.0, 2.0];
        assert_eq!(quantile(&v, 0.5), Some(2.0));
        assert_eq!(quantile(&v, 0.95), Some(4.0));
        assert_eq!(quantile(&[], 0.5), None);
    }
}
