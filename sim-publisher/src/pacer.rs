//! Pacing and counting a stream of sample batches: what the single-sensor publisher
//! ([`crate::publish`]) and the lateral line's ([`crate::publish_array`]) share.
//!
//! A [`Pacer`] cuts each wake's frames into batches, numbers them with a running frame
//! sequence number, paces them at a chosen real-time rate (or as fast as the subscribers'
//! backpressure allows), sweeps dead nodes and counts what reached nobody or was discarded for
//! a stalled subscriber. What goes into a batch is the caller's: it fills the message in place.
//!
//! Pacing sleeps with [`pipeline::sleep`], which a stop signal (SIGTERM, SIGINT, SIGHUP,
//! SIGQUIT; see [`pipeline::stop`]) ends at once, and nothing else does: a termination request
//! ends the current wake early with [`WakeOutcome::Interrupted`] and the caller drops the
//! publisher, which removes its iceoryx2 resources.

use std::time::{Duration, Instant};

use iceoryx2::prelude::{Node, ipc as iox};
use pipeline::{Channel, DeadNodeSweep, IpcError, Sender};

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
    /// Samples (frames, for an array) per wall-clock second.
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

/// Why a wake's publishing returned.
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
    /// Samples (frames, for an array) handed to iceoryx2.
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

/// Where one batch stands in the stream: what the caller writes into its message.
#[derive(Debug, Clone, Copy)]
pub struct BatchStamp {
    /// Random id of this publisher run.
    pub stream_id: u64,
    /// The wake the batch belongs to.
    pub wake_id: u64,
    /// Sequence number of the batch's first frame.
    pub first_seq: u64,
    /// Time of the first frame since the wake began.
    pub t0: f64,
    /// Frames in the batch.
    pub count: u32,
}

/// The pacing, numbering and accounting of one stream.
pub struct Pacer {
    node: Node<iox::Service>,
    pacing: Pacing,
    /// Values per frame (channels).
    frame_width: usize,
    /// Frames per batch.
    batch_frames: usize,
    stream_id: u64,
    next_seq: u64,
    next_wake: u64,
    started: Option<Instant>,
    stats: PublishStats,
    sweep: DeadNodeSweep,
}

impl Pacer {
    /// Paces batches of `batch_frames` frames of `frame_width` values each for the publishers
    /// of `node` (whose dead peers it sweeps).
    pub fn new(
        node: Node<iox::Service>,
        pacing: Pacing,
        stream_id: u64,
        frame_width: usize,
        batch_frames: usize,
    ) -> Self {
        Self {
            node,
            pacing,
            frame_width: frame_width.max(1),
            batch_frames: batch_frames.max(1),
            stream_id,
            next_seq: 0,
            next_wake: 0,
            started: None,
            stats: PublishStats::default(),
            sweep: DeadNodeSweep::default(),
        }
    }

    /// Random id of this publisher run (changes on restart).
    pub fn stream_id(&self) -> u64 {
        self.stream_id
    }

    /// Sequence number the next frame will get.
    pub fn next_seq(&self) -> u64 {
        self.next_seq
    }

    /// Totals so far.
    pub fn stats(&self) -> PublishStats {
        self.stats
    }

    /// Sleeps until `deadline`; false when a stop signal arrived (before or during the sleep).
    fn sleep_until(&self, deadline: Instant) -> bool {
        pipeline::sleep(deadline.saturating_duration_since(Instant::now()))
    }

    /// Sends one wake: `frames` interleaved at interval `dt` through `sender`, each batch
    /// written by `fill(message, stamp, values)` after `before_send()` (what else must go out
    /// first). Returns the wake id it was given and whether it went out completely.
    pub fn publish_wake<T: Channel + Default>(
        &mut self,
        sender: &mut Sender<T>,
        frames: &[f32],
        dt: f64,
        mut before_send: impl FnMut() -> Result<(), IpcError>,
        mut fill: impl FnMut(&mut T, &BatchStamp, &[f32]),
    ) -> Result<(u64, WakeOutcome), IpcError> {
        let wake_id = self.next_wake;
        self.next_wake += 1;
        self.stats.wakes += 1;
        let started = *self.started.get_or_insert_with(Instant::now);
        let wake_first_seq = self.next_seq;
        for chunk in frames.chunks(self.batch_frames * self.frame_width) {
            let n = (chunk.len() / self.frame_width) as u64;
            if let Pacing::SamplesPerSecond(rate) = self.pacing {
                // The batch is due when its last frame "happens" in wall-clock time.
                let due = (self.next_seq + n) as f64 / rate;
                if !self.sleep_until(started + Duration::from_secs_f64(due)) {
                    return Ok((wake_id, WakeOutcome::Interrupted));
                }
            } else if self.stats.batches.is_multiple_of(MAX_RATE_SIGNAL_CHECK)
                && pipeline::termination_requested()
            {
                return Ok((wake_id, WakeOutcome::Interrupted));
            }
            self.sweep.tick(&self.node);
            before_send()?;
            let stamp = BatchStamp {
                stream_id: self.stream_id,
                wake_id,
                first_seq: self.next_seq,
                t0: (self.next_seq - wake_first_seq) as f64 * dt,
                count: n as u32,
            };
            let discarded_before = sender.stats().discarded;
            let receivers = sender.send_with(|batch: &mut T| fill(batch, &stamp, chunk))?;
            self.next_seq += n;
            if self.stats.batches == 0 && self.pacing == Pacing::Max {
                // A subscriber connects to a new publisher on its next receive, which the first
                // batch's notification triggers; until then iceoryx2 cannot hold it back, and
                // what overflows the subscriber's buffer is lost. Give it time to connect.
                if !self.sleep_until(Instant::now() + MAX_RATE_CONNECT_GRACE) {
                    return Ok((wake_id, WakeOutcome::Interrupted));
                }
                self.started = Some(Instant::now());
            }
            self.account(sender.stats(), receivers, n, discarded_before);
        }
        Ok((wake_id, WakeOutcome::Complete))
    }

    /// Counts one batch of `n` frames that reached `receivers` subscribers.
    fn account(&mut self, sent: pipeline::SendStats, receivers: usize, n: u64, before: u64) {
        self.stats.sending_seconds = self.started.map_or(0.0, |s| s.elapsed().as_secs_f64());
        self.stats.samples += n;
        self.stats.batches += 1;
        let discarded = sent.discarded - before;
        self.stats.stalled_samples += discarded * n;
        self.stats.stalled_subscribers = sent.stalled_subscribers;
        // A batch discarded for its only subscriber also reached nobody: counted once, as
        // stalled.
        if receivers == 0 && discarded == 0 {
            self.stats.unheard_batches += 1;
            self.stats.unheard_samples += n;
        }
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
