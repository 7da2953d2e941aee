//! The validation sets the selection studies (`sim-study/studies/`) score their candidates on,
//! simulated one way for all of them so their figures are comparable. Seeds:
//! [`seeds::VALIDATION`], never a test set's.

use classifier_core::features::FeatureSet;
use sim_physics::dataset::{Envelope, envelope_draws};
use sim_physics::signal::SensorModel;

use crate::nonwake::{NonWake, NonWakeKind, non_wakes};
use crate::progress::Progress;
use crate::samples::error::BuildError;
use crate::samples::sample::Sample;
use crate::samples::simulate::simulate_and_extract;
use crate::seeds::{self, VALIDATION};

/// Wakes per regime of each validation set.
pub const PER_REGIME: usize = 200;
/// Non-wake inputs per kind.
pub const NON_WAKES_PER_KIND: usize = 50;
/// SNR of the re-noised second field set, dB: below the field envelope's 15 dB.
pub const LOW_SNR_DB: f64 = 5.0;

/// The validation inputs, field features.
#[derive(Clone, Debug)]
pub struct ValidationSets {
    /// Field wakes ([`seeds::ValidationSeeds::field`]).
    pub field: Vec<Sample>,
    /// Field wakes of the second seed ([`seeds::ValidationSeeds::field_second`]).
    pub field_second: Vec<Sample>,
    /// The second seed's draws re-noised at [`LOW_SNR_DB`].
    pub field_low_snr: Vec<Sample>,
    /// Protocol wakes ([`seeds::ValidationSeeds::protocol`]).
    pub protocol: Vec<Sample>,
    /// Non-wake inputs without the 2P `other` wakes (which are wakes).
    pub non_wakes: Vec<NonWake>,
}

impl ValidationSets {
    /// Simulates every set.
    pub fn simulate(model: &SensorModel, progress: &Progress) -> Result<Self, BuildError> {
        let sim = |envelope, seed| {
            let draws = envelope_draws(envelope, PER_REGIME, seed);
            simulate_and_extract(model, &draws, 0, FeatureSet::Field, progress)
        };
        let noisy: Vec<_> = envelope_draws(Envelope::Field, PER_REGIME, VALIDATION.field_second)
            .iter()
            .map(|d| d.with_snr(LOW_SNR_DB))
            .collect();
        Ok(ValidationSets {
            field: sim(Envelope::Field, VALIDATION.field)?,
            field_second: sim(Envelope::Field, VALIDATION.field_second)?,
            field_low_snr: simulate_and_extract(model, &noisy, 0, FeatureSet::Field, progress)?,
            protocol: sim(Envelope::Paper, VALIDATION.protocol)?,
            non_wakes: non_wakes(
                model,
                NON_WAKES_PER_KIND,
                seeds::VALIDATION.non_wakes,
                FeatureSet::Field,
            )
            .into_iter()
            .filter(|n| n.kind != NonWakeKind::Other2P)
            .collect(),
        })
    }
}
