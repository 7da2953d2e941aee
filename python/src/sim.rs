//! The simulator: `signal` (one wake's U'(t), or the channels of an array, as
//! `sim-publisher signal`), `channel_names`, `regime` (as `sim-publisher regime`) and `dataset`
//! (as `sim-publisher dataset`, the array envelope included), with the same keyword names as the
//! flags (`noise_snr` for `--noise-snr`), ranges and messages (see [`crate::args`]). The wake,
//! side and channel checks and the simulation of `signal` are `sim_physics::signal_args`, the
//! very code the binary runs.
//!
//! Keyword arguments are optional with the CLI's defaults (the sensor's come from
//! `SensorConfig::default()`, which the CLI's defaults are), so a new flag of the CLI becomes
//! one more keyword here without breaking a caller.

use classifier_core::WakeLabel;
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use pipeline::cli::range::{f64_above, f64_in, int_in};
use pipeline::cli::{BadArgument, require};
use sim_physics::array::channel::LATERAL_LINE_NAME;
use sim_physics::array::envelope::ArrayDataset;
use sim_physics::array::geometry::YAW_MAX_DEG;
use sim_physics::array::{ArrayModel, ChannelList, Geometry};
use sim_physics::dataset::{Dataset, Envelope, Noise};
use sim_physics::signal::SensorConfig;
use sim_physics::signal_args::{ArgError, SignalArgs, WakeArgs};
use sim_physics::wake::pair::GAMMA_RATIO;
use sim_physics::wake::regime::RegimeClassifier;
use sim_physics::wake::{StreetKind, WakeSpec};

use crate::args::{Flag, bad, limits};

/// The messages of checks that live in sim-publisher's subcommands themselves (not in a
/// library), spelled as there; python/tests/test_errors.py holds them to the binary's.
mod cli_text {
    pub fn gamma_ratio(gamma: f64) -> String {
        format!("--gamma {gamma}: the strength ratio must be in (0, 1/2]")
    }
    pub fn gamma_singular() -> String {
        "--gamma 0.5: the (1,4) singular point is at infinity; the regimes need gamma < 1/2".into()
    }
    pub fn too_many_samples(per_regime: usize, samples: usize, total: usize, max: usize) -> String {
        format!(
            "--per-regime {per_regime} x 5 regimes x --samples {samples} = {total} samples, more \
             than {max} (512 MiB)"
        )
    }
    pub fn channels(e: &dyn std::fmt::Display) -> String {
        format!("--channels: {e}")
    }
    pub fn channels_need_array() -> String {
        "--channels needs --envelope array (the single-sensor sets have one channel)".into()
    }
}

const GAMMA: Flag = Flag::new("gamma", "GAMMA");
const PHASE: Flag = Flag::new("phase", "PHASE");
const IMPULSE_P: Flag = Flag::new("p", "IMPULSE_P");
const X0: Flag = Flag::new("x0", "X0");
const Y0: Flag = Flag::new("y0", "Y0");
const STRENGTH_S: Flag = Flag::new("s", "STRENGTH_S");
const WARMUP: Flag = Flag::new("warmup", "WARMUP");
const SAMPLES: Flag = Flag::new("samples", "SAMPLES");
const DT: Flag = Flag::new("dt", "DT");
const SENSOR_X: Flag = Flag::new("sensor-x", "SENSOR_X");
const PANELS: Flag = Flag::new("panels", "PANELS");
const H: Flag = Flag::new("h", "H");
const NOISE_SNR: Flag = Flag::new("noise-snr", "NOISE_SNR");
const NOISE_SEED: Flag = Flag::new("noise-seed", "NOISE_SEED");
const PER_REGIME: Flag = Flag::new("per-regime", "PER_REGIME");
const SEED: Flag = Flag::new("seed", "SEED");
const ENVELOPE: Flag = Flag::new("envelope", "ENVELOPE");
const YAW: Flag = Flag::new("yaw", "YAW");

/// A seed as clap reads a `u64` (Python ints of any size arrive as i128, so a negative or too
/// large seed gets the CLI's message, not an OverflowError).
fn parse_u64(text: &str) -> Result<u64, String> {
    text.parse::<u64>().map_err(|e| e.to_string())
}

/// `Some(value)` through `parser`, `None` stays `None`.
fn optional<T>(
    flag: Flag,
    value: Option<f64>,
    parser: impl Fn(&str) -> Result<T, String>,
) -> PyResult<Option<T>> {
    value.map(|v| flag.parse(v, parser)).transpose()
}

