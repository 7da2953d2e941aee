//! One signal as `sim-publisher signal` asks for it: the wake its arguments name, the side,
//! yaw and channels, checked, then simulated with the sensor noise it asks for.
//!
//! The command line and the Python module's `signal` both call this, so they refuse the same
//! values with the same one-line message ([`ArgError::Bad`]) and give the same samples bit for
//! bit. The ranges of single numbers are checked before, by the front ends' value parsers; the
//! checks here are those that need several arguments together or a name.

use crate::array::noise::{add_floor_noise, floor_sigma};
use crate::array::{ArrayError, ArrayModel, Channel, ChannelList, Geometry, WakeSide};
use crate::body::Side;
use crate::signal::{SensorConfig, SensorModel, SignalError, add_sensor_noise};
use crate::wake::pair::{GAMMA_RATIO, IMPULSE_SET};
use crate::wake::{StreetKind, WakeSpec};

/// Why a signal's arguments give no signal.
#[derive(Clone, Debug, PartialEq)]
pub enum ArgError {
    /// A value or a combination the caller chose cannot be simulated: the command line's
    /// one-line message (it exits 2 with it).
    Bad(String),
    /// The single-sensor simulation failed.
    Signal(SignalError),
    /// The array simulation failed, for a reason other than the caller's geometry or pores.
    Array(ArrayError),
    /// A sample is not finite (nothing is returned).
    NonFinite {
        /// `U'`, or the channel's name.
        what: String,
        /// Its time.
        t: f64,
        /// Its index.
        sample: usize,
    },
}

impl std::fmt::Display for ArgError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ArgError::Bad(line) => f.write_str(line),
            ArgError::Signal(e) => write!(f, "{e}"),
            ArgError::Array(e) => write!(f, "{e}"),
            ArgError::NonFinite { what, t, sample } => write!(
                f,
                "the simulation gave a non-finite {what} at t = {t} (sample {sample}); nothing \
                 was printed"
            ),
        }
    }
}

impl std::error::Error for ArgError {
    /// The wrapped error's own cause: this error already says what the wrapped one says.
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ArgError::Signal(e) => std::error::Error::source(e),
            ArgError::Array(e) => std::error::Error::source(e),
            _ => None,
        }
    }
}

impl From<SignalError> for ArgError {
    fn from(e: SignalError) -> Self {
        ArgError::Signal(e)
    }
}

/// An array error the caller caused (the geometry, the pores, an empty list) is a bad
/// argument; the others are failures.
impl From<ArrayError> for ArgError {
    fn from(e: ArrayError) -> Self {
        match e {
            ArrayError::Geometry(_) | ArrayError::SamePore(_) | ArrayError::NoChannels => {
                ArgError::Bad(e.to_string())
            }
            other => ArgError::Array(other),
        }
    }
}

/// The wake arguments of `signal`: `--wake` and the parameters of its kind.
#[derive(Clone, Copy, Debug)]
pub struct WakeArgs<'a> {
    /// `vk`, `rvk` or `2p` (any case).
    pub wake: &'a str,
    /// 2S: the strength `|Gamma|` (required); 2P: the ratio `Gamma_1 / S` (default 3/7).
    pub gamma: Option<f64>,
    /// 2S: the near-row vortex's x/L at t = 0.
    pub phase: f64,
    /// 2P: the impulse P, one of [`IMPULSE_SET`].
    pub impulse_p: Option<f64>,
    /// 2P: initial X.
    pub x0: Option<f64>,
    /// 2P: initial Y.
    pub y0: Option<f64>,
    /// 2P: total strength S.
    pub strength_s: Option<f64>,
}

