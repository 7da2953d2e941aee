//! The seeds of the study, named once.
//!
//! Three families that must never meet: the library's draw ([`LIBRARY`]), the validation sets
//! the studies in `sim-study/studies/` chose features, weights, thresholds and the learning on
//! ([`VALIDATION`]), and the test sets that report accuracy ([`test_seed`], the gates'
//! [`GATES`]). A figure measured on a seed that also chose a parameter would flatter it.

/// Protocol seed of the committed default libraries and of `evaluate` unless `--seed` is given.
/// Using the same seed means the study's largest library cell *is* the committed library.
pub const LIBRARY: u64 = 2017;

/// The validation sets of the selection studies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ValidationSeeds {
    /// Field-envelope wakes.
    pub field: u64,
    /// Protocol wakes.
    pub protocol: u64,
    /// A second set of field wakes, also re-noised at 5 dB.
    pub field_second: u64,
    /// Non-wake inputs of the rejection study.
    pub non_wakes: u64,
}

/// The seeds every selection study validates on; no test set or gate uses them.
pub const VALIDATION: ValidationSeeds = ValidationSeeds {
    field: 555,
    protocol: 556,
    field_second: 557,
    non_wakes: 556,
};

/// The seeds of the accuracy gates in `sim-study/tests`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GateSeeds {
    /// Library of the reduced enhanced-mode study.
    pub study_library: u64,
    /// Protocol test wakes of the shipped libraries.
    pub protocol: u64,
    /// Field test wakes of the shipped field library.
    pub field: u64,
    /// Non-wake inputs of the shipped field library's rejection.
    pub non_wakes: u64,
}

/// Gate seeds: distinct from [`LIBRARY`], from [`VALIDATION`] and from the study's
/// [`test_seed`] of the library seed.
pub const GATES: GateSeeds = GateSeeds {
    study_library: 4242,
    protocol: 9_001,
    field: 9_002,
    non_wakes: 9_003,
};

/// The test-wake seed of a study whose library is drawn with `library_seed`: a fixed,
/// documented offset, so tests never coincide with library wakes.
pub const fn test_seed(library_seed: u64) -> u64 {
    library_seed.wrapping_add(1_000_000)
}

/// The seed of the non-wake inputs of a study with test seed `test_seed`: derived from it, so
/// they change with it.
pub const fn non_wake_seed(test_seed: u64) -> u64 {
    test_seed.wrapping_add(7_000_000)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// No family shares a seed with another: a shared seed would let a test set score a choice
    /// made on it.
    #[test]
    fn seed_families_are_disjoint() {
        let v = VALIDATION;
        let g = GATES;
        let chosen_on = [v.field, v.protocol, v.field_second, v.non_wakes, LIBRARY];
        let tested_on = [
            test_seed(LIBRARY),
            non_wake_seed(test_seed(LIBRARY)),
            g.study_library,
            test_seed(g.study_library),
            g.protocol,
            g.field,
            g.non_wakes,
        ];
        for t in tested_on {
            assert!(!chosen_on.contains(&t), "seed {t} both chose and tests");
        }
        let mut sorted = tested_on.to_vec();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), tested_on.len(), "two test sets share a seed");
    }
}
