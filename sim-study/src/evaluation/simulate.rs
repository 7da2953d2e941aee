//! The wakes of a whole table, simulated and feature-extracted once.
//!
//! One library of the largest requested size (seed `config.seed`) and the test wakes (seed
//! `config.test_seed`) are simulated **once**; every cell of the `k x size` table then uses the
//! first entries of each regime and the same test wakes. Reusing realizations keeps the whole
//! table at the cost of one simulation pass, and makes cells comparable: a larger library is a
//! superset of a smaller one, exactly as if the library had been grown.

use std::time::Instant;

use sim_physics::dataset::envelope_draws;
use sim_physics::signal::SensorModel;

use super::config::EvaluationConfig;
use super::error::EvalError;
use crate::library::entries::Entries;
use crate::library::prototypes::{self, TrainingExtras};
use crate::nonwake::{self, NonWake};
use crate::progress::Progress;
use crate::samples::counts::regime_counts;
use crate::samples::sample::Sample;
use crate::samples::simulate::{extract_counts, simulate_and_extract};
use crate::seeds::non_wake_seed;

/// Library and test wakes, simulated and feature-extracted once for a whole table.
#[derive(Clone, Debug)]
pub struct Simulated {
    /// The first usable wakes of each label for the largest library ([`regime_counts`] of
    /// [`Entries::pool_size`]: for learned entries their training pool), ordered by label then
    /// rank; every column takes its [`regime_counts`] from the front of each label.
    pub library: Vec<Sample>,
    /// The other training wakes of learned libraries (`None` for drawn ones).
    pub extras: Option<TrainingExtras>,
    /// The test wakes in draw order; a failed extraction stays in (it counts as wrong).
    pub tests: Vec<Sample>,
    /// The test wakes again at each fixed SNR of the configuration.
    pub snr_sweep: Vec<(f64, Vec<Sample>)>,
    /// Inputs that are no wake, for the rejection study.
    pub non_wakes: Vec<NonWake>,
    /// Wall time of simulation and feature extraction, seconds.
    pub seconds: f64,
}

/// Simulates what `config` needs.
pub fn simulate(
    model: &SensorModel,
    config: &EvaluationConfig,
    progress: &Progress,
) -> Result<Simulated, EvalError> {
    config.validate()?;
    let start = Instant::now();
    let entries = Entries::of(config.set, config.envelope);
    let library = extract_counts(
        model,
        config.envelope,
        regime_counts(config.set, entries.pool_size(config.max_size())),
        config.seed,
        config.set,
        progress,
    )?;
    let extras = if entries == Entries::Learned {
        Some(prototypes::simulate_extras(
            model,
            config.max_size(),
            config.seed,
            progress,
        )?)
    } else {
        None
    };
    let test_draws = envelope_draws(config.test_envelope, config.tests / 5, config.test_seed);
    let tests = simulate_and_extract(model, &test_draws, 0, config.set, progress)?;
    let mut snr_sweep = Vec::with_capacity(config.snr_sweep.len());
    for &snr in &config.snr_sweep {
        let draws: Vec<_> = test_draws.iter().map(|d| d.with_snr(snr)).collect();
        snr_sweep.push((
            snr,
            simulate_and_extract(model, &draws, 0, config.set, progress)?,
        ));
    }
    let non_wakes = if config.non_wakes_per_kind > 0 {
        nonwake::non_wakes(
            model,
            config.non_wakes_per_kind,
            non_wake_seed(config.test_seed),
            config.set,
        )
    } else {
        Vec::new()
    };
    Ok(Simulated {
        library,
        extras,
        tests,
        snr_sweep,
        non_wakes,
        seconds: start.elapsed().as_secs_f64(),
    })
}
