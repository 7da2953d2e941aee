//! What `build-library` makes: a library simulated, learned if its entries are, and assembled.

use classifier_core::features::FeatureSet;
use sim_physics::dataset::Envelope;
use sim_physics::signal::SensorModel;

use super::assembly::{AssembledLibrary, assemble};
use super::entries::Entries;
use super::prototypes;
use crate::progress::Progress;
use crate::samples::counts::{regime_counts, take_counts};
use crate::samples::error::BuildError;
use crate::samples::sample::Sample;
use crate::samples::simulate::extract_counts;
use crate::seeds;

/// Entries per regime of the committed field library.
pub const FIELD_PER_REGIME: usize = 400;

/// The committed default libraries: (file in `classifier-core/data/`, feature set, envelope,
/// entries per regime), all with [`seeds::LIBRARY`]. Each is made by one command,
/// `sim-publisher build-library --per-regime N --seed 2017 --mode MODE --envelope ENV --out classifier-core/data/FILE`,
/// and `tests/evaluation_default_library.rs` regenerates them and checks the bytes.
pub const DEFAULT_LIBRARIES: [(&str, FeatureSet, Envelope, usize); 3] = [
    ("paper.lib", FeatureSet::Paper, Envelope::Paper, 26),
    ("enhanced.lib", FeatureSet::Enhanced, Envelope::Paper, 200),
    (
        "field.lib",
        FeatureSet::Field,
        Envelope::Field,
        FIELD_PER_REGIME,
    ),
];

/// What library to build.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BuildSpec {
    /// Wake population the entries are drawn from.
    pub envelope: Envelope,
    /// Entries per regime on average: the library has `5 per_regime` entries, split over the
    /// regimes by [`regime_counts`] (equally, except for a field library).
    pub per_regime: usize,
    /// Seed of the draw.
    pub seed: u64,
    /// Feature set.
    pub set: FeatureSet,
    /// The entries as drawn or learned; [`BuildSpec::new`] takes what [`Entries::of`] says.
    pub entries: Entries,
}

impl BuildSpec {
    /// The library `build-library` writes for these settings.
    pub fn new(envelope: Envelope, per_regime: usize, seed: u64, set: FeatureSet) -> Self {
        BuildSpec {
            envelope,
            per_regime,
            seed,
            set,
            entries: Entries::of(set, envelope),
        }
    }

    /// The committed default library `(file, set, envelope, per_regime)` of
    /// [`DEFAULT_LIBRARIES`], drawn with [`seeds::LIBRARY`].
    pub fn committed(
        &(_, set, envelope, per_regime): &(&str, FeatureSet, Envelope, usize),
    ) -> Self {
        BuildSpec::new(envelope, per_regime, seeds::LIBRARY, set)
    }

    /// The same library with the entries as drawn, never learned: the library the selection
    /// studies of features, weights and rejection measured with, before entries were learned.
    pub fn drawn(self) -> Self {
        BuildSpec {
            entries: Entries::Drawn,
            ..self
        }
    }
}

/// Everything `build-library` produces.
#[derive(Clone, Debug)]
pub struct BuiltLibrary {
    /// The library.
    pub library: AssembledLibrary,
    /// The entries with their wake parameters, in library order.
    pub samples: Vec<Sample>,
}

/// Simulates and assembles the library of `spec` for the sensor of `model`.
pub fn build(
    model: &SensorModel,
    spec: &BuildSpec,
    progress: &Progress,
) -> Result<BuiltLibrary, BuildError> {
    let BuildSpec {
        envelope,
        per_regime,
        seed,
        set,
        entries,
    } = *spec;
    let size = 5 * per_regime;
    let pool_counts = regime_counts(set, entries.pool_size(size));
    let pool = extract_counts(model, envelope, pool_counts, seed, set, progress)?;
    let mut samples = take_counts(&pool, regime_counts(set, size));
    if entries == Entries::Learned {
        let extras = prototypes::simulate_extras(model, size, seed, progress)?;
        let training = extras.for_size(&pool, size);
        let learning = prototypes::field_learning(seed);
        samples = prototypes::learned_entries(&samples, &training, learning, progress);
    }
    let library = assemble(&samples, set, model.config().sensor_x, entries);
    let samples = library
        .sources
        .iter()
        .map(|&i| samples[i].clone())
        .collect();
    Ok(BuiltLibrary { library, samples })
}
