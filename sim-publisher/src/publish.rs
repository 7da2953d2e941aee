//! Publishing sensor samples over iceoryx2: the sending end of `lateral-line/samples`.
//!
//! [`SamplePublisher`] cuts each wake's signal into [`SampleBatch`]es of
//! [`BATCH_CAPACITY`] samples, numbers them with a running sample sequence number, stamps the
//! monotonic send time and paces them at a chosen real-time rate (or as fast as the subscribers'
//! backpressure allows). Message layout, buffer sizes and the loss policy live in
//! [`pipeline`], shared with the receivers.
//!
//! Pacing sleeps with [`pipeline::sleep`], which a stop signal (SIGTERM, SIGINT, SIGHUP,
//! SIGQUIT; see [`pipeline::stop`]) ends at once, and nothing else does:
//! a termination request ends the current wake early with [`WakeOutcome::Interrupted`] and the
//! caller drops the publisher, which removes its iceoryx2 resources.

use std::time::Duration;

use classifier_core::WakeLabel;
use iceoryx2::prelude::{Node, ipc as iox};
use pipeline::{
    BATCH_CAPACITY, DeadNodeSweep, IpcError, NO_LABEL, SampleBatch, Sender, ServiceNames,
};

/// Samples per convective time unit at 1 x real time (conventions §1).
pub const SAMPLES_PER_TIME_UNIT: f64 = classifier_core::config::SAMPLES_PER_TIME_UNIT as f64;

/// At `--max-rate`, the batches between two looks for a termination request: the look is a
/// system call, and per batch it would cost a noticeable share of the send rate.
const MAX_RATE_SIGNAL_CHECK: u64 = 64;

/// At `--max-rate`, the pause after the first batch that lets the subscribers connect.
const MAX_RATE_CONNECT_GRACE: Duration = Duration::from_millis(200);

/// How fast to send.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pacing {
    /// Samples per wall-clock second.
    SamplesPerSecond(f64),
    /// No pacing: only the subscribers' backpressure limits the rate.
    Max,
}

impl Pacing {
    /// `rate` times real time: one convective time unit per second at rate 1.
    pub fn real_time(rate: f64) -> Self {
        Pacing::SamplesPerSecond(rate * SAMPLES_PER_TIME_UNIT)
    }
}

/// Why [`SamplePublisher::publish_wake`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WakeOutcome {
    /// Every sample of the wake was sent.
    Complete,
    /// A stop signal arrived; the wake was cut short.
    Interrupted,
}

/// Running totals of one publisher.
#[derive(Debug, Default, Clone, Copy)]
pub struct PublishStats {
    /// Samples handed to iceoryx2.
    pub samples: u64,
    /// Batches handed to iceoryx2.
    pub batches: u64,
    /// Batches no subscriber was connected for (nobody listening: not an error).
    pub unheard_batches: u64,
    /// Samples of those batches.
    pub unheard_samples: u64,
    /// Sample deliveries discarded for a stalled subscriber (per subscriber).
    pub stalled_samples: u64,
    /// Times a subscriber was given up on as stalled.
    pub stalled_subscribers: u64,
    /// Wakes started.
    pub wakes: u64,
    /// Wall time from the first batch handed to iceoryx2 to the last, seconds.
    pub sending_seconds: f64,
}

/// The sending end of the sample stream.
pub struct SamplePublisher {
    node: Node<iox::Service>,
    sender: Sender<SampleBatch>,
    pacing: Pacing,
    stream_id: u64,
    next_seq: u64,
    next_wake: u64,
    started: Option<std::time::Instant>,
    stats: PublishStats,
    sweep: DeadNodeSweep,
}

impl SamplePublisher {
    /// Creates the node `ll-stream` and a publisher on `names.samples()`.
    pub fn new(names: &ServiceNames, pacing: Pacing) -> Result<Self, IpcError> {
        let node = pipeline::create_node("ll-stream")?;
        let sender = Sender::open(&node, names)?;
        Ok(Self {
            node,
            sender,
            pacing,
            stream_id: pipeline::run_id(),
            next_seq: 0,
            next_wake: 0,
            started: None,
            stats: PublishStats::default(),
            sweep: DeadNodeSweep::default(),
        })
    }

    /// Random id of this publisher run (changes on restart).
    pub fn stream_id(&self) -> u64 {
        self.stream_id
    }

