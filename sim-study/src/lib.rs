//! # sim-study
//!
//! The accuracy study on simulated wakes, on top of [`sim_physics`]:
//!
//! - [`library_build`]: labelled wakes to a classifier-core library (features computed by the
//!   MCU code itself).
//! - [`evaluation`]: accuracy of a library on test wakes it never saw, with Wilson intervals and
//!   confusion matrices.
//! - [`report`]: the figures of `sim-publisher report`.

pub mod evaluation;
pub mod library_build;
pub mod report;
