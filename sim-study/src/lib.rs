//! # sim-study
//!
//! The accuracy study on simulated wakes, on top of [`sim_physics`]. Layers, bottom up; each
//! file imports only from the layers below it (and from siblings of its own folder below it):
//!
//! 0. Foundations: [`seeds`] (the library, validation and test seeds, named once),
//!    [`statistics`] (Wilson intervals, percentages), [`progress`] (the bars of long work).
//! 1. [`samples`]: labelled wakes simulated and feature-extracted by classifier-core's own
//!    code; [`nonwake`]: inputs that are no wake, for the rejection study; [`f64_knn`]: the f64
//!    kNN of the selection studies; [`validation`]: the sets they score candidates on.
//! 2. to 4. [`library`]: samples to a classifier-core library (assembly, storage, calibration),
//!    entries learned on a larger pool (prototypes), and what `build-library` makes (build).
//! 5. [`evaluation`]: accuracy of a library on test wakes it never saw (the model, and its
//!    rendering as text).
//! 5. [`array`]: the lateral-line classifier's library and evaluation (its own seeds).
//! 6. [`sensors`]: how many sensors, which kind and where (`sim-publisher sensors`).
//! 7. [`report`]: the figures of `sim-publisher report` (and of `sensors`).
//!
//! The studies that chose features, weights and thresholds are in `sim-study/studies/`
//! (index: `studies/README.md`); `examples/` teach the API.

pub mod progress;
pub mod seeds;
pub mod statistics;

pub mod f64_knn;
pub mod nonwake;
pub mod samples;
pub mod validation;

pub mod library;

pub mod evaluation;

pub mod array;

pub mod sensors;

pub mod report;
