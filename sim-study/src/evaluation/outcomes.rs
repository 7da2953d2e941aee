//! Test wakes classified by classifier-core, and whether an answer is right.

use classifier_core::classify::{Classification, classify};
use classifier_core::library::Table;
use rayon::prelude::*;

use super::error::EvalError;
use crate::samples::sample::Sample;

/// Whether a test wake's answer is its label (a rejected or unfitted wake is wrong).
pub fn is_correct(test: &Sample, c: Option<&Classification>) -> bool {
    c.and_then(Classification::answer) == Some(test.label)
}

/// Classifies `tests` against `table` at `k`; a failed extraction is `None`.
pub fn classify_all<'s>(
    table: &Table<'_>,
    tests: &'s [Sample],
    k: usize,
) -> Result<Vec<(&'s Sample, Option<Classification>)>, EvalError> {
    tests
        .par_iter()
        .map(|t| match &t.extraction {
            Ok(ex) => classify(table, ex, k)
                .map(|c| (t, Some(c)))
                .map_err(EvalError::Classify),
            Err(_) => Ok((t, None)),
        })
        .collect()
}
