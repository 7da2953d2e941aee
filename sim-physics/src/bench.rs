//! The timing of `sim-publisher dataset --bench` (and `cargo bench -p sim-physics`): the
//! paper-size labelled set, serial against parallel, the precomputed sensor functional against
//! a direct panel solve, and the default lateral line against one sensor on the same draws.
//!
//! A file of its own because it measures both the single-sensor protocol ([`crate::dataset`])
//! and the arrays ([`crate::array`]), which build on the protocol's draws.

use crate::dataset::{Draw, generate, protocol_draws};
use crate::signal::{SensorConfig, SensorModel, SignalError};
use crate::wake::WakeSpec;
use crate::wake::pair::GAMMA_RATIO;
use serde::Serialize;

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
/// and yaw; the model of each geometry is built before the clock starts, as the single
/// sensor's is, since the goal is the cost of a window), interleaved so both see the same machine load; each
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
        let m = ArrayModel::new(config, d.geometry, &list).map_err(unwrap)?;
        for _ in 0..BENCH_REPEATS {
            let t0 = Instant::now();
            let s = model.simulate_placed(
                &d.draw.spec,
                d.draw.warmup,
                Some(d.draw.label),
                d.h_over_l(),
            )?;
            let t1 = Instant::now();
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