/// The sensor and window keywords shared by `signal` and `dataset`, checked; `None` keeps the
/// default configuration's value.
fn sensor_config(
    samples: Option<i64>,
    sensor_x: Option<f64>,
    panels: Option<i64>,
) -> PyResult<SensorConfig> {
    let default = SensorConfig::default();
    let samples = samples
        .map(|n| SAMPLES.parse(n, int_in(limits::SAMPLES.0, limits::SAMPLES.1)))
        .transpose()?
        .unwrap_or(default.samples);
    let sensor_x = optional(SENSOR_X, sensor_x, f64_in(0.0, 1.0))?.unwrap_or(default.sensor_x);
    let panels = panels
        .map(|n| PANELS.parse(n, int_in(limits::PANELS.0, limits::PANELS.1)))
        .transpose()?
        .unwrap_or(default.panels);
    Ok(SensorConfig {
        samples,
        sensor_x,
        panels,
        ..default
    })
}

/// One wake passing the body, `samples` values at interval `dt` (float64, the values
/// `sim-publisher signal` prints for the same arguments): U'(t) as a 1-D array without
/// `channels`, else a 2-D array, one column per channel (`channel_names(channels)`).
#[pyfunction]
#[pyo3(signature = (
    *, wake, gamma=None, phase=None, p=None, x0=None, y0=None, s=None, warmup=None,
    samples=None, dt=None, sensor_x=None, side=None, yaw=None, channels=None, panels=None,
    h=None, noise_snr=None, noise_seed=None
))]
#[allow(clippy::too_many_arguments)] // one keyword per CLI flag
pub fn signal<'py>(
    py: Python<'py>,
    wake: &str,
    gamma: Option<f64>,
    phase: Option<f64>,
    p: Option<f64>,
    x0: Option<f64>,
    y0: Option<f64>,
    s: Option<f64>,
    warmup: Option<f64>,
    samples: Option<i64>,
    dt: Option<f64>,
    sensor_x: Option<f64>,
    side: Option<&str>,
    yaw: Option<f64>,
    channels: Option<&str>,
    panels: Option<i64>,
    h: Option<f64>,
    noise_snr: Option<f64>,
    noise_seed: Option<i128>,
) -> PyResult<Bound<'py, PyAny>> {
    // Range checks in the CLI's flag order (clap checks each value as it parses it).
    let gamma = optional(GAMMA, gamma, f64_above(0.0, limits::GAMMA_ABS_MAX))?;
    let phase = optional(PHASE, phase, f64_in(limits::PHASE.0, limits::PHASE.1))?.unwrap_or(0.0);
    let impulse_p = optional(IMPULSE_P, p, f64_in(limits::IMPULSE.0, limits::IMPULSE.1))?;
    let x0 = optional(X0, x0, f64_in(limits::X0.0, limits::X0.1))?;
    let y0 = optional(Y0, y0, f64_in(limits::Y0.0, limits::Y0.1))?;
    let strength_s = optional(STRENGTH_S, s, f64_above(0.0, limits::STRENGTH_S_MAX))?;
    let warmup =
        optional(WARMUP, warmup, f64_in(limits::WARMUP.0, limits::WARMUP.1))?.unwrap_or(0.0);
    let config = sensor_config(samples, sensor_x, panels)?;
    let dt = optional(DT, dt, f64_above(0.0, limits::DT_MAX))?.unwrap_or(config.dt);
    let yaw = optional(YAW, yaw, f64_in(-YAW_MAX_DEG, YAW_MAX_DEG))?.unwrap_or(0.0);
    let h =
        optional(H, h, f64_in(limits::H_OVER_L.0, limits::H_OVER_L.1))?.unwrap_or(config.h_over_l);
    let noise_snr = optional(
        NOISE_SNR,
        noise_snr,
        f64_in(limits::SNR_DB.0, limits::SNR_DB.1),
    )?;
    let noise_seed = noise_seed
        .map(|s| NOISE_SEED.parse(s, parse_u64))
        .transpose()?
        .unwrap_or(0);
    let spec = WakeArgs {
        wake,
        gamma,
        phase,
        impulse_p,
        x0,
        y0,
        strength_s,
    }
    .spec()
    .map_err(arg_error)?;
    limits::even_panels(config.panels).map_err(bad)?;
    let args = SignalArgs {
        spec,
        warmup,
        samples: config.samples,
        dt,
        sensor_x: config.sensor_x,
        panels: config.panels,
        h_over_l: h,
        side: side.unwrap_or("below"),
        yaw_deg: yaw,
        channels,
        noise_snr,
        noise_seed,
    };
    let columns = py.detach(|| args.simulate()).map_err(arg_error)?;
    if channels.is_none() {
        let [u] = <[Vec<f64>; 1]>::try_from(columns.channels)
            .map_err(|_| PyRuntimeError::new_err("one column expected without channels"))?;
        return Ok(PyArray1::from_vec(py, u).into_any());
    }
    Ok(sample_major(py, &columns.channels, config.samples)?.into_any())
}

