//! Receiving results (and samples) into the [`Stats`] every view shows.
//!
//! The monitor waits on the results and optionally the samples with the pipeline's wait loop
//! (`pipeline::wait`: by default asleep on their iceoryx2 events) and an interval tick (for
//! redraws and stop conditions).

use std::time::Duration;

use iceoryx2::prelude::Node;
/// The callbacks' verdict and the loop's end are the wait loop's own types, not copies.
pub use pipeline::wait::{Ended as Exit, Flow};
use pipeline::{
    ArrayBatch, ArrayEstimate, ArrayLayout, ClassificationResult, DeadNodeSweep, IoxService,
    Receiver, SampleBatch, ServiceNames, WaitStrategy, Waitable, Wake, wait_loop,
};

use crate::stats::Stats;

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
    /// A lateral line's frames (display), beside `samples`.
    array_samples: Option<Receiver<ArrayBatch>>,
    /// Where each array window's wake is (read just before its result).
    estimates: Receiver<ArrayEstimate>,
    layouts: Receiver<ArrayLayout>,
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
        let array_samples = if with_samples {
            Some(Receiver::open(&node, names)?)
        } else {
            None
        };
        let estimates = Receiver::open(&node, names)?;
        let layouts = Receiver::open(&node, names)?;
        Ok(Self {
            node,
            results,
            samples,
            array_samples,
            estimates,
            layouts,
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
            array_samples,
            estimates,
            layouts,
            stats,
            wait,
            ..
        } = self;
        let mut sources: Vec<&dyn Waitable> = vec![&*results];
        if let Some(s) = samples.as_ref() {
            sources.push(s);
        }
        if let Some(s) = array_samples.as_ref() {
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
                    // Published before the result: here by now. Errors surface on the results.
                    let _ = layouts.take(|l| stats.array.record_layout(l));
                    let _ = estimates.take(|e| stats.array.record_estimate(e));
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
                Wake::Ready { source: 1, .. } => samples.as_ref().map_or(Ok(0), |samples| {
                    samples.drain(|batch| stats.record_batch(batch, pipeline::monotonic_ns()))
                }),
                Wake::Ready { .. } => array_samples.as_ref().map_or(Ok(0), |array| {
                    array.drain(|batch| stats.record_array_batch(batch, pipeline::monotonic_ns()))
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
