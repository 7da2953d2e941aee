//! What an array library was built for (its channels, in column order, with their scales)
//! and the rules it answers with (k, when to say `unknown`, how wide its intervals are).

use serde::{Deserialize, Serialize};

use crate::config::{
    ARRAY_CHANNEL_NAME_LEN, ARRAY_DECIMATION, ARRAY_MAX_CHANNELS, ARRAY_MAX_FEATURES,
    ARRAY_MODEL_MAX_HIDDEN, DT, DT_TOLERANCE, K_MAX, WINDOW_LEN,
};
use crate::features::field::FIELD_DIM;
use crate::label::WakeLabel;
use crate::library::LibraryError;

/// One channel of the library's array.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArrayChannel {
    /// The channel's name as the simulator and the CSV header write it (`u:0.5:lower`).
    pub name: heapless::String<ARRAY_CHANNEL_NAME_LEN>,
    /// A velocity channel (`u:`), else a canal pressure channel (`p:`): the regime features
    /// are read from a velocity channel when one is healthy.
    pub velocity: bool,
    /// The channel's standard deviation for the reference wake (conventions §10): amplitudes
    /// are measured in it, so channels of different kinds compare, and a dead channel is one
    /// far below it.
    pub scale: f32,
}

impl ArrayChannel {
    /// The flank the channel's name ends with (`:lower` below, `:upper` above), and the rest
    /// of the name: the channel's place on that flank.
    pub fn flank(&self) -> Option<(WakeSide, &str)> {
        let n = self.name.as_str();
        if let Some(place) = n.strip_suffix(":lower") {
            Some((WakeSide::Below, place))
        } else {
            n.strip_suffix(":upper")
                .map(|place| (WakeSide::Above, place))
        }
    }
}

/// The mirror image in the chord line of every channel of `channels` (the channel at the same
/// place on the other flank), when every channel has one in the list: then a wake above reads
/// on the channels as its mirror image below reads on their mirrors.
pub fn mirror_map(channels: &[ArrayChannel]) -> Option<[usize; ARRAY_MAX_CHANNELS]> {
    let mut map = [0usize; ARRAY_MAX_CHANNELS];
    if channels.is_empty() || channels.len() > ARRAY_MAX_CHANNELS {
        return None;
    }
    for (i, ch) in channels.iter().enumerate() {
        let (side, place) = ch.flank()?;
        map[i] = channels.iter().position(|o| {
            o.flank()
                .is_some_and(|(s, p)| s != side && p == place && o.velocity == ch.velocity)
        })?;
    }
    Some(map)
}

/// Which side of the body a wake passes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[repr(u8)]
pub enum WakeSide {
    /// Below the chord line (the lower flank's side).
    Below = 0,
    /// Above it.
    Above = 1,
}

impl WakeSide {
    /// `below` or `above`.
    pub const fn name(self) -> &'static str {
        match self {
            WakeSide::Below => "below",
            WakeSide::Above => "above",
        }
    }

    /// Inverse of `self as u8`.
    pub const fn from_u8(byte: u8) -> Option<Self> {
        match byte {
            0 => Some(WakeSide::Below),
            1 => Some(WakeSide::Above),
            _ => None,
        }
    }
}

/// What an entry of the table is: the truth the kNN estimates are read from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArrayTarget {
    /// Regime.
    pub label: WakeLabel,
    /// Side.
    pub side: WakeSide,
    /// Closest-vortex distance h / L.
    pub h: f32,
    /// Yaw, degrees.
    pub yaw_deg: f32,
    /// `|Gamma|` of a 2S street, `S` of a 2P wake.
    pub strength: f32,
}

/// Bytes of one stored [`ArrayTarget`]: label, side, then h, yaw, strength as f32 LE.
pub const TARGET_BYTES: usize = 14;

impl ArrayTarget {
    #[cfg(any(test, feature = "std"))]
    pub(super) fn to_bytes(self) -> [u8; TARGET_BYTES] {
        let mut b = [0u8; TARGET_BYTES];
        b[0] = self.label.to_u8();
        b[1] = self.side as u8;
        b[2..6].copy_from_slice(&self.h.to_le_bytes());
        b[6..10].copy_from_slice(&self.yaw_deg.to_le_bytes());
        b[10..14].copy_from_slice(&self.strength.to_le_bytes());
        b
    }

