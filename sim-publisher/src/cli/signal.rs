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
use sim_physics::signal_args::{ArgError, SignalArgs, WakeArgs};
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

/// The checks and the simulation are `sim_physics::signal_args`'s, shared with the Python
/// module; a bad argument is its one line with exit 2.
fn arg_error(e: ArgError) -> anyhow::Error {
    match e {
        ArgError::Bad(line) => BadArgument(line).into(),
        other => other.into(),
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let spec = WakeArgs {
        wake: &args.wake,
        gamma: args.gamma,
        phase: args.phase,
        impulse_p: args.impulse_p,
        x0: args.x0,
        y0: args.y0,
        strength_s: args.strength_s,
    }
    .spec()
    .map_err(arg_error)?;
    limits::even_panels(args.panels)?;
    let signal = SignalArgs {
        spec,
        warmup: args.warmup,
        samples: args.samples,
        dt: args.dt,
        sensor_x: args.sensor_x,
        panels: args.panels,
        h_over_l: args.h,
        side: &args.side,
        yaw_deg: args.yaw,
        channels: args.channels.as_deref(),
        noise_snr: args.noise_snr,
        noise_seed: args.noise_seed,
    }
    .simulate()
    .map_err(arg_error)?;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    writeln!(out, "t,{}", signal.names.join(","))?;
    for i in 0..args.samples {
        write!(out, "{}", i as f64 * args.dt)?;
        for ch in &signal.channels {
            write!(out, ",{}", ch[i])?;
        }
        writeln!(out)?;
    }
    out.flush()?;
    Ok(())
}
