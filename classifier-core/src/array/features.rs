//! The array feature vector of one window of C channels.
//!
//! - **Regime**: the field feature set ([`super::lead`], from the decimated series) of the
//!   *lead* channel, the
//!   healthy velocity channel loudest against its own scale (the one nearest the wake). Its
//!   shape descriptors are mirror-invariant (|skewness|), so a wake above read on the upper
//!   flank looks like one below read on the lower.
//! - **Where and how strong**: per channel, `ln` of the amplitude of the fundamental and of
//!   the second harmonic in units of the channel's scale. The n-th harmonic decays as
//!   `exp(-2 pi n h / L)`, so their difference measures h, their level then the strength;
//!   the flank that hears more is the side; the gradient along the body the yaw.
//! - **Travel**: per consecutive channel pair, the unit cross product `A_c conj(A_c+1) / |.|`
//!   of the fundamentals (cos and sin of the phase lag, which wrap without a jump): the lag
//!   along a flank is the wake's travel over the pores' spacing, which yaw changes.
//!
//! A faulty channel ([`super::health`]) marks its features invalid; the kNN leaves them out.
//! Everything is read from an [`ArrayWindow`]: decimated channels, never full-rate ones.

use super::demod::{Demodulator, Phasor, modulus, unit_cross};
use super::header::{ArrayChannel, WakeSide, array_dim, mirror_map};
use super::health::{Fault, inspect};
use super::lead::lead_features;
use super::spectrum::BlockSpectrum;
use super::window::ArrayWindow;
use crate::config::{ARRAY_BLOCKS, ARRAY_MAX_CHANNELS, ARRAY_MAX_FEATURES};
use crate::features::field::FIELD_DIM;

/// Smallest amplitude ratio the logarithms see (a silent channel's `ln` stays finite).
const AMPLITUDE_FLOOR: f32 = 1e-6;

/// The scratch of an array window: the lead channel's spectrum, one channel's blocks in time
/// order and the demodulator's phasors, about 12 KiB; a firmware keeps it in a static.
#[derive(Clone, Debug)]
pub struct ArrayScratch {
    pub(super) spectrum: BlockSpectrum,
    pub(super) series: [f32; ARRAY_BLOCKS],
    pub(super) demod: Demodulator,
}

impl Default for ArrayScratch {
    fn default() -> Self {
        Self::new()
    }
}

impl ArrayScratch {
    /// Zeroed scratch.
    pub const fn new() -> Self {
        ArrayScratch {
            spectrum: BlockSpectrum::new(),
            series: [0.0; ARRAY_BLOCKS],
            demod: Demodulator::new(),
        }
    }
}

/// The features of one window with which of them are usable, the lead channel and every
/// channel's fault.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArrayFeatures {
    /// `values[..dim]`.
    pub values: [f32; ARRAY_MAX_FEATURES],
    /// `valid[j]`: feature j does not depend on a faulty channel.
    pub valid: [bool; ARRAY_MAX_FEATURES],
    /// Feature-vector length ([`array_dim`]).
    pub dim: usize,
    /// The channel the regime features were read from.
    pub lead: usize,
    /// Per channel (`..channels`), why it was left out.
    pub faults: [Option<Fault>; ARRAY_MAX_CHANNELS],
    /// Channels of the window.
    pub channels: usize,
    /// The lead's passing frequency, at which the channels were demodulated.
    pub fundamental: f32,
    /// The side the flanks tell (the one that hears the fundamental louder), when every
    /// channel has its mirror image in the list; the per-channel features are then those of
    /// the wake's mirror image below (`None`: as read, the list has no mirror symmetry).
    pub side: Option<WakeSide>,
    /// Per channel (`..channels`, the list's order, not mirrored), the complex amplitudes of
    /// the fundamental and of the second harmonic; zero for a faulty channel. The no-wake
    /// rule ([`super::reject`]) reads how they travel along the body.
    pub phasors: [[Phasor; 2]; ARRAY_MAX_CHANNELS],
    /// Per channel (the list's order), the standard deviation of its block averages: how much
    /// of a channel the fundamental is.
    pub stds: [f32; ARRAY_MAX_CHANNELS],
}

impl ArrayFeatures {
    /// The usable features.
    pub fn as_slice(&self) -> &[f32] {
        &self.values[..self.dim.min(ARRAY_MAX_FEATURES)]
    }

    /// Sets feature `j` and marks it usable (nothing beyond the capacity).
    fn set(&mut self, j: usize, x: f32) {
        if let (Some(value), Some(valid)) = (self.values.get_mut(j), self.valid.get_mut(j)) {
            *value = x;
            *valid = true;
        }
    }
}

/// Why a window has no array features.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArrayFeatureError {
    /// The window has another number of channels than the library (or none, or too many).
    ChannelCount {
        /// The library's.
        expected: usize,
        /// The window's.
        got: usize,
    },
    /// The window does not hold a full window of frames yet.
    NotFull,
    /// Every channel is faulty.
    NoHealthyChannel,
}

impl core::fmt::Display for ArrayFeatureError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ArrayFeatureError::ChannelCount { expected, got } => {
                write!(f, "window has {got} channels, the array library {expected}")
            }
            ArrayFeatureError::NotFull => f.write_str("array window is not full yet"),
            ArrayFeatureError::NoHealthyChannel => f.write_str("every channel is faulty"),
        }
    }
}

impl core::error::Error for ArrayFeatureError {}

