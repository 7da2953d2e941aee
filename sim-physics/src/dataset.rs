//! The benchmark protocol of conventions §7: seeded, labelled wake draws and their signals.
//!
//! Draws are reproducible bit for bit: each label has its own ChaCha8 stream (seed `seed`,
//! stream = the label's byte), consumed in a fixed order, so the first `n` draws of a label are
//! the same for every `per_regime >= n`, and simulation (parallel over realizations with rayon)
//! does not depend on thread scheduling.
//!
//! - 2S (vK, rvK): `|Gamma| ~ U[0.3, 0.5]`, phase `~ U[0, 1)`, warm-up 0 (a rigid street's
//!   warm-up is only a phase shift).
//! - 2P (E1, O1, O2): per attempt `P` uniform over [`IMPULSE_SET`], `X0 ~ U(-pi/2, pi/2]`,
//!   `Y0 ~ U[-6, 6)`, kept when the regime is the wanted one (rejection sampling); then
//!   `S ~ U[0.7, 0.9)` and warm-up `~ U[0, 20)`; `gamma = 3/7`.
//!
//! The field envelope ([`Envelope::Field`], the wakes a real sensor meets) draws the same way
//! with wider ranges, per draw and in this order: the wake as above but `|Gamma| ~ U[0.15, 0.9]`
//! (2S) and `S ~ U[0.5, 1.1)` (2P), then the closest-vortex distance `h ~ U[0.1, 0.5)` L, the
//! sensor SNR `~ U[15, 30)` dB and the seed of the window's white noise.
//!
//! File format: the 8 magic bytes `LLDSET02` followed by the postcard encoding of [`Dataset`].

use crate::signal::{SensorConfig, SensorModel, SignalError};
use crate::wake::pair::{GAMMA_RATIO, IMPULSE_SET};
use crate::wake::{StreetKind, WakeSpec, cached_classifier};
use classifier_core::WakeLabel;
use indicatif::{ProgressBar, ProgressStyle};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};
use std::path::Path;

/// Which population wakes are drawn from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Envelope {
    /// The benchmark protocol: h = 0.2 L, `|Gamma| ~ U[0.3, 0.5]`, `S ~ U[0.7, 0.9]`, no noise.
    #[default]
    Paper,
    /// The field envelope: `h ~ U[0.1, 0.5]` L, `|Gamma| ~ U[0.15, 0.9]`, `S ~ U[0.5, 1.1]`,
    /// white sensor noise at `U[15, 30]` dB.
    Field,
}

impl Envelope {
    /// `paper` or `field`.
    pub const fn name(self) -> &'static str {
        match self {
            Envelope::Paper => "paper",
            Envelope::Field => "field",
        }
    }

    /// Range of the 2S strength `|Gamma|`.
    pub const fn gamma_range(self) -> (f64, f64) {
        match self {
            Envelope::Paper => (0.3, 0.5),
            Envelope::Field => (0.15, 0.9),
        }
    }

    /// Range of the 2P total strength `S`.
    pub const fn strength_range(self) -> (f64, f64) {
        match self {
            Envelope::Paper => (0.7, 0.9),
            Envelope::Field => (0.5, 1.1),
        }
    }
}

/// Range of the closest-vortex distance h / L in the field envelope.
pub const FIELD_H_RANGE: (f64, f64) = (0.1, 0.5);
/// Range of the sensor SNR (dB) in the field envelope.
pub const FIELD_SNR_RANGE: (f64, f64) = (15.0, 30.0);

/// White sensor noise of one window.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Noise {
    /// Signal-to-noise ratio against the window's U' standard deviation, dB.
    pub snr_db: f64,
    /// Seed of the noise samples.
    pub seed: u64,
}

/// One labelled wake of the protocol (parameters only).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Draw {
    /// Position in the draw list.
    pub id: u32,
    /// Truth label.
    pub label: WakeLabel,
    /// Wake parameters.
    pub spec: WakeSpec,
    /// Warm-up before the window (time units).
    pub warmup: f64,
    /// Closest-vortex distance h / L; `None`: the sensor configuration's (0.2 L, the protocol).
    pub h_over_l: Option<f64>,
    /// Sensor noise; `None`: a clean window.
    pub noise: Option<Noise>,
}