impl WakeArgs<'_> {
    /// The wake, or the line the command line refuses it with.
    pub fn spec(&self) -> Result<WakeSpec, ArgError> {
        let bad = |line: String| ArgError::Bad(line);
        let need =
            |v: Option<f64>, name: &str| v.ok_or_else(|| bad(format!("--wake 2p needs --{name}")));
        let spec = match self.wake.to_ascii_lowercase().as_str() {
            "vk" | "rvk" => {
                let kind = if self.wake.eq_ignore_ascii_case("vk") {
                    StreetKind::Vk
                } else {
                    StreetKind::Rvk
                };
                let gamma = self.gamma.ok_or_else(|| {
                    bad("--wake vk|rvk needs --gamma (the strength |Gamma|)".into())
                })?;
                WakeSpec::two_s(kind, gamma, self.phase)
            }
            "2p" => {
                let gamma = self.gamma.unwrap_or(GAMMA_RATIO);
                if !(gamma > 0.0 && gamma <= 0.5) {
                    return Err(bad(format!(
                        "--gamma {gamma}: the strength ratio must be in (0, 1/2]"
                    )));
                }
                let impulse_p = need(self.impulse_p, "p")?;
                if !crate::wake::pair::impulse_in_set(impulse_p) {
                    return Err(bad(format!(
                        "--p {impulse_p}: the impulse must be one of {IMPULSE_SET:?}"
                    )));
                }
                WakeSpec::TwoP {
                    gamma,
                    impulse_p,
                    x0: need(self.x0, "x0")?,
                    y0: need(self.y0, "y0")?,
                    strength_s: need(self.strength_s, "s")?,
                }
            }
            other => {
                return Err(bad(format!(
                    "unknown wake '{other}' (expected vk, rvk or 2p)"
                )));
            }
        };
        spec.validate().map_err(|e| bad(e.to_string()))?;
        Ok(spec)
    }
}

/// `--side`: the wake's side (`below`, `above`), or, without channels, the single sensor's
/// surface (`lower`, `upper`: the wake below), in any case.
pub fn parse_side(side: &str, channels: bool) -> Result<(WakeSide, Option<Side>), ArgError> {
    let lower = side.to_ascii_lowercase();
    if let Some(w) = WakeSide::parse(&lower) {
        return Ok((w, None));
    }
    match (channels, lower.as_str()) {
        (false, "lower") => Ok((WakeSide::Below, Some(Side::Lower))),
        (false, "upper") => Ok((WakeSide::Below, Some(Side::Upper))),
        _ => Err(ArgError::Bad(format!(
            "unknown side '{side}' (expected below or above{})",
            if channels {
                ""
            } else {
                ", or lower|upper for the single sensor"
            }
        ))),
    }
}

/// The arguments of one signal after the wake's: the window, the body, where the wake passes
/// and what is measured.
#[derive(Clone, Copy, Debug)]
pub struct SignalArgs<'a> {
    /// The wake ([`WakeArgs::spec`]).
    pub spec: WakeSpec,
    /// 2P: warm-up before the window.
    pub warmup: f64,
    /// Samples in the window.
    pub samples: usize,
    /// Sampling interval.
    pub dt: f64,
    /// The single sensor's x/c (unused with channels).
    pub sensor_x: f64,
    /// Panel count (even).
    pub panels: usize,
    /// Closest-vortex distance in the wake's own frame, units of L.
    pub h_over_l: f64,
    /// `--side`, see [`parse_side`].
    pub side: &'a str,
    /// Yaw, degrees.
    pub yaw_deg: f64,
    /// `--channels`: a channel list or `lateral-line`; `None`: the single sensor.
    pub channels: Option<&'a str>,
    /// Sensor noise SNR, dB: against the window's deviation for the single sensor, the noise
    /// floor against the reference wake per channel with channels.
    pub noise_snr: Option<f64>,
    /// Seed of the noise.
    pub noise_seed: u64,
}

/// A simulated signal: one column per channel.
#[derive(Clone, Debug, PartialEq)]
pub struct Columns {
    /// Column names: `u` without channels, else the channels as written.
    pub names: Vec<String>,
    /// `channels[c][i]`: column c at `t = i dt`.
    pub channels: Vec<Vec<f64>>,
}