/// A bad argument is a ValueError with the binary's line, a failed simulation a RuntimeError.
fn arg_error(e: ArgError) -> PyErr {
    match e {
        ArgError::Bad(line) => PyValueError::new_err(line),
        other => PyRuntimeError::new_err(crate::args::chain(&other)),
    }
}

/// Channel-major columns as a `(samples, channels)` array.
fn sample_major<'py>(
    py: Python<'py>,
    channels: &[Vec<f64>],
    samples: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let array = Array2::from_shape_vec((samples, channels.len()), interleaved(channels, samples))
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(array.into_pyarray(py))
}

/// Channel-major columns sample by sample: `[c0[0], c1[0], ..., c0[1], ...]`.
fn interleaved(channels: &[Vec<f64>], samples: usize) -> Vec<f64> {
    (0..samples)
        .flat_map(|i| channels.iter().map(move |ch| ch[i]))
        .collect()
}

/// The column names `signal(channels=...)` gives for `channels`, in column order: the names as
/// written, the default lateral line's for "lateral-line".
#[pyfunction]
pub fn channel_names(channels: &str) -> PyResult<Vec<String>> {
    ChannelList::parse(channels)
        .map(|list| list.names)
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The 2P regime (`E1`, `O1`, `O2` or `other`) of the initial separation `(x0, y0)` at impulse
/// `p` and strength ratio `gamma` (default 3/7).
#[pyfunction]
#[pyo3(signature = (p, x0, y0, *, gamma=None))]
pub fn regime(p: f64, x0: f64, y0: f64, gamma: Option<f64>) -> PyResult<&'static str> {
    let impulse_p = IMPULSE_P.parse(p, f64_in(limits::IMPULSE.0, limits::IMPULSE.1))?;
    let x0 = X0.parse(x0, f64_in(limits::X0.0, limits::X0.1))?;
    let y0 = Y0.parse(y0, f64_in(limits::Y0.0, limits::Y0.1))?;
    let gamma = gamma.unwrap_or(GAMMA_RATIO);
    require(gamma > 0.0 && gamma <= 0.5, || cli_text::gamma_ratio(gamma)).map_err(bad)?;
    require(gamma != 0.5, cli_text::gamma_singular).map_err(bad)?;
    let classifier = RegimeClassifier::new(gamma, impulse_p)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(classifier.classify(x0, y0).regime.name())
}

/// The `envelope` keyword: one of the single-sensor protocols, or the array envelope.
#[derive(Clone, Copy)]
enum EnvelopeChoice {
    Single(Envelope),
    Array,
}

fn parse_envelope(name: &str) -> PyResult<EnvelopeChoice> {
    if name == "array" {
        return Ok(EnvelopeChoice::Array);
    }
    [Envelope::Paper, Envelope::Field]
        .into_iter()
        .find(|e| e.name() == name)
        .map(EnvelopeChoice::Single)
        .ok_or_else(|| ENVELOPE.refused_among(name, "paper, field, array"))
}

/// What `dataset` returns: the signals, the labels and each row's parameters.
type DatasetTuple<'py> = (
    Bound<'py, PyAny>,
    Vec<&'static str>,
    Vec<Bound<'py, PyDict>>,
);

