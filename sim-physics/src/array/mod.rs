//! Arrays of sensors on both flanks, and wakes seen from anywhere (conventions §10).
//!
//! - [`geometry`]: the wake's side (below or above, a mirror in the chord line) and its yaw
//!   about the mid-chord point, with the rule that keeps it clear of the body.
//! - [`channel`]: velocity channels `u:X:SIDE`, canal pressure channels `p:X1:X2:SIDE`, channel
//!   lists and the default [`channel::LATERAL_LINE`].
//! - [`model`]: [`ArrayModel`], every channel as a precomputed functional of the wake velocity
//!   and its exact time derivative at the collocation points, all channels sharing one kernel
//!   evaluation per instant.
//! - [`noise`]: the sensor noise floor of the array envelope and the matched-filter SNR.
//! - [`envelope`]: the array envelope's draws and its dataset file.

pub mod channel;
pub mod envelope;
pub mod geometry;
pub mod model;
pub mod noise;

pub use channel::{Channel, ChannelError, ChannelList, LATERAL_LINE};
pub use geometry::{Geometry, GeometryError, WakeSide};
pub use model::{ArrayError, ArrayModel, ArraySignal};