impl Draw {
    /// U' of this draw's window: placed at its distance, with its noise.
    pub fn simulate(&self, model: &SensorModel) -> Result<crate::signal::Signal, SignalError> {
        let h = self.h_over_l.unwrap_or(model.config().h_over_l);
        let mut signal = model.simulate_placed(&self.spec, self.warmup, Some(self.label), h)?;
        if let Some(noise) = self.noise {
            crate::signal::add_sensor_noise(&mut signal.samples, noise.snr_db, noise.seed);
        }
        Ok(signal)
    }

    /// The same wake at a fixed SNR (same noise seed; a fresh seed from the id if clean).
    pub fn with_snr(&self, snr_db: f64) -> Draw {
        let seed = self
            .noise
            .map_or(0x5eed_0000_0000 + u64::from(self.id), |n| n.seed);
        Draw {
            noise: Some(Noise { snr_db, seed }),
            ..*self
        }
    }

    /// The wake's strength: `|Gamma|` for 2S, `S` for 2P.
    pub fn strength(&self) -> f64 {
        match self.spec {
            WakeSpec::TwoS { gamma_abs, .. } => gamma_abs,
            WakeSpec::TwoP { strength_s, .. } => strength_s,
        }
    }
}

/// Most rejection-sampling attempts for one 2P draw before giving up on a label.
const MAX_ATTEMPTS: usize = 100_000;

/// Draws one protocol wake of `label` from `rng`: `(spec, warm-up)`.
///
/// # Panics
/// Only if 100 000 rejection-sampling attempts in a row miss the label, which cannot happen
/// for the protocol's parameters (measured: E1, O1 and O2 each cover at least 10% of the
/// sampling box at every P of the set).
pub fn draw_wake<R: Rng + ?Sized>(label: WakeLabel, rng: &mut R) -> (WakeSpec, f64) {
    draw_wake_in(Envelope::Paper, label, rng)
}

pub(crate) fn uniform<R: Rng + ?Sized>(rng: &mut R, (lo, hi): (f64, f64)) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// [`draw_wake`] with the strength ranges of `envelope`.
pub fn draw_wake_in<R: Rng + ?Sized>(
    envelope: Envelope,
    label: WakeLabel,
    rng: &mut R,
) -> (WakeSpec, f64) {
    match label {
        WakeLabel::Vk | WakeLabel::Rvk => {
            let kind = if label == WakeLabel::Vk {
                StreetKind::Vk
            } else {
                StreetKind::Rvk
            };
            let gamma_abs = uniform(rng, envelope.gamma_range());
            let phase = rng.random::<f64>();
            (WakeSpec::two_s(kind, gamma_abs, phase), 0.0)
        }
        WakeLabel::E1 | WakeLabel::O1 | WakeLabel::O2 => {
            for _ in 0..MAX_ATTEMPTS {
                let impulse_p = IMPULSE_SET[rng.random_range(0..IMPULSE_SET.len())];
                let x0 = FRAC_PI_2 - PI * rng.random::<f64>();
                let y0 = -6.0 + 12.0 * rng.random::<f64>();
                let regime = cached_classifier(GAMMA_RATIO, impulse_p)
                    .map(|c| c.classify(x0, y0).regime)
                    .ok();
                if regime.and_then(|r| r.to_label()) == Some(label) {
                    let s = uniform(rng, envelope.strength_range());
                    let warmup = 20.0 * rng.random::<f64>();
                    return (WakeSpec::two_p(impulse_p, x0, y0, s), warmup);
                }
            }
            // Unreachable for the protocol's parameters (every label has positive area).
            unreachable!("no {label} wake found in {MAX_ATTEMPTS} attempts")
        }
    }
}

/// Draws one protocol wake with a uniformly random label: `(label, spec, warm-up)`.
pub fn draw_random_wake<R: Rng + ?Sized>(rng: &mut R) -> (WakeLabel, WakeSpec, f64) {
    let label = WakeLabel::ALL[rng.random_range(0..WakeLabel::ALL.len())];
    let (spec, warmup) = draw_wake(label, rng);
    (label, spec, warmup)
}

