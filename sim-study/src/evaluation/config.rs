//! What to evaluate: the table's shape, the populations, the seeds and the default setting.

use classifier_core::features::FeatureSet;
use serde::Serialize;
use sim_physics::dataset::Envelope;

use super::error::EvalError;

/// What to evaluate.
#[derive(Clone, Debug, Serialize)]
pub struct EvaluationConfig {
    /// Feature set (paper or enhanced).
    pub set: FeatureSet,
    /// Population of the library wakes.
    pub envelope: Envelope,
    /// Population of the test wakes (usually `envelope`; another one measures a library outside
    /// the population it was built from, e.g. the field library on protocol wakes).
    pub test_envelope: Envelope,
    /// Sensor position x/c of library and tests.
    pub sensor_x: f64,
    /// Fixed SNRs (dB) at which the test wakes are re-noised and classified again (default
    /// setting only); empty for none.
    pub snr_sweep: Vec<f64>,
    /// Non-wake inputs per kind for the rejection study (default setting); 0 for none.
    pub non_wakes_per_kind: usize,
    /// Test wakes (a multiple of 5: equal split over the regimes).
    pub tests: usize,
    /// Values of k (rows).
    pub ks: Vec<usize>,
    /// Library sizes, all regimes together (multiples of 5; columns).
    pub sizes: Vec<usize>,
    /// Library seed.
    pub seed: u64,
    /// Test seed (must differ from `seed`).
    pub test_seed: u64,
    /// The default setting: confusion matrix, sign rule and separatrix study are reported here.
    pub default_k: usize,
    /// Library size of the default setting.
    pub default_size: usize,
}

impl EvaluationConfig {
    /// Checks the table shape; errors say what to change.
    pub fn validate(&self) -> Result<(), EvalError> {
        let bad = |m: String| Err(EvalError::Config(m));
        if self.tests == 0 || !self.tests.is_multiple_of(5) {
            return bad(format!(
                "--tests {} must be a positive multiple of 5 (equal split over five regimes)",
                self.tests
            ));
        }
        if self.ks.is_empty() || self.sizes.is_empty() {
            return bad("--k and --sizes need at least one value each".into());
        }
        if let Some(&k) = self
            .ks
            .iter()
            .find(|&&k| k == 0 || k > classifier_core::config::K_MAX)
        {
            return bad(format!(
                "k = {k} is outside 1..={}",
                classifier_core::config::K_MAX
            ));
        }
        if let Some(&s) = self.sizes.iter().find(|&&s| s == 0 || !s.is_multiple_of(5)) {
            return bad(format!(
                "library size {s} must be a positive multiple of 5 (equal split over five regimes)"
            ));
        }
        if self.seed == self.test_seed {
            return bad("the test seed must differ from the library seed".into());
        }
        if !self.ks.contains(&self.default_k) || !self.sizes.contains(&self.default_size) {
            return bad(format!(
                "the default setting k = {}, size = {} must be one of the table's cells",
                self.default_k, self.default_size
            ));
        }
        Ok(())
    }

    /// Largest library size.
    pub fn max_size(&self) -> usize {
        self.sizes.iter().copied().max().unwrap_or(0)
    }
}
