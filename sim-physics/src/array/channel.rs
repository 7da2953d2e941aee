//! Channel lists: what each sensor of an array measures and the names that say so
//! (conventions §10).
//!
//! - `u:X:SIDE`: the velocity U' at the collocation point nearest `x/c = X` on `SIDE`
//!   (`lower` or `upper`), as the single sensor of conventions §3.
//! - `p:X1:X2:SIDE`: the canal pressure difference `Cp'` between the pores nearest `X1` and
//!   `X2` on `SIDE`.
//!
//! A list is comma-separated; `lateral-line` names [`LATERAL_LINE`]. Names are kept exactly as
//! written, so output columns carry the user's spelling.

use crate::body::Side;
use serde::{Deserialize, Serialize};

/// One channel, as a small plain value.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Channel {
    /// Superficial neuromast: U' at x/c on a side.
    Velocity {
        /// Requested x/c, [0, 1].
        x: f64,
        /// Surface.
        side: Side,
    },
    /// Canal neuromast: `Cp'` between the pores at `x1` and `x2` (from the first to the second).
    Pressure {
        /// First pore x/c.
        x1: f64,
        /// Second pore x/c.
        x2: f64,
        /// Surface.
        side: Side,
    },
}

/// The default lateral line: on each flank, velocity sensors at x/c = 0.2, 0.5 and 0.8 and
/// the two canals between neighbouring sensors (10 channels).
pub const LATERAL_LINE: [Channel; 10] = {
    use Channel::{Pressure as P, Velocity as V};
    use Side::{Lower as L, Upper as U};
    [
        V { x: 0.2, side: L },
        V { x: 0.5, side: L },
        V { x: 0.8, side: L },
        P {
            x1: 0.2,
            x2: 0.5,
            side: L,
        },
        P {
            x1: 0.5,
            x2: 0.8,
            side: L,
        },
        V { x: 0.2, side: U },
        V { x: 0.5, side: U },
        V { x: 0.8, side: U },
        P {
            x1: 0.2,
            x2: 0.5,
            side: U,
        },
        P {
            x1: 0.5,
            x2: 0.8,
            side: U,
        },
    ]
};

/// The name of the default lateral line in channel lists.
pub const LATERAL_LINE_NAME: &str = "lateral-line";

/// Most channels in one list.
pub const MAX_CHANNELS: usize = 64;

/// Why a channel list cannot be read.
#[derive(Clone, Debug, PartialEq)]
pub enum ChannelError {
    /// The list is empty.
    Empty,
    /// More than [`MAX_CHANNELS`] channels.
    TooMany(usize),
    /// A channel is not `u:X:SIDE` or `p:X1:X2:SIDE`.
    Syntax(String),
    /// A position is not a number in [0, 1].
    Position(String),
    /// The side is not `lower` or `upper`.
    Side(String),
}

impl std::fmt::Display for ChannelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ChannelError::Empty => write!(f, "the channel list is empty"),
            ChannelError::TooMany(n) => {
                write!(f, "{n} channels, more than {MAX_CHANNELS}")
            }
            ChannelError::Syntax(c) => write!(
                f,
                "channel '{c}' is not u:X:SIDE or p:X1:X2:SIDE (SIDE lower|upper) or {LATERAL_LINE_NAME}"
            ),
            ChannelError::Position(c) => {
                write!(f, "channel '{c}': positions x/c must be numbers in [0, 1]")
            }
            ChannelError::Side(c) => {
                write!(f, "channel '{c}': unknown side (expected lower or upper)")
            }
        }
    }
}

impl std::error::Error for ChannelError {}

impl Channel {
    /// The surface the channel sits on.
    pub fn side(&self) -> Side {
        match *self {
            Channel::Velocity { side, .. } | Channel::Pressure { side, .. } => side,
        }
    }

    /// True for a pressure (canal) channel.
    pub fn is_pressure(&self) -> bool {
        matches!(self, Channel::Pressure { .. })
    }

    /// The canonical name, `u:X:SIDE` or `p:X1:X2:SIDE` (shortest round-trip decimals).
    pub fn name(&self) -> String {
        match *self {
            Channel::Velocity { x, side } => format!("u:{x}:{}", side.name()),
            Channel::Pressure { x1, x2, side } => format!("p:{x1}:{x2}:{}", side.name()),
        }
    }

