//! Seeds of the array study, apart from every family of [`crate::seeds`].

/// The array library's draws (the committed default library).
pub const LIBRARY: u64 = 3_017;
/// The validation wakes the `unknown` rules and interval widths are calibrated on.
pub const VALIDATION: u64 = 3_555;
/// The test wakes of `evaluate --envelope array` and of the gate test.
pub const TEST: u64 = 3_901;
/// The array non-wake inputs the no-wake rule's thresholds are chosen on.
pub const NON_WAKE_VALIDATION: u64 = 3_556;
/// The array non-wake inputs of `evaluate --envelope array` and of the gate test.
pub const NON_WAKE_TEST: u64 = 3_902;
/// A second set of validation wakes and array non-wakes, drawn after the no-wake rule's
/// thresholds were re-chosen on [`VALIDATION`] and [`NON_WAKE_VALIDATION`], to confirm them on
/// inputs that chose nothing (never a figure of `evaluate` or a gate).
pub const VALIDATION_SECOND: u64 = 3_557;
/// The array non-wake inputs of that second validation set.
pub const NON_WAKE_VALIDATION_SECOND: u64 = 3_558;
/// The training wakes of `studies/array_dump.rs` (the model probe of `studies/array_models.py`).
pub const DUMP_TRAIN: u64 = 4_101;
/// The validation wakes of `studies/array_dump.rs`: the probe's models are scored on them.
pub const DUMP_VALIDATION: u64 = 4_102;
/// The training draws of the array's trained regime model (never a library's, validation's
/// or test's draws).
pub const MODEL_TRAINING: u64 = 4_201;
