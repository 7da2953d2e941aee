//! The candidate channels simulated once: every wake of a split on the whole superset of
//! candidate channels, noise-free, kept in memory; a configuration (a subset of the superset)
//! then gets its noisy windows by adding the sensor floor to its own channels only.
//!
//! The floor noise of channel `c` of the superset is the ChaCha8 stream `c` of the draw's
//! noise seed (as `sim_physics::array::noise` draws it for a list), so one physical sensor
//! hears the same noise in every configuration it is part of: configurations differ by their
//! sensors, not by their luck.

use classifier_core::array::{ArrayChannel, ArrayTarget};
use classifier_core::config::{ARRAY_CHANNEL_NAME_LEN, WINDOW_LEN};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use sim_physics::array::envelope::{ARRAY_SNR_RANGE, ArrayDraw, array_draws, clean_channels};
use sim_physics::array::{ArrayModel, Channel, ChannelList, Geometry};
use sim_physics::signal::SensorConfig;

use crate::array::wakes::{ArrayStudyError, target};
use crate::progress::Progress;

/// The SNR range of the sensor floor a configuration is measured at, dB. A draw's SNR (drawn
/// uniformly in the envelope's [`ARRAY_SNR_RANGE`]) is mapped linearly onto it, so the
/// floors keep each wake's rank among the others.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Floor {
    /// Lowest SNR, dB.
    pub lo_db: f64,
    /// Highest SNR, dB.
    pub hi_db: f64,
}

impl Floor {
    /// The array envelope's own floor, 10-40 dB.
    pub const ENVELOPE: Floor = Floor {
        lo_db: ARRAY_SNR_RANGE.0,
        hi_db: ARRAY_SNR_RANGE.1,
    };
    /// A poor sensor: 0-10 dB.
    pub const POOR: Floor = Floor {
        lo_db: 0.0,
        hi_db: 10.0,
    };

    /// The SNR of a draw whose envelope SNR is `snr_db`.
    pub fn snr_db(self, snr_db: f64) -> f64 {
        let (a, b) = ARRAY_SNR_RANGE;
        self.lo_db + (snr_db - a) / (b - a) * (self.hi_db - self.lo_db)
    }

    /// "10-40 dB".
    pub fn name(self) -> String {
        format!("{}-{} dB", self.lo_db, self.hi_db)
    }
}

/// One wake of a split on every candidate channel, noise-free.
#[derive(Clone, Debug)]
pub struct PoolWake {
    /// The draw (its noise seed and envelope SNR).
    pub draw: ArrayDraw,
    /// Its truth.
    pub target: ArrayTarget,
    /// `clean[c]`: candidate channel `c`, rounded to f32.
    pub clean: Vec<[f32; WINDOW_LEN]>,
}

/// The candidate channels and the wakes of the library, validation and test splits on them.
#[derive(Debug)]
pub struct Pool {
    /// The candidates, in superset order.
    pub list: ChannelList,
    /// Each candidate as a library header names it, with its reference scale.
    pub channels: Vec<ArrayChannel>,
    /// Library draws.
    pub library: Vec<PoolWake>,
    /// Validation draws (choose placements).
    pub validation: Vec<PoolWake>,
    /// Test draws (report).
    pub test: Vec<PoolWake>,
}

/// Wakes per label of each split, and their seeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Splits {
    /// Library draws per label, and their seed.
    pub library: (usize, u64),
    /// Validation draws per label, and their seed.
    pub validation: (usize, u64),
    /// Test draws per label, and their seed.
    pub test: (usize, u64),
}

impl Pool {
    /// Simulates the three splits on `list` (noise-free).
    pub fn simulate(
        config: &SensorConfig,
        list: ChannelList,
        splits: Splits,
        progress: &Progress,
    ) -> Result<Pool, ArrayStudyError> {
        let reference = ArrayModel::new(config, Geometry::paper(), &list)?.reference_std()?;
        let mut channels = Vec::with_capacity(list.len());
        for ((name, channel), scale) in list.names.iter().zip(&list.channels).zip(&reference) {
            let name = heapless::String::<ARRAY_CHANNEL_NAME_LEN>::try_from(name.as_str())
                .map_err(|_| {
                    ArrayStudyError::Channels(format!("channel name {name} is too long"))
                })?;
            channels.push(ArrayChannel {
                name,
                velocity: matches!(channel, Channel::Velocity { .. }),
                scale: *scale as f32,
            });
        }
        let split = |(per_regime, seed): (usize, u64), what: &str| {
            let draws = array_draws(per_regime, seed, config.strip_period);
            let bar = progress.bar(draws.len(), what);
            let wakes = draws
                .par_iter()
                .map(|d| {
                    let clean = clean_channels(config, &list, d)?
                        .iter()
                        .map(|c| core::array::from_fn(|i| c.get(i).copied().unwrap_or(0.0) as f32))
                        .collect();
                    bar.inc(1);
                    Ok(PoolWake {
                        draw: *d,
                        target: target(d),
                        clean,
                    })
                })
                .collect::<Result<Vec<_>, sim_physics::array::ArrayError>>();
            bar.finish_and_clear();
            wakes
        };
        let library = split(splits.library, "simulating library wakes")?;
        let validation = split(splits.validation, "simulating validation wakes")?;
        let test = split(splits.test, "simulating test wakes")?;
        Ok(Pool {
            list,
            channels,
            library,
            validation,
            test,
        })
    }

    /// The index of the candidate named `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.list.names.iter().position(|n| n == name)
    }
}

/// The windows of `wake` on the candidates `subset`, with the floor noise of `floor`.
pub fn noisy_windows(
    pool: &Pool,
    wake: &PoolWake,
    subset: &[usize],
    floor: Floor,
) -> Vec<[f32; WINDOW_LEN]> {
    let (snr_db, seed) = wake
        .draw
        .draw
        .noise
        .map_or((f64::INFINITY, 0), |n| (floor.snr_db(n.snr_db), n.seed));
    let gain = 10f64.powf(-snr_db / 20.0);
    subset
        .iter()
        .map(|&c| {
            let sigma = pool.channels.get(c).map_or(0.0, |ch| ch.scale as f64) * gain;
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(c as u64);
            let clean = wake.clean.get(c);
            core::array::from_fn(|i| {
                let z: f64 = StandardNormal.sample(&mut rng);
                let x = clean.map_or(0.0, |w| w[i] as f64);
                (x + sigma * z) as f32
            })
        })
        .collect()
}
