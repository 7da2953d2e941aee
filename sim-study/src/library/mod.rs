//! Layers 2 to 4: samples to a classifier-core library.
//!
//! - [`entries`]: drawn or learned entries, and the answer rules that follow.
//! - [`storage`], [`calibration`]: a field library's i8 rows and its `unknown` rule.
//! - [`assembly`]: samples to a library in memory ([`assembly::AssembledLibrary`]).
//! - [`editing`]: Wilson editing of a pool (a selection study's alternative).
//! - [`prototypes`]: entries learned on a larger pool of wakes.
//! - [`build`]: what `build-library` makes, from one [`build::BuildSpec`].

pub mod assembly;
pub mod build;
pub mod calibration;
pub mod editing;
pub mod entries;
pub mod prototypes;
pub mod storage;
