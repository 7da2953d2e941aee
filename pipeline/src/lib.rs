//! # pipeline
//!
//! What the three host processes of the live pipeline share: the one message type of each
//! iceoryx2 channel, how services are named and configured, the waiting and loss policy of the
//! ports, loss accounting on sequence-numbered streams, the clock, timing percentiles, and the
//! command-line conventions of the binaries: their bounded inputs ([`input`]) and atomic
//! outputs ([`output`]), the stop signals ([`stop`]) and the healing of a domain after crashes
//! ([`heal`]).
//!
//! ```text
//!  sim-publisher stream ──SampleBatch──▶ classifier run ──ClassificationResult──▶ inspector
//!            └──────────────────SampleBatch (display, latency baseline)─────────────▲
//! ```
//!
//! A lateral line (many channels) streams [`array::ArrayBatch`]es on `NS/array` instead, its
//! channel list announced once per stream on `NS/layout`; the classifier answers each window
//! with the same [`messages::ClassificationResult`] and, just before it, an
//! [`array::ArrayEstimate`] on `NS/wake` (where the wake is).
//!
//! Timestamps are `CLOCK_MONOTONIC` nanoseconds ([`clock::monotonic_ns`]), comparable between
//! processes on one machine: the latency of a window is "result received" minus
//! [`messages::ClassificationResult::last_sample_sent_ns`].

pub mod accounting;
pub mod array;
pub mod cli;
pub mod clock;
pub mod heal;
pub mod input;
pub mod ipc_error;
pub mod messages;
pub mod output;
pub mod percentiles;
pub mod ports;
pub mod service;
pub mod stop;
pub mod wait;

pub use accounting::{Continuity, GapCounter, WindowCounter};
pub use array::{
    ARRAY_BATCH_FRAMES, ArrayBatch, ArrayEstimate, ArrayLayout, Interval, LayoutError, NO_SIDE,
    layout_id,
};
pub use clock::{monotonic_ns, run_id};
pub use messages::{
    BATCH_CAPACITY, ClassificationResult, NO_LABEL, SPECTRUM_BINS, SampleBatch, TRACK_STATES,
    TRACK_UNKNOWN, TrackState, status,
};
pub use percentiles::Percentiles;
pub use ports::{
    Channel, RECEIVE_DEADLINE, Receiver, STALL_LIMIT, SUBSCRIBER_BUFFER, SendStats, Sender,
};
pub use service::{
    DEFAULT_NAMESPACE, DeadNodeSweep, IOX2_PREFIX_ENV, IoxService, IpcError, ServiceNames,
    create_node, iox_words, iox2_config, iox2_prefix, set_iox2_prefix, sleep,
    termination_requested,
};
pub use wait::{WaitArgs, WaitKind, WaitStrategy, Waitable, Wake, wait_loop};