    pub(super) fn from_bytes(b: &[u8]) -> Option<Self> {
        let f = |i: usize| {
            let x =
                f32::from_le_bytes([*b.get(i)?, *b.get(i + 1)?, *b.get(i + 2)?, *b.get(i + 3)?]);
            x.is_finite().then_some(x)
        };
        Some(ArrayTarget {
            label: WakeLabel::from_u8(*b.first()?)?,
            side: WakeSide::from_u8(*b.get(1)?)?,
            h: f(2)?,
            yaw_deg: f(6)?,
            strength: f(10)?,
        })
    }
}

/// Feature-vector length for `channels` channels: the lead channel's field set, `ln` of the
/// fundamental's and the second harmonic's amplitude per channel, and the unit cross
/// product (2 values) of each consecutive pair's fundamentals.
pub const fn array_dim(channels: usize) -> usize {
    FIELD_DIM + 2 * channels + 2 * channels.saturating_sub(1)
}

const _: () = assert!(array_dim(ARRAY_MAX_CHANNELS) <= ARRAY_MAX_FEATURES);

/// How many of the first features (the regime and amplitude features, not the phases) the
/// per-label estimate models also take squared: `h` and the strength are curved in them.
pub const fn squared_features(channels: usize) -> usize {
    FIELD_DIM + 2 * channels
}

/// Coefficients of one label's estimate model: the features, the squared ones, an intercept.
pub const fn label_model_len(channels: usize) -> usize {
    array_dim(channels) + squared_features(channels) + 1
}

/// One label's estimate model `exp(sum_j c_j x_j + sum_k c_(dim+k) x_k^2 + c_last)` over
/// `values` (`dim` features, all usable), its coefficients read by `coef(i)`
/// ([`label_model_len`] of them): the library reads them in place from its file, the builder
/// from its fit. `None` when a coefficient or a feature is missing.
pub fn label_model_value(
    coef: impl Fn(usize) -> Option<f32>,
    channels: usize,
    values: &[f32],
    valid: &[bool],
) -> Option<f32> {
    let dim = array_dim(channels);
    let len = label_model_len(channels);
    if values.len() < dim || !valid.iter().take(dim).all(|v| *v) {
        return None;
    }
    let mut sum = coef(len - 1)?;
    for (j, x) in values.iter().take(dim).enumerate() {
        sum += coef(j)? * x;
    }
    for (k, x) in values.iter().take(squared_features(channels)).enumerate() {
        sum += coef(dim + k)? * x * x;
    }
    // ln h and ln strength of the envelope lie within a few units of 0.
    let v = libm::expf(sum.clamp(-20.0, 20.0));
    v.is_finite().then_some(v)
}

/// A linear estimate `sum_j c_j x_j + c_dim` over `values` (`dim` raw features, all usable),
/// its `dim + 1` coefficients read by `coef(i)`: the library reads them in place from its
/// file, the builder from its fit. `None` when a coefficient or a feature is missing.
pub fn linear_model_value(
    coef: impl Fn(usize) -> Option<f32>,
    dim: usize,
    values: &[f32],
    valid: &[bool],
) -> Option<f32> {
    if values.len() < dim || !valid.iter().take(dim).all(|v| *v) {
        return None;
    }
    let mut sum = coef(dim)?;
    for (j, x) in values.iter().take(dim).enumerate() {
        sum += coef(j)? * x;
    }
    sum.is_finite().then_some(sum)
}

/// An array library's header.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArrayHeader {
    /// Window length `N` of every channel.
    pub window_len: u32,
    /// Sample interval.
    pub dt: f32,
    /// Block length of the demodulation ([`ARRAY_DECIMATION`]).
    pub decimation: u8,
    /// The channels, in the column order a window gives them.
    pub channels: heapless::Vec<ArrayChannel, ARRAY_MAX_CHANNELS>,
    /// Per-feature centre (library mean).
    pub center: heapless::Vec<f32, ARRAY_MAX_FEATURES>,
    /// Per-feature distance weight (1/std times the feature group's weight).
    pub scale: heapless::Vec<f32, ARRAY_MAX_FEATURES>,
    /// The step of the stored i8 codes in standardized units: entry value
    /// `x_j = center_j + e_j * code_step / scale_j`, so that a code difference weighs the same
    /// in the distance whatever the feature, and distances are integer sums of squares.
    pub code_step: f32,
    /// Neighbours consulted.
    pub k: u8,
    /// Fewest votes of the winning label for an answer; fewer: `unknown`.
    pub min_votes: u8,
    /// Nearest distance beyond which the answer is `unknown`.
    pub reject_distance: f32,
    /// Interval widening of h, yaw and strength: the interval is the neighbours' range about
    /// their median scaled by this (calibrated on validation wakes for 90% coverage).
    pub widen: [f32; 3],
    /// Half width of the nominal 90% interval of a linear estimate
    /// ([`super::table::ArrayTable::linear`]; calibrated on validation).
    pub half_width: [f32; 3],
    /// The nominal 90% interval of a per-label estimate of h and of the strength
    /// ([`super::table::ArrayTable::label_estimate`]) `v`: `[v / e^w, v e^w]`, `w` the 90%
    /// quantile of `|ln(v / truth)|` on validation wakes.
    pub log_half_width: [f32; 2],
    /// Hidden units of the trained regime model ([`super::model`]; 0: softmax regression),
    /// when the library has one.
    pub model_hidden: u8,
    /// With a regime model, the least confidence (top probability) answered: below it,
    /// `unknown` (calibrated on validation wakes).
    pub model_confidence: f32,
}

