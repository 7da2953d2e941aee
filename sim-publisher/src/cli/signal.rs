//! `sim-publisher signal`: U'(t) of one wake as CSV `t,u` on stdout.
//!
//! ```text
//! sim-publisher signal --wake vk|rvk --gamma G --phase PH [--samples N] [--dt DT] [--sensor-x XC] [--panels P]
//!                      [--h H] [--noise-snr DB [--noise-seed S]]
//! sim-publisher signal --wake 2p --p P --x0 X --y0 Y --s S [--warmup T] [--gamma RATIO] [...]
//! ```
//! For 2S, `--gamma` is the strength `|Gamma|` (the sign follows from vk/rvk) and `--phase` the
//! near-row vortex's x/L at t = 0. For 2p, `--gamma` is the ratio `Gamma_1/S` (default 3/7) and
//! vortex 2 is at x = 0 at the start of the warm-up.

use pipeline::cli::BadArgument;

use super::limits;
use sim_physics::body::Side;
use sim_physics::signal::{SensorConfig, SensorModel, add_sensor_noise};
use sim_physics::wake::pair::GAMMA_RATIO;
use sim_physics::wake::{StreetKind, WakeSpec};
use std::io::Write;

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Wake type: vk, rvk or 2p.
    #[arg(long)]
    wake: String,
    /// 2S: strength |Gamma| in (0, 100]; 2p: strength ratio gamma in (0, 1/2] (default 3/7).
    #[arg(long, value_parser = pipeline::cli::range::f64_above(0.0, limits::GAMMA_ABS_MAX))]
    gamma: Option<f64>,
    /// 2S: near-row vortex x/L at t = 0, [-1000, 1000].
    #[arg(long, default_value_t = 0.0, value_parser = pipeline::cli::range::f64_in(limits::PHASE.0, limits::PHASE.1))]
    phase: f64,
    /// 2p: vertical impulse P, one of the protocol's set (0, -0.55, ..., -0.95).
    #[arg(long = "p", value_parser = pipeline::cli::range::f64_in(limits::IMPULSE.0, limits::IMPULSE.1))]
    impulse_p: Option<f64>,
    /// 2p: initial X, [-pi, pi].
    #[arg(long, value_parser = pipeline::cli::range::f64_in(limits::X0.0, limits::X0.1))]
    x0: Option<f64>,
    /// 2p: initial Y, [-10, 10].
    #[arg(long, value_parser = pipeline::cli::range::f64_in(limits::Y0.0, limits::Y0.1))]
    y0: Option<f64>,
    /// 2p: total strength S, (0, 10].
    #[arg(long = "s", value_parser = pipeline::cli::range::f64_above(0.0, limits::STRENGTH_S_MAX))]
    strength_s: Option<f64>,
    /// 2p: warm-up before the window (time units), [0, 1000].
    #[arg(long, default_value_t = 0.0, value_parser = pipeline::cli::range::f64_in(limits::WARMUP.0, limits::WARMUP.1))]
    warmup: f64,
    /// Samples in the window, 1..=2^20.
    #[arg(long, default_value_t = 4096, value_parser = pipeline::cli::range::int_in(limits::SAMPLES.0, limits::SAMPLES.1))]
    samples: usize,
    /// Sampling interval, (0, 1].
    #[arg(long, default_value_t = 0.01, value_parser = pipeline::cli::range::f64_above(0.0, limits::DT_MAX))]
    dt: f64,
    /// Sensor position x/c, [0, 1].
    #[arg(long = "sensor-x", default_value_t = 0.5, value_parser = pipeline::cli::range::f64_in(0.0, 1.0))]
    sensor_x: f64,
    /// Sensor side: lower (wake side) or upper.
    #[arg(long, default_value = "lower")]
    side: String,
    /// Panel count, even, 4..=1000.
    #[arg(long, default_value_t = 40, value_parser = pipeline::cli::range::int_in(limits::PANELS.0, limits::PANELS.1))]
    panels: usize,
    /// Closest-vortex distance below the body, in units of L, [0.1, 5] (the protocol's 0.2;
    /// closer, the near row would cross the body).
    #[arg(long = "h", default_value_t = 0.2, value_parser = pipeline::cli::range::f64_in(limits::H_OVER_L.0, limits::H_OVER_L.1))]
    h: f64,
    /// White sensor noise at this SNR (dB) against the window's U' standard deviation,
    /// [-40, 120].
    #[arg(long = "noise-snr", value_parser = pipeline::cli::range::f64_in(limits::SNR_DB.0, limits::SNR_DB.1))]
    noise_snr: Option<f64>,
    /// Seed of the sensor noise.
    #[arg(long = "noise-seed", default_value_t = 0)]
    noise_seed: u64,
}