/// The RNG of one label's draws.
pub fn label_rng(seed: u64, label: WakeLabel) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(u64::from(label.to_u8()));
    rng
}

/// `per_regime` draws of each label, labels in [`WakeLabel::ALL`] order, ids `0..5 per_regime`.
pub fn protocol_draws(per_regime: usize, seed: u64) -> Vec<Draw> {
    envelope_draws(Envelope::Paper, per_regime, seed)
}

/// [`protocol_draws`] from `envelope` (the same prefix property per label).
pub fn envelope_draws(envelope: Envelope, per_regime: usize, seed: u64) -> Vec<Draw> {
    let mut out = Vec::with_capacity(per_regime * WakeLabel::ALL.len());
    for label in WakeLabel::ALL {
        let mut rng = label_rng(seed, label);
        for _ in 0..per_regime {
            let (spec, warmup) = draw_wake_in(envelope, label, &mut rng);
            let (h_over_l, noise) = match envelope {
                Envelope::Paper => (None, None),
                Envelope::Field => {
                    let h = uniform(&mut rng, FIELD_H_RANGE);
                    let snr_db = uniform(&mut rng, FIELD_SNR_RANGE);
                    let seed = rng.random::<u64>();
                    (Some(h), Some(Noise { snr_db, seed }))
                }
            };
            out.push(Draw {
                id: out.len() as u32,
                label,
                spec,
                warmup,
                h_over_l,
                noise,
            });
        }
    }
    out
}

/// A draw with its U' samples.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Realization {
    /// Draw id.
    pub id: u32,
    /// Truth label.
    pub label: WakeLabel,
    /// Wake parameters.
    pub spec: WakeSpec,
    /// Warm-up (time units).
    pub warmup: f64,
    /// Closest-vortex distance h / L used (`None`: the configuration's).
    pub h_over_l: Option<f64>,
    /// Sensor noise added (`None`: clean).
    pub noise: Option<Noise>,
    /// U' at `t = i dt`.
    pub samples: Vec<f64>,
}

/// Simulates every draw in parallel (rayon), in draw order, with an optional progress bar.
pub fn generate(
    model: &SensorModel,
    draws: &[Draw],
    progress: bool,
) -> Result<Vec<Realization>, SignalError> {
    let bar = if progress {
        ProgressBar::new(draws.len() as u64)
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})") {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message("simulating wakes");
    let out = draws
        .par_iter()
        .map(|d| {
            let signal = d.simulate(model)?;
            bar.inc(1);
            Ok(Realization {
                id: d.id,
                label: d.label,
                spec: d.spec,
                warmup: d.warmup,
                h_over_l: d.h_over_l,
                noise: d.noise,
                samples: signal.samples,
            })
        })
        .collect::<Result<Vec<_>, SignalError>>();
    bar.finish_and_clear();
    out
}

/// A labelled set of realizations with everything needed to reproduce it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Dataset {
    /// Body, sensor and window.
    pub config: SensorConfig,
    /// Population of the draws.
    pub envelope: Envelope,
    /// Seed of [`envelope_draws`].
    pub seed: u64,
    /// Draws per label.
    pub per_regime: u32,
    /// The realizations, in draw order.
    pub realizations: Vec<Realization>,
}

/// Magic bytes of a dataset file (format version 2: realizations carry distance and noise).
pub const DATASET_MAGIC: [u8; 8] = *b"LLDSET02";

/// Why a dataset cannot be written or read.
#[derive(Debug)]
pub enum DatasetError {
    /// File system error.
    Io(std::io::Error),
    /// The file does not start with [`DATASET_MAGIC`].
    Magic,
    /// The payload is not a valid postcard-encoded [`Dataset`] (truncated or corrupt).
    Decode(postcard::Error),
}