    /// Sequence number the next sample will get.
    pub fn next_seq(&self) -> u64 {
        self.next_seq
    }

    /// Totals so far.
    pub fn stats(&self) -> PublishStats {
        self.stats
    }

    /// True once a stop signal was received.
    pub fn termination_requested(&self) -> bool {
        pipeline::termination_requested()
    }

    /// Sleeps until `deadline`; false when a stop signal arrived (before or during the sleep).
    fn sleep_until(&self, deadline: std::time::Instant) -> bool {
        pipeline::sleep(deadline.saturating_duration_since(std::time::Instant::now()))
    }

    /// Sends one wake: `samples` at interval `dt`, true label `truth`. Returns the wake id it
    /// was given and whether it went out completely.
    pub fn publish_wake(
        &mut self,
        samples: &[f32],
        dt: f64,
        truth: Option<WakeLabel>,
    ) -> Result<(u64, WakeOutcome), IpcError> {
        let wake_id = self.next_wake;
        self.next_wake += 1;
        self.stats.wakes += 1;
        let started = *self.started.get_or_insert_with(std::time::Instant::now);
        let wake_first_seq = self.next_seq;
        for chunk in samples.chunks(BATCH_CAPACITY) {
            if let Pacing::SamplesPerSecond(rate) = self.pacing {
                // The batch is due when its last sample "happens" in wall-clock time.
                let due = (self.next_seq + chunk.len() as u64) as f64 / rate;
                if !self.sleep_until(started + Duration::from_secs_f64(due)) {
                    return Ok((wake_id, WakeOutcome::Interrupted));
                }
            } else if self.stats.batches.is_multiple_of(MAX_RATE_SIGNAL_CHECK)
                && self.termination_requested()
            {
                return Ok((wake_id, WakeOutcome::Interrupted));
            }
            self.sweep.tick(&self.node);
            let first_seq = self.next_seq;
            let discarded_before = self.sender.stats().discarded;
            let receivers = self.sender.send_with(|batch: &mut SampleBatch| {
                batch.first_seq = first_seq;
                batch.stream_id = self.stream_id;
                batch.wake_id = wake_id;
                batch.t0 = (first_seq - wake_first_seq) as f64 * dt;
                batch.dt = dt as f32;
                batch.count = chunk.len() as u32;
                batch.truth = truth.map_or(NO_LABEL, WakeLabel::to_u8);
                batch.samples[..chunk.len()].copy_from_slice(chunk);
                // Stamped last, as close to the hand-over as possible.
                batch.sent_ns = pipeline::monotonic_ns();
            })?;
            self.next_seq += chunk.len() as u64;
            if self.stats.batches == 0 && self.pacing == Pacing::Max {
                // A subscriber connects to a new publisher on its next receive, which the first
                // batch's notification triggers; until then iceoryx2 cannot hold it back, and
                // what overflows the subscriber's buffer is lost. Give it time to connect.
                if !self.sleep_until(std::time::Instant::now() + MAX_RATE_CONNECT_GRACE) {
                    return Ok((wake_id, WakeOutcome::Interrupted));
                }
                self.started = Some(std::time::Instant::now());
            }
            self.stats.sending_seconds = self.started.map_or(0.0, |s| s.elapsed().as_secs_f64());
            self.stats.samples += chunk.len() as u64;
            self.stats.batches += 1;
            let sent = self.sender.stats();
            let n = chunk.len() as u64;
            let discarded = sent.discarded - discarded_before;
            self.stats.stalled_samples += discarded * n;
            self.stats.stalled_subscribers = sent.stalled_subscribers;
            // A batch discarded for its only subscriber also reached nobody: counted once, as
            // stalled.
            if receivers == 0 && discarded == 0 {
                self.stats.unheard_batches += 1;
                self.stats.unheard_samples += n;
            }
        }
        Ok((wake_id, WakeOutcome::Complete))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn real_time_is_one_hundred_samples_per_second() {
        // dt = 0.01 convective units: at 1 x real time one unit passes per second.
        assert_eq!(Pacing::real_time(1.0), Pacing::SamplesPerSecond(100.0));
        assert_eq!(Pacing::real_time(20.0), Pacing::SamplesPerSecond(2000.0));
    }
}