/// `per_regime` realizations of each label of the `envelope` ("paper": the benchmark protocol,
/// "field": the field envelope, "array": the array envelope over `channels`) drawn with
/// `seed`: `(signals, labels, params)`, as `sim-publisher dataset` writes them, with its
/// progress bar on a terminal's stderr unless `quiet`.
#[pyfunction]
#[pyo3(signature = (
    *, envelope=None, per_regime=None, seed=None, samples=None, sensor_x=None, panels=None,
    channels=None, quiet=false
))]
#[allow(clippy::too_many_arguments)] // one keyword per CLI flag
pub fn dataset<'py>(
    py: Python<'py>,
    envelope: Option<&str>,
    per_regime: Option<i64>,
    seed: Option<i128>,
    samples: Option<i64>,
    sensor_x: Option<f64>,
    panels: Option<i64>,
    channels: Option<&str>,
    quiet: bool,
) -> PyResult<DatasetTuple<'py>> {
    let per_regime = per_regime
        .map(|n| PER_REGIME.parse(n, int_in(limits::PER_REGIME.0, limits::PER_REGIME.1)))
        .transpose()?
        .unwrap_or(36);
    let seed = seed
        .map(|s| SEED.parse(s, parse_u64))
        .transpose()?
        .unwrap_or(0);
    let config = sensor_config(samples, sensor_x, panels)?;
    let envelope = envelope
        .map(parse_envelope)
        .transpose()?
        .unwrap_or(EnvelopeChoice::Single(Envelope::default()));
    limits::even_panels(config.panels).map_err(bad)?;
    let total = per_regime.saturating_mul(5).saturating_mul(config.samples);
    require(total <= limits::DATASET_SAMPLES_MAX, || {
        cli_text::too_many_samples(
            per_regime,
            config.samples,
            total,
            limits::DATASET_SAMPLES_MAX,
        )
    })
    .map_err(bad)?;
    let envelope = match (envelope, channels) {
        (EnvelopeChoice::Array, text) => {
            let list = ChannelList::parse(text.unwrap_or(LATERAL_LINE_NAME))
                .map_err(|e| bad(BadArgument(cli_text::channels(&e))))?;
            return array_dataset(py, &config, &list, per_regime, seed, quiet);
        }
        (_, Some(_)) => return Err(bad(BadArgument(cli_text::channels_need_array()))),
        (EnvelopeChoice::Single(envelope), None) => envelope,
    };
    let set = py
        .detach(|| Dataset::build(&config, envelope, per_regime, seed, !quiet))
        .map_err(|e| PyRuntimeError::new_err(crate::args::chain(&e)))?;
    let rows: Vec<Vec<f64>> = set.realizations.iter().map(|r| r.samples.clone()).collect();
    let signals =
        PyArray2::from_vec2(py, &rows).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let labels = set.realizations.iter().map(|r| r.label.name()).collect();
    let params = set
        .realizations
        .iter()
        .map(|r| {
            let h = r.h_over_l.unwrap_or(config.h_over_l);
            wake_params(py, r.id, r.label, &r.spec, r.warmup, h, r.noise)
        })
        .collect::<PyResult<_>>()?;
    Ok((signals.into_any(), labels, params))
}

/// The array envelope's set over `list`: signals `(realizations, samples, channels)`, each row
/// what `signal(**params)` gives.
fn array_dataset<'py>(
    py: Python<'py>,
    config: &SensorConfig,
    list: &ChannelList,
    per_regime: usize,
    seed: u64,
    quiet: bool,
) -> PyResult<DatasetTuple<'py>> {
    // Pores that coincide are refused before any simulation, as the CLI does.
    ArrayModel::new(config, Geometry::paper(), list)
        .map_err(|e| bad(BadArgument(cli_text::channels(&e))))?;
    let set = py
        .detach(|| ArrayDataset::build(config, list, per_regime, seed, !quiet))
        .map_err(|e| PyRuntimeError::new_err(crate::args::chain(&e)))?;
    let (n, m, samples) = (set.realizations.len(), list.len(), config.samples);
    let flat = set
        .realizations
        .iter()
        .flat_map(|r| interleaved(&r.channels, samples))
        .collect();
    let signals = Array3::from_shape_vec((n, samples, m), flat)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?
        .into_pyarray(py);
    let labels = set.realizations.iter().map(|r| r.label.name()).collect();
    let names = list.names.join(",");
    let params = set
        .realizations
        .iter()
        .map(|r| {
            let d = wake_params(py, r.id, r.label, &r.spec, r.warmup, r.h_over_l, r.noise)?;
            d.set_item("side", r.geometry.side.name())?;
            d.set_item("yaw", r.geometry.yaw_deg)?;
            d.set_item("channels", &names)?;
            Ok(d)
        })
        .collect::<PyResult<_>>()?;
    Ok((signals.into_any(), labels, params))
}

/// The wake of one realization under `signal`'s keyword names (the columns of
/// `sim-publisher dataset --csv`), with its id, label, warm-up, distance and noise.
fn wake_params<'py>(
    py: Python<'py>,
    id: u32,
    label: WakeLabel,
    spec: &WakeSpec,
    warmup: f64,
    h_over_l: f64,
    noise: Option<Noise>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("id", id)?;
    d.set_item("label", label.name())?;
    match *spec {
        WakeSpec::TwoS {
            kind,
            gamma_abs,
            phase,
        } => {
            d.set_item("wake", if kind == StreetKind::Vk { "vk" } else { "rvk" })?;
            d.set_item("gamma", gamma_abs)?;
            d.set_item("phase", phase)?;
        }
        WakeSpec::TwoP {
            gamma,
            impulse_p,
            x0,
            y0,
            strength_s,
        } => {
            d.set_item("wake", "2p")?;
            d.set_item("gamma", gamma)?;
            d.set_item("p", impulse_p)?;
            d.set_item("x0", x0)?;
            d.set_item("y0", y0)?;
            d.set_item("s", strength_s)?;
        }
    }
    d.set_item("warmup", warmup)?;
    d.set_item("h", h_over_l)?;
    d.set_item("noise_snr", noise.map(|n| n.snr_db))?;
    d.set_item("noise_seed", noise.map(|n| n.seed))?;
    Ok(d)
}
