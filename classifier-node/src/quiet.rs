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
//!
//! A lateral line's window keeps only block averages of `ARRAY_DECIMATION` (8) samples
//! ([`is_quiet_blocks`], on the lead channel's). Averages of white noise are white (an eighth
//! of the variance), so noise still gives a ratio near 2; a tone of frequency `f` gives
//! `2 (1 - cos(2 pi f 8 dt))`, 0.54 at 1.5 U/c and 1.86 for its second harmonic at 3 U/c, so a
//! street whose second harmonic has a quarter of its power reads 0.8, below [`QUIET_RATIO`]
//! (and the averages' noise is 9 dB lower). The newest blocks span the same time as
//! [`QUIET_SPAN`] samples, so the tracker's holds and dates are the same.

use classifier_core::config::{ARRAY_BLOCKS, ARRAY_DECIMATION, WINDOW_LEN};

/// Newest samples the test reads: 5.12 time units, several periods of the slowest street.
pub const QUIET_SPAN: usize = 512;

/// Ratio of the first difference's mean square to the samples' above which they are noise.
pub const QUIET_RATIO: f64 = 1.0;

/// Newest block averages [`is_quiet_blocks`] reads: the time of [`QUIET_SPAN`] samples.
pub const QUIET_BLOCKS: usize = QUIET_SPAN / ARRAY_DECIMATION;

const _: () = assert!(QUIET_SPAN.is_multiple_of(ARRAY_DECIMATION) && QUIET_BLOCKS >= 2);

/// True when the newest [`QUIET_SPAN`] samples of `window` hold no wake above the noise.
pub fn is_quiet(window: &[f32; WINDOW_LEN]) -> bool {
    newest_are_noise(&window[WINDOW_LEN - QUIET_SPAN..])
}

/// True when the newest [`QUIET_BLOCKS`] block averages of one channel of a lateral line
/// (oldest first, as `ArrayWindow::channel` gives them) hold no wake above the noise.
pub fn is_quiet_blocks(blocks: &[f32; ARRAY_BLOCKS]) -> bool {
    newest_are_noise(&blocks[ARRAY_BLOCKS - QUIET_BLOCKS..])
}

/// The test itself, on consecutive values of one series (at least two).
fn newest_are_noise(newest: &[f32]) -> bool {
    let n = newest.len();
    let power: f64 = newest.iter().map(|x| f64::from(*x).powi(2)).sum::<f64>() / n as f64;
    let change: f64 = newest
        .windows(2)
        .map(|p| (f64::from(p[1]) - f64::from(p[0])).powi(2))
        .sum::<f64>()
        / n.saturating_sub(1).max(1) as f64;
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

    /// `blocks[k]`: the mean of `f` over samples `8k .. 8k + 7`, as `ArrayWindow` averages.
    fn blocks(mut f: impl FnMut(usize) -> f32) -> Box<[f32; ARRAY_BLOCKS]> {
        let mut b = Box::new([0.0; ARRAY_BLOCKS]);
        for (k, x) in b.iter_mut().enumerate() {
            let sum: f32 = (0..ARRAY_DECIMATION)
                .map(|i| f(k * ARRAY_DECIMATION + i))
                .sum();
            *x = sum / ARRAY_DECIMATION as f32;
        }
        b
    }

    #[test]
    fn block_averages_of_noise_are_quiet_and_of_a_wake_at_15_db_are_not() {
        for (seed, level) in [(7, 1e-6f32), (8, 1.0), (9, 1e3)] {
            let mut n = noise(seed);
            assert!(is_quiet_blocks(&blocks(|_| level * n())), "level {level}");
        }
        assert!(is_quiet_blocks(&blocks(|_| 0.0)));
        // As above, and a second harmonic near the blocks' Nyquist frequency (6.25 U/c).
        for f in [0.1f32, 0.5, 1.5] {
            let mut n = noise(11);
            let wake_std = (0.5f32 + 0.125).sqrt();
            let sigma = wake_std / 10f32.powf(15.0 / 20.0);
            let b = blocks(|i| {
                let phase = core::f32::consts::TAU * f * i as f32 * DT;
                phase.sin() + 0.5 * (2.0 * phase).sin() + sigma * n()
            });
            assert!(!is_quiet_blocks(&b), "f {f}");
        }
    }

    #[test]
    fn only_the_newest_blocks_count() {
        let tone_until = |end: usize| {
            let mut n2 = noise(6);
            blocks(move |i| {
                if i < end {
                    (i as f32 * DT).sin()
                } else {
                    0.01 * n2()
                }
            })
        };
        assert!(is_quiet_blocks(&tone_until(WINDOW_LEN - QUIET_SPAN)));
        assert!(!is_quiet_blocks(&tone_until(WINDOW_LEN - QUIET_SPAN / 2)));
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