/// Parses `lower`/`upper`.
pub fn parse_side(side: &str) -> anyhow::Result<Side> {
    match side.to_ascii_lowercase().as_str() {
        "lower" => Ok(Side::Lower),
        "upper" => Ok(Side::Upper),
        other => Err(BadArgument(format!(
            "unknown side '{other}' (expected lower or upper)"
        )))?,
    }
}

fn spec_of(args: &Args) -> anyhow::Result<WakeSpec> {
    let need = |v: Option<f64>, name: &str| {
        v.ok_or_else(|| BadArgument(format!("--wake 2p needs --{name}")))
    };
    let spec = match args.wake.to_ascii_lowercase().as_str() {
        "vk" | "rvk" => {
            let kind = if args.wake.eq_ignore_ascii_case("vk") {
                StreetKind::Vk
            } else {
                StreetKind::Rvk
            };
            let gamma = args.gamma.ok_or_else(|| {
                BadArgument("--wake vk|rvk needs --gamma (the strength |Gamma|)".into())
            })?;
            WakeSpec::two_s(kind, gamma, args.phase)
        }
        "2p" => {
            let gamma = args.gamma.unwrap_or(GAMMA_RATIO);
            pipeline::cli::require(gamma > 0.0 && gamma <= 0.5, || {
                format!("--gamma {gamma}: the strength ratio must be in (0, 1/2]")
            })?;
            let impulse_p = need(args.impulse_p, "p")?;
            limits::impulse_in_set(impulse_p)?;
            WakeSpec::TwoP {
                gamma,
                impulse_p,
                x0: need(args.x0, "x0")?,
                y0: need(args.y0, "y0")?,
                strength_s: need(args.strength_s, "s")?,
            }
        }
        other => Err(BadArgument(format!(
            "unknown wake '{other}' (expected vk, rvk or 2p)"
        )))?,
    };
    spec.validate().map_err(|e| BadArgument(e.to_string()))?;
    Ok(spec)
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let spec = spec_of(&args)?;
    limits::even_panels(args.panels)?;
    let config = SensorConfig {
        samples: args.samples,
        dt: args.dt,
        sensor_x: args.sensor_x,
        side: parse_side(&args.side)?,
        panels: args.panels,
        ..SensorConfig::default()
    };
    let model = SensorModel::new(&config)?;
    let mut signal = model.simulate_placed(&spec, args.warmup, spec.truth_label(), args.h)?;
    if let Some(snr) = args.noise_snr {
        add_sensor_noise(&mut signal.samples, snr, args.noise_seed);
    }
    if let Some(i) = signal.samples.iter().position(|u| !u.is_finite()) {
        anyhow::bail!(
            "the simulation gave a non-finite U' at t = {} (sample {i}); nothing was printed",
            i as f64 * config.dt
        );
    }
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    writeln!(out, "t,u")?;
    for (i, u) in signal.samples.iter().enumerate() {
        writeln!(out, "{},{u}", i as f64 * config.dt)?;
    }
    out.flush()?;
    Ok(())
}
