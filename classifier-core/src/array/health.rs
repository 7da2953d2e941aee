//! Faulty channels: a sensor that reads a constant (dead), a non-finite value (stuck: NaN or
//! Inf) or sits at its rail for many samples (saturated) says nothing about the wake, so the
//! classifier names it and leaves its features out instead of matching garbage.
//!
//! The checks read what [`super::window::ArrayWindow`] gathered on ingest: the block averages
//! and, per block, whether a sample was non-finite (stuck) and whether all its samples were
//! equal (flat).

use super::window::{BlockBits, bit};
use crate::config::{ARRAY_BLOCKS, ARRAY_DECIMATION};

/// Samples at the window's largest (or smallest) value from which a channel counts as
/// saturated: a real signal with any noise repeats its extreme a few times at most. They are
/// counted in whole flat blocks ([`SATURATION_BLOCKS`]).
pub const SATURATION_RUN: usize = 16;

/// Flat blocks at the window's extreme from which a channel counts as saturated.
pub const SATURATION_BLOCKS: usize = SATURATION_RUN / ARRAY_DECIMATION;

/// A channel whose standard deviation is below this fraction of its scale (the reference
/// wake's standard deviation, [`super::ArrayChannel::scale`]) is dead: the quietest noise
/// floor of the array envelope (40 dB) is a hundred times louder (and its block averages
/// still 35 times).
pub const DEAD_FRACTION: f32 = 1e-4;

/// Why a channel is left out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// Constant (or nearly): no signal.
    Dead,
    /// A NaN or infinite sample.
    Stuck,
    /// Clipped at its rail for at least [`SATURATION_RUN`] samples.
    Saturated,
}

impl Fault {
    /// `dead`, `stuck` or `saturated`.
    pub const fn name(self) -> &'static str {
        match self {
            Fault::Dead => "dead",
            Fault::Stuck => "stuck",
            Fault::Saturated => "saturated",
        }
    }
}

impl core::fmt::Display for Fault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// Mean and standard deviation of one channel, or the fault that makes it unusable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelStats {
    /// Mean of the window (0 for a stuck channel).
    pub mean: f32,
    /// Standard deviation (population; 0 for a stuck channel).
    pub std: f32,
    /// Why the channel is left out, if it is.
    pub fault: Option<Fault>,
}

/// Inspects one channel (its blocks in time order with their flat and stuck bits) whose
/// healthy signals have standard deviation about `scale`.
pub fn inspect(
    series: &[f32; ARRAY_BLOCKS],
    flat: &BlockBits,
    stuck: &BlockBits,
    scale: f32,
) -> ChannelStats {
    let stuck_stats = ChannelStats {
        mean: 0.0,
        std: 0.0,
        fault: Some(Fault::Stuck),
    };
    // A non-finite block (a sum that overflowed) makes the mean, and so the deviation, not
    // finite: caught below without a pass of its own.
    if stuck.iter().any(|w| *w != 0) {
        return stuck_stats;
    }
    let mean = crate::spectrum::mean(series);
    let mut var = 0.0f32;
    for &x in series {
        let d = x - mean;
        var += d * d;
    }
    let std = crate::math::sqrtf(var / ARRAY_BLOCKS as f32);
    if !std.is_finite() {
        return stuck_stats;
    }
    let first = series[0];
    let fault = if series.iter().all(|&x| x == first) || std <= DEAD_FRACTION * scale {
        Some(Fault::Dead)
    } else if flat.iter().map(|w| w.count_ones()).sum::<u32>() < SATURATION_BLOCKS as u32 {
        // Too few flat blocks to be at a rail, wherever they are.
        None
    } else {
        // The window's extremes by comparisons (no `fminf` call per block on the MCU; the
        // blocks are finite here).
        let (mut lo, mut hi) = (first, first);
        for &x in series {
            if x < lo {
                lo = x;
            }
            if x > hi {
                hi = x;
            }
        }
        // Flat blocks at a rail average to the rail up to rounding of their sum.
        let near = 1e-6 * (hi - lo);
        let at_rail = (0..ARRAY_BLOCKS)
            .filter(|&t| bit(flat, t) && (hi - series[t] <= near || series[t] - lo <= near))
            .count();
        (at_rail >= SATURATION_BLOCKS).then_some(Fault::Saturated)
    };
    ChannelStats { mean, std, fault }
}

#[cfg(test)]
mod tests {
    use super::super::window::ArrayWindow;
    use super::*;
    use crate::config::WINDOW_LEN;

    fn tone(amplitude: f32) -> [f32; WINDOW_LEN] {
        core::array::from_fn(|n| amplitude * libm::sinf(0.0153 * n as f32 + 0.3))
    }

    /// The checks on what one channel's window leaves after ingest.
    fn of(samples: &[f32; WINDOW_LEN]) -> Option<Fault> {
        let mut w = ArrayWindow::new();
        w.reset(1).unwrap();
        w.extend(samples).unwrap();
        let mut series = [0.0; ARRAY_BLOCKS];
        let (flat, stuck) = w.channel(0, &mut series);
        assert!(series.iter().all(|x| x.is_finite()), "no NaN is stored");
        inspect(&series, &flat, &stuck, 1.0).fault
    }

    #[test]
    fn healthy_dead_stuck_and_saturated_channels_are_told_apart_on_ingest() {
        assert_eq!(of(&tone(1.0)), None);
        assert_eq!(of(&[0.25; WINDOW_LEN]), Some(Fault::Dead));
        assert_eq!(of(&tone(1e-6)), Some(Fault::Dead));
        let mut nan = tone(1.0);
        nan[100] = f32::NAN;
        assert_eq!(of(&nan), Some(Fault::Stuck));
        let mut inf = tone(1.0);
        inf[4095] = f32::INFINITY;
        assert_eq!(of(&inf), Some(Fault::Stuck));
        // Clipped at +-0.5 of a unit sine: a third of every period at a rail.
        let clipped = tone(1.0).map(|x| x.clamp(-0.5, 0.5));
        assert_eq!(of(&clipped), Some(Fault::Saturated));
        // A handful of samples at the extreme is not saturation.
        let mut few = tone(1.0);
        for x in few.iter_mut().take(SATURATION_RUN - 2) {
            *x = 2.0;
        }
        assert_eq!(of(&few), None);
    }

    #[test]
    fn a_standard_deviation_of_a_sine_in_blocks() {
        let mut w = ArrayWindow::new();
        w.reset(1).unwrap();
        w.extend(&tone(1.0)).unwrap();
        let mut series = [0.0; ARRAY_BLOCKS];
        let (flat, stuck) = w.channel(0, &mut series);
        let s = inspect(&series, &flat, &stuck, 1.0);
        // A slow sine (period 410 samples) keeps its std 1/sqrt(2) through block averages.
        assert!(
            (s.std - core::f32::consts::FRAC_1_SQRT_2).abs() < 0.01,
            "{s:?}"
        );
    }
}
