//! What a window's first three harmonics say about whether it is a street at all: the
//! statistics the field library's periodic-input rule reads ([`crate::classify`], "Unknown").
//!
//! Physics: a point-vortex street passing the sensor is periodic, and its harmonics are locked
//! to each other. Its U' is a train of peaks of one shape (the near row's vortices passing,
//! the far row's half a period later), so the phase of the n-th harmonic relative to n times
//! the fundamental's, `psi_n = arg C_n - n arg C_1`, is fixed by the geometry (the body and the
//! sensor's position on it), not by when the window starts; a vK and an rvK street differ by
//! pi in `psi_2` (all harmonics change sign), not at all in `psi_3`. Its second harmonic is
//! also never missing: the n-th harmonic of a row at distance d from the sensor decays like
//! `exp(-2 pi n d / L)`, about 8% of the fundamental at the field envelope's farthest h. A pure
//! tone has no harmonic above the noise, and a harmonic series of independent sources (a pump,
//! the body's own vibration) has harmonics of any phase.
//!
//! How: the fundamental's frequency is refined between bins from the rectangular spectrum's
//! two tallest bins at [`crate::features::fundamental`] (a Dirichlet kernel's neighbour ratio),
//! then the window (mean removed) is summed in blocks of [`BLOCK`] samples (the band below
//! 6.25 U/c, where a street's first three harmonics lie, keeps its signal-to-noise ratio; the
//! block sum's droop is corrected where amplitudes are compared), Hann-weighted, and three
//! Goertzel recursions give the complex amplitudes `C_1, C_2, C_3` at the fundamental and its
//! harmonics. No allocation, no panics, no libm trigonometry (its tables do not fit the
//! firmware's flash), finite outputs.

use crate::config::{DT, WINDOW_LEN};
use crate::math::sqrtf;
use crate::spectrum::Spectrum;

/// Samples summed into one block before the harmonics are measured.
pub const BLOCK: usize = 8;

/// Blocks per window.
const BLOCKS: usize = WINDOW_LEN / BLOCK;

const _: () = assert!(BLOCKS * BLOCK == WINDOW_LEN && BLOCKS > 2);

/// Sum of the Hann weights `1/2 - cos(2 pi (j + 1/2) / BLOCKS) / 2` over the blocks.
const HANN_SUM: f32 = BLOCKS as f32 / 2.0;

/// Sum of their squares (3/8 per block).
const HANN_SQUARES: f32 = BLOCKS as f32 * 3.0 / 8.0;

/// Harmonics measured: the fundamental, the 2nd and the 3rd.
const ORDERS: usize = 3;

/// What the harmonics of one window are.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Harmonics {
    /// Power in the fundamental and its 2nd and 3rd harmonics over the window's variance with
    /// the white noise removed: about 1 for a tone or a harmonic series, less for a street
    /// close to the sensor (more harmonics) or a 2P wake (its pairs move, its lines spread).
    pub line_fraction: f32,
    /// The fundamental's share alone, on the same scale.
    pub fundamental_fraction: f32,
    /// Amplitude of the 2nd and the 3rd harmonic over the standard deviation white noise of the
    /// window's level gives the estimate: below ~4 the line may be noise alone.
    pub snr: [f32; 2],
    /// `(cos, sin)` of `psi_2` and `psi_3` (see the module docs); `(0, 0)` where a harmonic has
    /// no amplitude.
    pub phase: [[f32; 2]; 2],
}