impl SignalArgs<'_> {
    /// The signal `sim-publisher signal` prints for these arguments. Without channels, the wake
    /// below and no yaw it is today's single sensor (`SensorModel`); otherwise the array model.
    pub fn simulate(&self) -> Result<Columns, ArgError> {
        let (wake_side, sensor_side) = parse_side(self.side, self.channels.is_some())?;
        let geometry = Geometry {
            side: wake_side,
            yaw_deg: self.yaw_deg,
        };
        if self.channels.is_none() && geometry.is_paper() {
            return self.simulate_single(sensor_side.unwrap_or(Side::Lower));
        }
        // Without channels the one column is the sensor on the wake's side.
        let (names, list) = match self.channels {
            Some(text) => {
                let list = ChannelList::parse(text).map_err(|e| ArgError::Bad(e.to_string()))?;
                (list.names.clone(), list)
            }
            None => {
                let side = sensor_side.unwrap_or(match wake_side {
                    WakeSide::Below => Side::Lower,
                    WakeSide::Above => Side::Upper,
                });
                let list = ChannelList::of(&[Channel::Velocity {
                    x: self.sensor_x,
                    side,
                }]);
                (vec!["u".to_string()], list)
            }
        };
        let config = SensorConfig {
            samples: self.samples,
            dt: self.dt,
            panels: self.panels,
            ..SensorConfig::default()
        };
        let model = ArrayModel::new(&config, geometry, &list)?;
        let spec = &self.spec;
        let mut signal = model.simulate(spec, self.warmup, spec.truth_label(), self.h_over_l)?;
        if let Some(snr) = self.noise_snr {
            if self.channels.is_some() {
                let reference = model.reference_std()?;
                add_floor_noise(
                    &mut signal.channels,
                    &floor_sigma(&reference, snr),
                    self.noise_seed,
                );
            } else {
                add_sensor_noise(&mut signal.channels[0], snr, self.noise_seed);
            }
        }
        for (name, ch) in list.names.iter().zip(&signal.channels) {
            finite(ch, name, self.dt)?;
        }
        Ok(Columns {
            names,
            channels: signal.channels,
        })
    }

    /// Today's single sensor, wake below without yaw: one column `u`.
    fn simulate_single(&self, side: Side) -> Result<Columns, ArgError> {
        let config = SensorConfig {
            samples: self.samples,
            dt: self.dt,
            sensor_x: self.sensor_x,
            side,
            panels: self.panels,
            ..SensorConfig::default()
        };
        let model = SensorModel::new(&config)?;
        let spec = &self.spec;
        let mut signal =
            model.simulate_placed(spec, self.warmup, spec.truth_label(), self.h_over_l)?;
        if let Some(snr) = self.noise_snr {
            add_sensor_noise(&mut signal.samples, snr, self.noise_seed);
        }
        finite(&signal.samples, "U'", self.dt)?;
        Ok(Columns {
            names: vec!["u".to_string()],
            channels: vec![signal.samples],
        })
    }
}

/// Refuses a column with a non-finite sample, naming the first.
fn finite(column: &[f64], what: &str, dt: f64) -> Result<(), ArgError> {
    match column.iter().position(|x| !x.is_finite()) {
        Some(sample) => Err(ArgError::NonFinite {
            what: what.to_string(),
            t: sample as f64 * dt,
            sample,
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_p(impulse_p: f64) -> WakeArgs<'static> {
        WakeArgs {
            wake: "2P",
            gamma: None,
            phase: 0.0,
            impulse_p: Some(impulse_p),
            x0: Some(0.5),
            y0: Some(1.0),
            strength_s: Some(0.8),
        }
    }

    #[test]
    fn wakes_are_named_in_any_case_and_refused_with_one_line() {
        assert!(matches!(
            two_p(-0.9).spec(),
            Ok(WakeSpec::TwoP { gamma, .. }) if gamma == GAMMA_RATIO
        ));
        let refused = |args: WakeArgs<'_>| args.spec().unwrap_err().to_string();
        assert_eq!(
            refused(two_p(-0.75)),
            "--p -0.75: the impulse must be one of [0.0, -0.55, -0.605, -0.71, -0.803, -0.85, \
             -0.9, -0.95]"
        );
        assert_eq!(
            refused(WakeArgs {
                strength_s: None,
                ..two_p(-0.9)
            }),
            "--wake 2p needs --s"
        );
        assert_eq!(
            refused(WakeArgs {
                gamma: Some(0.7),
                ..two_p(-0.9)
            }),
            "--gamma 0.7: the strength ratio must be in (0, 1/2]"
        );
        let vk = WakeArgs {
            wake: "VK",
            gamma: None,
            ..two_p(0.0)
        };
        assert_eq!(
            refused(vk),
            "--wake vk|rvk needs --gamma (the strength |Gamma|)"
        );
        assert_eq!(
            refused(WakeArgs {
                wake: "Karman",
                ..vk
            }),
            "unknown wake 'karman' (expected vk, rvk or 2p)"
        );
    }

    #[test]
    fn sides_are_the_wakes_and_with_one_sensor_also_its_surface() {
        assert_eq!(parse_side("Above", true), Ok((WakeSide::Above, None)));
        assert_eq!(
            parse_side("upper", false),
            Ok((WakeSide::Below, Some(Side::Upper)))
        );
        assert_eq!(
            parse_side("upper", true).unwrap_err().to_string(),
            "unknown side 'upper' (expected below or above)"
        );
        assert_eq!(
            parse_side("Middle", false).unwrap_err().to_string(),
            "unknown side 'Middle' (expected below or above, or lower|upper for the single sensor)"
        );
    }
}
