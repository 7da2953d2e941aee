//! The array study: the lateral-line classifier ([`classifier_core::array`]) trained on the
//! array envelope's draws (conventions §10) and evaluated on test wakes it never saw, beside
//! the single-sensor field library on the same wakes.
//!
//! Files, each importing only those before it: [`wakes`] (draws simulated, clean and noisy,
//! with their matched-filter SNR and array features), [`build`] (the library: standardized
//! features, then `unknown` rules and interval widths calibrated on validation wakes) and
//! [`evaluate`] (accuracy, localization and coverage with Wilson intervals and bins, and its
//! text table).

pub mod build;
pub mod evaluate;
pub mod wakes;

/// Seeds of the array study, apart from every family of [`crate::seeds`].
pub mod seeds {
    /// The array library's draws (the committed default library).
    pub const LIBRARY: u64 = 3_017;
    /// The validation wakes the `unknown` rules and interval widths are calibrated on.
    pub const VALIDATION: u64 = 3_555;
    /// The test wakes of `evaluate --envelope array` and of the gate test.
    pub const TEST: u64 = 3_901;
}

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
        let mine = [seeds::LIBRARY, seeds::VALIDATION, seeds::TEST];
        for s in mine {
            assert!(!others.contains(&s), "array seed {s} is used elsewhere");
        }
        assert!(mine[0] != mine[1] && mine[1] != mine[2] && mine[0] != mine[2]);
    }
}
