//! Layer 5: accuracy of a library on test wakes it never saw (conventions §7), over `k` and
//! library size, with Wilson intervals, confusion matrices, and for the field envelope the
//! accuracy against distance, strength and SNR and the rejection study.
//!
//! The model, bottom up: [`config`] (what to evaluate) and [`error`]; [`simulate`] (the wakes of
//! a whole table, once); [`outcomes`] (classified test wakes); the studies of the default
//! setting ([`table`], [`confusion`], [`separatrix`], [`envelope`], [`rejection`]); [`model`]
//! ([`model::Evaluation`], everything `sim-publisher evaluate` prints, as one JSON document);
//! [`run`] (the study itself). [`render`] prints the model for people.

pub mod config;
pub mod confusion;
pub mod envelope;
pub mod error;
pub mod model;
pub mod outcomes;
pub mod rejection;
pub mod render;
pub mod run;
pub mod separatrix;
pub mod simulate;
pub mod table;