    /// The same channel on the other side (the mirror in the chord line).
    pub fn mirrored(&self) -> Channel {
        let other = |s: Side| match s {
            Side::Lower => Side::Upper,
            Side::Upper => Side::Lower,
        };
        match *self {
            Channel::Velocity { x, side } => Channel::Velocity {
                x,
                side: other(side),
            },
            Channel::Pressure { x1, x2, side } => Channel::Pressure {
                x1,
                x2,
                side: other(side),
            },
        }
    }

    /// Parses one channel, `u:X:SIDE` or `p:X1:X2:SIDE`.
    pub fn parse(text: &str) -> Result<Channel, ChannelError> {
        let parts: Vec<&str> = text.split(':').collect();
        let position = |s: &str| {
            s.parse::<f64>()
                .ok()
                .filter(|x| (0.0..=1.0).contains(x))
                .ok_or_else(|| ChannelError::Position(text.to_string()))
        };
        let side = |s: &str| match s {
            "lower" => Ok(Side::Lower),
            "upper" => Ok(Side::Upper),
            _ => Err(ChannelError::Side(text.to_string())),
        };
        match parts.as_slice() {
            ["u", x, s] => Ok(Channel::Velocity {
                x: position(x)?,
                side: side(s)?,
            }),
            ["p", x1, x2, s] => Ok(Channel::Pressure {
                x1: position(x1)?,
                x2: position(x2)?,
                side: side(s)?,
            }),
            _ => Err(ChannelError::Syntax(text.to_string())),
        }
    }
}

/// A list of channels with the names they were written as.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChannelList {
    /// Column names, as written (canonical for [`LATERAL_LINE`]).
    pub names: Vec<String>,
    /// The channels, in the same order.
    pub channels: Vec<Channel>,
}

impl ChannelList {
    /// The default lateral line.
    pub fn lateral_line() -> Self {
        Self::of(&LATERAL_LINE)
    }

    /// A list with canonical names.
    pub fn of(channels: &[Channel]) -> Self {
        Self {
            names: channels.iter().map(Channel::name).collect(),
            channels: channels.to_vec(),
        }
    }

    /// Parses `lateral-line` or a comma-separated list of channels.
    pub fn parse(text: &str) -> Result<Self, ChannelError> {
        let text = text.trim();
        if text == LATERAL_LINE_NAME {
            return Ok(Self::lateral_line());
        }
        if text.is_empty() {
            return Err(ChannelError::Empty);
        }
        let names: Vec<String> = text.split(',').map(|s| s.trim().to_string()).collect();
        if names.len() > MAX_CHANNELS {
            return Err(ChannelError::TooMany(names.len()));
        }
        let channels = names
            .iter()
            .map(|n| Channel::parse(n))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { names, channels })
    }

    /// Number of channels.
    pub fn len(&self) -> usize {
        self.channels.len()
    }

    /// True when there is no channel.
    pub fn is_empty(&self) -> bool {
        self.channels.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_names_and_round_trips_the_lateral_line() {
        let list = ChannelList::parse("u:0.2:lower,p:0.1:0.3:lower").unwrap();
        assert_eq!(list.names, ["u:0.2:lower", "p:0.1:0.3:lower"]);
        assert_eq!(
            list.channels[1],
            Channel::Pressure {
                x1: 0.1,
                x2: 0.3,
                side: Side::Lower
            }
        );
        let ll = ChannelList::parse("lateral-line").unwrap();
        let again = ChannelList::parse(&ll.names.join(",")).unwrap();
        assert_eq!(ll, again);
        assert_eq!(ll.names[3], "p:0.2:0.5:lower");
    }

    #[test]
    fn rejects_bad_channels() {
        for bad in [
            "",
            "u:0.2",
            "v:0.2:lower",
            "u:1.2:lower",
            "u:0.2:left",
            "p:0.1:x:upper",
        ] {
            assert!(ChannelList::parse(bad).is_err(), "{bad}");
        }
    }
}
