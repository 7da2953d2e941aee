//! Publishing sensor samples over iceoryx2: the sending end of `lateral-line/samples`.
//!
//! [`SamplePublisher`] cuts each wake's signal into [`SampleBatch`]es of
//! [`BATCH_CAPACITY`] samples, stamps the monotonic send time, and leaves numbering, pacing
//! and counting to its [`Pacer`] (shared with the lateral line's publisher). Message layout,
//! buffer sizes and the loss policy live in [`pipeline`], shared with the receivers.

use classifier_core::WakeLabel;
use pipeline::{BATCH_CAPACITY, IpcError, NO_LABEL, SampleBatch, Sender, ServiceNames};

use crate::pacer::Pacer;
pub use crate::pacer::{Pacing, PublishStats, WakeOutcome};

/// The sending end of the sample stream.
pub struct SamplePublisher {
    pacer: Pacer,
    sender: Sender<SampleBatch>,
}

impl SamplePublisher {
    /// Creates the node `ll-stream` and a publisher on `names.samples()`.
    pub fn new(names: &ServiceNames, pacing: Pacing) -> Result<Self, IpcError> {
        let node = pipeline::create_node("ll-stream")?;
        let sender = Sender::open(&node, names)?;
        Ok(Self {
            pacer: Pacer::new(node, pacing, pipeline::run_id(), 1, BATCH_CAPACITY),
            sender,
        })
    }

    /// Random id of this publisher run (changes on restart).
    pub fn stream_id(&self) -> u64 {
        self.pacer.stream_id()
    }

    /// Sequence number the next sample will get.
    pub fn next_seq(&self) -> u64 {
        self.pacer.next_seq()
    }

    /// Totals so far.
    pub fn stats(&self) -> PublishStats {
        self.pacer.stats()
    }

    /// Sends one wake: `samples` at interval `dt`, true label `truth`. Returns the wake id it
    /// was given and whether it went out completely.
    pub fn publish_wake(
        &mut self,
        samples: &[f32],
        dt: f64,
        truth: Option<WakeLabel>,
    ) -> Result<(u64, WakeOutcome), IpcError> {
        let fill = |batch: &mut SampleBatch, stamp: &crate::pacer::BatchStamp, chunk: &[f32]| {
            batch.first_seq = stamp.first_seq;
            batch.stream_id = stamp.stream_id;
            batch.wake_id = stamp.wake_id;
            batch.t0 = stamp.t0;
            batch.dt = dt as f32;
            batch.count = stamp.count;
            batch.truth = truth.map_or(NO_LABEL, WakeLabel::to_u8);
            batch.samples[..chunk.len()].copy_from_slice(chunk);
            // Stamped last, as close to the hand-over as possible.
            batch.sent_ns = pipeline::monotonic_ns();
        };
        self.pacer
            .publish_wake(&mut self.sender, samples, dt, || Ok(()), fill)
    }
}