impl std::fmt::Display for DatasetError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DatasetError::Io(e) => write!(f, "dataset file: {e}"),
            DatasetError::Magic => write!(f, "not a dataset file (bad magic bytes)"),
            DatasetError::Decode(e) => write!(f, "corrupt or truncated dataset: {e}"),
        }
    }
}

impl std::error::Error for DatasetError {}

impl Dataset {
    /// Draws and simulates `per_regime` wakes of each label.
    pub fn build(
        config: &SensorConfig,
        envelope: Envelope,
        per_regime: usize,
        seed: u64,
        progress: bool,
    ) -> Result<Self, SignalError> {
        let model = SensorModel::new(config)?;
        let draws = envelope_draws(envelope, per_regime, seed);
        let realizations = generate(&model, &draws, progress)?;
        Ok(Self {
            config: *config,
            envelope,
            seed,
            per_regime: per_regime as u32,
            realizations,
        })
    }

    /// Encodes as magic + postcard.
    pub fn to_bytes(&self) -> Result<Vec<u8>, DatasetError> {
        encode_file(&DATASET_MAGIC, self)
    }

    /// Decodes [`Self::to_bytes`] output.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, DatasetError> {
        decode_file(&DATASET_MAGIC, bytes)
    }

    /// Writes the file.
    pub fn write(&self, path: &Path) -> Result<(), DatasetError> {
        std::fs::write(path, self.to_bytes()?).map_err(DatasetError::Io)
    }

    /// Reads a file written by [`Self::write`].
    pub fn read(path: &Path) -> Result<Self, DatasetError> {
        Self::from_bytes(&std::fs::read(path).map_err(DatasetError::Io)?)
    }
}

/// `magic` followed by the postcard encoding of `value` (the dataset file formats).
pub(crate) fn encode_file<T: Serialize>(
    magic: &[u8; 8],
    value: &T,
) -> Result<Vec<u8>, DatasetError> {
    let mut out = magic.to_vec();
    out.extend(postcard::to_stdvec(value).map_err(DatasetError::Decode)?);
    Ok(out)
}

/// Decodes [`encode_file`] output: the magic, one value, nothing after it.
pub(crate) fn decode_file<T: serde::de::DeserializeOwned>(
    magic: &[u8; 8],
    bytes: &[u8],
) -> Result<T, DatasetError> {
    let body = bytes.strip_prefix(&magic[..]).ok_or(DatasetError::Magic)?;
    let (value, rest) = postcard::take_from_bytes::<T>(body).map_err(DatasetError::Decode)?;
    if !rest.is_empty() {
        return Err(DatasetError::Decode(
            postcard::Error::DeserializeBadEncoding,
        ));
    }
    Ok(value)
}

/// Repetitions of the timed phases in [`benchmark`] (the minimum is reported).
const BENCH_REPEATS: usize = 3;

/// Timing of the paper-size set (see [`benchmark`]; times are the best of three runs, the
/// serial peer and the per-sample timings are single runs).
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Realizations simulated (5 x per_regime).
    pub realizations: usize,
    /// Samples per realization.
    pub samples: usize,
    /// Worker threads of the parallel run.
    pub threads: usize,
    /// Protocol draws including the rejection-sampled 2P labels (serial), seconds.
    pub draw_seconds: f64,
    /// Simulation of all realizations in parallel, seconds.
    pub simulate_seconds: f64,
    /// Draws + parallel simulation: the time to make the labelled set, seconds.
    pub total_seconds: f64,
    /// The same simulation on one thread (peer measurement), seconds.
    pub simulate_serial_seconds: f64,
    /// Parallel speed-up, serial / parallel.
    pub parallel_speedup: f64,
    /// U' samples produced per second (parallel, labels included).
    pub samples_per_second: f64,
    /// Serial time of the 2S share of the set, seconds.
    pub serial_2s_seconds: f64,
    /// Serial time of the 2P share of the set, seconds.
    pub serial_2p_seconds: f64,
    /// Time of one U' evaluation through the precomputed functional (4 vortices), nanoseconds.
    pub functional_ns_per_sample: f64,
    /// Time of one U' evaluation by a direct panel solve (4 vortices), nanoseconds.
    pub direct_ns_per_sample: f64,
    /// direct / functional.
    pub functional_speedup: f64,
    /// Largest relative energy drift over the 2P windows.
    pub max_energy_drift: f64,
    /// The default lateral line against the single sensor on the array envelope's wakes.
    pub array: ArrayBench,
}

