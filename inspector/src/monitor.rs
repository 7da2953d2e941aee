//! Receiving results (and samples) and keeping the statistics every view shows.
//!
//! The monitor waits on the results and optionally the samples with the pipeline's wait loop
//! (`pipeline::wait`: by default asleep on their iceoryx2 events) and an interval tick (for
//! redraws and stop conditions).

use classifier_core::confusion::ConfusionMatrix;
use std::collections::VecDeque;
use std::time::Duration;

use classifier_core::WakeLabel;
use iceoryx2::prelude::Node;
/// The callbacks' verdict and the loop's end are the wait loop's own types, not copies.
pub use pipeline::wait::{Ended as Exit, Flow};
use pipeline::{
    ClassificationResult, DeadNodeSweep, GapCounter, IoxService, Receiver, SampleBatch,
    ServiceNames, WaitStrategy, Waitable, Wake, WindowCounter, status, wait_loop,
};

use crate::Mode;

/// Samples of U' kept for the live trace (about two windows).
pub const TRACE_LEN: usize = 8192;
/// Latencies kept for the running percentiles of the live views.
const RECENT_LATENCIES: usize = 2000;

/// Everything the views show.
#[derive(Debug)]
pub struct Stats {
    /// Results received.
    pub results: u64,
    /// Results without a label (NaN, gap, classifier failure).
    pub invalid: u64,
    /// Labelled results with a known truth from a single wake: the ones accuracy counts.
    pub scored: u64,
    /// Of `scored`, how many were right.
    pub correct: u64,
    /// Truth against label over the scored results.
    pub confusion: ConfusionMatrix,
    /// Lost results (result sequence gaps) and classifier restarts.
    pub result_gaps: GapCounter,
    /// Windows that never produced a result (window index jumps within one stream).
    pub window_gaps: WindowCounter,
    /// Samples the classifier reported lost (latest value from the current classifier).
    pub classifier_lost: u64,
    /// Gaps in the samples this process receives for display.
    pub sample_gaps: GapCounter,
    /// Publisher's send of a window's last sample to this process's receipt of its result, ns.
    pub latencies_ns: Vec<u64>,
    /// Classifier's time from receiving a window's last batch to publishing its result, ns
    /// (benchmark only).
    pub compute_ns: Vec<u64>,
    /// Raw one-way latency of sample batches (publisher send to receipt here), ns.
    pub baseline_ns: Vec<u64>,
    /// Keep every latency (benchmark) instead of only the recent ones.
    pub keep_all_latencies: bool,
    /// The latest result.
    pub last: Option<ClassificationResult>,
    /// Latest U' samples (display).
    pub trace: VecDeque<f32>,
    /// Sample batches received (display/baseline subscriber).
    pub batches: u64,
}

impl Stats {
    fn new(keep_all_latencies: bool) -> Self {
        Self {
            results: 0,
            invalid: 0,
            scored: 0,
            correct: 0,
            confusion: ConfusionMatrix::new(),
            result_gaps: GapCounter::default(),
            window_gaps: WindowCounter::default(),
            classifier_lost: 0,
            sample_gaps: GapCounter::default(),
            latencies_ns: Vec::new(),
            baseline_ns: Vec::new(),
            compute_ns: Vec::new(),
            keep_all_latencies,
            last: None,
            trace: VecDeque::with_capacity(TRACE_LEN),
            batches: 0,
        }
    }

    /// Accounts one result received at `now_ns`; returns its latency in ns.
    pub fn record_result(&mut self, result: &ClassificationResult, now_ns: u64) -> u64 {
        self.results += 1;
        self.result_gaps
            .observe(result.node_id, result.result_seq, 1);
        self.window_gaps
            .observe(result.stream_id, result.window_index);
        self.classifier_lost = result.lost_samples;
        let latency = now_ns.saturating_sub(result.last_sample_sent_ns);
        if !self.keep_all_latencies && self.latencies_ns.len() >= RECENT_LATENCIES {
            self.latencies_ns.remove(0);
        }
        self.latencies_ns.push(latency);
        if self.keep_all_latencies {
            self.compute_ns
                .push(result.result_sent_ns.saturating_sub(result.received_ns));
        }
        if result.status & status::NO_LABEL_MASK != 0 {
            self.invalid += 1;
        } else if let (Some(label), Some(truth)) = (result.label(), result.truth())
            && result.status & status::MIXED_WAKES == 0
        {
            self.scored += 1;
            self.correct += u64::from(label == truth);
            self.confusion.record(truth, label);
        }
        self.last = Some(*result);
        latency
    }

