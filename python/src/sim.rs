//! The simulator: `signal` (one wake's U'(t), as `sim-publisher signal`), `regime` (as
//! `sim-publisher regime`) and `dataset` (as `sim-publisher dataset`), with the same keyword
//! names as the flags (`noise_snr` for `--noise-snr`), ranges and messages (see [`crate::args`]).
//!
//! Keyword arguments are optional with the CLI's defaults (the sensor's come from
//! `SensorConfig::default()`, which the CLI's defaults are), so a new flag of the CLI becomes
//! one more keyword here without breaking a caller.

use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use pipeline::cli::range::{f64_above, f64_in, int_in};
use pipeline::cli::{BadArgument, require};
use sim_physics::body::Side;
use sim_physics::dataset::{Dataset, Envelope, Realization};
use sim_physics::signal::{SensorConfig, SensorModel, add_sensor_noise};
use sim_physics::wake::pair::GAMMA_RATIO;
use sim_physics::wake::regime::RegimeClassifier;
use sim_physics::wake::{StreetKind, WakeSpec};

use crate::args::{Flag, bad, limits};

/// The messages of checks that live in sim-publisher's subcommands themselves (not in a
/// library), spelled as there; python/tests/test_errors.py holds them to the binary's.
mod cli_text {
    pub fn needs_gamma() -> String {
        "--wake vk|rvk needs --gamma (the strength |Gamma|)".into()
    }
    pub fn needs(name: &str) -> String {
        format!("--wake 2p needs --{name}")
    }
    pub fn gamma_ratio(gamma: f64) -> String {
        format!("--gamma {gamma}: the strength ratio must be in (0, 1/2]")
    }
    pub fn gamma_singular() -> String {
        "--gamma 0.5: the (1,4) singular point is at infinity; the regimes need gamma < 1/2".into()
    }
    pub fn unknown_wake(wake: &str) -> String {
        format!("unknown wake '{wake}' (expected vk, rvk or 2p)")
    }
    pub fn unknown_side(side: &str) -> String {
        format!(
            "unknown side '{side}' (expected below or above, or lower|upper for the single sensor)"
        )
    }
    pub fn non_finite(t: f64, i: usize) -> String {
        format!("the simulation gave a non-finite U' at t = {t} (sample {i}); nothing was printed")
    }
    pub fn too_many_samples(per_regime: usize, samples: usize, total: usize, max: usize) -> String {
        format!(
            "--per-regime {per_regime} x 5 regimes x --samples {samples} = {total} samples, more \
             than {max} (512 MiB)"
        )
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

/// The 2S or 2P wake of `signal`'s keywords, checked as `sim-publisher signal` checks them.
struct WakeArgs<'a> {
    wake: &'a str,
    gamma: Option<f64>,
    phase: f64,
    impulse_p: Option<f64>,
    x0: Option<f64>,
    y0: Option<f64>,
    strength_s: Option<f64>,
}

impl WakeArgs<'_> {
    fn spec(&self) -> PyResult<WakeSpec> {
        let need =
            |v: Option<f64>, name: &str| v.ok_or_else(|| bad(BadArgument(cli_text::needs(name))));
        let spec = match self.wake.to_ascii_lowercase().as_str() {
            "vk" | "rvk" => {
                let kind = if self.wake.eq_ignore_ascii_case("vk") {
                    StreetKind::Vk
                } else {
                    StreetKind::Rvk
                };
                let gamma = self
                    .gamma
                    .ok_or_else(|| bad(BadArgument(cli_text::needs_gamma())))?;
                WakeSpec::two_s(kind, gamma, self.phase)
            }
            "2p" => {
                let gamma = self.gamma.unwrap_or(GAMMA_RATIO);
                require(gamma > 0.0 && gamma <= 0.5, || cli_text::gamma_ratio(gamma))
                    .map_err(bad)?;
                let impulse_p = need(self.impulse_p, "p")?;
                limits::impulse_in_set(impulse_p).map_err(bad)?;
                WakeSpec::TwoP {
                    gamma,
                    impulse_p,
                    x0: need(self.x0, "x0")?,
                    y0: need(self.y0, "y0")?,
                    strength_s: need(self.strength_s, "s")?,
                }
            }
            other => return Err(bad(BadArgument(cli_text::unknown_wake(other)))),
        };
        spec.validate()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(spec)
    }
}

fn parse_side(side: &str) -> PyResult<Side> {
    match side.to_ascii_lowercase().as_str() {
        "lower" => Ok(Side::Lower),
        "upper" => Ok(Side::Upper),
        other => Err(bad(BadArgument(cli_text::unknown_side(other)))),
    }
}