/// The default lateral line's cost against one sensor's, side by side in one run: the same
/// array-envelope wakes (5 x per_regime), each simulated serially once by the single sensor
/// (U' at x/c = 0.5, the paper geometry's placement) and once by the lateral line (its own side
/// and yaw, the model built per wake), interleaved so both see the same machine load; each
/// wake's time is the best of three.
#[derive(Clone, Debug, Serialize)]
pub struct ArrayBench {
    /// Channels of the lateral line.
    pub channels: usize,
    /// Wakes timed.
    pub wakes: usize,
    /// Single sensor, all wakes, seconds.
    pub single_seconds: f64,
    /// Lateral line (model construction included), all wakes, seconds.
    pub array_seconds: f64,
    /// array / single: the cost of a lateral-line window in single-sensor windows.
    pub ratio: f64,
    /// The same ratio over the 2S wakes only (no integration to share).
    pub ratio_2s: f64,
}

/// Times the making of `5 per_regime` labelled realizations (the paper's set is
/// `per_regime = 36`: 180 x 4096 samples), with peer measurements in the same run: one thread
/// versus the rayon pool, and the precomputed sensor functional versus a direct panel solve.
pub fn benchmark(
    config: &SensorConfig,
    per_regime: usize,
    seed: u64,
) -> Result<BenchReport, SignalError> {
    let model = SensorModel::new(config)?;
    let parallel = time_parallel(&model, per_regime, seed)?;
    let serial = time_serial(&model, &parallel.draws)?;
    let (functional_ns_per_sample, direct_ns_per_sample) = time_sensor_functional(&model, config);
    let total_seconds = parallel.draw_seconds + parallel.simulate_seconds;
    let array = time_array(&model, per_regime, seed)?;
    let simulate_serial_seconds = serial.two_s_seconds + serial.two_p_seconds;
    let samples = config.samples;
    Ok(BenchReport {
        realizations: parallel.realizations,
        samples,
        threads: rayon::current_num_threads(),
        draw_seconds: parallel.draw_seconds,
        simulate_seconds: parallel.simulate_seconds,
        total_seconds,
        simulate_serial_seconds,
        parallel_speedup: simulate_serial_seconds / parallel.simulate_seconds,
        samples_per_second: (parallel.realizations * samples) as f64 / total_seconds,
        serial_2s_seconds: serial.two_s_seconds,
        serial_2p_seconds: serial.two_p_seconds,
        functional_ns_per_sample,
        direct_ns_per_sample,
        functional_speedup: direct_ns_per_sample / functional_ns_per_sample,
        max_energy_drift: serial.max_energy_drift,
        array,
    })
}

/// See [`ArrayBench`].
fn time_array(
    model: &SensorModel,
    per_regime: usize,
    seed: u64,
) -> Result<ArrayBench, SignalError> {
    use crate::array::envelope::array_draws;
    use crate::array::{ArrayError, ArrayModel, ChannelList};
    use std::time::Instant;
    let config = model.config();
    let list = ChannelList::lateral_line();
    let draws = array_draws(per_regime, seed, config.strip_period);
    let unwrap = |e: ArrayError| match e {
        ArrayError::Signal(s) => s,
        _ => SignalError::Config,
    };
    let (mut single, mut array, mut single_2s, mut array_2s) = (0.0, 0.0, 0.0, 0.0);
    for d in &draws {
        // Best of three per wake and side: the machine is shared, the minimum is the least
        // disturbed run.
        let (mut ts, mut ta) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..BENCH_REPEATS {
            let t0 = Instant::now();
            let s = model.simulate_placed(
                &d.draw.spec,
                d.draw.warmup,
                Some(d.draw.label),
                d.h_over_l(),
            )?;
            let t1 = Instant::now();
            let m = ArrayModel::new(config, d.geometry, &list).map_err(unwrap)?;
            let a = m
                .simulate(
                    &d.draw.spec,
                    d.draw.warmup,
                    Some(d.draw.label),
                    d.h_over_l(),
                )
                .map_err(unwrap)?;
            let t2 = Instant::now();
            std::hint::black_box((s, a));
            ts = ts.min((t1 - t0).as_secs_f64());
            ta = ta.min((t2 - t1).as_secs_f64());
        }
        single += ts;
        array += ta;
        if matches!(d.draw.spec, WakeSpec::TwoS { .. }) {
            single_2s += ts;
            array_2s += ta;
        }
    }
    Ok(ArrayBench {
        channels: list.len(),
        wakes: draws.len(),
        single_seconds: single,
        array_seconds: array,
        ratio: array / single,
        ratio_2s: array_2s / single_2s,
    })
}

