//! Layer 1: labelled wakes simulated and feature-extracted ([`sample::Sample`]), how many of
//! each label a library takes ([`counts`]), and the CSV of a library's samples.

pub mod counts;
pub mod csv;
pub mod error;
pub mod sample;
pub mod simulate;