    fn record_batch(&mut self, batch: &SampleBatch, now_ns: u64) {
        self.batches += 1;
        self.sample_gaps
            .observe(batch.stream_id, batch.first_seq, u64::from(batch.count));
        if self.keep_all_latencies {
            self.baseline_ns.push(now_ns.saturating_sub(batch.sent_ns));
        }
        for &u in batch.valid() {
            if self.trace.len() == TRACE_LEN {
                self.trace.pop_front();
            }
            self.trace.push_back(u);
        }
    }

    /// Accuracy over the scored results, if any.
    pub fn accuracy(&self) -> Option<f64> {
        (self.scored > 0).then(|| self.correct as f64 / self.scored as f64)
    }
}

/// When this process got a result (`CLOCK_MONOTONIC` ns).
#[derive(Debug, Clone, Copy)]
pub struct Receipt {
    /// Receipt minus the publisher's send of the window's last sample.
    pub latency_ns: u64,
    /// When the wait ended (event wake-up or poll hit).
    pub woken_ns: u64,
    /// When the result was taken from the subscriber.
    pub received_ns: u64,
}

/// What the monitor hands to its user.
pub enum Event<'a> {
    /// A result arrived.
    Result(&'a ClassificationResult, Receipt),
    /// The interval tick.
    Tick,
}

/// Subscriptions of the inspector process.
pub struct Monitor {
    node: Node<IoxService>,
    results: Receiver<ClassificationResult>,
    samples: Option<Receiver<SampleBatch>>,
    wait: WaitStrategy,
    /// Statistics so far.
    pub stats: Stats,
}

impl Monitor {
    /// Subscribes to the results, and to the samples when `with_samples` (display, baseline).
    pub fn new(
        names: &ServiceNames,
        with_samples: bool,
        keep_all_latencies: bool,
    ) -> anyhow::Result<Self> {
        let node = pipeline::create_node("ll-inspector")?;
        let results = Receiver::open(&node, names)?;
        let samples = if with_samples {
            Some(Receiver::open(&node, names)?)
        } else {
            None
        };
        Ok(Self {
            node,
            results,
            samples,
            wait: WaitStrategy::Event,
            stats: Stats::new(keep_all_latencies),
        })
    }

    /// Waits for messages with `strategy` (default: sleep on the events).
    pub fn with_wait(mut self, strategy: WaitStrategy) -> Self {
        self.wait = strategy;
        self
    }

    /// Receives until `on` says stop or a signal arrives; `on` also runs every `tick`.
    pub fn run(
        &mut self,
        tick: Duration,
        mut on: impl FnMut(&Stats, Event) -> Flow,
    ) -> anyhow::Result<Exit> {
        let Monitor {
            node,
            results,
            samples,
            stats,
            wait,
            ..
        } = self;
        let mut sources: Vec<&dyn Waitable> = vec![&*results];
        if let Some(s) = samples.as_ref() {
            sources.push(s);
        }
        let mut failure = None;
        let mut stop = false;
        let mut sweep = DeadNodeSweep::default();
        let ended = wait_loop(*wait, &sources, tick, |wake| {
            // Only on the tick: a sweep on a result's path was the tail of `inspector_receive`.
            if wake == Wake::Tick {
                sweep.tick(node);
            }
            let drained = match wake {
                Wake::Ready {
                    source: 0,
                    woken_ns,
                } => results.drain(|result| {
                    let received_ns = pipeline::monotonic_ns();
                    let latency_ns = stats.record_result(result, received_ns);
                    let receipt = Receipt {
                        latency_ns,
                        woken_ns: pipeline::wait::noticed_ns(
                            woken_ns,
                            result.result_sent_ns,
                            received_ns,
                        ),
                        received_ns,
                    };
                    if !stop && on(stats, Event::Result(result, receipt)) == Flow::Stop {
                        stop = true;
                    }
                }),
                Wake::Ready { .. } => samples.as_ref().map_or(Ok(0), |samples| {
                    samples.drain(|batch| stats.record_batch(batch, pipeline::monotonic_ns()))
                }),
                Wake::Tick => {
                    stop |= on(stats, Event::Tick) == Flow::Stop;
                    Ok(0)
                }
            };
            if let Err(e) = drained {
                failure = Some(e);
            }
            if stop || failure.is_some() {
                Flow::Stop
            } else {
                Flow::Continue
            }
        })?;
        if let Some(e) = failure {
            return Err(e.into());
        }
        Ok(ended)
    }
}