/// The harmonics of `window` (mean `mean`, rectangular amplitude spectrum `spectrum`) at the
/// passing frequency `fundamental` (U/c), with white noise of variance `noise` per sample and a
/// variance of `variance`. All zero when there is no fundamental to measure at.
#[inline(never)] // one copy in flash for every extraction path
pub fn harmonics(
    window: &[f32; WINDOW_LEN],
    spectrum: &Spectrum,
    fundamental: f32,
    noise: f32,
    variance: f32,
) -> Harmonics {
    let Some(f1) = refined_frequency(spectrum, fundamental) else {
        return Harmonics::default();
    };
    let c = amplitudes(window, spectrum.mean(), f1);
    let mag = c.map(|(re, im)| sqrtf(re * re + im * im));
    // Noise: each block sums BLOCK samples of variance `noise`; the real part of a Hann-weighted
    // sum of them has half the weighted variance.
    let noise_level = sqrtf(0.5 * HANN_SQUARES * BLOCK as f32 * noise);
    let snr = |m: f32| finite(m / noise_level);
    // A line of amplitude A reads |C_n| = A D(n f1) BLOCK HANN_SUM / 2 (D: the block sum's
    // droop); its power is A^2 / 2.
    let signal = (variance - noise).max(f32::MIN_POSITIVE);
    let mut power = [0.0f32; ORDERS];
    for (n, p) in power.iter_mut().enumerate() {
        let a = 2.0 * mag[n] / (block_droop((n + 1) as f32 * f1) * BLOCK as f32 * HANN_SUM);
        *p = finite(0.5 * a * a / signal);
    }
    let unit = |n: usize| {
        if mag[n] > 0.0 {
            (c[n].0 / mag[n], c[n].1 / mag[n])
        } else {
            (0.0, 0.0)
        }
    };
    let u1 = unit(0);
    let conj1 = (u1.0, -u1.1);
    let conj2 = mul(conj1, conj1);
    let psi2 = mul(unit(1), conj2);
    let psi3 = mul(unit(2), mul(conj2, conj1));
    Harmonics {
        line_fraction: power[0] + power[1] + power[2],
        fundamental_fraction: power[0],
        snr: [snr(mag[1]), snr(mag[2])],
        phase: [
            [finite(psi2.0), finite(psi2.1)],
            [finite(psi3.0), finite(psi3.1)],
        ],
    }
}

fn finite(x: f32) -> f32 {
    if x.is_finite() { x } else { 0.0 }
}

