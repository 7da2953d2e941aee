//! # sim-study
//!
//! The accuracy study on simulated wakes, on top of [`sim_physics`]:
//!
//! - [`library_build`]: labelled wakes to a classifier-core library (features computed by the
//!   MCU code itself).
//! - [`evaluation`]: accuracy of a library on test wakes it never saw, with Wilson intervals and
//!   confusion matrices.
//! - [`envelope_study`]: accuracy against distance, strength and SNR; the rejection study.
//! - [`f64_knn`]: the f64 kNN of the examples that choose features, weights and splits.
//! - [`prototypes`]: library entries learned on a larger pool of wakes.
//! - [`nonwake`]: inputs that are no wake of the library, for the rejection study.
//! - [`report`]: the figures of `sim-publisher report`.

pub mod envelope_study;
pub mod evaluation;
pub mod f64_knn;
pub mod library_build;
pub mod nonwake;
pub mod prototypes;
pub mod report;