/// The label name or `-`.
pub fn label_name(byte: u8) -> &'static str {
    WakeLabel::from_u8(byte).map_or("-", WakeLabel::name)
}

/// `inspector [--plain|--json]`: watch a running pipeline.
pub fn watch(
    names: &ServiceNames,
    mode: Mode,
    max_results: Option<u64>,
    wait: WaitStrategy,
) -> anyhow::Result<Stats> {
    let monitor = Monitor::new(names, mode == Mode::Tui, false)?.with_wait(wait);
    watch_with(monitor, names, mode, max_results, &mut || None)
}

/// Shows results from `monitor` in `mode`. Stops after `max_results` results, on a signal (or
/// `q` in the UI), or when `stop_reason` returns a reason (checked every tick; printed).
pub fn watch_with(
    mut monitor: Monitor,
    names: &ServiceNames,
    mode: Mode,
    max_results: Option<u64>,
    stop_reason: &mut dyn FnMut() -> Option<String>,
) -> anyhow::Result<Stats> {
    if mode == Mode::Tui {
        crate::tui::run(&mut monitor, names, max_results, stop_reason)?;
        crate::output::print_summary(mode, &monitor.stats);
        return Ok(monitor.stats);
    }
    // Ready line (stderr, so stdout stays one line per result): the subscriber exists now.
    eprintln!("inspector: watching {}", names.results());
    let mut reason = None;
    monitor.run(Duration::from_millis(100), |stats, event| match event {
        Event::Result(result, receipt) => {
            crate::output::print_result(mode, result, receipt.latency_ns, stats);
            if max_results.is_some_and(|n| stats.results >= n) {
                Flow::Stop
            } else {
                Flow::Continue
            }
        }
        Event::Tick => match stop_reason() {
            Some(why) => {
                reason = Some(why);
                Flow::Stop
            }
            None => Flow::Continue,
        },
    })?;
    if let Some(why) = reason {
        eprintln!("inspector: {why}");
    }
    crate::output::print_summary(mode, &monitor.stats);
    Ok(monitor.stats)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn stats_for_tests() -> Stats {
        Stats::new(false)
    }

    #[test]
    fn accuracy_skips_invalid_and_mixed_windows() {
        let mut stats = Stats::new(false);
        let mut r = ClassificationResult::empty();
        r.truth = WakeLabel::E1.to_u8();
        r.label = WakeLabel::E1.to_u8();
        stats.record_result(&r, 0);
        r.result_seq = 1;
        r.label = WakeLabel::O1.to_u8();
        stats.record_result(&r, 0);
        r.result_seq = 2;
        r.status = status::MIXED_WAKES;
        stats.record_result(&r, 0);
        r.result_seq = 4;
        r.status = status::NON_FINITE;
        stats.record_result(&r, 0);
        assert_eq!(
            (stats.results, stats.scored, stats.correct, stats.invalid),
            (4, 2, 1, 1)
        );
        assert_eq!(stats.confusion.get(WakeLabel::E1, WakeLabel::O1), 1);
        assert_eq!(stats.result_gaps.lost, 1);
        // All four results claim window 0 of stream 0: no window is missing.
        assert_eq!(stats.window_gaps.lost, 0);
        assert_eq!(stats.accuracy(), Some(0.5));
    }
}
