//! Compile-time capacities and paper-mode constants (SPEC sections 1 and 8).
//!
//! Everything that sizes a buffer lives here so that the RAM footprint of a firmware build can be
//! read off one file.

/// Samples in one observation window (SPEC section 1): 40.96 time units at `DT`.
pub const WINDOW_LEN: usize = 4096;
/// Sampling interval of the sensor, convective time units.
pub const DT: f32 = 0.01;
/// Upper end of the Gaussian fit band, `0 < f <= F_MAX` (SPEC section 8).
pub const F_MAX: f32 = 5.0;
/// Largest `k` a kNN query may ask for.
pub const K_MAX: usize = 15;
/// Largest feature-vector length of any feature set.
pub const MAX_FEATURES: usize = 16;
