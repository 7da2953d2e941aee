//! Is the newest part of a window only sensor noise? The tracker's test for a wake that went
//! quiet, a fraction of a window after it did (docs/pipeline.md, "Tracking").
//!
//! A wake's power lies below a few U/c, where a sample differs little from the one before it:
//! with `dt = 0.01` the mean square of the first difference of a tone of frequency `f` is
//! `(2 pi f dt)^2`, about 0.01 of its mean square even at 1.5 U/c. White noise has independent
//! samples, so its first difference has twice its mean square. The ratio of the two mean squares
//! over the newest [`QUIET_SPAN`] samples is therefore near 2 for noise alone and far below 1
//! while a wake is above the noise (at the field envelope's worst 15 dB, noise adds
//! `2 / 10^1.5`, about 0.06): [`QUIET_RATIO`] sits between. The test needs no level of its own,
//! so it holds for any sensor gain and noise floor. Samples that are all zero (a noise-free
//! stream with no wake) are quiet too.

use classifier_core::config::WINDOW_LEN;

/// Newest samples the test reads: 5.12 time units, several periods of the slowest street.
pub const QUIET_SPAN: usize = 512;

/// Ratio of the first difference's mean square to the samples' above which they are noise.
pub const QUIET_RATIO: f64 = 1.0;

/// True when the newest [`QUIET_SPAN`] samples of `window` hold no wake above the noise.
pub fn is_quiet(window: &[f32; WINDOW_LEN]) -> bool {
    let newest = &window[WINDOW_LEN - QUIET_SPAN..];
    let power: f64 = newest.iter().map(|x| f64::from(*x).powi(2)).sum::<f64>() / QUIET_SPAN as f64;
    let change: f64 = newest
        .windows(2)
        .map(|p| (f64::from(p[1]) - f64::from(p[0])).powi(2))
        .sum::<f64>()
        / (QUIET_SPAN - 1) as f64;
    if !(power.is_finite() && change.is_finite()) {
        return false;
    }
    power == 0.0 || change > QUIET_RATIO * power
}

#[cfg(test)]
mod tests {
    use super::*;
    use classifier_core::config::DT;

    /// Seeded uniform noise of unit variance (a linear congruential generator: the test needs
    /// independent samples, not a good generator).
    fn noise(seed: u64) -> impl FnMut() -> f32 {
        let mut state = seed;
        move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (state >> 40) as f32 / (1u64 << 24) as f32;
            (u - 0.5) * 12f32.sqrt()
        }
    }

    fn window(mut f: impl FnMut(usize) -> f32) -> Box<[f32; WINDOW_LEN]> {
        let mut w = Box::new([0.0; WINDOW_LEN]);
        for (i, x) in w.iter_mut().enumerate() {
            *x = f(i);
        }
        w
    }

    #[test]
    fn noise_alone_is_quiet_at_any_level() {
        for level in [1e-6f32, 1.0, 1e3] {
            let mut n = noise(7);
            let w = window(|_| level * n());
            assert!(is_quiet(&w), "level {level}");
        }
        assert!(is_quiet(&window(|_| 0.0)));
    }

    #[test]
    fn a_wake_above_15_db_of_noise_is_not_quiet() {
        // The fastest fundamental of the field envelope is below 1.5 U/c; a street also has
        // harmonics, here the second at half the amplitude.
        for f in [0.1f32, 0.5, 1.5] {
            let mut n = noise(11);
            // Unit-variance noise 15 dB below the wake's standard deviation.
            let wake_std = (0.5f32 + 0.125).sqrt();
            let sigma = wake_std / 10f32.powf(15.0 / 20.0);
            let w = window(|i| {
                let t = i as f32 * DT;
                let phase = core::f32::consts::TAU * f * t;
                phase.sin() + 0.5 * (2.0 * phase).sin() + sigma * n()
            });
            assert!(!is_quiet(&w), "f {f}");
        }
    }

    #[test]
    fn only_the_newest_samples_count() {
        // A loud tone that stops QUIET_SPAN samples before the end, then noise.
        let mut n = noise(3);
        let w = window(|i| {
            if i < WINDOW_LEN - QUIET_SPAN {
                (i as f32 * DT).sin()
            } else {
                0.01 * n()
            }
        });
        assert!(is_quiet(&w));
        let w = window(|i| {
            if i < WINDOW_LEN - QUIET_SPAN / 2 {
                (i as f32 * DT).sin()
            } else {
                0.01 * n()
            }
        });
        assert!(!is_quiet(&w));
    }
}