fn mul(a: (f32, f32), b: (f32, f32)) -> (f32, f32) {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

/// The frequency of the line at `fundamental` between bins: for a line of frequency
/// `(k + delta) df` the rectangular spectrum's bins `k` and `k + 1` stand in the ratio
/// `(1 - delta) : delta`. `None` without a bin on either side.
fn refined_frequency(spectrum: &Spectrum, fundamental: f32) -> Option<f32> {
    let df = spectrum.df();
    let centre = fundamental / df;
    if !(centre.is_finite() && centre >= 1.0) {
        return None;
    }
    let k = libm::roundf(centre) as usize;
    let amp = spectrum.amplitudes();
    let (&left, &peak, &right) = (amp.get(k - 1)?, amp.get(k)?, amp.get(k + 1)?);
    let delta = if right > left {
        right / (peak + right)
    } else {
        -left / (peak + left)
    };
    let f = (k as f32 + finite(delta)) * df;
    (f > 0.0).then_some(f)
}

/// Gain of a sum of [`BLOCK`] consecutive samples at frequency `f`, relative to `BLOCK`.
fn block_droop(f: f32) -> f32 {
    let x = core::f32::consts::PI * f * DT;
    let d = sin_cos(BLOCK as f32 * x).0 / (BLOCK as f32 * sin_cos(x).0);
    if d.is_finite() && d > 0.0 { d } else { 1.0 }
}

/// `(sin x, cos x)` for `|x| <= 4` (Taylor series to x^15; error below 1e-7 for `|x| <= 2`,
/// 2e-4 at 4), without libm's
/// argument reduction and its tables, which the firmware image has no room for; larger `|x|`
/// is clamped (every caller stays within: harmonic steps up to 2.6 rad, block droops up to
/// 3.8 rad, tolerances below pi).
#[inline(never)] // one copy in flash for its seven callers
pub(crate) fn sin_cos(x: f32) -> (f32, f32) {
    let x = x.clamp(-4.0, 4.0);
    let x2 = x * x;
    // Horner from the highest term: sin = x (1 - x^2/(2*3) (1 - x^2/(4*5) (...))).
    let (mut s, mut c) = (1.0f32, 1.0f32);
    let mut k = 7;
    while k > 0 {
        let n = (2 * k) as f32;
        s = 1.0 - x2 / (n * (n + 1.0)) * s;
        c = 1.0 - x2 / ((n - 1.0) * n) * c;
        k -= 1;
    }
    (x * s, c)
}

/// `C_n`, n = 1..3: the Hann-weighted block sums of `window - mean` at `n f1`, all referred to
/// the last block (Goertzel recursions, one pass). `psi_n` does not depend on the reference:
/// moving it by `tau` turns `C_n` by `n omega tau`, and `C_1^n` by the same.
fn amplitudes(window: &[f32; WINDOW_LEN], mean: f32, f1: f32) -> [(f32, f32); ORDERS] {
    let (s1, c1) = sin_cos(2.0 * core::f32::consts::PI * f1 * (BLOCK as f32 * DT));
    let first = (c1, -s1);
    let second = mul(first, first);
    let turns = [first, second, mul(second, first)];
    let coeff = turns.map(|t| 2.0 * t.0);
    // The Hann weight's cosine cos(2 pi (j + 1/2) / BLOCKS) by the Chebyshev recurrence.
    let (_, half) = sin_cos(core::f32::consts::PI / BLOCKS as f32);
    let twice = 2.0 * (2.0 * half * half - 1.0);
    let (mut hc, mut hc_prev) = (half, half);
    let offset = BLOCK as f32 * mean;
    let mut g1 = [0.0f32; ORDERS];
    let mut g2 = [0.0f32; ORDERS];
    for block in window.chunks_exact(BLOCK) {
        let mut sum = 0.0f32;
        for &x in block {
            sum += x;
        }
        let y = (0.5 - 0.5 * hc) * (sum - offset);
        (hc, hc_prev) = (twice * hc - hc_prev, hc);
        for n in 0..ORDERS {
            let g = y + coeff[n] * g1[n] - g2[n];
            g2[n] = g1[n];
            g1[n] = g;
        }
    }
    // After the last block, g1 - e^{-i theta} g2 = sum_j y_j e^{i theta (M - 1 - j)}.
    core::array::from_fn(|n| {
        let t = turns[n];
        (g1[n] - t.0 * g2[n], -t.1 * g2[n])
    })
}

/// The thresholds of the periodic-input rule; [`SHIPPED`] is the classifier's, other values are
/// for the study that chose it (sim-study `studies/periodic_reject.rs`, validation seeds;
/// docs/results.md, Answering `unknown`, "Periodic inputs").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodicRule {
    /// Share of the power in the fundamental from which a window without a 2nd or 3rd harmonic
    /// above the noise is a tone.
    pub tone_fraction: f32,
    /// Signal-to-noise ratio ([`Harmonics::snr`]) below which a harmonic counts as absent and
    /// from which on its phase is tested: one threshold, so no harmonic falls between the tests.
    pub harmonic_snr: f32,
    /// Share of the power in the three lines from which a window is tested for the street's
    /// phases: a harmonic series. Less periodic windows (2P wakes, streets close to the sensor)
    /// are left to the library.
    pub series_fraction: f32,
    /// `psi_2` (mod pi) and `psi_3` of a 2S street seen from the mid-chord sensor.
    pub street_phase: [f32; 2],
    /// How far (radians) `psi_2` and `psi_3` may stray from `street_phase` with no noise; a
    /// harmonic of signal-to-noise ratio `snr` may stray `phase_noise / snr` further (its phase
    /// error has a standard deviation of about `1 / snr`).
    pub phase_tolerance: [f32; 2],
    /// See `phase_tolerance`.
    pub phase_noise: f32,
}

/// The classifier's rule. The street phases are the medians of the 399 validation streets (1%
/// to 99%: `psi_2` 0.36 to 0.45, `psi_3` 0.00 to 1.20, the wider spread where the 3rd
/// harmonic is weak).
pub const SHIPPED: PeriodicRule = PeriodicRule {
    tone_fraction: 0.97,
    harmonic_snr: 4.5,
    series_fraction: 0.97,
    street_phase: [0.40, 0.52],
    phase_tolerance: [0.35, 0.3],
    phase_noise: 3.0,
};

/// The sensor position (x/c) the street phases were measured at; elsewhere the body turns the
/// harmonics' phases by other angles and the phase test is off.
pub const STREET_PHASE_SENSOR_X: f32 = 0.5;

/// [`SHIPPED`]`.rejects(h, street_phases)`: the rule `classify` applies.
#[inline(never)] // one copy in flash for every classify path
pub fn is_periodic_non_street(h: &Harmonics, street_phases: bool) -> bool {
    SHIPPED.rejects(h, street_phases)
}