impl ArrayHeader {
    /// A header for `channels` with unit scaling, `k` neighbours, no rejection and the raw
    /// neighbour range as intervals.
    pub fn new(channels: heapless::Vec<ArrayChannel, ARRAY_MAX_CHANNELS>, k: u8) -> Self {
        let dim = array_dim(channels.len());
        let mut center = heapless::Vec::new();
        let mut scale = heapless::Vec::new();
        for _ in 0..dim.min(ARRAY_MAX_FEATURES) {
            let _ = center.push(0.0);
            let _ = scale.push(1.0);
        }
        ArrayHeader {
            window_len: WINDOW_LEN as u32,
            dt: DT,
            decimation: ARRAY_DECIMATION as u8,
            channels,
            center,
            scale,
            code_step: 1.0,
            k,
            min_votes: 1,
            reject_distance: f32::INFINITY,
            widen: [1.0; 3],
            half_width: [0.0; 3],
            log_half_width: [0.0; 2],
            model_hidden: 0,
            model_confidence: 0.0,
        }
    }

    /// Feature-vector length: the header's own count (its centres), which
    /// [`ArrayTable::decode`](super::ArrayTable::decode) checks against this build's
    /// [`array_dim`] of the channels.
    pub fn dim(&self) -> usize {
        self.center.len()
    }

    /// Whether this header can be used by this build.
    pub(super) fn check(&self) -> Result<(), LibraryError> {
        if self.window_len != WINDOW_LEN as u32 {
            return Err(LibraryError::WindowLenMismatch {
                expected: WINDOW_LEN as u32,
                found: self.window_len,
            });
        }
        if self.dt.is_nan() || (self.dt - DT).abs() > DT_TOLERANCE * DT {
            return Err(LibraryError::DtMismatch {
                expected: DT,
                found: self.dt,
            });
        }
        let dim = self.dim();
        if dim != array_dim(self.channels.len()) {
            return Err(LibraryError::Inconsistent(
                "array feature count differs from this build's for its channels",
            ));
        }
        let channels_ok = !self.channels.is_empty()
            && self
                .channels
                .iter()
                .all(|c| c.scale.is_finite() && c.scale > 0.0 && !c.name.is_empty());
        let scaling_ok = self.center.len() == dim
            && self.scale.len() == dim
            && self.center.iter().all(|c| c.is_finite())
            && self.scale.iter().all(|s| s.is_finite() && *s > 0.0)
            && self.code_step.is_finite()
            && self.code_step > 0.0;
        let rules_ok = self.decimation as usize == ARRAY_DECIMATION
            && (1..=K_MAX).contains(&(self.k as usize))
            && (1..=self.k).contains(&self.min_votes)
            && self.reject_distance > 0.0
            && self.widen.iter().all(|w| w.is_finite() && *w >= 0.0)
            && self.half_width.iter().all(|w| w.is_finite() && *w >= 0.0)
            && self
                .log_half_width
                .iter()
                .all(|w| w.is_finite() && *w >= 0.0)
            && usize::from(self.model_hidden) <= ARRAY_MODEL_MAX_HIDDEN
            && (0.0..=1.0).contains(&self.model_confidence);
        if !channels_ok {
            return Err(LibraryError::Inconsistent(
                "array channels missing or unscaled",
            ));
        }
        if !scaling_ok {
            return Err(LibraryError::Inconsistent(
                "array scaling does not match the channels",
            ));
        }
        if !rules_ok {
            return Err(LibraryError::Inconsistent(
                "array k, votes, rejection, widening, estimates or model out of range",
            ));
        }
        Ok(())
    }

    /// The index of the channel named `name`.
    pub fn channel_index(&self, name: &str) -> Option<usize> {
        self.channels.iter().position(|c| c.name.as_str() == name)
    }
}
