//! Wake labels: the five regimes of the paper, and the four classes the kNN vote is taken over.

use serde::{Deserialize, Serialize};

/// The five wake regimes a classification can end in. The discriminants are the on-disk and
/// on-wire byte values: never renumber them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[repr(u8)]
pub enum WakeLabel {
    /// 2S von Kármán (drag) street: near row turns clockwise.
    Vk = 0,
    /// 2S reverse von Kármán (thrust) street.
    Rvk = 1,
    /// 2P exchanging regime.
    E1 = 2,
    /// 2P orbiting regime around the (1,4) opposite-signed pair.
    O1 = 3,
    /// 2P orbiting regime of the like-signed pair (1,2).
    O2 = 4,
}

impl WakeLabel {
    /// All labels, in discriminant order.
    pub const ALL: [WakeLabel; 5] = [
        WakeLabel::Vk,
        WakeLabel::Rvk,
        WakeLabel::E1,
        WakeLabel::O1,
        WakeLabel::O2,
    ];

    /// The byte stored in libraries and messages.
    pub const fn to_u8(self) -> u8 {
        self as u8
    }

    /// Inverse of [`WakeLabel::to_u8`]; `None` for any other byte.
    pub const fn from_u8(byte: u8) -> Option<Self> {
        match byte {
            0 => Some(WakeLabel::Vk),
            1 => Some(WakeLabel::Rvk),
            2 => Some(WakeLabel::E1),
            3 => Some(WakeLabel::O1),
            4 => Some(WakeLabel::O2),
            _ => None,
        }
    }

    /// The paper's name: `vK`, `rvK`, `E1`, `O1`, `O2`.
    pub const fn name(self) -> &'static str {
        match self {
            WakeLabel::Vk => "vK",
            WakeLabel::Rvk => "rvK",
            WakeLabel::E1 => "E1",
            WakeLabel::O1 => "O1",
            WakeLabel::O2 => "O2",
        }
    }

    /// Parses the paper's name, case-insensitively.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|l| l.name().eq_ignore_ascii_case(name))
    }

    /// The class the kNN vote pools this label into (vK and rvK are both 2S).
    pub const fn vote_class(self) -> VoteClass {
        match self {
            WakeLabel::Vk | WakeLabel::Rvk => VoteClass::TwoS,
            WakeLabel::E1 => VoteClass::E1,
            WakeLabel::O1 => VoteClass::O1,
            WakeLabel::O2 => VoteClass::O2,
        }
    }
}

impl core::fmt::Display for WakeLabel {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// The four classes of the kNN majority vote (conventions §9): the sign rule later splits 2S.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[repr(u8)]
pub enum VoteClass {
    /// Either 2S street; vK or rvK is decided by the sign rule.
    TwoS = 0,
    /// 2P exchanging.
    E1 = 1,
    /// 2P orbiting (1,4).
    O1 = 2,
    /// 2P orbiting (1,2).
    O2 = 3,
}

impl VoteClass {
    /// Number of vote classes.
    pub const COUNT: usize = 4;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn byte_round_trip_and_names() {
        for label in WakeLabel::ALL {
            assert_eq!(WakeLabel::from_u8(label.to_u8()), Some(label));
            assert_eq!(WakeLabel::parse(label.name()), Some(label));
        }
        assert_eq!(WakeLabel::from_u8(5), None);
        assert_eq!(WakeLabel::parse("rvk"), Some(WakeLabel::Rvk));
        assert_eq!(WakeLabel::Rvk.vote_class(), VoteClass::TwoS);
    }
}
