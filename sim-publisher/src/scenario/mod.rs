//! Scenarios: a timeline of wakes (or no wake) with durations and transitions, played by
//! `sim-publisher stream --scenario FILE` (format in docs/scenarios.md).

pub mod format;
pub mod play;

pub use format::load;
pub use play::Player;
