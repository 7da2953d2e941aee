//! Publishing a lateral line over iceoryx2: the sending end of `NS/array` and `NS/layout`.
//!
//! [`ArrayPublisher`] announces the stream's channel list once ([`pipeline::ArrayLayout`], kept
//! as the layout service's history for consumers that join later), then cuts each wake's
//! interleaved frames into [`ArrayBatch`]es of [`ARRAY_BATCH_FRAMES`] frames, paced and counted
//! by the same [`Pacer`] as [`crate::publish::SamplePublisher`] for one channel.

use pipeline::{
    ARRAY_BATCH_FRAMES, ArrayBatch, ArrayLayout, IpcError, NO_LABEL, NO_SIDE, Sender, ServiceNames,
};

use crate::pacer::{BatchStamp, Pacer, Pacing, PublishStats, WakeOutcome};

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
    pacer: Pacer,
    sender: Sender<ArrayBatch>,
    layout: Sender<ArrayLayout>,
    layout_id: u64,
    channels: usize,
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
        let c = channels.len();
        Ok(Self {
            pacer: Pacer::new(node, pacing, stream_id, c, ARRAY_BATCH_FRAMES),
            sender,
            layout,
            layout_id: layout_message.layout_id,
            channels: c,
        })
    }

    /// Random id of this publisher run.
    pub fn stream_id(&self) -> u64 {
        self.pacer.stream_id()
    }

    /// Sequence number the next frame will get.
    pub fn next_seq(&self) -> u64 {
        self.pacer.next_seq()
    }

    /// Totals so far (samples count frames).
    pub fn stats(&self) -> PublishStats {
        self.pacer.stats()
    }

    /// Sends one wake: `frames` interleaved (`channels` values per frame) at interval `dt`.
    pub fn publish_wake(
        &mut self,
        frames: &[f32],
        dt: f64,
        truth: ArrayTruth,
    ) -> Result<(u64, WakeOutcome), IpcError> {
        let (layout_id, c) = (self.layout_id, self.channels);
        let layout = &self.layout;
        // A consumer that connected since the last batch gets the layout (history) now,
        // before the batch that needs it.
        let before_send = || layout.update_connections();
        let fill = |batch: &mut ArrayBatch, stamp: &BatchStamp, chunk: &[f32]| {
            batch.first_seq = stamp.first_seq;
            batch.stream_id = stamp.stream_id;
            batch.wake_id = stamp.wake_id;
            batch.layout_id = layout_id;
            batch.t0 = stamp.t0;
            batch.dt = dt as f32;
            batch.count = stamp.count;
            batch.channels = c as u32;
            batch.truth = truth.label;
            batch.truth_side = truth.side;
            batch.truth_h = truth.h;
            batch.truth_yaw = truth.yaw;
            batch.truth_strength = truth.strength;
            batch.samples[..chunk.len()].copy_from_slice(chunk);
            batch.sent_ns = pipeline::monotonic_ns();
        };
        self.pacer
            .publish_wake(&mut self.sender, frames, dt, before_send, fill)
    }
}