impl PeriodicRule {
    /// `true` for a window that is periodic but no street: a tone (the fundamental holds nearly
    /// all the power, no 2nd or 3rd harmonic above the noise) or a harmonic series whose 2nd or
    /// 3rd harmonic is clearly present but out of the street's phase. `street_phases`: whether
    /// the street phases hold for the sensor (see [`STREET_PHASE_SENSOR_X`]); without it only
    /// tones are told.
    pub fn rejects(&self, h: &Harmonics, street_phases: bool) -> bool {
        let absent = h.snr.iter().all(|&s| s < self.harmonic_snr);
        if h.fundamental_fraction >= self.tone_fraction && absent {
            return true;
        }
        if !street_phases || h.line_fraction < self.series_fraction {
            return false;
        }
        (0..2).any(|n| {
            let snr = h.snr[n];
            let tolerance = self.phase_tolerance[n] + self.phase_noise / snr.max(f32::MIN_POSITIVE);
            let (s, c) = sin_cos(self.street_phase[n]);
            let cos_off = h.phase[n][0] * c + h.phase[n][1] * s;
            // psi_2 of an rvK street is a vK's plus pi: only its distance to the line counts.
            let aligned = if n == 0 {
                libm::fabsf(cos_off)
            } else {
                cos_off
            };
            let limit = if n == 0 {
                core::f32::consts::FRAC_PI_2
            } else {
                core::f32::consts::PI
            };
            snr >= self.harmonic_snr && tolerance < limit && aligned < sin_cos(tolerance).1
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::Taper;

    /// `sum_n a_n cos(2 pi n f t' + phi_n)` with `t'` measured from the window's centre.
    fn series(f: f32, parts: &[(f32, f32)]) -> [f32; WINDOW_LEN] {
        let centre = 0.5 * (WINDOW_LEN - 1) as f32 * DT;
        core::array::from_fn(|i| {
            let t = i as f32 * DT - centre;
            parts
                .iter()
                .enumerate()
                .map(|(n, &(a, ph))| {
                    a * libm::cosf(2.0 * core::f32::consts::PI * (n + 1) as f32 * f * t + ph)
                })
                .sum()
        })
    }

    fn of(w: &[f32; WINDOW_LEN], noise: f32) -> Harmonics {
        let sp = Spectrum::compute(w, Taper::Rectangular).unwrap();
        let m = crate::features::moments(&w[..]);
        let f = crate::features::fundamental(&sp);
        harmonics(w, &sp, f, noise, m.std * m.std)
    }

    fn angle(p: [f32; 2]) -> f32 {
        libm::atan2f(p[1], p[0])
    }

    #[test]
    fn a_harmonic_series_gives_its_phases_and_power() {
        // Off the bin grid (41.37 bins), phases relative to the centre: psi_2 = 0.9 - 2 * 0.3,
        // psi_3 = -1.2 - 3 * 0.3.
        let f = 41.37 * crate::spectrum::bin_width();
        let w = series(f, &[(1.0, 0.3), (0.5, 0.9), (0.25, -1.2)]);
        let h = of(&w, 0.0);
        assert!((angle(h.phase[0]) - 0.3).abs() < 0.01, "{h:?}");
        assert!((angle(h.phase[1]) - (-1.2 - 0.9)).abs() < 0.01, "{h:?}");
        assert!((h.line_fraction - 1.0).abs() < 0.01, "{h:?}");
        let share = 1.0 / (1.0 + 0.25 + 0.0625);
        assert!((h.fundamental_fraction - share).abs() < 0.01, "{h:?}");
        // A time shift moves every phase by n omega tau: psi_n does not move.
        let shifted = series(f, &[(1.0, 1.3), (0.5, 2.9), (0.25, 1.8)]);
        let g = of(&shifted, 0.0);
        for n in 0..2 {
            assert!(
                (angle(g.phase[n]) - angle(h.phase[n])).abs() < 0.01,
                "{g:?}"
            );
        }
    }

    #[test]
    fn the_snr_of_a_harmonic_is_its_amplitude_over_the_noise_of_the_estimate() {
        // A 2nd harmonic of amplitude 0.01 at noise variance 1e-4 (std 0.01): |C_2| =
        // 0.01 D(2f) 4 512 / 2, the noise level sqrt(768 * 1e-4), so snr = 10.24 D / sqrt(0.0768).
        let f = 30.5 * crate::spectrum::bin_width();
        let w = series(f, &[(1.0, 0.0), (0.01, 0.0)]);
        let h = of(&w, 1e-4);
        let expect = 10.24 * block_droop(2.0 * f) / libm::sqrtf(0.0768);
        assert!((h.snr[0] / expect - 1.0).abs() < 0.02, "{h:?} {expect}");
        // A pure tone has no 2nd or 3rd harmonic: its phases carry no amplitude's weight.
        let tone = of(&series(f, &[(1.0, 0.4)]), 1e-4);
        assert!(tone.snr[0] < 0.1 && tone.snr[1] < 0.1, "{tone:?}");
        assert!((tone.fundamental_fraction - 1.0).abs() < 0.01, "{tone:?}");
    }

    #[test]
    fn the_rule_tells_tones_and_unlocked_series_from_streets() {
        let at = |psi: f32| [libm::cosf(psi), libm::sinf(psi)];
        let street = Harmonics {
            line_fraction: 0.99,
            fundamental_fraction: 0.98,
            snr: [50.0, 20.0],
            phase: [at(0.40), at(0.52)],
        };
        assert!(!is_periodic_non_street(&street, true));
        // rvK: psi_2 turned by pi is the same street.
        let rvk = Harmonics {
            phase: [at(0.40 - core::f32::consts::PI), at(0.52)],
            ..street
        };
        assert!(!is_periodic_non_street(&rvk, true));
        // psi_2 off by 0.5 rad, beyond 0.35 + 3/50; by 0.38, within 0.35 + 3/50 = 0.41.
        let off = Harmonics {
            phase: [at(0.90), at(0.52)],
            ..street
        };
        assert!(is_periodic_non_street(&off, true));
        let near = Harmonics {
            phase: [at(0.78), at(0.52)],
            ..street
        };
        assert!(!is_periodic_non_street(&near, true));
        // Off in psi_3 by 1 rad, beyond 0.3 + 3/20; a weak 3rd harmonic (snr 4) is not tested.
        let off3 = Harmonics {
            phase: [at(0.40), at(1.52)],
            ..street
        };
        assert!(is_periodic_non_street(&off3, true));
        let weak3 = Harmonics {
            snr: [50.0, 4.0],
            ..off3
        };
        assert!(!is_periodic_non_street(&weak3, true));
        // Elsewhere on the body the phases are not tested; a window whose lines hold 90% of the
        // power is no series.
        assert!(!is_periodic_non_street(&off, false));
        let spread = Harmonics {
            line_fraction: 0.9,
            ..off
        };
        assert!(!is_periodic_non_street(&spread, true));
        // A tone: no harmonic above the noise, at any sensor; not with 10% of the power elsewhere.
        let tone = Harmonics {
            line_fraction: 0.99,
            fundamental_fraction: 0.99,
            snr: [2.0, 3.0],
            phase: [at(2.0), at(-1.0)],
        };
        assert!(is_periodic_non_street(&tone, true) && is_periodic_non_street(&tone, false));
        let wide = Harmonics {
            fundamental_fraction: 0.9,
            ..tone
        };
        assert!(!is_periodic_non_street(&wide, true));
        assert!(!is_periodic_non_street(&Harmonics::default(), true));
    }

    #[test]
    fn the_series_sine_and_cosine_match_libm() {
        for i in -400..=400 {
            let x = i as f32 / 100.0;
            let (s, c) = sin_cos(x);
            let tol = if x.abs() <= 2.0 { 1e-6 } else { 3e-4 };
            assert!((s - libm::sinf(x)).abs() < tol, "sin {x}: {s}");
            assert!((c - libm::cosf(x)).abs() < tol, "cos {x}: {c}");
        }
        assert_eq!(sin_cos(9.0), sin_cos(4.0));
    }

    #[test]
    fn degenerate_windows_give_zeros_not_nan() {
        let zero = [0.0f32; WINDOW_LEN];
        assert_eq!(of(&zero, 0.0), Harmonics::default());
        let huge = series(1.0, &[(1e18, 0.0), (1e17, 0.0)]);
        let h = of(&huge, 0.0);
        assert!(
            [
                h.line_fraction,
                h.snr[0],
                h.snr[1],
                h.phase[0][0],
                h.phase[1][1]
            ]
            .iter()
            .all(|x| x.is_finite()),
            "{h:?}"
        );
    }
}
