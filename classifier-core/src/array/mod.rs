//! Array mode: a window of C channels of a lateral line (up to
//! [`ARRAY_MAX_CHANNELS`](crate::config::ARRAY_MAX_CHANNELS)) to a regime label or `unknown`,
//! with the wake's side, distance h, yaw and strength, each with a nominal 90% interval.
//!
//! One concept per file, each importing only those before it:
//! - [`window`]: the channels decimated on ingest (block averages), sliding, with what the
//!   health checks need gathered per block;
//! - [`health`]: dead, stuck (non-finite) and saturated channels, named and left out;
//! - [`demod`]: every channel's fundamental and second harmonic on decimated blocks;
//! - [`spectrum`]: the 512-point spectrum of a decimated channel;
//! - [`lead`]: the lead channel's regime (field) features from its decimated series;
//! - [`header`]: the channels a library was built for, its rules, and an entry's truth;
//! - [`table`]: the library file (format version [`ARRAY_FORMAT_VERSION`], the single-sensor
//!   frame), validated once and read in place;
//! - [`features`]: the array feature vector (the lead channel's field features, per-channel
//!   amplitudes, cross-channel phase lags);
//! - [`knn`]: the nearest entries over the features the window has;
//! - [`model`]: the trained regime model (label and confidence), read in place;
//! - [`estimate`]: median and widened range of the neighbours' values;
//! - [`reject`]: the no-wake rule (does the signal travel along the body as a wake's?);
//! - [`classify`](mod@classify): the vote, `unknown`, and the estimates;
//! - `host` (with `std`): full-rate channels fed through a reused window, the host's form;
//! - [`default`]: the committed library of the default lateral line.
//!
//! The single-sensor path ([`crate::classify`]) is unchanged: an array library is a different
//! format version, so neither reader takes the other's file.

pub mod classify;
pub mod default;
pub mod demod;
pub mod estimate;
pub mod features;
pub mod header;
pub mod health;
#[cfg(any(test, feature = "std"))]
pub mod host;
pub mod knn;
pub mod lead;
pub mod model;
pub mod reject;
pub mod spectrum;
pub mod table;
pub mod window;

pub use classify::{ArrayClassification, classify_array_window, decide};
pub use estimate::Estimate;
pub use features::{ArrayFeatureError, ArrayFeatures, ArrayScratch, window_features};
pub use header::{
    ArrayChannel, ArrayHeader, ArrayTarget, TARGET_BYTES, WakeSide, array_dim, mirror_map,
};
pub use health::Fault;
#[cfg(any(test, feature = "std"))]
pub use host::{HostArrayScratch, array_features, classify_array};
pub use table::{ARRAY_FORMAT_VERSION, ArrayTable};
#[cfg(any(test, feature = "std"))]
pub use table::{encode_array, encode_array_full, encode_array_with_models};
pub use window::{ArrayWindow, ArrayWindowError};

#[cfg(test)]
mod tests;
