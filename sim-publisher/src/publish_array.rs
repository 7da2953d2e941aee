//! Publishing a lateral line over iceoryx2: the sending end of `NS/array` and `NS/layout`.
//!
//! [`ArrayPublisher`] announces the stream's channel list once ([`pipeline::ArrayLayout`], kept
//! as the layout service's history for consumers that join later), then cuts each wake's
//! interleaved frames into [`ArrayBatch`]es of [`ARRAY_BATCH_FRAMES`] frames, paced and counted
//! exactly as [`crate::publish::SamplePublisher`] does for one channel.

use std::time::{Duration, Instant};

use iceoryx2::prelude::{Node, ipc as iox};
use pipeline::{
    ARRAY_BATCH_FRAMES, ArrayBatch, ArrayLayout, DeadNodeSweep, IpcError, NO_LABEL, NO_SIDE,
    Sender, ServiceNames,
};

use crate::publish::{Pacing, PublishStats, WakeOutcome};

/// Batches between two looks for a stop at `--max-rate` (as the single-sensor publisher).
const MAX_RATE_SIGNAL_CHECK: u64 = 64;
/// Pause after the first batch at `--max-rate` so subscribers connect (as for one channel).
const MAX_RATE_CONNECT_GRACE: Duration = Duration::from_millis(200);

/// What is true about one wake of the stream (travels with its frames).
#[derive(Debug, Clone, Copy)]
pub struct ArrayTruth {
    /// Regime ([`classifier_core::WakeLabel`] byte or [`NO_LABEL`]).
    pub label: u8,
    /// Side ([`classifier_core::array::WakeSide`] byte or [`NO_SIDE`]).
    pub side: u8,
    /// h / L.
    pub h: f32,
    /// Yaw, degrees.
    pub yaw: f32,
    /// `|Gamma|` (2S) or `S` (2P).
    pub strength: f32,
}

impl ArrayTruth {
    /// Nothing known.
    pub const NONE: Self = Self {
        label: NO_LABEL,
        side: NO_SIDE,
        h: f32::NAN,
        yaw: f32::NAN,
        strength: f32::NAN,
    };
}

/// The sending end of an array stream.
pub struct ArrayPublisher {
    node: Node<iox::Service>,
    sender: Sender<ArrayBatch>,
    layout: Sender<ArrayLayout>,
    layout_id: u64,
    channels: usize,
    pacing: Pacing,
    stream_id: u64,
    next_seq: u64,
    next_wake: u64,
    started: Option<Instant>,
    stats: PublishStats,
    sweep: DeadNodeSweep,
}

impl ArrayPublisher {
    /// Creates the node `ll-stream`, the publishers on `NS/array` and `NS/layout`, and
    /// announces `names`.
    pub fn new(names: &ServiceNames, channels: &[String], pacing: Pacing) -> anyhow::Result<Self> {
        let stream_id = pipeline::run_id();
        let layout_message = ArrayLayout::new(stream_id, channels)?;
        let node = pipeline::create_node("ll-stream")?;
        let sender = Sender::open(&node, names)?;
        let mut layout = Sender::open(&node, names)?;
        layout.send(&layout_message)?;
        Ok(Self {
            node,
            sender,
            layout,
            layout_id: layout_message.layout_id,
            channels: channels.len(),
            pacing,
            stream_id,
            next_seq: 0,
            next_wake: 0,
            started: None,
            stats: PublishStats::default(),
            sweep: DeadNodeSweep::default(),
        })
    }

    /// Random id of this publisher run.
    pub fn stream_id(&self) -> u64 {
        self.stream_id
    }

    /// Sequence number the next frame will get.
    pub fn next_seq(&self) -> u64 {
        self.next_seq
    }

    /// Totals so far (samples count frames).
    pub fn stats(&self) -> PublishStats {
        self.stats
    }

    fn sleep_until(&self, deadline: Instant) -> bool {
        pipeline::sleep(deadline.saturating_duration_since(Instant::now()))
    }

    /// Sends one wake: `frames` interleaved (`channels` values per frame) at interval `dt`.
    pub fn publish_wake(
        &mut self,
        frames: &[f32],
        dt: f64,
        truth: ArrayTruth,
    ) -> Result<(u64, WakeOutcome), IpcError> {
        let wake_id = self.next_wake;
        self.next_wake += 1;
        self.stats.wakes += 1;
        let started = *self.started.get_or_insert_with(Instant::now);
        let wake_first_seq = self.next_seq;
        let c = self.channels;
        for chunk in frames.chunks(ARRAY_BATCH_FRAMES * c) {
            let n = (chunk.len() / c) as u64;
            if let Pacing::SamplesPerSecond(rate) = self.pacing {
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
            // A consumer that connected since the last batch gets the layout (history) now,
            // before the batch that needs it.
            self.layout.update_connections()?;
            let first_seq = self.next_seq;
            let discarded_before = self.sender.stats().discarded;
            let (stream_id, layout_id) = (self.stream_id, self.layout_id);
            let receivers = self.sender.send_with(|batch: &mut ArrayBatch| {
                batch.first_seq = first_seq;
                batch.stream_id = stream_id;
                batch.wake_id = wake_id;
                batch.layout_id = layout_id;
                batch.t0 = (first_seq - wake_first_seq) as f64 * dt;
                batch.dt = dt as f32;
                batch.count = n as u32;
                batch.channels = c as u32;
                batch.truth = truth.label;
                batch.truth_side = truth.side;
                batch.truth_h = truth.h;
                batch.truth_yaw = truth.yaw;
                batch.truth_strength = truth.strength;
                batch.samples[..chunk.len()].copy_from_slice(chunk);
                batch.sent_ns = pipeline::monotonic_ns();
            })?;
            self.next_seq += n;
            if self.stats.batches == 0 && self.pacing == Pacing::Max {
                if !self.sleep_until(Instant::now() + MAX_RATE_CONNECT_GRACE) {
                    return Ok((wake_id, WakeOutcome::Interrupted));
                }
                self.started = Some(Instant::now());
            }
            self.account(receivers, n, discarded_before);
        }
        Ok((wake_id, WakeOutcome::Complete))
    }

    /// Counts one batch of `n` frames that reached `receivers` subscribers.
    fn account(&mut self, receivers: usize, n: u64, discarded_before: u64) {
        self.stats.sending_seconds = self.started.map_or(0.0, |s| s.elapsed().as_secs_f64());
        self.stats.samples += n;
        self.stats.batches += 1;
        let sent = self.sender.stats();
        let discarded = sent.discarded - discarded_before;
        self.stats.stalled_samples += discarded * n;
        self.stats.stalled_subscribers = sent.stalled_subscribers;
        if receivers == 0 && discarded == 0 {
            self.stats.unheard_batches += 1;
            self.stats.unheard_samples += n;
        }
    }
}