/// The features of a full [`ArrayWindow`] whose channels are `channels`, in order.
pub fn window_features(
    channels: &[ArrayChannel],
    window: &ArrayWindow,
    scratch: &mut ArrayScratch,
) -> Result<ArrayFeatures, ArrayFeatureError> {
    let c = channels.len();
    if window.channels() != c || c == 0 || c > ARRAY_MAX_CHANNELS {
        return Err(ArrayFeatureError::ChannelCount {
            expected: c,
            got: window.channels(),
        });
    }
    if !window.is_full() {
        return Err(ArrayFeatureError::NotFull);
    }
    let mut means = [0.0f32; ARRAY_MAX_CHANNELS];
    let mut stds = [0.0f32; ARRAY_MAX_CHANNELS];
    let mut faults = [None; ARRAY_MAX_CHANNELS];
    let mut lead: Option<(usize, bool, f32)> = None;
    let slots = means.iter_mut().zip(faults.iter_mut()).zip(stds.iter_mut());
    for (i, (ch, ((mean, fault), std))) in channels.iter().zip(slots).enumerate() {
        let (flat, stuck) = window.channel(i, &mut scratch.series);
        let stats = inspect(&scratch.series, &flat, &stuck, ch.scale);
        *mean = stats.mean;
        *std = stats.std;
        *fault = stats.fault;
        if stats.fault.is_some() {
            continue;
        }
        let loudness = stats.std / ch.scale;
        let better = match lead {
            None => true,
            Some((_, velocity, best)) => {
                (ch.velocity && !velocity) || (ch.velocity == velocity && loudness > best)
            }
        };
        if better {
            lead = Some((i, ch.velocity, loudness));
        }
    }
    let (lead, _, _) = lead.ok_or(ArrayFeatureError::NoHealthyChannel)?;
    // A far wake under the noise floor can fail the lead's Gaussian fit; its spectrum still
    // gives the passing frequency, and the cross-channel features are still there.
    let _ = window.channel(lead, &mut scratch.series);
    let regime = lead_features(&scratch.series, &mut scratch.spectrum);
    let f0 = regime.fundamental;
    let mut out = ArrayFeatures {
        values: [0.0; ARRAY_MAX_FEATURES],
        valid: [false; ARRAY_MAX_FEATURES],
        dim: array_dim(c),
        lead,
        faults,
        channels: c,
        fundamental: f0,
        side: None,
        phasors: [[[0.0; 2]; 2]; ARRAY_MAX_CHANNELS],
        stds,
    };
    if let Some(e) = regime.features {
        for (j, &x) in e.iter().enumerate().take(FIELD_DIM) {
            out.set(j, x);
        }
    }
    // Indices come from the mirror map, so every read goes through `get`: no panic path.
    let faulty = |i: usize| faults.get(i).is_none_or(|f| f.is_some());
    scratch.demod.tune(f0);
    let mut one = [[0.0f32; 2]; ARRAY_MAX_CHANNELS];
    let mut level = [[0.0f32; 2]; ARRAY_MAX_CHANNELS];
    let slots = one.iter_mut().zip(level.iter_mut()).zip(&means);
    let slots = slots.zip(out.phasors.iter_mut());
    for (i, (ch, (((one, level), &mean), phasors))) in channels.iter().zip(slots).enumerate() {
        if faulty(i) {
            continue;
        }
        let _ = window.channel(i, &mut scratch.series);
        let (a, b) = scratch.demod.amplitudes(&scratch.series, mean);
        *one = a;
        *phasors = [a, b];
        *level = [
            log_ratio(modulus(a), ch.scale),
            log_ratio(modulus(b), ch.scale),
        ];
    }
    // Slot s of the per-channel features holds channel order[s]: the channel itself, or for
    // a wake above its mirror's, so the library holds every wake as seen from below.
    let mirror = mirror_map(channels);
    // The lead is the loudest velocity channel: on the wake's flank (on validation wakes of
    // 30 dB or more always; a sum of every mirror pair's levels was wrong for 4%).
    out.side = mirror.and_then(|_| channels.get(lead)?.flank().map(|(side, _)| side));
    let mut order: [usize; ARRAY_MAX_CHANNELS] = core::array::from_fn(|i| i);
    if let (Some(m), Some(WakeSide::Above)) = (mirror, out.side) {
        order = m;
    }
    for (s, &i) in order.iter().enumerate().take(c) {
        let Some(&[one_level, two_level]) = level.get(i).filter(|_| !faulty(i)) else {
            continue;
        };
        out.set(FIELD_DIM + s, one_level);
        out.set(FIELD_DIM + c + s, two_level);
    }
    for (s, pair) in order.windows(2).enumerate().take(c.saturating_sub(1)) {
        let &[i, k] = pair else { continue };
        let (Some(&a), Some(&b)) = (one.get(i), one.get(k)) else {
            continue;
        };
        if faulty(i) || faulty(k) {
            continue;
        }
        let [re, im] = unit_cross(a, b);
        let j = FIELD_DIM + 2 * c + 2 * s;
        out.set(j, re);
        out.set(j + 1, im);
    }
    Ok(out)
}

fn log_ratio(amplitude: f32, scale: f32) -> f32 {
    let r = amplitude / scale;
    libm::logf(if r.is_finite() && r > AMPLITUDE_FLOOR {
        r
    } else {
        AMPLITUDE_FLOOR
    })
}
