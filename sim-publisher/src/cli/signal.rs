//! `sim-publisher signal`: U'(t) of one wake as CSV `t,u` on stdout.
//!
//! ```text
//! sim-publisher signal --wake vk|rvk --gamma G --phase PH [--samples N] [--dt DT] [--sensor-x XC] [--panels P]
//!                      [--h H] [--noise-snr DB [--noise-seed S]]
//! sim-publisher signal --wake 2p --p P --x0 X --y0 Y --s S [--warmup T] [--gamma RATIO] [...]
//! sim-publisher signal ... [--yaw DEG] [--side below|above] [--channels LIST|lateral-line]
//! ```
//! With `--channels` the CSV is `t,<channel>,...`, the names as given (conventions §10), and
//! `--noise-snr` is the sensor floor against the reference wake, per channel. Without it the
//! output is the single sensor's `t,u`; `--side lower|upper` then still picks its surface.
//! For 2S, `--gamma` is the strength `|Gamma|` (the sign follows from vk/rvk) and `--phase` the
//! near-row vortex's x/L at t = 0. For 2p, `--gamma` is the ratio `Gamma_1/S` (default 3/7) and
//! vortex 2 is at x = 0 at the start of the warm-up.

use pipeline::cli::BadArgument;

use super::limits;
use sim_physics::array::geometry::YAW_MAX_DEG;
use sim_physics::array::noise::{add_floor_noise, floor_sigma};
use sim_physics::array::{ArrayError, ArrayModel, Channel, ChannelList, Geometry, WakeSide};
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
    /// The wake's side of the chord line: below (default) or above (its mirror). Without
    /// --channels, lower or upper instead put the single sensor on that surface (wake below).
    #[arg(long, default_value = "below")]
    side: String,
    /// Yaw of the wake about the mid-chord point, degrees counter-clockwise, [-45, 45]
    /// (the wake must stay clear of the body: h >= 0.1 + 0.5 |sin yaw| chords).
    #[arg(long, default_value_t = 0.0, value_parser = pipeline::cli::range::f64_in(-YAW_MAX_DEG, YAW_MAX_DEG))]
    yaw: f64,
    /// Channels: lateral-line or a comma-separated list of u:X:SIDE (velocity at x/c = X) and
    /// p:X1:X2:SIDE (canal pressure from pore X1 to X2), X in [0, 1], SIDE lower|upper.
    #[arg(long)]
    channels: Option<String>,
    /// Panel count, even, 4..=1000.
    #[arg(long, default_value_t = 40, value_parser = pipeline::cli::range::int_in(limits::PANELS.0, limits::PANELS.1))]
    panels: usize,
    /// Closest-vortex distance from the chord line in the wake's own frame (below, before
    /// --side and --yaw), in units of L, [0.1, 5] (the protocol's 0.2; closer, the near row
    /// would cross the body).
    #[arg(long = "h", default_value_t = 0.2, value_parser = pipeline::cli::range::f64_in(limits::H_OVER_L.0, limits::H_OVER_L.1))]
    h: f64,
    /// White sensor noise at this SNR (dB), [-40, 120]: against the window's U' standard
    /// deviation; with --channels, a floor against each channel's reference-wake deviation.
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

/// `--side`: the wake's side, or (legacy, single sensor) the sensor's surface.
fn parse_wake_side(side: &str, channels: bool) -> anyhow::Result<(WakeSide, Option<Side>)> {
    let lower = side.to_ascii_lowercase();
    if let Some(w) = WakeSide::parse(&lower) {
        return Ok((w, None));
    }
    if !channels && (lower == "lower" || lower == "upper") {
        return Ok((WakeSide::Below, Some(parse_side(&lower)?)));
    }
    Err(BadArgument(format!(
        "unknown side '{side}' (expected below or above{})",
        if channels {
            ""
        } else {
            ", or lower|upper for the single sensor"
        }
    )))?
}

/// An array error the user caused (geometry, pores) is a bad argument.
fn array_error(e: ArrayError) -> anyhow::Error {
    match e {
        ArrayError::Geometry(_) | ArrayError::SamePore(_) | ArrayError::NoChannels => {
            BadArgument(e.to_string()).into()
        }
        other => other.into(),
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let spec = spec_of(&args)?;
    limits::even_panels(args.panels)?;
    let (wake_side, sensor_side) = parse_wake_side(&args.side, args.channels.is_some())?;
    let geometry = Geometry {
        side: wake_side,
        yaw_deg: args.yaw,
    };
    if args.channels.is_none() && geometry.is_paper() {
        return run_single(&args, &spec, sensor_side.unwrap_or(Side::Lower));
    }
    // Without --channels the one column is the sensor on the wake's side.
    let (header, list) = match &args.channels {
        Some(text) => {
            let list = ChannelList::parse(text).map_err(|e| BadArgument(e.to_string()))?;
            (list.names.join(","), list)
        }
        None => {
            let side = sensor_side.unwrap_or(match wake_side {
                WakeSide::Below => Side::Lower,
                WakeSide::Above => Side::Upper,
            });
            let list = ChannelList::of(&[Channel::Velocity {
                x: args.sensor_x,
                side,
            }]);
            ("u".to_string(), list)
        }
    };
    let config = SensorConfig {
        samples: args.samples,
        dt: args.dt,
        panels: args.panels,
        ..SensorConfig::default()
    };
    let model = ArrayModel::new(&config, geometry, &list).map_err(array_error)?;
    let mut signal = model
        .simulate(&spec, args.warmup, spec.truth_label(), args.h)
        .map_err(array_error)?;
    if let Some(snr) = args.noise_snr {
        if args.channels.is_some() {
            let reference = model.reference_std().map_err(array_error)?;
            add_floor_noise(
                &mut signal.channels,
                &floor_sigma(&reference, snr),
                args.noise_seed,
            );
        } else {
            add_sensor_noise(&mut signal.channels[0], snr, args.noise_seed);
        }
    }
    for (c, ch) in signal.channels.iter().enumerate() {
        if let Some(i) = ch.iter().position(|u| !u.is_finite()) {
            anyhow::bail!(
                "the simulation gave a non-finite {} at t = {} (sample {i}); nothing was printed",
                list.names[c],
                i as f64 * config.dt
            );
        }
    }
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    writeln!(out, "t,{header}")?;
    for i in 0..config.samples {
        write!(out, "{}", i as f64 * config.dt)?;
        for ch in &signal.channels {
            write!(out, ",{}", ch[i])?;
        }
        writeln!(out)?;
    }
    out.flush()?;
    Ok(())
}

/// Today's single sensor, wake below without yaw: `t,u`.
fn run_single(args: &Args, spec: &WakeSpec, side: Side) -> anyhow::Result<()> {
    let config = SensorConfig {
        samples: args.samples,
        dt: args.dt,
        sensor_x: args.sensor_x,
        side,
        panels: args.panels,
        ..SensorConfig::default()
    };
    let model = SensorModel::new(&config)?;
    let mut signal = model.simulate_placed(spec, args.warmup, spec.truth_label(), args.h)?;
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
