//! Faulty channels: a sensor that reads a constant (dead), a non-finite value (stuck: NaN or
//! Inf) or sits at its rail for many samples (saturated) says nothing about the wake, so the
//! classifier names it and leaves its features out instead of matching garbage.

use crate::config::WINDOW_LEN;

/// Samples at exactly the window's largest (or smallest) value from which a channel counts
/// as saturated: a real signal with any noise repeats its extreme a few times at most.
pub const SATURATION_RUN: usize = 16;

/// A channel whose standard deviation is below this fraction of its scale (the reference
/// wake's standard deviation, [`super::ArrayChannel::scale`]) is dead: the quietest noise
/// floor of the array envelope (40 dB) is a hundred times louder.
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

/// Inspects one channel whose healthy signals have standard deviation about `scale`.
pub fn inspect(samples: &[f32; WINDOW_LEN], scale: f32) -> ChannelStats {
    let stuck = ChannelStats {
        mean: 0.0,
        std: 0.0,
        fault: Some(Fault::Stuck),
    };
    if samples.iter().any(|x| !x.is_finite()) {
        return stuck;
    }
    let mean = samples.iter().sum::<f32>() / WINDOW_LEN as f32;
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    let mut var = 0.0f32;
    for &x in samples {
        let d = x - mean;
        var += d * d;
        lo = lo.min(x);
        hi = hi.max(x);
    }
    let std = crate::math::sqrtf(var / WINDOW_LEN as f32);
    if !std.is_finite() {
        return stuck;
    }
    let fault = if hi <= lo || std <= DEAD_FRACTION * scale {
        Some(Fault::Dead)
    } else {
        let at_hi = samples.iter().filter(|&&x| x == hi).count();
        let at_lo = samples.iter().filter(|&&x| x == lo).count();
        (at_hi.max(at_lo) >= SATURATION_RUN).then_some(Fault::Saturated)
    };
    ChannelStats { mean, std, fault }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tone(amplitude: f32) -> [f32; WINDOW_LEN] {
        core::array::from_fn(|n| amplitude * libm::sinf(0.0153 * n as f32 + 0.3))
    }

    #[test]
    fn healthy_dead_stuck_and_saturated_channels_are_told_apart() {
        let healthy = inspect(&tone(1.0), 1.0);
        assert_eq!(healthy.fault, None);
        // std of a sine of amplitude 1 over many periods: 1/sqrt(2).
        assert!((healthy.std - core::f32::consts::FRAC_1_SQRT_2).abs() < 0.01);
        assert_eq!(inspect(&[0.25; WINDOW_LEN], 1.0).fault, Some(Fault::Dead));
        assert_eq!(inspect(&tone(1e-6), 1.0).fault, Some(Fault::Dead));
        let mut nan = tone(1.0);
        nan[100] = f32::NAN;
        assert_eq!(inspect(&nan, 1.0).fault, Some(Fault::Stuck));
        let mut inf = tone(1.0);
        inf[4095] = f32::INFINITY;
        assert_eq!(inspect(&inf, 1.0).fault, Some(Fault::Stuck));
        let clipped = tone(1.0).map(|x| x.clamp(-0.5, 0.5));
        assert_eq!(inspect(&clipped, 1.0).fault, Some(Fault::Saturated));
        // A handful of samples at the extreme is not saturation.
        let mut few = tone(1.0);
        for x in few.iter_mut().take(SATURATION_RUN - 2) {
            *x = 2.0;
        }
        assert_eq!(inspect(&few, 1.0).fault, None);
    }
}