/// Best-of-three times of drawing and simulating (rayon pool) the labelled set.
struct ParallelTimes {
    draws: Vec<Draw>,
    realizations: usize,
    draw_seconds: f64,
    simulate_seconds: f64,
}

fn time_parallel(
    model: &SensorModel,
    per_regime: usize,
    seed: u64,
) -> Result<ParallelTimes, SignalError> {
    use std::time::Instant;
    // Best of three: the machine is shared, the minimum is the least disturbed run.
    let mut times = ParallelTimes {
        draws: Vec::new(),
        realizations: 0,
        draw_seconds: f64::INFINITY,
        simulate_seconds: f64::INFINITY,
    };
    for _ in 0..BENCH_REPEATS {
        let t0 = Instant::now();
        times.draws = protocol_draws(per_regime, seed);
        times.draw_seconds = times.draw_seconds.min(t0.elapsed().as_secs_f64());
        let t1 = Instant::now();
        times.realizations = generate(model, &times.draws, false)?.len();
        times.simulate_seconds = times.simulate_seconds.min(t1.elapsed().as_secs_f64());
    }
    Ok(times)
}

/// The serial peer run, split by wake type, with the largest 2P energy drift.
struct SerialTimes {
    two_s_seconds: f64,
    two_p_seconds: f64,
    max_energy_drift: f64,
}

fn time_serial(model: &SensorModel, draws: &[Draw]) -> Result<SerialTimes, SignalError> {
    let mut times = SerialTimes {
        two_s_seconds: 0.0,
        two_p_seconds: 0.0,
        max_energy_drift: 0.0,
    };
    for d in draws {
        let t = std::time::Instant::now();
        let s = d.simulate(model)?;
        let e = t.elapsed().as_secs_f64();
        match d.spec {
            WakeSpec::TwoS { .. } => times.two_s_seconds += e,
            WakeSpec::TwoP { .. } => times.two_p_seconds += e,
        }
        times.max_energy_drift = times.max_energy_drift.max(s.energy_drift);
    }
    Ok(times)
}

/// One U' evaluation through the precomputed functional and by a direct panel solve, on the
/// same instants: `(functional, direct)` nanoseconds.
fn time_sensor_functional(model: &SensorModel, config: &SensorConfig) -> (f64, f64) {
    use std::time::Instant;
    let vortices =
        crate::wake::pair::base_vortices(GAMMA_RATIO, -0.803, 0.3, 0.5, 0.8, config.strip_period);
    let placed = |i: usize| {
        let mut v = vortices;
        v.iter_mut()
            .for_each(|v| v.z += crate::wake::C64::new(0.001 * i as f64, -1.0));
        v
    };
    let reps = 20_000;
    let t2 = Instant::now();
    let mut sink = 0.0;
    for i in 0..reps {
        sink += model.u_prime(&placed(i));
    }
    let functional_ns = t2.elapsed().as_secs_f64() / reps as f64 * 1e9;
    let reps_direct = 2_000;
    let t3 = Instant::now();
    for i in 0..reps_direct {
        sink -= model.u_prime_direct(&placed(i));
    }
    let direct_ns = t3.elapsed().as_secs_f64() / reps_direct as f64 * 1e9;
    std::hint::black_box(sink);
    (functional_ns, direct_ns)
}
