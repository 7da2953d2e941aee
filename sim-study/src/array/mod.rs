//! The array study: the lateral-line classifier ([`classifier_core::array`]) trained on the
//! array envelope's draws (conventions §10) and evaluated on test wakes it never saw, beside
//! the single-sensor field library on the same wakes.
//!
//! Files, each importing only those before it: [`seeds`] (its own seeds), [`wakes`] (draws simulated, clean and noisy,
//! with their matched-filter SNR and array features), [`build`] (the library: standardized
//! features, then `unknown` rules and interval widths calibrated on validation wakes) and
//! [`evaluate`] (accuracy, localization and coverage with Wilson intervals and bins, and its
//! text table); [`probe`] is what the array studies start from.

pub mod build;
pub mod evaluate;
pub mod model;
pub mod nonwake;
pub mod probe;
pub mod seeds;
pub mod wakes;

#[cfg(test)]
mod tests {
    use super::seeds;

    /// The array seeds meet neither each other nor the single-sensor study's families.
    #[test]
    fn array_seeds_are_their_own() {
        let v = crate::seeds::VALIDATION;
        let g = crate::seeds::GATES;
        let others = [
            crate::seeds::LIBRARY,
            crate::seeds::test_seed(crate::seeds::LIBRARY),
            v.field,
            v.protocol,
            v.field_second,
            v.non_wakes,
            g.study_library,
            g.protocol,
            g.field,
            g.non_wakes,
        ];
        let mine = [
            seeds::LIBRARY,
            seeds::VALIDATION,
            seeds::TEST,
            seeds::NON_WAKE_VALIDATION,
            seeds::NON_WAKE_TEST,
            seeds::VALIDATION_SECOND,
            seeds::NON_WAKE_VALIDATION_SECOND,
            seeds::DUMP_TRAIN,
            seeds::DUMP_VALIDATION,
            seeds::MODEL_TRAINING,
        ];
        for s in mine {
            assert!(!others.contains(&s), "array seed {s} is used elsewhere");
        }
        let mut sorted = mine.to_vec();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), mine.len());
    }
}