/// U'(t) of one wake passing the body, `samples` values at interval `dt` (float64, the values
/// `sim-publisher signal` prints for the same arguments).
#[pyfunction]
#[pyo3(signature = (
    *, wake, gamma=None, phase=None, p=None, x0=None, y0=None, s=None, warmup=None,
    samples=None, dt=None, sensor_x=None, side=None, panels=None, h=None, noise_snr=None,
    noise_seed=None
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
    panels: Option<i64>,
    h: Option<f64>,
    noise_snr: Option<f64>,
    noise_seed: Option<i128>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    // Range checks in the CLI's flag order (clap checks each value as it parses it).
    let gamma = optional(GAMMA, gamma, f64_above(0.0, limits::GAMMA_ABS_MAX))?;
    let phase = optional(PHASE, phase, f64_in(limits::PHASE.0, limits::PHASE.1))?.unwrap_or(0.0);
    let impulse_p = optional(IMPULSE_P, p, f64_in(limits::IMPULSE.0, limits::IMPULSE.1))?;
    let x0 = optional(X0, x0, f64_in(limits::X0.0, limits::X0.1))?;
    let y0 = optional(Y0, y0, f64_in(limits::Y0.0, limits::Y0.1))?;
    let strength_s = optional(STRENGTH_S, s, f64_above(0.0, limits::STRENGTH_S_MAX))?;
    let warmup =
        optional(WARMUP, warmup, f64_in(limits::WARMUP.0, limits::WARMUP.1))?.unwrap_or(0.0);
    let mut config = sensor_config(samples, sensor_x, panels)?;
    if let Some(dt) = optional(DT, dt, f64_above(0.0, limits::DT_MAX))? {
        config.dt = dt;
    }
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
    .spec()?;
    limits::even_panels(config.panels).map_err(bad)?;
    if let Some(side) = side {
        config.side = parse_side(side)?;
    }
    let samples = py.detach(|| simulate(&config, &spec, warmup, h, noise_snr, noise_seed))?;
    Ok(PyArray1::from_vec(py, samples))
}

/// What `sim-publisher signal` computes once its arguments are checked.
fn simulate(
    config: &SensorConfig,
    spec: &WakeSpec,
    warmup: f64,
    h: f64,
    noise_snr: Option<f64>,
    noise_seed: u64,
) -> PyResult<Vec<f64>> {
    let failed = |e: &dyn std::error::Error| PyRuntimeError::new_err(crate::args::chain(e));
    let model = SensorModel::new(config).map_err(|e| failed(&e))?;
    let mut signal = model
        .simulate_placed(spec, warmup, spec.truth_label(), h)
        .map_err(|e| failed(&e))?;
    if let Some(snr) = noise_snr {
        add_sensor_noise(&mut signal.samples, snr, noise_seed);
    }
    if let Some(i) = signal.samples.iter().position(|u| !u.is_finite()) {
        return Err(PyRuntimeError::new_err(cli_text::non_finite(
            i as f64 * config.dt,
            i,
        )));
    }
    Ok(signal.samples)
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

fn parse_envelope(name: &str) -> PyResult<Envelope> {
    if name == "array" {
        return Err(PyValueError::new_err(
            "envelope 'array': array datasets are not available from Python yet",
        ));
    }
    [Envelope::Paper, Envelope::Field]
        .into_iter()
        .find(|e| e.name() == name)
        .ok_or_else(|| ENVELOPE.refused_among(name, "paper, field, array"))
}

/// `per_regime` realizations of each label of the `envelope` ("paper": the benchmark protocol,
/// "field": the field envelope) drawn with `seed`: `(signals, labels, params)`, as
/// `sim-publisher dataset` writes them, with its progress bar on a terminal's stderr unless
/// `quiet`.
#[pyfunction]
#[pyo3(signature = (
    *, envelope=None, per_regime=None, seed=None, samples=None, sensor_x=None, panels=None,
    quiet=false
))]
// The tuple Python receives; one keyword per CLI flag.
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
pub fn dataset<'py>(
    py: Python<'py>,
    envelope: Option<&str>,
    per_regime: Option<i64>,
    seed: Option<i128>,
    samples: Option<i64>,
    sensor_x: Option<f64>,
    panels: Option<i64>,
    quiet: bool,
) -> PyResult<(
    Bound<'py, PyArray2<f64>>,
    Vec<&'static str>,
    Vec<Bound<'py, PyDict>>,
)> {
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
        .unwrap_or_default();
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
        .map(|r| params_of(py, r, &config))
        .collect::<PyResult<_>>()?;
    Ok((signals, labels, params))
}

/// The parameters of one realization, named as the columns of `sim-publisher dataset --csv`
/// plus the distance and noise the field envelope draws.
fn params_of<'py>(
    py: Python<'py>,
    r: &Realization,
    config: &SensorConfig,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("id", r.id)?;
    d.set_item("label", r.label.name())?;
    match r.spec {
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
    d.set_item("warmup", r.warmup)?;
    d.set_item("h", r.h_over_l.unwrap_or(config.h_over_l))?;
    d.set_item("noise_snr", r.noise.map(|n| n.snr_db))?;
    d.set_item("noise_seed", r.noise.map(|n| n.seed))?;
    Ok(d)
}
